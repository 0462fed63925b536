"""Tests of the plain-Python twin of the continuum scheme (mdrflash.reference_continuum).

Tiers: segment closed forms against an independent brute-force integration of the same ODE;
exact full contact against the §2 twin; invariants (energy identities, continuity and
monotonicity of Σf(z0), refinement invariance); the thermal site equations.
"""

import math

import numpy as np
import pytest

import mdrflash as m
from mdrflash import reference
from mdrflash import reference_continuum as rc

DX = 2e-6           # site spacing [m]
H_RMS = 1e-6        # RMS height [m]
KP = 4e6            # k' = 2G/(1-ν) at G = 1 MPa, ν = 1/2 [Pa]
TAU0 = 1e-2         # η0/G of the paper's material [s]
T0 = 300.0          # [K]


def profile(n=64, hurst=0.7, seed=5, dx=DX):
    return [float(v) for v in m.self_affine_profile(n, dx, H_RMS, hurst, seed=seed)]


def velocity(vbar, dx=DX):
    """v0 [m/s] with v̄ = v0 τ0/dx."""
    return vbar * dx / TAU0


# --------------------------------------------------------------------------------------
# 1. segment closed forms against brute force
# --------------------------------------------------------------------------------------

NSUB = 50_000


def brute_segment(d_a, D, dx, ell, w_a, enter_contact, kp, v0, nsub=NSUB):
    """March the material over ``nsub`` sub-steps ``h``: exact free relaxation per sub-step,
    contact at a sub-step end iff ``d >= w_free`` there (the site rule of §2 applied at
    spacing ``h``; its ``h -> 0`` limit is touchdown at the first zero of the gap and
    separation where ``d + ℓD`` reaches 0). Force density ``k'(w + ℓ w')`` and damper power
    ``k' ℓ v0 w'²`` by quadrature on the sub-steps; the free-part term of the paper model
    ``k' v0 (w_k² - w_{k+1}²)/2`` summed per free sub-step.
    """
    h = dx / nsub
    e = math.exp(-h / ell)
    e_mid = math.exp(-0.5 * h / ell)
    w = d_a if enter_contact else w_a
    c = bool(enter_contact)
    force = length = p_dis = p_pap = e_free = 0.0
    touchdown = separation = None
    for k in range(nsub):
        d1 = d_a + D * (k + 1) * h
        w_free = w * e
        c1 = d1 >= w_free
        if c and c1:                                 # contact sub-step, w = d at both ends
            slope = (d1 - w) / h
            q = kp * (0.5 * (w + d1) + ell * slope)
            force += q * h
            length += h
            p_dis += kp * ell * v0 * slope * slope * h
            p_pap += v0 * slope * q * h
            w = d1
        else:                                        # free relaxation over the sub-step
            if c and separation is None:
                separation = k * h
            if c1 and touchdown is None:
                touchdown = (k + 1) * h
            w_mid = w * e_mid                        # midpoint rule for k' ℓ v0 (w/ℓ)²
            p_dis += kp * v0 * w_mid * w_mid / ell * h
            de = 0.5 * kp * v0 * (w * w - w_free * w_free)
            e_free += de
            p_pap += de
            w = d1 if c1 else w_free
        c = c1
    return {"force": force, "contact_length": length, "w_end": w, "exit_contact": c,
            "p_dissipated": p_dis, "p_paper": p_pap, "e_free": e_free,
            "touchdown": touchdown, "separation": separation}


def _tangent_case():
    """Free material grazing a falling surface: gap minimum −1e-3 (touchdown, then
    separation a short way on)."""
    ell, D, w_a = 0.5, -1.0, 1.5
    s_min = ell * math.log(w_a / (-D * ell))
    d_a = -D * ell - D * s_min + 1e-3                # γ(s_min) = -ℓD - d_a - D s_min
    return (d_a, D, 1.0, ell, w_a, False)


