"""Fig. 7: relative contacts N_c/N and flash temperature vs F̄ (v̄ = 0.1) and vs v̄ (F̄ = 0.5)
for H from −1 to 3.

Two sweeps (the paper's cuts, thermal, paper power model, λ* = 1e-6 W/(m K)): ``Fbar_cut``
(v̄ = 0.1, F̄ from 0.5 to 50) and ``vbar_cut`` (F̄ = 0.5, v̄ from 0.01 to 10), each over
H ∈ [−1, 3]. Means over the usable realisations, failures counted per point. The fits of
these curves (Eq. 57) are Fig. 8.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C
from .fig4_friction_map import monotone_steps

NAME = "fig7_cuts"
VBAR_FIXED = paper.VBAR_CUT   # the paper's force sweeps
FBAR_FIXED = paper.FBAR_CUT   # the paper's velocity sweeps


def configs(quick):
    """``{"vbar_cut": SweepConfig, "Fbar_cut": SweepConfig}``
    (:func:`mdrflash.paper.cut_sweeps`; at full scale those of
    :func:`mdrflash.paper.paper_sweeps`)."""
    cuts = paper.cut_sweeps(**(paper.QUICK_CUTS if quick else {}))
    return {c.name: c for c in cuts}


def cut_data(ds, along):
    """Per-point means of the cut (dims hurst × along)."""
    other = "Fbar" if along == "vbar" else "vbar"
    ds = ds.isel({other: 0})
    ok = C.usable(ds)
    T0 = paper.T0
    flash = ds["dT_flash"] / T0
    return C.point_stats(ds).assign(
        contact_fraction_mean=ds["contact_fraction"].where(ok).mean("realisation"),
        contact_fraction_std=ds["contact_fraction"].where(ok).std("realisation", ddof=1),
        flash_mean=flash.where(ok).mean("realisation"),
        flash_std=flash.where(ok).std("realisation", ddof=1)), ds, ok


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    cfgs = configs(quick)
    sw = {k: C.sweep(c, workdir=workdir, workers=workers) for k, c in cfgs.items()}
    dv, sv, okv = cut_data(sw["vbar_cut"], "vbar")
    df, sf, okf = cut_data(sw["Fbar_cut"], "Fbar")
    dv.attrs = {"Fbar": FBAR_FIXED, "lambda_star": paper.LAMBDA_STAR, "sweep": "vbar_cut"}
    df.attrs = {"vbar": VBAR_FIXED, "lambda_star": paper.LAMBDA_STAR, "sweep": "Fbar_cut"}
    checks = []
    T0 = paper.T0
    _, w1, n1 = monotone_steps(sf["contact_fraction"].transpose("hurst", "Fbar", "realisation"),
                               okf.transpose("hurst", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        "contacts_increase_with_Fbar", "N_c/N rises with F̄ at every H (smallest paired step "
        "ratio, v̄ = 0.1)", w1, 1.0, w1 > 1.0, criterion="min ratio > tol",
        detail=f"isothermally the contact set grows monotonically with z0 (d_i grows by δ, "
               f"e·w_i+1 by at most e·δ); worst of {n1} steps", source="sweeps/Fbar_cut.nc"))
    _, w2, n2 = monotone_steps((sf["dT_flash"] / T0).transpose("hurst", "Fbar", "realisation"),
                               okf.transpose("hurst", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        "flash_increases_with_Fbar", "ΔT_flash rises with F̄ at every H (smallest paired step "
        "ratio, v̄ = 0.1)", w2, 1.0, w2 > 1.0, criterion="min ratio > tol",
        detail=f"worst of {n2} steps", source="sweeps/Fbar_cut.nc"))
    _, w3, n3 = monotone_steps((sv["dT_flash"] / T0).transpose("hurst", "vbar", "realisation"),
                               okv.transpose("hurst", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        "flash_increases_with_vbar", "ΔT_flash rises with v̄ at every H (smallest paired step "
        "ratio, F̄ = 0.5)", w3, 1.0, w3 > 1.0, criterion="min ratio > tol",
        detail=f"worst of {n3} steps (pairs of realisations usable at both points)",
        source="sweeps/vbar_cut.nc"))
    # contacts vs velocity: the paper's "constant at low v̄, then broken" (informative: with
    # strong heating the viscosity drops and contacts can grow again)
    cfv = sv["contact_fraction"].transpose("hurst", "vbar", "realisation")
    okvt = okv.transpose("hurst", "vbar", "realisation")
    m4, w4, n4 = monotone_steps(cfv, okvt, "vbar", increasing=False)
    fl = dv["flash_mean"].transpose("hurst", "vbar").values
    cool = (fl[:, 1:] < 0.05) & (fl[:, :-1] < 0.05)
    w4c = float(np.nanmax(np.where(cool, m4, np.nan))) if cool.any() else np.nan
    nf = int(C.failed(sf).sum() + C.failed(sv).sum())
    nt = int(sf["converged"].size + sv["converged"].size)
    hot = dv["flash_mean"] > 0.1
    findings = [
        C.finding("failed_fraction", "thermal solves excluded on the two cuts", nf / nt,
                  detail=f"{nf} of {nt}", digits=3),
        C.finding("failed_fraction_hot", "excluded fraction where ΔT_flash/T0 > 0.1 (v̄ cut)",
                  float(dv["failed_fraction"].where(hot).mean()) if bool(hot.any()) else np.nan,
                  detail="rough surfaces (H ≤ 0) at v̄ ≳ 3 reach ΔT_flash/T0 of tens of %: the "
                         "linear Winkler heat model and Eq. 28 are far outside their range there",
                  digits=3),
        C.finding("contacts_vs_vbar_cool", "largest paired step ratio of N_c/N along v̄ where "
                  "ΔT_flash/T0 < 0.05 (≤ 1: contacts only break)", w4c, digits=4,
                  detail=f"over all {n4} steps, including strong heating: {w4:.4f} (the "
                         "viscosity drop lets contacts re-form)"),
        C.finding("flash_max_vbar_cut", "largest mean ΔT_flash/T0 on the v̄ cut",
                  float(dv["flash_mean"].max()), digits=3),
    ]
    tables = {}
    for key, d, along in (("Fbar_cut", df, "Fbar"), ("vbar_cut", dv, "vbar")):
        rows = [[float(H), float(x), float(d["contact_fraction_mean"].sel(hurst=H, **{along: x})),
                 float(d["flash_mean"].sel(hurst=H, **{along: x})),
                 int(d["n_usable"].sel(hurst=H, **{along: x})),
                 float(d["failed_fraction"].sel(hurst=H, **{along: x}))]
                for H in d["hurst"].values for x in d[along].values]
        tables[key] = C.table(f"{key}: means over usable realisations",
                              ["hurst", along, "contact_fraction", "flash_over_T0", "n_usable",
                               "failed_fraction"], rows)
    summary = (
        "N_c/N and ΔT_flash/T0 along the paper's two cuts for H from −1 to 3 (thermal, paper "
        "power, λ* = 1e-6 W/(m K)). Contacts grow with load and, at F̄ = 0.5, stay nearly "
        "constant with velocity until the elastomer stops relaxing between asperities. Smooth "
        "surfaces (H ≥ 1) touch in one long-wave contact per period; rough ones (H ≤ 0) in many "
        "single-site contacts that heat strongly. Thermal solves without a state within "
        f"{100 * USABLE_FORCE_RTOL:g} % of the target force are excluded from the means and counted "
        "per point (table).")
    return C.finish({"name": NAME, "title": "Fig. 7 — contacts and flash temperature along the "
                     "force and velocity cuts", "quick": quick, "summary": summary,
                     "parameters": {k: c.to_dict() for k, c in cfgs.items()},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": {"Fbar_cut": df, "vbar_cut": dv}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    df, dv = result["data"]["Fbar_cut"], result["data"]["vbar_cut"]
    fig, axs = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    colors = plt.cm.coolwarm(np.linspace(0, 1, df.sizes["hurst"]))
    for col, (d, along, fixed) in enumerate(((df, "Fbar", f"v̄ = {VBAR_FIXED:g}"),
                                             (dv, "vbar", f"F̄ = {FBAR_FIXED:g}"))):
        x = d[along].values
        for i, H in enumerate(d["hurst"].values):
            s = d.isel(hurst=i)
            c = colors[i]
            bad = s["failed_fraction"].values > 0
            for row, var in ((0, "contact_fraction_mean"), (1, "flash_mean")):
                y = s[var].values
                axs[row, col].plot(x, y, "-", color=c, lw=1, label=f"H = {H:g}" if row == 0 else None)
                axs[row, col].plot(x[~bad], y[~bad], "o", color=c, ms=3)
                axs[row, col].plot(x[bad], y[bad], "o", color=c, ms=4, mfc="none")
        lab = "F̄" if along == "Fbar" else "v̄"
        axs[0, col].set(xscale="log", yscale="log", xlabel=lab, ylabel="N_c/N",
                        title=f"relative contacts, {fixed}")
        axs[1, col].set(xscale="log", yscale="log", xlabel=lab, ylabel="ΔT_flash/T0",
                        title=f"flash temperature, {fixed} (open: some excluded)")
    axs[0, 0].legend(fontsize=7, ncol=2)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 7: N_c/N (top) and ΔT_flash/T0 (bottom) vs F̄ at "
             "v̄ = 0.1 (left) and vs v̄ at F̄ = 0.5 (right) for H from −1 to 3; open markers: "
             "points with excluded thermal solves (no state within "
             f"{100 * USABLE_FORCE_RTOL:g} % of the target force)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
