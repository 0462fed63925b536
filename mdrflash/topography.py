"""Measured surfaces on the periodic chain: line scans and the MDR substitute of 2-D maps.

Two entry points:

* :func:`read_profile` turns a measured **line scan** into a profile for :func:`mdrflash.slide`
  (units converted to metres, detrended, resampled to ``dx``, made periodic).
* :func:`mdr_substitute_profile` turns a 2-D **map** into the 1-D MDR substitute profile whose
  spectrum is the map's isotropic spectrum mapped to one dimension (Eq. 1), so that its RMS
  height and RMS slope are those of the map; random phases, reproducible realisation by
  realisation with :func:`mdrflash.surface.realisation_rng`.

Both return a :class:`Profile` (``heights`` [m], ``dx`` [m], ``source``, ``info``), so
``mdrflash.slide(p.heights, p.dx, material, ...)`` just works.

Conventions
-----------
* Heights are returned in metres, positive **towards the elastomer** (:doc:`/model/surface`). A
  profilometer or AFM measures the height of the counter surface above its mean plane, peaks
  up; the elastomer lies on top, so a measured peak is a peak of ``z``: the sign is kept. The
  scan's x axis is the chain's x axis: the rigid surface moves in +x relative to the elastomer
  (reverse the scan, ``heights[::-1]``, to slide the other way).
* Units: a SurfaceTopography object or file carries one length unit for heights and lateral
  sizes; it is converted with :data:`UNIT_FACTORS`. Files and arrays that state no unit are
  refused unless the caller states it (``unit=``). ``pixel_size`` is in the same unit as the
  heights (SurfaceTopography's convention); ``dx`` is always in metres.
* Maps: ``heights[ix, iy]`` with the first index along x (SurfaceTopography's order).
* Spectra (own numpy code, always, with or without SurfaceTopography installed, so the numbers
  do not depend on what is installed): periodogram of the detrended (and, for non-periodic
  maps, Hann-windowed) map, ``v_m = |FFT(h)_m|² / (nx ny)²`` for each wave vector ``q_m``, so
  that ``Σ_{m≠0} v_m`` is the variance (Parseval); ``C2(q) = <v_m> / (Δq_x Δq_y)`` its
  average over a ring of radius ``q`` (variance per unit area of wave-vector space).
* The 2-D → 1-D rule (Eq. 1 of Heise 2015; T. Geike and V. L. Popov, Phys. Rev. E 76,
  036710 (2007), ``C1D(q) = π q C2D(q)`` for isotropic surfaces with the two-sided 1-D
  spectrum): the one-sided 1-D spectral density is the map's variance per unit ``|q|``,
  ``C1(q) = 2π q C2(q)``. Then ``∫ C1 dq = ∫ C2 d²q`` (RMS height) and
  ``∫ q² C1 dq = ∫ |q|² C2 d²q`` (mean-square **gradient**,
  ``<|∇h|²> = <h_x²> + <h_y²>``)
  hold identically in the continuum. The RMS slope of the substitute is the map's full
  gradient, ``√2`` times the RMS slope of a line scan of an isotropic surface.
"""

import dataclasses
import functools
import os

import numpy as np

from .errors import ParameterError, check_finite_positive
from .surface import _check_n, realisation_rng, rms_height, rms_slope

#: length units understood [m per unit]; SurfaceTopography writes "µm" with the micro sign
UNIT_FACTORS = {"km": 1e3, "m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "\u00b5m": 1e-6,
                "\u03bcm": 1e-6, "nm": 1e-9, "\u00c5": 1e-10, "A": 1e-10, "pm": 1e-12}
#: fewest sites of a profile on the ring (after resampling and closing)
MIN_POINTS = 8
#: relative tolerance of "uniform spacing" and of "dx equals the file's pixel size"
SPACING_RTOL = 1e-6
DETREND_MODES = ("tilt", "curvature")
READERS = ("auto", "plain", "surfacetopography")
WINDOWS = ("auto", "hann", "none")
PLAIN_SUFFIXES = (".npy", ".txt", ".csv", ".dat")
_MDRFLASH_HEADER = "mdrflash surface heights [m]"


class OptionalDependencyError(ParameterError, ImportError):
    """A feature needs SurfaceTopography, which is not installed."""


@dataclasses.dataclass(frozen=True)
class Profile:
    """A profile ready for the chain.

    Attributes
    ----------
    heights : ndarray, shape (n,)
        Heights ``z_i`` [m], positive towards the elastomer, periodic with period ``n dx``,
        zero mean.
    dx : float
        Site spacing [m].
    source : str
        Where it came from (file path or object type).
    info : dict
        What was done to it: unit and factor, detrending, periodisation and its effect,
        resampling, moments (see :func:`read_profile` and :func:`mdr_substitute_profile`).
    """

    heights: np.ndarray
    dx: float
    source: str
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def n(self):
        """Number of sites."""
        return len(self.heights)


@dataclasses.dataclass(frozen=True)
class SubstituteSpectrum:
    """Deterministic amplitudes of the MDR substitute of a map on a chain of ``n`` sites.

    Attributes
    ----------
    n : int
        Number of sites.
    dx : float
        Site spacing [m].
    q : ndarray, shape (n//2,)
        Wave numbers ``q_k = 2π k/(n dx)``, ``k = 1..n//2`` [1/m].
    power : ndarray, shape (n//2,)
        Variance carried by mode ``k`` [m²]: ``∫ C1(q) dq`` over the mode's bin
        ``[q_k - Δq/2, q_k + Δq/2]`` (the last bin ends at ``π/dx``), times
        ``info["normalisation"]``. ``Σ power`` is the
        substitute's mean-square height.
    source : str
        Where the map came from.
    info : dict
        Map and substitute moments (see :func:`mdr_substitute_profile`).
    """

    n: int
    dx: float
    q: np.ndarray
    power: np.ndarray
    source: str
    info: dict = dataclasses.field(default_factory=dict)

    def profile(self, seed, realisation=0):
        """Realisation ``realisation`` of the substitute (phases from
        ``realisation_rng(seed, realisation)``), as a :class:`Profile`."""
        z = synthesise(self.power, self.n, realisation_rng(seed, realisation))
        info = dict(self.info, seed=int(seed), realisation=int(realisation))
        return Profile(z, self.dx, self.source, info)