# (d_a, D, dx, ell, w_a, enter_contact) -> expected (touchdown?, separation?, exit_contact)
NAMED = {
    "contact_full_rising": ((1.0, 0.5, 1.0, 0.3, 0.0, True), (False, False, True)),
    "contact_full_falling": ((1.0, -0.5, 1.0, 0.3, 0.0, True), (False, False, True)),
    "contact_flat": ((0.7, 0.0, 1.0, 1.0, 0.0, True), (False, False, True)),
    "contact_separation_inside": ((1.0, -0.8, 1.0, 0.5, 0.0, True), (False, True, False)),
    "contact_separation_at_0": ((0.2, -0.5, 1.0, 3.0, 0.0, True), (False, True, False)),
    "free_throughout": ((0.5, -0.2, 1.0, 1.0, 2.0, False), (False, False, False)),
    "touchdown_stays": ((0.5, 0.5, 1.0, 1.0, 1.0, False), (True, False, True)),
    "touchdown_flat": ((0.4, 0.0, 1.0, 0.5, 1.0, False), (True, False, True)),
    "touchdown_then_separation": ((1.0, -1.5, 1.0, 0.2, 2.0, False), (True, True, False)),
    "touchdown_grazing": (_tangent_case(), (True, True, False)),
    "undeformed_touchdown": ((-0.3, 1.0, 1.0, 0.5, 0.0, False), (True, False, True)),
    "undeformed_no_contact": ((-0.3, -0.2, 1.0, 0.5, 0.0, False), (False, False, False)),
    "free_enters_on_surface": ((0.5, 0.3, 1.0, 0.7, 0.5, False), (True, False, True)),
}


def _random_cases(count, seed):
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(count):
        ell = float(np.exp(rng.uniform(np.log(0.05), np.log(10.0))))
        D = float(rng.uniform(-3.0, 3.0))
        if rng.uniform() < 0.5:
            d_a = float(rng.uniform(0.0, 2.0))
            cases.append((d_a, D, 1.0, ell, 0.0, True))
        else:
            d_a = float(rng.uniform(-1.0, 2.0))
            w_a = max(d_a, 0.0) + float(rng.uniform(0.0, 1.5))
            cases.append((d_a, D, 1.0, ell, w_a, False))
    return cases


def _compare_with_brute(case, kp=2.0, v0=1.5):
    d_a, D, dx, ell, w_a, enter = case
    a = rc.segment(d_a, D, dx, ell, w_a, enter, kp, v0)
    b = brute_segment(d_a, D, dx, ell, w_a, enter, kp, v0)
    h = dx / NSUB
    d_max = max(abs(d_a), abs(d_a + D * dx))
    w_max = max(d_max, w_a, ell * abs(D))
    slope = abs(D) + w_max / ell                          # bound on |w'| and |d'|
    q_max = kp * (d_max + ell * abs(D))                   # bound on the force density
    pow_max = kp * v0 * (ell * D * D + abs(D) * (d_max + ell * abs(D)) + w_max * slope)
    # a touchdown or separation is located to one sub-step; each costs O(h × density)
    tol = {"contact_length": 3 * h, "force": 3 * h * q_max + 3 * h * kp * slope * dx,
           "w_end": 3 * h * slope, "p_dissipated": 6 * h * pow_max,
           "p_paper": 6 * h * pow_max, "e_free": 6 * h * pow_max}
    for key, t in tol.items():
        assert abs(a[key] - b[key]) <= t, (key, a[key], b[key], t)
    for key in ("touchdown", "separation"):
        assert (a[key] is None) == (b[key] is None), (key, a[key], b[key])
        if a[key] is not None:
            assert abs(a[key] - b[key]) <= 3 * h, (key, a[key], b[key])
    near_end = any(x is not None and abs(x - dx) <= 3 * h
                   for x in (a["touchdown"], a["separation"]))
    if not near_end:
        assert a["exit_contact"] == b["exit_contact"]
    return a


@pytest.mark.parametrize("name", sorted(NAMED))
def test_segment_named_cases_against_brute_force(name):
    case, (td, sep, exit_c) = NAMED[name]
    a = _compare_with_brute(case)
    assert (a["touchdown"] is not None, a["separation"] is not None, a["exit_contact"]) == \
        (td, sep, exit_c)


@pytest.mark.parametrize("case", _random_cases(14, seed=20240))
def test_segment_random_cases_against_brute_force(case):
    _compare_with_brute(case)


