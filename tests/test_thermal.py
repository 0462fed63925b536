"""Thermal coupling (:doc:`/model/temperature`, :doc:`/model/full-contact`, :doc:`/model/groups`): self-consistent temperatures and the full-contact
estimates of Eqs. 55-56."""

import math

import numpy as np
import pytest

import mdrflash as m
from mdrflash.material import activation_law_tuple as VL
from mdrflash import analytic, kernels, reference
from conftest import DX, H_RMS, profile

G, ETA, T0 = 1e6, 1e4, 300.0


def mat(lam=1e-6, U=8.67, **kw):
    return m.Material(G, ETA, lambda_star=lam, activation=U, **kw)


def full_contact_force(z, material, vbar, factor=2.0):
    return factor * analytic.full_contact_min_force(z, material.stiffness(DX), vbar)


def test_series_conductivity():
    a = m.Material(G, ETA, lambda_elastomer=0.2, lambda_rigid=0.3)
    assert abs(a.lambda_star - 0.12) <= 1e-15
    b = m.Material(G, ETA, lambda_elastomer=0.2)  # rigid body a perfect conductor
    assert b.lambda_star == 0.2
    with pytest.raises(m.ParameterError, match="lambda"):
        m.Material(G, ETA, lambda_star=0.1, lambda_elastomer=0.2)


def test_viscosity_law():
    mt = mat()
    assert mt.viscosity_at(T0) == ETA
    # Ũ = 8.67: a 30 K rise halves η (the paper's choice, Popov)
    assert abs(mt.viscosity_at(T0 + 30.0) / ETA - 0.5) <= 0.01
    # Ũ = 141: a 5 K rise shifts by about one decade (Lyashenko et al.)
    r = mat(U=141.0).viscosity_at(T0 + 5.0) / ETA
    assert 0.08 <= r <= 0.12


@pytest.mark.parametrize("power", ["paper", "dissipated"])
def test_infinite_conductivity_is_isothermal(power, profile07):
    iso = m.slide(profile07, DX, m.Material(G, ETA), vbar=2.0, Fbar=3.0)
    for lam in (math.inf, 1e300):
        th = m.slide(profile07, DX, mat(lam), vbar=2.0, Fbar=3.0, isothermal=False, power=power)
        assert th.converged and th.residual <= 1e-15
        assert np.all(th.T == T0)
        assert np.array_equal(th.contact, iso.contact)
        for key in ("mu", "indentation", "tangential_force", "normal_force"):
            assert abs(getattr(th, key) - getattr(iso, key)) <= 1e-12 * abs(getattr(iso, key))


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
def test_full_contact_mean_temperature_eq55(power, hurst):
    """Isothermal viscosity: ΔT_mean equals Eq. 55 to 1e-10 (both power models)."""
    z = profile(2048, hurst)
    mt = mat(1e-6)
    vb = 0.02
    r = m.slide(z, DX, mt, vbar=vb, normal_force=full_contact_force(z, mt, vb), power=power)
    assert r.n_contact == z.size
    k = mt.stiffness(DX)
    dT = analytic.full_contact_mean_temperature(k, mt.relaxation_time, r.velocity,
                                                m.rms_slope(z, DX), mt.lambda_star, DX)
    # the paper model's mean is a sum of large +/- elastic terms: allow their rounding
    assert abs(r.dT_mean - dT) <= 1e-10 * dT + 1e-13 * r.dT_flash
    # ν = 1/2 form of Eq. 55: 2 η0 v0² g²/λ*
    assert abs(dT - 2 * ETA * r.velocity ** 2 * m.rms_slope(z, DX) ** 2 / mt.lambda_star) <= 1e-12 * dT
    # dimensionless form B = 2 Λ v̄² (g dx/h)²
    Lam = analytic.thermal_group(G, H_RMS, mt.lambda_star, mt.relaxation_time, T0)
    B = analytic.full_contact_B_dimensionless(Lam, vb, m.rms_slope(z, DX), DX, H_RMS)
    assert abs(B - dT / T0) <= 1e-10 * B


