"""The continuum-consistent scheme (``scheme="continuum"``, :doc:`/model/continuum`).

Tiers: exact full contact (identical to the paper scheme there), invariants that hold in
every state (continuity and monotonicity of Σf(z0), the energy identities, refinement
invariance of the isothermal state, every site equation of a coupled state), the compiled
kernels against the plain-Python twin :mod:`mdrflash.reference_continuum`, bad input, the
thermal search's trial passes, and :func:`mdrflash.solver.slide_observables` (both schemes).
"""


import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import mdrflash as m
from mdrflash import analytic, kernels_continuum as KC, reference_continuum as rc
from conftest import DX, H_RMS, profile

T0 = 300.0


def mat(lam=None, **kw):
    return m.Material(1e6, 1e4, lambda_star=lam, **kw)


def _solve(z, vbar, Fbar, lam=None, **kw):
    return m.slide(z, DX, mat(lam), vbar=vbar, Fbar=Fbar, scheme="continuum", **kw)


# --------------------------------------------------------------------------------------
# full contact: identical to the paper scheme
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
@pytest.mark.parametrize("vbar", [0.01, 0.3, 3.0])
def test_full_contact_equals_paper_scheme(hurst, vbar):
    """Above the continuum's full-contact threshold both schemes are the same chain: μ, z0
    and every site force agree to 1e-12, and Eq. 49 holds."""
    z = profile(1024, hurst)
    mt = mat()
    k = mt.stiffness(DX)
    Fmin = analytic.full_contact_min_force(z, k, vbar, scheme="continuum")
    assert Fmin >= analytic.full_contact_min_force(z, k, vbar)  # the stricter criterion
    FN = 1.2 * Fmin
    c = m.slide(z, DX, mt, vbar=vbar, normal_force=FN, scheme="continuum")
    p = m.slide(z, DX, mt, vbar=vbar, normal_force=FN, scheme="paper")
    assert c.converged and p.converged
    assert c.n_contact == z.size and c.contact_length == pytest.approx(z.size * DX, rel=1e-14)
    assert abs(c.mu - p.mu) <= 1e-12 * p.mu
    assert abs(c.indentation - p.indentation) <= 1e-12 * abs(p.indentation)
    assert np.max(np.abs(c.f - p.f)) <= 1e-12 * np.max(p.f)
    z0 = analytic.full_contact_indentation(FN, k, z.size, z.mean())
    assert abs(c.indentation - z0) <= 1e-12 * abs(z0)


@pytest.mark.parametrize("vbar", [0.05, 1.0])
def test_full_contact_threshold_is_where_the_last_segment_separates(vbar):
    """Displacement control: full contact at the analytic continuum threshold, a partial
    contact (one segment with a free part) just below it — and no force jump there."""
    z = profile(512, 0.7)
    z0t = analytic.full_contact_threshold(z, vbar, scheme="continuum")
    on = m.slide(z, DX, mat(), vbar=vbar, indentation=z0t + 1e-12 * H_RMS, scheme="continuum")
    off = m.slide(z, DX, mat(), vbar=vbar, indentation=z0t - 1e-9 * H_RMS, scheme="continuum")
    assert on.contact_length == pytest.approx(z.size * DX, rel=1e-14)
    assert z.size * DX - off.contact_length > 0.0
    assert abs(on.normal_force - off.normal_force) <= 1e-6 * on.normal_force


# --------------------------------------------------------------------------------------
# invariants
# --------------------------------------------------------------------------------------

def _force(z, slope, mm, z0, t, k):
    return KC.ring_sums(z, slope, z0, mm, t, k)[0]


@pytest.mark.parametrize("hurst", [-0.5, 0.7])
@pytest.mark.parametrize("vbar", [0.01, 0.3, 10.0])
def test_total_force_is_continuous_and_non_decreasing(hurst, vbar):
    """Σf(z0) on a fine grid never decreases, and each of its largest steps, bisected 60
    times, shrinks to rounding (a jump would stay finite: the paper scheme's do)."""
    z = profile(512, hurst)
    k = mat().stiffness(DX)
    slope = (z - np.roll(z, -1)) / DX
    mm = int(np.argmax(z))
    hi = analytic.full_contact_threshold(z, vbar, scheme="continuum")
    grid = np.linspace(-z.max(), hi, 2001)
    F = np.array([_force(z, slope, mm, q, vbar, k) for q in grid])
    steps = np.diff(F)
    assert np.all(steps >= -1e-15 * F.max())
    for j in np.argsort(steps)[-4:]:
        a, b = grid[j], grid[j + 1]
        Fa, Fb = F[j], F[j + 1]
        for _ in range(60):
            c = 0.5 * (a + b)
            Fc = _force(z, slope, mm, c, vbar, k)
            if Fc - Fa > Fb - Fc:
                b, Fb = c, Fc
            else:
                a, Fa = c, Fc
        assert Fb - Fa <= 1e-12 * F.max()