def test_segment_closed_forms_exact_cases():
    kp, v0 = 3.0, 0.7
    # full contact: trapezoid force, k'ℓ v0 D² dx dissipation, paper = v0 D f
    r = rc.segment(1.0, 0.5, 2.0, 0.4, 0.0, True, kp, v0)
    f = kp * ((1.0 + 2.0) / 2 + 0.4 * 0.5) * 2.0
    assert r["force"] == pytest.approx(f, rel=1e-15)
    assert r["p_dissipated"] == pytest.approx(kp * 0.4 * v0 * 0.25 * 2.0, rel=1e-15)
    assert r["p_paper"] == pytest.approx(v0 * 0.5 * f, rel=1e-15)
    assert r["w_end"] == pytest.approx(2.0, rel=1e-15)
    # separation inside: s = (d_a + ℓD)/(-D), force k'(d_a + ℓD)²/(2(-D))
    r = rc.segment(1.0, -0.8, 1.0, 0.5, 0.0, True, kp, v0)
    q = 1.0 - 0.4
    assert r["separation"] == pytest.approx(q / 0.8, rel=1e-15)
    assert r["force"] == pytest.approx(kp * q * q / 1.6, rel=1e-15)
    w_end = 0.4 * math.exp(-(1.0 - q / 0.8) / 0.5)
    assert r["w_end"] == pytest.approx(w_end, rel=1e-15)
    assert r["e_free"] == pytest.approx(0.5 * kp * v0 * (0.16 - w_end ** 2), rel=1e-14)
    # D = 0 touchdown at s = ℓ ln(w_a/d_a)
    r = rc.segment(0.4, 0.0, 1.0, 0.5, 1.0, False, kp, v0)
    assert r["touchdown"] == pytest.approx(0.5 * math.log(2.5), rel=1e-14)
    assert r["force"] == pytest.approx(kp * 0.4 * (1.0 - 0.5 * math.log(2.5)), rel=1e-14)


def test_segment_rejects_bad_input():
    with pytest.raises(m.ParameterError, match="ell"):
        rc.segment(1.0, 0.0, 1.0, 0.0, 0.0, True, 1.0, 1.0)
    with pytest.raises(m.ParameterError, match="w_a"):
        rc.segment(1.0, 0.0, 1.0, 1.0, -1e-3, False, 1.0, 1.0)
    with pytest.raises(m.ParameterError, match="dx"):
        rc.segment(1.0, 0.0, -1.0, 1.0, 0.0, True, 1.0, 1.0)


# --------------------------------------------------------------------------------------
# 2. full contact equals the §2 trapezoidal formula
# --------------------------------------------------------------------------------------

def continuum_full_contact_z0(z, dx, ell):
    """Smallest z0 with d_i + ℓ D_i >= 0 on every falling segment (continuum full contact)."""
    n = len(z)
    return max(-z[i] - ell * min(0.0, (z[i] - z[(i + 1) % n]) / dx) for i in range(n))


@pytest.mark.parametrize("hurst", [0.7, -0.5])
@pytest.mark.parametrize("vbar", [0.1, 1.0, 10.0])
def test_full_contact_equals_paper_scheme(hurst, vbar):
    z = profile(96, hurst, seed=7)
    ell = vbar * DX                                   # ℓ = τ v0 = v̄ dx
    v0 = velocity(vbar)
    z0 = continuum_full_contact_z0(z, DX, ell) + 0.1 * H_RMS
    st = rc.steady_state(z, DX, z0, ell, KP, v0)
    assert all(st["contact"])
    assert all(abs(L - DX) <= 1e-15 * DX for L in st["L"])
    k = KP * DX
    w, f, contact, _ = reference.steady_state(z, z0, math.exp(-1.0 / vbar), vbar, k)
    assert all(contact)
    fmax = max(f)
    assert max(abs(a - b) for a, b in zip(st["f"], f)) <= 1e-12 * fmax
    assert max(abs(a - b) for a, b in zip(st["w"], w)) <= 1e-12 * max(w)
    n = len(z)
    Fx = sum(f[i] * (z[i] - z[(i + 1) % n]) / DX for i in range(n))
    assert abs(st["Fx"] - Fx) <= 1e-12 * abs(Fx)
    assert abs(st["mu"] - Fx / sum(f)) <= 1e-12 * abs(Fx / sum(f))
    # Eq. 49 in the continuum: the ℓD terms cancel round the ring
    assert st["F"] == pytest.approx(k * n * z0, rel=1e-12)
    assert st["E_free"] == 0.0


