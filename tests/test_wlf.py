"""The WLF viscosity law (``Material(viscosity_law="wlf", ...)``) through every layer:
the formula, the kernels' law tuple, the coupled solve of both schemes, Eq. 56, bad input."""

import math
import subprocess
import sys

import numpy as np
import pytest

import mdrflash as m
from mdrflash import analytic, kernels
from conftest import DX, H_RMS, profile

# Williams, Landel & Ferry (1955) "universal" constants referred to T_g: C1 = 17.44,
# C2 = 51.6 K; here a rubber with T_g = 220 K (so T0 = 300 K is T_g + 80 K)
C1, C2, TG = 17.44, 51.6, 220.0


def wlf(c1=C1, lam=1e-6, **kw):
    return m.Material(1e6, 1e4, lambda_star=lam, viscosity_law="wlf", wlf_c1=c1, wlf_c2=C2,
                      T_ref=TG, **kw)


def test_viscosity_at_is_the_wlf_formula():
    mt = wlf()
    T = np.array([260.0, 290.0, 300.0, 310.0, 350.0, 500.0])
    log_aT = -C1 * (T - TG) / (C2 + T - TG)
    log_a0 = -C1 * (300.0 - TG) / (C2 + 300.0 - TG)
    assert np.allclose(mt.viscosity_at(T), 1e4 * 10.0 ** (log_aT - log_a0), rtol=1e-14, atol=0)
    assert mt.viscosity_at(300.0) == pytest.approx(1e4, rel=1e-15)
    # at or below the singularity T_ref - C2: refused, never a silent number
    with pytest.raises(m.ParameterError, match="singularity"):
        mt.viscosity_at(TG - C2)
    with pytest.raises(m.ParameterError, match="singularity"):
        mt.viscosity_at(np.array([300.0, 100.0]))


@pytest.mark.parametrize("make", [lambda: wlf(), lambda: m.Material(1e6, 1e4, activation=8.67),
                                  lambda: m.Material(1e6, 1e4, activation=141.0)])
def test_kernel_law_tuple_equals_viscosity_at(make):
    """The kernels' φ(θ), its derivative and its series near θ = 1 are the law of
    ``viscosity_at``."""
    mt = make()
    vl = mt.viscosity_law_tuple()
    for th in (0.8, 0.97, 1.0, 1.0 + 3e-6, 1.02, 1.3, 2.0):
        exact = float(mt.viscosity_at(th * mt.T0)) / mt.viscosity
        assert kernels._phi(th, vl) == pytest.approx(exact, rel=1e-13)
        h = 1e-6
        num = (kernels._phi(th + h, vl) - kernels._phi(th - h, vl)) / (2 * h)
        assert kernels._dphi(th, kernels._phi(th, vl), vl) == pytest.approx(num, rel=1e-7)
        if abs(th - 1.0) <= 1e-5 and vl[8] <= 40.0:
            assert kernels._phi_near1(th, vl) == pytest.approx(exact, rel=1e-15)
    assert mt.law_slope() == pytest.approx(
        (float(mt.viscosity_at(mt.T0 * (1 + 1e-7))) - float(mt.viscosity_at(mt.T0 * (1 - 1e-7))))
        / (2e-7 * mt.viscosity), rel=1e-6)


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_zero_c1_is_isothermal(scheme):
    """C1 = 0: the viscosity does not depend on T; the coupled solve is the isothermal one
    (mechanics to 1e-12), temperatures still evaluated."""
    z = profile(1024, 0.7)
    iso = m.slide(z, DX, wlf(0.0), vbar=1.0, Fbar=5.0, scheme=scheme)
    hot = m.slide(z, DX, wlf(0.0), vbar=1.0, Fbar=5.0, scheme=scheme, isothermal=False)
    assert hot.converged and hot.residual <= 1e-12
    assert abs(hot.mu - iso.mu) <= 1e-12 * iso.mu
    assert abs(hot.indentation - iso.indentation) <= 1e-12 * abs(iso.indentation)
    assert np.allclose(hot.T, iso.T, rtol=1e-12, atol=0)
    assert np.all(hot.tau == iso.tau)


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
@pytest.mark.parametrize("vbar,Fbar,lam", [(1.0, 5.0, 1e-6), (3.0, 5.0, 1e-6), (10.0, 0.5, 1e-6),
                                            (10.0, 5.0, 3e-7)])
