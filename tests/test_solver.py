"""Steady isothermal solver: exact full-contact cases, invariants, kernel vs Python twin."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import mdrflash as m
from mdrflash import analytic, kernels, reference
from conftest import DX, H_RMS, profile


def _fc_case(vbar=0.01, factor=3.0, hurst=0.7):
    mat = m.Material(1e6, 1e4)
    z = profile(1024, hurst)
    k = mat.stiffness(DX)
    Fmin = analytic.full_contact_min_force(z, k, vbar)
    return mat, z, k, Fmin * factor


@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
@pytest.mark.parametrize("vbar", [0.003, 0.05])
def test_full_contact_exact(hurst, vbar):
    """Eqs. 49-52 hold to 1e-10 in full contact (the trapezoidal force makes them exact)."""
    mat, z, k, FN = _fc_case(vbar, 2.5, hurst)
    r = m.slide(z, DX, mat, vbar=vbar, normal_force=FN)
    assert r.n_contact == z.size and r.converged
    g = m.rms_slope(z, DX)
    z0 = analytic.full_contact_indentation(FN, k, z.size, z.mean())
    Fx = analytic.full_contact_tangential_force(k, z.size, mat.relaxation_time, r.velocity, g)
    mu = analytic.full_contact_mu(mat.relaxation_time, r.velocity, g, z0 + z.mean())
    assert abs(r.indentation - z0) <= 1e-10 * abs(z0)
    assert abs(r.tangential_force - Fx) <= 1e-10 * Fx
    assert abs(r.mu - mu) <= 1e-10 * mu
    assert abs(r.normal_force - FN) <= 1e-10 * FN
    # Eq. 50: z0/h = Fbar/N
    assert abs(r.indentation / H_RMS - r.Fbar / z.size) <= 1e-10 * r.indentation / H_RMS


@pytest.mark.parametrize("vbar", [0.01, 0.3])
def test_full_contact_threshold_switch(vbar):
    mat, z, k, _ = _fc_case(vbar)
    z0t = analytic.full_contact_threshold(z, vbar)
    Fmin = analytic.full_contact_min_force(z, k, vbar)
    # displacement control: full contact switches on at the threshold indentation
    assert m.slide(z, DX, mat, vbar=vbar, indentation=z0t + 1e-12 * H_RMS).n_contact == z.size
    assert m.slide(z, DX, mat, vbar=vbar, indentation=z0t - 1e-9 * H_RMS).n_contact == z.size - 1
    # force control: on just above the minimum force, off clearly below it
    above = m.slide(z, DX, mat, vbar=vbar, normal_force=Fmin * (1 + 1e-9))
    assert above.n_contact == z.size and above.converged
    assert abs(above.indentation - z0t) <= 1e-8 * abs(z0t)
    below = m.slide(z, DX, mat, vbar=vbar, normal_force=Fmin * 0.99)
    assert below.n_contact < z.size and below.converged
    # just below: the site defining the threshold leaves contact with a finite force jump
    # (docs/model/chain.md), so the target cannot be met and the result says so
    jb = m.slide(z, DX, mat, vbar=vbar, normal_force=Fmin * (1 - 1e-7))
    assert not jb.converged and jb.force_residual > 1e-8
    assert jb.n_contact == z.size


@pytest.mark.parametrize("hurst", [-1.0, 0.0, 0.7, 1.0, 3.0])
@pytest.mark.parametrize("vbar,Fbar", [(0.01, 0.05), (0.1, 0.5), (1.0, 5.0), (10.0, 50.0)])
def test_force_balance(hurst, vbar, Fbar, material):
    z = profile(2048, hurst, seed=2)
    r = m.slide(z, DX, material, vbar=vbar, Fbar=Fbar)
    k = material.stiffness(DX)
    FN = Fbar * k * np.std(z)
    assert r.converged, r.status_message
    assert abs(r.normal_force - FN) <= 1e-10 * FN
    assert abs(r.f.sum() - FN) <= 1e-10 * FN
    assert r.n_clipped == 0
    assert np.all(r.f >= 0) and np.all(r.w >= 0)
    assert np.all(r.f[~r.contact] == 0)
    # contact sites follow the rigid profile, free sites relax from upstream
    d = z + r.indentation
    assert np.allclose(r.w[r.contact], d[r.contact], rtol=0, atol=1e-18)
    free = ~r.contact
    wf = np.exp(-1.0 / vbar) * np.roll(r.w, -1)
    assert np.allclose(r.w[free], wf[free], rtol=1e-14, atol=kernels.TINY)  # subnormals flushed
    assert np.all(d[free] < wf[free])
    assert np.all(d[r.contact] >= wf[r.contact])


@pytest.mark.parametrize("hurst", [-0.5, 0.7, 2.0])
@pytest.mark.parametrize("vbar", [0.05, 2.0])
def test_contacts_grow_with_force(hurst, vbar, material):
    z = profile(2048, hurst, seed=4)
    Fb = np.logspace(-2, 2.5, 25)
    res = m.slide(np.tile(z, (1, 1)), DX, material, vbar=vbar, Fbar=1.0)  # warm compile
    nc = [m.slide(z, DX, material, vbar=vbar, Fbar=f).n_contact for f in Fb]
    assert res[0].converged
    assert all(b >= a for a, b in zip(nc, nc[1:]))
    assert nc[-1] > nc[0]


@pytest.mark.parametrize("shift", [1, 137, 1500])
def test_cyclic_shift_invariance(shift, material, profile07):
    a = m.slide(profile07, DX, material, vbar=0.3, Fbar=2.0)
    b = m.slide(np.roll(profile07, shift), DX, material, vbar=0.3, Fbar=2.0)
    for key in ("mu", "indentation", "contact_slope", "tangential_force"):
        assert abs(getattr(a, key) - getattr(b, key)) <= 1e-9 * abs(getattr(a, key))
    assert a.n_contact == b.n_contact
    assert np.allclose(np.roll(a.w, shift), b.w, rtol=1e-9, atol=1e-20)


@pytest.mark.parametrize("hurst", [-0.5, 0.7])
def test_dimensionless_invariance(hurst):
    """Rescaling (h, dx, G, η, v0, F_N) at fixed v̄ and F̄ keeps μ and the contacts."""
    z = profile(2048, hurst, seed=6)
    base = dict(G=1e6, eta=1e4, dx=DX, h=1.0, v=None)
    out = []
    for a, b, c in [(1.0, 1.0, 1.0), (3.7, 0.2, 50.0), (0.01, 30.0, 1e-3)]:
        mat = m.Material(base["G"] * b, base["eta"] * c)
        dx = DX * a
        zz = z * a
        vb, Fb = 0.4, 1.5
        v0 = vb * dx / mat.relaxation_time
        FN = Fb * mat.stiffness(dx) * np.std(zz)
        out.append(m.slide(zz, dx, mat, velocity=v0, normal_force=FN))
    for r in out[1:]:
        assert abs(r.mu - out[0].mu) <= 1e-9 * out[0].mu
        assert r.n_contact == out[0].n_contact
        assert abs(r.contact_slope - out[0].contact_slope) <= 1e-9 * out[0].contact_slope
    # heights alone scaled: μ/g and contacts are invariant
    mat = m.Material(1e6, 1e4)
    r1 = m.slide(z, DX, mat, vbar=0.4, Fbar=1.5)
    r2 = m.slide(z * 10, DX, mat, vbar=0.4, Fbar=1.5)
    assert abs(r1.mu / r1.rms_slope - r2.mu / r2.rms_slope) <= 1e-9 * r1.mu / r1.rms_slope
    assert r1.n_contact == r2.n_contact


def test_physical_and_dimensionless_inputs_agree(material, profile07):
    k = material.stiffness(DX)
    vb, Fb = 0.7, 3.0
    a = m.slide(profile07, DX, material, vbar=vb, Fbar=Fb)
    b = m.slide(profile07, DX, material, velocity=vb * DX / material.relaxation_time,
                normal_force=Fb * k * np.std(profile07))
    for key in ("mu", "indentation", "n_contact", "normal_force", "vbar", "Fbar"):
        assert abs(getattr(a, key) - getattr(b, key)) <= 1e-12 * abs(getattr(a, key))


def test_displacement_control_matches_force_control(material, profile07):
    a = m.slide(profile07, DX, material, vbar=0.2, Fbar=1.0)
    b = m.slide(profile07, DX, material, vbar=0.2, indentation=a.indentation)
    assert abs(b.normal_force - a.normal_force) <= 1e-12 * a.normal_force
    assert b.force_residual is None
    none = m.slide(profile07, DX, material, vbar=0.2, indentation=-1.01 * profile07.max())
    assert none.n_contact == 0 and none.normal_force == 0.0 and math.isnan(none.mu)


def test_batch_rows_equal_single(material):
    Z = m.self_affine_profiles(1024, DX, H_RMS, 0.7, 5, seed=3)
    batch = m.slide(Z, DX, material, vbar=0.5, Fbar=2.0)
    assert isinstance(batch, list) and len(batch) == 5
    for r, zr in zip(batch, Z):
        s = m.slide(zr, DX, material, vbar=0.5, Fbar=2.0)
        assert s.mu == r.mu and s.n_contact == r.n_contact


def test_paper_literal_elastic_term(material, profile07):
    a = m.slide(profile07, DX, material, vbar=0.2, Fbar=1.0, elastic_term="paper")
    assert a.converged and abs(a.normal_force - a.f.sum()) <= 1e-10 * a.normal_force
    b = m.slide(profile07, DX, material, vbar=0.2, Fbar=1.0)
    assert abs(a.mu - b.mu) > 1e-6 * b.mu  # the option really changes the model


def test_force_jump_reported_not_hidden():
    """A target inside a force jump returns the jump's z0 with an honest residual."""
    mat = m.Material(1e6, 1e4)
    z = np.array([0.0, 1.0, 0.3, 0.1]) * 1e-6
    z -= z.mean()
    vb = 0.05  # small v̄: the jump k w_up [(1+e)/2 - (1-e)/x] is largest
    z0s = np.linspace(-z.max() + 1e-12, 1.2 * analytic.full_contact_threshold(z, vb), 4001)
    F = np.array([m.slide(z, DX, mat, vbar=vb, indentation=q).normal_force for q in z0s])
    jumps = np.diff(F)
    assert np.all(jumps >= 0)  # Σ f is monotone in z0
    j = int(np.argmax(jumps))
    assert jumps[j] > 20 * np.median(jumps)
    target = 0.5 * (F[j] + F[j + 1])
    r = m.slide(z, DX, mat, vbar=vb, normal_force=target)
    assert not r.converged and r.status == m.Status.FORCE_JUMP
    assert abs(r.force_residual) > 1e-4
    assert abs(r.normal_force - r.f.sum()) <= 1e-12 * r.normal_force
    assert z0s[j] <= r.indentation <= z0s[j + 1]


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 40), seed=st.integers(0, 10 ** 6), vbar=st.floats(1e-3, 1e2),
       frac=st.floats(0.0, 1.0))
