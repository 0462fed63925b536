"""Checkpoints of a sweep: one file per finished task, so an interrupted sweep resumes.

With an output file ``out``, each finished chunk is written (by the submitting process:
workers need no shared file system) to ``out + ".chunks/<sweep name>/p<point>-r<r0>.npz"``
through :func:`mdrflash.io.atomic_write` (temporary file, fsync, rename, fsync of the
directory). An interrupted sweep (Ctrl-C, kill, crash) resumes from there without
recomputing finished chunks. The directory holds a ``manifest.json`` with a hash of the
configuration and the chunk layout, and the solver fingerprint: resuming with a *different*
configuration or ``chunk_realisations``, or under other solver code, raises
:class:`~mdrflash.errors.ParameterError` (old chunks are never silently reused or deleted;
``resume=False`` discards them).
"""

import json
import logging
import os
import shutil

import numpy as np

from .. import io, provenance
from ..errors import ParameterError
from .task import VARIABLES

log = logging.getLogger("mdrflash.sweep")


class ChunkStore:
    """The checkpoint directory of one sweep.

    Parameters
    ----------
    directory : str
        ``out + ".chunks/<sweep name>"``.
    key : str
        Hash of the configuration and the chunk layout.
    config : SweepConfig
        The sweep (recorded in the manifest).
    chunk : int
        Realisations per task.
    tasks : list of tuple
        ``(task id, point index, params, r0, r1)`` of every task.
    """

    def __init__(self, directory, key, config, chunk, tasks):
        self.directory = directory
        self.key = key
        self.config = config
        self.chunk = chunk
        self.tasks = tasks

    def path(self, tid):
        """File of task ``tid``."""
        _, p, _, r0, _ = self.tasks[tid]
        return os.path.join(self.directory, f"p{p:06d}-r{r0:06d}.npz")

    def open(self, resume):
        """Create the directory and manifest, or check an existing one; return the finished
        chunks ``{task id: result}`` (arrays of :data:`VARIABLES` and ``errors``)."""
        d = self.directory
        manifest = os.path.join(d, "manifest.json")
        if not resume and os.path.isdir(d):
            shutil.rmtree(d)
        os.makedirs(d, exist_ok=True)
        for f in os.listdir(d):
            if ".tmp" in f:  # left by an interrupted write; never a finished chunk
                os.remove(os.path.join(d, f))
        fingerprint = provenance.solver_fingerprint()
        commit = provenance.git_commit()
        if os.path.exists(manifest):
            with open(manifest) as fh:
                old = json.load(fh)
            if old.get("config_hash") != self.key:
                raise ParameterError(
                    f"checkpoint directory {d} was written for a different sweep configuration "
                    f"or chunk layout (hash {str(old.get('config_hash'))[:12]} != "
                    f"{self.key[:12]}); remove it or restart with resume=False (--restart) to "
                    "discard it")
            if old.get("solver_fingerprint") != fingerprint:
                raise ParameterError(
                    f"checkpoint directory {d} was computed by other solver code (commit "
                    f"{old.get('git_commit')}, solver fingerprint "
                    f"{str(old.get('solver_fingerprint'))[:12]}; now {commit}, "
                    f"{fingerprint[:12]}): resuming would mix numbers of two solvers; "
                    "restart with resume=False (--restart) to discard it")
            if old.get("git_commit") != commit:
                log.info("%s: resuming checkpoints written by commit %s with commit %s (same "
                         "solver code)", self.config.name, old.get("git_commit"), commit)
        else:
            io.write_json(manifest, {"config_hash": self.key, "config": self.config.to_dict(),
                                     "chunk_realisations": self.chunk,
                                     "n_tasks": len(self.tasks),
                                     "version": provenance.package_version(),
                                     "git_commit": commit, "solver_fingerprint": fingerprint})
        done = {}
        for tid in range(len(self.tasks)):
            path = self.path(tid)
            if not os.path.exists(path):
                continue
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                if meta.get("config_hash") != self.key or meta.get("task") != tid:
                    raise ParameterError(f"checkpoint {path} does not belong to this sweep "
                                         "(config hash or task differs); remove the directory")
                done[tid] = dict({name: z[name] for name in VARIABLES},
                                 errors=meta.get("errors", []))
        return done

    def save(self, tid, res):
        """Write the result of task ``tid`` (atomically)."""
        _, p, _, r0, r1 = self.tasks[tid]
        meta = io.dumps({"config_hash": self.key, "task": tid, "point": p, "r0": r0, "r1": r1,
                         "seconds": res["seconds"], "errors": res.get("errors", [])})
        arrays = {name: res[name] for name in VARIABLES}
        io.atomic_write(self.path(tid), lambda fh: np.savez(fh, meta=np.array(meta), **arrays))

    def remove(self):
        """Delete the directory (after the final file is written)."""
        shutil.rmtree(self.directory, ignore_errors=True)
