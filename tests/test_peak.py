"""The moving disk's peak (docs/model/heat-3d.md "The peak of a contact"): the real-space kernel
of one flat punch against the exact Fourier form of the disk mean, its table, and the peak of a
staircase against the exact uniform-flux surface field of fem_reference.analytic."""

import numpy as np
import pytest

from mdrflash import ParameterError
from mdrflash import conduction as C


def _disk_mean_of_dynamic(beta, pe, nr=24, nphi=48):
    """(1/2) ∫∫_{unit disk} V(x/β, y/β; Pe β) dA by Gauss (radius, split at β) x trapezoid (angle)."""
    g, w = np.polynomial.legendre.leggauss(nr)
    pieces = [(0.0, beta), (beta, 1.0)] if beta < 1.0 else [(0.0, 1.0)]
    r = np.concatenate([0.5 * (hi - lo) * (g + 1) + lo for lo, hi in pieces])
    wr = np.concatenate([0.5 * (hi - lo) * w for lo, hi in pieces])
    phi = np.arange(nphi) * 2 * np.pi / nphi
    R, PH = np.meshgrid(r, phi, indexing="ij")
    V = C.punch_dynamic_temperature(R * np.cos(PH) / beta, R * np.sin(PH) / beta, pe * beta)
    return 0.5 * np.sum(V * R * wr[:, None]) * 2 * np.pi / nphi


@pytest.mark.parametrize("beta, pe", [(1.0, 1.0), (1.0, 30.0), (0.4, 3.0)])
def test_punch_kernel_disk_mean_equals_the_fourier_form(beta, pe):
    # two independent routes to the same number: the real-space moving point source integrated
    # over the disk, and Parseval with the Hankel transforms (step_mean_temperature)
    exact = C.step_mean_temperature(np.array([beta]), pe)[0] - C.step_mean_temperature(np.array([beta]), 0.0)[0]
    assert _disk_mean_of_dynamic(beta, pe) == pytest.approx(exact, rel=1e-6)


def test_punch_kernel_limits():
    # at rest nothing moves; the field is even in y
    assert C.punch_dynamic_temperature(0.3, 0.1, 0.0) == 0.0
    v = C.punch_dynamic_temperature(np.array([0.2, 0.2, -3.0, -3.0]), np.array([0.4, -0.4, 0.5, -0.5]), 2.0)
    assert v[0] == pytest.approx(v[1], rel=1e-12) and v[2] == pytest.approx(v[3], rel=1e-12)
    assert np.all(v < 0)  # streaming always cools (the point source's field only falls with Pe)
    # far upstream the punch is a point source whose field is gone: V -> -U_static = -(2/π)/|ξ|
    far = C.punch_dynamic_temperature(-400.0, 0.0, 5.0)
    assert far == pytest.approx(-(2 / np.pi) * np.arcsin(1 / 400.0), rel=1e-6)
    with pytest.raises(ParameterError, match="peclet"):
        C.punch_dynamic_temperature(0.0, 0.0, -1.0)
    with pytest.raises(ParameterError, match="phi"):
        C.disk_peak_response(0.5, 4.0, 1.0)
    with pytest.raises(ParameterError, match="rho"):
        C.disk_peak_response(-0.5, 1.0, 1.0)
    with pytest.raises(ParameterError, match="peclet"):
        C.disk_peak_response(0.5, 1.0, 150.0)


def test_table_interpolates_the_kernel():
    rng = np.random.default_rng(4)
    rho = np.concatenate([rng.uniform(0, 2, 30), [1.0, 0.999, 1.001, 0.0], rng.uniform(2, 300, 6)])
    phi = rng.uniform(0, np.pi, rho.size)
    for pe in (3e-5, 0.05, 1.7, 23.0, 90.0):
        direct = C.punch_dynamic_temperature(rho * np.cos(phi), rho * np.sin(phi), pe)
        static = np.where(rho <= 1, 1.0, (2 / np.pi) * np.arcsin(np.minimum(1, 1 / np.maximum(rho, 1e-300))))
        table = C.disk_peak_response(rho, phi, pe) - static
        # linear in ρ (1/128), cubic in φ (π/32) and ln P (8 per decade): 1e-3 of the static field
        assert np.max(np.abs(table - direct)) < 1e-3
        assert np.allclose(C.disk_peak_response(rho, -phi, pe), C.disk_peak_response(rho, phi, pe), rtol=0, atol=0)


def test_peak_at_rest_is_the_mdr_maximum():
    rng = np.random.default_rng(1)
    e = np.concatenate([[0.0], np.sort(rng.uniform(0, 2e-5, 7)), [2.1e-5]])
    sp = C.StepProfile(e, rng.uniform(0.2, 1.0, 8))
    lam = 0.25
    t = C.moving_disk_peak(sp, 0.0, lam)
    assert t == pytest.approx(sp.scaled(1 / (2 * lam)).disk_max(), rel=1e-9)
    assert C.peclet_peak_factor(0.0, sp) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("pe, quoted", [(0.5, 1.207), (1.0, 1.365), (2.0, 1.622), (5.0, 2.209)])
