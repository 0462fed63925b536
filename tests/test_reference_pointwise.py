"""Tests of the plain-Python twin of the pointwise thermal continuum scheme
(mdrflash.reference_pointwise, docs/model/continuum-thermal.md).

Tiers: the isothermal limit against reference_continuum; the law's folds; exact identities
(energy balance, flash and mean temperature with one conductance, the free-part heat and
its integral of T - T0); the free trajectory against the free clock Ψ (a different
integration of the same equation); linear refinement at fixed z0 and under force control;
constructed single-contact cases for the three branches of the free equation (continuous,
middle-branch jump, upper branch with its fold drop) and for runaway; grazing with the
paper power and where contacts conduct better.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import mdrflash as m
from mdrflash import reference_continuum as rc
from mdrflash import reference_pointwise as rp

DX = 2e-6           # site spacing [m]
H_RMS = 1e-6        # RMS height [m]
KP = 4e6            # k' [Pa]
TAU0 = 1e-2         # η0/G [s]
T0 = 300.0          # [K]
U = 8.67
VL = m.Material(shear_modulus=1e6, viscosity=1e4, lambda_star=1e-6).viscosity_law_tuple()
LAW = rp.Law(VL)


def profile(n=64, hurst=0.7, seed=5, dx=DX):
    return [float(v) for v in m.self_affine_profile(n, dx, H_RMS, hurst, seed=seed)]


def velocity(vbar, dx=DX):
    """v0 [m/s] with v̄ = v0 τ0/dx."""
    return vbar * dx / TAU0


def refine(z):
    """The piecewise-linear profile resampled at dx/2 (midpoints inserted)."""
    n = len(z)
    out = []
    for i in range(n):
        out += [z[i], 0.5 * (z[i] + z[(i + 1) % n])]
    return out


def state(z, z0, vbar, lam_c, lam_f, power="dissipated", dx=DX, phi=VL):
    return rp.thermal_state(z, dx, z0, TAU0, velocity(vbar), KP, phi, T0, lam_c, lam_f, power)


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def ring_parts(st):
    """All parts in the order the material meets them (segments n-1, ..., 0)."""
    n = len(st["parts"])
    return [(i, p) for i in range(n - 1, -1, -1) for p in st["parts"][i]]


# --------------------------------------------------------------------------------------
# 1. the isothermal limit
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("vbar", [0.3, 1.0, 5.0])
@pytest.mark.parametrize("depth", [0.4e-6, 1.5e-6])
@pytest.mark.parametrize("power", ["dissipated", "paper"])
def test_infinite_conductivities_are_the_isothermal_state(vbar, depth, power):
    z = profile(48, seed=3)
    z0 = -max(z) + depth
    st = state(z, z0, vbar, math.inf, math.inf, power)
    ref = rc.steady_state(z, DX, z0, TAU0 * velocity(vbar), KP, velocity(vbar))
    assert st["status"] == "ok"
    assert rel(st["F"], ref["F"]) < 1e-10
    assert rel(st["Fx"], ref["Fx"]) < 1e-10
    assert np.max(np.abs(st["w"] - ref["w"])) < 1e-10 * max(ref["w"])
    assert np.max(np.abs(st["f"] - ref["f"])) < 1e-10 * ref["F"]
    assert np.max(np.abs(st["L"] - ref["L"])) < 1e-10 * DX
    assert np.array_equal(st["contact"], np.array(ref["contact"]))
    assert st["dT_flash"] == 0.0 and st["dT_mean"] == 0.0
    assert np.all(st["T"] == T0) and not st["graze"].any() and not st["jump"].any()
    key = "p_dissipated" if power == "dissipated" else "p_paper"
    p = st["p_contact"] + st["p_free"]
    assert np.max(np.abs(p - ref[key])) < 1e-9 * max(abs(v) for v in ref[key])


def test_nothing_touches():
    z = profile(32)
    st = state(z, -max(z) - 1e-7, 1.0, 1e-6, 1e-6)
    assert st["status"] == "ok" and st["F"] == 0.0 and not st["contact"].any()
    assert np.all(st["w"] == 0.0) and np.all(st["T"] == T0) and np.all(st["T_free"] == T0)
    assert np.all(np.isnan(st["T_contact"])) and st["dT_flash"] == 0.0


# --------------------------------------------------------------------------------------
# 2. the law
# --------------------------------------------------------------------------------------

def test_folds_of_the_activation_law():
    root = math.sqrt((1 + U) ** 2 - 8 * U)
    expect = [(1 + U - root) / 4, (1 + U + root) / 4]
    assert LAW.theta_folds == pytest.approx(expect, rel=1e-13)
    assert LAW.theta_folds == pytest.approx([1.189, 3.646], abs=5e-4)
    assert LAW.th_mono == pytest.approx(U, rel=1e-13)
    # below 3 + 2√2 the free equation does not fold
    assert rp.Law(m.material.activation_law_tuple(5.0)).folds == []


def test_callable_law_and_wlf():
    """A callable φ (numerical d ln φ) gives the state of the law tuple; a WLF law runs."""
    z = profile(32, seed=2)
    z0 = -max(z) + 0.8e-6
    def phi(theta):  # the activation law as a plain callable
        return theta * math.exp(-U * (theta - 1.0) / theta)

    phi.theta_max = U                   # τ falls with T only below Ũ: same states there
    a = state(z, z0, 3.0, 1e-6, 1e-6, phi=VL)
    b = state(z, z0, 3.0, 1e-6, 1e-6, phi=phi)
    assert a["status"] == b["status"] == "ok"
    for k in ("F", "Fx", "dT_flash", "dT_mean", "E_free"):
        assert rel(b[k], a[k]) < 1e-10, k
    assert rp.Law(phi).theta_folds == pytest.approx(LAW.theta_folds, rel=1e-9)
    wlf = m.Material(shear_modulus=1e6, viscosity=1e4, lambda_star=1e-6, viscosity_law="wlf",
                     wlf_c1=8.86, wlf_c2=101.6, T_ref=250.0).viscosity_law_tuple()
    c = state(z, z0, 3.0, 1e-6, 1e-6, phi=wlf)
    assert c["status"] == "ok" and c["dT_flash"] > 0.0
    lam = 1e-6
    assert rel(c["dT_mean"], c["Fx"] * velocity(3.0) / (2 * lam * len(z) * DX)) < 1e-9


# --------------------------------------------------------------------------------------
# 3. identities
# --------------------------------------------------------------------------------------

HOT = [(1.0, 1e-7), (10.0, 1e-6), (3.0, 3e-7)]     # (v̄, λ): strong heating, middle-branch jumps


@pytest.mark.parametrize("vbar,lam", HOT)
def test_energy_identity_dissipated(vbar, lam):
    z = profile(64, seed=7)
    st = state(z, -max(z) + 1.0e-6, vbar, lam, lam)
    assert st["status"] == "ok" and st["dT_flash"] > 50.0
    v0 = velocity(vbar)
    total = float(np.sum(st["p_contact"] + st["p_free"]))
    assert rel(total, st["Fx"] * v0) < 1e-9
    assert rel(st["E_free"], float(np.sum(st["p_free"]))) < 1e-15
    # each free or grazing part releases k' v0 (w_a² - w_b²)/2, whatever its temperature
    for _, p in ring_parts(st):
        if p["kind"] != "contact":
            closed = 0.5 * KP * v0 * (p["w_start"] ** 2 - p["w_end"] ** 2)
            assert abs(p["heat"] - closed) <= 1e-10 * 0.5 * KP * v0 * p["w_start"] ** 2


@pytest.mark.parametrize("vbar,lam", [(1.0, 1e-6), (3.0, 1e-6)])
def test_energy_identity_paper(vbar, lam):
    z = profile(64, seed=7)
    st = state(z, -max(z) + 1.0e-6, vbar, lam, lam, "paper")
    assert st["status"] == "ok" and st["graze"].sum() > 0.0
    v0 = velocity(vbar)
    total = float(np.sum(st["p_contact"] + st["p_free"]))
    assert rel(total, st["Fx"] * v0 + st["E_free"]) < 1e-9
    assert rel(float(np.sum(st["p_contact"])), st["Fx"] * v0) < 1e-9


@pytest.mark.parametrize("vbar,lam", HOT + [(0.3, 1e-6)])
def test_flash_and_mean_with_one_conductance(vbar, lam):
    z = profile(64, seed=7)
    st = state(z, -max(z) + 1.0e-6, vbar, lam, lam)
    assert st["status"] == "ok"
    n = len(z)
    assert st["dT_flash"] == np.nanmax(st["T_contact"]) - T0
    # T_contact is the root of the contact equation of the steepest contacting slope
    D = np.array([(z[i] - z[(i + 1) % n]) / DX for i in range(n)])
    j = int(np.nanargmax(st["T_contact"]))
    assert abs(D[j]) == np.max(np.abs(D[~np.isnan(st["T_contact"])]))
    c = KP * TAU0 * velocity(vbar) ** 2 * D[j] ** 2 / (2 * lam * T0)
    th = st["T_contact"][j] / T0
    assert abs(th - 1 - c * LAW.phi(th)) < 1e-13 * th
    expect = st["Fx"] * velocity(vbar) / (2 * lam * n * DX)
    assert rel(st["dT_mean"], expect) < 1e-9
    assert rel(float(np.mean(st["T"])) - T0, st["dT_mean"]) < 1e-9
    assert not st["graze"].any()                 # one conductance, dissipated: never grazes


@pytest.mark.parametrize("vbar,lam_c,lam_f,power", [
    (1.0, 1e-7, 1e-7, "dissipated"), (1.0, 3e-6, 1e-6, "dissipated"),
    (3.0, math.inf, 1e-6, "dissipated"), (1.0, 1e-6, 1e-6, "paper")])
def test_free_trajectory_against_the_free_clock(vbar, lam_c, lam_f, power):
    """Cross-check only: every free part on the lower branch covers
    ``s_b - s_a = (ℓ0/2) [Ψ(δ_a) - Ψ(δ_b)]``; its ∫(T - T0) ds is heat/(2 λ_f)."""
    z = profile(48, seed=9)
    st = state(z, -max(z) + 1.0e-6, vbar, lam_c, lam_f, power)
    assert st["status"] == "ok"
    ell0 = TAU0 * velocity(vbar)
    fold = LAW.folds[0]

    def phi_m1_over_x(x):           # (φ(1+x) - 1)/x of the activation law, without cancellation
        return math.expm1(math.log1p(x) - U * x / (1 + x)) / x

    def psi_diff(da, db):
        integral, _ = quad(phi_m1_over_x, db, da, epsabs=0, epsrel=1e-13)
        return math.log(da / db) + LAW.phi(1 + da) - LAW.phi(1 + db) + integral

    checked = 0
    for _, p in ring_parts(st):
        if p["kind"] != "free" or p["branch"] != 0 or p["s1"] - p["s0"] < 1e-3 * DX:
            continue
        assert abs(p["int_dT"] - p["heat"] / (2 * lam_f)) <= 1e-10 * p["heat"] / (2 * lam_f)
        da, db = p["T_start"] / T0 - 1, p["T_end"] / T0 - 1
        if db < 1e-6 or da > fold:
            continue
        assert abs(p["s1"] - p["s0"] - 0.5 * ell0 * psi_diff(da, db)) < 1e-8 * DX
        checked += 1
    assert checked >= 3


# --------------------------------------------------------------------------------------
# 4. linear refinement
# --------------------------------------------------------------------------------------

OBS = ("F", "Fx", "dT_flash", "dT_mean", "E_free")


def assert_same_state(a, b, tol=1e-8):
    assert a["status"] == b["status"] == "ok"
    for k in OBS:
        assert rel(b[k], a[k]) < tol, (k, a[k], b[k])
    for k in ("L", "graze"):
        sa, sb = float(a[k].sum()), float(b[k].sum())
        assert abs(sb - sa) <= tol * max(sa, DX), (k, sa, sb)
    assert int(a["jump"].sum()) <= int(b["jump"].sum())


@pytest.mark.parametrize("vbar,lam_c,lam_f,power", [
    (1.0, 1e-6, 1e-6, "dissipated"), (10.0, 1e-6, 1e-6, "dissipated"),
    (1.0, 3e-6, 1e-6, "dissipated"), (3.0, math.inf, 1e-6, "dissipated"),
    (1.0, 1e-6, 1e-6, "paper"), (1.0, 1e-7, 1e-7, "paper")])
def test_linear_refinement_fixed_z0(vbar, lam_c, lam_f, power):
    z = profile(48, seed=5)
    z0 = -max(z) + 0.8e-6
    a = state(z, z0, vbar, lam_c, lam_f, power)
    b = state(refine(z), z0, vbar, lam_c, lam_f, power, dx=DX / 2)
    assert_same_state(a, b)
    if power == "paper" or lam_c != lam_f:
        assert a["graze"].sum() > 0.0


def test_linear_refinement_force_control():
    z = profile(32, seed=5)
    vbar, lam = 1.0, 3e-7
    z0_ref = -max(z) + 0.8e-6
    FN = state(z, z0_ref, vbar, lam, lam)["F"]
    lo, hi = z0_ref - 0.1e-6, z0_ref + 0.1e-6
    args = (TAU0, velocity(vbar), KP, VL, T0, lam, lam, "dissipated", FN, lo, hi)
    za, a = rp.solve_force(z, DX, *args)
    zb, b = rp.solve_force(refine(z), DX / 2, *args)
    assert rel(a["F"], FN) < 1e-12 and rel(b["F"], FN) < 1e-12
    assert abs(za - z0_ref) < 1e-13 * H_RMS and abs(zb - za) < 1e-13 * H_RMS
    assert_same_state(a, b)
    assert a["dT_flash"] > 50.0


# --------------------------------------------------------------------------------------
# 5. one constructed contact: the branches of the free equation, runaway
# --------------------------------------------------------------------------------------

N1 = 32
H1 = 1e-6
Z1 = [0.0] * N1
for _k in range(10, 27):            # rising over 16 segments (26 -> 10), then one steep drop
    Z1[_k] = H1 * (26 - _k) / 16
D_FALL = -H1 / DX                    # segment 9, from the peak (site 10) to site 9


def lam_for(theta, vbar=1.0):
    """The λ (one conductance) at which the falling segment's contact is at θ."""
    return KP * TAU0 * velocity(vbar) ** 2 * D_FALL ** 2 * LAW.phi(theta) / (2 * T0 * (theta - 1))


