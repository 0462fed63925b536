"""A sweep's results as an xarray Dataset, written to and read from NetCDF.

Layout: dims ``hurst, vbar, Fbar, [extra axes,] realisation``; one variable per name of
:data:`.task.VARIABLES` with ``units`` and ``long_name``; ``status`` carries
``flag_values``/``flag_meanings`` of :class:`~mdrflash.status.Status`. Temperatures are in
kelvin (``dT_mean``, ``dT_flash``); divide by the attribute ``T0`` for ``ΔT/T0``. The
attributes hold the configuration (JSON) and its hash, the solver fingerprint, counts of
failed solves and exceptions, and the provenance (JSON). Several sweeps go into one file as
groups (:func:`write_results`).
"""

import os

import numpy as np

from .. import io, provenance
from ..errors import ParameterError
from ..status import Status
from .config import SPECS
from .task import VARIABLES, material_for

#: dataset attributes that describe one run (timings, host, reuse counters), not the numbers
RUN_ATTRS = ("provenance", "chunks_computed", "chunks_reused", "chunk_realisations")
MAX_EXCEPTIONS_LISTED = 100
_REALISATION_ATTRS = {"units": "1", "long_name": "realisation index r (profile from "
                                                 "SeedSequence(seed, spawn_key=(r,)))"}
_DTYPES = {"str": str, "int": np.int64}


def build_dataset(config, arrays, *, errors=(), run_attrs=None, run_provenance=None):
    """The Dataset of one sweep.

    Parameters
    ----------
    config : SweepConfig
        The sweep.
    arrays : dict
        ``{variable: ndarray of config.shape}`` for every name of :data:`VARIABLES`.
    errors : list of dict
        Solves that raised (``point``, ``realisation``, ``error``).
    run_attrs : dict, optional
        Attributes of this run (:data:`RUN_ATTRS` and others).
    run_provenance : tuple of dict, optional
        ``(parameters, timings)`` of the provenance record.
    """
    import xarray as xr
    coords = {}
    for name, vals in config.axes.items():
        spec = SPECS[name]
        arr = np.array(vals, dtype=_DTYPES.get(spec.kind, np.float64))
        coords[name] = (name, arr, {"units": spec.units, "long_name": spec.long_name})
    coords["realisation"] = ("realisation", np.arange(config.realisations, dtype=np.int32),
                             dict(_REALISATION_ATTRS))
    data = {}
    for name, (_, units, long_name) in VARIABLES.items():
        attrs = {"units": units, "long_name": long_name}
        if name == "status":
            attrs["flag_values"] = np.array([int(s) for s in Status], dtype=np.int8)
            attrs["flag_meanings"] = " ".join(s.label for s in Status)
        data[name] = (config.dims, arrays[name], attrs)
    ds = xr.Dataset(data, coords=coords)
    lam, Lam = set(), set()
    for p in config._material_points():
        mat = material_for(p)
        if mat.thermal:
            lam.add(mat.lambda_star)
            if p["rms_height"] is not None:  # (a measured surface sets its own h)
                Lam.add(mat.shear_modulus * p["rms_height"] ** 2
                        / (mat.lambda_star * mat.relaxation_time * mat.T0))
    cfg = config.to_dict()
    parameters, timings = run_provenance or ({}, {})
    ds.attrs = {
        "title": f"mdrflash sweep {config.name!r}",
        "sweep_name": config.name,
        "config": io.dumps(cfg, sort_keys=True),
        "config_hash": config.config_hash(),
        "solver_fingerprint": provenance.solver_fingerprint(),
        "T0": config.T0,
        "seed": config.seed,
        "seed_scheme": "realisation r: numpy default_rng(SeedSequence(seed, spawn_key=(r,))); "
                       "the same r gives the same phases at every point (common random numbers)",
        "thermal": int(config.thermal),
        "isothermal": int(config.isothermal),
        "lambda_star": io.dumps(sorted(lam)),
        "Lambda": io.dumps(sorted(Lam)),
        "n_solves": config.n_solves,
        "n_nonconverged": int((~arrays["converged"]).sum()),
        "n_exceptions": len(errors),
        "exceptions": io.dumps(sorted(errors, key=io.dumps)[:MAX_EXCEPTIONS_LISTED]),
        **(run_attrs or {}),
        "provenance": io.dumps(provenance.provenance({"config": cfg, **parameters}, timings)),
    }
    return ds


def write_results(datasets, out, grouped):
    """Write ``{name: Dataset}`` to ``out`` atomically: one group per sweep when ``grouped``
    (the root records the group names and provenance), else the single dataset."""
    if not grouped:
        (ds,) = datasets.values()
        return io.write_netcdf(out, ds)
    names = list(datasets)
    return io.write_netcdf(out, datasets, attrs={
        "title": "mdrflash sweeps", "groups": io.dumps(names),
        "provenance": io.dumps(provenance.provenance({"groups": names}))})


def result_groups(path):
    """Names of the sweep groups of a results file (empty for a single-sweep file)."""
    import h5netcdf
    try:
        with h5netcdf.File(os.fspath(path), "r") as f:
            return list(f.groups)
    except FileNotFoundError:
        raise ParameterError(f"results file not found: {path}") from None
    except OSError as exc:
        raise ParameterError(f"cannot read {path}: {exc}") from None


def open_results(path, group=None):
    """Load a results file (or one group of a multi-sweep file) fully into memory."""
    import xarray as xr
    if not os.path.exists(path):
        raise ParameterError(f"results file not found: {path}")
    try:
        return xr.load_dataset(os.fspath(path), engine="h5netcdf", group=group)
    except OSError as exc:
        raise ParameterError(f"cannot read {path} (group {group}): {exc}") from None


def strip_run_attrs(ds):
    """A copy of ``ds`` without the attributes that describe one run (:data:`RUN_ATTRS`):
    what is left is identical for any two runs of the same configuration."""
    out = ds.copy()
    out.attrs = {k: v for k, v in ds.attrs.items() if k not in RUN_ATTRS}
    return out


def status_counts(ds):
    """``{status label: count}`` over every solve of a dataset (labels of :class:`Status`)."""
    codes, counts = np.unique(np.asarray(ds["status"]).ravel(), return_counts=True)
    return {Status(int(c)).label: int(n) for c, n in zip(codes, counts)}
