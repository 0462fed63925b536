"""Where a sweep's tasks run: in this process, a local process pool, any
:class:`concurrent.futures.Executor`, or Dask; and how a run is interrupted.

* **Process pool**: ``forkserver`` workers (plain ``fork`` would copy the parent's threads'
  locks: tqdm's monitor thread, a dask client, numba's threading layer once initialised; it
  can deadlock). Every worker loads the numba kernels from their cache (``cache=True``) and
  watches the submitting process, exiting when it is gone (:func:`watch_parent`).
* **Dask**: a ``LocalCluster`` started here, or a scheduler address; ``distributed`` is
  imported only then.
* **Interrupts**: Ctrl-C (``KeyboardInterrupt``) and, inside :func:`sigterm_as_interrupt`,
  SIGTERM (e.g. a batch system's time limit) stop the run: pending tasks are cancelled, the
  pool's workers are terminated, the finished chunks stay on disk.
"""

import concurrent.futures as cf
import contextlib
import logging
import os
import signal
import threading
import time

from ..errors import ParameterError
from ..memory import retain_freed_memory
from .config import _integer

log = logging.getLogger("mdrflash.sweep")


class Executor:
    """The executor to submit to (None: serial, in this process), and what to shut down.

    Parameters
    ----------
    executor : concurrent.futures.Executor or distributed.Client, optional
        Used as given; not shut down here.
    workers : int, optional
        Local process pool size (``None`` or 1: serial); with ``scheduler="local"`` the
        number of Dask workers (default ``os.cpu_count()``).
    scheduler : str, optional
        ``"local"`` (start a Dask LocalCluster) or the address of a Dask scheduler.
    n_tasks : int
        Number of tasks (a pool larger than that is not started).
    """

    def __init__(self, executor, workers, scheduler, n_tasks):
        self.owned = []
        self.label = "serial"
        self.executor = None
        if executor is not None and scheduler is not None:
            raise ParameterError("give executor or scheduler, not both")
        if executor is not None:
            if hasattr(executor, "get_executor") and not isinstance(executor, cf.Executor):
                executor = executor.get_executor(pure=False)  # a distributed.Client
            if not isinstance(executor, cf.Executor):
                raise ParameterError("executor must be a concurrent.futures.Executor "
                                     "(or a dask.distributed Client)")
            self.executor = executor
            self.label = type(executor).__name__
        elif scheduler is not None:
            self._dask(scheduler, workers)
        elif workers is not None and _integer("workers", workers, 1) > 1:
            import multiprocessing as mp
            nw = min(workers, max(n_tasks, 1))
            pool = cf.ProcessPoolExecutor(nw, mp_context=mp.get_context("forkserver"),
                                          initializer=watch_parent, initargs=(os.getpid(),))
            self.executor = pool
            self.owned.append(lambda interrupted: shutdown_pool(pool, interrupted))
            self.label = f"process pool ({nw} workers, forkserver)"

    def _dask(self, scheduler, workers):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ParameterError("--scheduler needs dask.distributed; install it with "
                                 "pip install 'mdrflash[dask]'") from None
        if scheduler == "local":
            nw = os.cpu_count() if workers is None else _integer("workers", workers, 1)
            cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            self.owned.append(lambda interrupted: cluster.close())
            client = Client(cluster)
            self.label = f"dask LocalCluster ({nw} workers)"
        else:
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ParameterError(f"cannot connect to the dask scheduler {scheduler}: "
                                     f"{exc}") from None
            self.label = f"dask scheduler {scheduler}"
        self.owned.insert(0, lambda interrupted: client.close())
        self.executor = client.get_executor(pure=False)

    def run(self, fn, items, on_result):
        """Call ``fn(*args)`` for every ``(key, args)`` of ``items`` and ``on_result(key,
        result)`` in this process as each finishes (in order when serial); pending tasks
        are cancelled if anything raises (an interrupt included)."""
        if self.executor is None:
            for key, args in items:
                on_result(key, fn(*args))
            return
        futures = {}
        try:
            for key, args in items:
                futures[self.executor.submit(fn, *args)] = key
            for fut in cf.as_completed(futures):
                on_result(futures.pop(fut), fut.result())
        finally:
            for fut in futures:
                fut.cancel()

    def close(self, interrupted=False):
        """Shut down what this object started (after an interrupt, without waiting)."""
        for fn in self.owned:
            try:
                fn(interrupted)
            except Exception as exc:  # closing must not hide the sweep's own outcome
                log.warning("closing the executor: %s", exc)


def watch_parent(parent_pid, interval=0.5):
    """Pool-worker initializer: exit when the submitting process ``parent_pid`` is gone
    (and :func:`retain_freed_memory`).

    A pool worker blocks on its task queue and would outlive a submitting process killed
    with SIGKILL: the queue's pipe never reports EOF, and the forkserver (the worker's actual
    parent) stays alive as long as its children do. A daemon thread polls ``parent_pid``.
    """
    def gone():
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        try:  # a killed parent may linger as a zombie until its own parent reaps it
            with open(f"/proc/{parent_pid}/stat") as fh:
                return fh.read().rsplit(")", 1)[1].split()[0] in "ZX"
        except (OSError, IndexError):
            return False

    def watch():
        while not gone():
            time.sleep(interval)
        os._exit(1)

    threading.Thread(target=watch, name="mdrflash-parent-watch", daemon=True).start()
    retain_freed_memory()


def shutdown_pool(pool, interrupted):
    """Shut down a process pool this module started; on an interrupt, do not wait for the
    running tasks: terminate the pool's worker processes (their results are not needed)."""
    if not interrupted:
        pool.shutdown(wait=True, cancel_futures=True)
        return
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(5)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Inside the block, SIGTERM raises ``KeyboardInterrupt`` like Ctrl-C (main thread only)."""
    old = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