def _coupled_full_contact(z, lam, vb, power="paper", U=8.67, factor=2.0):
    mt = mat(lam, U)
    r = m.slide(z, DX, mt, vbar=vb, normal_force=full_contact_force(z, mt, vb, factor),
                isothermal=False, power=power)
    assert r.n_contact == z.size and r.converged
    k = mt.stiffness(DX)
    B = analytic.full_contact_B(k, mt.relaxation_time, r.velocity, m.rms_slope(z, DX), lam,
                                DX, T0)
    return r, B, mt


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("lam", [3e-7, 1e-7, 3e-8])
def test_full_contact_coupled_vs_exact_root(power, lam):
    """Coupled full contact: mean θ equals the exact root of Eq. 56 within a tolerance
    derived from the site-to-site spread.

    Site i: θ_i - 1 = a_i φ(θ_i) + e_i with a_i = k τ0 r_i²/(2 λ* dx T0) and e_i the elastic
    part of the paper model (zero on average). The uniform-θ root replaces mean(a_i φ(θ_i))
    by mean(a) φ(θ̄); expanding φ about θ̄ they differ by
    est = [φ' cov(a, θ) + φ''/2 mean(a (θ - θ̄)²)] / (1 - B φ').
    The gap must be within 2 |est| and est must explain it to 25 %.
    """
    z = profile(2048, 0.7)
    r, B, mt = _coupled_full_contact(z, lam, 0.02, power)
    U = mt.activation
    theta = r.T / T0
    tb = theta.mean()
    th_exact = analytic.theta_exact(B, U)
    rate = (z - np.roll(z, -1)) / (DX / r.velocity)
    a = mt.stiffness(DX) * mt.relaxation_time * rate ** 2 / (2 * mt.lambda_star * DX * T0)
    phi = tb * math.exp(U * (1 / tb - 1))
    l1, l2 = 1 / tb - U / tb ** 2, -1 / tb ** 2 + 2 * U / tb ** 3
    dphi, d2phi = phi * l1, phi * (l1 ** 2 + l2)
    est = (dphi * np.mean((a - a.mean()) * (theta - tb))
           + 0.5 * d2phi * np.mean(a * (theta - tb) ** 2)) / (1 - B * dphi)
    gap = (tb - 1) - th_exact
    assert abs(gap) <= 2 * abs(est) + 1e-13
    assert abs(gap - est) <= 0.25 * abs(est) + 1e-13
    assert th_exact < B  # the coupling lowers the temperature (viscosity falls)
    if power == "dissipated":
        assert abs(gap) <= 1e-3 * th_exact  # no elastic spread: the estimate is accurate


def test_linearised_limit_small_B():
    """θ_lin/θ_exact - 1 = O(B²) (both expand as B + (1 - Ũ) B² + ...)."""
    Bs = np.array([1e-5, 1e-4, 1e-3, 1e-2])
    gap = np.array([abs(analytic.theta_linearised(B, 8.67) / analytic.theta_exact(B, 8.67) - 1)
                    for B in Bs])
    slope = np.polyfit(np.log(Bs), np.log(gap), 1)[0]
    assert 1.9 <= slope <= 2.1  # both agree to first order in B: the gap is O(B²)
    # and the simulation approaches the linearised form as B -> 0
    z = profile(1024, 0.7)
    rel = []
    for lam in (1e-5, 1e-6, 1e-7):
        r, B, mt = _coupled_full_contact(z, lam, 0.02)
        rel.append(abs(r.dT_mean / T0 / analytic.theta_linearised(B, mt.activation) - 1))
    assert rel[0] < rel[1] < rel[2]
    assert rel[0] < 1e-3