def test_coupled_wlf_solve_converges_with_stated_residual(scheme, vbar, Fbar, lam):
    """The paper's set-up with a WLF rubber: flash temperatures up to ΔT_flash/T0 ≈ 0.1,
    every solve converged (force to 1e-10, every site equation to 1e-12), and the heating
    lowers the viscosity where it is hot."""
    Z = m.self_affine_profiles(5000, DX, H_RMS, 0.7, 4, seed=1)
    mt = wlf(lam=lam)
    rs = m.slide(Z, DX, mt, vbar=vbar, Fbar=Fbar, scheme=scheme, isothermal=False,
                 strict=False)
    flash = []
    for r in rs:
        if scheme == "paper" and r.status != m.Status.CONVERGED:
            # the paper scheme can land in a (thermal) force jump: flagged, never hidden
            assert r.status in (m.Status.FORCE_JUMP, m.Status.THERMAL_FORCE_JUMP)
            assert r.residual <= 1e-12  # the returned state is self-consistent
            continue
        assert r.converged, r.status_message
        assert abs(r.force_residual) <= 1e-10 and r.residual <= 1e-12
        flash.append(r.dT_flash / mt.T0)
        hot = np.argmax(r.T)
        assert r.tau[hot] < mt.relaxation_time
    assert (flash or scheme == "paper") and max(flash, default=0.0) <= 0.2
    if (vbar, Fbar) == (10.0, 0.5):
        assert max(flash) >= 0.02  # a real coupling, not a trivially cold state
    if lam == 3e-7 and scheme == "continuum":
        assert max(flash) >= 0.1  # ΔT_flash/T0 up to 0.1 (issue 12), every solve converged


def test_full_contact_mean_temperature_follows_the_generalised_eq56():
    """Full contact with a uniform slope field is not available on a rough profile, so the
    check is the bracket of check_full_contact: the coupled mean temperature lies between
    Eq. 55 evaluated at the smallest and the largest site viscosity, and the exact root of
    the generalised Eq. 56 (θ = B φ(1 + θ)) lies inside the same bracket."""
    z = profile(1024, 0.7)
    mt = wlf(lam=1e-5)
    k = mt.stiffness(DX)
    vbar = 0.05
    FN = 2.0 * analytic.full_contact_min_force(z, k, vbar)
    r = m.slide(z, DX, mt, vbar=vbar, normal_force=FN, isothermal=False)
    assert r.n_contact == z.size and r.converged
    g = m.rms_slope(z, DX)
    B = analytic.full_contact_B(k, mt.relaxation_time, r.velocity, g, mt.lambda_star, DX, mt.T0)
    theta = analytic.theta_exact(B, mt)
    lo, hi = r.tau.min() / mt.relaxation_time, r.tau.max() / mt.relaxation_time
    assert B * lo <= r.dT_mean / mt.T0 <= B * hi
    assert B * lo * (1 - 1e-12) <= theta <= B * hi * (1 + 1e-12)
    assert analytic.theta_linearised(B, mt) == pytest.approx(theta, rel=0.05)


@pytest.mark.parametrize("kw,match", [
    (dict(wlf_c1=-1.0, wlf_c2=C2, T_ref=TG), "wlf_c1"),
    (dict(wlf_c1=C1, wlf_c2=0.0, T_ref=TG), "wlf_c2"),
    (dict(wlf_c1=C1, wlf_c2=C2, T_ref=400.0), "singularity"),
    (dict(wlf_c1=C1, wlf_c2=C2), "T_ref"),
])
def test_bad_wlf_constants(kw, match):
    with pytest.raises(m.ParameterError, match=match):
        m.Material(1e6, 1e4, viscosity_law="wlf", **kw)
    with pytest.raises(m.ParameterError, match="viscosity_law"):
        m.Material(1e6, 1e4, viscosity_law="arrhenius")
    with pytest.raises(m.ParameterError, match="need viscosity_law='wlf'"):
        m.Material(1e6, 1e4, wlf_c1=C1)


def test_cli_wlf_and_bad_constants(tmp_path):
    z = tmp_path / "z.npy"
    np.save(z, profile(256, 0.7))
    base = [sys.executable, "-m", "mdrflash.cli", "slide", "--profile", str(z), "--dx", str(DX),
            "--shear-modulus", "1e6", "--viscosity", "1e4", "--vbar", "1", "--Fbar", "5",
            "--lambda-star", "1e-6", "--json"]
    ok = subprocess.run(base + ["--wlf", str(C1), str(C2), str(TG)], capture_output=True,
                        text=True, timeout=600)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run(base + ["--wlf", str(C1), "-3", str(TG)], capture_output=True,
                         text=True, timeout=600)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "wlf_c2" in bad.stderr
    sing = subprocess.run(base + ["--wlf", str(C1), str(C2), "400"], capture_output=True,
                          text=True, timeout=600)
    assert sing.returncode == 2 and "singularity" in sing.stderr
    assert math.isfinite(float(__import__("json").loads(ok.stdout)["dT_flash"]))