def single(theta, z0=-H1 + 0.8e-6):
    lam = lam_for(theta)
    return lam, state(Z1, z0, 1.0, lam, lam)


def lower_root(c):
    return brentq(lambda x: LAW.u(x) - c, 0.0, LAW.folds[0], xtol=1e-300, rtol=1e-15)


def test_middle_branch_contact_jumps_to_the_lower_root():
    lam, st = single(2.0)            # 1.189 < θ_c = 2 < 3.646: the middle branch
    assert st["status"] == "ok"
    assert st["T_contact"][9] == pytest.approx(2.0 * T0, rel=1e-13)
    assert 0.0 < st["part"][9, 1] < DX and st["part"][9, 0] == 0.0
    assert np.flatnonzero(st["jump"]).tolist() == [9]
    contact, free = st["parts"][9]
    assert contact["kind"] == "contact" and free["kind"] == "free" and free["jump"]
    assert free["s0"] == contact["s1"] and free["branch"] == 0
    # it starts at w_s = |D| ℓ(θ_c) on the lower root of δ φ(1+δ) = β w_s²
    w_s = -D_FALL * TAU0 * velocity(1.0) * LAW.phi(2.0)
    assert free["w_start"] == pytest.approx(w_s, rel=1e-13)
    beta = KP / (2 * lam * TAU0 * T0)
    d_low = lower_root(beta * w_s ** 2)
    assert free["T_start"] == pytest.approx(T0 * (1 + d_low), rel=1e-12)
    assert free["T_start"] < LAW.theta_folds[0] * T0 < st["T_contact"][9]
    assert st["T_free"][9] == free["T_start"]
    assert st["dT_flash"] == pytest.approx(T0, rel=1e-12)


