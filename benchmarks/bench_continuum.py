"""Benchmark of the continuum-consistent scheme against the paper's scheme (issue 10).

Run: ``python benchmarks/bench_continuum.py [--quick] [--no-full-set] [--json]``.

1. *Cost ratio*: end-to-end ``slide`` of the same 20 realisations (n = 5000, H = 0.7,
   λ* = 1e-6 W/(m K)) with ``scheme="continuum"`` and ``scheme="paper"``, isothermal and
   coupled, at a spread of (v̄, F̄); best of ``--repeat`` runs, measured alternately so that
   a change of machine load affects both. Target: continuum/paper <= 1.5.
2. *Batch overhead*: ``slide`` on a batch of 200 isothermal rows end to end against the
   compiled solve itself (the batch kernel called with the same arrays): the per-row work
   outside the solve kernel (profile checks, slopes, the one-call state summary, building
   the results) must stay below the kernel's own per-row time, for both schemes.
3. *Paper's full set with the continuum scheme* (:func:`mdrflash.paper.paper_sweeps`,
   108 800 coupled solves) through the sweep engine on 2 workers: wall time (target <= 60 s)
   and the number of solves that are not self-consistent at their target force (target 0;
   the paper scheme has about 5 000). ``--no-full-set`` skips it; ``--full-set-baseline``
   runs the same set with the paper scheme too and prints the ratio (the same run's
   baseline: machine load moves the wall time by ±25 %).

Timings move by about ±25 % with the machine's load; the ratios are measured inside one run.
"""

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from mdrflash import Material, Status, kernels, kernels_continuum, paper, slide  # noqa: F401
from mdrflash.io import dumps
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

from _timing import best_pair

TARGET_RATIO = 1.5
TARGET_FULL_SET_S = 60.0
CASES = [(0.01, 0.5), (0.1, 0.5), (0.1, 50.0), (1.0, 5.0), (1.0, 50.0), (3.0, 5.0),
         (10.0, 0.5), (10.0, 5.0), (10.0, 50.0)]


def cost_ratios(Z, dx, mat, repeat, cases):
    rows = []
    for vb, fb in cases:
        for iso in (True, False):
            kw = dict(vbar=vb, Fbar=fb, isothermal=iso, strict=False)
            slide(Z[:1], dx, mat, scheme="continuum", **kw)  # compile / warm up
            tp, rp, tc, rc = best_pair(lambda: slide(Z, dx, mat, scheme="paper", **kw),
                                       lambda: slide(Z, dx, mat, scheme="continuum", **kw),
                                       repeat)
            rows.append(dict(
                vbar=vb, Fbar=fb, coupled=not iso, paper_ms=tp / len(Z) * 1e3,
                continuum_ms=tc / len(Z) * 1e3, ratio=tc / tp,
                iterations_paper=float(np.mean([r.iterations for r in rp])),
                iterations_continuum=float(np.mean([r.iterations for r in rc])),
                not_converged_paper=int(sum(not r.converged for r in rp)),
                not_converged_continuum=int(sum(not r.converged for r in rc)),
                flash_over_T0_max=float(np.nanmax([r.dT_flash for r in rc])) / mat.T0))
    return rows


def batch_overhead(dx, mat, repeat, vbar=1.0, Fbar=5.0, rows=200):
    """Per-row end-to-end time of ``slide`` and of the batch solve kernel alone."""
    Z = self_affine_profiles(5000, dx, 1e-6, 0.7, rows, seed=3)
    n = Z.shape[1]
    k = mat.stiffness(dx)
    h = np.sqrt(np.mean(Z ** 2, axis=1))
    FN = Fbar * k * h
    slopes = np.ascontiguousarray(Z - np.roll(Z, -1, axis=1)) / dx
    ms = np.argmax(Z, axis=1).astype(np.int64)
    W, Fo, Lo, Po = (np.empty((rows, n)) for _ in range(4))
    C = np.empty((rows, n), dtype=np.bool_)
    So = np.empty((rows, n, 2))
    out = np.empty((rows, 6))
    e = math.exp(-1.0 / vbar)

    def kern_paper():
        kernels.solve_force_batch(Z, slopes, ms, e, vbar, k, 1.0, FN, 1e-10, 200, W, Fo, C,
                                  out)

    def kern_cont():
        kernels_continuum.solve_force_batch(Z, slopes, ms, vbar, k, True, FN, 1e-10, 200, W,
                                            Fo, C, Lo, Po, So, out)

    res = {}
    for scheme, kern in (("paper", kern_paper), ("continuum", kern_cont)):
        slide(Z[:2], dx, mat, vbar=vbar, Fbar=Fbar, scheme=scheme)
        kern()
        t_end, _, t_kern, _ = best_pair(
            lambda s=scheme: slide(Z, dx, mat, vbar=vbar, Fbar=Fbar, scheme=s), kern, repeat)
        res[scheme] = dict(end_to_end_ms=t_end / rows * 1e3, kernel_ms=t_kern / rows * 1e3,
                           outside_ms=(t_end - t_kern) / rows * 1e3,
                           outside_over_kernel=(t_end - t_kern) / t_kern)
    return res