def _energy_terms(r):
    return r.tangential_force * r.velocity, float(np.sum(r.p)), r.released_power


@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
@pytest.mark.parametrize("vbar,Fbar", [(0.01, 0.5), (0.1, 5.0), (1.0, 0.5), (10.0, 50.0)])
@pytest.mark.parametrize("isothermal", [True, False])
def test_energy_identities_in_every_state(hurst, vbar, Fbar, isothermal):
    """Σ p = F_x v0 with the dissipated power and Σ p = F_x v0 + E_free with the paper
    power, to 1e-12 relative, in partial contact, isothermal and coupled."""
    z = profile(2048, hurst)
    lam = 1e-5 if vbar <= 1.0 else 1e-4  # coupled, ΔT_flash/T0 up to ~0.3
    for power in ("dissipated", "paper"):
        r = _solve(z, vbar, Fbar, lam, power=power, isothermal=isothermal)
        assert r.converged and r.contact_length < z.size * DX
        work, ptot, released = _energy_terms(r)
        assert released > 0.0
        expected = work if power == "dissipated" else work + released
        assert abs(ptot - expected) <= 1e-12 * work
        if power == "dissipated":
            assert abs(r.energy_residual) <= 1e-12
        else:
            assert abs(r.energy_residual + released / work) <= 1e-12


def _resample(z, r):
    """The piecewise-linear profile through ``z`` sampled at ``dx/r`` (periodic)."""
    n = z.size
    x = np.arange(n * r) / r
    return np.interp(x, np.arange(n + 1), np.append(z, z[0]))


@pytest.mark.parametrize("hurst,vbar,Fbar", [(-0.5, 0.1, 50.0), (0.7, 0.1, 0.5), (0.7, 1.0, 5.0),
                                              (2.0, 0.03, 0.5)])
def test_refinement_invariance_and_paper_convergence(hurst, vbar, Fbar, capsys):
    """The same profile resampled linearly at dx/2 and dx/4 (same v0, G, η, F_N) is the same
    continuum: μ, z0 and the contact length agree to 1e-9. The paper scheme approaches it;
    its observed order of convergence is printed."""
    z = profile(512, hurst)
    mt = mat()
    base = m.slide(z, DX, mt, vbar=vbar, Fbar=Fbar, scheme="continuum")
    v0, FN = base.velocity, base.normal_force
    errs = []
    for r in (1, 2, 4, 8):
        zr, dxr = _resample(z, r), DX / r
        c = m.slide(zr, dxr, mt, velocity=v0, normal_force=FN, scheme="continuum")
        if r in (2, 4):
            assert abs(c.mu - base.mu) <= 1e-9 * base.mu
            assert abs(c.indentation - base.indentation) <= 1e-9 * abs(base.indentation)
            assert abs(c.contact_length - base.contact_length) <= 1e-9 * base.contact_length
        p = m.slide(zr, dxr, mt, velocity=v0, normal_force=FN, scheme="paper", strict=False)
        errs.append(abs(p.mu / base.mu - 1.0))
    order = -np.polyfit(np.log([1, 2, 4, 8]), np.log(errs), 1)[0]
    with capsys.disabled():
        print(f"\n[H={hurst}, v̄={vbar}, F̄={Fbar}] μ(paper)/μ(continuum) - 1 at r = 1, 2, 4, 8: "
              + ", ".join(f"{e:.3g}" for e in errs) + f"; observed order {order:.2f}")
    assert errs[-1] < errs[0]
    assert order > 0.5


@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("hurst,vbar,Fbar", [(0.7, 10.0, 50.0), (0.7, 10.0, 5.0), (0.7, 0.1, 0.5),
                                              (-0.5, 1.0, 5.0), (2.0, 0.01, 0.5)])
def test_coupled_states_meet_the_force_and_every_site_equation(power, hurst, vbar, Fbar):
    """The paper's set-up (n = 5000, λ* = 1e-6 W/(m K)) at the points where the paper scheme
    has thermal force jumps (v̄ = 10): every realisation meets its force to the solver
    tolerance and every site equation to 1e-12."""
    Z = m.self_affine_profiles(5000, DX, H_RMS, hurst, 3, seed=1)
    for r in _solve(Z, vbar, Fbar, 1e-6, power=power, isothermal=False):
        assert r.converged, r.status
        assert abs(r.force_residual) <= 1e-10
        assert r.residual <= 1e-12
        assert r.dT_flash > 0.0


