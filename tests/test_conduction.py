"""mdrflash.conduction: the MDR heat pair of chain contacts, the moving disk, the partition law.

Tiers: exact pairs (isothermal disk, flat punch, Hertz-like parabola by convergence), the
closed forms against an independent slow quadrature of the Abel integrals (scipy ``quad``
with the algebraic end-point weight), invariants (total heat on both sides, linearity, heat
accounting of a state, ring rotation), and the conductance ratio's exact limits and table.
"""

import numpy as np
import pytest
from scipy import integrate

import mdrflash as m
from mdrflash import conduction as C
from mdrflash.errors import ParameterError

DX = 2e-6
MAT = m.Material(1e6, 1e4, lambda_star=1e-6)


def random_profile(rng, m_steps=7, a=3e-6):
    edges = np.concatenate([[0.0], np.sort(rng.uniform(0, a, m_steps - 1)), [a]])
    return C.StepProfile(edges, rng.normal(size=m_steps))


# --------------------------------------------------------------------------- slow twins


def slow_temperature(profile, r):
    """``T3(r) = (2/π) ∫_0^r T1(x)/sqrt(r² - x²) dx = (2/π) ∫_0^{π/2} T1(r sin θ) dθ`` by quad
    (``x = r sin θ`` removes the end-point singularity; the step edges are break points)."""
    if r == 0.0:
        return float(profile(0.0))
    pts = [float(np.arcsin(e / r)) for e in profile.edges if 0 < e < r]
    scale = float(np.max(np.abs(profile.values)))
    v, _ = integrate.quad(lambda t: float(profile(r * np.sin(t))), 0.0, 0.5 * np.pi, points=pts or None,
                          epsabs=1e-13 * scale, epsrel=1e-12, limit=400)
    return 2.0 / np.pi * v


def slow_flux_integral(profile, r0, r1, n):
    """``∫_{r0}^{r1} q3(r) (r/a)^n d(r/a)`` by quad, split at the step edges (weight at each edge)."""
    a = profile.radius
    b, c = profile.steps()
    total = 0.0
    for bj, cj in zip(b, c):
        hi = min(r1, bj)
        if hi <= r0:
            continue
        g = lambda r: cj / (np.pi * np.sqrt(bj + r)) * (r / a) ** n / a  # noqa: E731
        if hi < bj:
            v, _ = integrate.quad(lambda r: g(r) / np.sqrt(bj - r), r0, hi, epsabs=0, epsrel=1e-12, limit=200)
        else:
            v, _ = integrate.quad(g, r0, bj, weight="alg", wvar=(0.0, -0.5), epsabs=0, epsrel=1e-12, limit=200)
        total += v
    return total


# --------------------------------------------------------------------------- exact pairs


def test_isothermal_pair_constant_t1_is_a_constant_disk_and_a_weber_flux():
    a, q1 = 2e-6, 3.0
    sp = C.StepProfile([0.0, a], [q1])
    r = np.linspace(0, 0.99 * a, 30)
    np.testing.assert_allclose(sp.temperature(r), q1, rtol=1e-14)  # T1 = const -> T3 = const
    np.testing.assert_allclose(sp.flux(r), q1 / (np.pi * np.sqrt(a * a - r * r)), rtol=1e-13)  # Eq. 36
    assert sp.disk_mean() == pytest.approx(q1, rel=1e-14)
    assert sp.disk_max() == pytest.approx(q1, rel=1e-14)
    assert sp.disk_heat() == pytest.approx(2 * a * q1, rel=1e-14)  # = 4 a λ ΔT with q1 = 2 λ ΔT


