"""Work-precision benchmark of ``fem_reference`` (not a test).

Targets at default settings (issue 4):

* isothermal disk at Pe = 0 within 0.5% of ``4 a lambda`` (Weber);
* uniform-flux disk: mean temperature within 1% of the exact integral
  (:func:`fem_reference.analytic.uniform_flux_mean_temperature`) at
  Pe in {0, 0.5, 1, 2, 5};
* each case in at most 60 s on a 2-core machine;
* one real chain contact's FEM (``bc="radial-flux"``, its MDR flux) at Pe <= 10 on the default
  mesh in at most 30 s (issue 13), printed with its ratio to the Pe = 0 axisymmetric solve
  of the same contact, measured in the same run; the same for the solve of its maximum on the
  3D mesh graded towards the moving peak (``chain.peak_fem``, with its FEM max / semi-analytic
  peak); and, informative, the whole
  ``state_crosscheck`` of that contact (the Péclet-aware re-solve, the FEM of both chains' own
  heat and their same-mesh rest solves). The Péclet-aware chain's own cost against the
  Winkler chain is ``benchmarks/bench_peclet.py``.

For each case the default mesh is timed, preceded by coarser meshes
(``base_cells``) so that the output reads as a work-precision table; ``--refine``
adds finer levels. Prints one line per run (error, dofs, seconds) and exits
with status 1 if a default-settings target is missed.

Usage::

    python benchmarks/bench_fem.py [--refine 1] [--json results.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from fem_reference import analytic, solve
from fem_reference.provenance import provenance

TIME_LIMIT = 60.0
CONTACT_TIME_LIMIT = 30.0
CONTACT_PECLETS = (1.0, 10.0)
CASES = [
    # (name, bc, Pe, tolerance)
    ("isothermal Q/(4 a lam dT)", "isothermal", 0.0, 0.005),
    ("flux mean T", "flux", 0.0, 0.01),
    ("flux mean T", "flux", 0.5, 0.01),
    ("flux mean T", "flux", 1.0, 0.01),
    ("flux mean T", "flux", 2.0, 0.01),
    ("flux mean T", "flux", 5.0, 0.01),
]

def _error(bc: str, pe: float, result) -> float:
    if bc == "isothermal":
        return result.conductance_ratio - 1.0
    return result.mean_temperature_scaled / analytic.uniform_flux_mean_temperature(pe) - 1.0

def run(extra_refine: int = 0) -> dict:
    """Run every case; return rows and the pass/fail summary of the default-settings targets."""
    rows = []
    ok = True
    for name, bc, pe, tol in CASES:
        three_d = pe > 0
        coarse = (12, 16) if three_d else (10, 20)
        levels = [(b, 0) for b in coarse] + [(None, 0)] + [(None, k) for k in range(1, extra_refine + 1)]
        for base, refine in levels:
            t0 = time.perf_counter()
            r = solve.disk(bc, peclet=pe, refine=refine, base_cells=base)
            seconds = time.perf_counter() - t0
            err = _error(bc, pe, r)
            is_default = base is None and refine == 0
            passed = (abs(err) <= tol and seconds <= TIME_LIMIT) if is_default else None
            if is_default and not passed:
                ok = False
            row = {
                "case": name,
                "bc": bc,
                "peclet": pe,
                "method": r.method,
                "cells": r.cells,
                "refine": refine,
                "default": is_default,
                "dofs": r.dofs,
                "relative_error": err,
                "tolerance": tol if is_default else None,
                "seconds": seconds,
                "passed": passed,
            }
            rows.append(row)
            flag = {True: "PASS", False: "FAIL", None: ""}[passed]
            print(
                f"{name:27s} Pe={pe:<4g} {r.method:12s} cells={r.cells:3d} dofs={r.dofs:7d} "
                f"err={err:+.3e} t={seconds:6.2f}s {'(default)' if is_default else '':9s} {flag}",
                flush=True,
            )
    return {"rows": rows, "all_targets_met": ok}

def run_contact() -> dict:
    """One chain contact (paper set-up, H = 0.7, n = 1024, hottest contact) at Pe = 0 and Pe <= 10."""
    import mdrflash
    from fem_reference import chain
    from mdrflash import conduction
    from mdrflash.conduction import chain_contacts

    mat = mdrflash.Material(1e6, 1e4, lambda_star=1e-6)
    z = mdrflash.self_affine_profile(1024, 2e-6, 1e-6, 0.7, seed=3)
    contact = chain_contacts(mdrflash.slide(z, 2e-6, mat, vbar=1.0, Fbar=5.0, isothermal=False)).hottest(1)[0]
    solve.clear_cache()
    t0 = time.perf_counter()
    base = chain.contact_fem(contact, 0.0, mat.lambda_star)
    baseline = time.perf_counter() - t0
    rows = [{"peclet": 0.0, "method": base.method, "dofs": base.dofs, "seconds": baseline, "ratio": 1.0,
             "passed": None}]
    print(f"contact ({contact.sites.size} sites) Pe=0    {base.method:12s} dofs={base.dofs:7d} t={baseline:6.2f}s (baseline)")
    ok = True
    for pe in CONTACT_PECLETS:
        solve.clear_cache()  # mesh and assembly included
        t0 = time.perf_counter()
        r = chain.contact_fem(contact, pe, mat.lambda_star)
        seconds = time.perf_counter() - t0
        passed = seconds <= CONTACT_TIME_LIMIT
        ok &= passed
        rows.append({"peclet": pe, "method": r.method, "dofs": r.dofs, "seconds": seconds,
                     "ratio": seconds / baseline, "passed": passed})
        print(f"contact ({contact.sites.size} sites) Pe={pe:<4g} {r.method:12s} dofs={r.dofs:7d} t={seconds:6.2f}s "
              f"= {seconds / baseline:6.1f} x baseline {'PASS' if passed else 'FAIL'}", flush=True)
        # the maximum's solve: a 3D mesh graded towards the circle of the moving peak (chain.peak_fem)
        solve.clear_cache()
        t0 = time.perf_counter()
        rp, radius = chain.peak_fem(contact, pe, mat.lambda_star)
        seconds = time.perf_counter() - t0
        peak = conduction.moving_disk_peak(contact.heat, pe, mat.lambda_star)
        passed = seconds <= CONTACT_TIME_LIMIT
        ok &= passed
        rows.append({"peclet": pe, "method": "3d peak mesh (graded, or ungraded at the rim)", "dofs": rp.dofs, "seconds": seconds,
                     "ratio": seconds / baseline, "passed": passed, "fem_max_over_peak": rp.max_temperature / peak})
        print(f"contact ({contact.sites.size} sites) Pe={pe:<4g} {'3d peak-grad':12s} dofs={rp.dofs:7d} t={seconds:6.2f}s "
              f"= {seconds / baseline:6.1f} x baseline {'PASS' if passed else 'FAIL'} (FEM max / semi-analytic peak "
              f"{rp.max_temperature / peak:.4f}, peak at r = {radius:.3f} a)", flush=True)
    # the whole cross-check of that contact (informative): the Péclet-aware re-solve, the FEM of both
    # chains' own heat and the same-mesh rest solves that correct them
    state = mdrflash.slide(z, 2e-6, mat, vbar=1.0, Fbar=5.0, isothermal=False)
    kappa = state.velocity * contact.half_width / 2.0  # Pe = 1 for this contact
    solve.clear_cache()
    t0 = time.perf_counter()
    out = chain.state_crosscheck(state, kappa, contacts="hottest:1")
    seconds = time.perf_counter() - t0
    c = out["contacts"][0]
    rows.append({"peclet": c["peclet"], "method": "state_crosscheck", "seconds": seconds, "ratio": seconds / baseline,
                 "passed": None})
    print(f"state_crosscheck of that contact at Pe={c['peclet']:.3g} (re-solve, both chains' FEM, rest corrections): "
          f"t={seconds:6.2f}s = {seconds / baseline:6.1f} x baseline, Péclet-aware mean/FEM "
          f"{1 / c['peclet_aware']['fem_over_chain']['mean']:.4f}", flush=True)
    return {"rows": rows, "all_targets_met": ok}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--refine", type=int, default=0, help="also run refine levels 1..K (finer than default)")
    p.add_argument("--json", metavar="PATH", help="write the results with provenance")
    args = p.parse_args(argv)
    start = time.perf_counter()
    out = run(args.refine)
    contact = run_contact()
    out["contact"] = contact
    out["all_targets_met"] = out["all_targets_met"] and contact["all_targets_met"]
    total = time.perf_counter() - start
    worst = max(abs(r["relative_error"]) for r in out["rows"] if r["default"])
    slowest = max(r["seconds"] for r in out["rows"] if r["default"])
    print(f"default settings: worst |error| {worst:.3e}, slowest case {slowest:.1f} s, total {total:.1f} s")
    print("all targets met" if out["all_targets_met"] else "TARGET MISSED")
    if args.json:
        data = {**provenance({"refine": args.refine}), **out, "seconds": total, "worst_default_error": worst}
        with open(args.json, "w") as fh:
            json.dump(data, fh, indent=2)
    return 0 if out["all_targets_met"] else 1

if __name__ == "__main__":
    sys.exit(main())