def test_full_contact_scaling_v2_and_force_independence():
    z = profile(1024, 0.7)
    mt = mat(1e-5)
    k = mt.stiffness(DX)
    F = full_contact_force(z, mt, 0.04, 3.0)
    res = {}
    for vb in (0.01, 0.02, 0.04):
        for f in (F, 2 * F):
            res[vb, f] = m.slide(z, DX, mt, vbar=vb, normal_force=f, isothermal=False)
            assert res[vb, f].n_contact == z.size
    slope = np.polyfit(np.log([0.01, 0.02, 0.04]), np.log([res[v, F].dT_mean for v in (0.01, 0.02, 0.04)]), 1)[0]
    assert abs(slope - 2.0) <= 0.01
    for vb in (0.01, 0.02, 0.04):
        a, b = res[vb, F].dT_mean, res[vb, 2 * F].dT_mean
        assert abs(a - b) <= 1e-3 * a
    assert k > 0


def test_flash_linear_in_force_paper_but_not_dissipated():
    """Full contact, fixed viscosity: the paper model's flash temperature is affine in F_N
    (reversible elastic power k (d_i² - d_{i+1}²)/(2 dt) grows with z0); the dissipated model's
    does not depend on F_N at all."""
    z = profile(1024, 0.7)
    mt = mat(1e-6)
    F0 = full_contact_force(z, mt, 0.02, 2.0)
    Fs = F0 * np.array([1.0, 2.0, 3.0, 4.0])
    fl_p = np.array([m.slide(z, DX, mt, vbar=0.02, normal_force=f).dT_flash for f in Fs])
    fl_d = np.array([m.slide(z, DX, mt, vbar=0.02, normal_force=f, power="dissipated").dT_flash
                     for f in Fs])
    assert np.all(np.diff(fl_p) > 0)
    second = np.diff(fl_p, 2)
    assert np.all(np.abs(second) <= 1e-9 * fl_p.max())
    assert np.all(np.abs(fl_d - fl_d[0]) <= 1e-10 * fl_d[0])


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("vbar,Fbar", [(0.1, 0.5), (1.0, 5.0), (3.0, 1.0)])
def test_converged_state_satisfies_site_equations(power, vbar, Fbar, profile07):
    r = m.slide(profile07, DX, mat(1e-6), vbar=vbar, Fbar=Fbar, isothermal=False, power=power)
    assert r.converged and r.residual <= 1e-12
    assert abs(r.normal_force - r.f.sum()) <= 1e-10 * r.normal_force
    # contact law with every site at its own τ
    d = profile07 + r.indentation
    e = np.exp(-(DX / r.velocity) / r.tau)
    wf = e * np.roll(r.w, -1)
    assert np.all(d[r.contact] >= wf[r.contact] * (1 - 1e-14))
    assert np.all(d[~r.contact] < wf[~r.contact] * (1 + 1e-14))
    assert np.allclose(r.w[~r.contact], wf[~r.contact], rtol=1e-14, atol=kernels.TINY)  # subnormals flushed
    # every τ_i = η(T_i)/G
    assert np.allclose(r.tau, mat().viscosity_at(r.T) / G, rtol=1e-14, atol=0)


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("seed", [2, 3, 5])
def test_kernel_matches_brentq_twin(power, seed):
    """Self-consistent thermal state: compiled kernel vs the brentq twin (1e-10)."""
    n = 48
    mt = mat(1e-5)
    vb = 3.0
    z = m.self_affine_profile(n, DX, H_RMS, 0.7, rng=np.random.default_rng(seed))
    r = m.slide(z, DX, mt, vbar=vb, Fbar=2.0, isothermal=False, power=power)
    assert r.converged
    k = mt.stiffness(DX)
    dt = DX / r.velocity
    cth = 1 / (2 * mt.lambda_star * DX * T0)
    w, f, c, th = reference.thermal_state(list(z), DX, r.indentation, 1 / vb, mt.activation,
                                          cth, k, dt, power == "paper")
    assert np.array_equal(np.array(c), r.contact)
    assert np.allclose(th, r.T / T0, rtol=1e-10, atol=0)
    assert np.allclose(f, r.f, rtol=1e-10, atol=1e-10 * r.f.max())
    FN = r.normal_force
    z0, *_ = reference.solve_force_thermal(list(z), DX, 1 / vb, mt.activation, cth, k, dt,
                                           power == "paper", FN, r.indentation - 1e-3 * H_RMS,
                                           r.indentation + 1e-3 * H_RMS)
    assert abs(z0 - r.indentation) <= 1e-9 * H_RMS
    assert r.dT_flash / T0 > 0.03  # the case really is coupled (flash of 3-19 % of T0)