def test_parabola_pair_by_staircase_converges_at_second_order():
    # q1 = c (a² - x²) -> q3 = (2c/π) sqrt(a² - r²) (Hertz-like) and T1 = q1 -> T3 = c (a² - r²/2)
    a, c = 1.0, 1.0
    errs_t, errs_q, hs = [], [], []
    for n in (16, 32, 64, 128):
        e = np.linspace(0, a, n + 1)
        mid = 0.5 * (e[:-1] + e[1:])
        sp = C.StepProfile(e, c * (a * a - mid**2))
        hs.append(a / n)
        errs_t.append(abs(sp.disk_mean() - c * (a * a - a * a / 4)))  # mean of a² - r²/2 over the disk
        m1, _ = sp.flux_moments(0.0, 0.5)  # ∫_0^0.5 q3 ρ dρ against the closed form
        exact = (2 * c / np.pi) * (a**3) * (1 - (1 - 0.25) ** 1.5) / 3
        errs_q.append(abs(m1 - exact))
    assert np.polyfit(np.log(hs), np.log(errs_t), 1)[0] == pytest.approx(2.0, abs=0.2)
    # a partial moment cuts through the inverse-sqrt edge of the kernel at ρ = 0.5: order 3/2
    assert np.polyfit(np.log(hs), np.log(errs_q), 1)[0] == pytest.approx(1.5, abs=0.25)
    assert errs_t[-1] < 1e-4 and errs_q[-1] < 1e-4


def test_total_heat_is_the_same_on_both_sides():
    rng = np.random.default_rng(4)
    for _ in range(5):
        sp = random_profile(rng)
        a = sp.radius
        m1, _ = sp.flux_moments(np.array([0.0]), np.array([1.0]))
        assert 2 * np.pi * a * a * m1[0] == pytest.approx(sp.line_integral(), rel=1e-12)
        assert sp.disk_heat() == pytest.approx(sp.line_integral(), rel=1e-12)
        # the moments are additive over any partition of [0, 1]
        knots = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 9), sp.edges[1:-1] / a]))
        m1p, m2p = sp.flux_moments(knots[:-1], knots[1:])
        m1w, m2w = sp.flux_moments(0.0, 1.0)
        assert m1p.sum() == pytest.approx(m1w, rel=1e-11)
        assert m2p.sum() == pytest.approx(m2w, rel=1e-11)


def test_maps_are_linear():
    rng = np.random.default_rng(5)
    e = np.array([0.0, 1e-6, 2.5e-6, 3e-6])
    f, g = rng.normal(size=3), rng.normal(size=3)
    sf, sg, ssum = C.StepProfile(e, f), C.StepProfile(e, g), C.StepProfile(e, 2 * f - 3 * g)
    r = np.linspace(0, 2.9e-6, 17)
    np.testing.assert_allclose(ssum.temperature(r), 2 * sf.temperature(r) - 3 * sg.temperature(r), atol=1e-12)
    np.testing.assert_allclose(ssum.flux(r), 2 * sf.flux(r) - 3 * sg.flux(r), rtol=1e-10, atol=1e-6)
    assert ssum.disk_mean() == pytest.approx(2 * sf.disk_mean() - 3 * sg.disk_mean(), abs=1e-12)