# ----------------------------------------------------------------------------- loading

@dataclasses.dataclass
class _Raw:
    heights: np.ndarray          # [m], 1-D or 2-D
    pixel: tuple | None          # [m] per axis (uniform data)
    x: np.ndarray | None         # [m] positions (non-uniform line scans)
    periodic: bool
    source: str
    unit: str


def _surfacetopography(feature):
    """Import SurfaceTopography lazily (it takes seconds to import)."""
    try:
        import SurfaceTopography
    except ImportError:
        raise OptionalDependencyError(
            f"{feature} needs the optional dependency SurfaceTopography: "
            "pip install 'mdrflash[topography]' (or pip install -e '.[topography]')") from None
    return SurfaceTopography


def _is_st_object(obj):
    return type(obj).__module__.split(".")[0] == "SurfaceTopography" and hasattr(obj, "heights")


def _unit_factor(unit, where):
    if unit is None:
        raise ParameterError(f"{where} states no length unit: give it (unit=, CLI --unit), "
                             f"one of {sorted(UNIT_FACTORS)}")
    try:
        return UNIT_FACTORS[str(unit).strip()]
    except KeyError:
        raise ParameterError(f"{where}: unknown length unit {unit!r}; known: "
                             f"{sorted(UNIT_FACTORS)}") from None


def _check_finite_heights(h, where):
    if np.ma.isMaskedArray(h) and np.ma.count_masked(h):
        raise ParameterError(f"{where} has {np.ma.count_masked(h)} missing (masked) points; fill "
                             "them first (e.g. SurfaceTopography's interpolate_undefined_data) "
                             "or cut them out")
    h = np.asarray(np.ma.getdata(h), dtype=float)
    bad = ~np.isfinite(h)
    if bad.any():
        raise ParameterError(f"{where} has {int(bad.sum())} NaN/inf heights (missing data); "
                             "fill them first or cut them out")
    return h


def _pixel_tuple(pixel_size, ndim, factor, where):
    if pixel_size is None:
        raise ParameterError(f"{where} states no pixel size: give it (pixel_size=, CLI "
                             "--pixel-size), in the unit of the heights")
    ps = np.atleast_1d(np.asarray(pixel_size, dtype=float))
    if ps.size == 1:
        ps = np.repeat(ps, ndim)
    if ps.size != ndim:
        raise ParameterError(f"pixel_size must be one number or one per axis ({ndim}), "
                             f"got {pixel_size!r}")
    return tuple(check_finite_positive("pixel_size", p) * factor for p in ps)


def _from_array(a, *, unit, pixel_size, periodic, source, x=None):
    """Plain numbers: heights (1-D/2-D) or x and heights (``x`` given), in ``unit``."""
    f = _unit_factor(unit, source)
    h = _check_finite_heights(np.asarray(a, dtype=float) if not np.ma.isMaskedArray(a) else a,
                              source)
    if h.ndim not in (1, 2):
        raise ParameterError(f"{source}: heights must be 1-D (line scan) or 2-D (map), "
                             f"got ndim={h.ndim}")
    if x is not None:
        if pixel_size is not None:
            raise ParameterError(f"{source} has an x column: it defines the spacing; do not "
                                 "give pixel_size")
        x = _check_finite_heights(x, f"{source} (x column)") * f
        return _xy(x, h * f, periodic, source, str(unit))
    return _Raw(h * f, _pixel_tuple(pixel_size, h.ndim, f, source), None, bool(periodic),
                source, str(unit))


def _xy(x, h, periodic, source, unit):
    d = np.diff(x)
    if not np.all(d > 0):
        raise ParameterError(f"{source}: x positions must be strictly increasing")
    step = (x[-1] - x[0]) / (len(x) - 1)
    if np.max(np.abs(d - step)) <= SPACING_RTOL * step:
        return _Raw(h, (step,), None, bool(periodic), source, unit)
    return _Raw(h, None, x - x[0], bool(periodic), source, unit)


def _from_st(topo, *, unit, pixel_size, periodic, source):
    """A SurfaceTopography topography or line scan (its unit and sizes are part of it)."""
    if pixel_size is not None:
        raise ParameterError(f"{source}: a SurfaceTopography object carries its physical size; "
                             "do not give pixel_size")
    if topo.unit is not None and unit is not None and str(unit) != str(topo.unit):
        raise ParameterError(f"{source} states its unit {topo.unit!r}; do not give "
                             f"unit={unit!r}")
    u = topo.unit if topo.unit is not None else unit
    f = _unit_factor(u, source)
    if topo.has_undefined_data:
        h = topo.heights()
        n_bad = int(np.ma.count_masked(h)) if np.ma.isMaskedArray(h) else \
            int(np.sum(~np.isfinite(h)))
        raise ParameterError(f"{source} has {n_bad} missing (undefined) points; fill them "
                             "first (e.g. topography.interpolate_undefined_data()) or cut them out")
    per = bool(topo.is_periodic) if periodic is None else bool(periodic)
    if not topo.is_uniform:
        x, h = topo.positions_and_heights()
        h = _check_finite_heights(h, source)
        return _xy(np.asarray(x, float) * f, h * f, per, source, str(u))
    h = _check_finite_heights(topo.heights(), source)
    pixel = tuple(float(L) / int(m) * f for L, m in zip(topo.physical_sizes, topo.nb_grid_pts))
    return _Raw(h * f, pixel, None, per, source, str(u))


def _mdrflash_meta(path):
    """(dx [m], True) for a file written by ``mdrflash surface``, else None."""
    import json
    try:
        if path.endswith(".npy"):
            if not os.path.exists(path + ".json"):
                return None
            with open(path + ".json", encoding="utf-8") as fh:
                prov = json.load(fh)
        else:
            with open(path, encoding="utf-8") as fh:
                first, second = fh.readline(), fh.readline()
            if not first.lstrip("# ").startswith(_MDRFLASH_HEADER):
                return None
            prov = json.loads(second.lstrip("# "))
        if prov.get("package") != "mdrflash":
            return None
        return float(prov["parameters"]["dx"])
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None


