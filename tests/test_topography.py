"""Measured surfaces: line scans (read_profile) and the MDR substitute of 2-D maps.

Maps are synthesised here, independently of the library: an isotropic Gaussian random field
(or, for the spectrum-shape check, random phases with deterministic amplitudes) with
``C2(q) ∝ q^-2(H+1)`` on ``0 < |q| <= π/s`` (the inscribed circle), so that its MDR
substitute must have ``C1 ∝ q^-(2H+1)`` (:doc:`/model/surface` with the same H).
"""

import os
import subprocess
import sys

import numpy as np
import pytest
from scipy import integrate

import mdrflash as m
from mdrflash import topography as tp
from mdrflash.analytic import continuum_moments
from mdrflash.surface import realisation_rng, rms_height, rms_slope, spectral_amplitudes

S = 1e-6          # map pixel [m]
MAT = m.Material(1e6, 1e4)


def iso_map(n, hurst, rng, gaussian=True, rms=1e-6):
    """Periodic n×n map [m], pixel S, isotropic spectrum q^-2(H+1) on 0 < |q| <= π/S."""
    qx = 2 * np.pi * np.fft.fftfreq(n, S)
    q = np.hypot(qx[:, None], qx[None, :])
    c2 = np.zeros_like(q)
    band = (q > 0) & (q <= np.pi / S * (1 + 1e-12))
    c2[band] = q[band] ** (-2 * (hurst + 1))
    w = np.fft.fft2(rng.standard_normal((n, n)))      # Hermitian: the map is real
    if not gaussian:
        w /= np.abs(w)                                 # random phases, |amplitude| = sqrt(C2)
    h = np.fft.ifft2(w * np.sqrt(c2)).real
    return h * (rms / h.std())


def map_rms(h):
    return np.sqrt(np.mean((h - h.mean()) ** 2))


def fitted_exponent(spec, lo=8, hi=0.5):
    q, p = spec.q, spec.power
    sel = (q >= lo * q[0]) & (q <= hi * q[-1])
    return np.polyfit(np.log(q[sel]), np.log(p[sel]), 1)[0]


# --------------------------------------------------------------------------- Eq. 1 mapping

def test_mapping_conserves_both_moments_in_the_continuum():
    """∫ C1 dq = ∫∫ C2 d²q and ∫ q² C1 dq = ∫∫ |q|² C2 d²q, the 2-D side summed on a
    Cartesian grid (independent of the polar Jacobian that c1d_from_c2d encodes)."""
    q0 = 3.0
    c2 = lambda q: np.exp(-(q / q0) ** 2) * (1 + q * q)   # smooth in (qx, qy): the sum is exact
    qq = np.linspace(-12 * q0, 12 * q0, 1201)
    dq = qq[1] - qq[0]
    r = np.hypot(qq[:, None], qq[None, :])
    for power in (0, 2):
        two_d = np.sum(r ** power * c2(r)) * dq * dq
        one_d = integrate.quad(lambda q: q ** power * tp.c1d_from_c2d(q, c2(q)), 0, 12 * q0,
                               epsabs=0, epsrel=1e-13)[0]
        assert abs(one_d / two_d - 1) < 1e-10


@pytest.mark.parametrize("hurst", [-0.5, 0.3, 0.8, 1.5])
def test_mapped_power_law_has_the_1d_hurst_moments(hurst):
    """C2 ∝ q^-2(H+1) maps to C1 ∝ q^-(2H+1): its slope/height ratio is Eq. 5 with that H."""
    qa, qb = 1.0, 300.0
    c1 = lambda q: tp.c1d_from_c2d(q, q ** (-2 * (hurst + 1)))
    h2 = integrate.quad(c1, qa, qb, epsrel=1e-12, limit=200)[0]
    g2 = integrate.quad(lambda q: q * q * c1(q), qa, qb, epsrel=1e-12, limit=200)[0]
    ref = continuum_moments(1.0, hurst, qa, qb)["mean_square_slope"]
    assert abs(g2 / h2 / ref - 1) < 1e-9


# --------------------------------------------------------------------------- synthesis