def full_set(workers, scheme="continuum"):
    """The paper's full set with ``scheme`` through the sweep engine."""
    from mdrflash.sweep import run_sweeps
    configs = [dataclasses.replace(c, scheme=scheme) for c in paper.paper_sweeps()]
    n_solves = sum(c.n_solves for c in configs)
    t = time.perf_counter()
    out = run_sweeps(configs, workers=workers, progress=False)
    wall = time.perf_counter() - t
    status = np.concatenate([ds["status"].values.ravel() for ds in out.values()])
    counts = {Status(int(s)).label: int((status == s).sum()) for s in np.unique(status)}
    not_ok = int(sum(v for k_, v in counts.items() if k_ != "converged"))
    return dict(solves=n_solves, wall_s=wall, workers=workers, status_counts=counts,
                not_self_consistent=not_ok)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="4 realisations, 3 cases, 2 repeats")
    ap.add_argument("--no-full-set", action="store_true", help="skip the 108 800-solve sweep")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full-set-baseline", action="store_true",
                    help="also run the full set with the paper scheme and print the ratio")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    dx = paper.DX
    mat = Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR)
    R = 4 if args.quick else 20
    repeat = args.repeat or (2 if args.quick else 5)
    cases = CASES[1::3] if args.quick else CASES
    Z = self_affine_profiles(5000, dx, 1e-6, 0.7, R, seed=1)
    say = (lambda *a, **k: print(*a, file=sys.stderr, **k)) if args.json else print
    say(f"continuum vs paper scheme, n=5000, H=0.7, lambda*={paper.LAMBDA_STAR:g} W/(m K), "
        f"{R} realisations, best of {repeat}")
    ratios = cost_ratios(Z, dx, mat, repeat, cases)
    say(f"{'vbar':>5} {'Fbar':>5} {'solve':>8} {'paper':>9} {'cont.':>9} {'ratio':>6} "
        f"{'iter p/c':>11} {'not conv p/c':>12} {'flash/T0':>9}")
    for r in ratios:
        say(f"{r['vbar']:5g} {r['Fbar']:5g} {'coupled' if r['coupled'] else 'iso':>8} "
            f"{r['paper_ms']:7.3f}ms {r['continuum_ms']:7.3f}ms {r['ratio']:6.2f} "
            f"{r['iterations_paper']:5.1f}/{r['iterations_continuum']:<5.1f} "
            f"{r['not_converged_paper']:>5d}/{r['not_converged_continuum']:<5d}  "
            f"{r['flash_over_T0_max']:9.2e}")
    worst_iso = max(r["ratio"] for r in ratios if not r["coupled"])
    worst_cpl = max(r["ratio"] for r in ratios if r["coupled"])
    ok_ratio = max(worst_iso, worst_cpl) <= TARGET_RATIO
    say(f"worst continuum/paper: isothermal {worst_iso:.2f}, coupled {worst_cpl:.2f} "
        f"(target <= {TARGET_RATIO:g}) {'PASS' if ok_ratio else 'MISS'}")
    batch = batch_overhead(dx, mat, repeat)
    for scheme, b in batch.items():
        verdict = "PASS" if b["outside_over_kernel"] < 1.0 else "MISS"
        say(f"batch of 200 rows, {scheme:9s}: {b['end_to_end_ms']:.3f} ms/row end to end, "
            f"{b['kernel_ms']:.3f} ms in the solve kernel, {b['outside_ms']:.3f} ms outside "
            f"(outside/kernel {b['outside_over_kernel']:.2f}, target < 1) {verdict}")
    fs = None
    if not args.no_full_set and not args.quick:
        say(f"paper's full set with scheme='continuum' on {args.workers} workers ...")
        fs = full_set(args.workers)
        say(f"  {fs['solves']} solves in {fs['wall_s']:.1f} s (target <= {TARGET_FULL_SET_S:g} s) "
            f"{'PASS' if fs['wall_s'] <= TARGET_FULL_SET_S else 'MISS'}; not self-consistent "
            f"at their target force: {fs['not_self_consistent']} (target 0) "
            f"{'PASS' if fs['not_self_consistent'] == 0 else 'MISS'}; status {fs['status_counts']}")
        if args.full_set_baseline:
            base = full_set(args.workers, scheme="paper")
            fs["paper_scheme"] = base
            say(f"  the same set with the paper scheme: {base['wall_s']:.1f} s; continuum/paper "
                f"{fs['wall_s'] / base['wall_s']:.2f}; not self-consistent "
                f"{base['not_self_consistent']}")
    prov = provenance(parameters=dict(realisations=R, cases=cases, repeat=repeat,
                                      workers=args.workers, quick=args.quick),
                      timings={"wall_s": time.perf_counter() - t0})
    say(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}; "
        f"benchmark wall time {time.perf_counter() - t0:.1f} s")
    if args.json:
        print(dumps(dict(cost_ratios=ratios, batch=batch, full_set=fs, provenance=prov)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