@pytest.mark.parametrize("lam", [1e-6, 1e-7])
def test_dissipated_power_equals_Fx_v0_in_full_contact(lam):
    z = profile(1024, 0.7)
    r, _, _ = _coupled_full_contact(z, lam, 0.02, power="dissipated")
    assert abs(r.energy_residual) <= 1e-10
    r, _, _ = _coupled_full_contact(z, lam, 0.02, power="paper")
    assert abs(r.energy_residual) <= 1e-10


def test_physical_and_dimensionless_temperatures(profile07):
    mt = mat(1e-6)
    a = m.slide(profile07, DX, mt, vbar=1.5, Fbar=2.0, isothermal=False)
    b = m.slide(profile07, DX, mt, velocity=1.5 * DX / mt.relaxation_time,
                normal_force=2.0 * mt.stiffness(DX) * np.std(profile07), isothermal=False)
    for key in ("dT_mean", "dT_flash", "mu"):
        assert abs(getattr(a, key) - getattr(b, key)) <= 1e-10 * abs(getattr(a, key))


def test_collapse_on_dimensionless_groups(profile07):
    """Two physical parameter sets with equal (profile/h, v̄, F̄, Λ, Ũ) give equal θ fields."""
    out = []
    for Gs, etas, scale, T0s in [(1e6, 1e4, 1.0, 300.0), (3e7, 2e2, 4.0, 350.0)]:
        h = H_RMS * scale
        dx = DX * scale
        tau0 = etas / Gs
        Lam = analytic.thermal_group(1e6, H_RMS, 1e-6, 1e-2, 300.0)
        lam = Gs * h ** 2 / (Lam * tau0 * T0s)
        mt = m.Material(Gs, etas, lambda_star=lam, T0=T0s)
        r = m.slide(profile07 * scale, dx, mt, vbar=2.0, Fbar=3.0, isothermal=False)
        out.append((r, T0s))
    (a, ta), (b, tb) = out
    assert np.allclose(a.T / ta, b.T / tb, rtol=1e-9, atol=0)
    assert abs(a.mu - b.mu) <= 1e-9 * a.mu and a.n_contact == b.n_contact


def test_no_positive_temperature_raises():
    """Paper model with Ũ = 0 and an extreme coupling: receding contacts would cool below 0 K."""
    z = profile(512, 0.7)
    mt = mat(1e-12, U=0.0)
    with pytest.raises(m.ConvergenceError, match="no positive"):
        m.slide(z, DX, mt, vbar=0.02, normal_force=full_contact_force(z, mt, 0.02, 50.0),
                isothermal=False)
    r = m.slide(z, DX, mt, vbar=0.02, normal_force=full_contact_force(z, mt, 0.02, 50.0),
                isothermal=False, strict=False)
    assert not r.converged and math.isnan(r.mu) and math.isnan(r.dT_flash)


