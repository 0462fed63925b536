"""Thermal states of the continuum scheme with pointwise temperatures
(:doc:`/model/continuum-thermal`, :mod:`mdrflash.kernels_pointwise`).

Tiers: the compiled pass against its independent plain-Python twin
(:mod:`mdrflash.reference_pointwise`: ODE integration, brentq roots) on every site array;
refinement invariance of coupled states (the flash temperature belongs to the surface, not
to the grid); exact identities (the flash temperature is the hottest contact part's slope
law, computed here; the energy balance; the mean temperature); limits (λ* → ∞ is the
isothermal state; the free clock against quadrature); the partition of free heat; the
branch rule at a constructed middle-branch contact and a runaway contact.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import mdrflash as m
from mdrflash import kernels_pointwise as KP, pointwise_law as PL, reference_pointwise as rp
from conftest import DX, H_RMS

KPRIME = 4e6   # k/dx of G = 1 MPa, ν = 1/2 [Pa]
TAU0 = 1e-2    # η0/G [s]


def mat(lam, **kw):
    return m.Material(1e6, 1e4, lambda_star=lam, **kw)


def resample(z, r):
    """The piecewise-linear profile through ``z`` sampled at ``dx/r`` (periodic)."""
    n = z.size
    return np.interp(np.arange(n * r) / r, np.arange(n + 1), np.append(z, z[0]))


def _cmp(a, b, scale):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert np.array_equal(np.isfinite(a), np.isfinite(b)), np.flatnonzero(
        np.isfinite(a) != np.isfinite(b))
    both = np.isfinite(a)
    return float(np.max(np.abs(a[both] - b[both]), initial=0.0)) / scale


# (H, seed, v̄, λ* [W/(m K)], power): weak to strong heating (ΔT_flash 18-3400 K), grazing
# with the paper power, middle-branch jumps
TWIN_CASES = [(0.7, 5, 1.0, 1e-7, "dissipated"), (0.7, 5, 1.0, 1e-7, "paper"),
              (-0.5, 3, 0.1, 1e-8, "dissipated"), (-0.5, 3, 0.1, 1e-7, "paper"),
              (0.0, 2, 10.0, 3e-7, "dissipated"), (0.0, 2, 10.0, 3e-7, "paper"),
              (2.0, 1, 0.3, 2e-8, "dissipated")]


@pytest.mark.parametrize("hurst,seed,vbar,lam,power", TWIN_CASES)
def test_pass_matches_the_twin(hurst, seed, vbar, lam, power):
    """At a fixed indentation, every site array of the compiled pass (forces, deflections,
    contact parts, heat, segment-mean, contact and free temperatures, jumps, grazing) equals
    the twin's to 1e-9 of its scale (the twin's ODE tolerance is 1e-12)."""
    z = m.self_affine_profile(64, DX, H_RMS, hurst, seed=seed)
    mt = mat(lam)
    z0 = -z.max() + 0.6 * H_RMS
    r = m.slide(z, DX, mt, vbar=vbar, indentation=z0, isothermal=False, scheme="continuum",
                power=power)
    # (the admissible range: where the viscosity falls with T, θ < Ũ: pointwise_law.admissible)
    s = rp.thermal_state(list(z), DX, z0, TAU0, r.velocity, KPRIME,
                         PL.admissible(mt.viscosity_law_tuple()), mt.T0, lam, lam, power)
    assert r.status == m.Status.CONVERGED and s["status"] == "ok"
    assert _cmp(r.f, s["f"], np.max(np.abs(s["f"]))) <= 1e-9
    assert _cmp(r.w, s["w"], H_RMS) <= 1e-9
    assert _cmp(r.contact_measure, s["L"], DX) <= 1e-9
    assert _cmp(r.contact_part, s["part"], DX) <= 1e-9
    assert _cmp(r.p, s["p_contact"] + s["p_free"], np.max(np.abs(r.p))) <= 1e-9
    assert _cmp(r.contact_heat, s["p_contact"], np.max(np.abs(r.p))) <= 1e-9
    assert _cmp(r.T, s["T"], mt.T0) <= 1e-9
    assert _cmp(r.T_contact, s["T_contact"], mt.T0) <= 1e-9
    assert _cmp(r.T_free, s["T_free"], mt.T0) <= 1e-9
    assert _cmp(r.grazing_length, s["graze"], DX) <= 1e-9
    assert np.array_equal(r.free_jump, s["jump"])
    assert np.array_equal(r.contact, s["contact"])
    assert abs(r.dT_flash - s["dT_flash"]) <= 1e-9 * mt.T0
    assert abs(r.dT_mean - s["dT_mean"]) <= 1e-9 * mt.T0


REFINE_CASES = [(-0.5, 0.1, 50.0, 1e-7), (-0.5, 1.0, 5.0, 1e-6), (0.7, 1.0, 5.0, 1e-7),
                (0.7, 10.0, 0.5, 3e-7), (2.0, 3.0, 0.5, 1e-11)]


@pytest.mark.parametrize("power", ["dissipated", "paper"])
@pytest.mark.parametrize("hurst,vbar,Fbar,lam", REFINE_CASES)
def test_coupled_states_are_refinement_invariant(hurst, vbar, Fbar, lam, power):
    """The same profile resampled linearly at dx/2 and dx/4 (same v0, G, η, F_N; k scales
    with dx) is the same coupled state: μ, the contact length, ΔT_flash and ΔT_mean to 1e-8
    (the first two were all the earlier per-segment rule kept: 30-60 % off at r = 1, PHYSICS
    §8), with strong heating (ΔT_flash up to several hundred K)."""
    z = m.self_affine_profile(2048, DX, H_RMS, hurst, seed=1)
    mt = mat(lam)
    base = m.slide(z, DX, mt, vbar=vbar, Fbar=Fbar, isothermal=False, scheme="continuum",
                   power=power)
    assert base.converged and base.dT_flash > 1.0
    for r in (2, 4):
        c = m.slide(resample(z, r), DX / r, mt, velocity=base.velocity,
                    normal_force=base.normal_force, isothermal=False, scheme="continuum",
                    power=power)
        assert c.converged
        for name in ("mu", "contact_length", "dT_flash", "dT_mean"):
            a, b = getattr(c, name), getattr(base, name)
            assert abs(a - b) <= 1e-8 * abs(b), (name, r, a, b)


def _contact_theta(b, vl):
    """θ with θ - 1 = b φ(θ) (the slope law of a contact part), by brentq."""
    def g(th):
        return th - 1.0 - b * float(PL._phi_np(th, vl))
    return brentq(g, 1.0, 1.0 + b + 1.0, xtol=1e-15, rtol=1e-15)


@pytest.mark.parametrize("hurst,vbar,Fbar,lam", REFINE_CASES)
def test_flash_is_the_hottest_contact_parts_slope_law(hurst, vbar, Fbar, lam):
    """With the dissipated power and one conductance: ΔT_flash is the largest
    ``θc - 1 = K Δ² t0 φ(θc)`` over the segments with a contact part (the root taken here),
    every contact part is at its own slope's θc, the energy balance holds to rounding and
    ΔT_mean = F_x v0/(2 λ* L)."""
    z = m.self_affine_profile(2048, DX, H_RMS, hurst, seed=1)
    mt = mat(lam)
    r = m.slide(z, DX, mt, vbar=vbar, Fbar=Fbar, isothermal=False, scheme="continuum",
                power="dissipated")
    dt = DX / r.velocity
    K = mt.stiffness(DX) / (dt * 2 * lam * DX * mt.T0)
    D = z - np.roll(z, -1)
    vl = mt.viscosity_law_tuple()
    has = r.contact_measure > 0
    th = np.array([_contact_theta(K * D[i] ** 2 * vbar, vl) for i in np.flatnonzero(has)])
    assert np.max(np.abs(r.T_contact[has] / mt.T0 - th)) <= 1e-12
    assert abs(r.dT_flash - mt.T0 * (th.max() - 1.0)) <= 1e-12 * mt.T0
    assert abs(r.energy_residual) <= 1e-12
    L = z.size * DX
    assert r.dT_mean == pytest.approx(r.tangential_force * r.velocity / (2 * lam * L),
                                      rel=1e-12)


def test_infinite_conductivity_is_the_isothermal_state():
    z = m.self_affine_profile(1024, DX, H_RMS, 0.7, seed=3)
    kw = dict(vbar=1.0, Fbar=5.0, scheme="continuum")
    iso = m.slide(z, DX, mat(1e-6), **kw)
    hot = m.slide(z, DX, mat(1e12), isothermal=False, **kw)
    for name in ("mu", "indentation", "contact_length"):
        a, b = getattr(hot, name), getattr(iso, name)
        assert abs(a - b) <= 1e-12 * abs(b), name
    assert np.max(np.abs(hot.f - iso.f)) <= 1e-12 * np.max(iso.f)


@pytest.mark.parametrize("vl", [mat(1e-6).viscosity_law_tuple(),
                                mat(1e-6, activation=141.0).viscosity_law_tuple(),
                                mat(1e-6, viscosity_law="wlf", wlf_c1=8.86, wlf_c2=101.6,
                                    T_ref=250.0).viscosity_law_tuple()])
def test_free_clock_against_quadrature(vl):
    """The tabulated free clock Ψ (series below δ_s, Chebyshev panels above) equals
    ``ln δ + φ + ∫ (φ - 1)/x dx`` by adaptive quadrature to 1e-13 over δ in [1e-9, δ_hi],
    δ_hi the top of the law's admissible range (φ falling with θ), in the compiled and the
    NumPy evaluation."""
    law, cheb = PL.law_arrays(vl)
    top = 0.999 * (law[4] - 1.0)
    for d in np.exp(np.linspace(math.log(1e-9), math.log(top), 31)):
        ref = PL.psi_reference(d, vl)
        assert abs(PL.psi(d, law, cheb) - ref) <= 1e-13 * max(1.0, abs(ref))
        assert abs(KP.psi(d, law, cheb) - ref) <= 1e-13 * max(1.0, abs(ref))


def test_folds_of_the_activation_law():
    """The free equation's folds at θ = [1 + Ũ ± sqrt((1 + Ũ)² - 8Ũ)]/4 (Ũ = 8.67: 1.189 and
    3.646, the numbers PHYSICS.md §8 quotes)."""
    U = 8.67
    d1, d2 = PL.folds(mat(1e-6, activation=U).viscosity_law_tuple())
    root = math.sqrt((1 + U) ** 2 - 8 * U)
    assert 1 + d1 == pytest.approx((1 + U - root) / 4, rel=1e-12)
    assert 1 + d2 == pytest.approx((1 + U + root) / 4, rel=1e-12)
    assert 300 * d1 == pytest.approx(56.7, abs=0.05) and 300 * d2 == pytest.approx(793.8, abs=0.05)
    assert PL.folds(mat(1e-6, activation=5.0).viscosity_law_tuple()) is None  # Ũ < 3 + 2√2


def _one_contact(theta_c, vbar=1.0, lam=1e-7):
    """A profile of n = 64 with one peak whose steep flank (a rise where the material meets
    it: it moves to decreasing index) has the contact temperature ``theta_c`` (dissipated
    power), and a gentle far side."""
    mt = mat(lam)
    dt = DX / (vbar * DX / TAU0)
    K = mt.stiffness(DX) / (dt * 2 * lam * DX * mt.T0)
    vl = mt.viscosity_law_tuple()
    D = math.sqrt((theta_c - 1.0) / (K * vbar * float(PL._phi_np(theta_c, vl))))
    n = 64
    z = np.zeros(n)
    z[10:20] = np.linspace(0, 9 * 0.2 * D, 10)           # a gentle rise
    z[20:26] = z[19] - D * np.arange(1, 7)              # the steep fall at slope Δ = -D
    z[26:] = np.linspace(z[25], 0, n - 26)
    return z - z.mean(), mt, vbar


def test_a_middle_branch_contact_starts_its_free_part_on_the_lower_root():
    """A contact part between the folds (1.189 < θc < 3.646: the peak's gentle side here,
    its steep flank at θc = 2): its free part cannot start at θc (the middle root), it starts
    on the lower root at the same deflection, and the state reports the jump there; the twin
    agrees."""
    z, mt, vbar = _one_contact(2.0)
    z0 = -z.max() + 0.3 * (z.max() - z[25])
    r = m.slide(z, DX, mt, vbar=vbar, indentation=z0, isothermal=False, scheme="continuum",
                power="dissipated")
    j = np.flatnonzero(r.free_jump)
    assert j.size >= 1
    i = int(j[0])
    # it leaves a contact part at a middle-branch temperature (between the folds)
    assert 1.18896 * mt.T0 < r.T_contact[i] < 3.64604 * mt.T0
    # the free part starts below the first fold, hotter than T0
    assert mt.T0 < r.T_free[i] < 1.1890 * mt.T0
    s = rp.thermal_state(list(z), DX, z0, TAU0, r.velocity, KPRIME, mt.viscosity_law_tuple(),
                         mt.T0, mt.lambda_star, mt.lambda_star, "dissipated")
    assert np.array_equal(r.free_jump, s["jump"])
    assert r.T_free[i] == pytest.approx(s["T_free"][i], rel=1e-10)
    assert r.free_jumps == int(np.sum(r.free_jump))


def test_a_runaway_contact_is_a_status_not_a_number():
    """A contact part whose slope law has no root below θ_hi (thermal runaway): the solve
    says so (no_temperature, the segment), with NaN observables."""
    z = m.self_affine_profile(256, DX, H_RMS, -0.5, seed=2)
    mt = mat(1e-10)
    r = m.slide(z, DX, mt, vbar=10.0, Fbar=5.0, isothermal=False, scheme="continuum",
                power="dissipated", strict=False)
    assert r.status == m.Status.NO_TEMPERATURE and r.status_site >= 0
    assert np.isnan(r.mu) and np.isnan(r.dT_flash)
    with pytest.raises(m.ConvergenceError, match="temperature"):
        m.slide(z, DX, mt, vbar=10.0, Fbar=5.0, isothermal=False, scheme="continuum",
                power="dissipated")


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_free_heat_meets_no_interface(scheme):
    """Parallel partition: heat released in free material conducts into the elastomer alone.
    Paper scheme: a free site obeys ``T - T0 = p/(2 dx λ_e)``; continuum: the free parts'
    temperatures are those of λ_e (the twin with λ_f = λ_e). ``λ_rigid = inf`` (contacts at
    T0) leaves that free heating untouched: the same free-site law, a positive flash."""
    z = m.self_affine_profile(256 if scheme == "paper" else 64, DX, H_RMS, 0.7, seed=4)
    le = 1e-6
    for lr in (3e-6, math.inf):
        mt = m.Material(1e6, 1e4, lambda_elastomer=le, lambda_rigid=lr, partition="parallel")
        r = m.slide(z, DX, mt, vbar=1.0, Fbar=5.0, isothermal=False, scheme=scheme,
                    power="dissipated")
        assert r.converged and r.dT_flash > 0.0
        if scheme == "paper":
            free = ~r.contact
            dT = r.T[free] - mt.T0
            assert np.max(np.abs(dT - r.p[free] / (2 * DX * le))) <= 1e-10 * np.max(dT)
        else:
            s = rp.thermal_state(list(z), DX, r.indentation, TAU0, r.velocity, KPRIME,
                                 mt.viscosity_law_tuple(), mt.T0, le + lr, le, "dissipated")
            assert _cmp(r.T_free, s["T_free"], mt.T0) <= 1e-9
            assert _cmp(r.T, s["T"], mt.T0) <= 1e-9
            if math.isinf(lr):
                has = np.isfinite(r.T_contact)
                assert np.all(r.T_contact[has] == mt.T0)


def test_isothermal_states_have_pointwise_temperatures():
    """Isothermal continuum states (viscosity at η0) evaluate their temperatures pointwise
    too: the same refinement invariance of ΔT_flash and ΔT_mean, and the mechanics of the
    isothermal kernels bit for bit."""
    z = m.self_affine_profile(1024, DX, H_RMS, -0.5, seed=1)
    mt = mat(1e-7)
    base = m.slide(z, DX, mt, vbar=0.1, Fbar=50.0, scheme="continuum", power="dissipated")
    plain = m.slide(z, DX, mat(None), vbar=0.1, Fbar=50.0, scheme="continuum",
                    power="dissipated")
    assert (base.mu, base.indentation) == (plain.mu, plain.indentation)
    for r in (2, 4):
        c = m.slide(resample(z, r), DX / r, mt, velocity=base.velocity,
                    normal_force=base.normal_force, scheme="continuum", power="dissipated")
        assert abs(c.dT_flash - base.dT_flash) <= 1e-9 * base.dT_flash
        assert abs(c.dT_mean - base.dT_mean) <= 1e-9 * base.dT_mean


def test_a_state_where_the_force_falls_with_the_indentation_is_flagged(monkeypatch):
    """Force control meets the target on a branch with dF_N/dz0 < 0 (the unstable middle
    branch of a fold of Σf(z0)): the state is returned with status unstable_branch, not
    converged. The search itself (its Python body) on a constructed S-shaped Σf(z0) whose
    middle root is where it starts; the same search on the increasing branch converges.
    (No coupled state of the paper's set-up has shown such a fold: 768 solves over H = -1 .. 2,
    v̄ = 0.1 .. 10, F̄ = 0.5 .. 50, both powers, every one converged or a runaway.)"""
    FN = 1.0
    c = 0.3e-6

    def fake_pass(z, slope, z0, m_, k, t0, Kc, Kf, paper, law, cheb, seg, out, store):
        x = (z0 - c) / 1e-7
        return FN * (1.0 + x ** 3 - 0.5 * x), FN * (3 * x * x - 0.5) / 1e-7, 0.0, 0.0, 1.0, \
            KP.ST_OK, -1, 0, 0

    monkeypatch.setattr(KP, "pointwise_pass", fake_pass)
    z = np.array([1e-6, 0.0, -1e-6, 0.0])
    args = (z, z, 0, 1.0, 1.0, np.zeros(4), 0.0, False, None, None, None, FN)
    res = KP.solve_force_pointwise.py_func(*args, c, 1e-10, 50, None)
    assert res[7] == int(m.Status.UNSTABLE_BRANCH) and res[2] < 0.0 and res[0] == c
    res = KP.solve_force_pointwise.py_func(*args, c + 1.5e-7, 1e-10, 50, None)
    assert res[7] == int(m.Status.CONVERGED) and res[2] > 0.0
    assert abs(res[1] - FN) <= 1e-10
    assert m.Status(int(m.Status.UNSTABLE_BRANCH)).label == "unstable_branch"
    assert not m.usable(m.Status.UNSTABLE_BRANCH, 0.0)


def test_cli_json_carries_the_segments_temperatures(tmp_path, capsys):
    """``mdrflash slide --scheme continuum --json --sites``: the per-segment temperatures of
    the result (T, T_contact, T_free) and the hottest segment, the same numbers as slide's;
    the saved state carries them too."""
    import json
    from mdrflash.cli import main
    z = m.self_affine_profile(256, DX, H_RMS, 0.7, seed=2)
    np.save(tmp_path / "z.npy", z)
    state = tmp_path / "s.npz"
    assert main(["slide", "--profile", str(tmp_path / "z.npy"), "--dx", str(DX),
                 "--shear-modulus", "1e6", "--viscosity", "1e4", "--vbar", "1", "--Fbar", "5",
                 "--lambda-star", "1e-7", "--scheme", "continuum", "--power", "dissipated",
                 "--json", "--sites", "--save", str(state)]) in (0, None)
    d = json.loads(capsys.readouterr().out)
    r = m.slide(z, DX, mat(1e-7), vbar=1.0, Fbar=5.0, isothermal=False, scheme="continuum",
                power="dissipated")
    tc = np.array([np.nan if v is None else v for v in d["segments"]["T_contact"]])
    assert np.array_equal(tc, r.T_contact, equal_nan=True)
    assert d["hottest_segment"] == int(np.nanargmax(np.fmax(r.T_contact, r.T_free)))
    assert d["dT_flash"] == pytest.approx(r.dT_flash, rel=1e-14)
    back = m.load_state(state)
    assert np.array_equal(back.T_free, r.T_free, equal_nan=True)
    assert np.array_equal(back.free_jump, r.free_jump)
