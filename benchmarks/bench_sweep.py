"""Benchmark of the sweep engine on the paper-scale set (issue 5).

The full set (:func:`mdrflash.paper.paper_sweeps`): thermal (λ* = 1e-6 W/(m K)), n = 5000,
200 realisations per point; H = 0.7 map of 16 v̄ × 16 F̄, and 16 v̄ at F̄ = 0.5 and 16 F̄
at v̄ = 0.1 for 9 H in [-1, 3]: 544 points, 108 800 solves. Target: <= 5 min on 2 cores,
>= 1.8x from 1 to 2 workers.

Three measurements, all through the real engine (:func:`mdrflash.sweep.run_sweeps`):

1. *Cost map*: every one of the 544 points with a few realisations (default 10), serially in
   this process. The cost of a solve varies by two orders of magnitude over the set (rough
   H < 0 at high v̄ is slowest), so the projection uses every point:
   ``serial full-set time = Σ_points (time per solve × 200)``.
2. *Scaling*: a stratified subset (every k-th of the 544 points, default 48) with the full
   set's task size (200 realisations), through a started (warm) process pool of 1 and then 2
   workers; each wall time is the fastest of ``--repeat`` interleaved runs (default 2), which
   discounts other load on the machine. Speed-up = wall(1) / wall(2). Starting a pool
   (forkserver, importing mdrflash and loading the numba kernels from their cache in every
   worker) is timed separately: it is paid once per sweep.
3. Projected full-set wall time on 2 workers = serial full-set time / speed-up + start-up.

Times are wall-clock; CPU times are printed too (they are less sensitive to other load on
the machine, which the load average before and after shows).

``--scheme continuum`` runs the same set with the continuum-consistent scheme (:doc:`/model/continuum`;
issue 10: wall time on 2 workers, and the count of solves that are not self-consistent at
their target force, target 0). With ``--scheme both`` the paper and continuum sets are
measured one after the other and their ratio printed.

Usage::

    python benchmarks/bench_sweep.py            # ~1.5 min
    python benchmarks/bench_sweep.py --scheme both --full   # both schemes, full sets
    python benchmarks/bench_sweep.py --quick    # ~15 s smoke run (2 realisations, 8 x 50)
    python benchmarks/bench_sweep.py --full     # also run the whole set with 2 workers (~1.5 min)
    python benchmarks/bench_sweep.py --json     # one JSON object on stdout
"""

import argparse
import dataclasses
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor


TARGET_S = 300.0
TARGET_SPEEDUP = 1.8


