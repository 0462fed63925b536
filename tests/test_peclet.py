"""The Péclet-aware conductance (``slide(..., conductance="peclet")``) and the heat partition
(``Material(partition=...)``): limits, self-consistency, the compiled factor against its NumPy
twin, the tabulated moving-disk response against its exact form, bad input."""

import numpy as np
import pytest

import mdrflash as m
from mdrflash import conduction
from conftest import DX, profile


def mat(**kw):
    kw.setdefault("lambda_star", 1e-6)
    return m.Material(1e6, 1e4, **kw)


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
@pytest.mark.parametrize("isothermal", [True, False])
def test_infinite_diffusivity_is_winkler(scheme, isothermal):
    """κ → ∞: every contact's Pe → 0 and g = 1, the Winkler state."""
    z = profile(1024, 0.7)
    kw = dict(vbar=3.0, Fbar=5.0, scheme=scheme, isothermal=isothermal)
    w = m.slide(z, DX, mat(), **kw)
    p = m.slide(z, DX, mat(diffusivity=1e30), conductance="peclet", **kw)
    assert p.converged and np.max(np.abs(p.peclet_factor - 1.0)) <= 1e-14
    assert abs(p.mu - w.mu) <= 1e-13 * w.mu
    assert np.allclose(p.T, w.T, rtol=1e-13, atol=0)


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_parallel_partition_without_counter_body_is_the_elastomer_alone(scheme):
    z = profile(1024, 0.7)
    kw = dict(vbar=3.0, Fbar=5.0, scheme=scheme, isothermal=False)
    alone = m.slide(z, DX, mat(lambda_star=2e-6), **kw)
    par = m.slide(z, DX, mat(lambda_star=None, lambda_elastomer=2e-6, lambda_rigid=1e-300,
                             partition="parallel"), **kw)
    assert abs(par.mu - alone.mu) <= 1e-14 * alone.mu
    assert np.allclose(par.T, alone.T, rtol=1e-14, atol=0)
    # a real counter body takes heat in parallel: everything cooler than in series
    ser = m.slide(z, DX, mat(lambda_star=None, lambda_elastomer=2e-6, lambda_rigid=6e-6), **kw)
    par = m.slide(z, DX, mat(lambda_star=None, lambda_elastomer=2e-6, lambda_rigid=6e-6,
                             partition="parallel"), **kw)
    assert par.dT_flash < alone.dT_flash < ser.dT_flash


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
@pytest.mark.parametrize("isothermal", [True, False])
def test_peclet_state_is_consistent_with_its_own_contacts(scheme, isothermal):
    """The factors the state was solved with are those of its own contacts and heat (to the
    fixed point's tolerance); g >= 1 on contacts, 1 elsewhere; every site equation holds with
    its own conductance; the streaming elastomer cools the contacts."""
    z = profile(2048, 0.7)
    mt = mat(diffusivity=1e-8)
    # (v̄ = 1: the paper scheme has no thermal force jump here; at v̄ = 3 it has, and its
    # jump states move with the conductance: see the test below)
    kw = dict(vbar=1.0, Fbar=5.0, scheme=scheme, isothermal=isothermal)
    if scheme == "continuum":
        kw["power"] = "dissipated"  # (its contact parts are isothermal: checked below)
    r = m.slide(z, DX, mt, conductance="peclet", **kw)
    w = m.slide(z, DX, mt, **kw)
    assert r.converged
    if scheme == "paper":
        g = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, mt.diffusivity)
    else:
        # pointwise temperatures: a contact part's own heat over its own length, every
        # contact part at its contact's factor (no partial ramp)
        g = conduction.site_peclet_factors(r.contact, m.continuum_thermal.factor_heat(
            r, r.contact_heat, r.contact_measure), DX, r.velocity, mt.diffusivity,
            r.contact_part, ramp=0.0)
    assert np.max(np.abs(g - r.peclet_factor)) <= 1e-8 * np.max(g)
    if not isothermal:
        assert r.peclet_residual <= 1e-9
    assert np.all(r.peclet_factor >= 1.0) and np.max(r.peclet_factor) > 1.05
    C = 2 * DX * mt.contact_conductivity(r.peclet_factor)
    if scheme == "paper":
        assert np.max(np.abs(r.T - mt.T0 - r.p / C)) <= 1e-12 * mt.T0
    else:
        # each contact part at the Winkler temperature of its own heat density, with its
        # contact's conductivity
        has = r.contact_measure > 0
        q1 = r.contact_heat[has] / r.contact_measure[has]
        assert np.max(np.abs(r.T_contact[has] - mt.T0 - q1 * DX / C[has])) <= 1e-12 * mt.T0
    assert r.dT_flash < w.dT_flash


