"""Provenance: package version, git commit, command line and host, attached to every output."""

import datetime as _dt
import functools
import os
import platform
import subprocess
import sys
from importlib import metadata

_PKG_DIR = os.path.dirname(os.path.abspath(__file__))


@functools.lru_cache(maxsize=1)
def package_version():
    """Installed version of the ``mdrflash`` distribution (``0+unknown`` when not installed).
    Read once per process (parsing the distribution's metadata costs ~0.1 ms a call)."""
    try:
        return metadata.version("mdrflash")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def git_commit(path=None):
    """Commit hash of the repository holding ``path`` (default: this package), with a
    ``-dirty`` suffix when the work tree has uncommitted changes; ``unknown`` outside git.
    Asked once per process and path (every output of a run records the same commit)."""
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


#: the modules whose code determines a solve's numbers; with the parts of sweep.py that turn
#: a point into solves and results (:data:`SWEEP_PARTS`) they make up :func:`solver_fingerprint`
SOLVER_FILES = ("kernels.py", "solver.py", "surface.py", "material.py")
SWEEP_PARTS = ("VARIABLES", "material_for", "solve_chunk", "_status_code")


@functools.lru_cache(maxsize=1)
def solver_fingerprint():
    """SHA-256 of the solver's source: :data:`SOLVER_FILES` and :data:`SWEEP_PARTS` as
    written in sweep.py.

    Two runs with the same fingerprint compute the same numbers for the same inputs; sweep
    checkpoints and the validation report's cached sweeps are reused only under the same
    fingerprint (a commit hash is not enough: it changes with every edit anywhere, and a
    dirty work tree hides edits)."""
    import hashlib

    h = hashlib.sha256()
    for name in SOLVER_FILES:
        h.update(name.encode())
        with open(os.path.join(_PKG_DIR, name), "rb") as fh:
            h.update(fh.read())
    for part in _top_level_sources("sweep.py", SWEEP_PARTS):
        h.update(part.encode())
    return h.hexdigest()


def _top_level_sources(filename, names):
    """Source text of top-level functions / assignments as written in the package's file
    (read from the file, so that a function replaced at run time, e.g. by a test harness,
    does not count), in the order of ``names``."""
    import ast

    with open(os.path.join(_PKG_DIR, filename), encoding="utf-8") as fh:
        text = fh.read()
    found = {}
    for node in ast.parse(text).body:
        if isinstance(node, ast.FunctionDef):
            found[node.name] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                if isinstance(t, ast.Name):
                    found[t.id] = node
    missing = [n for n in names if n not in found]
    if missing:
        raise LookupError(f"{missing} not found in {filename}")
    return [ast.get_source_segment(text, found[n]) for n in names]


def provenance(parameters=None, timings=None):
    """A dict recording version, commit, command line, host, time, parameters and timings."""
    return {
        "package": "mdrflash",
        "version": package_version(),
        "git_commit": git_commit(),
        "command": " ".join(sys.argv),
        "python": sys.version.split()[0],
        "host": platform.node(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "parameters": dict(parameters or {}),
        "timings": dict(timings or {}),
    }
