"""Benchmark: the continuum scheme's coupled solve with pointwise temperatures (issue 26)
against the earlier per-segment rule and against the paper scheme.

Run: ``python benchmarks/bench_pointwise.py [--quick] [--baseline REF] [--json]``.

End-to-end ``slide(isothermal=False)`` of the same 20 realisations (n = 5000, H = 0.7,
λ* = 1e-6 W/(m K), the paper's G, η0, dx; both power models) at the (v̄, F̄) of
``bench_peclet.py``:

* *pointwise*: this checkout, ``scheme="continuum"``;
* *paper*: this checkout, ``scheme="paper"`` (timed alternately with the pointwise solve);
* *per-segment*: the continuum scheme at the git commit ``--baseline`` (default
  ``b844792``, the last with the per-segment rule ``T_i - T0 = p_i/(2 λ* dx)``), checked out
  into a temporary worktree and run in a subprocess in the same run (its own numba cache,
  compiled before timing), so that its ratio is measured on the same machine state.

Prints per case the time per realisation, passes per solve, statuses, the ratios
pointwise/paper (target <= 1.5) and pointwise/per-segment, and the flash temperatures of both
rules (the per-segment rule's depends on dx: issue 26). Timings move by about ±25 % with the
machine's load; ratios are measured inside one run.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from mdrflash import Material, paper, slide
from mdrflash.io import dumps
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

from _timing import best_pair
from bench_peclet import CASES

TARGET_PAPER = 1.5
BASELINE = "b844792"

# the baseline's timing loop, run by the subprocess with the worktree on its path
_BASELINE_SCRIPT = r"""
import json, sys, time
import numpy as np
from mdrflash import Material, paper, slide
from mdrflash.surface import self_affine_profiles
cases, powers, R, repeat = json.loads(sys.argv[1])
Z = self_affine_profiles(5000, paper.DX, paper.RMS_HEIGHT, 0.7, R, seed=1)
mat = Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR)
out = []
for power in powers:
    for vb, fb in cases:
        kw = dict(vbar=vb, Fbar=fb, isothermal=False, scheme="continuum", power=power, strict=False)
        slide(Z[:1], paper.DX, mat, **kw)
        best = float("inf")
        for _ in range(repeat):
            t = time.perf_counter()
            rs = slide(Z, paper.DX, mat, **kw)
            best = min(best, time.perf_counter() - t)
        out.append(dict(power=power, vbar=vb, Fbar=fb, ms=best / R * 1e3,
                        passes=float(np.mean([r.iterations for r in rs])),
                        converged=int(sum(r.converged for r in rs)),
                        flash=float(np.nanmean([r.dT_flash for r in rs if r.converged]))))
