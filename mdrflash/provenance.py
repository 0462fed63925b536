"""Provenance: what every output of mdrflash, fem_reference and the validation report records.

:func:`provenance` returns the package version, git commit, command line, host, platform,
time, the versions of the numeric stack (Python, numpy, scipy, numba, scikit-fem, xarray,
h5netcdf, meshio: they decide the numbers), and the run's parameters and timings.
:func:`solver_fingerprint` hashes the source files that determine a solve's numbers; sweep
checkpoints and the report's cached sweeps are reused only under the same fingerprint.

Every lookup that cannot change during a run (version, commit, library versions, platform,
fingerprint) is done once per process.
"""

import datetime as _dt
import functools
import hashlib
import os
import platform
import subprocess
import sys
from importlib import metadata

_PKG_DIR = os.path.dirname(os.path.abspath(__file__))

#: distributions whose versions :func:`stack_versions` records (distribution names)
STACK = ("numpy", "scipy", "numba", "scikit-fem", "xarray", "h5netcdf", "meshio")

#: the files (relative to the package) whose code determines a solve's numbers: the
#: numerics and the sweep's unit of work (profiles, materials and solves of one task)
SOLVER_FILES = ("status.py", "kernels.py", "kernels_continuum.py", "kernels_peclet.py",
                "conduction.py", "solver.py", "surface.py", "material.py", "topography.py",
                "sweep/task.py", "data/peclet_mean_table.npz")


@functools.lru_cache(maxsize=1)
def package_version():
    """Installed version of the ``mdrflash`` distribution (``0+unknown`` when not installed)."""
    try:
        return metadata.version("mdrflash")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def git_commit(path=None):
    """Commit hash of the repository holding ``path`` (default: this package), with a
    ``-dirty`` suffix when the work tree has uncommitted changes; ``unknown`` outside git."""
    return _git_commit(os.path.abspath(path or _PKG_DIR))


@functools.lru_cache(maxsize=8)
def _git_commit(where):
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=where, capture_output=True, text=True, timeout=5).stdout.strip()
        return out + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


@functools.lru_cache(maxsize=1)
def stack_versions():
    """``{name: version}`` of Python and the distributions of :data:`STACK` (``"not
    installed"`` for a missing one); read from the installed metadata, nothing imported."""
    out = {"python": platform.python_version()}
    for dist in STACK:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


@functools.lru_cache(maxsize=1)
def platform_text():
    """The platform string, e.g. ``Linux-6.1-x86_64-with-glibc2.36``."""
    return platform.platform()


@functools.lru_cache(maxsize=1)
def solver_fingerprint():
    """SHA-256 of the files of :data:`SOLVER_FILES`, each whole, in that order.

    Two runs with the same fingerprint compute the same numbers for the same inputs (a
    commit hash is not enough: it changes with every edit anywhere, and a dirty work tree
    hides edits). The files are read from disk, so a function replaced at run time (a test
    harness) does not change it.
    """
    h = hashlib.sha256()
    for name in SOLVER_FILES:
        h.update(name.encode())
        with open(os.path.join(_PKG_DIR, *name.split("/")), "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def provenance(parameters=None, timings=None):
    """A dict recording version, commit, command line, host, platform, time, the numeric
    stack's versions, ``parameters`` and ``timings``."""
    return {
        "package": "mdrflash",
        "version": package_version(),
        "git_commit": git_commit(),
        "command": " ".join(sys.argv),
        "python": sys.version.split()[0],
        "host": platform.node(),
        "platform": platform_text(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "versions": dict(stack_versions()),
        "parameters": dict(parameters or {}),
        "timings": dict(timings or {}),
    }