def test_huge_conductance_reproduces_the_isothermal_state():
    z = profile(1024, 0.7)
    iso = _solve(z, 1.0, 5.0)
    hot = _solve(z, 1.0, 5.0, 1e12, isothermal=False)
    assert abs(hot.mu - iso.mu) <= 1e-12 * iso.mu
    assert abs(hot.indentation - iso.indentation) <= 1e-12 * abs(iso.indentation)
    assert abs(hot.contact_length - iso.contact_length) <= 1e-12 * iso.contact_length
    assert np.max(np.abs(hot.f - iso.f)) <= 1e-12 * np.max(iso.f)


# --------------------------------------------------------------------------------------
# kernels against the plain-Python twin
# --------------------------------------------------------------------------------------

def _twin_state(z, r, mt, power="dissipated", thermal=False):
    kp = mt.stiffness(DX) / DX
    if not thermal:
        return rc.steady_state(list(z), DX, r.indentation, mt.relaxation_time * r.velocity,
                               kp, r.velocity)
    return rc.thermal_state(list(z), DX, r.indentation, mt.relaxation_time, r.velocity, kp,
                            rc.activation_phi(mt.activation), mt.T0, 2 * mt.lambda_star * DX,
                            power, theta_max=100.0)


@settings(max_examples=25, deadline=None)
@given(hurst=st.floats(-1.0, 3.0), vbar=st.floats(0.01, 30.0), Fbar=st.floats(0.05, 50.0),
       seed=st.integers(0, 10_000))
def test_isothermal_kernel_matches_twin(hurst, vbar, Fbar, seed):
    z = m.self_affine_profile(48, DX, H_RMS, hurst, seed=seed)
    mt = mat()
    r = m.slide(z, DX, mt, vbar=vbar, Fbar=Fbar, scheme="continuum")
    tw = _twin_state(z, r, mt)
    scale = np.max(r.f)
    assert np.max(np.abs(np.array(tw["f"]) - r.f)) <= 1e-10 * scale
    assert abs(tw["F"] - r.normal_force) <= 1e-10 * r.normal_force
    assert abs(tw["contact_length"] - r.contact_length) <= 1e-10 * z.size * DX
    assert np.max(np.abs(np.array(tw["w"]) - r.w)) <= 1e-10 * H_RMS * 10
    pd = np.array(tw["p_dissipated"])
    r_d = m.slide(z, DX, mt, vbar=vbar, indentation=r.indentation, scheme="continuum",
                  power="dissipated")
    assert np.max(np.abs(pd - r_d.p)) <= 1e-10 * np.max(pd)


@settings(max_examples=15, deadline=None)
@given(hurst=st.floats(-1.0, 3.0), vbar=st.floats(0.01, 10.0), Fbar=st.floats(0.05, 50.0),
       lam=st.floats(1e-7, 1e-5), power=st.sampled_from(["paper", "dissipated"]),
       seed=st.integers(0, 10_000))
def test_thermal_kernel_matches_twin(hurst, vbar, Fbar, lam, power, seed):
    """The coupled pass at the kernel's indentation: every θ, force and deflection equals the
    twin's (brentq per site) to 1e-10."""
    z = m.self_affine_profile(48, DX, H_RMS, hurst, seed=seed)
    mt = mat(lam)
    r = m.slide(z, DX, mt, vbar=vbar, Fbar=Fbar, scheme="continuum", isothermal=False,
                power=power, strict=False)
    if not r.converged:
        return  # no admissible temperature (strong coupling): the twin raises there too
    _assert_thermal_twin(z, r, mt, power)


def _site_equation(z, r, mt, power, state, i, theta):
    """``θ - 1 - p_i(θ)/(C T0)`` of site ``i`` by the twin's segment, entering from the
    downstream site's state in ``state`` (the pass runs from site i+1 to site i)."""
    n = z.size
    up = (i + 1) % n
    kp = mt.stiffness(DX) / DX
    ell = mt.relaxation_time * rc.activation_phi(mt.activation)(theta) * r.velocity
    seg = rc.segment(z[up] + r.indentation, (z[i] - z[up]) / DX, DX, ell, state["w"][up],
                     state["contact"][up], kp, r.velocity)
    key = "p_paper" if power == "paper" else "p_dissipated"
    return theta - 1.0 - seg[key] / (2 * mt.lambda_star * DX * mt.T0)


