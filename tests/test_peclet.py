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
    r = m.slide(z, DX, mt, conductance="peclet", **kw)
    w = m.slide(z, DX, mt, **kw)
    assert r.converged
    g = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, mt.diffusivity,
                                       r.contact_part)
    assert np.max(np.abs(g - r.peclet_factor)) <= 1e-8 * np.max(g)
    if not isothermal:
        assert r.peclet_residual <= 1e-9
    assert np.all(r.peclet_factor >= 1.0) and np.max(r.peclet_factor) > 1.05
    C = 2 * DX * mt.contact_conductivity(r.peclet_factor)
    assert np.max(np.abs(r.T - mt.T0 - r.p / C)) <= 1e-12 * mt.T0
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
    for kappa in (1e-7, 1e-9):
        a = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, kappa, r.contact_part)
        b = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, kappa, r.contact_part,
                                           compiled=False)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(a)


def test_factor_equals_the_shape_aware_factor_of_each_contact():
    """The per-site factor is the shape-aware ``peclet_conductance_factor`` of the contact's
    own heat (exact Fourier form) to the table's interpolation error (1e-3)."""
    z = profile(2048, 0.7)
    r = m.slide(z, DX, mat(), vbar=3.0, Fbar=5.0, scheme="continuum", power="dissipated",
                isothermal=False)
    kappa = 1e-8
    g = conduction.site_peclet_factors(r.contact, r.p, DX, r.velocity, kappa, r.contact_part)
    heat = conduction.chain_contacts(r)
    checked = 0
    for ct in heat.contacts:
        pe = ct.peclet(r.velocity, kappa)
        if pe > conduction.PECLET_MAX:
            continue
        exact = float(conduction.peclet_conductance_factor(pe, profile=ct.heat))
        assert g[ct.sites[0]] == pytest.approx(exact, rel=1e-3)
        checked += 1
    assert checked >= 3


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
