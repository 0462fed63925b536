"""Power-law fits over stated ranges (Eq. 57) with bootstrap uncertainties over realisations.

Model (Heise 2015, Eq. 57): ``ΔT_flash/T0 ∝ v̄^β_T F̄^α_T`` and ``N_c/N ∝ v̄^β_N F̄^α_N``.
Along one axis ``x`` the fitted quantity is the **mean over realisations** ``ȳ(x)``; the
exponent is the least-squares slope of ``log ȳ`` against ``log x`` over
``xmin <= x <= xmax``.

Uncertainty: the realisations are resampled with replacement (the same resampled indices at
every ``x``, so the correlation that common random numbers create between the points of one
curve is kept), the fit is repeated on each resampled mean curve, and ``exponent_err`` is the
standard deviation of those slopes, ``[ci_low, ci_high]`` their 2.5 % and 97.5 %
percentiles. This measures the realisation-to-realisation (statistical) uncertainty of the
slope of the mean curve over the stated range; it says nothing about whether a power law is
the right model there (see ``rms_log_residual``: a curved ``log ȳ`` gives a large residual and
a slope that depends on the range).

Paper reference values (Eq. 58, piecewise linear in H): :func:`paper_exponents`.
"""

import math
from dataclasses import asdict, dataclass

import numpy as np

from . import io
from .errors import ParameterError
from .status import usable

#: (variable, axis) -> key of :func:`paper_exponents` that the paper's fit of it gives.
PAPER_EXPONENT_FOR = {("dT_flash", "vbar"): "beta_T", ("dT_flash", "Fbar"): "alpha_T",
                      ("contact_fraction", "vbar"): "beta_N",
                      ("contact_fraction", "Fbar"): "alpha_N",
                      ("n_contact", "vbar"): "beta_N", ("n_contact", "Fbar"): "alpha_N"}
_REL_RANGE_TOL = 1e-9  # range bounds are inclusive up to this relative slack (grid rounding)


@dataclass(frozen=True)
class PowerLawFit:
    """Result of :func:`fit_power_law`: ``ȳ ≈ prefactor · x^exponent``.

    Attributes
    ----------
    exponent : float
        Least-squares slope of ``log ȳ`` vs ``log x`` (NaN with fewer than 2 points).
    exponent_err : float
        Bootstrap standard deviation of the exponent (NaN with fewer than 2 realisations).
    ci_low, ci_high : float
        2.5 % and 97.5 % bootstrap percentiles of the exponent.
    prefactor : float
        ``exp(intercept)``, in the units of ``y``.
    n_points : int
        Points used (in range, with a finite positive mean).
    n_excluded : int
        Points in range excluded for a non-finite or non-positive mean.
    xmin, xmax : float
        Smallest and largest ``x`` actually fitted (NaN without points).
    n_realisations : int
        Realisations per point (resampled by the bootstrap).
    n_boot : int
        Bootstrap replicates whose fit was defined (each needs 2 valid points).
    rms_log_residual : float
        RMS of ``log ȳ - (log prefactor + exponent log x)`` over the fitted points.
    """

    exponent: float
    exponent_err: float
    ci_low: float
    ci_high: float
    prefactor: float
    n_points: int
    n_excluded: int
    xmin: float
    xmax: float
    n_realisations: int
    n_boot: int
    rms_log_residual: float

    def to_dict(self):
        """Plain dict (NaN kept as float NaN)."""
        return asdict(self)


def _ols(X, Y, M):
    """Masked least squares along axis 0: slope, intercept of ``Y ≈ a + b X`` where ``M``.

    ``X`` is (m, 1), ``Y`` and ``M`` are (m, k). Returns arrays of length k (NaN where fewer
    than two points are unmasked or all X coincide).
    """
    M = M.astype(float)
    Y = np.where(M > 0, Y, 0.0)
    n = M.sum(axis=0)
    sx = (M * X).sum(axis=0)
    sy = (M * Y).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mx = sx / n
        my = sy / n
        dx = np.where(M > 0, X - mx, 0.0)
        sxx = (dx * dx).sum(axis=0)
        sxy = (dx * (Y - my)).sum(axis=0)
        b = sxy / sxx
        ok = (n >= 2) & (sxx > 0)
        b = np.where(ok, b, np.nan)
        a = np.where(ok, my - b * mx, np.nan)
    return b, a