def _assert_thermal_twin(z, r, mt, power):
    """Kernel against twin at the kernel's indentation: every θ, force and deflection to
    1e-10 — or, where a site equation has several roots (strong heating folds it, see
    docs/model/continuum.md), the two selection rules may take different ones: then, at the
    first site in pass order where they differ, the kernel's θ must be a root of the twin's
    own site equation (same entering state) to 1e-12 and the nearer one to θ = 1 (the
    kernel keeps the entering branch's root; the twin's geometric trial sequence can step
    over a pair of roots); sites after it depend on the choice and are not compared."""
    tw = _twin_state(z, r, mt, power, thermal=True)
    th_k = r.T / mt.T0
    th_t = np.array(tw["theta"])
    if np.max(np.abs(th_t - th_k)) <= 1e-10:
        assert np.max(np.abs(np.array(tw["f"]) - r.f)) <= 1e-10 * np.max(r.f)
        assert np.max(np.abs(np.array(tw["w"]) - r.w)) <= 1e-10 * 10 * H_RMS
        return None
    n = z.size
    start = int(np.argmax(z))                    # the pass starts below the highest vertex
    order = [(start - j) % n for j in range(1, n + 1)]
    first = next(i for i in order if abs(th_t[i] - th_k[i]) > 1e-10)
    done = order[:order.index(first)]            # upstream of it: the same state
    assert np.max(np.abs(th_t[done] - th_k[done]), initial=0.0) <= 1e-10
    assert abs(_site_equation(z, r, mt, power, tw, first, th_k[first])) <= 1e-12
    assert abs(_site_equation(z, r, mt, power, tw, first, th_t[first])) <= 1e-12
    assert abs(th_k[first] - 1.0) < abs(th_t[first] - 1.0)
    return first


def test_thermal_twin_at_a_folded_site_equation():
    # found by the hypothesis test above: site 7 of this state has three roots, θ = 1.046
    # (the segment stays free), ~1.07 and 1.498 (hot enough to touch down); the kernel keeps
    # the free root, the twin's trial points 1, 1.19, 1.41, 1.68 step over the first two
    mt = mat(2.5148446544989465e-06)
    z = m.self_affine_profile(48, DX, H_RMS, -0.5, seed=178)
    r = m.slide(z, DX, mt, vbar=8.0, Fbar=11.0, scheme="continuum", isothermal=False,
                power="paper")
    assert r.status == m.Status.CONVERGED
    assert _assert_thermal_twin(z, r, mt, "paper") == 7
    assert not r.contact[7]


def test_contact_parts_are_the_segments_contact_measures():
    z = profile(1024, 0.7)
    r = _solve(z, 1.0, 5.0)
    part = r.contact_part
    has = ~np.isnan(part[:, 0])
    assert np.allclose(part[has, 1] - part[has, 0], r.contact_measure[has], rtol=0,
                       atol=1e-15 * DX)
    assert np.all(r.contact_measure[~has] == 0.0)
    assert np.all((part[has] >= 0.0) & (part[has] <= DX * (1 + 1e-15)))
    assert r.contact_length == pytest.approx(r.contact_measure.sum(), rel=1e-13)
    # a vertex in contact ends a segment whose contact part reaches it
    assert np.all(part[r.contact, 1] == pytest.approx(DX))


# --------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------

def test_bad_scheme_and_options():
    z = profile(64)
    with pytest.raises(m.ParameterError, match="scheme"):
        m.slide(z, DX, mat(), vbar=1, Fbar=1, scheme="foo")
    with pytest.raises(m.ParameterError, match="elastic_term"):
        m.slide(z, DX, mat(), vbar=1, Fbar=1, scheme="continuum", elastic_term="paper")


def test_scheme_as_a_sweep_axis():
    """``scheme`` is a sweep axis (TOML list): its coordinate is in the dataset, each entry
    equals the direct solve, and any entry re-runs alone bit for bit."""
    from mdrflash import sweep as sw
    cfg = sw.SweepConfig.from_dict({
        "surface": {"n": 256, "dx": DX, "rms_height": H_RMS, "hurst": [0.7], "realisations": 3,
                    "seed": 2},
        "material": {"shear_modulus": 1e6, "viscosity": 1e4, "lambda_star": 1e-6},
        "solver": {"scheme": ["paper", "continuum"]},
        "axes": {"vbar": [0.1, 3.0], "Fbar": [0.5]}})
    ds = sw.run_sweep(cfg, progress=False)
    assert "scheme" in ds.dims and list(ds["scheme"].values) == ["paper", "continuum"]
    Z = m.self_affine_profiles(256, DX, H_RMS, 0.7, 3, seed=2)
    for scheme in ("paper", "continuum"):
        direct = m.slide(Z, DX, mat(1e-6), vbar=3.0, Fbar=0.5, scheme=scheme, isothermal=False,
                         strict=False)
        got = ds["contact_length"].sel(hurst=0.7, vbar=3.0, Fbar=0.5, scheme=scheme).values
        assert np.array_equal(got, [r.contact_length for r in direct])
        one = sw.run_point(cfg, hurst=0.7, vbar=0.1, Fbar=0.5, realisation=1, scheme=scheme)
        assert one["mu"] == float(ds["mu"].sel(hurst=0.7, vbar=0.1, Fbar=0.5, scheme=scheme,
                                               realisation=1))