def test_kernel_matches_python_twin(n, seed, vbar, frac):
    rng = np.random.default_rng(seed)
    z = rng.standard_normal(n)
    dx, k = 1.0, 1.0
    e = math.exp(-1.0 / vbar)
    slope = (z - np.roll(z, -1)) / dx
    mi = int(np.argmax(z))
    zf = analytic.full_contact_threshold(z, vbar)
    z0 = -z.max() + frac * (zf + z.max()) * 1.2
    F, dF, Fx, _ = kernels.ring_sums(z, slope, z0, mi, e, vbar, k, 1.0)
    Fr, dFr, Fxr = reference.totals(list(z), dx, z0, e, vbar, k)
    scale = k * (np.abs(z).max() + abs(z0)) * (1 + vbar) * n
    assert abs(F - Fr) <= 1e-12 * scale
    assert abs(dF - dFr) <= 1e-12 * k * (1 + vbar) * n
    assert abs(Fx - Fxr) <= 1e-12 * scale * (np.abs(slope).max() + 1)
    w = np.empty(n); f = np.empty(n); c = np.empty(n)
    kernels.ring_state(z, z0, mi, e, vbar, k, 1.0, w, f, c)
    wr, fr, cr, _ = reference.steady_state(list(z), z0, e, vbar, k)
    assert np.allclose(w, wr, rtol=0, atol=1e-12 * (np.abs(z).max() + abs(z0)))
    assert np.allclose(f, fr, rtol=0, atol=1e-12 * scale)
    assert np.array_equal(c > 0.5, np.array(cr))
    # force control: both reach the target; the twin's z0 agrees to the solver tolerance
    FN = max(F, 1e-3 * k * n)
    a = kernels.solve_force(z, slope, mi, e, vbar, k, 1.0, FN, 1e-12, 200)
    b = reference.solve_force(list(z), dx, e, vbar, k, FN, rtol=1e-12)
    if a[5] == kernels.ST_OK:
        assert abs(a[1] - FN) <= 1e-12 * FN
        assert abs(b[1] - FN) <= 1e-9 * FN
        assert abs(a[0] - b[0]) <= 1e-9 * (np.abs(z).max() + abs(a[0]))


