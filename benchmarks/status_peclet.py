"""Status sweep of the Péclet-aware coupled solve: which rows converge, over several
realisation sets (issue 13).

Run: ``python benchmarks/status_peclet.py [--seeds 1 7 13] [--save OUT.json] [--compare BASE.json]``.

The cases of ``bench_peclet.py`` (both diffusivities, both schemes, the five (v̄, F̄)), each on
20 realisations (n = 5000, H = 0.7) of every seed: per case the count of each status label, the
ring passes and the fixed-point rounds. A change to the fixed point (its mixing, its stall
rules, a local step) is judged on this sweep before its cost: with ``--compare`` (a file
written by ``--save`` from another commit) it prints the cases whose statuses or passes moved
(more than 5 %), the rows whose status changed, the relative difference of the flash
temperatures of the rows converged in both, and whether every case converges at least as many
rows as in the baseline (exit status 1 if not). A few seconds with the kernels compiled.
"""

import argparse
import json
import sys
import time
from collections import Counter


from mdrflash import Material, paper, slide
from mdrflash.io import dumps
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

from bench_peclet import CASES, KAPPAS

SEEDS = (1, 7, 13)
SCHEMES = ("paper", "continuum")


def sweep(seeds, realisations=20, n=5000):
    """``{case key: {labels, passes, rounds, flash}}`` (one entry per row), the case key
    ``"seed kappa scheme vbar Fbar"``."""
    dx = paper.DX
    mat = Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR)
    out = {}
    for seed in seeds:
        Z = self_affine_profiles(n, dx, paper.RMS_HEIGHT, 0.7, realisations, seed=seed)
        for kappa in KAPPAS:
            mp = mat.with_(diffusivity=kappa)
            for scheme in SCHEMES:
                for vb, fb in CASES:
                    rows = slide(Z, dx, mp, conductance="peclet", vbar=vb, Fbar=fb,
                                 isothermal=False, scheme=scheme, strict=False)
                    out[f"{seed} {kappa:g} {scheme} {vb:g} {fb:g}"] = dict(
                        labels=[r.status.label for r in rows],
                        passes=[int(r.iterations) for r in rows],
                        rounds=[int(r.peclet_rounds) for r in rows],
                        flash=[float(r.dT_flash) if r.converged else None for r in rows])
    return out


def compare(base, new, say=print):
    """Print what moved from ``base`` to ``new`` (sweep dicts); returns True when every case
    common to both converges at least as many rows in ``new``."""
    ok = True
    diffs = []
    for key in (k for k in base if k in new):
        a, b = base[key], new[key]
        ca, cb = Counter(a["labels"]), Counter(b["labels"])
        pa, pb = sum(a["passes"]), sum(b["passes"])
        fewer = cb["converged"] < ca["converged"]
        ok = ok and not fewer
        if ca != cb or abs(pb - pa) > 0.05 * pa:
            say(f"  {key:30s} {dict(ca)} -> {dict(cb)}, passes {pa} -> {pb}"
                + ("  FEWER CONVERGED" if fewer else ""))
            for i, (la, lb) in enumerate(zip(a["labels"], b["labels"])):
                if la != lb:
                    say(f"      row {i}: {la} -> {lb}")
        diffs += [abs(x / y - 1.0) for x, y in zip(b["flash"], a["flash"])
                  if x is not None and y is not None and y != 0.0]
    for scheme in SCHEMES:
        keys = [k for k in base if k in new and f" {scheme} " in k]
        say(f"  {scheme}: passes {sum(sum(base[k]['passes']) for k in keys)} -> "
            f"{sum(sum(new[k]['passes']) for k in keys)}")
    if diffs:
        say(f"  flash temperatures of the rows converged in both: max relative difference "
            f"{max(diffs):.2e}")
    say(f"  every case converges at least as many rows: {'yes' if ok else 'NO'}")
    return ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    ap.add_argument("--save", help="write the sweep (with provenance) to this JSON file")
    ap.add_argument("--compare", help="a file written by --save, the baseline")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    result = sweep(args.seeds)
    wall = time.perf_counter() - t0
    total = Counter(lab for v in result.values() for lab in v["labels"])
    print(f"Péclet-aware coupled rows, seeds {args.seeds}, {len(CASES) * len(KAPPAS) * 2} cases "
          f"x 20 realisations: {dict(total)}, passes {sum(sum(v['passes']) for v in result.values())}"
          f" ({wall:.1f} s)")
    for key, v in result.items():
        print(f"  {key:30s} {dict(Counter(v['labels']))} passes {sum(v['passes'])}")
    prov = provenance(parameters=dict(seeds=args.seeds, cases=CASES, kappas=KAPPAS,
                                      realisations=20, n=5000), timings={"wall_s": wall})
    print(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}")
    ok = True
    if args.compare:
        with open(args.compare, encoding="utf-8") as fh:
            base = json.load(fh)
        print(f"against {args.compare} (commit {base['provenance']['git_commit']}):")
        ok = compare(base["sweep"], result)
    if args.save:
        with open(args.save, "w", encoding="utf-8") as fh:
            fh.write(dumps(dict(sweep=result, provenance=prov)))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