def _header_states_units(path):
    """Whether a text file's comment lines mention units (then SurfaceTopography reads it)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if not s:
                    continue
                if not s.startswith("#"):
                    return False
                if "unit" in s.lower():
                    return True
    except OSError:
        return False
    return False


def _read_plain(path, *, unit, pixel_size, periodic):
    dx_mdr = _mdrflash_meta(path)
    if dx_mdr is not None:          # written by `mdrflash surface`: metres, periodic, dx known
        if unit is not None and unit != "m":
            raise ParameterError(f"{path} was written by mdrflash in metres; do not give "
                                 f"unit={unit!r}")
        if pixel_size is not None:
            raise ParameterError(f"{path} states its spacing dx={dx_mdr:g} m; do not give "
                                 "pixel_size")
        unit, pixel_size = "m", dx_mdr
        periodic = True if periodic is None else periodic
    try:
        if path.endswith(".npy"):
            a = np.load(path, allow_pickle=False)
        else:
            with open(path, encoding="utf-8", errors="replace") as fh:
                data = [s for s in (ln.strip() for ln in fh) if s and not s.startswith("#")]
            delim = "," if data and "," in data[0] else (";" if data and ";" in data[0] else None)
            a = np.loadtxt(path, dtype=float, delimiter=delim, comments="#", ndmin=2)
    except FileNotFoundError:
        raise ParameterError(f"file not found: {path}") from None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"cannot read {path} as plain numbers ({exc}); an instrument "
                             "format needs reader='surfacetopography'") from None
    periodic = bool(periodic) if periodic is not None else False
    if not path.endswith(".npy"):
        if a.shape[1] == 1:
            a = a[:, 0]
        elif a.shape[1] == 2:
            return _from_array(a[:, 1], unit=unit, pixel_size=pixel_size, periodic=periodic,
                               source=path, x=a[:, 0])
        else:
            raise ParameterError(f"{path}: expected one column (heights) or two (x, heights), "
                                 f"got {a.shape[1]}")
    return _from_array(a, unit=unit, pixel_size=pixel_size, periodic=periodic, source=path)


def _read_st_file(path, *, unit, pixel_size, periodic):
    st = _surfacetopography(f"reading {path}")
    try:
        reader = st.open_topography(path)
        ch = reader.default_channel
        kw = {}
        if ch.unit is None:
            _unit_factor(unit, path)           # refuse a missing or unknown unit early
            kw["unit"] = unit
        elif unit is not None and str(unit) != str(ch.unit):
            raise ParameterError(f"{path} states its unit {ch.unit!r}; do not give unit={unit!r}")
        if ch.physical_sizes is None:
            if pixel_size is None:
                raise ParameterError(f"{path} states no physical size: give pixel_size= (CLI "
                                     "--pixel-size), in the unit of the heights")
            ps = np.broadcast_to(np.asarray(pixel_size, dtype=float), (ch.dim,))
            kw["physical_sizes"] = tuple(float(p) * m for p, m in zip(ps, ch.nb_grid_pts))
        elif pixel_size is not None:
            raise ParameterError(f"{path} states its physical size; do not give pixel_size")
        if periodic is not None:
            kw["periodic"] = bool(periodic)
        topo = reader.topography(**kw)
    except ParameterError:
        raise
    except FileNotFoundError:
        raise ParameterError(f"file not found: {path}") from None
    except Exception as exc:  # the reader's failures are open-ended; name them, one line
        raise ParameterError(f"SurfaceTopography cannot read {path}: "
                             f"{type(exc).__name__}: {exc}") from None
    return _from_st(topo, unit=None, pixel_size=None, periodic=periodic, source=path)


def _load(source, *, unit, pixel_size, periodic, reader):
    if reader not in READERS:
        raise ParameterError(f"reader must be one of {READERS}, got {reader!r}")
    if _is_st_object(source):
        return _from_st(source, unit=unit, pixel_size=pixel_size, periodic=periodic,
                        source=type(source).__name__)
    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if not os.path.exists(path):
            raise ParameterError(f"file not found: {path}")
        plain = path.lower().endswith(PLAIN_SUFFIXES)
        if reader == "plain" or (reader == "auto" and plain and (
                path.endswith(".npy") or not _header_states_units(path))):
            return _read_plain(path, unit=unit, pixel_size=pixel_size, periodic=periodic)
        return _read_st_file(path, unit=unit, pixel_size=pixel_size, periodic=periodic)
    try:
        a = np.ma.asarray(source, dtype=float) if np.ma.isMaskedArray(source) else \
            np.asarray(source, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("source must be a file path, a SurfaceTopography object or an "
                             "array of heights") from None
    return _from_array(a, unit=unit, pixel_size=pixel_size,
                       periodic=bool(periodic) if periodic is not None else False,
                       source=f"array{tuple(a.shape)}")


# ----------------------------------------------------------------------------- line scans

def _check_detrend(detrend):
    if detrend not in DETREND_MODES:
        raise ParameterError(f"detrend must be one of {DETREND_MODES}, got {detrend!r}")


def _lsq_tilt(z, dx):
    x = np.arange(len(z)) * dx
    return np.polyfit(x, z, 1)[0]


def read_profile(source, *, dx=None, unit=None, pixel_size=None, periodic=None,
                 detrend="tilt", line=None, reader="auto"):
    """A measured line scan as a periodic profile for the chain.

    Parameters
    ----------
    source : path, SurfaceTopography object or array_like
        * A file SurfaceTopography reads (some 40 instrument formats, its NetCDF, x3p, ...);
          its unit and physical size come from the file where it states them.
        * A plain file: ``.npy`` (heights), or ``.txt``/``.csv``/``.dat`` with one column
          (heights) or two (x, heights), ``#`` comment lines allowed. Plain files state no
          unit: ``unit`` is required, and for one column / ``.npy`` also ``pixel_size``
          (an argument, no header is parsed), except for files written by ``mdrflash
          surface`` (metres, their ``dx``, periodic). A text file whose comment header
          mentions units goes to SurfaceTopography (``reader="auto"``).
        * A SurfaceTopography ``UniformLineScan``/``NonuniformLineScan``/``Topography``.
        * An array of heights (``unit`` and ``pixel_size`` required).
    dx : float, optional
        Site spacing of the result [m]; default the scan's own spacing. Otherwise the scan is
        resampled by linear interpolation between the measured points: that is the
        piecewise-linear profile through the samples on which the continuum scheme
        (:doc:`/model/continuum`) works, so resampling adds no shape the measurement does not have.
        A ``dx`` within ``SPACING_RTOL`` of the file's pixel size is taken as that pixel size
        (files store sizes in single precision) and the heights are used as they are.
        Required for non-uniformly spaced scans.
    unit : str, optional
        Length unit of a source that states none (keys of :data:`UNIT_FACTORS`); refused if
        the source states a different one.
    pixel_size : float, optional
        Sample spacing of a source that states none, in ``unit``.
    periodic : bool, optional
        Whether the scan is one period of a periodic profile (default: what the source says;
        False for plain files and arrays, True for files written by ``mdrflash surface``).
    detrend : {"tilt", "curvature"}
        Non-periodic scans: "tilt" (default) removes mean and tilt; "curvature" first removes
        the least-squares parabola (a curved or cylindrical sample). Periodic scans: only
        the mean is removed ("curvature" is refused).
    line : int, optional
        For a 2-D map: use line ``heights[:, line]`` (along x). Without it a map is refused
        (use :func:`mdr_substitute_profile` for the MDR substitute of a map).
    reader : {"auto", "plain", "surfacetopography"}
        Which reader opens a file (auto: plain numbers for ``.npy``/``.txt``/``.csv``/``.dat``,
        SurfaceTopography for everything else).

    Returns
    -------
    Profile
        ``heights`` [m] (zero mean, periodic), ``dx`` [m], ``info``.

    Notes
    -----
    **Periodisation** (non-periodic scans): the chain is a ring, so its profile must close,
    and the sum of its slopes must vanish. After resampling to ``x_0 + j dx``,
    ``j = 0..m``, the tilt that makes the two end points equal, ``t = (z_m - z_0)/(m dx)``,
    is removed, and the last point (now equal to the first) is dropped: the ring has ``m``
    sites, period ``m dx``. Every step of the ring, including the one across the seam, is a
    measured step minus the same constant ``t`` (the seam step is the scan's last step), so
    no cliff is created at the seam and no data are invented. ``t`` is the mean measured
    slope, so the ring's RMS slope is the standard deviation of the measured slopes, the
    smallest of any tilt: ``g_ring² = g_lsq² - (t - t_lsq)²`` against the least-squares
    detrended scan. ``info`` reports ``t``, ``t_lsq``, both RMS slopes and heights and
    ``rms_slope_change = g_ring/g_lsq - 1`` (≤ 0; measured over self-affine scans of
    1000-5000 points: -0.1 % on average and at most -0.6 % at H = 0.8, -0.002 % at
    H = 0.3). The price is in the heights: the closing tilt is not the least-squares one,
    so the ring's RMS height exceeds the least-squares detrended scan's (measured +10 to
    +16 % on average, single scans up to +70 %; ``rms_height`` against
    ``rms_height_lsq``) — the end mismatch becomes a ramp over the whole length, i.e. the
    longest wave. Slopes drive friction and heat, so they are what is kept. The
    alternatives were rejected: least-squares detrending alone leaves a jump at the seam
    (one artificial cliff, which can be the flash temperature's site), a short bridge over
    the seam is such a cliff spread over a few sites, mirroring doubles the scan and slides
    half of it backwards, a window tapers the heights (changes RMS height and slope near
    the ends).

    A line scan used directly is a 1-D surface (the paper's view). The MDR substitute of an
    isotropic surface has the slope of its full gradient, ``√2`` times a line scan's: use a
    map and :func:`mdr_substitute_profile` for that.

    ``info`` keys: ``unit``, ``unit_factor`` [m per unit], ``n_measured``,
    ``pixel_measured`` [m] (None for non-uniform scans), ``resampled``, ``periodisation``,
    ``detrend``, ``closing_tilt``, ``lsq_tilt``, ``rms_height``, ``rms_slope``,
    ``rms_height_lsq``, ``rms_slope_lsq``, ``rms_slope_change``, ``length_dropped`` [m].
    """
    _check_detrend(detrend)
    raw = _load(source, unit=unit, pixel_size=pixel_size, periodic=periodic, reader=reader)
    h = raw.heights
    if h.ndim == 2:
        if line is None:
            raise ParameterError(f"{raw.source} is a 2-D map {h.shape}: use "
                                 "mdr_substitute_profile (CLI: mdrflash surface "
                                 "--from-topography) for its MDR substitute, or line=J (CLI "
                                 "--line J) for the line heights[:, J] along x")
        if isinstance(line, bool) or not isinstance(line, (int, np.integer)) or \
                not 0 <= line < h.shape[1]:
            raise ParameterError(f"line must be an integer in [0, {h.shape[1] - 1}], got {line!r}")
        h = h[:, int(line)]
    elif line is not None:
        raise ParameterError(f"{raw.source} is a line scan; line= is for 2-D maps")
    pixel = raw.pixel[0] if raw.pixel is not None else None
    if dx is not None:
        dx = check_finite_positive("dx", dx)
    elif pixel is None:
        raise ParameterError(f"{raw.source} is not uniformly spaced: give dx= (CLI --dx) to "
                             "resample it")
    else:
        dx = pixel
    if len(h) < MIN_POINTS:
        raise ParameterError(f"{raw.source} has {len(h)} points; need at least {MIN_POINTS}")
    x = raw.x if raw.x is not None else np.arange(len(h)) * pixel
    same = pixel is not None and abs(dx / pixel - 1.0) <= SPACING_RTOL
    info = {"unit": raw.unit, "unit_factor": UNIT_FACTORS[raw.unit.strip()],
            "n_measured": int(len(h)), "pixel_measured": pixel, "resampled": not same,
            "detrend": detrend}
    if raw.periodic:
        if detrend != "tilt":
            raise ParameterError("a periodic scan is used as it is (mean removed); "
                                 f"detrend={detrend!r} is for non-periodic scans")
        if raw.x is not None:
            raise ParameterError(f"{raw.source}: a periodic scan must be uniformly spaced")
        if same:
            z = h.copy()
        else:
            period = len(h) * pixel
            m = int(round(period / dx))
            if m < 1 or abs(m * dx - period) > SPACING_RTOL * period:
                raise ParameterError(f"dx={dx:g} m must divide the period {period:g} m of the "
                                     "periodic scan")
            z = np.interp(np.arange(m) * dx, x, h, period=period)
        z = z - z.mean()
        info.update(periodisation="periodic input", closing_tilt=0.0, length_dropped=0.0)
    else:
        if detrend == "curvature":
            h = h - np.polyval(np.polyfit(x, h, 2), x)
        if same:
            zs = h
        else:
            m = int(np.floor(x[-1] / dx * (1.0 + 1e-12)))
            zs = np.interp(np.arange(m + 1) * dx, x, h)
        m = len(zs) - 1
        t = (zs[-1] - zs[0]) / (m * dx)
        t_lsq = _lsq_tilt(zs, dx)
        z_lsq = zs - (np.arange(m + 1) * dx) * t_lsq
        z = zs[:-1] - np.arange(m) * dx * t
        z = z - z.mean()
        g_lsq = float(np.sqrt(np.mean((np.diff(z_lsq) / dx) ** 2)))
        info.update(periodisation="closing tilt", closing_tilt=float(t), lsq_tilt=float(t_lsq),
                    rms_height_lsq=float(rms_height(z_lsq)), rms_slope_lsq=g_lsq,
                    length_dropped=float(x[-1] - m * dx))
    if len(z) < MIN_POINTS:
        raise ParameterError(f"{raw.source}: the profile has {len(z)} sites at dx={dx:g} m; "
                             f"need at least {MIN_POINTS}")
    info["rms_height"] = float(rms_height(z))
    info["rms_slope"] = float(rms_slope(z, dx))
    if "rms_slope_lsq" in info:
        info["rms_slope_change"] = info["rms_slope"] / info["rms_slope_lsq"] - 1.0
    return Profile(np.ascontiguousarray(z), float(dx), raw.source, info)


# ----------------------------------------------------------------------------- 2-D maps

def c1d_from_c2d(q, c2d):
    """One-sided 1-D MDR spectrum of an isotropic 2-D spectrum: ``C1(q) = 2π q C2(q)``.

    Normalisation: ``h² = ∫_0^∞ C1(q) dq = ∫ C2(|q|) d²q`` (Eq. 1; Geike & Popov 2007 write
    ``π q C2D`` for the two-sided 1-D spectrum, the same thing).

    Parameters
    ----------
    q : array_like
        Wave numbers ``|q|`` [1/m], >= 0.
    c2d : array_like
        2-D spectral density at ``q`` [m⁴] (variance per unit area of wave-vector space).

    Returns
    -------
    ndarray
        ``C1`` [m³], variance per unit wave number.
    """
    return 2.0 * np.pi * np.asarray(q, dtype=float) * np.asarray(c2d, dtype=float)


def _detrend_map(h, pixel, periodic, detrend):
    if periodic:
        if detrend != "tilt":
            raise ParameterError("a periodic map is used as it is (mean removed); "
                                 f"detrend={detrend!r} is for non-periodic maps")
        return h - h.mean()
    nx, ny = h.shape
    x = (np.arange(nx) - (nx - 1) / 2) * pixel[0]
    y = (np.arange(ny) - (ny - 1) / 2) * pixel[1]
    X, Y = np.meshgrid(x, y, indexing="ij")
    cols = [np.ones_like(X), X, Y] + ([X * X, X * Y, Y * Y] if detrend == "curvature" else [])
    A = np.stack([c.ravel() for c in cols], axis=1)
    coef, *_ = np.linalg.lstsq(A, h.ravel(), rcond=None)
    return h - (A @ coef).reshape(h.shape)


def _hann(n):
    return 0.5 * (1.0 - np.cos(2.0 * np.pi * (np.arange(n) + 0.5) / n))


def _map_moments(h, pixel, periodic):
    """Real-space RMS height and discrete RMS gradient (forward differences, both axes)."""
    if periodic:
        gx = (np.roll(h, -1, 0) - h) / pixel[0]
        gy = (np.roll(h, -1, 1) - h) / pixel[1]
    else:
        gx = np.diff(h, axis=0) / pixel[0]
        gy = np.diff(h, axis=1) / pixel[1]
    return float(np.sqrt(np.mean(h * h))), float(np.sqrt(np.mean(gx * gx) + np.mean(gy * gy)))


def radial_variance(heights, pixel_size, *, periodic=False, window="auto"):
    """Periodogram of a map (already detrended, in metres) and its radial bins.

    Parameters
    ----------
    heights : ndarray, shape (nx, ny)
        Heights [m], mean (and trend) removed.
    pixel_size : (float, float)
        Pixel sizes ``(sx, sy)`` [m].
    periodic : bool
        Periodic map (no window by default).
    window : {"auto", "hann", "none"}
        "auto": Hann for non-periodic maps (suppresses the leakage of the map's edges, which
        otherwise adds a spurious ``q^-2``-like tail), none for periodic maps. The window is
        normalised to ``mean(w²) = 1``, which leaves the spectrum unbiased except at the
        longest waves, whose variance it tapers away; that deficit (``window_restored``, a
        fraction of the variance) is put back into the lowest ring, so that ``Σ v_m`` is the
        map's variance as without a window (Parseval).

    Returns
    -------
    dict
        ``q_mode`` and ``v_mode`` (all modes ``q ≠ 0``; [1/m], [m²]), ``q_max = π/max(sx, sy)``
        (radius of the inscribed circle, the largest isotropically sampled ``|q|``),
        ``edges`` (radial bin edges [1/m], width ``Δq = 2π/min(Lx, Ly)``, bin ``j`` centred on
        ``j Δq``, the last ending at ``q_max``); per bin: ``count`` (modes), ``q_bin`` (their
        mean ``|q|``), ``c2`` (radial average ``mean(v_m)/(Δq_x Δq_y)`` [m⁴]), ``c1``
        (``2π q_bin c2`` [m³]); ``cumulative`` (``∫ c1 dq`` at the edges, ``c1`` constant on
        each bin [m²]), ``window``.
    """
    if window not in WINDOWS:
        raise ParameterError(f"window must be one of {WINDOWS}, got {window!r}")
    h = np.asarray(heights, dtype=float)
    nx, ny = h.shape
    sx, sy = pixel_size
    win = window if window != "auto" else ("none" if periodic else "hann")
    variance = float(np.mean((h - h.mean()) ** 2))
    if win == "hann":
        w = np.outer(_hann(nx), _hann(ny))
        w /= np.sqrt(np.mean(w * w))
        h = (h - np.sum(h * w) / np.sum(w)) * w
    v = np.abs(np.fft.fft2(h)) ** 2 / float(nx * ny) ** 2
    qx = 2.0 * np.pi * np.fft.fftfreq(nx, sx)
    qy = 2.0 * np.pi * np.fft.fftfreq(ny, sy)
    q = np.sqrt(qx[:, None] ** 2 + qy[None, :] ** 2)
    keep = q > 0
    q_mode, v_mode = q[keep], v[keep]
    q_max = np.pi / max(sx, sy)
    dq = 2.0 * np.pi / min(nx * sx, ny * sy)
    J = max(1, int(np.ceil(q_max / dq + 0.5 - 1e-9)) - 1)   # bins j with (j - 1/2) dq < q_max
    edges = np.append((np.arange(1, J + 1) - 0.5) * dq, q_max)
    inside = q_mode <= q_max * (1 + 1e-12)
    j = np.clip(np.floor(q_mode[inside] / dq + 0.5).astype(int), 1, J) - 1
    restored = 0.0
    if win == "hann" and variance > 0:
        # the window takes variance out of the longest waves (it tapers them most); the
        # rest of the spectrum is unbiased. Put the deficit back into the lowest ring so
        # that Σ v_m is the map's variance.
        ring = np.flatnonzero(inside)[j == 0]
        deficit = variance - float(np.sum(v_mode))
        if deficit > 0 and ring.size:
            share = v_mode[ring] / np.sum(v_mode[ring]) if np.sum(v_mode[ring]) > 0 else \
                np.full(ring.size, 1.0 / ring.size)
            v_mode[ring] += deficit * share
            restored = deficit / variance
    count = np.bincount(j, minlength=J)
    var_bin = np.bincount(j, weights=v_mode[inside], minlength=J)
    q_bin = np.bincount(j, weights=q_mode[inside], minlength=J) / np.maximum(count, 1)
    cell = (2.0 * np.pi / (nx * sx)) * (2.0 * np.pi / (ny * sy))   # wave-vector cell [1/m²]
    c2 = var_bin / np.maximum(count, 1) / cell
    c1 = c1d_from_c2d(q_bin, c2)
    cumulative = np.concatenate([[0.0], np.cumsum(c1 * np.diff(edges))])
    return {"q_mode": q_mode, "v_mode": v_mode, "q_max": q_max, "edges": edges,
            "q_bin": q_bin, "count": count, "c2": c2, "c1": c1, "cumulative": cumulative,
            "window": win, "window_restored": restored}


def _chain_edges(n, dx):
    dq = 2.0 * np.pi / (n * dx)
    K = n // 2
    return np.append((np.arange(1, K + 1) - 0.5) * dq, np.pi / dx), dq * np.arange(1, K + 1)


def mdr_substitute_spectrum(source, *, n, dx, unit=None, pixel_size=None, periodic=None,
                            detrend="tilt", window="auto", reader="auto"):
    """Deterministic amplitudes of the MDR substitute of a 2-D map (see
    :func:`mdr_substitute_profile`; same parameters without the seed).

    Returns
    -------
    SubstituteSpectrum
    """
    n = _check_n(n)
    dx = check_finite_positive("dx", dx)
    _check_detrend(detrend)
    raw = _load(source, unit=unit, pixel_size=pixel_size, periodic=periodic, reader=reader)
    if raw.heights.ndim != 2:
        raise ParameterError(f"{raw.source} is a line scan, not a 2-D map: use read_profile "
                             "(the MDR substitute needs the map's isotropic 2-D spectrum)")
    if min(raw.heights.shape) < MIN_POINTS:
        raise ParameterError(f"{raw.source}: map {raw.heights.shape} too small; need at least "
                             f"{MIN_POINTS} points along each axis")
    h = _detrend_map(raw.heights, raw.pixel, raw.periodic, detrend)
    spec = radial_variance(h, raw.pixel, periodic=raw.periodic, window=window)
    edges1, q1 = _chain_edges(n, dx)
    # C1 = 2π q C2 of the radially averaged map, constant on each radial bin; chain mode k
    # gets ∫ C1 dq over its own bin (Eq. 1 bin by bin)
    power = np.diff(np.interp(edges1, spec["edges"], spec["cumulative"]))
    if not np.any(power > 0):
        raise ParameterError(f"the chain's wave numbers [{edges1[0]:.3g}, {edges1[-1]:.3g}] 1/m "
                             f"miss the map's band [{spec['edges'][0]:.3g}, "
                             f"{spec['q_max']:.3g}] 1/m: choose n and dx so that n dx spans "
                             "more than the map's pixel and dx is below the map's size")
    lo = max(edges1[0], spec["edges"][0])
    hi = min(edges1[-1], spec["q_max"])
    qm, vm = spec["q_mode"], spec["v_mode"]
    band = (qm >= lo) & (qm <= hi * (1 + 1e-12))
    isotropic = qm <= spec["q_max"] * (1 + 1e-12)
    # the radial average smooths the square lattice's uneven mode count per ring; scale to
    # the map's variance in the common band, exactly (docs/model/surface.md: RMS height exact)
    normalisation = float(np.sum(vm[band]) / np.sum(power))
    power = power * normalisation
    k_ = 2.0 * np.sin(q1 * dx / 2.0) / dx
    map_h, map_g = _map_moments(h, raw.pixel, raw.periodic)
    info = {
        "kind": "MDR substitute of a 2-D map (C1 = 2 pi q C2, Eq. 1)",
        "unit": raw.unit, "unit_factor": UNIT_FACTORS[raw.unit.strip()],
        "map_shape": tuple(int(s) for s in raw.heights.shape),
        "map_pixel": tuple(float(p) for p in raw.pixel), "map_periodic": raw.periodic,
        "detrend": detrend, "window": spec["window"],
        "window_restored": spec["window_restored"],
        "band": (float(lo), float(hi)), "map_band": (float(spec["edges"][0]),
                                                     float(spec["q_max"])),
        "map_rms_height": map_h, "map_rms_gradient": map_g,
        "map_band_rms_height": float(np.sqrt(np.sum(vm[band]))),
        "map_band_rms_gradient": float(np.sqrt(np.sum(qm[band] ** 2 * vm[band]))),
        "variance_fraction": float(np.sum(vm[band]) / np.sum(vm)),
        "gradient2_fraction": float(np.sum(qm[band] ** 2 * vm[band]) / np.sum(qm ** 2 * vm)),
        "isotropic_gradient2_fraction": float(np.sum(qm[isotropic] ** 2 * vm[isotropic])
                                              / np.sum(qm ** 2 * vm)),
        "normalisation": normalisation,
        "rms_height": float(np.sqrt(np.sum(power))),
        "rms_slope_spectral": float(np.sqrt(np.sum(q1 ** 2 * power))),
        "rms_slope": float(np.sqrt(np.sum(k_ ** 2 * power))),
    }
    return SubstituteSpectrum(n, dx, q1, power, raw.source, info)


def synthesise(power, n, rng):
    """Real periodic profile with mode variances ``power`` and random phases.

    Same phase convention as :func:`mdrflash.surface.self_affine_profile`: phases uniform on
    ``[0, 2π)`` drawn in order ``k = 1..n//2``; for even ``n`` the Nyquist coefficient is
    ``+A`` when its phase is below π, else ``-A``.

    Parameters
    ----------
    power : ndarray, shape (n//2,)
        Variance of mode ``k = 1..n//2`` [m²].
    n : int
        Number of sites.
    rng : numpy.random.Generator
        Source of the phases.

    Returns
    -------
    ndarray, shape (n,)
        Heights [m], zero mean, mean square ``Σ power``.
    """
    n = _check_n(n)
    power = np.asarray(power, dtype=float)
    if power.shape != (n // 2,):
        raise ParameterError(f"power must have shape ({n // 2},) for n={n}, got {power.shape}")
    amp = np.sqrt(power / 2.0) * n
    phases = rng.uniform(0.0, 2.0 * np.pi, size=n // 2)
    coef = np.zeros(n // 2 + 1, dtype=complex)
    coef[1:] = amp * np.exp(1j * phases)
    if n % 2 == 0:
        a_nyq = np.sqrt(power[-1]) * n
        coef[-1] = a_nyq if phases[-1] < np.pi else -a_nyq
    z = np.fft.irfft(coef, n=n)
    return z - z.mean()


def mdr_substitute_profile(source, *, n, dx, seed, realisation=0, unit=None, pixel_size=None,
                           periodic=None, detrend="tilt", window="auto", reader="auto"):
    """The 1-D MDR substitute profile of a 2-D map (Eq. 1), one realisation.

    Parameters
    ----------
    source : path, SurfaceTopography ``Topography`` or array_like, shape (nx, ny)
        The map: a file SurfaceTopography reads, a ``.npy`` file, a SurfaceTopography
        object, or an array (then ``unit`` and ``pixel_size`` are required). Works without
        SurfaceTopography for arrays and ``.npy`` files.
    n : int
        Number of sites of the chain.
    dx : float
        Site spacing [m].
    seed : int
        Master seed (>= 0).
    realisation : int
        Realisation index (>= 0); phases from ``realisation_rng(seed, realisation)``, so any
        realisation can be re-created alone.
    unit, pixel_size, periodic, reader
        As in :func:`read_profile` (``pixel_size`` may be ``(sx, sy)``).
    detrend : {"tilt", "curvature"}
        Non-periodic maps: remove the least-squares plane (default) or quadric. Periodic:
        only the mean.
    window : {"auto", "hann", "none"}
        See :func:`radial_variance`.

    Returns
    -------
    Profile
        ``heights`` [m] on ``n`` sites at ``dx``.

    Notes
    -----
    The map's periodogram (:func:`radial_variance`) is averaged over rings of width
    ``Δq = 2π/min(Lx, Ly)`` (isotropic part only: ``|q| ≤ π/max(sx, sy)``, the inscribed
    circle; the corners of the square wave-vector domain are not isotropically sampled and
    are left out), giving ``C2(q)``, and mapped by Eq. 1 (Geike & Popov 2007) to
    ``C1(q) = 2π q C2(q)``, taken constant on each ring. Chain mode ``k``
    (``q_k = 2πk/(n dx)``) carries the variance ``∫ C1 dq`` over its own bin
    ``[q_k - π/(n dx), q_k + π/(n dx)]``; the powers are then scaled by one factor
    (``info["normalisation"]``, 1 within a few % — the ring average smooths the square
    lattice's uneven count of modes per ring) so that the mean-square height is the map's
    variance in the common band exactly. Amplitudes are deterministic (:doc:`/model/surface`) and
    the phases alone are random. Hence, independently of the realisation (Parseval):

    * the substitute's mean-square height equals the map's variance in the common band
      ``[max(π/(n dx), Δq/2), min(π/dx, π/max(sx, sy))]`` exactly (to rounding); with the
      band covering the map, that is the map's detrended RMS height (less the corners'
      share, ``variance_fraction``);
    * its spectral mean-square slope ``Σ q_k² P_k`` equals the map's mean-square
      **gradient** ``Σ |q_m|² v_m`` in that band to within the ring discretisation: for
      256² maps on their own grid within 2.5 % per map and 0.5 % on average for
      ``H ≤ 1``; for ``H > 1`` (slope carried by the longest waves) 3-6 % low, because the
      lowest ring mixes ``|q| = Δq`` and ``√2 Δq``, which a chain of the map's length holds
      at ``Δq`` only.

    Wave numbers the chain has but the map has not (``n dx`` longer than the map, ``dx``
    finer than its pixel) get zero amplitude: nothing is extrapolated. Wave numbers the map
    has but the chain has not are lost; ``info`` says how much: ``variance_fraction`` and
    ``gradient2_fraction`` (share of the map's whole periodogram in the band),
    ``isotropic_gradient2_fraction`` (share inside the inscribed circle).

    The chain's discrete slope ``rms_slope(z, dx)`` (``info["rms_slope"]``) is smaller than
    the spectral one where short waves dominate (:doc:`/model/surface`: mode factor
    ``(sin(q dx/2)/(q dx/2))²``); so is the map's finite-difference gradient
    (``info["map_rms_gradient"]``), by a different, direction-dependent factor: compare
    spectral with spectral.

    ``info`` keys: ``unit``, ``unit_factor``, ``map_shape``, ``map_pixel`` [m],
    ``map_periodic``, ``detrend``, ``window``, ``window_restored``, ``band`` and
    ``map_band`` [1/m], ``map_rms_height`` (real space, detrended) [m],
    ``map_rms_gradient`` (finite differences), ``map_band_rms_height`` [m],
    ``map_band_rms_gradient`` (spectral, in the band), ``variance_fraction``,
    ``gradient2_fraction``, ``isotropic_gradient2_fraction``, ``normalisation``,
    ``rms_height`` [m], ``rms_slope_spectral``, ``rms_slope`` (discrete), ``seed``,
    ``realisation``.
    """
    spec = mdr_substitute_spectrum(source, n=n, dx=dx, unit=unit, pixel_size=pixel_size,
                                   periodic=periodic, detrend=detrend, window=window,
                                   reader=reader)
    return spec.profile(seed, realisation)


# ----------------------------------------------------------------------------- sweeps

def file_sha256(path):
    """SHA-256 of a file's bytes (provenance of a measured surface)."""
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def surface_kind(source, options):
    """``"map"`` (2-D) or ``"line"`` (line scan): what a source holds (it is read).

    ``options``: dict with ``unit``, ``pixel_size``, ``periodic``, ``reader`` as in
    :func:`read_profile` (missing keys: defaults)."""
    raw = _load(source, unit=options.get("unit"), pixel_size=options.get("pixel_size"),
                periodic=options.get("periodic"), reader=options.get("reader", "auto"))
    return "map" if raw.heights.ndim == 2 else "line"


@functools.lru_cache(maxsize=8)
def _cached(path, stamp, n, dx, options):
    opts = dict(options)
    if surface_kind(path, opts) == "map":
        return mdr_substitute_spectrum(path, n=n, dx=dx, **opts)
    return read_profile(path, dx=dx, **{k: v for k, v in opts.items() if k != "window"})


def profile_for_realisation(source, *, n, dx, seed, realisation, **options):
    """Heights [m] of realisation ``realisation`` over a measured surface, for a sweep.

    * A 2-D map: realisation ``realisation`` of :func:`mdr_substitute_profile` (phases from
      ``realisation_rng(seed, realisation)``; the map is read and transformed once per
      process and ``(file, n, dx, options)``, cached on the file's path, size and mtime).
    * A line scan: the scan itself (:func:`read_profile` at ``dx``); it is one realisation,
      so ``realisation`` must be 0 and ``n`` must be the scan's length at ``dx``.

    Parameters
    ----------
    source : path or SurfaceTopography object or array
        The measured surface.
    n : int
        Number of sites.
    dx : float
        Site spacing [m].
    seed : int
        Master seed (>= 0).
    realisation : int
        Realisation index (>= 0).
    **options
        ``unit``, ``pixel_size``, ``periodic``, ``detrend``, ``window``, ``reader`` as in
        :func:`mdr_substitute_profile` / :func:`read_profile`.

    Returns
    -------
    ndarray, shape (n,)
        Heights [m].
    """
    n = _check_n(n)
    dx = check_finite_positive("dx", dx)
    unknown = set(options) - {"unit", "pixel_size", "periodic", "detrend", "window", "reader"}
    if unknown:
        raise ParameterError(f"unknown options {sorted(unknown)}")
    if isinstance(source, (str, os.PathLike)):
        path = os.path.realpath(os.fspath(source))
        try:
            st_ = os.stat(path)
        except OSError:
            raise ParameterError(f"file not found: {source}") from None
        ps = options.get("pixel_size")
        opts = dict(options, pixel_size=tuple(np.atleast_1d(ps).tolist()) if ps is not None
                    else None)
        made = _cached(path, (st_.st_mtime_ns, st_.st_size), n, dx, tuple(sorted(opts.items())))
    elif surface_kind(source, options) == "map":
        made = mdr_substitute_spectrum(source, n=n, dx=dx, **options)
    else:
        made = read_profile(source, dx=dx, **{k: v for k, v in options.items() if k != "window"})
    if isinstance(made, SubstituteSpectrum):
        return made.profile(seed, realisation).heights
    if int(realisation) != 0:
        raise ParameterError("a line scan is a single realisation: use realisations = 1 "
                             f"(got realisation {realisation})")
    if made.n != n:
        raise ParameterError(f"the line scan has {made.n} sites at dx={dx:g} m; set n = {made.n}")
    return made.heights.copy()