@pytest.mark.parametrize("n", [64, 65])
def test_synthesis_uses_the_projects_phase_convention(n):
    """Same phases and Nyquist rule as surface.self_affine_profile (bit-for-bit realisations
    of the project's seeding)."""
    q, amp = spectral_amplitudes(n, 1e-6, 0.7)
    power = 2 * amp[1:] ** 2 / n ** 2
    if n % 2 == 0:
        power[-1] = amp[-1] ** 2 / n ** 2
    for r in (0, 3):
        z = tp.synthesise(power, n, realisation_rng(9, r))
        ref = m.self_affine_profile(n, 1e-6, 1.0, 0.7, rng=realisation_rng(9, r))
        assert np.max(np.abs(z / rms_height(z) - ref)) < 1e-12
        assert abs(np.mean(z * z) / power.sum() - 1) < 1e-12


# --------------------------------------------------------------------------- 2-D → 1-D

@pytest.mark.parametrize("hurst", [-0.5, 0.3, 0.8])
def test_substitute_moments_equal_the_maps(hurst):
    """Over M = 8 Gaussian maps (256²): RMS height equal to rounding, RMS slope (spectral,
    full gradient) per map within 2.5 %, and the mean ratio within 3 standard errors
    (std over the maps / sqrt(M)) of 1; the realisations (phase draws) of one map all have
    the same moments (Parseval); and the ratio's error is far below the maps' own
    map-to-map scatter of the RMS slope."""
    M, n = 8, 256
    ratio, g_map = [], []
    for i in range(M):
        h = iso_map(n, hurst, np.random.default_rng(100 + i))
        spec = tp.mdr_substitute_spectrum(h, n=n, dx=S, unit="m", pixel_size=S, periodic=True)
        inf = spec.info
        assert abs(inf["rms_height"] / map_rms(h) - 1) < 1e-12
        assert abs(inf["map_band_rms_height"] / map_rms(h) - 1) < 1e-12
        for r in range(3):
            z = spec.profile(seed=4, realisation=r).heights
            assert abs(rms_height(z) / inf["rms_height"] - 1) < 1e-12
            assert abs(rms_slope(z, S) / inf["rms_slope"] - 1) < 1e-12
        # C1 = 2π q C2 before the final scaling to the exact variance: a wrong factor or
        # power of q in the mapping shows here (measured 0.985-1.039 at 256²)
        assert abs(inf["normalisation"] - 1) < 0.05
        ratio.append(inf["rms_slope_spectral"] / inf["map_band_rms_gradient"])
        g_map.append(inf["map_band_rms_gradient"])
    ratio, g_map = np.array(ratio), np.array(g_map)
    se = ratio.std(ddof=1) / np.sqrt(M)
    assert np.all(np.abs(ratio - 1) < 0.025), ratio
    assert abs(ratio.mean() - 1) < 3 * se + 1e-4, (ratio.mean(), se)
    assert np.abs(ratio - 1).max() < 0.5 * g_map.std(ddof=1) / g_map.mean() + 2e-3


@pytest.mark.parametrize("hurst", [1.5, 2.5])
def test_substitute_slope_long_wave_dominated(hurst):
    """H > 1: the slope sits in the few longest waves; the lowest ring of the map mixes
    |q| = Δq and √2 Δq, which the chain of the same length holds at Δq only, so the
    substitute's RMS slope is a few % low (measured 2.6-5.5 % here), still inside the
    map-to-map scatter; the RMS height stays exact."""
    M, n = 8, 256
    ratio, g_map = [], []
    for i in range(M):
        h = iso_map(n, hurst, np.random.default_rng(100 + i))
        inf = tp.mdr_substitute_spectrum(h, n=n, dx=S, unit="m", pixel_size=S,
                                         periodic=True).info
        assert abs(inf["rms_height"] / map_rms(h) - 1) < 1e-12
        ratio.append(inf["rms_slope_spectral"] / inf["map_band_rms_gradient"])
        g_map.append(inf["map_band_rms_gradient"])
    ratio, g_map = np.array(ratio), np.array(g_map)
    assert -0.08 < ratio.mean() - 1 < 0.0
    assert abs(ratio.mean() - 1) < g_map.std(ddof=1) / g_map.mean()