BAD = [
    (dict(profile=np.array([1.0, np.nan, 0.0])), "profile"),
    (dict(profile=np.array([1.0, np.inf, 0.0])), "profile"),
    (dict(profile=np.zeros((2, 2, 2))), "profile"),
    (dict(profile=np.array([1.0])), "profile"),
    (dict(dx=0.0), "dx"),
    (dict(dx=-1.0), "dx"),
    (dict(velocity=-1.0, vbar=None), "velocity"),
    (dict(vbar=0.0), "vbar"),
    (dict(normal_force=-1.0, Fbar=None), "normal_force"),
    (dict(Fbar=-2.0), "Fbar"),
    (dict(velocity=1.0), "velocity, vbar"),
    (dict(vbar=None), "velocity, vbar"),
    (dict(normal_force=1.0), "normal_force, Fbar"),
    (dict(Fbar=None), "normal_force, Fbar"),
    (dict(power="heat"), "power"),
    (dict(isothermal=False), "lambda_star"),
]


@pytest.mark.parametrize("change,name", BAD)
def test_bad_input_names_parameter(change, name, material, profile07):
    kw = dict(profile=profile07, dx=DX, vbar=0.1, Fbar=0.5)
    kw.update(change)
    prof = kw.pop("profile")
    dx = kw.pop("dx")
    with pytest.raises(m.ParameterError, match=name):
        m.slide(prof, dx, material, **kw)


@pytest.mark.parametrize("kw,name", [(dict(shear_modulus=0.0), "shear_modulus"),
                                     (dict(viscosity=-1.0), "viscosity"),
                                     (dict(poisson=0.6), "poisson"),
                                     (dict(lambda_star=0.0), "lambda_star"),
                                     (dict(T0=-3.0), "T0"),
                                     (dict(activation=-1.0), "activation")])
def test_bad_material(kw, name):
    base = dict(shear_modulus=1e6, viscosity=1e4)
    base.update(kw)
    with pytest.raises(m.ParameterError, match=name):
        m.Material(**base)