# --------------------------------------------------------------------------------------
# folds of a site's equation at strong heating (docs/model/continuum.md, "Folds")
# --------------------------------------------------------------------------------------

def _paper_case(hurst, realisation):
    """Realisation ``realisation`` of the paper's full set at ``hurst``, as a sweep draws it
    (:func:`mdrflash.paper.profiles`, the same rows as ``sweep.task.profile_of``)."""
    from mdrflash import paper
    return paper.material(), paper.profiles(hurst, realisation + 1)[realisation]


def _roots(z, r, mt, state, i, lo=1.0, hi=2.5, num=3001):
    """Every root of site ``i``'s equation in [lo, hi] by the twin's segment (entering state
    from ``state``): the sign changes on a grid, each refined by brentq."""
    from scipy.optimize import brentq

    def g(th):
        return _site_equation(z, r, mt, "paper", state, i, th)

    grid = np.linspace(lo, hi, num)
    vals = [g(t) for t in grid]
    return [brentq(g, a, b, xtol=1e-15, rtol=1e-15)
            for a, b, ga, gb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]) if ga * gb < 0]


# (H, v̄, realisation, branch the fold site's state is on, among the roots of its equation)
FOLD_CASES = [(-1.0, 3.98107170553, 71, "hot"),   # the regression case
              (0.0, 10.0, 72, "middle"),           # F_N met on the middle root
              (-1.0, 10.0, 29, "hot")]             # two folds in a row (two sites)


@pytest.mark.parametrize("hurst,vbar,realisation,branch", FOLD_CASES)
def test_a_fold_at_strong_heating_is_crossed_to_the_target_force(hurst, vbar, realisation,
                                                                   branch):
    """Regression (paper's full set, F̄ = 0.5, ΔT_flash/T0 ≈ 1): a site's equation folds, its
    cold root ends and Σf(z0) along the followed branch jumps over F_N (these solves ended
    flagged thermal_force_jump). The fold search follows the self-consistent states through
    the fold: the result meets F_N, every site equation holds to 1e-12 (recomputed with the
    twin at the returned temperatures, not the solver's own residual), and the folding site
    sits on another root of its equation than the pass's rule takes at the same indentation
    (the displacement-controlled state there is another, also self-consistent, state with a
    force off the target: the S-curve's two branches over one z0)."""
    mt, z = _paper_case(hurst, realisation)
    r = m.slide(z, DX, mt, vbar=vbar, Fbar=0.5, isothermal=False, scheme="continuum")
    assert r.status == m.Status.CONVERGED
    assert abs(r.force_residual) <= 1e-10 and r.residual <= 1e-12
    FN = r.normal_force / (1.0 + r.force_residual)
    theta = r.T / mt.T0
    res, tw = rc.site_residuals(list(z), DX, r.indentation, mt.relaxation_time, r.velocity,
                                mt.stiffness(DX) / DX, rc.activation_phi(mt.activation),
                                mt.T0, 2 * mt.lambda_star * DX, "paper", list(theta))
    assert max(abs(v) for v in res) <= 1e-12
    assert abs(tw["F"] - FN) <= 1e-10 * FN
    assert np.max(np.abs(np.array(tw["f"]) - r.f)) <= 1e-10 * np.max(r.f)
    # the pass's rule at the same indentation: another state, off the target
    rule = m.slide(z, DX, mt, vbar=vbar, indentation=r.indentation, isothermal=False,
                   scheme="continuum")
    assert rule.residual <= 1e-12 and abs(rule.normal_force - FN) > 1e-3 * FN
    moved = np.nonzero(np.abs(rule.T - r.T) > 1e-3 * mt.T0)[0]
    n = z.size
    start = int(np.argmax(z))
    first = min(moved, key=lambda i: (start - 1 - i) % n)  # first in pass order
    roots = _roots(z, r, mt, tw, first)
    assert len(roots) == 3  # a fold: cold, middle and hot root
    k = int(np.argmin(np.abs(np.array(roots) - theta[first])))
    assert abs(roots[k] - theta[first]) <= 1e-9
    assert ["cold", "middle", "hot"][k] == branch
    assert abs(rule.T[first] / mt.T0 - roots[0]) <= 1e-9  # the rule keeps the cold root


