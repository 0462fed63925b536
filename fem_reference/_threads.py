"""Run a block with single-threaded BLAS.

Krylov solvers spend their time in level-1 BLAS on long vectors. OpenBLAS
threads those calls, and on a loaded 2-core machine the threads wait for each
other: the same 185 GMRES iterations took 1.3 s idle and 18-34 s with one other
busy process, against 2.5 s single-threaded in both cases. This helper limits
BLAS to one thread for the duration of a solve with ``threadpoolctl`` (a
required dependency).
"""

from __future__ import annotations

import contextlib

from threadpoolctl import threadpool_limits

__all__ = ["single_threaded_blas"]


@contextlib.contextmanager
def single_threaded_blas():
    """Context manager limiting BLAS to one thread; restores the previous setting."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield
