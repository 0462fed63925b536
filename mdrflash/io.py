"""Writers every output goes through: JSON (NaN as null), NetCDF, and the atomic replace.

* :func:`dumps` / :func:`write_json`: valid JSON (NaN and ±inf become ``null``; numpy
  scalars and arrays, paths and enums become plain JSON values).
* :func:`write_netcdf`: one Dataset, or several as groups of one file (NetCDF4 via
  h5netcdf), written atomically; attributes are made NetCDF-safe (:func:`netcdf_attrs`).
* :func:`atomic_replace`: write to a temporary file beside the target, fsync it, rename it
  over the target, fsync the directory. A reader never sees a partial file, and a crash
  (or a kill) leaves either the old file or the new one; the temporary file is removed if
  the write fails or is interrupted. Every file this package writes for later reuse (sweep
  chunks, manifests, results, report data) goes through it.
"""

import enum
import json
import math
import os
from pathlib import Path

import numpy as np


def jsonable(obj):
    """``obj`` as plain JSON values: dicts (keys as str), lists, str, int, float, bool, None.

    NaN and ±inf become None; numpy scalars and arrays, tuples, paths and enums (their
    value) are converted; anything else becomes its ``str``.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, enum.Enum):
        return jsonable(obj.value)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, Path):
        return str(obj)
    return str(obj)


def dumps(obj, **kw):
    """JSON text of ``obj`` (:func:`jsonable`: NaN/inf as null, numpy types converted)."""
    return json.dumps(jsonable(obj), allow_nan=False, **kw)


def write_json(path, obj, *, indent=1):
    """Write ``obj`` as JSON (:func:`dumps`) to ``path`` atomically; returns the path."""
    text = dumps(obj, indent=indent) + "\n"
    atomic_write(path, lambda fh: fh.write(text), binary=False)
    return Path(path)


def fsync_dir(path):
    """fsync a directory (makes a rename in it durable); silently skipped where unsupported."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_replace(path, write_to):
    """Write ``path`` atomically: ``write_to(tmp_path)``, fsync, ``os.replace``, fsync the
    directory. The temporary file (``<path>.tmp<pid>``) is removed if anything fails or is
    interrupted."""
    path = os.fspath(path)
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        write_to(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise
    fsync_dir(os.path.dirname(os.path.abspath(path)))


def atomic_write(path, writer, binary=True):
    """Write ``path`` atomically through ``writer(file_object)`` (:func:`atomic_replace`)."""
    def write_to(tmp):
        with open(tmp, "wb" if binary else "w", encoding=None if binary else "utf-8") as fh:
            writer(fh)
    atomic_replace(path, write_to)


def netcdf_attrs(attrs):
    """NetCDF-safe attributes: str, numbers and numeric arrays stay, booleans become 0/1,
    None becomes ``""``, anything else (dicts, lists) becomes JSON text."""
    out = {}
    for k, v in attrs.items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = int(v)
        elif isinstance(v, (int, float, str, np.integer, np.floating)):
            out[k] = v
        elif isinstance(v, np.ndarray) and v.dtype.kind in "iuf":
            out[k] = v
        elif v is None:
            out[k] = ""
        else:
            out[k] = dumps(v)
    return out


def write_netcdf(path, data, *, attrs=None):
    """Write a Dataset, or ``{group: Dataset}`` as groups of one file, atomically.

    Parameters
    ----------
    path : str or Path
        Target file (NetCDF4, engine h5netcdf).
    data : xarray.Dataset or dict of str to xarray.Dataset
        One dataset (written at the root), or several (one group each, in order).
    attrs : dict, optional
        Root attributes: merged into a single dataset's attributes, or the attributes of
        the (otherwise empty) root of a grouped file.

    Returns
    -------
    Path
    """
    import xarray as xr

    def safe(ds, extra=None):
        ds = ds.copy()
        ds.attrs = netcdf_attrs({**ds.attrs, **(extra or {})})
        for name in list(ds.data_vars) + list(ds.coords):
            ds[name].attrs = netcdf_attrs(ds[name].attrs)
        return ds

    if isinstance(data, xr.Dataset):
        def write_to(tmp):
            safe(data, attrs).to_netcdf(tmp, engine="h5netcdf", mode="w")
    else:
        def write_to(tmp):
            xr.Dataset(attrs=netcdf_attrs(attrs or {})).to_netcdf(tmp, engine="h5netcdf",
                                                                   mode="w")
            for name, ds in data.items():
                safe(ds).to_netcdf(tmp, engine="h5netcdf", mode="a", group=name)
    atomic_replace(path, write_to)
    return Path(path)