@pytest.mark.parametrize("hurst", [-0.5, 0.3, 0.8, 1.5, 2.5])
def test_substitute_spectrum_has_the_1d_exponent(hurst):
    """Deterministic-amplitude map: fitted exponent of the chain's mode powers is
    -(2H+1) within 0.01 (bins 8..K/2); Gaussian maps: the mean over 8 maps within 3 SE."""
    h = iso_map(256, hurst, np.random.default_rng(1), gaussian=False)
    spec = tp.mdr_substitute_spectrum(h, n=256, dx=S, unit="m", pixel_size=S, periodic=True)
    assert abs(fitted_exponent(spec) + (2 * hurst + 1)) < 0.01
    fits = [fitted_exponent(tp.mdr_substitute_spectrum(
        iso_map(256, hurst, np.random.default_rng(200 + i)), n=256, dx=S, unit="m",
        pixel_size=S, periodic=True)) for i in range(8)]
    se = np.std(fits, ddof=1) / np.sqrt(8)
    assert abs(np.mean(fits) + (2 * hurst + 1)) < 3 * se + 0.01


def test_substitute_on_other_chains_keeps_the_band_variance():
    """A chain 4x longer and twice finer than the map: modes outside the map's band are
    zero, the height is the map's, the slope within 2 %. A chain half as long and twice
    coarser: the height is the map's variance inside the chain's band, exactly."""
    h = iso_map(128, 0.7, np.random.default_rng(5))
    long = tp.mdr_substitute_spectrum(h, n=1024, dx=S / 2, unit="m", pixel_size=S,
                                      periodic=True)
    q_map_lo = 2 * np.pi / (128 * S) / 2
    assert np.all(long.power[(long.q < q_map_lo) | (long.q > np.pi / S)] == 0)
    assert abs(long.info["rms_height"] / map_rms(h) - 1) < 1e-12
    assert abs(long.info["rms_slope_spectral"] / long.info["map_band_rms_gradient"] - 1) < 0.02
    short = tp.mdr_substitute_spectrum(h, n=32, dx=2 * S, unit="m", pixel_size=S, periodic=True)
    qx = 2 * np.pi * np.fft.fftfreq(128, S)
    q = np.hypot(qx[:, None], qx[None, :])
    v = np.abs(np.fft.fft2(h)) ** 2 / 128.0 ** 4
    lo, hi = np.pi / (32 * 2 * S), np.pi / (2 * S)
    band_var = v[(q >= lo) & (q <= hi)].sum()
    assert abs(short.info["rms_height"] ** 2 / band_var - 1) < 1e-12
    assert 0 < short.info["variance_fraction"] < 1


def test_non_periodic_map_keeps_height_and_slope():
    """Four 256² cuts of a periodic 1024² map (H = 0.8): with the default Hann window the
    substitute has each cut's detrended RMS height (exactly, less the corners' share) and
    the parent's RMS slope in the cut's band within 10 % (measured 0.97-1.05); without a
    window the leakage of the cut's edges inflates the slope (measured 1.9-3.2x)."""
    big = iso_map(1024, 0.8, np.random.default_rng(7))
    qx = 2 * np.pi * np.fft.fftfreq(1024, S)
    q = np.hypot(qx[:, None], qx[None, :])
    v = np.abs(np.fft.fft2(big)) ** 2 / 1024.0 ** 4
    band = (q >= np.pi / (256 * S)) & (q <= np.pi / S)
    g_parent = np.sqrt(np.sum(q[band] ** 2 * v[band]))
    for k in range(4):
        cut = big[k * 256:(k + 1) * 256, 256 * (k % 2):256 * (k % 2 + 1)]
        x = (np.arange(256) - 127.5) * S
        X, Y = np.meshgrid(x, x, indexing="ij")
        A = np.stack([np.ones(X.size), X.ravel(), Y.ravel()], 1)
        detrended = cut.ravel() - A @ np.linalg.lstsq(A, cut.ravel(), rcond=None)[0]
        hann = tp.mdr_substitute_spectrum(cut, n=256, dx=S, unit="m", pixel_size=S).info
        bare = tp.mdr_substitute_spectrum(cut, n=256, dx=S, unit="m", pixel_size=S,
                                          window="none").info
        var = np.mean(detrended ** 2)        # all of it but the corners' (q > π/S) share
        assert abs(hann["rms_height"] ** 2 / (hann["variance_fraction"] * var) - 1) < 1e-9
        assert hann["variance_fraction"] > 0.999
        assert abs(hann["rms_slope_spectral"] / g_parent - 1) < 0.10
        assert bare["rms_slope_spectral"] / g_parent > 1.5