def test_a_fixed_point_that_does_not_settle_is_flagged():
    """The paper scheme's contact set is discrete: where its state sits in a thermal force
    jump, the factors can cycle with the contact set. The result says so (iteration limit or
    the jump, with its residual), never a silent state."""
    z = profile(2048, 0.7)
    r = m.slide(z, DX, mat(diffusivity=1e-8), vbar=3.0, Fbar=5.0, isothermal=False,
                conductance="peclet", strict=False)
    assert not r.converged
    assert r.status in (m.Status.ITERATION_LIMIT, m.Status.THERMAL_FORCE_JUMP)
    if r.status == m.Status.ITERATION_LIMIT:
        assert r.peclet_residual > 1e-9  # how far from consistent, stated
    c = m.slide(z, DX, mat(diffusivity=1e-8), vbar=3.0, Fbar=5.0, isothermal=False,
                conductance="peclet", scheme="continuum")
    assert c.converged  # the continuum scheme's factors settle


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
@pytest.mark.parametrize("hurst", [0.0, 0.7, 2.0])
@pytest.mark.parametrize("power", ["paper", "dissipated"])
def test_compiled_factors_equal_the_numpy_twin(scheme, hurst, power):
    z = profile(2048, hurst)
    r = m.slide(z, DX, mat(), vbar=3.0, Fbar=5.0, scheme=scheme, power=power, isothermal=False)
    heat = r.p
    if scheme == "continuum":  # the contact parts' own heat, as the solver reads it
        heat = m.continuum_thermal.factor_heat(r, r.contact_heat, r.contact_measure)
    for kappa in (1e-7, 1e-9):
        for ramp in ((0.0,) if scheme == "continuum" else (None,)):
            a = conduction.site_peclet_factors(r.contact, heat, DX, r.velocity, kappa,
                                               r.contact_part, ramp=ramp)
            b = conduction.site_peclet_factors(r.contact, heat, DX, r.velocity, kappa,
                                               r.contact_part, compiled=False, ramp=ramp)
            assert np.max(np.abs(a - b)) <= 1e-12 * np.max(a)


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_factor_gives_each_contact_the_moving_disk_mean(scheme):
    """The Péclet-aware chain's disk mean of every contact (T̄3 of its own temperatures) is the
    exact moving-disk mean of its own heat (Fourier form) to the table's interpolation error
    (1e-3), with one shape-aware factor per contact (continuum: every contact part at its
    contact's factor, partly touching segments included; pointwise temperatures)."""
    z = profile(2048, 0.7)
    kappa = 1e-9  # Pe ~ 0.1-3 (v̄ = 1: the paper scheme's factors settle here)
    r = m.slide(z, DX, mat(diffusivity=kappa), vbar=1.0, Fbar=5.0, scheme=scheme, power="dissipated",
                isothermal=False, conductance="peclet")
    heat = conduction.chain_contacts(r)
    checked = partial = 0
    for ct in heat.contacts:
        pe = ct.peclet(r.velocity, kappa)
        if pe > conduction.PECLET_MAX or ct.full_ring:
            continue
        exact = ct.heat.moving_disk_mean(pe, r.material.lambda_star)
        assert ct.temperature.disk_mean() == pytest.approx(exact, rel=1e-3)
        checked += 1
        if scheme == "continuum":
            part = r.contact_part[ct.sites]
            length = np.where(np.isfinite(part[:, 0]), part[:, 1] - part[:, 0], 0.0)
            partial += int(np.any(length < 0.999 * DX))
        assert np.ptp(r.peclet_factor[ct.sites]) == 0.0  # one factor per contact
        assert r.peclet_factor[ct.sites[0]] == pytest.approx(
            float(conduction.peclet_conductance_factor(pe, profile=ct.heat)), rel=1e-3)
    assert checked >= 3
    if scheme == "continuum":
        assert partial >= 2  # contacts with partly touching segments are exercised