@pytest.mark.parametrize("hurst,vbar,realisation,branch", FOLD_CASES[:2])
def test_a_fold_state_is_on_the_curve_of_self_consistent_states(hurst, vbar, realisation,
                                                                 branch):
    """The returned state lies on the S-curve: displacement control at its indentation with
    the same root choice (the folding site takes the root its warm start, the returned θ,
    is on; every other site the pass's rule) reproduces it; and prescribing the folding
    site's θ slightly off, the indentation that satisfies its equation moves continuously
    with it and the force with it (no jump along the curve next to the state)."""
    mt, z = _paper_case(hurst, realisation)
    r = m.slide(z, DX, mt, vbar=vbar, Fbar=0.5, isothermal=False, scheme="continuum")
    rule = m.slide(z, DX, mt, vbar=vbar, indentation=r.indentation, isothermal=False,
                   scheme="continuum")
    j = int(np.argmax(np.abs(rule.T - r.T)))
    n = z.size
    k = mt.stiffness(DX)
    t0 = r.vbar
    vl = mt.viscosity_law_tuple()
    K0 = k / (DX / r.velocity) / (2 * mt.lambda_star * DX * mt.T0)
    slope = (z - np.roll(z, -1)) / DX
    mm = int(np.argmax(z))
    arrays = [np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_), np.empty(n),
              np.empty(n), np.empty((n, 2))]
    modes = np.zeros(n, dtype=np.int64)
    modes[j] = KC.PIN_NEAREST
    theta = r.T / mt.T0
    F, *_ = KC.thermal_pass_pinned(z, slope, r.indentation, mm, k, t0, vl, K0, np.empty(0), True,
                                   theta, *arrays, modes)
    assert np.max(np.abs(theta - r.T / mt.T0)) <= 1e-12
    assert abs(F - r.normal_force) <= 1e-12 * r.normal_force
    # along the curve: θ_j prescribed at ±1e-6 of the state's
    modes[j] = KC.PIN_THETA
    got = []
    for d in (-1e-6, 1e-6):
        th = r.T / mt.T0
        z0, Fd, _, _, _, ok = KC._pinned_indentation(
            z, slope, mm, k, t0, vl, K0, np.empty(0), True, modes, j, th[j] + d, r.indentation,
            -z[mm], r.indentation + 1e-6, 50, th, *arrays)
        assert ok
        got.append((z0, Fd))
    (za, Fa), (zb, Fb) = got
    assert abs(zb - za) < 1e-12 and abs(Fb - Fa) < 1e-4 * r.normal_force
    assert min(Fa, Fb) < r.normal_force < max(Fa, Fb)


def test_no_thermal_force_jump_where_many_sites_fold():
    """A batch of short chains at strong heating (n = 128, H = -1, v̄ = 10, F̄ = 0.5: the
    force per site is large and folds common; before the fold search about one solve in ten
    ended flagged thermal_force_jump): every solve meets its force with every site equation
    to 1e-12, and many of them end on another branch than the pass's rule takes at their
    indentation."""
    from mdrflash import paper
    mt = paper.material()
    Z = m.self_affine_profiles(128, DX, H_RMS, -1.0, 100, seed=5)
    res = m.slide(Z, DX, mt, vbar=10.0, Fbar=0.5, isothermal=False, scheme="continuum")
    assert all(r.status == m.Status.CONVERGED for r in res)
    assert max(abs(r.force_residual) for r in res) <= 1e-10
    assert max(r.residual for r in res) <= 1e-12
    other = 0
    for z, r in zip(Z, res):
        rule = m.slide(z, DX, mt, vbar=10.0, indentation=r.indentation, isothermal=False,
                       scheme="continuum")
        other += abs(rule.normal_force - r.normal_force) > 1e-6 * r.normal_force
    assert other >= 5


# --------------------------------------------------------------------------------------
# force control of thermal states: the search path (docs/model/continuum.md, "Thermal
# states") and the batch of rows
# --------------------------------------------------------------------------------------