def test_substitute_realisations_are_reproducible_one_by_one(tmp_path):
    h = iso_map(64, 0.7, np.random.default_rng(2))
    kw = dict(n=300, dx=S, unit="m", pixel_size=S)
    a = m.mdr_substitute_profile(h, seed=7, realisation=3, **kw)
    b = m.mdr_substitute_profile(h, seed=7, realisation=3, **kw)
    c = m.mdr_substitute_profile(h, seed=7, realisation=2, **kw)
    assert np.array_equal(a.heights, b.heights) and not np.allclose(a.heights, c.heights)
    assert a.info["window"] == "hann" and a.info["seed"] == 7 and a.info["realisation"] == 3
    path = tmp_path / "map.npy"
    np.save(path, h * 1e6)
    for r in (3, 2):
        z = tp.profile_for_realisation(str(path), n=300, dx=S, seed=7, realisation=r,
                                       unit="um", pixel_size=1.0)
        ref = a if r == 3 else c
        assert np.max(np.abs(z - ref.heights)) < 1e-12 * np.abs(ref.heights).max()


def test_substitute_slides():
    h = iso_map(128, 0.7, np.random.default_rng(3))
    p = m.mdr_substitute_profile(h, n=256, dx=S, seed=1, unit="m", pixel_size=S, periodic=True)
    r = m.slide(p.heights, p.dx, MAT, vbar=0.3, Fbar=2.0)
    assert r.converged and 0 < r.n_contact < p.n


# --------------------------------------------------------------------------- line scans

def scan(npts=1000, hurst=0.8, seed=3, offset=0):
    """A non-periodic piece of a long periodic profile [m], pixel S."""
    z = m.self_affine_profile(2 ** 14, S, 1e-6, hurst, seed=seed)
    return z[offset:offset + npts]


def test_closing_tilt_keeps_every_measured_step():
    """Ring steps are the measured steps minus their mean t (the seam step is the scan's
    last); RMS slope obeys g_ring² = g_lsq² - (t - t_lsq)² (the smallest of any tilt)."""
    raw = scan() + 2e-7 + 3e-4 * np.arange(1000) * S
    p = m.read_profile(raw, unit="m", pixel_size=S)
    steps = np.diff(raw) / S
    t = steps.mean()
    assert p.n == 999 and p.info["periodisation"] == "closing tilt"
    assert abs(p.info["closing_tilt"] / t - 1) < 1e-12
    ring = (np.roll(p.heights, -1) - p.heights) / S
    assert np.max(np.abs(ring - (steps - t))) < 1e-9 * np.abs(steps).max()
    g2 = p.info["rms_slope_lsq"] ** 2 - (t - p.info["lsq_tilt"]) ** 2
    assert abs(p.info["rms_slope"] ** 2 / g2 - 1) < 1e-10
    assert p.info["rms_slope_change"] <= 0
    assert abs(np.mean(p.heights)) < 1e-12 * p.info["rms_height"]


def test_curvature_detrend_removes_a_parabola():
    x = np.arange(800) * S
    base = scan(800)
    bowl = 5e-6 * ((x - x.mean()) / x.max()) ** 2
    p1 = m.read_profile(base + bowl, unit="m", pixel_size=S, detrend="curvature")
    p0 = m.read_profile(base - np.polyval(np.polyfit(x, base, 2), x), unit="m", pixel_size=S)
    assert np.max(np.abs(p1.heights - p0.heights)) < 1e-9 * p0.info["rms_height"]


