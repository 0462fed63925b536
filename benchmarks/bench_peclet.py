"""Benchmark of the Péclet-aware coupled solve against the Winkler one (issue 13).

Run: ``python benchmarks/bench_peclet.py [--quick] [--kappa K] [--isothermal] [--json]``.

End-to-end ``slide`` of the same 20 realisations (n = 5000, H = 0.7, λ* = 1e-6 W/(m K), the
paper's G, η0, dx) with ``conductance="peclet"`` (``Material.diffusivity = κ``: 1e-7 m²/s, rubber-like, for
which a contact's ``Pe = v0 a/(2κ)`` is about v̄/100, and 1e-9 m²/s, for which it is of order
v̄ and the factors are far from 1) and with ``conductance="winkler"``, coupled (``isothermal=False``), at a few (v̄, F̄), both
schemes; best of ``--repeat`` runs, measured alternately so that a change of machine load
affects both. Prints the time per realisation, the ratio Péclet/Winkler, the mean number of
exact ring passes (``iterations``) of each, the largest factor ``g``, the realisations that
did not converge, the rounds of the Péclet fixed point per coupled row (mean/max,
``SlideResult.peclet_rounds``: one thermal pass each while they are joint, a force-controlled
re-solve after), the ring passes per round beyond the Winkler solve's and the ratio of the
passes of the rows that converged with both conductances (the cost without the rows that
end at the iteration limit or in a thermal force jump). Target: Péclet/Winkler at most about
3.5 for every coupled case (issue 26 retired the earlier 2; the continuum scheme's rows take
the plain fixed point over its pointwise force solves, a compiled solve per round). ``--isothermal`` adds
the fixed-viscosity solves (informative: the Winkler ones take the one-call batch path).

Timings move by about ±25 % with the machine's load; the ratios are measured inside one run.
"""

import argparse
import sys
import time

import numpy as np

from mdrflash import Material, paper, slide
from mdrflash.io import dumps
from mdrflash.provenance import provenance
from mdrflash.surface import self_affine_profiles

from _timing import best_pair

TARGET_RATIO = 3.5
#: diffusivities [m²/s]: rubber-like (Pe ~ v̄/100 on these contacts) and one for which Pe ~ v̄
KAPPAS = (1e-7, 1e-9)
CASES = [(0.1, 0.5), (1.0, 5.0), (3.0, 5.0), (10.0, 5.0), (10.0, 50.0)]


def _median_flash_ratio(peclet, winkler):
    """Median over realisations of the flash temperature rise, Péclet over Winkler (both converged)."""
    r = [a.dT_flash / b.dT_flash for a, b in zip(peclet, winkler) if a.converged and b.converged and b.dT_flash]
    return float(np.median(r)) if r else float("nan")


def fixed_point_rounds(results):
    """Per coupled row the rounds of the Péclet fixed point after its start
    (``SlideResult.peclet_rounds``: one thermal pass each while they are joint, a
    force-controlled re-solve after) and the exact ring passes per round beyond those of the
    Winkler solve of the same row. Returns ``(mean rounds, max rounds)``."""
    rounds = [r.peclet_rounds for r in results]
    if not rounds:
        return float("nan"), 0
    return float(np.mean(rounds)), int(np.max(rounds))