def test_lower_branch_contact_is_continuous():
    _, st = single(1.1)
    assert st["status"] == "ok" and not st["jump"].any()
    contact, free = st["parts"][9]
    assert contact["kind"] == "contact" and contact["s1"] > 0.1 * DX
    assert free["T_start"] == pytest.approx(1.1 * T0, rel=1e-10)
    assert st["T_contact"][9] == pytest.approx(1.1 * T0, rel=1e-13)


def test_upper_branch_follows_it_to_the_fold():
    lam, st = single(4.0)            # θ_c = 4 > 3.646: the upper branch
    assert st["status"] == "ok" and not st["jump"].any()
    kinds = [(p["kind"], p.get("branch")) for p in st["parts"][9]]
    assert kinds == [("contact", None), ("free", 2), ("free", 0)]
    _, up, low = st["parts"][9]
    assert up["T_start"] == pytest.approx(4.0 * T0, rel=1e-10)
    assert up["T_end"] == pytest.approx(LAW.theta_folds[1] * T0, rel=1e-13)
    assert low["s0"] == up["s1"] and low["w_start"] == up["w_end"]
    beta = KP / (2 * lam * TAU0 * T0)
    u2 = LAW.u(LAW.folds[1])
    assert up["w_end"] == pytest.approx(math.sqrt(u2 / beta), rel=1e-13)
    assert low["T_start"] == pytest.approx(T0 * (1 + lower_root(u2)), rel=1e-12)
    assert st["T_free"][9] == up["T_start"]


