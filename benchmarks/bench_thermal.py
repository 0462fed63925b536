"""Benchmark: cost of the self-consistent thermal solve relative to the isothermal solve.

Run: ``python benchmarks/bench_thermal.py [--quick]``. Same profile (n = 5000, H = 0.7),
same (v̄, F̄); λ* = 1e-6 W/(m K) as in the paper-like set-up, so that ΔT_flash/T0 spans
1e-5 .. 0.1. Prints per-case times of `slide(isothermal=True)` and `slide(isothermal=False)`
(both end to end, best of 9 measured alternately) and their ratio; target: thermal <= 5x
isothermal. "passes" are ring passes per solve (isothermal / thermal, the thermal count
includes the isothermal start); "jumps" counts thermal force jumps (the window-edge search).
"""

import argparse
import sys
import time

import numpy as np

from mdrflash import Material, Status, slide
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

from _timing import best_pair

TARGET = 5.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    n, dx = 5000, 2e-6
    R = 4 if args.quick else 20
    Z = self_affine_profiles(n, dx, 1e-6, 0.7, R, seed=1)
    mat = Material(1e6, 1e4, lambda_star=1e-6)
    cases = [(0.1, 0.5), (0.1, 50.0), (1.0, 0.5), (1.0, 5.0), (1.0, 50.0), (3.0, 5.0),
             (10.0, 0.5), (10.0, 5.0)]
    rep = 3 if args.quick else 9
    print(f"thermal vs isothermal solve, n={n}, H=0.7, lambda*=1e-6 W/(m K), {R} realisations")
    print(f"{'vbar':>6} {'Fbar':>6} {'iso':>9} {'thermal':>9} {'ratio':>6} {'passes':>11} "
          f"{'flash/T0 mean':>13} {'max':>8} {'conv':>5} {'jumps':>5}")
    t_start = time.perf_counter()
    ratios = []
    for vb, fb in cases:
        slide(Z[:1], dx, mat, vbar=vb, Fbar=fb, isothermal=False, strict=False)  # warm-up
        t_i, iso, t_t, th = best_pair(
            lambda: slide(Z, dx, mat, vbar=vb, Fbar=fb),
            lambda: slide(Z, dx, mat, vbar=vb, Fbar=fb, isothermal=False, strict=False), rep)
        ratio = t_t / t_i
        ratios.append(ratio)
        flash = np.array([r.dT_flash for r in th]) / mat.T0
        jumps = sum(r.status == Status.THERMAL_FORCE_JUMP for r in th)
        p_i = np.mean([r.iterations for r in iso])
        p_t = np.mean([r.iterations for r in th])
        conv = sum(r.converged for r in th)
        print(f"{vb:6g} {fb:6g} {t_i/R*1e3:7.3f}ms {t_t/R*1e3:7.3f}ms {ratio:6.2f} "
              f"{p_i:5.1f}/{p_t:5.1f} {np.nanmean(flash):13.2e} {np.nanmax(flash):8.2e} "
              f"{conv:>2d}/{R} {jumps:>5d}")
    worst = max(ratios)
    print(f"worst ratio thermal/isothermal: {worst:.2f} (target <= {TARGET:g}) "
          f"{'PASS' if worst <= TARGET else 'MISS'}; median {np.median(ratios):.2f}")
    prov = provenance(parameters=dict(n=n, realisations=R, cases=cases, repeat=rep))
    print(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}; "
          f"benchmark wall time {time.perf_counter() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