def test_site_roots_unique_and_bracketed():
    # contact branch: θ - a - b φ(θ) = 0, unique root below Ũ, found from far warm starts
    for a, b in [(1.0, 1e-3), (0.7, 0.05), (1.2, 0.0)]:
        roots = [kernels._root_contact(a, b, VL(8.67), t0)[0] for t0 in (0.1, 1.0, 5.0)]
        assert np.ptp(roots) <= 1e-13
        th = roots[0]
        assert abs(th - a - b * th * math.exp(8.67 * (1 / th - 1))) <= 1e-13
    th, _, ok = kernels._root_contact(-0.5, 0.1, VL(0.0), 1.0)
    assert not ok
    # free branch root lies in [1, 1 + c]
    th, ph, e, ok = kernels._root_free(0.05, 0.5, VL(8.67), 1.0)
    assert abs(ph - th * math.exp(8.67 * (1 / th - 1))) <= 1e-15 and abs(e - math.exp(-0.5 / ph)) <= 1e-15
    assert ok and 1.0 <= th <= 1.05
    assert abs(th - 1 - 0.05 * (1 - math.exp(-1.0 / (th * math.exp(8.67 * (1 / th - 1)))))) <= 1e-14


def test_thermal_force_jump_returns_nearest_self_consistent_state():
    """Where no self-consistent state meets the target (a grazing site flips status with its
    own temperature), the nearest self-consistent state is returned, flagged, with its
    force residual (the thermal form of :doc:`/model/chain`'s force jump)."""
    Z = m.self_affine_profiles(5000, DX, H_RMS, 0.7, 20, seed=1)
    mt = mat(1e-6)
    rs = m.slide(Z, DX, mt, vbar=3.0, Fbar=5.0, isothermal=False, strict=False)
    iso = m.slide(Z, DX, mt, vbar=3.0, Fbar=5.0, strict=False)
    jumps = [(r, ri, zr) for r, ri, zr in zip(rs, iso, Z) if r.status == m.Status.THERMAL_FORCE_JUMP]
    assert len(jumps) >= 1
    for r, ri, zr in jumps:
        assert not r.converged and ri.converged  # the isothermal target is met
        assert abs(r.force_residual) > 1e-6
        assert r.residual <= 1e-12  # every site's equation holds in the returned state
        assert abs(r.normal_force - r.f.sum()) <= 1e-12 * r.normal_force
        d = zr + r.indentation
        wf = np.exp(-(DX / r.velocity) / r.tau) * np.roll(r.w, -1)
        assert np.all(d[r.contact] >= wf[r.contact] * (1 - 1e-14))
        assert np.all(d[~r.contact] < wf[~r.contact] * (1 + 1e-14))
        # and it is the same state as displacement control at that indentation
        dc = m.slide(zr, DX, mt, vbar=3.0, indentation=r.indentation, isothermal=False)
        assert dc.converged and abs(dc.normal_force - r.normal_force) <= 1e-12 * r.normal_force
    assert sum(r.converged for r in rs) >= 15


@pytest.mark.parametrize("hurst,r,vb", [(0.0, 47, 1000.0), (-1.0, 28, 1.778279410039)])
def test_strong_coupling_outside_monotone_range_does_not_crash(hurst, r, vb):
    """Regression (found by the full validation report): the Newton slope's denominator can
    vanish at strong coupling; the solve must end with a status, never an exception."""
    from mdrflash.surface import realisation_rng
    z = m.self_affine_profile(5000, DX, H_RMS, hurst, rng=realisation_rng(1, r))
    res = m.slide(z, DX, mat(1e-4), vbar=vb, Fbar=3e4, isothermal=False, strict=False)
    assert not res.converged and res.status != m.Status.CONVERGED  # flagged either way
    if res.force_residual is not None and math.isfinite(res.mu):
        assert res.residual <= 1e-12


def _free_root_precise(c, x0, U):
    """δ = θ - 1 of the free branch, δ = c (1 - exp(-2 x0/φ(1+δ))), in the expm1/log1p form
    (independent of the kernel's Newton and series)."""
    from scipy.optimize import brentq

    def lnphi(d):
        return math.log1p(d) - U * d / (1.0 + d)

    def g(d):
        return d + c * math.expm1(-2.0 * x0 * math.exp(-lnphi(d)))

    d = brentq(g, 0.0, c, xtol=1e-300, rtol=4 * 2.220446049250313e-16, maxiter=500)
    return d, math.exp(-x0 * math.exp(-lnphi(d)))