def subset(configs, n_points, realisations):
    """Single-point sweeps at every k-th point of ``configs`` (k = total // n_points)."""
    pts = [(c, p) for c in configs for _, p in c.points()]
    stride = max(1, len(pts) // n_points)
    chosen = pts[stride // 2::stride][:n_points]
    out = []
    for i, (c, p) in enumerate(chosen):
        out.append(dataclasses.replace(c, name=f"{c.name}_{i}", hurst=(p["hurst"],),
                                       vbar=(p["vbar"],), Fbar=(p["Fbar"],),
                                       realisations=realisations))
    return out, len(pts)


def _warm(seconds, scheme="paper"):
    """Pool warm-up task: load the solver (numba cache) and hold the worker a moment so that
    every worker of the pool gets one."""
    from mdrflash.paper import paper_sweeps
    from mdrflash.sweep import solve_chunk
    cfg = paper_sweeps(realisations=1, n=64, scheme=scheme)[0]
    _, params = next(cfg.points())
    solve_chunk(params, 0, 1)
    time.sleep(seconds)
    return os.getpid()


def run(quick=False, full=False, n_points=None, map_realisations=None, workers=(1, 2),
        repeat=2, scheme="paper"):
    """Run the benchmark of ``scheme``'s full set and return its numbers as a dict (see the
    module docstring)."""
    from mdrflash import paper as P
    from mdrflash.provenance import provenance
    from mdrflash.sweep import run_sweeps, status_counts
    paper = P.paper_sweeps(scheme=scheme)
    n_total = sum(c.n_points for c in paper)
    R = P.REALISATIONS
    res = {"scheme": scheme, "n": P.N, "points_full_set": n_total, "solves_full_set": n_total * R,
           "cpu_count": os.cpu_count(), "load_avg_before": os.getloadavg()}
    # warm the numba cache in this process (a first run after a kernel edit compiles)
    run_sweeps([dataclasses.replace(paper[0], realisations=2, hurst=(0.7,), vbar=(1.0,),
                                    Fbar=(5.0,), name="warm")], progress=False)

    # 1. cost map: every point, a few realisations, serial
    r_map = map_realisations or (2 if quick else 10)
    t = time.perf_counter()
    cmap = run_sweeps([dataclasses.replace(c, realisations=r_map) for c in paper],
                      progress=False)
    res["cost_map"] = {"realisations": r_map, "wall_s": time.perf_counter() - t,
                       "by_sweep": {}}
    serial_full = serial_full_cpu = 0.0
    for name, ds in cmap.items():
        tm = json.loads(ds.attrs["provenance"])["timings"]
        n_solves = int(ds.attrs["n_solves"])
        res["cost_map"]["by_sweep"][name] = {
            "ms_per_solve": 1e3 * tm["compute_s"] / n_solves,
            "cpu_ms_per_solve": 1e3 * tm["compute_cpu_s"] / n_solves,
            "nonconverged_fraction": int(ds.attrs["n_nonconverged"]) / n_solves}
        serial_full += tm["compute_s"] * R / r_map
        serial_full_cpu += tm["compute_cpu_s"] * R / r_map
    res["serial_full_s"] = serial_full
    res["serial_full_cpu_s"] = serial_full_cpu

    # 2. scaling on a stratified subset with the full task size
    realisations = 50 if quick else R
    n_points = n_points or (8 if quick else 48)
    configs, _ = subset(paper, n_points, realisations)
    solves = sum(c.n_solves for c in configs)
    res.update(points_measured=len(configs), realisations=realisations,
               solves_measured=solves, workers={})
    ctx = multiprocessing.get_context("forkserver")
    for rep in range(repeat):
        for w in workers:        # interleaved repeats; the fastest of each is kept
            t = time.perf_counter()
            ex = ProcessPoolExecutor(w, mp_context=ctx)
            list(ex.map(_warm, [0.3] * w, [scheme] * w))   # every worker started, kernels loaded
            startup = time.perf_counter() - t
            try:
                t = time.perf_counter()
                out = run_sweeps(configs, executor=ex, progress=False)
                wall = time.perf_counter() - t
            finally:
                ex.shutdown()
            d = res["workers"].setdefault(w, {"repeats": [], "startup_s": []})
            d["repeats"].append(wall)
            d["startup_s"].append(startup)
            if "wall_s" in d and d["wall_s"] <= wall:
                continue
            cpu = sum(json.loads(ds.attrs["provenance"])["timings"]["compute_cpu_s"]
                      for ds in out.values())
            d.update(wall_s=wall, solves_per_s=solves / wall, task_cpu_s=cpu,
                     nonconverged=sum(int(ds.attrs["n_nonconverged"]) for ds in out.values()))
    w1, w2 = res["workers"][workers[0]], res["workers"][workers[-1]]
    res["speedup"] = w1["wall_s"] / w2["wall_s"]
    res["startup_s"] = min(w2["startup_s"])
    res["projected_full_s"] = serial_full / res["speedup"] + res["startup_s"]
    res["projected_full_cpu_bound_s"] = serial_full_cpu / workers[-1]
    if full:
        t = time.perf_counter()
        out = run_sweeps(paper, workers=workers[-1], progress=True)
        res["full_set_measured_s"] = time.perf_counter() - t
        res["full_set_nonconverged"] = sum(int(ds.attrs["n_nonconverged"])
                                           for ds in out.values())
        counts = {}
        for ds in out.values():
            for label, n in status_counts(ds).items():
                counts[label] = counts.get(label, 0) + n
        res["full_set_status_counts"] = counts
    res["load_avg_after"] = os.getloadavg()
    res["provenance"] = provenance({"quick": quick, "full": full, "n_points": n_points,
                                    "repeat": repeat, "scheme": scheme,
                                    "map_realisations": r_map})
    return res


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="8 points x 50 realisations")
    p.add_argument("--full", action="store_true", help="also run the full set (2 workers)")
    p.add_argument("--points", type=int, default=None, help="points in the scaling subset")
    p.add_argument("--map-realisations", type=int, default=None,
                   help="realisations per point of the cost map (default 10)")
    p.add_argument("--repeat", type=int, default=2,
                   help="timed runs per worker count, interleaved; the fastest counts")
    p.add_argument("--scheme", choices=("paper", "continuum", "both"), default="paper",
                   help="discretisation of the set (both: paper, then continuum, and the ratio)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    a = p.parse_args(argv)
    schemes = ("paper", "continuum") if a.scheme == "both" else (a.scheme,)
    out = {}
    for scheme in schemes:
        out[scheme] = run(quick=a.quick, full=a.full, n_points=a.points,
                          map_realisations=a.map_realisations, repeat=a.repeat, scheme=scheme)
        if not a.json:
            report(out[scheme])
    if len(out) == 2:
        ratio = {k: out["continuum"][k] / out["paper"][k]
                 for k in ("serial_full_s", "serial_full_cpu_s", "projected_full_s")}
        if "full_set_measured_s" in out["paper"]:
            ratio["full_set_measured_s"] = (out["continuum"]["full_set_measured_s"]
                                            / out["paper"]["full_set_measured_s"])
        out["ratio_continuum_over_paper"] = ratio
        if not a.json:
            print("continuum / paper: " + ", ".join(f"{k} {v:.2f}" for k, v in ratio.items()))
    if a.json:
        print(json.dumps(out if len(schemes) > 1 else out[schemes[0]]))
    return 0


def report(res):
    """Print one run's numbers."""
    print(f"[{res['scheme']} scheme] paper set: {res['points_full_set']} points x "
          f"{res['solves_full_set'] // res['points_full_set']} realisations = "
          f"{res['solves_full_set']} thermal solves at n = {res['n']} "
          f"(load average before {res['load_avg_before'][0]:.2f})")
    cm = res["cost_map"]
    print(f"1. cost map: all {res['points_full_set']} points x {cm['realisations']} "
          f"realisations, serial: {cm['wall_s']:.1f} s")
    for k, v in cm["by_sweep"].items():
        print(f"   {k:>9s}: {v['ms_per_solve']:6.2f} ms per solve ({v['cpu_ms_per_solve']:.2f} "
              f"ms CPU), {100 * v['nonconverged_fraction']:.1f} % not converged")
    print(f"   serial full set: {res['serial_full_s']:.0f} s "
          f"({res['serial_full_cpu_s']:.0f} s CPU)")
    print(f"2. scaling: {res['points_measured']} points x {res['realisations']} realisations "
          f"= {res['solves_measured']} solves, warm process pool")
    for w, d in res["workers"].items():
        reps = ", ".join(f"{t:.2f}" for t in d["repeats"])
        print(f"   {w} worker(s): {d['wall_s']:7.2f} s  {d['solves_per_s']:7.1f} solves/s  "
              f"(runs: {reps} s; pool start-up {min(d['startup_s']):.2f} s)")
    ok_s = res["speedup"] >= TARGET_SPEEDUP
    print(f"   speed-up 1 -> 2 workers: {res['speedup']:.2f}x (target >= {TARGET_SPEEDUP}x: "
          f"{'met' if ok_s else 'NOT met'})")
    proj = res["projected_full_s"]
    print(f"3. projected full set on {max(res['workers'])} workers: {proj:.0f} s = "
          f"{proj / 60:.1f} min (target <= {TARGET_S / 60:.0f} min: "
          f"{'met' if proj <= TARGET_S else 'NOT met'}); CPU-bound "
          f"{res['projected_full_cpu_bound_s']:.0f} s")
    if "full_set_measured_s" in res:
        t = res["full_set_measured_s"]
        print(f"full set measured: {t:.0f} s = {t / 60:.1f} min "
              f"({res['full_set_nonconverged']} of {res['solves_full_set']} not converged; "
              f"solves per status {res['full_set_status_counts']})")
    print(f"(load average after {res['load_avg_after'][0]:.2f})")


if __name__ == "__main__":
    sys.exit(main())
