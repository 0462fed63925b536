"""The compiled fixed point of the Péclet-aware coupled solve of the paper scheme
(``kernels_peclet.peclet_rows_paper``; the continuum scheme's rows take the reference loop,
``tests/test_peclet.py``):
against the plain-Python reference loop (``solver._peclet_loop``, a force-controlled re-solve
every round), the fixed point of its own factors, its pass count, its compact Anderson
history against the NumPy formula, and the walk of the factor kernel over ring
configurations against the NumPy twin."""

import numpy as np
import pytest

import mdrflash as m
from mdrflash import conduction, kernels_peclet, solver
from conftest import DX, profile
from test_peclet import _anderson_numpy, mat


def _solve(z, compiled, monkeypatch, **kw):
    monkeypatch.setattr(solver, "PECLET_COMPILED", compiled)
    return m.slide(z, DX, mat(diffusivity=kw.pop("kappa")), conductance="peclet",
                   isothermal=False, strict=False, **kw)


@pytest.mark.parametrize("scheme", ["paper"])
@pytest.mark.parametrize("kappa, vbar, Fbar", [(1e-8, 1.0, 5.0), (1e-9, 3.0, 5.0)])
def test_fused_fixed_point_agrees_with_the_python_reference(scheme, kappa, vbar, Fbar,
                                                            monkeypatch):
    """Both algorithms reach the same fixed point (to its tolerance, 1e-9 in the factors, and
    the force tolerance): the same states on every row that both solve, with fewer exact
    ring passes for the joint rounds."""
    Z = np.stack([profile(2048, 0.7, seed=s) for s in range(4)])
    kw = dict(kappa=kappa, vbar=vbar, Fbar=Fbar, scheme=scheme)
    fused = _solve(Z, True, monkeypatch, **dict(kw))
    ref = _solve(Z, False, monkeypatch, **dict(kw))
    both = [(a, b) for a, b in zip(fused, ref) if a.converged and b.converged]
    assert len(both) >= 3
    for a, b in both:
        assert a.dT_flash == pytest.approx(b.dT_flash, rel=1e-7)
        assert a.dT_mean == pytest.approx(b.dT_mean, rel=1e-7)
        assert a.mu == pytest.approx(b.mu, rel=1e-7)
        assert np.max(np.abs(a.peclet_factor - b.peclet_factor)) <= 1e-7 * np.max(b.peclet_factor)
        assert np.max(np.abs(a.T - b.T)) <= 1e-7 * np.max(b.T - b.material.T0)
        assert a.peclet_rounds > 0 and b.peclet_rounds > 0
    assert sum(a.converged for a in fused) >= sum(b.converged for b in ref)
    assert sum(a.iterations for a, _ in both) < sum(b.iterations for _, b in both)


@pytest.mark.parametrize("scheme", ["paper"])
def test_fused_state_is_the_fixed_point_of_its_own_factors(scheme):
    """A converged row meets the force target, its factors are those of its own contacts
    and heat (NumPy twin of the factor kernel), and its temperatures are its heat through
    its own conductances."""
    mt = mat(diffusivity=1e-9)
    checked = 0
    for seed in range(4):
        r = m.slide(profile(2048, 0.7, seed=seed), DX, mt, vbar=3.0, Fbar=5.0, scheme=scheme,
                    isothermal=False, conductance="peclet", strict=False)
        if not r.converged:
            continue
        checked += 1
        assert abs(r.normal_force - r.inputs["normal_force"]) <= 1e-10 * r.inputs["normal_force"]
        g = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, mt.diffusivity,
                                           r.contact_part, compiled=False)
        assert np.max(np.abs(g - r.peclet_factor)) <= 2e-9 * np.max(g)
        assert r.peclet_residual <= 1e-9
        C = 2 * DX * mt.contact_conductivity(r.peclet_factor)
        assert np.max(np.abs(r.T - mt.T0 - r.p / C)) <= 1e-12 * mt.T0
    assert checked >= 2