@pytest.mark.parametrize("x0", [1e-3, 0.1, 0.5, 1.0, 10.0, 100.0])
@pytest.mark.parametrize("U", [0.0, 1.0, 8.67, 40.0, 141.0, 300.0])
def test_free_series_matches_precise_root(x0, U):
    """The weakly heated free site (c <= c_fast) is solved by a series in c; it must equal
    the root of the free-branch equation to rounding: θ to 1e-16 (absolute, θ ~ 1), the
    relaxation factor e = exp(-dt/τ) to rounding, 4e-16 (1 + x0) relative (the exponent
    x0/φ carries a relative rounding error, i.e. an absolute one ∝ x0)."""
    c_fast, a1, a2, a3, b1, b2 = kernels._free_series(x0, VL(U))
    e0 = math.exp(-x0)
    for frac in (1.0, 0.3, 1e-3, 1e-9):
        c = c_fast * frac
        d_s = c * (a1 + c * (a2 + c * a3))
        e_s = e0 * (1.0 + c * (b1 + c * b2))
        d_x, e_x = _free_root_precise(c, x0, U)
        assert abs(d_s - d_x) <= 1e-16 and abs(d_s - d_x) <= 1e-12 * d_x
        assert abs(e_s / e_x - 1.0) <= 4e-16 * (1.0 + x0)


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("vbar,Fbar", [(0.1, 0.5), (1.0, 5.0), (10.0, 0.5)])
@pytest.mark.parametrize("U,lam", [(8.67, 1e-6), (141.0, 1e-5)])
def test_free_sites_solve_their_equation_to_rounding(power, vbar, Fbar, U, lam, profile07):
    """Every free site satisfies θ - 1 = c (1 - e²), c = k u²/(2 dt 2 λ* dx T0),
    e = exp(-dt/τ(θ)): to 4e-16 where the series is used (c <= c_fast, most free sites),
    to the Newton tolerance 1e-14 elsewhere."""
    mt = mat(lam, U=U)
    r = m.slide(profile07, DX, mt, vbar=vbar, Fbar=Fbar, isothermal=False, power=power)
    assert r.converged
    dt = DX / r.velocity
    u = np.roll(r.w, -1)
    free = ~r.contact
    c = mt.stiffness(DX) * u ** 2 / (2 * dt) / (2 * mt.lambda_star * DX * T0)
    theta = r.T / T0
    g = (theta - 1.0) + c * np.expm1(-2.0 * dt / r.tau)
    series = free & (c <= kernels._free_series(1 / vbar, mt.viscosity_law_tuple())[0])
    assert series.sum() >= 0.9 * free.sum()
    assert np.max(np.abs(g[series])) <= 4e-16
    assert np.max(np.abs(g[free])) <= 1e-14
    # and the deflection is the relaxed upstream one at the site's own τ (flushed below TINY)
    wf = u * np.exp(-dt / r.tau)
    # (θ is stored to an absolute ε/2, which φ(θ) turns into a relative Ũ ε/2 and
    # exp(-x0/φ) into x0 Ũ ε/2: the reconstruction from the stored arrays is that coarse)
    tol = 2.5e-16 * (1 + 1 / vbar) * (1 + U)
    assert np.allclose(r.w[free], wf[free], rtol=tol, atol=kernels.TINY)