def fit_power_law(x, y, *, xmin=None, xmax=None, n_boot=1000, seed=0, axis=-1,
                  nan_policy="propagate"):
    """Fit ``mean_r y(x, r) ≈ A x^b`` over ``xmin <= x <= xmax``, bootstrap over realisations.

    Parameters
    ----------
    x : array_like, shape (m,)
        Abscissa, > 0 (e.g. v̄ or F̄, dimensionless).
    y : array_like, shape (m, realisations)
        Values per point and realisation (any units); realisations along ``axis``. A 1-D
        ``y`` is one realisation (no uncertainty).
    xmin, xmax : float, optional
        Inclusive fit range (default: all points); bounds match grid values up to a relative
        1e-9.
    n_boot : int
        Bootstrap replicates (>= 0; 0 skips the uncertainty).
    seed : int or numpy.random.Generator or SeedSequence
        Randomness of the resampling (reproducible).
    axis : int
        Realisation axis of ``y``.
    nan_policy : {"propagate", "omit"}
        ``propagate``: a point with any non-finite realisation has a NaN mean and is excluded
        (counted in ``n_excluded``). ``omit``: means over the finite realisations only (biased
        where the failures are not random, e.g. non-converged hot solves).

    Returns
    -------
    PowerLawFit
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.size < 1:
        raise ParameterError(f"x must be 1-D with at least one value, got shape {x.shape}")
    if y.ndim == 1:
        y = y[:, None]
    elif y.ndim == 2:
        y = np.moveaxis(y, axis, -1)
    else:
        raise ParameterError(f"y must be (m,) or (m, realisations), got shape {y.shape}")
    if y.shape[0] != x.size:
        raise ParameterError(f"y has {y.shape[0]} points along x, x has {x.size}")
    if nan_policy not in ("propagate", "omit"):
        raise ParameterError(f"nan_policy must be 'propagate' or 'omit', got {nan_policy!r}")
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 0:
        raise ParameterError(f"n_boot must be an integer >= 0, got {n_boot!r}")
    lo = -math.inf if xmin is None else float(xmin)
    hi = math.inf if xmax is None else float(xmax)
    if not lo <= hi:
        raise ParameterError(f"need xmin <= xmax, got {xmin!r}, {xmax!r}")
    in_range = (x >= lo - _REL_RANGE_TOL * abs(lo)) & (x <= hi + _REL_RANGE_TOL * abs(hi))
    if np.any(~np.isfinite(x[in_range]) | (x[in_range] <= 0)):
        raise ParameterError("x must be finite and > 0 in the fit range (log-log fit)")
    R = y.shape[1]
    with np.errstate(invalid="ignore", divide="ignore"):
        if nan_policy == "omit":
            fin = np.isfinite(y)
            ybar = np.where(fin, y, 0.0).sum(axis=1) / fin.sum(axis=1)
        else:
            ybar = y.mean(axis=1)
    valid = in_range & np.isfinite(ybar) & (ybar > 0)
    n_pts = int(valid.sum())
    n_excl = int(in_range.sum()) - n_pts
    nan = float("nan")
    if n_pts < 2:
        return PowerLawFit(nan, nan, nan, nan, nan, n_pts, n_excl,
                           float(x[valid].min()) if n_pts else nan,
                           float(x[valid].max()) if n_pts else nan, R, 0, nan)
    X = np.log(x[valid])[:, None]
    Y = np.log(ybar[valid])[:, None]
    b, a = _ols(X, Y, np.ones_like(Y, dtype=bool))
    b, a = float(b[0]), float(a[0])
    resid = Y[:, 0] - (a + b * X[:, 0])
    rms = float(np.sqrt(np.mean(resid * resid)))
    err = lo_ci = hi_ci = nan
    n_ok = 0
    if R >= 2 and n_boot > 0:
        rng = np.random.default_rng(seed)
        yv = y[valid]
        fin = np.isfinite(yv)
        y0 = np.where(fin, yv, 0.0)
        bs = np.empty(n_boot)
        step = max(1, 2_000_000 // (R * max(yv.shape[0], 1)))  # bound the memory per batch
        for start in range(0, n_boot, step):
            k = min(step, n_boot - start)
            idx = rng.integers(0, R, size=(k, R))
            counts = np.bincount((idx + R * np.arange(k)[:, None]).ravel(),
                                 minlength=k * R).reshape(k, R).astype(float)
            num = y0 @ counts.T                        # (m_valid, k)
            if nan_policy == "omit":
                den = fin.astype(float) @ counts.T
            else:
                den = np.full_like(num, float(R))
                num = np.where((~fin).astype(float) @ counts.T > 0, np.nan, num)
            with np.errstate(invalid="ignore", divide="ignore"):
                yb = num / den
                ok = np.isfinite(yb) & (yb > 0)
                Yb = np.log(np.where(ok, yb, 1.0))
            bs[start:start + k], _ = _ols(X, Yb, ok)
        bs = bs[np.isfinite(bs)]
        n_ok = int(bs.size)
        if n_ok >= 2:
            err = float(np.std(bs, ddof=1))
            lo_ci, hi_ci = (float(v) for v in np.percentile(bs, [2.5, 97.5]))
    return PowerLawFit(exponent=b, exponent_err=err, ci_low=lo_ci, ci_high=hi_ci,
                       prefactor=float(math.exp(a)), n_points=n_pts, n_excluded=n_excl,
                       xmin=float(x[valid].min()), xmax=float(x[valid].max()),
                       n_realisations=R, n_boot=n_ok, rms_log_residual=rms)


def select_at(ds, at):
    """``ds.sel`` at the nearest coordinate values, checking each lies on the grid
    (relative 1e-6); ``at`` maps dimension names to values."""
    for dim, value in (at or {}).items():
        if dim not in ds.dims:
            raise ParameterError(f"--at {dim}: no such dimension; dimensions are "
                                 f"{', '.join(map(str, ds.dims))}")
        coord = ds[dim].values
        if coord.dtype.kind in "US":
            if value not in list(coord):
                raise ParameterError(f"--at {dim}={value}: not in {list(coord)}")
            ds = ds.sel({dim: value})
            continue
        value = float(value)
        i = int(np.argmin(np.abs(coord - value)))
        if abs(coord[i] - value) > 1e-6 * max(abs(value), 1e-300):
            raise ParameterError(f"--at {dim}={value:g}: not on the grid; values are "
                                 f"{', '.join(f'{v:g}' for v in coord)}")
        ds = ds.isel({dim: i})
    return ds


MASKS = ("failed", "nonconverged", "none")


def fit_dataset(ds, variable, along, xmin=None, xmax=None, *, at=None, n_boot=1000, seed=0,
                mask="failed", nan_policy="propagate", realisation_dim="realisation"):
    """Fit ``variable`` against the coordinate ``along`` at every point of the other dims.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep result (dims include ``along`` and ``realisation``).
    variable : str
        Data variable to fit, e.g. ``"dT_flash"`` or ``"contact_fraction"``.
    along : str
        Dimension used as ``x`` (e.g. ``"vbar"`` or ``"Fbar"``).
    xmin, xmax : float, optional
        Inclusive fit range along ``along``.
    at : dict, optional
        ``{dim: value}`` selections made first (e.g. ``{"Fbar": 0.5}``); values must lie on
        the grid.
    n_boot, seed, nan_policy
        As in :func:`fit_power_law`. The replicate streams of the coordinates are independent
        (``SeedSequence(seed, spawn_key=(k,))`` for the k-th coordinate, C order).
    mask : {"failed", "nonconverged", "none"}
        Solves treated as missing (NaN) before averaging. ``failed`` (default): the solves
        that are not :func:`mdrflash.status.usable` (iteration limit, no self-consistent
        contact state or temperature, solver exception); a (thermal) force-jump solve is a
        steady state at a normal force off the target by its reported ``force_residual`` and
        is kept when that is within ``USABLE_FORCE_RTOL`` (5 %; a dataset without
        ``force_residual`` keeps every jump state). ``nonconverged``: every solve with
        ``converged == False``. ``none``: keep all
        (failed solves already carry NaN for ``mu``, ``indentation`` and temperatures, but not
        for ``contact_fraction``). With ``nan_policy="propagate"`` a point with a missing
        solve is excluded and counted.
    realisation_dim : str
        Name of the realisation dimension.

    Returns
    -------
    xarray.Dataset
        Over the remaining dims: ``exponent, exponent_err, ci_low, ci_high, prefactor,
        n_points, n_excluded, xmin, xmax, n_boot, rms_log_residual``; attrs ``variable``,
        ``along``, the requested range, ``at`` (JSON) and provenance (JSON).
    """
    import xarray as xr
    from .provenance import provenance
    if variable not in ds.data_vars:
        raise ParameterError(f"no variable {variable!r}; variables are "
                             f"{', '.join(map(str, ds.data_vars))}")
    ds = select_at(ds, at)
    da = ds[variable]
    for dim in (along, realisation_dim):
        if dim not in da.dims:
            raise ParameterError(f"{variable} has no dimension {dim!r} (dims {da.dims})")
    if da.sizes[along] < 2:
        raise ParameterError(f"{along} has {da.sizes[along]} value(s); a fit needs >= 2")
    if mask not in MASKS:
        raise ParameterError(f"mask must be one of {MASKS}, got {mask!r}")
    da = da.astype(float)
    if mask == "failed" and "status" in ds:
        da = da.where(usable(ds["status"], ds["force_residual"] if "force_residual" in ds
                             else 0.0))
    elif mask != "none" and "converged" in ds:
        da = da.where(ds["converged"].astype(bool))
    others = [d for d in da.dims if d not in (along, realisation_dim)]
    da = da.transpose(*others, along, realisation_dim)
    x = da[along].values.astype(float)
    shape = tuple(da.sizes[d] for d in others)
    fields = ("exponent", "exponent_err", "ci_low", "ci_high", "prefactor", "n_points",
              "n_excluded", "xmin", "xmax", "n_boot", "rms_log_residual")
    res = {f: np.empty(shape, dtype=np.int64 if f in ("n_points", "n_excluded", "n_boot")
                       else float) for f in fields}
    vals = da.values
    for k, idx in enumerate(np.ndindex(*shape)):
        fit = fit_power_law(x, vals[idx], xmin=xmin, xmax=xmax, n_boot=n_boot,
                            seed=np.random.SeedSequence(seed, spawn_key=(k,)),
                            nan_policy=nan_policy)
        for f in fields:
            res[f][idx] = getattr(fit, f)
    units = {"prefactor": da.attrs.get("units", ""), "xmin": ds[along].attrs.get("units", "1"),
             "xmax": ds[along].attrs.get("units", "1")}
    desc = {"exponent": f"least-squares slope of log mean({variable}) vs log {along}",
            "exponent_err": "bootstrap standard deviation of the exponent (realisations)",
            "ci_low": "2.5 % bootstrap percentile of the exponent",
            "ci_high": "97.5 % bootstrap percentile of the exponent",
            "prefactor": "exp(intercept)", "n_points": "points fitted",
            "n_excluded": "points in range with a non-finite or non-positive mean",
            "xmin": f"smallest {along} fitted", "xmax": f"largest {along} fitted",
            "n_boot": "bootstrap replicates with a defined fit",
            "rms_log_residual": "RMS residual of the log-log fit"}
    out = xr.Dataset({f: (others, res[f], {"units": units.get(f, "1"), "long_name": desc[f]})
                      for f in fields},
                     coords={d: ds[d] for d in others})
    params = {"variable": variable, "along": along, "xmin": xmin, "xmax": xmax, "at": at or {},
              "n_boot": n_boot, "seed": seed, "mask": mask,
              "nan_policy": nan_policy, "source_config_hash": ds.attrs.get("config_hash")}
    out.attrs = {"variable": variable, "along": along,
                 "range": io.dumps([xmin, xmax]), "at": io.dumps(at or {}), "mask": mask,
                 "source_config_hash": str(ds.attrs.get("config_hash", "")),
                 "provenance": io.dumps(provenance(params))}
    return out


def paper_exponents(hurst):
    """The paper's empirical exponents (Heise 2015, Eq. 58; :doc:`/model/fits`) at ``hurst``.

    Piecewise linear in H, read from a garbled text: treat as approximate. Each middle formula
    is used on its closed lower bound (``0 <= H < 1`` etc.). The printed formulas are kept as
    printed, jumps included: at H = 0 ``beta_T`` (+0.09), ``alpha_T`` (-0.08) and ``beta_N``
    (-0.13); at H = 1 ``beta_T`` (-0.05) and ``beta_N`` (-0.03). Signs are as printed (the paper quotes ``N_c/N ∝ v̄^β_N`` with
    ``β_N >= 0``; a fitted contacts-vs-velocity slope of this model is ``<= 0``: compare
    magnitudes). The assignment of the two contact formulas to v̄ and F̄ follows the order of
    Eq. 57 (``beta_N``: v̄, ``alpha_N``: F̄).

    Parameters
    ----------
    hurst : float or array_like
        Hurst exponent(s) in [-1, 3].

    Returns
    -------
    dict
        ``beta_T`` (flash vs v̄), ``alpha_T`` (flash vs F̄), ``beta_N`` (contacts vs v̄),
        ``alpha_N`` (contacts vs F̄): floats for a scalar ``hurst``, else arrays.
    """
    H = np.asarray(hurst, dtype=float)
    if np.any(~np.isfinite(H)) or np.any((H < -1.0) | (H > 3.0)):
        raise ParameterError(f"hurst must be in [-1, 3], got {hurst!r}")
    out = {
        "beta_T": np.select([H < 0, H < 1], [1.6, 1.69 - 0.64 * H], 1.0),
        "alpha_T": np.select([H < 0, H < 2], [0.4, 0.32 + 0.26 * H], 0.84),
        "beta_N": np.select([H < 0, H < 1], [1.0, 0.87 - 0.84 * H], 0.0),
        "alpha_N": np.select([H < 0, H < 1], [0.8, 0.8 - 0.3 * H], 0.5),
    }
    if H.ndim == 0:
        return {k: float(v) for k, v in out.items()}
    return out