def test_continuum_full_contact_needs_more_indentation_than_paper():
    """§2 is in full contact for d_i >= e^{-dt/τ} d_{i+1}, the continuum only for
    d_i >= d_{i+1}/(1 + dt/τ): between the two thresholds §2 says full contact, the
    continuum has a separation."""
    vbar = 1.0
    z = profile(96, 0.7, seed=7)
    ell = vbar * DX
    e = math.exp(-1.0 / vbar)
    n = len(z)
    z0_paper = max(e * z[(i + 1) % n] - z[i] for i in range(n)) / (1.0 - e)
    z0_cont = continuum_full_contact_z0(z, DX, ell)
    assert z0_paper < z0_cont
    z0 = 0.5 * (z0_paper + z0_cont)
    _, _, contact, _ = reference.steady_state(z, z0, e, vbar, KP * DX)
    assert all(contact)
    st = rc.steady_state(z, DX, z0, ell, KP, velocity(vbar))
    assert st["contact_length"] < n * DX * (1 - 1e-6)
    assert st["E_free"] > 0.0


# --------------------------------------------------------------------------------------
# 3. energy identities in partial contact
# --------------------------------------------------------------------------------------

def assert_identities(st, v0, tol=1e-12):
    FxV = st["Fx"] * v0
    assert FxV > 0.0
    assert abs(st["P_dissipated"] - FxV) <= tol * FxV
    scale = FxV + st["E_free"] + sum(abs(p) for p in st["p_paper"])
    assert abs(st["P_paper"] - (FxV + st["E_free"])) <= tol * scale
    assert all(p >= 0.0 for p in st["p_dissipated"])
    assert all(e >= 0.0 for e in st["e_free"])


