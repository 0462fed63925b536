"""Timing helper shared by the benchmark scripts (each run as ``python benchmarks/NAME.py``)."""

import math
import time


def best_pair(fa, fb, repeat):
    """Best-of-``repeat`` wall times of ``fa`` and ``fb``, measured alternately so that a
    change of machine load affects both. Returns ``(t_a, out_a, t_b, out_b)`` with the
    outputs of the last call of each."""
    ta = tb = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out_a = fa()
        ta = min(ta, time.perf_counter() - t)
        t = time.perf_counter()
        out_b = fb()
        tb = min(tb, time.perf_counter() - t)
    return ta, out_a, tb, out_b