@pytest.mark.parametrize("power", ["dissipated", "paper"])
def test_runaway(power):
    lam = lam_for(2.0) * 1e-3
    st = state(Z1, -H1 + 0.8e-6, 1.0, lam, lam, power)
    assert st["status"] == "runaway"
    for k in ("F", "Fx", "dT_flash", "dT_mean", "E_free"):
        assert math.isnan(st[k])
    assert np.all(np.isnan(st["f"])) and np.all(np.isnan(st["T"]))
    # the same segments at a moderate conductivity are fine
    assert state(Z1, -H1 + 0.8e-6, 1.0, lam * 1e3, lam * 1e3, power)["status"] == "ok"


def test_per_segment_contact_conductivity():
    z = profile(32, seed=4)
    z0 = -max(z) + 0.8e-6
    a = state(z, z0, 1.0, 1e-6, 1e-6)
    b = state(z, z0, 1.0, [1e-6] * len(z), 1e-6)
    for k in OBS:
        assert b[k] == a[k]
    lam = [1e-6] * len(z)
    j = int(np.nanargmax(a["T_contact"]))
    lam[j] = math.inf                    # that contact part stays at T0, its heat still counts
    c = state(z, z0, 1.0, lam, 1e-6)
    assert c["status"] == "ok" and c["L"][j] > 0.0 and c["T_contact"][j] == T0
    D = (z[j] - z[(j + 1) % len(z)]) / DX
    v0 = velocity(1.0)
    assert c["p_contact"][j] == pytest.approx(KP * TAU0 * v0 * v0 * D * D * c["L"][j], rel=1e-14)
    assert c["dT_flash"] < a["dT_flash"]
    assert rel(float(np.sum(c["p_contact"] + c["p_free"])), c["Fx"] * v0) < 1e-9


