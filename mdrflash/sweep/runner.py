"""Running sweeps: :func:`run_sweep` and :func:`run_sweeps`.

A run splits every sweep into tasks (one point × a block of ``chunk_realisations``
realisations, :mod:`.task`), restores the tasks finished by an interrupted run
(:mod:`.checkpoint`), submits the rest to one executor (:mod:`.executors`), stores and
checkpoints every result as it arrives, and builds and writes the datasets
(:mod:`.dataset`). Realisation ``r`` of every point is drawn from ``realisation_rng(seed,
r)``: the phases of realisation ``r`` are the same at every point (common random numbers),
and results do not depend on the executor, the worker count or the chunking.
"""

import dataclasses
import hashlib
import logging
import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..status import Status
from . import task
from .checkpoint import ChunkStore
from .config import SweepConfig, _integer
from .dataset import build_dataset, write_results
from .executors import Executor

log = logging.getLogger("mdrflash.sweep")


@dataclass
class _Job:
    """One sweep of a run: its tasks, result arrays and counters."""

    config: SweepConfig
    chunk: int
    hash: str
    store: ChunkStore | None
    arrays: dict
    tasks: list            # (task id, point index, params, r0, r1)
    done: set
    computed: int = 0
    reused: int = 0
    solves_computed: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    errors: list = dataclasses.field(default_factory=list)

    def put(self, tid, res):
        """Store a task's result in the arrays (and its errors)."""
        _, p, params, r0, r1 = self.tasks[tid]
        idx = np.unravel_index(p, self.config.shape[:-1])
        for name in task.VARIABLES:
            self.arrays[name][idx + (slice(r0, r1),)] = res[name]
        for r, message in res.get("errors", ()):
            self.errors.append({"point": {k: params[k] for k in self.config.axes},
                                "realisation": int(r), "error": message})


def _make_job(config, chunk_realisations, chunks_root):
    chunk = config.realisations if chunk_realisations is None else \
        min(_integer("chunk_realisations", chunk_realisations, 1), config.realisations)
    # checkpoints are keyed by the configuration *and* the chunk layout
    h = hashlib.sha256(f"{config.config_hash()}/chunk={chunk}".encode()).hexdigest()
    arrays = {name: np.full(config.shape, task.FILL[dt], dtype=dt)
              for name, (dt, _, _) in task.VARIABLES.items()}
    tasks = []
    for p, (_, params) in enumerate(config.points()):
        for r0 in range(0, config.realisations, chunk):
            tasks.append((len(tasks), p, params, r0, min(r0 + chunk, config.realisations)))
    store = None if chunks_root is None else \
        ChunkStore(os.path.join(chunks_root, config.name), h, config, chunk, tasks)
    return _Job(config, chunk, h, store, arrays, tasks, set())


def _progress_bar(progress, total, initial, desc):
    from tqdm.auto import tqdm
    disable = {True: None, False: True, "always": False}.get(progress)
    if disable is None and progress is not True:
        raise ParameterError(f"progress must be True, False or 'always', got {progress!r}")
    return tqdm(total=total, initial=initial, unit="solve", desc=desc, file=sys.stderr,
                disable=disable, smoothing=0.05, dynamic_ncols=True)


def run_sweeps(configs, out=None, *, executor=None, workers=None, scheduler=None,
               chunk_realisations=None, progress=True, resume=True, keep_chunks=False):
    """Run several sweeps through one executor; with ``out``, one NetCDF file, one group each.

    Parameters are those of :func:`run_sweep`; every sweep's tasks are submitted together, so
    the workers stay busy across sweeps. Returns ``{name: Dataset}``.
    """
    configs = list(configs)
    if not configs or not all(isinstance(c, SweepConfig) for c in configs):
        raise ParameterError("configs must be a non-empty list of SweepConfig")
    names = [c.name for c in configs]
    if len(set(names)) != len(names):
        raise ParameterError(f"sweep names must be distinct, got {names}")
    return _run(configs, out, executor, workers, scheduler, chunk_realisations, progress,
                resume, keep_chunks, grouped=True)