def test_staircase_peak_tends_to_the_uniform_flux_disk(pe, quoted):
    # q3 = 1 on the disk is the MDR image of q1 = 2 sqrt(a² - x²); the uniform-flux disk's surface
    # field at any Pe is exact in fem_reference.analytic (Green's function, polar about the point)
    from fem_reference import analytic as A

    x = np.linspace(-1, 1, 801)
    exact = float(np.max(A.uniform_flux_surface_temperature(x, 0.0, pe, n_angle=512)))
    rest = float(A.uniform_flux_surface_temperature(0.0, 0.0, 0.0))
    n = 256
    e = np.linspace(0, 1.0, n + 1)
    mid = 0.5 * (e[:-1] + e[1:])
    sp = C.StepProfile(e, 2 * np.sqrt(1 - mid**2))
    peak, where = C.moving_disk_peak(sp, pe, 1.0, return_position=True)
    assert peak == pytest.approx(exact, rel=2e-3)
    assert where[0] > 0 and where[1] == pytest.approx(0.0, abs=1e-3)  # downstream, on the axis
    # PHYSICS.md §9 quotes the uniform flux's peak ratio to three digits
    assert rest / exact == pytest.approx(quoted, abs=1.5e-3)


def _direct_field(sp, pe, X, Y):
    b, c = sp.steps()
    b = b / sp.radius
    R = np.hypot(X, Y)
    field = 0.0
    for bj, cj in zip(b, c):
        static = np.where(R <= bj, 1.0, (2 / np.pi) * np.arcsin(np.minimum(1, bj / np.maximum(R, 1e-300))))
        field = field + cj * (static + C.punch_dynamic_temperature(X / bj, Y / bj, pe * bj))
    return field


@pytest.mark.parametrize("values", [[0.1, 0.2, 1.0], [1.0, 0.3, 0.1]])
def test_peak_search_finds_the_maximum_over_the_disk(values):
    # heat concentrated at the rim peaks off the streaming axis (the material crosses the hot
    # ring along its flanks longest); heat at the centre peaks on it: the search finds both,
    # checked against the direct kernel on an independent polar grid of the disk
    sp = C.StepProfile([0.0, 0.3, 0.7, 1.0], values)
    lam = 0.5
    for pe in (1.0, 8.0):
        peak, (x, y) = C.moving_disk_peak(sp, pe, lam, return_position=True)
        R, A = np.meshgrid(np.linspace(0, 1, 31), np.linspace(0, np.pi, 37))
        dense = float(np.max(_direct_field(sp, pe, R * np.cos(A), R * np.sin(A)))) / (2 * lam)
        at = float(_direct_field(sp, pe, np.array(x), np.array(y))) / (2 * lam)
        assert peak == pytest.approx(at, rel=1e-3)  # the table's value at the position found
        assert dense <= peak * (1 + 1e-3)
        assert peak <= dense * (1 + 2e-2)  # the dense grid is coarse; the search refines it
    assert (y > 0.3) == (values[-1] > values[0])  # off the axis exactly for the rim-heavy heat


def test_peak_factor_is_smaller_than_the_mean_factor():
    sp = C.StepProfile([0.0, 0.5, 1.0], [1.0, 0.5])
    for pe in (0.3, 3.0, 100.0):
        gp = C.peclet_peak_factor(pe, sp)
        gm = C.peclet_conductance_factor(pe, profile=sp)
        assert 1.0 < gp < gm
    with pytest.raises(ParameterError, match="Péclet|peclet"):
        C.moving_disk_peak(sp, 200.0)
    with pytest.raises(ParameterError, match="no positive maximum"):
        C.peclet_peak_factor(1.0, C.StepProfile([0.0, 1.0], [-1.0]))


# --------------------------------------------------------------------------- a chain state's peak


def _state(conductance, kappa=None):
    import mdrflash as m

    z = m.self_affine_profile(512, 2e-6, 1e-6, 0.7, seed=3)
    mat = m.Material(1e6, 1e4, lambda_star=1e-6, diffusivity=kappa)
    return z, m.slide(z, 2e-6, mat, vbar=1.0, Fbar=5.0, isothermal=False, conductance=conductance)


def test_flash_peak_of_a_state():
    # Winkler state, at rest: the largest disk maximum of its mapped temperatures T3
    _, w = _state("winkler")
    cts = C.chain_contacts(w).contacts
    assert C.flash_peak(w) == pytest.approx(max(c.winkler_disk()["max_dT"] for c in cts), rel=1e-9)
    # Péclet-aware state (paper scheme: every contact site at its contact's factor): its peak falls
    # with Pe less than its site temperatures, which carry the mean factor
    v0 = w.velocity
    a = max(c.half_width for c in cts)
    kappa = v0 * a / (2 * 3.0)  # Pe = 3 for the widest contact
    _, p = _state("peclet", kappa)
    pc = C.chain_contacts(p).contacts
    peaks = [c.moving_peak(v0, kappa, p.material) for c in pc]
    assert C.flash_peak(p) == pytest.approx(max(peaks), rel=1e-12)
    assert all(pk >= c.winkler_disk()["max_dT"] * (1 - 1e-9) for pk, c in zip(peaks, pc))
    assert C.flash_peak(p) < C.flash_peak(p, diffusivity=1e30) * (1 + 1e-9)  # at rest it is hotter still
    with pytest.raises(ParameterError, match="diffusivity"):
        C.flash_peak(p, diffusivity=-1.0)


def test_cli_reports_the_peak_of_a_peclet_aware_slide(tmp_path, capsys):
    import json

    from mdrflash.cli import main

    z, p = _state("peclet", 2e-9)
    path = tmp_path / "z.npy"
    np.save(path, z)
    code = main(["slide", "--profile", str(path), "--dx", "2e-6", "--shear-modulus", "1e6", "--viscosity", "1e4",
                 "--lambda-star", "1e-6", "--diffusivity", "2e-9", "--conductance", "peclet", "--vbar", "1",
                 "--Fbar", "5", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["dT_peak"] == pytest.approx(C.flash_peak(p), rel=1e-9)
    assert out["dT_peak"] > out["dT_mean"]