def test_units_and_sign_are_kept():
    raw = scan(500)
    p_m = m.read_profile(raw, unit="m", pixel_size=S)
    p_nm = m.read_profile(raw * 1e9, unit="nm", pixel_size=1e3)
    p_um = m.read_profile(raw * 1e6, unit="\u00b5m", pixel_size=1.0)
    for p in (p_nm, p_um):
        assert abs(p.dx / S - 1) < 1e-12
        assert np.max(np.abs(p.heights - p_m.heights)) < 1e-12 * p_m.info["rms_height"]
    i = int(np.argmax(raw[:-1]))          # the highest measured peak is the highest z
    assert int(np.argmax(p_m.heights)) == i


def test_resampling_is_linear_between_measured_points():
    """A triangle wave is piecewise linear: resampled values lie on it exactly; a periodic
    profile resampled at 2 pixels is every other sample."""
    x = np.arange(401) * S
    tri = 1e-6 * np.abs(((x / (40 * S)) % 2) - 1)
    p = m.read_profile(tri, unit="m", pixel_size=S, dx=2.5 * S)
    assert p.n == 160                               # 400 pixels = 160 x 2.5 pixels
    xr = np.arange(p.n + 1) * 2.5 * S
    on_line = 1e-6 * np.abs(((xr / (40 * S)) % 2) - 1)
    t = (on_line[-1] - on_line[0]) / (p.n * 2.5 * S)
    ref = on_line[:-1] - t * xr[:-1]
    assert np.max(np.abs(p.heights - (ref - ref.mean()))) < 1e-18
    assert p.info["resampled"] and p.info["length_dropped"] == pytest.approx(0.0, abs=1e-12)
    z = m.self_affine_profile(512, S, 1e-6, 0.7, seed=2)
    q = m.read_profile(z, unit="m", pixel_size=S, periodic=True, dx=2 * S)
    assert q.n == 256 and np.max(np.abs(q.heights - (z[::2] - z[::2].mean()))) < 1e-20
    with pytest.raises(m.ParameterError, match="divide the period"):
        m.read_profile(z, unit="m", pixel_size=S, periodic=True, dx=3 * S)


def test_nonuniform_xy_text_needs_dx(tmp_path):
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.uniform(0.5, 1.5, 300))
    h = np.sin(x / 7.0) * 0.2
    path = tmp_path / "scan.csv"
    np.savetxt(path, np.c_[x, h], delimiter=",", header="x [um], height [um]")
    with pytest.raises(m.ParameterError, match="not uniformly spaced"):
        m.read_profile(str(path), unit="um")
    p = m.read_profile(str(path), unit="um", dx=1e-6)
    xr = (x[0] + np.arange(p.n + 1)) * 1e-6
    ref = np.interp(xr, x * 1e-6, h * 1e-6)
    t = (ref[-1] - ref[0]) / (p.n * 1e-6)
    ref = ref[:-1] - t * (xr[:-1] - xr[0])
    assert np.max(np.abs(p.heights - (ref - ref.mean()))) < 1e-15


def test_mdrflash_surface_file_reads_back_as_it_was(tmp_path, capsys):
    from mdrflash.cli import main
    for name in ("z.txt", "z.npy"):
        out = tmp_path / name
        assert main(["surface", "--n", "256", "--dx", "2e-6", "--rms-height", "1e-6",
                     "--hurst", "0.7", "--seed", "4", "--out", str(out)]) == 0
        p = m.read_profile(str(out))
        z = m.self_affine_profile(256, 2e-6, 1e-6, 0.7, seed=4)
        assert p.dx == 2e-6 and p.info["periodisation"] == "periodic input"
        assert np.max(np.abs(p.heights - (z - z.mean()))) < 1e-20
    capsys.readouterr()


