"""The compiled fixed point of the Péclet-aware coupled solve (``kernels_peclet.peclet_rows_*``):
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


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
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


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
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


def test_rows_that_cycle_end_at_their_first_return(monkeypatch):
    """Paper scheme, κ = 1e-9, (v̄, F̄) = (3, 5): rows whose force-controlled rounds go round
    a cycle of thermal-jump windows (realisations 10, 27, 38 of 40 at n = 2048, found by
    comparing the two settings) end when a round returns to an earlier one, with fewer
    passes than under the stall rules alone and the same status (iteration_limit, residual
    above RESCUE_MAX); every other row is the same state, bit for bit."""
    seeds = (0, 1, 2, 3, 4, 5, 10, 27, 38)
    Z = np.stack([profile(2048, 0.7, seed=s) for s in seeds])
    kw = dict(vbar=3.0, Fbar=5.0, isothermal=False, strict=False, conductance="peclet")
    runs = {}
    for on in (True, False):
        monkeypatch.setattr(solver, "PECLET_RETURNS", on)
        runs[on] = m.slide(Z, DX, mat(diffusivity=1e-9), **kw)
    ended = 0
    for a, b in zip(runs[True], runs[False]):
        if a.iterations != b.iterations:
            ended += 1
            assert a.iterations < b.iterations and a.peclet_rounds < b.peclet_rounds
            assert a.status.label == b.status.label == "iteration_limit"
            assert a.peclet_residual > kernels_peclet.RESCUE_MAX
        else:
            assert a.status.label == b.status.label and a.peclet_rounds == b.peclet_rounds
            np.testing.assert_array_equal(a.indentation, b.indentation)  # NaN where failed
            np.testing.assert_array_equal(a.T, b.T)
            np.testing.assert_array_equal(a.peclet_factor, b.peclet_factor)
    assert ended >= 2
    assert sum(r.status.label != "iteration_limit" for r in runs[True]) >= 3


# --- the continuum scheme's partial cells' Newton step (kernels_peclet.partial_images) ---

_NEWTON_CASE = dict(vbar=10.0, Fbar=50.0, isothermal=False, strict=False, conductance="peclet",
                    scheme="continuum")


def test_partial_cell_newton_step_keeps_the_fixed_point_and_saves_passes(monkeypatch):
    """κ = 1e-8, (v̄, F̄) = (10, 50), 8 realisations: with the Newton images mixed on the
    partial cells the rows reach the same fixed point as with the plain images (and as the
    plain-Python reference loop, which has no such step), as many rows converge, and those
    that converge both ways take fewer ring passes in all (measured: 125 -> 112)."""
    Z = np.stack([profile(2048, 0.7, seed=s) for s in range(8)])
    runs = {}
    for on in (True, False):
        monkeypatch.setattr(solver, "PECLET_NEWTON", on)
        runs[on] = m.slide(Z, DX, mat(diffusivity=1e-8), **_NEWTON_CASE)
    both = [(a, b) for a, b in zip(runs[True], runs[False]) if a.converged and b.converged]
    assert len(both) >= 6
    assert sum(a.converged for a in runs[True]) >= sum(b.converged for b in runs[False])
    for a, b in both:
        assert a.dT_flash == pytest.approx(b.dT_flash, rel=1e-7)
        assert a.mu == pytest.approx(b.mu, rel=1e-7)
        assert np.max(np.abs(a.peclet_factor - b.peclet_factor)) <= 1e-7 * np.max(b.peclet_factor)
    assert sum(a.iterations for a, _ in both) < sum(b.iterations for _, b in both)
    monkeypatch.setattr(solver, "PECLET_COMPILED", False)  # the reference loop, 3 rows
    checked = 0
    for a, b in zip(runs[True][:3], m.slide(Z[:3], DX, mat(diffusivity=1e-8), **_NEWTON_CASE)):
        if a.converged and b.converged:
            assert np.max(np.abs(a.T - b.T)) <= 1e-7 * np.max(b.T - b.material.T0)
            checked += 1
    assert checked >= 2


def _captured_row(monkeypatch, z, kappa):
    """Solve one continuum row with the compiled fixed point, keeping the kernel's arguments
    (its inputs and the converged state it wrote); returns them as a dict and the result."""
    cap = {}
    real = kernels_peclet.peclet_rows_continuum

    def spy(*args):
        cap["args"] = args
        return real(*args)

    monkeypatch.setattr(kernels_peclet, "peclet_rows_continuum", spy)
    r = m.slide(z, DX, mat(diffusivity=kappa), **_NEWTON_CASE)
    monkeypatch.setattr(kernels_peclet, "peclet_rows_continuum", real)
    names = ("Z slopes ms k t0 vl K paper FN rtol_start rtol maxit th_min th_max pscale dx v0 "
             "kappa lnpe0 dlnpe dyn signed_min pe_max ramp law tol max_rounds depth stall "
             "revisit newton W Fo C Lo Po So Theta out bad G").split()
    return dict(zip(names, cap["args"])), r


def _forced_image(a, g):
    """The force-controlled image of the factors ``g`` (the state solved for the row's force
    with them, from the converged state's indentation and temperatures) and its Newton images:
    ``(G, Gm)``."""
    from mdrflash import kernels_continuum as kc
    z = a["Z"][0]
    n = z.size
    Kc = kernels_peclet.site_couplings(g, a["K"], a["law"], np.empty(n))
    th = a["Theta"][0].copy()
    w, s, f, L, P = (np.empty(n) for _ in range(5))
    c = np.zeros(n, dtype=a["C"].dtype)
    S = np.empty((n, 2))
    z0, _, _, _, _, st, _ = kc.solve_force_thermal(
        z, a["slopes"][0], a["ms"][0], a["k"], a["t0"], a["vl"], a["K"], Kc, a["paper"],
        a["FN"][0], a["out"][0, 0], 1e-13, a["maxit"], th, w, s, f, c, L, P, S)
    assert st == 0
    G = np.empty(n)
    cells = np.empty(n + 1, dtype=np.int64)
    kernels_peclet._factors(c, P, a["pscale"], S, a["dx"], a["dx"], a["v0"], a["kappa"],
                            a["lnpe0"], a["dlnpe"], a["dyn"], a["signed_min"], a["pe_max"],
                            a["ramp"], G, cells)
    dg_rel, lo, hi, _, dmin = a["newton"]
    Gm = G.copy()
    cache = np.full((3, n), np.nan)
    nt = kernels_peclet.partial_images(Gm, g, cells, z, z0, a["ms"][0], a["t0"], a["vl"],
                                       a["K"], a["law"], a["paper"], th, w, c, S, a["ramp"],
                                       dg_rel, lo, hi, 0.0, dmin, cache,
                                       np.empty(n, dtype=np.int64), np.empty(n))
    assert np.count_nonzero(Gm != G) <= nt
    return G, Gm, S, cache, cells


def test_partial_cell_newton_images_solve_the_cells_own_equations(monkeypatch):
    """At a converged row (κ = 1e-8, (10, 50)): the slope a partial cell's Newton image uses
    (its own factor's effect on its own image, with the contact's factor and its inflow
    held) is the diagonal entry of the Jacobian of the force-controlled image (central
    differences of whole force-controlled solves, which also move the contact's factor and
    the indentation) to 0.03 + 5 %, for every partial cell whose entry is at least 0.1 in
    size (measured: seven cells, six within 4 %, one at -0.098 against -0.120, the rest of
    it its contact's factor); where the image equals the factors, so does the Newton image,
    exactly."""
    a, r = _captured_row(monkeypatch, profile(2048, 0.7, seed=0), 1e-8)
    assert r.converged
    g0 = a["G"][0].copy()
    G, Gm, S, cache, cells = _forced_image(a, g0)
    part = S[:, 1] - S[:, 0]
    partial = np.flatnonzero((part > 0) & (part < a["ramp"]) & (G != 1.0))
    checked = 0
    for i in partial:
        h = 1e-6 * g0[i]
        gp, gm = g0.copy(), g0.copy()
        gp[i] += h
        gm[i] -= h
        jii = (_forced_image(a, gp)[0][i] - _forced_image(a, gm)[0][i]) / (2 * h)
        if abs(jii) < 0.1:
            continue
        D = (G[i] - 1.0) / (part[i] / a["ramp"]) * cache[2, i]
        assert abs(D - jii) <= 0.03 + 0.05 * abs(jii), (i, D, jii)
        checked += 1
    assert checked >= 2
    # a fixed point of the images is one of the Newton images; the true ones are returned
    Gm2 = G.copy()
    z = a["Z"][0]
    n = z.size
    tidx, tval = np.empty(n, dtype=np.int64), np.empty(n)
    nt = kernels_peclet.partial_images(Gm2, G.copy(), cells, z, a["out"][0, 0], a["ms"][0],
                                       a["t0"], a["vl"], a["K"], a["law"], a["paper"],
                                       a["Theta"][0], a["W"][0], a["C"][0], S, a["ramp"], 1e-6,
                                       -10.0, 0.5, 0.0, 0.0, np.full((3, n), np.nan), tidx,
                                       tval)
    assert nt >= checked
    np.testing.assert_array_equal(Gm2, G)
    np.testing.assert_array_equal(tval[:nt], G[tidx[:nt]])


def test_partial_cell_newton_step_contracts_the_slow_modes(monkeypatch):
    """The rate the Newton images buy (the convergence rate of the plain fixed-point map
    ``g -> G(g)`` with force-controlled states, against ``g -> Gm(g)``): from the converged
    factors perturbed by 1e-4 (relative, random), three steps reduce the error by less than
    a fifth as much with the plain images as with the Newton ones (measured at these three
    realisations: 26, 18 and 70 times less)."""
    rng = np.random.default_rng(0)
    for seed in (0, 3, 5):
        a, r = _captured_row(monkeypatch, profile(2048, 0.7, seed=seed), 1e-8)
        assert r.converged
        g0 = a["G"][0].copy()
        idx = np.flatnonzero(g0 != 1.0)
        start = g0.copy()
        start[idx] *= 1 + 1e-4 * rng.standard_normal(idx.size)
        shrink = {}
        for mode in (0, 1):
            g = start.copy()
            for _ in range(3):
                g = _forced_image(a, g)[mode].copy()
            shrink[mode] = np.max(np.abs(g - g0)) / np.max(np.abs(start - g0))
        assert shrink[1] <= 0.2 * shrink[0], (seed, shrink)
