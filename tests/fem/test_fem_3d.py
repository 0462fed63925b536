"""3D convection-diffusion solver (half domain, SUPG) against exact results.

Most checks use coarse meshes (``base_cells`` 8-16, under 2 s a solve); the
default-resolution checks and the full Winkler cross-check are marked slow
except one default run.
"""

import functools

import numpy as np
import pytest

from fem_reference import analytic as A
from fem_reference import crosscheck as C
from fem_reference import solve as S


@functools.lru_cache(maxsize=None)
def solved(bc, pe, base=16, stabilization="supg", method="auto"):
    return S.disk(bc, peclet=pe, base_cells=base, stabilization=stabilization, method=method)


@pytest.mark.parametrize(
    "bc, value, exact, tol",
    [
        ("isothermal", "heat_flow", 4.0, 0.015),  # Weber
        ("flux", "mean_temperature", 8 / (3 * np.pi), 0.01),
        ("flux", "max_temperature", 1.0, 0.005),  # centre, q a / lambda
        ("profile", "heat_flow", 4.0 / 3.0, 0.025),  # MDR rule
    ],
)
def test_3d_solver_at_rest_matches_closed_forms(bc, value, exact, tol):
    r = solved(bc, 0.0, method="3d")
    assert r.method == "3d"
    assert getattr(r, value) == pytest.approx(exact, rel=tol)


def test_3d_convergence_order_at_rest():
    study = C.convergence_study("isothermal", 0.0, refines=(0, 1, 2), base_cells=8, method="3d")
    assert 1.5 <= study["order"] <= 2.2
    assert abs(study["extrapolated"] - 1.0) < 2e-3


def test_flux_disk_mean_converges_to_the_exact_integral_at_second_order():
    study = C.convergence_study("flux", 1.0, refines=(0, 1, 2), base_cells=8)
    assert study["exact"] == pytest.approx(A.uniform_flux_mean_temperature_fourier(1.0), rel=1e-9)
    assert 1.8 <= study["order"] <= 2.2
    assert abs(study["extrapolated"] / study["exact"] - 1) < 1e-4


@pytest.mark.parametrize("pe", [0.5, 2.0, 5.0, 10.0])
def test_flux_disk_against_exact_integral(pe):
    r = solved("flux", pe)
    assert r.mean_temperature == pytest.approx(A.uniform_flux_mean_temperature(pe), rel=8e-3)
    assert r.max_temperature == pytest.approx(A.uniform_flux_max_temperature(pe), rel=1e-2)


def test_flux_disk_default_mesh_at_unit_peclet():
    r = S.disk("flux", peclet=1.0)
    assert r.dofs > 30000
    assert r.mean_temperature == pytest.approx(A.uniform_flux_mean_temperature(1.0), rel=5e-3)
    assert r.max_temperature == pytest.approx(A.uniform_flux_max_temperature(1.0), rel=5e-3)
    assert r.seconds < 60.0


def test_far_field_in_the_wake_follows_the_disk_integral_and_the_point_source():
    pe = 1.0
    r = solved("flux", pe)
    p, T = r.mesh.p, r.temperature_field
    rho = np.linalg.norm(p, axis=0)
    wake = (rho > 3.0) & (rho < 6.0) & (pe * (rho - p[0]) < 1.0)
    assert np.count_nonzero(wake) > 50
    exact = A.uniform_flux_temperature(p[0, wake], p[1, wake], p[2, wake], pe)
    rel = T[wake] / exact - 1
    assert np.sqrt(np.mean(rel**2)) < 0.04  # far-field cells are ~a across at this mesh
    # Eq. 33 with Q = q pi a^2: the disk differs from a point source by O(a/rho) in the wake
    point = np.pi * A.moving_point_source_scaled(p[0, wake], p[1, wake], p[2, wake], pe)
    assert np.max(np.abs(T[wake] / point - 1)) < 0.1


def test_small_peclet_slope_matches_matched_asymptotics():
    # Q/(4 a lam dT) = 1 + 2 Pe/pi + O(Pe^2); the same mesh's Pe = 0 value removes the discretisation error
    r0 = solved("isothermal", 0.0, method="3d").conductance_ratio
    r1 = solved("isothermal", 0.01).conductance_ratio
    assert (r1 / r0 - 1) / 0.01 == pytest.approx(2 / np.pi, rel=0.02)


def test_conductance_grows_and_mean_temperature_falls_with_peclet():
    pes = [0.5, 2.0, 5.0, 10.0]
    ratio = [solved("isothermal", pe).conductance_ratio for pe in pes]
    mean = [solved("flux", pe).mean_temperature for pe in pes]
    assert np.all(np.diff(ratio) > 0)
    assert np.all(np.diff(mean) < 0)
    # approach to the Jaeger asymptote B(1/2, 5/4) sqrt(Pe/pi) from above
    assert 1.0 < ratio[-1] / A.conductance_ratio_high_peclet(10.0) < 1.15


def test_supg_is_consistent_where_galerkin_is_stable():
    supg = solved("flux", 0.5)
    plain = solved("flux", 0.5, stabilization="none")
    assert supg.mean_temperature == pytest.approx(plain.mean_temperature, rel=1e-3)


def test_half_domain_heat_input_is_the_whole_disk():
    r = solved("flux", 2.0)
    # q times the area of the polygonal half disk, doubled; the polygon misses O(h^2) of pi a^2
    m = r.mesh
    mask = np.zeros(m.nvertices, bool)
    mask[r.disk_nodes] = True
    bf = m.boundary_facets()
    f = bf[np.all(mask[m.facets[:, bf]], axis=0)]
    X = m.p[:, m.facets[:, f]]
    area = 0.5 * np.linalg.norm(np.cross((X[:, 1] - X[:, 0]).T, (X[:, 2] - X[:, 0]).T), axis=1).sum()
    assert r.heat_flow == pytest.approx(2.0 * area, rel=1e-12)
    assert r.heat_flow == pytest.approx(np.pi, rel=3e-3)


@pytest.mark.slow
@pytest.mark.parametrize("pe", [0.0, 0.5, 1.0, 2.0, 5.0])
def test_benchmark_targets_at_default_settings(pe):
    r = S.disk("flux", peclet=pe)
    assert r.mean_temperature == pytest.approx(A.uniform_flux_mean_temperature(pe), rel=1e-2)
    assert r.seconds < 60.0


@pytest.mark.slow
def test_isothermal_convergence_at_finite_peclet():
    # no closed form: successive differences on the default and finer meshes
    study = C.convergence_study("isothermal", 1.0, refines=(0, 1, 2), base_cells=12)
    assert 1.6 <= study["order"] <= 2.3


@pytest.mark.slow
def test_winkler_crosscheck_limits():
    table = C.winkler_crosscheck()
    assert 0.012 < table.limits["1%"] < 0.02  # first-order asymptote: pi/200 = 0.0157
    assert 0.06 < table.limits["5%"] < 0.1  # first-order asymptote: pi/40 = 0.0785
    row = {r["peclet"]: r for r in table}
    assert row[0.01]["conductance_ratio_corrected"] == pytest.approx(A.conductance_ratio_small_peclet(0.01), rel=2e-4)


@pytest.mark.slow
@pytest.mark.parametrize("pe", [1.0, 10.0])
def test_3d_truncation_error_is_negligible_at_finite_peclet(pe):
    study = C.domain_size_study("isothermal", pe, outer_radii=(6.0, 12.0, 24.0), refine=0, base_cells=16)
    assert max(abs(row["change"]) for row in study["rows"]) < 1e-4