def test_rounds_are_reported(monkeypatch):
    z = profile(2048, 0.7)
    w = m.slide(z, DX, mat(diffusivity=1e-9), vbar=1.0, Fbar=5.0, isothermal=False)
    assert w.peclet_rounds == 0
    for compiled in (True, False):
        r = _solve(z, compiled, monkeypatch, kappa=1e-9, vbar=1.0, Fbar=5.0)
        assert r.converged and r.peclet_rounds >= 2  # factors far from 1 take a few rounds
    # at a given indentation the rows take the reference loop (a pass per round)
    r = m.slide(z, DX, mat(diffusivity=1e-9), vbar=1.0, indentation=r.indentation,
                isothermal=False, conductance="peclet")
    assert r.peclet_rounds >= 2 and r.peclet_residual <= 1e-9


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_contact_peclet_above_the_table_is_refused_in_the_coupled_solve(scheme):
    top = f"{conduction.PECLET_CHAIN_MAX:g}"
    with pytest.raises(m.ParameterError, match=rf"Péclet number of a contact must be in \[0, {top}\]"):
        m.slide(profile(256), DX, mat(diffusivity=1e-15), vbar=3, Fbar=5, isothermal=False,
                scheme=scheme, conductance="peclet")


@pytest.mark.parametrize("seed", [0, 1])
def test_compact_history_step_equals_the_numpy_formula(seed):
    """``joint_update`` keeps the Anderson history only for the entries that ever left 1:
    its step equals the NumPy formula over the whole vector (the plain step where the
    mixed one would move less than STEP_MIN of the residual)."""
    rng = np.random.default_rng(seed)
    n, depth = 300, 3
    moving = rng.choice(n, 40, replace=False)
    Hc = np.empty((n + 1, depth + 1))
    HGc = np.empty_like(Hc)
    sites = np.empty(n + 1, dtype=np.int64)
    slot_of = np.full(n + 1, -1, dtype=np.int64)
    work = np.empty((2, n + 1))
    idx = np.empty(n + 1, dtype=np.int64)
    ga = np.ones(n + 1)
    ns, count = 0, 0
    gs, Gs = [], []
    plain_seen = mixed_seen = 0
    for k in range(8):
        G = np.ones(n)
        active = moving[: 20 + 3 * k]  # entries join the history round by round
        G[active] = 1.2 + 0.05 * rng.standard_normal(active.size) / (k + 1)
        g = ga[:n].copy()
        action, _, count, _, _, ns = kernels_peclet.joint_update(
            ga, G, np.empty(0, dtype=np.int64), np.empty(0), 0, np.empty(0, dtype=np.int64),
            Hc, HGc, sites, slot_of, ns, count, np.inf, 0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0,
            1.0, 0.0, 100, 1.0, False, work, idx)
        assert action == kernels_peclet.GO_ON
        gs, Gs = (gs + [g])[-(depth + 1):], (Gs + [G])[-(depth + 1):]
        want = _anderson_numpy(gs, Gs)
        step, size = np.max(np.abs(want - g)), np.max(np.abs(G - g))
        if step < kernels_peclet.STEP_MIN * size:
            want, plain_seen = G, plain_seen + 1
        else:
            mixed_seen += 1
        np.testing.assert_allclose(ga[:n], want, rtol=0, atol=1e-12)
        assert ga[n] == 1.0  # the indentation entry: never moved, never in the history
        assert set(sites[:ns]) == set(np.flatnonzero((np.array(gs) != 1).any(0)
                                                      | (np.array(Gs) != 1).any(0)))
    assert mixed_seen >= 5


@pytest.mark.parametrize("continuum", [False, True])
def test_factor_walk_over_ring_configurations_equals_the_numpy_twin(continuum):
    """Contacts that wrap around the ring's end, a contact around the whole ring, isolated
    cells, touching runs: the compiled kernel (which walks a list of the contact cells)
    gives the NumPy twin's factors."""
    rng = np.random.default_rng(3)
    n, dx = 64, 1e-6
    for trial in range(300):
        contact = rng.random(n) < rng.choice([0.05, 0.3, 0.7, 1.0])
        if trial % 5 == 0:
            contact[:3] = contact[-3:] = True
        p = np.abs(rng.normal(1e-9, 3e-10, n))
        part = None
        if continuum:
            part = np.full((n, 2), np.nan)
            for i in range(n):
                # (contact parts of at least 0.3 dx: where every cell of a contact nearly
                # vanishes, the twin's secant search for the mean-preserving factor stops at
                # its start, the compiled Newton search does not)
                if contact[i] or contact[(i + 1) % n]:
                    a = 0.0 if contact[(i + 1) % n] else 0.7 * rng.random() * dx
                    b = dx if contact[i] else a + 0.3 * dx + rng.random() * (0.7 * dx - a)
                    part[i] = (a, b)
        args = (contact, p, dx, 1.0, 3e-7, part)
        a = conduction.site_peclet_factors(*args)
        b = conduction.site_peclet_factors(*args, compiled=False)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(b), trial