def cost_ratios(Z, dx, mat, kappas, repeat, cases, schemes, coupled_options):
    rows = []
    for kappa, scheme in ((k, s) for k in kappas for s in schemes):
        mat_p = mat.with_(diffusivity=kappa)
        for vb, fb in cases:
            for iso in coupled_options:
                kw = dict(vbar=vb, Fbar=fb, isothermal=iso, scheme=scheme, strict=False)
                slide(Z[:1], dx, mat_p, conductance="peclet", **kw)  # compile / warm up
                slide(Z[:1], dx, mat, **kw)
                tw, rw, tp, rp = best_pair(lambda kw=kw: slide(Z, dx, mat, **kw),
                                           lambda kw=kw, mp=mat_p: slide(Z, dx, mp, conductance="peclet", **kw),
                                           repeat)
                plain = {}
                rounds = fixed_point_rounds(rp)
                extra = float(np.mean([p.iterations - w.iterations for p, w in zip(rp, rw)]))
                both = [(p, w) for p, w in zip(rp, rw) if p.converged and w.converged]
                passes_conv = (sum(p.iterations for p, _ in both) / sum(w.iterations for _, w in both)
                               if both else float("nan"))
                rows.append(dict(
                    kappa=kappa, scheme=scheme, vbar=vb, Fbar=fb, coupled=not iso, winkler_ms=tw / len(Z) * 1e3,
                    peclet_ms=tp / len(Z) * 1e3, ratio=tp / tw,
                    iterations_winkler=float(np.mean([r.iterations for r in rw])),
                    iterations_peclet=float(np.mean([r.iterations for r in rp])),
                    not_converged_winkler=int(sum(not r.converged for r in rw)),
                    not_converged_peclet=int(sum(not r.converged for r in rp)),
                    peclet_status={lab: int(sum(r.status.label == lab for r in rp))
                                   for lab in sorted({r.status.label for r in rp})},
                    rounds_mean=rounds[0], rounds_max=rounds[1],
                    passes_per_round=extra / rounds[0] if rounds[0] > 0 else float("nan"),
                    passes_ratio_converged=passes_conv,
                    factor_max=float(np.max([np.max(r.peclet_factor) for r in rp if r.peclet_factor is not None])),
                    flash_ratio=_median_flash_ratio(rp, rw), **plain))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="4 realisations, 2 cases, 2 repeats")
    ap.add_argument("--kappa", type=float, nargs="+", default=list(KAPPAS),
                    help=f"diffusivities [m^2/s] (default {' '.join(f'{k:g}' for k in KAPPAS)})")
    ap.add_argument("--isothermal", action="store_true", help="also the fixed-viscosity solves")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    dx = paper.DX
    mat = Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_star=paper.LAMBDA_STAR)
    R = 4 if args.quick else 20
    repeat = args.repeat or (2 if args.quick else 3)
    cases = CASES[1::2] if args.quick else CASES
    Z = self_affine_profiles(5000, dx, paper.RMS_HEIGHT, 0.7, R, seed=1)
    say = (lambda *a, **k: print(*a, file=sys.stderr, **k)) if args.json else print
    say(f"Péclet-aware vs Winkler conductance, n=5000, H=0.7, lambda*={paper.LAMBDA_STAR:g} W/(m K), "
        f"kappa={', '.join(f'{k:g}' for k in args.kappa)} m^2/s, {R} realisations, best of {repeat} (alternating)")
    ratios = cost_ratios(Z, dx, mat, args.kappa, repeat, cases, ("paper", "continuum"),
                         (False, True) if args.isothermal else (False,))
    say(f"{'kappa':>6} {'scheme':>9} {'vbar':>5} {'Fbar':>5} {'solve':>8} {'winkler':>10} {'peclet':>10} {'ratio':>6} "
        f"{'passes w/p':>11} {'not conv w/p':>12} {'g max':>6} {'flash p/w':>9} {'rounds':>10} {'pass/round':>10} {'passes p/w conv':>15}")
    for r in ratios:
        say(f"{r['kappa']:6.0e} {r['scheme']:>9} {r['vbar']:5g} {r['Fbar']:5g} {'coupled' if r['coupled'] else 'iso':>8} "
            f"{r['winkler_ms']:8.3f}ms {r['peclet_ms']:8.3f}ms {r['ratio']:6.2f} "
            f"{r['iterations_winkler']:5.1f}/{r['iterations_peclet']:<5.1f} "
            f"{r['not_converged_winkler']:>5d}/{r['not_converged_peclet']:<5d}  {r['factor_max']:6.2f} "
            f"{r['flash_ratio']:9.3f} {r['rounds_mean']:5.1f}/{r['rounds_max']:<4d} {r['passes_per_round']:10.2f} "
            f"{r['passes_ratio_converged']:15.2f}")
    for r in ratios:
        if r["not_converged_peclet"]:
            say(f"  kappa={r['kappa']:g} {r['scheme']} vbar={r['vbar']:g} Fbar={r['Fbar']:g}: Péclet statuses "
                f"{r['peclet_status']}")
    worst = max(r["ratio"] for r in ratios if r["coupled"])
    ok = worst <= TARGET_RATIO
    say(f"worst Péclet/Winkler (coupled): {worst:.2f} (target <= {TARGET_RATIO:g}) {'PASS' if ok else 'MISS'}")
    prov = provenance(parameters=dict(realisations=R, cases=cases, repeat=repeat, kappa=args.kappa,
                                      quick=args.quick, isothermal=args.isothermal),
                      timings={"wall_s": time.perf_counter() - t0})
    say(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}; "
        f"benchmark wall time {time.perf_counter() - t0:.1f} s")
    if args.json:
        print(dumps(dict(cost_ratios=ratios, worst_coupled_ratio=worst, target=TARGET_RATIO, passed=ok,
                         provenance=prov)))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