@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
@pytest.mark.parametrize("vbar", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("z0_over_h", [-1.0, 0.0, 1.0])
def test_energy_identities_partial_contact(hurst, vbar, z0_over_h):
    z = profile(128, hurst, seed=3)
    v0 = velocity(vbar)
    st = rc.steady_state(z, DX, z0_over_h * H_RMS, vbar * DX, KP, v0)
    assert 0.0 < st["contact_length"] < len(z) * DX
    assert st["E_free"] > 0.0
    assert st["P_paper"] > st["P_dissipated"]
    assert_identities(st, v0)


def test_energy_identities_with_per_segment_ell():
    z = profile(128, 0.7, seed=9)
    rng = np.random.default_rng(4)
    ells = [float(x) for x in DX * np.exp(rng.uniform(np.log(0.05), np.log(20.0), len(z)))]
    v0 = velocity(1.0)
    st = rc.steady_state(z, DX, 0.0, ells, KP, v0)
    assert 0.0 < st["contact_length"] < len(z) * DX
    assert_identities(st, v0)


def test_no_contact_is_all_zero():
    z = profile(32, 0.7, seed=1)
    st = rc.steady_state(z, DX, -max(z), DX, KP, velocity(1.0))
    assert st["F"] == 0.0 and st["Fx"] == 0.0 and st["n_contact"] == 0
    assert st["contact_length"] == 0.0 and st["E_free"] == 0.0
    assert all(w == 0.0 for w in st["w"])
    assert math.isnan(st["mu"])


# --------------------------------------------------------------------------------------
# 4. Σf(z0) is continuous and non-decreasing
# --------------------------------------------------------------------------------------

def largest_step(total, a, b, halvings=45):
    """Bisect ``[a, b]`` keeping the half with the larger rise of the non-decreasing
    ``total``; a jump survives every halving, a continuous rise shrinks to rounding."""
    Fa, Fb = total(a), total(b)
    for _ in range(halvings):
        c = 0.5 * (a + b)
        Fc = total(c)
        if Fc - Fa >= Fb - Fc:
            b, Fb = c, Fc
        else:
            a, Fa = c, Fc
    return Fb - Fa


def _sample_and_bisect(total, z0s, Fscale):
    F = [total(x) for x in z0s]
    drops = [F[j] - F[j + 1] for j in range(len(F) - 1)]
    assert max(drops) <= 1e-14 * Fscale                # non-decreasing on the grid
    rises = sorted(range(len(F) - 1), key=lambda j: F[j + 1] - F[j], reverse=True)[:4]
    return max(largest_step(total, z0s[j], z0s[j + 1]) for j in rises)


@pytest.mark.parametrize("hurst", [0.7, -0.5])
@pytest.mark.parametrize("vbar", [0.1, 1.0])
def test_total_force_continuous_and_monotone(hurst, vbar):
    z = profile(64, hurst, seed=13)
    ell = vbar * DX
    v0 = velocity(vbar)
    lo = -max(z)
    hi = continuum_full_contact_z0(z, DX, ell) + 0.1 * H_RMS
    z0s = [lo + (hi - lo) * j / 80 for j in range(81)]
    Fscale = KP * DX * len(z) * H_RMS

    def total(x):
        return rc.steady_state(z, DX, x, ell, KP, v0)["F"]

    assert largest_step(total, z0s[0], z0s[1]) >= 0.0
    assert _sample_and_bisect(total, z0s, Fscale) <= 1e-12 * Fscale


def test_bisection_finds_the_jumps_of_the_paper_scheme():
    """Positive control of the continuity test: §2's Σf(z0) jumps at small v̄ (:doc:`/model/chain`)."""
    vbar = 0.1
    z = profile(64, 0.7, seed=13)
    e = math.exp(-1.0 / vbar)
    k = KP * DX
    lo = -max(z)
    hi = continuum_full_contact_z0(z, DX, vbar * DX) + 0.1 * H_RMS
    z0s = [lo + (hi - lo) * j / 80 for j in range(81)]
    Fscale = k * len(z) * H_RMS

    def total(x):
        return sum(reference.steady_state(z, x, e, vbar, k)[1])

    assert _sample_and_bisect(total, z0s, Fscale) > 1e-4 * Fscale


# --------------------------------------------------------------------------------------
# 5. refinement invariance
# --------------------------------------------------------------------------------------

def resample(z, r):
    """The same piecewise-linear profile sampled at dx/r."""
    n = len(z)
    return [z[i] + (z[(i + 1) % n] - z[i]) * j / r for i in range(n) for j in range(r)]


@pytest.mark.parametrize("hurst,vbar,Fbar", [(0.7, 0.1, 0.5), (-0.5, 0.1, 5.0),
                                             (0.7, 1.0, 5.0)])
def test_refinement_invariance(hurst, vbar, Fbar):
    z = profile(48, hurst, seed=21)
    ell = vbar * DX                   # ℓ = τ v0, fixed physical length
    v0 = velocity(vbar)
    FN = Fbar * KP * DX * H_RMS       # F̄ = F_N/(k h) at the coarse dx
    ref = None
    for r in (1, 2, 4):
        z0, st = rc.solve_force(resample(z, r), DX / r, ell, KP, v0, FN)
        assert abs(st["F"] - FN) <= 1e-12 * FN
        got = (z0, st["mu"], st["contact_length"], st["E_free"])
        if ref is None:
            ref = got
            assert 0.0 < st["contact_length"] < len(z) * DX
            continue
        assert abs(got[0] - ref[0]) <= 1e-9 * H_RMS
        assert abs(got[1] - ref[1]) <= 1e-9 * ref[1]
        assert abs(got[2] - ref[2]) <= 1e-9 * ref[2]
        assert abs(got[3] - ref[3]) <= 1e-9 * ref[3]


@pytest.mark.parametrize("hurst,vbar,Fbar", [(0.7, 0.1, 0.5), (0.7, 1.0, 5.0)])
def test_paper_scheme_converges_to_continuum(hurst, vbar, Fbar):
    """:doc:`/model/continuum`: the §2 scheme on the resampled profile tends to the continuum state."""
    z = profile(48, hurst, seed=21)
    ell = vbar * DX
    FN = Fbar * KP * DX * H_RMS
    _, st = rc.solve_force(z, DX, ell, KP, velocity(vbar), FN)
    errors = []
    for r in (1, 2, 4, 8):
        zr, dx = resample(z, r), DX / r
        _, F, Fx, _ = reference.solve_force(zr, dx, math.exp(-dx / ell), ell / dx, KP * dx, FN,
                                            rtol=1e-12)
        errors.append(abs(Fx / F / st["mu"] - 1.0))
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 0.01, errors


def test_solve_force_meets_target_and_rejects_bad_force():
    z = profile(64, 0.7, seed=2)
    FN = 0.5 * KP * DX * H_RMS
    z0, st = rc.solve_force(z, DX, 0.1 * DX, KP, velocity(0.1), FN)
    assert abs(st["F"] - FN) <= 1e-12 * FN
    assert abs(rc.steady_state(z, DX, z0, 0.1 * DX, KP, velocity(0.1))["F"] - FN) <= 1e-12 * FN
    with pytest.raises(m.ParameterError, match="FN"):
        rc.solve_force(z, DX, 0.1 * DX, KP, velocity(0.1), 0.0)