# --------------------------------------------------------------------------- closed forms vs slow quadrature


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_temperature_map_against_quadrature_of_the_abel_integral(seed):
    sp = random_profile(np.random.default_rng(seed))
    for r in np.linspace(0, sp.radius, 9):
        assert sp.temperature(np.array([r]))[0] == pytest.approx(slow_temperature(sp, r), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("seed", [1, 2])
def test_disk_mean_against_two_quadratures(seed):
    sp = random_profile(np.random.default_rng(seed))
    a = sp.radius
    pts = list(sp.edges[1:-1])
    direct = 0.0  # ∫ T3 r dr per annulus, r = e + t² smooths the sqrt cusp outside each step edge
    for lo, hi in zip(sp.edges[:-1], sp.edges[1:]):
        f = lambda t: sp.temperature(np.array([lo + t * t]))[0] * (lo + t * t) * 2 * t  # noqa: E731
        direct += integrate.quad(f, 0.0, np.sqrt(hi - lo), epsabs=0, epsrel=1e-13, limit=200)[0]
    assert sp.disk_mean() == pytest.approx(2 / a**2 * direct, rel=1e-11)
    # the same mean from T1: (4/(π a²)) ∫_0^a T1(x) sqrt(a² - x²) dx
    viat1, _ = integrate.quad(lambda x: sp(x) * np.sqrt(a * a - x * x), 0, a, points=pts, limit=200,
                              epsabs=1e-14 * np.max(np.abs(sp.values)) * a * a, epsrel=1e-12)
    assert sp.disk_mean() == pytest.approx(4 / (np.pi * a * a) * viat1, rel=1e-10)


@pytest.mark.parametrize("seed", [6, 7])
def test_flux_moments_against_quadrature(seed):
    sp = random_profile(np.random.default_rng(seed))
    a = sp.radius
    for r0, r1 in [(0.0, 0.3), (0.25, 0.75), (0.6, 1.0), (0.0, 1.0)]:
        m1, m2 = sp.flux_moments(r0, r1)
        assert float(m1) == pytest.approx(slow_flux_integral(sp, r0 * a, r1 * a, 1), rel=1e-9)
        assert float(m2) == pytest.approx(slow_flux_integral(sp, r0 * a, r1 * a, 2), rel=1e-9)


def test_disk_max_is_the_maximum_of_a_dense_sampling():
    rng = np.random.default_rng(8)
    for _ in range(4):
        sp = random_profile(rng, m_steps=9)
        r = np.union1d(np.linspace(0, sp.radius, 20001), sp.edges)  # the edges: T3 has cusps there
        dense = sp.temperature(r).max()
        t, where = sp.disk_max(return_position=True)
        assert t >= dense - 1e-12 * abs(dense)
        assert t == pytest.approx(dense, rel=1e-7)
        assert 0 <= where <= sp.radius


def test_symmetrise_keeps_the_even_part_and_measures_the_odd_part():
    # f = 1 on [-a, 0), 3 on [0, a): even part 2, odd part ±1 -> |odd|/|f| = 1/sqrt(5)
    prof, asym = C.symmetrise([-1.0, 0.0, 1.0], [1.0, 3.0], 0.0)
    np.testing.assert_allclose(prof.values, [2.0])
    assert asym == pytest.approx(1 / np.sqrt(5), rel=1e-12)
    prof, asym = C.symmetrise([-2.0, -1.0, 1.0, 2.0], [5.0, 1.0, 5.0], 0.0)
    assert asym == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(prof.edges, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(prof.values, [1.0, 5.0])
    assert prof.line_integral() == pytest.approx(5 + 2 + 5, rel=1e-14)  # heat is unchanged


@pytest.mark.parametrize("edges, values", [([0.0], []), ([0.0, 1.0], [1.0, 2.0]), ([0.1, 1.0], [1.0]),
                                           ([0.0, 1.0, 0.5], [1.0, 2.0]), ([0.0, 1.0], [np.nan])])
def test_bad_step_profiles_raise(edges, values):
    with pytest.raises(ParameterError):
        C.StepProfile(edges, values)


# --------------------------------------------------------------------------- contacts of chain states


@pytest.fixture(scope="module", params=[0.0, 0.7, 2.0])
def state(request):
    z = m.self_affine_profile(512, DX, 1e-6, request.param, seed=3)
    return m.slide(z, DX, MAT, vbar=1.0, Fbar=5.0, isothermal=False)


def test_heat_accounting_of_a_state(state):
    heat = C.chain_contacts(state)
    assert len(heat.contacts) >= 1
    total = float(np.sum(state.p))
    assert heat.total_heat == pytest.approx(total, rel=1e-14)
    inside = float(np.sum(state.p[state.contact]))  # paper scheme: contact sites carry their whole cell
    assert heat.contact_heat == pytest.approx(inside, rel=1e-12)
    assert heat.heat_outside_contacts_fraction == pytest.approx((total - inside) / total, rel=1e-10)
    # every free site belongs to exactly one contact's trailing run
    trailing = sum(c.trailing_heat for c in heat.contacts)
    assert heat.contact_heat + trailing == pytest.approx(total, rel=1e-12)
    assert sum(c.sites.size for c in heat.contacts) == int(np.count_nonzero(state.contact))


def test_contact_pairs_carry_the_sites_heat_and_winkler_temperatures(state):
    for c in C.chain_contacts(state).contacts:
        assert c.heat.line_integral() == pytest.approx(c.heat_flow, rel=1e-12)  # symmetrising keeps the heat
        assert c.half_width == pytest.approx(c.sites.size * DX / 2, rel=1e-12)
        # the state's temperatures are the Winkler rule T - T0 = p/(2 λ* dx) (self-consistent solve)
        np.testing.assert_allclose(c.temperature.values, c.heat.values / (2 * MAT.lambda_star),
                                   rtol=1e-8, atol=1e-8 * np.max(np.abs(c.temperature.values)))
        assert 0.0 <= c.heat_asymmetry <= 1.0


def test_contacts_follow_a_rotation_of_the_ring():
    z = m.self_affine_profile(512, DX, 1e-6, 0.7, seed=5)
    st = m.slide(z, DX, MAT, vbar=1.0, Fbar=5.0)
    heat = C.chain_contacts(st)
    # rotate so that the hottest contact straddles the end of the ring
    hot = heat.hottest(1)[0]
    shift = int(round((512 * DX - hot.centre) / DX))
    st2 = m.slide(np.roll(z, shift), DX, MAT, vbar=1.0, Fbar=5.0)
    heat2 = C.chain_contacts(st2)
    assert len(heat2.contacts) == len(heat.contacts)
    assert heat2.total_heat == pytest.approx(heat.total_heat, rel=1e-9)
    hot2 = heat2.hottest(1)[0]
    assert hot2.heat_flow == pytest.approx(hot.heat_flow, rel=1e-9)
    assert hot2.half_width == pytest.approx(hot.half_width, rel=1e-12)
    assert hot2.winkler_disk()["max_dT"] == pytest.approx(hot.winkler_disk()["max_dT"], rel=1e-9)
    assert (hot2.centre - hot.centre - shift * DX) % (512 * DX) == pytest.approx(0.0, abs=1e-9 * DX) or \
        (hot2.centre - hot.centre - shift * DX) % (512 * DX) == pytest.approx(512 * DX, rel=1e-9)


class _Continuum:
    """A hand-made continuum-scheme state: contact parts on segments (x(s) = (i+1) dx - s)."""

    def __init__(self, n, parts, p, T0=300.0):
        self.dx = DX
        self.scheme = "continuum"
        self.material = MAT
        self.contact_part = np.full((n, 2), np.nan)
        for i, (sa, sb) in parts.items():
            self.contact_part[i] = (sa, sb)
        self.contact = np.zeros(n, bool)
        self.p = np.asarray(p, float)
        # pointwise temperatures: each contact part carries the share of its segment's heat
        # it covers (a uniform heat density over the segment)
        length = np.where(np.isfinite(self.contact_part[:, 0]),
                          self.contact_part[:, 1] - self.contact_part[:, 0], 0.0)
        self.contact_heat = self.p * length / DX
        self.peclet_factor = None
        self.T = T0 + self.p / (2 * MAT.lambda_star * DX)


def test_continuum_contact_intervals_merge_across_segments_and_the_ring_end():
    n = 10
    p = np.arange(1.0, n + 1) * 1e-9
    # segment 3: contact over s in [0.5 dx, dx] -> x in [3 dx, 3.5 dx]; segment 2 fully -> [2 dx, 3 dx]:
    # one contact [2 dx, 3.5 dx]; segments 9 (x in [9, 10] dx) and 0 ([0, 0.25] dx) join over the ring end
    st = _Continuum(n, {3: (0.5 * DX, DX), 2: (0.0, DX), 9: (0.0, DX), 0: (0.75 * DX, DX)}, p)
    heat = C.chain_contacts(st)
    assert len(heat.contacts) == 2
    a = next(c for c in heat.contacts if abs(c.half_width - 0.75 * DX) < 1e-12 * DX)
    assert a.start == pytest.approx(2 * DX) and a.stop == pytest.approx(3.5 * DX)
    assert a.heat_flow == pytest.approx(p[2] + 0.5 * p[3], rel=1e-12)  # its contact parts' heat
    b = next(c for c in heat.contacts if c is not a)
    assert b.half_width == pytest.approx(0.625 * DX, rel=1e-12)
    assert b.heat_flow == pytest.approx(p[9] + 0.25 * p[0], rel=1e-12)
    inside = p[2] + 0.5 * p[3] + p[9] + 0.25 * p[0]
    assert heat.heat_outside_contacts_fraction == pytest.approx(1 - inside / p.sum(), rel=1e-12)


def test_a_state_without_contact_raises():
    z = m.self_affine_profile(256, DX, 1e-6, 0.7, seed=1)
    st = m.slide(z, DX, MAT, vbar=1.0, Fbar=5.0)
    st.contact = np.zeros_like(st.contact)
    with pytest.raises(ParameterError, match="no contact"):
        C.chain_contacts(st)


# --------------------------------------------------------------------------- moving disk, exact means


def test_moving_mean_at_rest_is_the_mdr_mean():
    sp = random_profile(np.random.default_rng(9))
    lam = 0.3
    assert sp.moving_disk_mean(0.0, lam) == pytest.approx(sp.scaled(1 / (2 * lam)).disk_mean(), rel=1e-13)


def test_uniform_flux_mean_ratio_matches_the_quoted_values_and_the_fem_reference():
    from fem_reference import analytic as A

    # docs/model/heat-3d.md: 1.280, 1.528, 1.950, 2.885 at Pe = 0.5, 1, 2, 5
    np.testing.assert_allclose(C.uniform_flux_mean_ratio([0.5, 1, 2, 5]), [1.280, 1.528, 1.950, 2.885], atol=6e-4)
    for pe in (0.3, 3.0):
        ref = A.uniform_flux_mean_temperature(0.0) / A.uniform_flux_mean_temperature_fourier(pe)
        assert C.uniform_flux_mean_ratio(pe) == pytest.approx(ref, rel=1e-8)


@pytest.mark.parametrize("pe", [0.5, 5.0])
def test_moving_mean_of_a_staircase_tends_to_the_uniform_flux_disk(pe):
    # q3 = 1 on the disk is the image of q1 = 2 sqrt(a² - x²): staircases converge to it
    from fem_reference import analytic as A

    exact = A.uniform_flux_mean_temperature(pe)  # units q a/λ with a = λ = q = 1
    errs = []
    for n in (32, 64, 128):
        e = np.linspace(0, 1.0, n + 1)
        mid = 0.5 * (e[:-1] + e[1:])
        sp = C.StepProfile(e, 2 * np.sqrt(1 - mid**2))
        errs.append(abs(sp.moving_disk_mean(pe, 1.0) / exact - 1))
    assert errs[-1] < 2e-3
    assert errs[2] < errs[1] < errs[0]


# --------------------------------------------------------------------------- g_iso(Pe)


def test_disk_conductance_ratio_exact_limits():
    assert C.disk_conductance_ratio(0.0) == pytest.approx(1.0, abs=0)
    h = 1e-6
    slope = (C.disk_conductance_ratio(h) - 1.0) / h
    assert slope == pytest.approx(2 / np.pi, rel=1e-5)  # 1 + 2 Pe/π + O(Pe²)
    # large Pe: approaches the Jaeger asymptote C sqrt(Pe) from above, the excess shrinking
    pe = np.array([10.0, 30.0, 100.0])
    excess = C.disk_conductance_ratio(pe) / (C.JAEGER_CONSTANT * np.sqrt(pe)) - 1
    assert np.all(excess > 0) and np.all(np.diff(excess) < 0)
    assert excess[-1] < 0.03


def test_disk_conductance_ratio_is_vectorised_monotone_and_checks_its_range():
    pe = np.geomspace(1e-3, 100, 200)
    g = C.disk_conductance_ratio(pe)
    assert g.shape == pe.shape and np.all(np.diff(g) > 0)
    assert isinstance(C.disk_conductance_ratio(1.0), float)
    for bad in (-0.1, 100.5, np.nan, "x", [1.0, 200.0]):
        with pytest.raises(ParameterError, match="peclet"):
            C.disk_conductance_ratio(bad)


def test_disk_conductance_ratio_reproduces_its_table_and_interpolates_between_nodes():
    pe = np.asarray(C.CONDUCTANCE_TABLE["peclet"])
    g = np.asarray(C.CONDUCTANCE_TABLE["g_iso"])
    np.testing.assert_allclose(C.disk_conductance_ratio(pe), g, rtol=1e-12)
    # leave-one-out: the interpolant without node k predicts node k within 0.3 %
    for k in range(1, pe.size - 1):
        keep = np.arange(pe.size) != k
        interp = C.conductance_ratio_interpolant(pe[keep], g[keep])
        assert float(interp(pe[k])) == pytest.approx(g[k], rel=3e-3), pe[k]


def test_analytic_re_export():
    from mdrflash import analytic

    assert analytic.disk_conductance_ratio(2.0) == pytest.approx(C.disk_conductance_ratio(2.0), rel=0)


# --------------------------------------------------------------------------- partition


def test_interface_conductivity_series_and_parallel():
    le, lr = 0.2, 0.6
    assert C.interface_conductivity(le, lr) == pytest.approx(1 / (1 / le + 1 / lr), rel=1e-15)  # Eq. 37
    assert C.interface_conductivity(le, lr, 1.5, "parallel") == pytest.approx(1.5 * le + lr, rel=1e-15)
    assert C.interface_conductivity(le, np.inf, 2.0, "series") == pytest.approx(2.0 * le, rel=1e-15)
    assert C.interface_conductivity(le, np.inf, 1.0, "parallel") == np.inf
    # an insulating counter body: both laws give the elastomer alone
    assert C.interface_conductivity(le, 1e-300, 1.3, "parallel") == pytest.approx(1.3 * le, rel=1e-12)
    np.testing.assert_allclose(C.interface_conductivity(le, lr, [1, 2], "parallel"), [le + lr, 2 * le + lr])
    for kwargs in ({"partition": "mixed"}, {"factor": -1.0}):
        with pytest.raises(ParameterError):
            C.interface_conductivity(le, lr, **kwargs)
    with pytest.raises(ParameterError, match="lambda_rigid"):
        C.interface_conductivity(le, 0.0)


# --------------------------------------------------------------------------- the Péclet factor


def test_peclet_factor_limits_fallback_and_shape():
    assert C.peclet_conductance_factor(0.0) == pytest.approx(1.0, abs=0)
    pe = np.array([0.0, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(C.peclet_conductance_factor(pe), C.uniform_flux_mean_ratio(pe), rtol=1e-15)
    sp = C.StepProfile([0.0, 0.4e-6, 1e-6], [3.0, 1.0])
    g = C.peclet_conductance_factor(pe, profile=sp)
    exact = [sp.moving_disk_mean(0, 1) / sp.moving_disk_mean(p, 1) for p in pe]
    np.testing.assert_allclose(g, exact, rtol=1e-3)  # node grid + interpolation
    assert g[0] == pytest.approx(1.0, abs=0) and np.all(np.diff(g) > 0)
    # the factor depends on the shape only, not on the scale of the heat or of the contact
    big = C.StepProfile(sp.edges * 7.0, sp.values * 0.1)
    np.testing.assert_allclose(C.peclet_conductance_factor(pe, profile=big), g, rtol=1e-12)
    with pytest.raises(ParameterError, match="peclet"):
        C.peclet_conductance_factor(101.0, profile=sp)


def test_full_contact_is_one_ring_contact():
    z = m.self_affine_profile(256, DX, 1e-6, 0.7, seed=2)
    from mdrflash.analytic import full_contact_min_force

    fn = 1.5 * full_contact_min_force(z, MAT.stiffness(DX), 50.0)
    st = m.slide(z, DX, MAT, vbar=50.0, normal_force=fn)
    assert np.all(st.contact)
    heat = C.chain_contacts(st)
    assert len(heat.contacts) == 1 and heat.contacts[0].full_ring
    assert heat.contacts[0].half_width == pytest.approx(128 * DX, rel=1e-12)
    assert heat.heat_outside_contacts_fraction == pytest.approx(0.0, abs=1e-12)