def run_sweep(config, out=None, *, executor=None, workers=None, scheduler=None,
              chunk_realisations=None, progress=True, resume=True, keep_chunks=False):
    """Run a sweep: every point × realisation, batched, checkpointed, as an xarray Dataset.

    Parameters
    ----------
    config : SweepConfig
        The sweep.
    out : str or path, optional
        NetCDF file to write (atomically). Chunks are checkpointed in ``out + ".chunks/"``.
        None: in memory, no checkpoints.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Where to run the tasks; not shut down here.
    workers : int, optional
        Local process pool size (``None`` or 1: serial, in this process); with
        ``scheduler="local"`` the number of Dask workers (default ``os.cpu_count()``).
    scheduler : str, optional
        ``"local"`` (start a Dask LocalCluster) or the address of a Dask scheduler.
    chunk_realisations : int, optional
        Realisations per task (default: all realisations of a point in one task).
    progress : bool or "always"
        Progress bar (solves/s and ETA) on stderr: True shows it when stderr is a terminal,
        "always" forces it, False hides it.
    resume : bool
        Reuse finished chunks of an interrupted run of the same configuration (default).
        False discards existing checkpoints first.
    keep_chunks : bool
        Keep the chunk directory after the final file is written.

    Returns
    -------
    xarray.Dataset
        Dims ``hurst, vbar, Fbar, [extra axes,] realisation``; variables of
        :data:`~mdrflash.sweep.task.VARIABLES` with ``units`` and ``long_name``; attrs with
        the configuration (JSON), its hash, provenance (JSON), ``T0``, ``chunks_computed``,
        ``chunks_reused`` (:mod:`mdrflash.sweep.dataset`).

    Raises
    ------
    ParameterError
        Bad arguments, or checkpoints of a different configuration in ``out + ".chunks"``.
    """
    if not isinstance(config, SweepConfig):
        raise ParameterError("config must be a SweepConfig")
    return _run([config], out, executor, workers, scheduler, chunk_realisations, progress,
                resume, keep_chunks, grouped=False)[config.name]


def _run(configs, out, executor, workers, scheduler, chunk_realisations, progress, resume,
         keep_chunks, grouped):
    t0 = time.perf_counter()
    out = None if out is None else os.fspath(out)
    chunks_root = None if out is None else out + ".chunks"
    if out is not None:
        parent = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(parent):
            raise ParameterError(f"output directory does not exist: {parent}")
    jobs = [_make_job(c, chunk_realisations, chunks_root) for c in configs]
    for job in jobs:
        if job.store is not None:
            for tid, res in job.store.open(resume).items():
                job.put(tid, res)
                job.done.add(tid)
                job.reused += 1
    pending = [((job, tid), (job.tasks[tid][2], job.tasks[tid][3], job.tasks[tid][4]))
               for job in jobs for tid in range(len(job.tasks)) if tid not in job.done]
    total = sum(j.config.n_solves for j in jobs)
    reused = sum(j.tasks[t][4] - j.tasks[t][3] for j in jobs for t in j.done)
    for job in jobs:
        log.info("%s: %d points x %d realisations = %d solves in %d chunks; %d reused from "
                 "checkpoints", job.config.name, job.config.n_points, job.config.realisations,
                 job.config.n_solves, len(job.tasks), job.reused)
    bar = _progress_bar(progress, total, reused, "sweep" if len(jobs) > 1 else jobs[0].config.name)

    def finish(key, res):
        job, tid = key
        job.put(tid, res)
        if job.store is not None:
            job.store.save(tid, res)
        job.done.add(tid)
        job.computed += 1
        job.seconds += res["seconds"]
        job.cpu_seconds += res.get("cpu_seconds", 0.0)
        _, _, _, r0, r1 = job.tasks[tid]
        job.solves_computed += r1 - r0
        bar.update(r1 - r0)

    try:
        ex = Executor(executor, workers, scheduler, len(pending))
    except BaseException:
        bar.close()
        raise
    interrupted = True
    try:
        # task.solve_chunk is looked up now, so that a replaced one (a test harness) is used
        ex.run(task.solve_chunk, pending, finish)
        interrupted = False
    finally:
        bar.close()
        ex.close(interrupted)
    wall = time.perf_counter() - t0
    run_solves = sum(job.solves_computed for job in jobs)
    datasets = {}
    for job in jobs:
        datasets[job.config.name] = build_dataset(
            job.config, job.arrays, errors=job.errors,
            run_attrs={"chunk_realisations": job.chunk, "chunks_computed": job.computed,
                       "chunks_reused": job.reused},
            run_provenance=(
                {"executor": ex.label},
                # wall_s and solves_per_s are of the whole run (every sweep of a multi-sweep
                # run); compute_s / compute_cpu_s: summed wall / CPU time of this sweep's tasks
                {"wall_s": wall, "compute_s": job.seconds, "compute_cpu_s": job.cpu_seconds,
                 "solves_computed": job.solves_computed, "run_solves_computed": run_solves,
                 "solves_per_s": run_solves / wall if wall > 0 else None}))
    if out is not None:
        write_results(datasets, out, grouped)
        if not keep_chunks:
            for job in jobs:
                job.store.remove()
            try:
                os.rmdir(chunks_root)
            except OSError:
                pass
    for job in jobs:
        if job.errors:
            log.warning("%s: %d solves raised an arithmetic error and are recorded as failed "
                        "(status %d; dataset attribute 'exceptions')", job.config.name,
                        len(job.errors), Status.EXCEPTION)
        n_bad = int((~job.arrays["converged"]).sum())
        log.info("%s: %d chunks computed, %d reused; %d of %d solves not converged; %.1f s",
                 job.config.name, job.computed, job.reused, n_bad, job.config.n_solves, wall)
    return datasets