@pytest.mark.parametrize("bad, kw, match", [
    (np.r_[np.ones(20), np.nan], dict(unit="m", pixel_size=S), "NaN"),
    (np.ma.masked_array(np.ones(20), mask=np.r_[np.zeros(19, bool), True]),
     dict(unit="m", pixel_size=S), "missing"),
    (np.ones(20), dict(unit="furlong", pixel_size=S), "unknown length unit"),
    (np.ones(20), dict(pixel_size=S), "no length unit"),
    (np.ones(20), dict(unit="m"), "no pixel size"),
    (np.ones(5), dict(unit="m", pixel_size=S), "at least"),
    (np.ones((20, 20)), dict(unit="m", pixel_size=S), "mdr_substitute_profile"),
    (np.ones(20), dict(unit="m", pixel_size=S, line=2), "line= is for 2-D"),
    (np.ones(20), dict(unit="m", pixel_size=S, detrend="quartic"), "detrend"),
    (np.ones(20), dict(unit="m", pixel_size=S, periodic=True, detrend="curvature"), "periodic"),
])
def test_bad_line_scans_are_refused(bad, kw, match):
    with pytest.raises(m.ParameterError, match=match):
        m.read_profile(bad, **kw)


def test_bad_maps_are_refused():
    h = iso_map(32, 0.7, np.random.default_rng(0))
    with pytest.raises(m.ParameterError, match="line scan"):
        m.mdr_substitute_profile(h[:, 0], n=64, dx=S, seed=0, unit="m", pixel_size=S)
    hn = h.copy()
    hn[3, 4] = np.nan
    with pytest.raises(m.ParameterError, match="NaN"):
        m.mdr_substitute_profile(hn, n=64, dx=S, seed=0, unit="m", pixel_size=S)
    with pytest.raises(m.ParameterError, match="no length unit"):
        m.mdr_substitute_profile(h, n=64, dx=S, seed=0, pixel_size=S)
    with pytest.raises(m.ParameterError, match="miss the map's band"):
        m.mdr_substitute_profile(h, n=4, dx=1e-2, seed=0, unit="m", pixel_size=S)
    with pytest.raises(m.ParameterError, match="single realisation"):
        tp.profile_for_realisation(scan(100), n=99, dx=S, seed=0, realisation=1, unit="m",
                                   pixel_size=S)
    line = h[:, 3]
    p = m.read_profile(h, unit="m", pixel_size=S, line=3)
    assert p.n == 31 and p.info["n_measured"] == 32 and abs(p.heights[1] - p.heights[0] - (
        line[1] - line[0] - (line[-1] - line[0]) / 31)) < 1e-20