def _captured_thermal_solve(monkeypatch, seed):
    """The arguments of the force-controlled thermal solve of a Winkler coupled row (paper
    scheme, v̄ = 10, F̄ = 50: a thermal force jump) and its result."""
    from mdrflash import kernels
    calls = []
    real = kernels.solve_force_thermal

    def spy(*args):
        calls.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
        return real(*args)

    monkeypatch.setattr(kernels, "solve_force_thermal", spy)
    r = m.slide(profile(2048, 0.7, seed=seed), DX, mat(), vbar=10.0, Fbar=50.0,
                isothermal=False, strict=False)
    monkeypatch.undo()
    assert r.status.label == "thermal_force_jump" and len(calls) == 1
    return calls[0]


def _solve_with(args, edges):
    from mdrflash import kernels
    a = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
    a[-1] = edges
    out = kernels.solve_force_thermal(*a)
    return out, a


@pytest.mark.parametrize("seed", [0, 3, 4])
def test_thermal_jump_window_is_recorded_and_rechecked(seed, monkeypatch):
    """A thermal force jump records its window (the self-consistent edge below the target,
    the inconsistent indentation next to it, the upper edge or the pass that pruned it); a
    re-solve with that hint and unchanged couplings answers from the brackets in a few
    passes with the same state the search finds, and a hint whose bracket does not hold
    falls back to the search (same answer)."""
    from mdrflash import kernels
    args = _captured_thermal_solve(monkeypatch, seed)
    z, slope, mi, k, trap, x0, vl, cth, Kc, paper = args[:10]
    FN = args[10]
    fresh, a = _solve_with(args, np.full(5, np.nan))
    z0, F, _, _, passes, st, _ = fresh
    assert st == kernels.ST_THERMAL_JUMP
    edges = a[-1].copy()
    za, zai, zb, zbi, zp = edges
    span = z[mi] - z.min()
    assert np.isfinite(za) and np.isfinite(zai) and 0 < zai - za <= 1e-4 * span
    assert np.isfinite(zb) != np.isfinite(zp)  # the upper edge, or the pass that pruned it

    def status(z0_):
        w, s, f = (np.empty_like(z) for _ in range(3))
        c = np.empty(z.shape[0], dtype=np.bool_)
        th = a[14].copy()
        r = kernels.thermal_pass(z, slope, z0_, mi, k, trap, x0, vl, cth, Kc, paper, th, w, s,
                                 f, c)
        return r[4], r[0]

    st_a, Fa = status(za)
    assert st_a == 0 and Fa < FN
    assert status(zai)[0] == kernels.ST_INCONSISTENT
    if np.isfinite(zb):
        st_b, Fb = status(zb)
        assert st_b == 0 and Fb >= FN and status(zbi)[0] == kernels.ST_INCONSISTENT
    else:
        st_p, Fp = status(zp)
        assert st_p == kernels.ST_INCONSISTENT and Fp >= FN + (FN - Fa)
    assert z0 in (za, zb)
    hinted, _ = _solve_with(args, edges.copy())
    assert hinted[5] == kernels.ST_THERMAL_JUMP and hinted[0] == z0
    assert hinted[1] == pytest.approx(F, rel=1e-12)
    assert hinted[4] <= 5 < passes
    stale = edges.copy()
    stale[1] = za  # "inconsistent" end that is self-consistent: the bracket does not hold
    back, _ = _solve_with(args, stale)
    assert back[5] == kernels.ST_THERMAL_JUMP and back[0] == z0
    assert back[4] == passes + 1  # the one pass that found the bracket broken, then the search


