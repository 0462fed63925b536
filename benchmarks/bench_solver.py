"""Benchmark: isothermal force-controlled solves, compiled kernel vs plain-Python twin.

Run: ``python benchmarks/bench_solver.py [--quick]``. Prints the speed ratio kernel/twin
(target >= 300x; for the batch, per site update, since rows need
different numbers of passes) and the kernel's site-update rate (target >= 5e8 site updates per second
per core), both measured in this run. A "site update" is one site of one exact ring pass;
the full-contact threshold scan counts as one pass.
"""

import argparse
import json
import math
import sys
import time

import numpy as np

from mdrflash import Material, kernels, reference
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

TARGET_RATIO = 300.0
TARGET_RATE = 5e8


def _best(fn, repeat):
    best = math.inf
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and twin samples")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    n, dx, h, H = 5000, 2e-6, 1e-6, 0.7
    R = 200
    mat = Material(1e6, 1e4)
    k = mat.stiffness(dx)
    Z = self_affine_profiles(n, dx, h, H, R, seed=1)
    slopes = np.ascontiguousarray(Z - np.roll(Z, -1, axis=1)) / dx
    ms = np.argmax(Z, axis=1).astype(np.int64)
    cases = [(0.1, 0.5), (1.0, 5.0), (10.0, 50.0)]
    rows = []
    for vbar, Fbar in cases:
        e = math.exp(-1.0 / vbar)
        FN = Fbar * k * Z.std(axis=1)
        # warm-up compile
        kernels.solve_force(Z[0], slopes[0], ms[0], e, vbar, k, 1.0, FN[0], 1e-10, 200)
        t_k, out = _best(lambda: kernels.solve_force(Z[0], slopes[0], ms[0], e, vbar, k, 1.0,
                                                     FN[0], 1e-10, 200), 5 if args.quick else 50)
        passes = int(out[4]) + 1  # + threshold scan
        t_py, out_py = _best(lambda: reference.solve_force(list(Z[0]), dx, e, vbar, k, FN[0]), 1)
        assert abs(out_py[0] - out[0]) <= 1e-9 * h, "twin and kernel disagree"
        W = np.empty((R, n)); Fo = np.empty((R, n)); C = np.empty((R, n), dtype=np.bool_); res = np.empty((R, 6))
        batch = lambda: kernels.solve_force_batch(Z, slopes, ms, e, vbar, k, 1.0, FN,  # noqa: E731
                                                  1e-10, 200, W, Fo, C, res)
        batch()  # warm-up
        t_b, _ = _best(batch, 3 if args.quick else 10)
        batch_updates = float(np.sum(res[:, 4] + 1) * n + R * n)  # + final state pass
        n_twin = 2 if args.quick else 5
        t_twin_b, outs = _best(lambda: [reference.solve_force(list(Z[r]), dx, e, vbar, k, FN[r])
                                        for r in range(n_twin)], 1)
        twin_per = t_twin_b / n_twin
        # the twin does the same passes (same algorithm); compare per site update
        twin_updates = float(sum(o[3] + 1 for o in outs) * n)
        rows.append(dict(vbar=vbar, Fbar=Fbar, passes=passes, single_kernel_s=t_k,
                         single_twin_s=t_py, single_ratio=t_py / t_k,
                         single_rate=passes * n / t_k, batch_kernel_s=t_b,
                         batch_rate=batch_updates / t_b, batch_twin_s_per_solve=twin_per,
                         batch_ratio=(t_twin_b / twin_updates) / (t_b / batch_updates),
                         all_converged=bool(np.all(res[:, 5] <= 1))))
    print(f"isothermal force control, n={n}, H={H}, batch of {R} realisations (1 core)")
    print(f"{'vbar':>6} {'Fbar':>6} {'passes':>6} {'kernel':>10} {'twin':>9} {'ratio':>7} "
          f"{'rate/s':>9} | {'batch':>8} {'rate/s':>9} {'ratio':>7}")
    for r in rows:
        print(f"{r['vbar']:6g} {r['Fbar']:6g} {r['passes']:6d} {r['single_kernel_s']*1e6:8.1f}us "
              f"{r['single_twin_s']*1e3:7.1f}ms {r['single_ratio']:7.0f} {r['single_rate']:9.2e} | "
              f"{r['batch_kernel_s']*1e3:6.1f}ms {r['batch_rate']:9.2e} {r['batch_ratio']:7.0f}")
    worst_ratio = min(min(r["single_ratio"], r["batch_ratio"]) for r in rows)
    worst_rate = min(min(r["single_rate"], r["batch_rate"]) for r in rows)
    print(f"worst speed ratio kernel/twin: {worst_ratio:.0f}x (target >= {TARGET_RATIO:.0f}x) "
          f"{'PASS' if worst_ratio >= TARGET_RATIO else 'MISS'}")
    print(f"worst kernel rate: {worst_rate:.2e} site updates/s (target >= {TARGET_RATE:.0e}) "
          f"{'PASS' if worst_rate >= TARGET_RATE else 'MISS'}")
    prov = provenance(parameters=dict(n=n, hurst=H, realisations=R, cases=cases))
    print(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}")
    if args.json:
        print(json.dumps(dict(rows=rows, provenance=prov)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
