"""Self-affine profiles (:doc:`/model/surface`) and the spectral moments of Eqs. 4-6."""

import numpy as np
import pytest
from scipy.integrate import quad

import mdrflash as m
from mdrflash import analytic
from mdrflash.surface import realisation_rng

HURSTS = [-1.0, -0.5, 0.0, 0.7, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("hurst", HURSTS)
@pytest.mark.parametrize("n", [1024, 1001])
def test_rms_mean_periodicity(hurst, n):
    z = m.self_affine_profile(n, 2e-6, 1e-6, hurst, seed=3)
    assert z.shape == (n,)
    assert abs(np.sqrt(np.mean(z ** 2)) - 1e-6) <= 1e-15
    assert abs(z.mean()) <= 1e-20
    # periodic: the spectrum has only integer harmonics of 2π/L, so the profile continued by
    # one period is the band-limited interpolant itself: the Fourier series evaluated at
    # x = L reproduces z[0]
    B = np.fft.rfft(z)
    k = np.arange(len(B))
    w = np.where((k == 0) | ((n % 2 == 0) & (k == n // 2)), 1.0, 2.0)
    series_at = lambda x: np.sum(w * np.real(B * np.exp(2j * np.pi * k * x / n))) / n  # noqa: E731
    assert abs(series_at(n) - z[0]) <= 1e-18
    assert abs(series_at(0.0) - z[0]) <= 1e-18


@pytest.mark.parametrize("hurst", HURSTS)
def test_psd_slope(hurst):
    """Deterministic amplitudes: the periodogram follows q^-(2H+1) exactly (fit tol 1e-6)."""
    n = 4096
    z = m.self_affine_profile(n, 2e-6, 1e-6, hurst, seed=5)
    P = np.abs(np.fft.rfft(z)) ** 2
    q = np.arange(len(P))
    # rounding of the FFT is ~1e-16 of the largest amplitude: fit where that is negligible
    keep = (q > 0) & (P > 1e-16 * P[1:].max())
    assert keep.sum() > 100
    slope = np.polyfit(np.log(q[keep]), np.log(P[keep]), 1)[0]
    assert abs(slope + (2 * hurst + 1)) <= 1e-6
    assert P[0] <= 1e-20 * P[1:].max()


def test_nyquist_real_and_amplitude_deterministic():
    n = 64
    a = np.abs(np.fft.rfft(m.self_affine_profile(n, 1.0, 1.0, 0.5, seed=1)))
    b = np.abs(np.fft.rfft(m.self_affine_profile(n, 1.0, 1.0, 0.5, seed=2)))
    assert np.allclose(a[1:], b[1:], rtol=1e-12, atol=0)
    assert abs(np.fft.rfft(m.self_affine_profile(n, 1.0, 1.0, 0.5, seed=1))[-1].imag) <= 1e-12


def test_seed_reproducible_and_distinct():
    a = m.self_affine_profile(512, 2e-6, 1e-6, 0.7, seed=42)
    b = m.self_affine_profile(512, 2e-6, 1e-6, 0.7, seed=42)
    c = m.self_affine_profile(512, 2e-6, 1e-6, 0.7, seed=43)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-7
    r1 = m.self_affine_profile(512, 2e-6, 1e-6, 0.7, rng=realisation_rng(1, 7))
    stack = m.self_affine_profiles(512, 2e-6, 1e-6, 0.7, 8, seed=1)
    assert np.array_equal(stack[7], r1)


@pytest.mark.parametrize("hurst", HURSTS + [0.3, 1.7])
def test_discrete_slope_equals_parseval(hurst):
    """The discrete RMS slope equals the discrete Parseval sum (phases drop out): exact."""
    for n in (1000, 1024):
        z = m.self_affine_profile(n, 2e-6, 1e-6, hurst, seed=9)
        expect = analytic.discrete_rms_slope_expected(n, 2e-6, 1e-6, hurst)
        assert abs(m.rms_slope(z, 2e-6) - expect) <= 1e-12 * expect


@pytest.mark.parametrize("hurst", HURSTS + [0.3, 1e-7, 1 - 1e-7])
def test_continuum_moments_against_quadrature(hurst):
    qi, qf = 2 * np.pi / 1e-2, np.pi / 2e-6
    mom = analytic.continuum_moments(1e-6, hurst, qi, qf)
    # independent evaluation in log q: ∫ q^a dq = ∫ exp((a+1) s) ds
    i0 = quad(lambda s: np.exp(-2 * hurst * s), np.log(qi), np.log(qf), epsabs=0, epsrel=1e-13, limit=200)[0]
    i2 = quad(lambda s: np.exp((2 - 2 * hurst) * s), np.log(qi), np.log(qf), epsabs=0, epsrel=1e-13, limit=200)[0]
    expect = 1e-12 * i2 / i0
    assert abs(mom["mean_square_slope"] - expect) <= 1e-9 * expect


def test_continuum_limits_eq6():
    """Eq. 6 for q_f/q_i -> infinity (r = 1e-10)."""
    h, qf = 1e-6, 1.0
    qi = 1e-10
    r = qi / qf
    for H in (-1.0, -0.5):
        ms = analytic.continuum_moments(h, H, qi, qf)["mean_square_slope"]
        assert abs(ms - h ** 2 * qf ** 2 * (-H) / (1 - H)) <= 1e-6 * ms
    for H in (0.3, 0.7):
        ms = analytic.continuum_moments(h, H, qi, qf)["mean_square_slope"]
        assert abs(ms - h ** 2 * qf ** 2 * H / (1 - H) * r ** (2 * H)) <= 1e-4 * ms
    for H in (2.0, 3.0):
        ms = analytic.continuum_moments(h, H, qi, qf)["mean_square_slope"]
        assert abs(ms - h ** 2 * qi ** 2 * H / (H - 1)) <= 1e-6 * ms


def test_continuum_continuous_through_0_and_1():
    qi, qf = 1.0, 1e4
    for H0 in (0.0, 1.0):
        a = analytic.continuum_moments(1.0, H0, qi, qf)["rms_slope"]
        for dH in (1e-6, -1e-6):
            b = analytic.continuum_moments(1.0, H0 + dH, qi, qf)["rms_slope"]
            assert abs(a - b) <= 1e-4 * a


@pytest.mark.parametrize("hurst", HURSTS)
def test_discrete_vs_continuum_band(hurst):
    """Like is not like: the discrete slope is below Eq. 5 by a bounded factor.

    Two known effects, each checked here within a stated band: for H < 1/2 the finite
    difference turns q² into (2 sin(q dx/2)/dx)² (4/π² at q_f); for H > 0 the height sum over
    integer harmonics exceeds the integral from q_i (rectangle rule at the long-wave end).
    Ratio discrete/continuum must lie in [0.55, 1.0] at n = 2^14.
    """
    n = 2 ** 14
    disc = analytic.discrete_rms_slope_expected(n, 2e-6, 1e-6, hurst)
    cont = analytic.continuum_rms_slope(1e-6, hurst, n, 2e-6)
    assert 0.55 <= disc / cont <= 1.0


@pytest.mark.parametrize("bad", [dict(hurst=3.5), dict(hurst=-1.01), dict(n=1), dict(dx=0.0),
                                 dict(rms_height=-1.0), dict(dx=float("nan"))])
def test_bad_input(bad):
    kw = dict(n=100, dx=2e-6, rms_height=1e-6, hurst=0.7)
    kw.update(bad)
    name = list(bad)[0]
    with pytest.raises(m.ParameterError, match=name):
        m.self_affine_profile(seed=1, **kw)