@pytest.mark.parametrize("compiled", [True, False])
def test_thermal_jump_rows_keep_the_winkler_window(compiled, monkeypatch):
    """Rows in a thermal force jump: with a large diffusivity (factors within ~1e-4 of 1) the
    Péclet-aware fixed point ends at the Winkler row's window edge, its factors settled
    (both the compiled fixed point and the reference loop: their re-solves keep the window
    while its brackets hold)."""
    monkeypatch.setattr(solver, "PECLET_COMPILED", compiled)
    Z = np.stack([profile(2048, 0.7, seed=s) for s in (0, 3, 4)])
    kw = dict(vbar=10.0, Fbar=50.0, isothermal=False, strict=False)
    wink = m.slide(Z, DX, mat(), **kw)
    pec = m.slide(Z, DX, mat(diffusivity=1e-5), conductance="peclet", **kw)
    for w, p, z in zip(wink, pec, Z):
        assert w.status.label == p.status.label == "thermal_force_jump"
        assert p.peclet_residual <= solver.PECLET_TOL and p.peclet_rounds >= 1
        assert np.max(p.peclet_factor) > 1.0
        assert abs(p.indentation - w.indentation) <= 1e-4 * (z.max() - z.min())


def test_return_to_an_earlier_round_is_recognised():
    """``_returns``: a force-controlled round at an earlier round's indentation (within
    REVISIT[0] span) with its residual (within REVISIT[1]); never the round just before,
    never with the rule off (negative tolerances)."""
    dz, dr = kernels_peclet.REVISIT
    span = 4e-6
    seen = np.array([[-1.7e-6, 0.8], [-1.69e-6, 0.3], [-1.71e-6, 0.5], [0.0, 0.0]])
    rv = kernels_peclet.REVISIT
    assert kernels_peclet._returns(seen, 3, -1.7e-6 + 0.5 * dz * span, 0.8 * (1 + 0.5 * dr),
                                   span, rv)
    assert not kernels_peclet._returns(seen, 3, -1.7e-6 + 2 * dz * span, 0.8, span, rv)
    assert not kernels_peclet._returns(seen, 3, -1.7e-6, 0.8 * (1 + 2 * dr), span, rv)
    # the last recorded round (here: the third) is not compared
    assert not kernels_peclet._returns(seen, 3, -1.71e-6, 0.5, span, rv)
    assert kernels_peclet._returns(seen, 4, -1.71e-6, 0.5, span, rv)
    assert not kernels_peclet._returns(seen, 3, -1.7e-6, 0.8, span, (-1.0, -1.0))


def test_the_return_rule_leaves_rows_that_do_not_cycle_unchanged(monkeypatch):
    """Paper scheme, κ = 1e-9, (v̄, F̄) = (3, 5), the realisations whose force-controlled
    rounds once went round a cycle of thermal-jump windows (10, 27, 38 of 40 at n = 2048)
    and others. Since free sites conduct with the elastomer's coupling at every site (free
    heat meets no interface), none of these rows returns to an earlier round (measured on
    all 40: the rule changes no row), so the rule must leave every row the same state, bit
    for bit, with the same statuses; the rule itself: the test above."""
    seeds = (0, 1, 2, 10, 11, 27, 38)
    Z = np.stack([profile(2048, 0.7, seed=s) for s in seeds])
    kw = dict(vbar=3.0, Fbar=5.0, isothermal=False, strict=False, conductance="peclet")
    runs = {}
    for on in (True, False):
        monkeypatch.setattr(solver, "PECLET_RETURNS", on)
        runs[on] = m.slide(Z, DX, mat(diffusivity=1e-9), **kw)
    for a, b in zip(runs[True], runs[False]):
        assert a.status.label == b.status.label and a.peclet_rounds == b.peclet_rounds
        assert a.iterations == b.iterations
        np.testing.assert_array_equal(a.indentation, b.indentation)  # NaN where failed
        np.testing.assert_array_equal(a.T, b.T)
        np.testing.assert_array_equal(a.peclet_factor, b.peclet_factor)
    assert sum(r.status.label == "thermal_force_jump" for r in runs[True]) >= 3