@pytest.mark.parametrize("power", ["paper", "dissipated"])
def test_site_power_kernel_matches_numpy_formula(power):
    """The one-pass summary kernel (τ, p, T, residual, slopes) equals the NumPy formulas,
    and the warm start is 1 + p/(2 λ* dx T0) at uniform τ0."""
    rng = np.random.default_rng(4)
    n = 257
    w = rng.random(n) * 1e-6
    f = rng.random(n)
    contact = rng.random(n) < 0.4
    k, dt = 2.0, 1e-5
    z = rng.standard_normal(n) * 1e-6
    theta = 1 + rng.random(n) * 1e-2
    U, tau0, T0_, lam = 8.67, 1e-2, 300.0, 1e-6
    p, tt, T = np.empty(n), np.empty(n), np.empty(n)
    nc, rms, cs, dTm, dTf, res = kernels.state_summary(
        z, DX, w, f, contact, theta, tau0, VL(U), k, dt, power == "dissipated", True,
        np.array([1 / (2 * lam * DX)]), T0_, p, tt, T)
    tau_ref = tau0 * theta * np.exp(U * (1 / theta - 1))
    p_ref = m.solver.site_power(w, f, contact, tau_ref, k, dt, power)
    g = (np.roll(z, -1) - z) / DX
    assert np.allclose(tt, tau_ref, rtol=1e-15, atol=0)
    assert np.allclose(p, p_ref, rtol=1e-14, atol=0)
    assert np.array_equal(T, theta * T0_)
    assert nc == contact.sum()
    assert math.isclose(rms, np.sqrt(np.mean(g * g)), rel_tol=1e-13)
    assert math.isclose(cs, np.sqrt(np.mean(g[contact] ** 2)), rel_tol=1e-13)
    assert math.isclose(dTm, np.mean(theta * T0_ - T0_), rel_tol=1e-12)
    assert dTf == np.max(theta * T0_ - T0_)
    assert math.isclose(res, np.max(np.abs(theta * T0_ - T0_ - p_ref / (2 * lam * DX))) / T0_,
                        rel_tol=1e-10)
    th0 = kernels.warm_start(w, f, contact, tau0, k, dt, power == "dissipated",
                             1 / (2 * lam * DX * T0_), 10.0, np.empty(n))
    p0 = m.solver.site_power(w, f, contact, tau0, k, dt, power)
    assert np.allclose(th0, np.clip(1 + p0 / (2 * lam * DX * T0_), 0.1, 10.0), rtol=1e-15,
                       atol=0)


def _dc(zr, vb, z0):
    r = m.slide(zr, DX, mat(1e-6), vbar=vb, indentation=z0, isothermal=False, strict=False)
    return r.converged, r.normal_force


@pytest.mark.parametrize("vb,Fb,rows", [(3.0, 5.0, range(20)), (10.0, 5.0, range(7))])
def test_thermal_force_jump_is_the_nearer_window_edge(vb, Fb, rows):
    """Brute force with displacement control only: the returned state of a thermal force
    jump lies at the edge of a window without self-consistent states (a state at most
    1e-5 h further toward the target is not self-consistent), the target force lies inside
    that window, and the self-consistent state at the window's far edge (found by geometric
    stepping and 60 bisections on the status) is not nearer to the target."""
    Z = m.self_affine_profiles(5000, DX, H_RMS, 0.7, 20, seed=1)[list(rows)]
    rs = m.slide(Z, DX, mat(1e-6), vbar=vb, Fbar=Fb, isothermal=False, strict=False)
    jumps = [(r, zr) for r, zr in zip(rs, Z) if r.status == m.Status.THERMAL_FORCE_JUMP]
    assert len(jumps) >= 2
    for r, zr in jumps:
        FN = r.normal_force / (1.0 + r.force_residual)
        side = 1.0 if r.normal_force < FN else -1.0  # direction of the target
        z_ret = r.indentation
        assert _dc(zr, vb, z_ret)[0]
        probes = [(j, _dc(zr, vb, z_ret + side * H_RMS * 10.0 ** -j)[0]) for j in range(5, 15)]
        inside = [j for j, ok in probes if not ok]
        assert inside  # an inconsistent state right next to it: a window edge
        # far edge: from inside the window step across it, then bisect on the status
        z_in = z_ret + side * H_RMS * 10.0 ** -inside[0]
        step, z_out = abs(z_in - z_ret), None
        while step < 10 * H_RMS:
            step *= 2.0
            if _dc(zr, vb, z_ret + side * step)[0]:
                z_out = z_ret + side * step
                break
            z_in = z_ret + side * step
        if z_out is None:
            continue  # no self-consistent state within 10 h beyond the window
        for _ in range(60):
            mid = 0.5 * (z_in + z_out)
            if _dc(zr, vb, mid)[0]:
                z_out = mid
            else:
                z_in = mid
        F_other = _dc(zr, vb, z_out)[1]
        assert (r.normal_force - FN) * (F_other - FN) < 0  # the target lies in the window
        assert abs(r.normal_force - FN) <= abs(F_other - FN) * (1 + 1e-9)