print(json.dumps(out))
"""


def baseline_times(ref, cases, powers, R, repeat, say):
    """Times of the per-segment rule at commit ``ref`` (a temporary git worktree), or None
    where the checkout is not a git repository or the commit is unknown."""
    here = os.path.dirname(os.path.abspath(__file__))
    top = subprocess.run(["git", "-C", here, "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True)
    if top.returncode != 0:
        say("  (no git checkout: the per-segment baseline is skipped)")
        return None
    with tempfile.TemporaryDirectory() as tmp:
        wt = os.path.join(tmp, "baseline")
        add = subprocess.run(["git", "-C", top.stdout.strip(), "worktree", "add", "--detach", wt,
                              ref], capture_output=True, text=True)
        if add.returncode != 0:
            say(f"  (commit {ref} not available: {add.stderr.strip()})")
            return None
        try:
            env = dict(os.environ, PYTHONPATH=wt, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"))
            run = subprocess.run([sys.executable, "-c", _BASELINE_SCRIPT,
                                  json.dumps([cases, powers, R, repeat])], env=env, cwd=tmp,
                                 capture_output=True, text=True)
            if run.returncode != 0:
                say(f"  (the baseline failed: {run.stderr.strip().splitlines()[-1:]})")
                return None
            return {(r["power"], r["vbar"], r["Fbar"]): r for r in json.loads(run.stdout)}
        finally:
            subprocess.run(["git", "-C", top.stdout.strip(), "worktree", "remove", "--force", wt],
                           capture_output=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="4 realisations, 2 cases, 2 repeats")
    ap.add_argument("--baseline", default=BASELINE, help="git commit of the per-segment rule")
    ap.add_argument("--no-baseline", action="store_true", help="skip the per-segment baseline")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    say = (lambda *a, **k: print(*a, file=sys.stderr, **k)) if args.json else print
    R = 4 if args.quick else 20
    repeat = 2 if args.quick else 3
    cases = CASES[1::2] if args.quick else CASES
    powers = ("paper", "dissipated")
    Z = self_affine_profiles(5000, paper.DX, paper.RMS_HEIGHT, 0.7, R, seed=1)
    mat = Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR)
    say(f"coupled continuum solve, pointwise temperatures: n=5000, H=0.7, lambda*="
        f"{paper.LAMBDA_STAR:g} W/(m K), {R} realisations, best of {repeat}")
    base = None if args.no_baseline else baseline_times(args.baseline, cases, powers, R, repeat,
                                                         say)
    rows = []
    for power in powers:
        for vb, fb in cases:
            kw = dict(vbar=vb, Fbar=fb, isothermal=False, power=power, strict=False)
            slide(Z[:1], paper.DX, mat, scheme="continuum", **kw)
            slide(Z[:1], paper.DX, mat, scheme="paper", **kw)
            tc, rc, tp, rp = best_pair(lambda kw=kw: slide(Z, paper.DX, mat, scheme="continuum", **kw),
                                       lambda kw=kw: slide(Z, paper.DX, mat, scheme="paper", **kw),
                                       repeat)
            b = base.get((power, vb, fb)) if base else None
            rows.append(dict(
                power=power, vbar=vb, Fbar=fb, pointwise_ms=tc / R * 1e3, paper_ms=tp / R * 1e3,
                ratio_paper=tc / tp, passes=float(np.mean([r.iterations for r in rc])),
                converged=int(sum(r.converged for r in rc)),
                statuses={lab: int(sum(r.status.label == lab for r in rc))
                          for lab in sorted({r.status.label for r in rc})},
                flash=float(np.nanmean([r.dT_flash for r in rc if r.converged])),
                per_segment_ms=b["ms"] if b else None,
                ratio_per_segment=(tc / R * 1e3) / b["ms"] if b else None,
                per_segment_flash=b["flash"] if b else None,
                per_segment_converged=b["converged"] if b else None))
    say(f"{'power':>10} {'vbar':>5} {'Fbar':>5} {'pointwise':>10} {'paper':>9} {'ratio':>6} "
        f"{'per-seg':>9} {'ratio':>6} {'passes':>6} {'conv':>5} {'flash pw/seg [K]':>18}")
    for r in rows:
        seg = f"{r['per_segment_ms']:7.3f}ms {r['ratio_per_segment']:6.2f}" if r["per_segment_ms"] \
            else f"{'-':>9} {'-':>6}"
        fl = (f"{r['flash']:8.3f}/{r['per_segment_flash']:<8.3f}" if r["per_segment_flash"]
              else f"{r['flash']:8.3f}")
        say(f"{r['power']:>10} {r['vbar']:5g} {r['Fbar']:5g} {r['pointwise_ms']:8.3f}ms "
            f"{r['paper_ms']:7.3f}ms {r['ratio_paper']:6.2f} {seg} {r['passes']:6.1f} "
            f"{r['converged']:>5d} {fl:>18}")
    worst = max(r["ratio_paper"] for r in rows)
    ok = worst <= TARGET_PAPER
    say(f"worst pointwise/paper: {worst:.2f} (target <= {TARGET_PAPER:g}) {'PASS' if ok else 'MISS'}")
    prov = provenance(parameters=dict(realisations=R, cases=cases, repeat=repeat,
                                      baseline=None if args.no_baseline else args.baseline),
                      timings={"wall_s": time.perf_counter() - t0})
    if args.json:
        print(dumps({"rows": rows, "worst_ratio_paper": worst, "target": TARGET_PAPER,
                     "provenance": prov}))
    else:
        say(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}; "
            f"benchmark wall time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