def test_plain_arrays_work_without_surfacetopography(tmp_path):
    """The numpy paths never import SurfaceTopography (blocked here); a file that needs it
    gets a one-line ParameterError saying how to install it."""
    fake = tmp_path / "map.x3p"
    fake.write_bytes(b"PK not really")
    code = ("import sys, numpy as np\n"
            "sys.modules['SurfaceTopography'] = None\n"
            "import mdrflash as m\n"
            "h = np.random.default_rng(0).standard_normal((32, 32)) * 1e-6\n"
            "p = m.mdr_substitute_profile(h, n=64, dx=1e-6, seed=1, unit='m', pixel_size=1e-6)\n"
            "q = m.read_profile(h[:, 0], unit='m', pixel_size=1e-6)\n"
            "assert p.n == 64 and q.n == 31\n"
            "try:\n"
            "    m.read_profile(sys.argv[1])\n"
            "except m.ParameterError as e:\n"
            "    print(type(e).__name__, e)\n")
    root = os.path.dirname(os.path.dirname(os.path.abspath(m.__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    out = subprocess.run([sys.executable, "-c", code, str(fake)], capture_output=True,
                         text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("OptionalDependencyError") and "[topography]" in out.stdout


def test_missing_surfacetopography_is_a_clear_error(tmp_path, monkeypatch):
    path = tmp_path / "scan.x3p"
    path.write_bytes(b"not really")
    monkeypatch.setitem(sys.modules, "SurfaceTopography", None)
    with pytest.raises(tp.OptionalDependencyError, match=r"pip install .*topography"):
        m.read_profile(str(path))


# --------------------------------------------------------------------------- SurfaceTopography

@pytest.fixture(scope="module")
def st():
    return pytest.importorskip("SurfaceTopography")


def test_line_scan_round_trips_give_the_same_state(st, tmp_path):
    """A periodic profile written by SurfaceTopography (NetCDF and its text matrix format,
    in µm) and read back gives the slide state of the array it came from."""
    n, dx = 512, 2e-6
    z = m.self_affine_profile(n, dx, 1e-6, 0.7, seed=8)
    ref = m.slide(z, dx, MAT, velocity=1e-3, normal_force=2e-5)
    line = st.UniformLineScan(z * 1e6, n * dx * 1e6, unit="\u00b5m", periodic=True)
    line.to_netcdf(str(tmp_path / "scan.nc"))
    line.to_matrix(str(tmp_path / "scan.txt"))
    for path, kw in ((tmp_path / "scan.nc", {}), (tmp_path / "scan.txt", {"periodic": True})):
        p = m.read_profile(str(path), dx=dx, **kw)
        assert p.info["unit"] == "\u00b5m" and not p.info["resampled"]
        r = m.slide(p.heights, p.dx, MAT, velocity=1e-3, normal_force=2e-5)
        assert r.n_contact == ref.n_contact
        for key in ("mu", "tangential_force", "contact_fraction"):
            assert abs(getattr(r, key) / getattr(ref, key) - 1) < 1e-10, key
        assert abs((r.indentation - ref.indentation) - z.mean()) < 1e-10 * abs(ref.indentation)
    obj = m.read_profile(line)
    assert obj.dx == pytest.approx(dx, rel=1e-15)


def test_map_round_trips_give_the_same_substitute(st, tmp_path):
    """NetCDF, x3p and Gwyddion files of a map (µm) give the substitute of the array."""
    h = iso_map(64, 0.7, np.random.default_rng(4))
    kw = dict(n=128, dx=S, seed=3, realisation=1)
    ref = m.mdr_substitute_profile(h, unit="m", pixel_size=S, periodic=True, **kw)
    topo = st.Topography(h * 1e6, (64.0, 64.0), unit="\u00b5m", periodic=True)
    p = m.mdr_substitute_profile(topo, **kw)
    assert np.max(np.abs(p.heights - ref.heights)) < 1e-12 * np.abs(ref.heights).max()
    for name, writer in (("map.nc", topo.to_netcdf), ("map.x3p", topo.to_x3p),
                         ("map.gwy", topo.to_gwy)):
        writer(str(tmp_path / name))
        p = m.mdr_substitute_profile(str(tmp_path / name), periodic=True, **kw)
        assert np.max(np.abs(p.heights - ref.heights)) < 1e-12 * np.abs(ref.heights).max(), name


def test_surfacetopography_inputs_are_checked(st, tmp_path):
    hn = np.ones((16, 16))
    hn[2, 3] = np.nan
    with pytest.raises(m.ParameterError, match="missing"):
        m.mdr_substitute_profile(st.Topography(hn, (16.0, 16.0), unit="m"), n=32, dx=1.0,
                                 seed=0)
    with pytest.raises(m.ParameterError, match="no length unit"):
        m.read_profile(st.UniformLineScan(np.arange(20.0), 20.0))
    with pytest.raises(m.ParameterError, match="states its unit"):
        m.read_profile(st.UniformLineScan(np.arange(20.0), 20.0, unit="nm"), unit="m")
    xy = tmp_path / "xy.txt"
    np.savetxt(xy, np.c_[np.arange(40.0), np.sin(np.arange(40.0))])
    with pytest.raises(m.ParameterError, match="no length unit"):
        m.read_profile(str(xy), reader="surfacetopography")
    a = m.read_profile(str(xy), reader="surfacetopography", unit="nm")
    b = m.read_profile(str(xy), reader="plain", unit="nm")
    assert a.dx == b.dx and np.max(np.abs(a.heights - b.heights)) < 1e-22
    bad = tmp_path / "bad.opd"
    bad.write_bytes(b"\x00garbage" * 10)
    with pytest.raises(m.ParameterError, match="cannot read"):
        m.read_profile(str(bad))
    x = np.cumsum(np.random.default_rng(1).uniform(0.5, 1.5, 100))
    nu = st.NonuniformLineScan(x, np.sin(x), unit="um")
    with pytest.raises(m.ParameterError, match="not uniformly spaced"):
        m.read_profile(nu)
    assert m.read_profile(nu, dx=1e-6).n == int(np.floor(x[-1] - x[0]))


def test_worked_example_runs(st):
    """examples/measured_surface/run.py, quick: x3p map -> substitute -> thermal slide."""
    import importlib.util
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    path = os.path.join(root, "examples", "measured_surface", "run.py")
    spec = importlib.util.spec_from_file_location("measured_surface_run", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.run(quick=True)
    sub = out["substitute"]
    assert sub["unit"] == "m" and sub["map_shape"] == (160, 160) and sub["window"] == "hann"
    assert abs(sub["rms_height"] ** 2 / (sub["variance_fraction"] * sub["map_rms_height"] ** 2)
               - 1) < 1e-6
    for row in out["per_realisation"] + [out["line_scan"]]:
        assert row["converged"] and row["dT_flash"] >= row["dT_mean"] > 0
    assert out["line_scan"]["n"] == 499 and out["line_scan"]["rms_slope_change"] <= 0


def test_sweep_over_a_measured_surface(tmp_path):
    """``[surface] topography = "FILE"`` (a relative path, to the TOML file) replaces hurst and
    rms_height; realisations are phase draws of the map's MDR substitute, each re-created
    alone bit for bit and equal to the direct solve; the file's content is in the hash."""
    import shutil

    from mdrflash import sweep as sw
    from mdrflash.topography import profile_for_realisation
    src = os.path.join(os.path.dirname(__file__), "..", "examples", "measured_surface",
                       "sample_map.x3p")
    shutil.copy(src, tmp_path / "map.x3p")
    toml = tmp_path / "s.toml"
    toml.write_text('[surface]\nn = 256\ndx = 2e-6\nrealisations = 3\nseed = 4\n'
                    'topography = "map.x3p"\n[material]\nshear_modulus = 1e6\n'
                    'viscosity = 1e4\nlambda_star = 1e-6\n[axes]\nvbar = [0.3, 3.0]\n'
                    'Fbar = [5.0]\n')
    cfg = sw.SweepConfig.from_toml(toml)
    assert cfg.dims == ("vbar", "Fbar", "realisation")
    ds = sw.run_sweep(cfg, progress=False)
    z = profile_for_realisation(str(tmp_path / "map.x3p"), n=256, dx=2e-6, seed=4, realisation=1)
    direct = m.slide(z, 2e-6, m.Material(1e6, 1e4, lambda_star=1e-6), vbar=3.0, Fbar=5.0,
                     isothermal=False)
    assert float(ds["mu"].sel(vbar=3.0, Fbar=5.0, realisation=1)) == direct.mu
    assert sw.run_point(cfg, vbar=0.3, Fbar=5.0, realisation=2)["mu"] == float(
        ds["mu"].sel(vbar=0.3, Fbar=5.0, realisation=2))
    h0 = cfg.config_hash()
    with open(tmp_path / "map.x3p", "ab") as fh:
        fh.write(b"\0")
    assert sw.SweepConfig.from_toml(toml).config_hash() != h0


def test_sweep_topography_bad_combinations(tmp_path):
    from mdrflash import sweep as sw
    base = {"surface": {"n": 64, "dx": 2e-6, "realisations": 1, "seed": 1},
            "material": {"shear_modulus": 1e6, "viscosity": 1e4},
            "axes": {"vbar": [1.0], "Fbar": [1.0]}}
    with pytest.raises(m.ParameterError, match="give hurst and rms_height"):
        sw.SweepConfig.from_dict(base)
    d = {**base, "surface": {**base["surface"], "topography": str(tmp_path / "none.x3p")}}
    with pytest.raises(m.ParameterError, match="not found"):
        sw.SweepConfig.from_dict(d)
    src = os.path.join(os.path.dirname(__file__), "..", "examples", "measured_surface",
                       "sample_map.x3p")
    d = {**base, "surface": {**base["surface"], "topography": src, "hurst": 0.7,
                             "rms_height": 1e-6}}
    with pytest.raises(m.ParameterError, match="replaces hurst"):
        sw.SweepConfig.from_dict(d)