# --------------------------------------------------------------------------------------
# 6. grazing
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("vbar,lam_c,lam_f,power,depth", [
    (1.0, 1e-6, 1e-6, "paper", 0.8e-6), (3.0, 6e-7, 6e-7, "paper", 1.2e-6),
    (1.0, 3e-6, 1e-6, "dissipated", 0.8e-6)])
def test_grazing_at_interior_separations(vbar, lam_c, lam_f, power, depth):
    z = profile(48, seed=5)
    st = state(z, -max(z) + depth, vbar, lam_c, lam_f, power)
    assert st["status"] == "ok"
    ell0 = TAU0 * velocity(vbar)
    n = len(z)
    interior = 0
    seq = ring_parts(st)
    for k, (i, p) in enumerate(seq):
        D = (z[i] - z[(i + 1) % n]) / DX
        if p["kind"] == "contact" and p["s1"] < DX:     # an interior separation
            interior += 1
            assert st["graze"][i] > 0.0
            nxt = seq[(k + 1) % len(seq)][1]
            assert nxt["kind"] == "graze" and nxt["s0"] == p["s1"]
            assert abs(nxt["T_start"] - p["T_end"]) < 1e-12 * T0   # continuous
            if power == "paper":
                assert p["T_end"] == T0
        if p["kind"] == "graze":
            assert D < 0.0
            # zero force: the damper balances the spring, φ(θ) = d/(|D| ℓ0)
            for w, T in ((p["w_start"], p["T_start"]), (p["w_end"], p["T_end"])):
                assert LAW.phi(T / T0) == pytest.approx(w / (-D * ell0), rel=1e-12)
            closed = 0.5 * KP * velocity(vbar) * (p["w_start"] ** 2 - p["w_end"] ** 2)
            assert p["heat"] == pytest.approx(closed, rel=1e-11)
            if p["s1"] < DX:                            # ends where free is admissible again
                nxt = seq[(k + 1) % len(seq)][1]
                assert nxt["kind"] == "free" and nxt["w_start"] == pytest.approx(p["w_end"])
                if not nxt["jump"]:
                    assert abs(nxt["T_start"] - p["T_end"]) < 1e-9 * T0
    assert interior >= 1
    # no grazing part carries force or contact length
    assert np.all(st["f"][st["L"] == 0.0] == 0.0)
