"""The continuum-consistent scheme (``scheme="continuum"``, :doc:`/model/continuum`).

Tiers: exact full contact (identical to the paper scheme there), invariants that hold in
every state (continuity and monotonicity of Σf(z0), the energy identities, refinement
invariance of the isothermal state, coupled states meeting their force), the compiled
kernels against the plain-Python twin :mod:`mdrflash.reference_continuum`, bad input, and
:func:`mdrflash.solver.slide_observables` (both schemes). Thermal states with pointwise
temperatures: ``tests/test_pointwise.py``.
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
    tolerance and every contact part's temperature equation holds to 1e-12."""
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

def _twin_state(z, r, mt):
    kp = mt.stiffness(DX) / DX
    return rc.steady_state(list(z), DX, r.indentation, mt.relaxation_time * r.velocity, kp,
                           r.velocity)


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
# the batch of coupled rows
# --------------------------------------------------------------------------------------

def test_each_row_of_a_thermal_batch_is_that_row_solved_alone():
    """The one-call batch of coupled rows (isothermal start, thermal search, a scratch array
    shared by the rows) gives every row's state bit for bit as a batch of that row alone."""
    from mdrflash import paper
    Z = paper.profiles(-1.0, 3)
    # (strong heating: ΔT_flash 900-2100 K; at v̄ = 4 these rows are runaways: above ŨT0)
    kw = dict(vbar=1.0, Fbar=0.5, isothermal=False, scheme="continuum", strict=False)
    batch = m.slide(Z[::-1], paper.DX, paper.material(), **kw)[::-1]
    assert sum(a.converged for a in batch) >= 2
    for z, a in zip(Z, batch):
        b = m.slide(z, paper.DX, paper.material(), **kw)
        assert a.status == b.status and a.iterations == b.iterations
        if not a.converged:
            continue
        for name in ("w", "f", "p", "T", "tau", "contact", "contact_part"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
        assert (a.mu, a.indentation, a.dT_flash) == (b.mu, b.indentation, b.dT_flash)


# --------------------------------------------------------------------------------------
# slide_observables: the scalar observables of many rows as arrays (what a sweep stores),
# for both schemes (here, where the continuum kernels are compiled: pytest-xdist runs a file
# on one worker, and a second worker compiling them too costs the suite ~100 s)
# --------------------------------------------------------------------------------------

OBSERVABLES = ("mu", "normal_force", "tangential_force", "indentation", "n_contact",
               "contact_fraction", "contact_length", "contact_slope", "rms_slope", "Fbar",
               "force_residual", "n_clipped", "converged", "status", "status_site",
               "iterations", "dT_mean", "dT_flash", "residual", "energy_residual",
               "released_power", "free_jumps")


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