def test_a_grazing_segment_has_a_continuous_factor():
    """A segment whose contact part shrinks to nothing takes the factor 1 continuously (its
    contact part conducts at the contact's Pe, its free rest at rest): the contact's heat and
    extent are those of the state, only the contact part of one segment is varied."""
    z = profile(2048, 0.7)
    r = m.slide(z, DX, mat(), vbar=3.0, Fbar=5.0, scheme="continuum", isothermal=False)
    kappa = 1e-9
    part = r.contact_part.copy()
    length = np.where(np.isfinite(part[:, 0]), part[:, 1] - part[:, 0], 0.0)
    edge = int(np.nonzero((length > 0.05 * DX) & ~r.contact)[0][0])  # a segment touching only partly
    g0 = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, kappa, part)
    vals = []
    for frac in (1.0, 1e-3, 1e-6):
        pt = part.copy()
        s1, s2 = part[edge]
        if np.isclose(s1, 0.0, atol=1e-15 * DX) or s1 <= DX - s2:  # keep the end that touches the next cell
            pt[edge] = (s1, s1 + frac * (s2 - s1))
        else:
            pt[edge] = (s2 - frac * (s2 - s1), s2)
        vals.append(conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, kappa, pt)[edge])
    assert vals[0] == g0[edge] and g0[edge] > 1.0
    assert abs(vals[2] - 1.0) <= 1e-5 * (g0[edge] - 1.0) * DX / length[edge] + 1e-12


@pytest.mark.parametrize("row, kappa, vbar, Fbar", [(3, 1e-7, 10.0, 50.0), (15, 1e-7, 10.0, 50.0),
                                                    (5, 1e-9, 10.0, 5.0), (6, 1e-9, 10.0, 5.0)])
def test_peclet_fixed_point_settles_where_it_used_to_cycle(row, kappa, vbar, Fbar):
    """Regression (bench_peclet's realisations, n = 5000, H = 0.7, continuum), rows where
    the per-segment rule's fixed point cycled or crawled (a grazing segment flipping with its
    contact's factor): with pointwise temperatures and the Anderson step the state is
    consistent with its own contacts."""
    from mdrflash import paper
    from mdrflash.surface import self_affine_profiles
    z = self_affine_profiles(5000, paper.DX, paper.RMS_HEIGHT, 0.7, row + 1, seed=1)[row]
    mt = m.Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR,
                    diffusivity=kappa)
    r = m.slide(z, paper.DX, mt, vbar=vbar, Fbar=Fbar, isothermal=False, scheme="continuum",
                conductance="peclet")
    assert r.converged and r.peclet_residual <= 1e-9
    g = conduction.site_peclet_factors(r.contact, m.continuum_thermal.factor_heat(
        r, r.contact_heat, r.contact_measure), paper.DX, r.velocity, kappa, r.contact_part,
        ramp=0.0)
    assert np.max(np.abs(g - r.peclet_factor)) <= 1e-8 * np.max(g)


@pytest.mark.parametrize("pe", [0.004, 0.05, 0.7, 6.0, 55.0, 700.0])
def test_tabulated_response_matches_the_exact_form(pe):
    beta = np.linspace(0.013, 1.0, 23)
    exact = conduction.step_mean_temperature(beta, pe)
    assert np.allclose(conduction.disk_mean_response(beta, pe), exact, rtol=1e-3, atol=0)
    assert conduction.disk_mean_response(beta, 0.0) == pytest.approx(
        conduction.step_mean_temperature(beta, 0.0), rel=1e-14)


