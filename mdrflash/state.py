"""Saved steady states: :func:`save_state` / :func:`load_state` (``.npz``).

A state file holds one solve completely: the profile, the site arrays of the result
(deflection, force, contact, power, temperature, relaxation time; for the continuum scheme
the contact parts), the material, the inputs that re-create the solve with
:func:`mdrflash.slide`, the scalar observables and the provenance of the run that wrote it.
It is what ``mdrflash slide --save`` writes and what ``fem-reference state`` reads.

Layout: one ``numpy.savez`` archive with the arrays ``profile, w, f, contact, p, tau``
(``T``, ``contact_part``, ``contact_measure``, ``peclet_factor`` and, for continuum states,
the per-segment ``T_contact``, ``T_free``, ``contact_heat``, ``free_jump``,
``grazing_length`` when present) and ``meta``, a JSON text
(``format = "mdrflash-state"``, ``format_version``, ``mdrflash_version``, ``dx``,
``material``, ``inputs``, ``scalars``, ``provenance``). A file of another format version or
written by another mdrflash version is refused (its numbers may differ).
"""

import dataclasses
import json
import os

import numpy as np

from .errors import ParameterError

FORMAT = "mdrflash-state"
FORMAT_VERSION = 2
_ARRAYS = ("profile", "w", "f", "contact", "p", "tau", "T", "contact_part", "contact_measure",
           "peclet_factor", "T_contact", "T_free", "contact_heat", "free_jump", "grazing_length")
_SKIP = set(_ARRAYS) | {"material", "inputs", "provenance"}


def save_state(result, path, *, parameters=None, timings=None):
    """Write one :class:`~mdrflash.SlideResult` to ``path`` (``.npz`` is appended if missing).

    Parameters
    ----------
    result : SlideResult
        A single solve (one row).
    path : str or path-like
        Output file.
    parameters, timings : dict, optional
        Recorded in the file's provenance (e.g. the command line's options, the solve time).

    Returns
    -------
    str
        The path written.
    """
    from .io import atomic_write, dumps
    from .provenance import package_version, provenance
    from .solver import SlideResult
    if not isinstance(result, SlideResult):
        raise ParameterError("save_state needs one mdrflash.SlideResult (one row of a solve)")
    if result.profile is None or result.material is None:
        raise ParameterError("this result carries no profile/material (made by an older "
                             "mdrflash?): re-run the solve")
    path = os.fspath(path)
    if not path.endswith(".npz"):
        path += ".npz"
    arrays = {k: np.asarray(getattr(result, k)) for k in _ARRAYS if getattr(result, k) is not None}
    scalars = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)
               if f.name not in _SKIP}
    scalars["status"] = int(result.status)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION,
            "mdrflash_version": package_version(), "dx": result.dx,
            "material": result.material.to_dict(), "inputs": dict(result.inputs),
            "scalars": scalars, "provenance": provenance(parameters, timings)}
    arrays["meta"] = np.array(dumps(meta))

    def writer(fh):
        np.savez(fh, **arrays)

    atomic_write(path, writer)
    return path


def load_state(path):
    """Read a state written by :func:`save_state` back as a :class:`~mdrflash.SlideResult`.

    The result has every field of the original solve (site arrays, scalars, ``material``,
    ``inputs``, ``profile``) and its ``provenance``. Raises :class:`ParameterError` for a
    missing or unreadable file, another format, or a file written by another mdrflash
    version.
    """
    from .material import Material
    from .provenance import package_version
    from .solver import SlideResult
    from .status import Status
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise ParameterError(f"state file not found: {path}") from None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"cannot read state file {path}: {exc}") from None
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (KeyError, ValueError):
        raise ParameterError(f"{path} is not an mdrflash state file (no meta record)") from None
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise ParameterError(f"{path}: state format {meta.get('format')!r} version "
                             f"{meta.get('format_version')!r}; this mdrflash reads {FORMAT!r} "
                             f"version {FORMAT_VERSION}")
    if meta.get("mdrflash_version") != package_version():
        raise ParameterError(f"{path} was written by mdrflash {meta.get('mdrflash_version')}, "
                             f"this is {package_version()}: re-run the solve to save it again")
    scalars = dict(meta["scalars"])
    scalars["status"] = Status(scalars["status"])
    for k, v in scalars.items():
        if v is None and k in ("mu", "contact_slope", "energy_residual", "released_power"):
            scalars[k] = float("nan")
    fields = {f.name for f in dataclasses.fields(SlideResult)}
    kw = {k: v for k, v in scalars.items() if k in fields}
    kw.update({k: arrays[k] for k in _ARRAYS if k in arrays})
    kw["contact"] = kw["contact"].astype(bool)
    kw["material"] = Material(**meta["material"])
    kw["inputs"] = meta["inputs"]
    kw["provenance"] = meta["provenance"]
    return SlideResult(**kw)
