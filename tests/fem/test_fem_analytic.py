"""Each analytic reference of fem_reference.analytic against an independent evaluation.

Tiers: exact cases (closed forms), independent quadratures, known limits,
invariants (PDE residual, energy balance). Tolerances: ``rtol ~1e-10`` where
two evaluations of the same exact quantity are compared ("quadrature
converged"), looser where an asymptote or approximation is compared with the
exact value (stated at each assert).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, special

from fem_reference import analytic as A

PECLETS = [0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0]


# --------------------------------------------------------------------------- Pe = 0 closed forms


@pytest.mark.parametrize("radius, lam, dT", [(1.0, 1.0, 1.0), (2e-6, 0.25, 3.0), (0.5, 40.0, -2.0)])
def test_weber_heat_flow_equals_integrated_flux_density(radius, lam, dT):
    # integral of q(r) = 2 lam dT / (pi sqrt(a^2 - r^2)) over the disk, r = a sin(t) removes the singularity
    f = lambda t: A.isothermal_disk_flux_density(radius * np.sin(t), radius, lam, dT) * 2 * np.pi * radius**2 * np.sin(t) * np.cos(t)
    q, _ = integrate.quad(f, 0.0, 0.5 * np.pi - 1e-15, epsabs=0, epsrel=1e-12)
    assert q == pytest.approx(A.isothermal_disk_heat_flow(radius, lam, dT), rel=1e-10)
    assert A.isothermal_disk_heat_flow(radius, lam, dT) == pytest.approx(4 * radius * lam * dT, rel=1e-14)


def test_weber_field_is_isothermal_on_disk_insulated_outside_and_a_monopole_far_away():
    r = np.linspace(0.0, 0.999, 50)
    np.testing.assert_allclose(A.isothermal_disk_temperature(r, 0.0), 1.0, rtol=1e-12)
    # insulated surface: dT/dz = 0 at z = 0 for r > a (central difference across z = 0, T even in z)
    r_out = np.linspace(1.05, 5.0, 20)
    h = 1e-6
    dTdz = (A.isothermal_disk_temperature(r_out, h) - A.isothermal_disk_temperature(r_out, -h)) / (2 * h)
    np.testing.assert_allclose(dTdz, 0.0, atol=1e-8)
    # far field: monopole Q/(2 pi lam rho) with Q = 4 a lam dT, quadrupole correction O(rho^-2)
    rho = np.array([50.0, 100.0, 200.0])
    T = A.isothermal_disk_temperature(rho * np.sin(0.7), rho * np.cos(0.7))
    rel = T / (4.0 / (2 * np.pi * rho)) - 1
    assert np.all(np.abs(rel) < 1.0 / rho**2)


def test_weber_field_gradient_matches_flux_density():
    # -lam dT/dz just below the disk vs q(r): one-sided difference, O(h) accurate
    r = np.array([0.0, 0.3, 0.6, 0.8])
    h = 1e-7
    dTdz = (A.isothermal_disk_temperature(r, 0.0) - A.isothermal_disk_temperature(r, -h)) / h
    np.testing.assert_allclose(dTdz, A.isothermal_disk_flux_density(r), rtol=1e-5)


@pytest.mark.parametrize("l1, l2", [(1.0, 1.0), (1.0, 3.0), (0.2, 50.0), (2.0, np.inf)])
def test_series_conductivity_is_the_harmonic_combination(l1, l2):
    ls = A.series_conductivity(l1, l2)
    assert 1.0 / ls == pytest.approx(1.0 / l1 + 1.0 / l2, rel=1e-14)
    assert A.series_conductivity(l2, l1) == pytest.approx(ls, rel=1e-14)
    assert A.two_body_heat_flow(1.5, l1, l2, 2.0) == pytest.approx(4 * 1.5 * ls * 2.0, rel=1e-14)


@pytest.mark.parametrize("n_sites", [1, 2, 7, 100, 5000])
def test_winkler_chain_conducts_4_a_lambda(n_sites):
    assert A.winkler_heat_flow(2e-6, 0.3, 5.0, n_sites) == pytest.approx(A.isothermal_disk_heat_flow(2e-6, 0.3, 5.0), rel=1e-12)


def test_uniform_flux_profile_reproduces_centre_edge_and_mean():
    a, lam, q = 2.0, 0.5, 3.0
    sc = dict(radius=a, conductivity=lam, q=q)
    assert A.uniform_flux_surface_temperature(0.0, **sc) == pytest.approx(A.uniform_flux_centre_temperature(**sc), rel=1e-14)
    assert A.uniform_flux_surface_temperature(a, **sc) == pytest.approx(A.uniform_flux_edge_temperature(**sc), rel=1e-14)
    mean, _ = integrate.quad(lambda r: A.uniform_flux_surface_temperature(r, **sc) * 2 * np.pi * r, 0, a, epsrel=1e-12)
    assert mean / (np.pi * a * a) == pytest.approx(A.uniform_flux_mean_temperature(0.0, **sc), rel=1e-10)
    assert A.uniform_flux_mean_temperature(0.0) == pytest.approx(8 / (3 * np.pi), rel=1e-15)
    # the same scale for every Pe: physical = (q a/lambda) x scaled, lengths in a
    assert A.uniform_flux_mean_temperature(1.0, **sc) == pytest.approx(q * a / lam * A.uniform_flux_mean_temperature(1.0), rel=1e-13)
    assert A.uniform_flux_surface_temperature(0.3 * a, 0.2 * a, 1.0, n_angle=256, **sc) == pytest.approx(
        q * a / lam * A.uniform_flux_surface_temperature(0.3, 0.2, 1.0, n_angle=256), rel=1e-13)


# --------------------------------------------------------------------------- MDR rule


def test_mdr_transform_of_the_parabola_is_the_closed_form():
    # T(r) = 1 - r^2: T1(x) = 1 + |x| int_0^|x| -2r / sqrt(x^2 - r^2) dr = 1 - 2 x^2 (by hand)
    x = np.linspace(-1, 1, 41)
    np.testing.assert_allclose(A.mdr_transform(A.parabolic_profile, x), 1 - 2 * x**2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        A.mdr_transform(A.parabolic_profile, x, derivative=A.parabolic_profile_derivative), 1 - 2 * x**2, rtol=0, atol=1e-13
    )


@pytest.mark.parametrize(
    "profile, exact",
    [
        (lambda r: np.ones_like(r), 4.0),  # isothermal: Weber
        (lambda r: 1 - r**2, 4.0 / 3.0),  # the MDR rule of docs/model/half-space-heat.md
        (lambda r: (1 - r**2) ** 2, 4.0 / 5.0),  # T1 = 1 - 4x^2 + 8x^4/3, Q = 2 int T1 = 4/5 (by hand)
        (lambda r: r**2, 4.0 - 4.0 / 3.0),  # linearity: 1 - (1 - r^2)
    ],
)
def test_mdr_heat_flow_against_closed_form_and_reciprocity(profile, exact):
    assert A.mdr_heat_flow(profile) == pytest.approx(exact, rel=1e-9)
    assert A.reciprocity_heat_flow(profile) == pytest.approx(exact, rel=1e-12)


def test_mdr_heat_flow_scales_with_radius_conductivity_and_amplitude():
    a, lam, dT = 3e-6, 0.2, 7.0
    q = A.mdr_heat_flow(lambda r: A.parabolic_profile(r, a, dT), a, lam, derivative=lambda r: A.parabolic_profile_derivative(r, a, dT))
    assert q == pytest.approx(A.parabolic_profile_heat_flow(a, lam, dT), rel=1e-12)


# --------------------------------------------------------------------------- moving point source


def test_moving_point_source_solves_eq32():
    # kappa Laplace(T) - v0 dT/dx = 0 by central differences at points away from the source
    Q, lam, kap, v0 = 2.0, 0.3, 1e-7, 0.05
    pts = np.array([[3e-6, 1e-6, -2e-6], [-2e-6, 0.5e-6, -1e-6], [5e-6, -2e-6, -4e-6]])
    h = 2e-9
    for p in pts:
        T = lambda d: A.moving_point_source_temperature(*(p + d), Q, lam, kap, v0)  # noqa: E731
        e = np.eye(3) * h
        lap = sum((T(e[i]) - 2 * T(0 * e[i]) + T(-e[i])) / h**2 for i in range(3))
        dx = (T(e[0]) - T(-e[0])) / (2 * h)
        assert abs(kap * lap - v0 * dx) < 1e-5 * abs(v0 * dx) + 1e-4 * abs(kap * lap)


@pytest.mark.parametrize("pe", [0.0, 0.5, 3.0])
def test_moving_point_source_carries_Q_through_a_hemisphere(pe):
    # energy balance on the hemisphere rho = 2 (scaled): conduction + convection out = Q
    rho = 2.0
    g, w = np.polynomial.legendre.leggauss(120)
    th = 0.5 * np.pi * (g + 1) / 2 + 0.5 * np.pi  # polar angle from +z: pi/2..pi (z < 0)
    wth = 0.5 * np.pi / 2 * w
    ph = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    n = np.array([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)])
    X = rho * n
    G = A.moving_point_source_scaled(*X, pe)  # T lam a / Q
    # grad G = G * grad(log G), log G = Pe (x - R) - log R - log(2 pi)
    dGdn = G * (pe * (n[0] - 1.0) - 1.0 / rho)
    flux = -dGdn + 2.0 * pe * n[0] * G  # -grad T . n + (v/kappa) T n_x, scaled
    total = np.sum(flux * np.sin(TH) * rho**2 * wth[:, None]) * (2 * np.pi / ph.size)
    assert total == pytest.approx(1.0, rel=1e-8)


def test_moving_point_source_reduces_to_fundamental_solution_at_rest():
    x, y, z = 1.0, 2.0, -0.5
    R = np.sqrt(x * x + y * y + z * z)
    assert A.moving_point_source_temperature(x, y, z, 3.0, 2.0, 1.0, 0.0) == pytest.approx(3.0 / (2 * np.pi * 2.0 * R), rel=1e-14)
    # scaled and physical forms agree: Pe = v0 a /(2 kappa)
    a, kap, v0, lam, Q = 2e-6, 1e-7, 0.03, 0.4, 1e-3
    pe = A.peclet_number(v0, a, kap)
    phys = A.moving_point_source_temperature(x * a, y * a, z * a, Q, lam, kap, v0)
    assert phys == pytest.approx(Q / (lam * a) * A.moving_point_source_scaled(x, y, z, pe), rel=1e-12)


# --------------------------------------------------------------------------- uniform-flux disk at any Pe


@pytest.mark.parametrize("x, y", [(0.0, 0.0), (0.5, 0.0), (0.3, -0.6), (-0.9, 0.2), (0.0, 0.99)])
def test_green_polar_quadrature_at_rest_is_the_elliptic_closed_form(x, y):
    exact = A.uniform_flux_surface_temperature(x, y, 0.0)  # elliptic closed form at rest
    assert A._uniform_flux_polar(x, y, 0.0) == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("pe", PECLETS + [20.0])
def test_flux_disk_mean_real_space_equals_fourier_space(pe):
    assert A.uniform_flux_mean_temperature(pe) == pytest.approx(A.uniform_flux_mean_temperature_fourier(pe), rel=1e-8)


@pytest.mark.parametrize("pe", [0.5, 2.0])
def test_flux_disk_mean_equals_average_of_surface_temperature(pe):
    # third evaluation: average of the polar Green's quadrature over the disk (Gauss in r, trapezoid in angle)
    g, w = np.polynomial.legendre.leggauss(40)
    r, wr = 0.5 * (g + 1), 0.5 * w
    th = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    R, TH = np.meshgrid(r, th, indexing="ij")
    T = A.uniform_flux_surface_temperature(R * np.cos(TH), R * np.sin(TH), pe, n_angle=512)
    mean = np.sum(T * R * wr[:, None]) * (2 * np.pi / th.size) / np.pi
    assert mean == pytest.approx(A.uniform_flux_mean_temperature(pe), rel=2e-6)


def test_flux_disk_mean_at_rest_and_small_peclet_slope():
    assert A.uniform_flux_mean_temperature(0.0) == pytest.approx(8 / (3 * np.pi), rel=1e-15)  # closed form
    assert A.uniform_flux_mean_temperature(1e-12) == pytest.approx(8 / (3 * np.pi), rel=1e-11)  # the quadrature
    # d T_mean / d Pe = -1/2 at Pe = 0 (matched asymptotics, docstring of conductance_ratio_small_peclet)
    eps = 1e-5
    slope = (A.uniform_flux_mean_temperature(eps) - A.uniform_flux_mean_temperature(0.0)) / eps
    assert slope == pytest.approx(-0.5, rel=1e-3)


def test_flux_disk_maximum_lies_on_the_centre_line():
    pe = 2.0
    t_max, x_max = A.uniform_flux_max_temperature(pe, return_position=True)
    assert 0.0 < x_max < 1.0  # downstream of the centre
    xs, ys = np.meshgrid(np.linspace(-0.95, 0.95, 15), np.linspace(-0.95, 0.95, 15))
    inside = xs**2 + ys**2 < 1
    T = A.uniform_flux_surface_temperature(xs[inside], ys[inside], pe, n_angle=1024)
    assert T.max() <= t_max * (1 + 1e-9)
    assert A.uniform_flux_surface_temperature(x_max, 0.0, pe) == pytest.approx(t_max, rel=1e-12)


@pytest.mark.parametrize("pe", [1e3, 1e4])
def test_flux_disk_high_peclet_limits(pe):
    # Jaeger-type asymptotes; the relative corrections are O(1/Pe) (observed ~ -2/Pe mean, ~ -6/Pe max)
    mean = A.uniform_flux_mean_temperature(pe, n_quad=600)
    assert mean / A.uniform_flux_mean_temperature_high_peclet(pe) - 1 == pytest.approx(0.0, abs=5.0 / pe)
    t_max = A.uniform_flux_max_temperature(pe)
    assert t_max / A.uniform_flux_max_temperature_high_peclet(pe) - 1 == pytest.approx(0.0, abs=10.0 / pe)


def test_high_peclet_coefficients_by_direct_integration():
    # 1D conduction into each strip, integrated over the disk numerically (independent of the Beta functions)
    mean_coef = integrate.dblquad(lambda s, y: 2 * np.sqrt(s / (2 * np.pi)), -1, 1, 0, lambda y: 2 * np.sqrt(1 - y * y))[0] / np.pi
    assert A.uniform_flux_mean_temperature_high_peclet(1.0) == pytest.approx(mean_coef, rel=1e-8)
    # isothermal: q = sqrt(2 Pe/(pi s)) per unit lam dT/a, Q/(4 a lam dT) at Pe = 1
    iso = integrate.dblquad(lambda s, y: np.sqrt(2.0 / (np.pi * s)), -1, 1, 0, lambda y: 2 * np.sqrt(1 - y * y))[0] / 4
    assert A.conductance_ratio_high_peclet(1.0) == pytest.approx(iso, rel=1e-6)


def test_tian_kennedy_interpolations_match_both_limits_and_stay_close():
    assert A.uniform_flux_mean_temperature_tian_kennedy(0.0) == pytest.approx(8 / (3 * np.pi), rel=1e-13)
    assert A.uniform_flux_max_temperature_tian_kennedy(0.0) == pytest.approx(1.0, rel=1e-13)
    pe = 1e4
    assert A.uniform_flux_mean_temperature_tian_kennedy(pe) / A.uniform_flux_mean_temperature_high_peclet(pe) == pytest.approx(1, rel=1e-4)
    # over 1e-3 <= Pe <= 1e3 the interpolations stay within 4% (mean) and 3% (max) of the exact values
    for pe in np.geomspace(1e-3, 1e3, 13):
        assert A.uniform_flux_mean_temperature_tian_kennedy(pe) / A.uniform_flux_mean_temperature(pe) == pytest.approx(1, abs=0.04)
        assert A.uniform_flux_max_temperature_tian_kennedy(pe) / A.uniform_flux_max_temperature(pe) == pytest.approx(1, abs=0.03)


def test_disk_far_field_tends_to_the_point_source_in_the_wake():
    # downstream, just below the surface: relative difference O(a/rho) at Pe > 0, O((a/rho)^2) at Pe = 0
    for pe, order in ((0.0, 2.0), (1.0, 1.0), (5.0, 1.0)):
        rho = np.array([10.0, 20.0, 40.0])
        P = (rho * np.cos(0.2), 0 * rho, -rho * np.sin(0.2))
        rel = A.uniform_flux_temperature(*P, pe) / (np.pi * A.moving_point_source_scaled(*P, pe)) - 1
        slope = np.polyfit(np.log(rho), np.log(np.abs(rel)), 1)[0]
        assert -slope == pytest.approx(order, abs=0.15)


def test_small_peclet_conductance_asymptote_is_first_order():
    assert A.conductance_ratio_small_peclet(0.0) == pytest.approx(1.0, rel=1e-15)
    assert (A.conductance_ratio_small_peclet(1e-3) - 1) / 1e-3 == pytest.approx(2 / np.pi, rel=1e-10)


@pytest.mark.parametrize(
    "call",
    [
        lambda: A.uniform_flux_mean_temperature(-1.0),
        lambda: A.uniform_flux_max_temperature(np.nan),
        lambda: A.series_conductivity(0.0, 1.0),
        lambda: A.series_conductivity(np.inf, np.inf),
        lambda: A.isothermal_disk_heat_flow(-1.0, 1.0, 1.0),
        lambda: A.winkler_heat_flow(1.0, 1.0, 1.0, 0),
        lambda: A.uniform_flux_surface_temperature(1.5, 0.0, 1.0),
        lambda: A.uniform_flux_temperature(0.5, 0.0, -0.1, 1.0),
        lambda: A.peclet_number(-1.0, 1.0, 1.0),
    ],
)
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()


def test_overlap_area_limits():
    # private helper, but the mean formula rests on it: A(0) = pi, A(2) = 0, int_0^2 A ds = 8/3 (by hand)
    from fem_reference.analytic import _overlap_area

    assert _overlap_area(0.0) == pytest.approx(np.pi, rel=1e-15)
    assert _overlap_area(2.0) == pytest.approx(0.0, abs=1e-15)
    assert integrate.quad(_overlap_area, 0, 2, epsabs=0, epsrel=1e-13)[0] == pytest.approx(8 / 3, rel=1e-12)
    assert special.beta(0.5, 1.25) / np.sqrt(np.pi) == pytest.approx(A.conductance_ratio_high_peclet(1.0), rel=1e-14)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=4))
def test_mdr_rule_equals_reciprocity_for_even_polynomial_profiles(coeffs):
    # T(r) = sum c_k r^(2k): the MDR transform (needs T') and the reciprocity integral (needs T only)
    # are related by an integration by parts; both must give the same heat flow
    c = np.asarray(coeffs)
    k = np.arange(c.size)
    profile = lambda r: np.sum(c * np.asarray(r)[..., None] ** (2 * k), axis=-1)  # noqa: E731
    deriv = lambda r: np.sum(c * 2 * k * np.asarray(r)[..., None] ** np.maximum(2 * k - 1, 0), axis=-1)  # noqa: E731
    q_mdr = A.mdr_heat_flow(profile, derivative=deriv)
    q_rec = A.reciprocity_heat_flow(profile)
    assert q_mdr == pytest.approx(q_rec, rel=1e-10, abs=1e-12)