def test_bad_input():
    z = profile(256)
    with pytest.raises(m.ParameterError, match="diffusivity"):
        m.Material(1e6, 1e4, lambda_star=1e-6, diffusivity=0.0)
    with pytest.raises(m.ParameterError, match="diffusivity"):
        m.Material(1e6, 1e4, lambda_star=1e-6, diffusivity=-1e-7)
    with pytest.raises(m.ParameterError, match="needs the elastomer's diffusivity"):
        m.slide(z, DX, mat(), vbar=1, Fbar=1, conductance="peclet")
    with pytest.raises(m.ParameterError, match="conductance"):
        m.slide(z, DX, mat(), vbar=1, Fbar=1, conductance="fourier")
    with pytest.raises(m.ParameterError, match="partition"):
        m.Material(1e6, 1e4, lambda_elastomer=1.0, partition="mixed")
    with pytest.raises(m.ParameterError, match="Péclet number"):
        m.slide(z, DX, mat(diffusivity=1e-15), vbar=3, Fbar=5, conductance="peclet")


def _anderson_numpy(gs, Gs):
    """The Anderson step in plain NumPy (the formula of solver._anderson_step): G_k - ΔG γ,
    γ the least-squares solution of Δf γ = f_k over the sites that moved, the correction
    limited to max |f_k|."""
    G = Gs[-1]
    if len(gs) < 2:
        return G
    first = gs[0]
    moved = np.zeros(G.shape, dtype=bool)
    for a in gs[1:] + Gs:
        moved |= a != first
    idx = np.flatnonzero(moved)
    f = [Gi[idx] - gi[idx] for gi, Gi in zip(gs, Gs)]
    dF = np.stack([f[k + 1] - f[k] for k in range(len(f) - 1)], axis=1)
    dG = np.stack([Gs[k + 1][idx] - Gs[k][idx] for k in range(len(Gs) - 1)], axis=1)
    gamma = np.linalg.lstsq(dF, f[-1], rcond=None)[0]
    corr = dG @ gamma
    limit, size = np.max(np.abs(f[-1])), np.max(np.abs(corr))
    if size > limit > 0.0:
        corr *= limit / size
    g = G.copy()
    g[idx] = G[idx] - corr
    return g


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_anderson_step_equals_the_numpy_formula(seed):
    """The compiled step (history kept for the sites whose factor was ever not 1) and a
    round's residuals against the plain formulas over the full history window; sites outside
    the contacts keep g = 1 bit for bit; with a dependent history column the least squares
    still fits as LAPACK's does."""
    from mdrflash import solver
    n, depth = 400, solver.PECLET_DEPTH
    rng = np.random.default_rng(seed)
    sites = rng.choice(n, 30, replace=False)
    late = sites[:5]  # sites whose factor leaves 1 only in later iterates

    def factors(k):
        g = np.ones(n)
        g[sites] = 1.0 + 0.3 * rng.random(sites.size) * 0.5 ** k
        if k < 3:
            g[late] = 1.0
        return g

    Hg = np.ones((n, depth + 1))
    HG = np.ones_like(Hg)
    cand = np.zeros(n, dtype=bool)
    count = 0
    gs, Gs = [], []
    g = np.ones(n)
    for k in range(8):
        G = factors(k)
        gs.append(g)
        Gs.append(G)
        del gs[:-depth - 1], Gs[:-depth - 1]
        from mdrflash.kernels_peclet import round_residuals
        res, two_back = round_residuals(HG, count, g, G)
        assert res == np.max(np.abs(G - g)) / np.max(G)
        if len(Gs) >= 3:
            assert two_back == pytest.approx(np.max(np.abs(G - Gs[-3])) / np.max(G), rel=1e-14)
        else:
            assert two_back == np.inf
        want = _anderson_numpy(gs, Gs)
        got, count = solver._anderson_step(Hg, HG, cand, count, g, G)
        assert count == len(gs)
        assert np.max(np.abs(got - want)) <= 1e-12
        outside = np.setdiff1d(np.arange(n), sites)
        assert np.all(got[outside] == 1.0)
        g = got
    # a history whose differences are linearly dependent (two equal steps)
    A = np.array([[1.0, 2.0, 1.0], [0.0, 1.0, 0.0], [2.0, 0.5, 2.0], [1.0, 1.0, 1.0]])
    b = np.array([1.0, 2.0, 0.5, 3.0])
    from mdrflash.kernels_peclet import _least_squares
    x = _least_squares(A, b)
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.allclose(A @ x, A @ ref, rtol=0, atol=1e-12)  # the same least-squares fit