@pytest.mark.parametrize("U", [0.0, 1.0, 8.67, 40.0])
def test_phi_series_near_one(U):
    """τ/τ0 = φ(θ) of the result arrays: within 1e-5 of θ = 1 the series equals the
    log1p form of the exponential to 2 ulp; beyond, the exponential's own rounding
    (∝ the size of its argument, ~Ũ ulp) applies."""
    for d in (0.0, 1e-16, -3e-12, 1e-9, 4e-7, -9.99e-6, 1e-5, 2e-5, 0.1, -0.2):
        th = 1.0 + d
        dd = th - 1.0
        exact = math.exp(math.log1p(dd) - U * dd / th)
        tol = 4.5e-16 if abs(dd) <= 1e-5 else 2.3e-16 * (2.0 + U)
        assert abs(kernels._phi_near1(th, VL(U)) / exact - 1.0) <= tol


def test_regression_vanishing_newton_step_without_upper_bracket():
    """Regression (paper sweep, H = 0, v̄ = 10, F̄ = 0.5, realisation 2: 308 such solves hit
    the iteration limit): a huge thermal slope dF/dz0 made Newton's step vanish while no
    upper bracket existed, so z0 never moved. The search now expands upwards; the state
    converges (F(z0) is not monotone here: thermal softening lowers Σf as z0 grows)."""
    from mdrflash.surface import realisation_rng
    z = m.self_affine_profile(5000, DX, H_RMS, 0.0, rng=realisation_rng(1, 2))
    r = m.slide(z, DX, mat(1e-6), vbar=10.0, Fbar=0.5, isothermal=False, strict=False)
    assert r.converged and abs(r.force_residual) <= 1e-10 and r.residual <= 1e-12
    assert r.iterations < 60


def test_regression_window_edge_decided_at_rounding_level():
    """Regression (found by the paper sweep while the margin-guided edge search was
    written: H = 0.7, v̄ = 10^-0.4, F̄ = 3.15, realisation 27, and 31 more): the chosen
    window edge was self-consistent when found but not when evaluated again from another
    warm start (its margins are at rounding level), and the solve ended with "no
    self-consistent contact state". It now steps off the window and returns the flagged
    jump state."""
    from mdrflash.surface import realisation_rng
    z = m.self_affine_profile(5000, DX, H_RMS, 0.7, rng=realisation_rng(1, 27))
    vb = 0.398107170553  # the sweep's grid value, as written to its file
    r = m.slide(z, DX, mat(1e-6), vbar=vb, Fbar=3.1547867224, isothermal=False, strict=False)
    assert r.status == m.Status.THERMAL_FORCE_JUMP and abs(r.force_residual) <= 1e-3
    assert r.residual <= 1e-12
    dc = m.slide(z, DX, mat(1e-6), vbar=vb, indentation=r.indentation, isothermal=False)
    assert dc.converged and abs(dc.normal_force - r.normal_force) <= 1e-12 * r.normal_force