def test_each_row_of_a_thermal_batch_is_that_row_solved_alone():
    """The one-call batch of coupled rows (isothermal start, thermal search, a scratch array
    shared by the rows) gives every row's state bit for bit as a batch of that row alone."""
    from mdrflash import paper
    Z = paper.profiles(-1.0, 3)
    kw = dict(vbar=3.98107170553, Fbar=0.5, isothermal=False, scheme="continuum")
    batch = m.slide(Z[::-1], paper.DX, paper.material(), **kw)[::-1]
    for z, a in zip(Z, batch):
        b = m.slide(z, paper.DX, paper.material(), **kw)
        assert a.converged and a.iterations == b.iterations
        for name in ("w", "f", "p", "T", "tau", "contact", "contact_part"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
        assert (a.mu, a.indentation, a.dT_flash) == (b.mu, b.indentation, b.dT_flash)


def test_thermal_search_grows_the_contact_depth_at_most_twofold(monkeypatch):
    """Strong softening (H = -1, v̄ = 4, the paper's set): the first thermal pass, on the
    isothermal indentation, carries ~8 % of F_N from one contact, and an unbounded step went
    to near full contact (2000+ of 5000 vertices). Until the search has an upper bound a step
    at most doubles the contact depth z0 + max z; the search never visits more than a few
    times the final contacts, and ends on the same state as the compiled kernel."""
    from mdrflash import paper
    Z = paper.profiles(-1.0, 3)
    kw = dict(vbar=3.98107170553, Fbar=0.5, isothermal=False, scheme="continuum")
    compiled = m.slide(Z, paper.DX, paper.material(), **kw)
    trace = []
    search = KC.solve_force_thermal.py_func
    storing = KC.thermal_pass

    def traced(compiled):
        # a trial pass (thermal_sums) leaves the contact mask as it was: count its contacts
        # by the storing pass of the same inputs, on copies
        def traced_pass(z, slope, z0, mm, *args):
            probe = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
            storing(z, slope, z0, mm, *probe)
            out = compiled(z, slope, z0, mm, *args)
            trace[-1].append((z0 + z[mm], out[0], int(np.sum(probe[-4]))))  # [-4]: contacts
            return out
        return traced_pass

    def traced_search(*args):
        trace.append([])
        return search(*args)

    # the batch and the search run as Python (their bodies), every pass traced
    monkeypatch.setattr(KC, "thermal_pass", traced(KC.thermal_pass))
    monkeypatch.setattr(KC, "thermal_sums", traced(KC.thermal_sums))
    monkeypatch.setattr(KC, "solve_force_thermal", traced_search)
    monkeypatch.setattr(KC, "solve_force_thermal_batch", KC.solve_force_thermal_batch.py_func)
    python = m.slide(Z, paper.DX, paper.material(), **kw)
    for r, (a, b, passes) in enumerate(zip(compiled, python, trace)):
        assert b.converged and a.iterations == b.iterations
        assert abs(a.mu - b.mu) <= 1e-12 * a.mu
        FN = b.normal_force
        first_above = next(j for j, (_, F, _) in enumerate(passes) if F >= FN)
        depths = [d for d, _, _ in passes[:first_above + 1]]
        assert passes[0][1] < 0.2 * FN  # the strong-softening start the cap is for
        assert all(d1 <= 2.0 * d0 * (1 + 1e-12) for d0, d1 in zip(depths, depths[1:])), depths
        assert max(c for _, _, c in passes) <= 4 * b.n_contact + 10


@pytest.mark.parametrize("hurst, vbar, Fbar", [(-1.0, 3.98107170553, 0.5), (-1.0, 0.1, 36.8),
                                               (0.7, 1.0, 10.8), (0.7, 10.0, 50.0)])
def test_a_trial_pass_is_the_storing_pass_without_its_arrays(hurst, vbar, Fbar):
    """thermal_sums (the force search's trial passes) returns thermal_pass's totals and
    temperatures bit for bit, from the same warm start, and writes no other array."""
    from mdrflash import paper
    mt = paper.material()
    r = m.slide(paper.profiles(hurst, 1)[0], paper.DX, mt, vbar=vbar, Fbar=Fbar,
                isothermal=False, scheme="continuum")
    z = r.profile
    n = z.size
    slope = (z - np.roll(z, -1)) / paper.DX
    mm = int(np.argmax(z))
    k = mt.stiffness(paper.DX)
    K0 = 1.0 / (2.0 * mt.lambda_star * paper.DX * mt.T0) * k * vbar / mt.relaxation_time
    vl = mt.viscosity_law_tuple()
    rng = np.random.default_rng(1)
    for z0 in (r.indentation, r.indentation * (1 + 1e-3), r.indentation * (1 - 1e-2)):
        warm = r.T / mt.T0 * (1.0 + 0.01 * rng.random(n))  # off the state's own θ
        arrays = [np.full(n, 7.0), np.full(n, 7.0), np.full(n, 7.0),
                  np.zeros(n, dtype=np.bool_), np.full(n, 7.0), np.full(n, 7.0),
                  np.full((n, 2), 7.0)]
        kept = [a.copy() for a in arrays]
        th_a, th_b = warm.copy(), warm.copy()
        a = KC.thermal_sums(z, slope, z0, mm, k, vbar, vl, K0, np.empty(0), True, th_a,
                            *arrays)
        b = KC.thermal_pass(z, slope, z0, mm, k, vbar, vl, K0, np.empty(0), True, th_b,
                            *[x.copy() for x in arrays])
        assert a == b and a[4] == 0
        assert np.array_equal(th_a, th_b)
        for x, y in zip(arrays, kept):
            assert np.array_equal(x, y)


@pytest.mark.parametrize("store_near", [0.0, np.inf])
def test_which_passes_store_changes_nothing_but_the_pass_count(monkeypatch, store_near):
    """The search run as Python with every pass a trial one (STORE_NEAR = 0: each returned
    state is its trial pass repeated, storing, from its warm start) or every pass storing
    (STORE_NEAR = inf) ends on the compiled default's states bit for bit: the same z0, μ,
    site arrays and temperatures; only the pass count differs (by the repeats)."""
    from mdrflash import paper
    Z = np.concatenate([paper.profiles(-1.0, 2), paper.profiles(0.7, 2)])
    kw = dict(vbar=1.0, Fbar=5.0, isothermal=False, scheme="continuum")
    compiled = m.slide(Z, paper.DX, paper.material(), **kw)
    monkeypatch.setattr(KC, "STORE_NEAR", store_near)
    monkeypatch.setattr(KC, "solve_force_thermal", KC.solve_force_thermal.py_func)
    monkeypatch.setattr(KC, "solve_force_thermal_batch", KC.solve_force_thermal_batch.py_func)
    python = m.slide(Z, paper.DX, paper.material(), **kw)
    extra = []
    for a, b in zip(compiled, python):
        assert a.converged and b.converged
        assert (a.mu, a.indentation, a.dT_flash, a.normal_force) == \
            (b.mu, b.indentation, b.dT_flash, b.normal_force)
        for name in ("w", "f", "p", "T", "contact", "contact_part", "contact_measure"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
        extra.append(b.iterations - a.iterations)
    if store_near == 0.0:
        assert all(e in (0, 1) for e in extra) and sum(extra) >= 3  # a repeat per solve
    else:
        assert all(e in (0, -1) for e in extra)  # no repeats at all


# --------------------------------------------------------------------------------------
# slide_observables: the scalar observables of many rows as arrays (what a sweep stores),
# for both schemes (here, where the continuum kernels are compiled: pytest-xdist runs a file
# on one worker, and a second worker compiling them too costs the suite ~100 s)
# --------------------------------------------------------------------------------------

OBSERVABLES = ("mu", "normal_force", "tangential_force", "indentation", "n_contact",
               "contact_fraction", "contact_length", "contact_slope", "rms_slope", "Fbar",
               "force_residual", "n_clipped", "converged", "status", "status_site",
               "iterations", "dT_mean", "dT_flash", "residual", "energy_residual",
               "released_power")


def _same_as_results(obs, results):
    assert sorted(obs) == sorted(OBSERVABLES)
    for name in OBSERVABLES:
        got = obs[name]
        assert got.shape == (len(results),), name
        want = np.array([np.nan if getattr(r, name) is None else getattr(r, name)
                         for r in results], dtype=got.dtype)
        assert np.array_equal(got, want, equal_nan=True), name


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
@pytest.mark.parametrize("case", ["iso", "iso_no_lambda", "coupled", "peclet", "indentation"])
def test_slide_observables_are_the_results_attributes(scheme, case):
    """slide_observables gives every scalar of slide's results bit for bit (NaN where the
    result holds None), for force and displacement control, isothermal and coupled, the
    Péclet-aware conductance, and a material without λ*."""
    Z = m.self_affine_profiles(1024, DX, H_RMS, 0.7, 4, seed=11)
    mt = m.Material(1e6, 1e4, lambda_star=None if case == "iso_no_lambda" else 1e-6,
                    diffusivity=1e-7)
    kw = dict(vbar=3.0, scheme=scheme, strict=False)
    if case == "indentation":
        kw.update(indentation=-float(Z.max()) + 2 * H_RMS, isothermal=False)
    else:
        kw.update(Fbar=5.0, isothermal=case in ("iso", "iso_no_lambda"),
                  conductance="peclet" if case == "peclet" else "winkler")
    _same_as_results(m.solver.slide_observables(Z, DX, mt, **kw), m.slide(Z, DX, mt, **kw))
    one = m.solver.slide_observables(Z[2], DX, mt, **kw)  # a 1-D profile is one row
    _same_as_results(one, [m.slide(Z[2], DX, mt, **kw)])


def test_slide_observables_of_failed_solves():
    """A failed solve: NaN observables and its status in the table (strict=False), the same
    ConvergenceError as slide (strict=True)."""
    z = profile(512, 0.7)
    mt = m.Material(1e6, 1e4, lambda_star=1e-12, activation=0.0)  # no positive temperature
    FN = 50.0 * analytic.full_contact_min_force(z, mt.stiffness(DX), 0.02)
    kw = dict(vbar=0.02, normal_force=FN, isothermal=False)
    Z = np.stack([z, profile(512, 2.0)])
    obs = m.solver.slide_observables(Z, DX, mt, strict=False, **kw)
    _same_as_results(obs, m.slide(Z, DX, mt, strict=False, **kw))
    assert not obs["converged"][0] and np.isnan(obs["mu"][0]) and np.isnan(obs["dT_flash"][0])
    with pytest.raises(m.ConvergenceError) as a:
        m.slide(Z, DX, mt, **kw)
    with pytest.raises(m.ConvergenceError) as b:
        m.solver.slide_observables(Z, DX, mt, **kw)
    assert str(a.value) == str(b.value)
