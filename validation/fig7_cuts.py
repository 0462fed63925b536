"""Fig. 7: relative contacts N_c/N and flash temperature vs F̄ (v̄ = 0.1) and vs v̄ (F̄ = 0.5)
for H from −1 to 3.

Two sweeps (the paper's cuts, thermal, paper power model, λ* = 1e-6 W/(m K)): ``Fbar_cut``
(v̄ = 0.1, F̄ from 0.5 to 50) and ``vbar_cut`` (F̄ = 0.5, v̄ from 0.01 to 10), each over
H ∈ [−1, 3]; both schemes (:doc:`/model/chain` ``paper``, §8 ``continuum``), overlaid. Means over the
usable realisations, failures counted per point. The fits of these curves (Eq. 57) are Fig. 8.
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


def configs(quick, scheme="paper"):
    """``{"vbar_cut": SweepConfig, "Fbar_cut": SweepConfig}`` of ``scheme``
    (:func:`mdrflash.paper.cut_sweeps`; at full scale and for the paper scheme those of
    :func:`mdrflash.paper.paper_sweeps`; the continuum's are named ``..._continuum``)."""
    v, f = paper.cut_sweeps(**(paper.QUICK_CUTS if quick else {}), scheme=scheme)
    return {"vbar_cut": v, "Fbar_cut": f}


def cut_data(ds, along):
    """Per-point means of the cut (dims hurst × along). Contacts are ``L_c/L``
    (:func:`_common.contact_length_fraction`: the paper scheme's N_c/N, the continuum's
    measure of its contact parts)."""
    other = "Fbar" if along == "vbar" else "vbar"
    ds = ds.isel({other: 0})
    ok = C.usable(ds)
    T0 = paper.T0
    flash = ds["dT_flash"] / T0
    contact = C.contact_length_fraction(ds)
    return C.point_stats(ds).assign(
        contact_fraction_mean=contact.where(ok).mean("realisation"),
        contact_fraction_std=contact.where(ok).std("realisation", ddof=1),
        flash_mean=flash.where(ok).mean("realisation"),
        flash_std=flash.where(ok).std("realisation", ddof=1)), ds.assign(contact=contact), ok


def _scheme_part(quick, scheme, workdir, workers):
    """Data, checks and findings of one scheme's two cuts."""
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    cfgs = configs(quick, scheme)
    sw = {k: C.sweep(c, workdir=workdir, workers=workers) for k, c in cfgs.items()}
    dv, sv, okv = cut_data(sw["vbar_cut"], "vbar")
    df, sf, okf = cut_data(sw["Fbar_cut"], "Fbar")
    dv.attrs = {"Fbar": FBAR_FIXED, "lambda_star": paper.LAMBDA_STAR, "scheme": scheme,
                "sweep": cfgs["vbar_cut"].name}
    df.attrs = {"vbar": VBAR_FIXED, "lambda_star": paper.LAMBDA_STAR, "scheme": scheme,
                "sweep": cfgs["Fbar_cut"].name}
    src_f, src_v = f"sweeps/{cfgs['Fbar_cut'].name}.nc", f"sweeps/{cfgs['vbar_cut'].name}.nc"
    checks = []
    T0 = paper.T0
    _, w1, n1 = monotone_steps(sf["contact"].transpose("hurst", "Fbar", "realisation"),
                               okf.transpose("hurst", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        f"contacts_increase_with_Fbar{sfx}", f"{tg}contacts L_c/L rise with F̄ at every H "
        "(smallest paired step ratio, v̄ = 0.1)", w1, 1.0, w1 > 1.0, criterion="min ratio > tol",
        detail=f"isothermally the contact set grows monotonically with z0 (d_i grows by δ, "
               f"e·w_i+1 by at most e·δ); worst of {n1} steps", source=src_f))
    _, w2, n2 = monotone_steps((sf["dT_flash"] / T0).transpose("hurst", "Fbar", "realisation"),
                               okf.transpose("hurst", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        f"flash_increases_with_Fbar{sfx}", f"{tg}ΔT_flash rises with F̄ at every H (smallest "
        "paired step ratio, v̄ = 0.1)", w2, 1.0, w2 > 1.0, criterion="min ratio > tol",
        detail=f"worst of {n2} steps", source=src_f))
    _, w3, n3 = monotone_steps((sv["dT_flash"] / T0).transpose("hurst", "vbar", "realisation"),
                               okv.transpose("hurst", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        f"flash_increases_with_vbar{sfx}", f"{tg}ΔT_flash rises with v̄ at every H (smallest "
        "paired step ratio, F̄ = 0.5)", w3, 1.0, w3 > 1.0, criterion="min ratio > tol",
        detail=f"worst of {n3} steps (pairs of realisations usable at both points)",
        source=src_v))
    # contacts vs velocity: the paper's "constant at low v̄, then broken" (informative: with
    # strong heating the viscosity drops and contacts can grow again)
    cfv = sv["contact"].transpose("hurst", "vbar", "realisation")
    okvt = okv.transpose("hurst", "vbar", "realisation")
    m4, w4, n4 = monotone_steps(cfv, okvt, "vbar", increasing=False)
    fl = dv["flash_mean"].transpose("hurst", "vbar").values
    cool = (fl[:, 1:] < 0.05) & (fl[:, :-1] < 0.05)
    w4c = float(np.nanmax(np.where(cool, m4, np.nan))) if cool.any() else np.nan
    nf = int(C.failed(sf).sum() + C.failed(sv).sum())
    nt = int(sf["converged"].size + sv["converged"].size)
    hot = dv["flash_mean"] > 0.1
    findings = [
        C.finding(f"failed_fraction{sfx}", f"{tg}thermal solves excluded on the two cuts",
                  nf / nt, detail=f"{nf} of {nt}", digits=3),
        C.finding(f"failed_fraction_hot{sfx}", f"{tg}excluded fraction where ΔT_flash/T0 > 0.1 "
                  "(v̄ cut)",
                  float(dv["failed_fraction"].where(hot).mean()) if bool(hot.any()) else np.nan,
                  detail="rough surfaces (H ≤ 0) at v̄ ≳ 3 reach ΔT_flash/T0 of tens of %: the "
                         "linear Winkler heat model and Eq. 28 are far outside their range there",
                  digits=3),
        C.finding(f"contacts_vs_vbar_cool{sfx}", f"{tg}largest paired step ratio of L_c/L "
                  "along v̄ where ΔT_flash/T0 < 0.05 (≤ 1: contacts only break)", w4c, digits=4,
                  detail=f"over all {n4} steps, including strong heating: {w4:.4f} (the "
                         "viscosity drop lets contacts re-form)"),
        C.finding(f"flash_max_vbar_cut{sfx}", f"{tg}largest mean ΔT_flash/T0 on the v̄ cut",
                  float(dv["flash_mean"].max()), digits=3),
    ]
    return {"data": {"Fbar_cut": df, "vbar_cut": dv}, "checks": checks, "findings": findings,
            "configs": cfgs, "sweeps": {"vbar_cut": sv, "Fbar_cut": sf}}


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    parts = {s: _scheme_part(quick, s, workdir, workers) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    data = {}
    for s in C.SCHEMES:
        for key, d in parts[s]["data"].items():
            data[key + C.suffix(s)] = d
    # paired ratio of the schemes' contacts at the smallest v̄ (the site discretisation)
    for key, along in (("vbar_cut", "vbar"), ("Fbar_cut", "Fbar")):
        a, b = parts["paper"]["sweeps"][key], parts["continuum"]["sweeps"][key]
        r, _, _ = C.paired_ratio(a["contact"], b["contact"], C.usable(a) & C.usable(b))
        for s in C.SCHEMES:
            data[key + C.suffix(s)]["contact_paper_over_continuum"] = r
    rv = data["vbar_cut"]["contact_paper_over_continuum"]
    findings.append(C.finding(
        "contacts_paper_over_continuum_small_v", "contacts L_c/L [paper]/[continuum] at the "
        f"smallest v̄ = {float(rv['vbar'][0]):g} (F̄ = 0.5, paired): largest over H",
        float(rv.isel(vbar=0).max()), digits=3,
        detail="per H: " + ", ".join(f"H={h:g}: {float(x):.3f}" for h, x in
                                     zip(rv["hurst"].values, rv.isel(vbar=0).values))
        + f"; at v̄ = {float(rv['vbar'][-1]):g}: " + ", ".join(
            f"{float(x):.3f}" for x in rv.isel(vbar=-1).values),
        source=f"data/{NAME}_vbar_cut.nc: contact_paper_over_continuum"))
    tables = {}
    for key, along in (("Fbar_cut", "Fbar"), ("vbar_cut", "vbar")):
        rows = []
        for s in C.SCHEMES:
            d = data[key + C.suffix(s)]
            rows += [[s, float(H), float(x),
                      float(d["contact_fraction_mean"].sel(hurst=H, **{along: x})),
                      float(d["flash_mean"].sel(hurst=H, **{along: x})),
                      int(d["n_usable"].sel(hurst=H, **{along: x})),
                      float(d["failed_fraction"].sel(hurst=H, **{along: x}))]
                     for H in d["hurst"].values for x in d[along].values]
        tables[key] = C.table(f"{key}: means over usable realisations, both schemes",
                              ["scheme", "hurst", along, "contact_length_fraction",
                               "flash_over_T0", "n_usable", "failed_fraction"], rows)
    fp = next(f for f in findings if f["name"] == "failed_fraction")["value"]
    fc = next(f for f in findings if f["name"] == "failed_fraction_continuum")["value"]
    summary = (
        "Contacts L_c/L (the paper scheme's N_c/N; the continuum's measure of its contact "
        "parts) and ΔT_flash/T0 along the paper's two cuts for H from −1 to 3 (thermal, paper "
        "power, λ* = 1e-6 W/(m K)), both schemes overlaid (same colour per H; the curves "
        "coincide where the site discretisation does not matter, so an overlay shows where it "
        "does). Contacts grow with load and, at F̄ = 0.5, stay nearly constant with velocity "
        "until the elastomer stops relaxing between asperities. Smooth surfaces (H ≥ 1) touch "
        "in one long-wave contact per period; rough ones (H ≤ 0) in many single-site contacts "
        "that heat strongly; there the paper scheme's contact length is up to "
        f"{float(rv.isel(vbar=0).max()):.3g}× the continuum's at v̄ = {float(rv['vbar'][0]):g} "
        "(paired; a contact site counts a whole dx, the continuum's contact parts at rough "
        f"peaks are shorter). Thermal solves excluded: [paper] {100 * fp:.3g} %, [continuum] "
        f"{100 * fc:.3g} % (no state within {100 * USABLE_FORCE_RTOL:g} % of the target force; "
        "excluded from the means and counted per point, table).")
    return C.finish({"name": NAME, "title": "Fig. 7 — contacts and flash temperature along the "
                     "force and velocity cuts", "quick": quick, "summary": summary,
                     "parameters": {s + ":" + k: c.to_dict() for s in C.SCHEMES
                                    for k, c in parts[s]["configs"].items()},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": data}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    fig, axs = plt.subplots(2, 2, figsize=(11.5, 8.5), constrained_layout=True)
    d0 = result["data"]["Fbar_cut"]
    colors = plt.cm.coolwarm(np.linspace(0, 1, d0.sizes["hurst"]))
    styles = {"paper": dict(ls="-", marker="o", ms=3.5),
              "continuum": dict(ls="--", marker="x", ms=4.5)}
    for col, (key, along, fixed) in enumerate((("Fbar_cut", "Fbar", f"v̄ = {VBAR_FIXED:g}"),
                                               ("vbar_cut", "vbar", f"F̄ = {FBAR_FIXED:g}"))):
        for s in C.SCHEMES:
            d = result["data"][key + C.suffix(s)]
            x = d[along].values
            for i, H in enumerate(d["hurst"].values):
                sd = d.isel(hurst=i)
                bad = sd["failed_fraction"].values > 0
                for row, var in ((0, "contact_fraction_mean"), (1, "flash_mean")):
                    y = sd[var].values
                    st = styles[s]
                    axs[row, col].plot(x, y, ls=st["ls"], color=colors[i], lw=1,
                                       label=f"H = {H:g}" if (row == 0 and s == "paper") else None)
                    axs[row, col].plot(x[~bad], y[~bad], st["marker"], color=colors[i],
                                       ms=st["ms"])
                    if s == "paper":
                        axs[row, col].plot(x[bad], y[bad], "o", color=colors[i], ms=5, mfc="w")
        lab = "F̄" if along == "Fbar" else "v̄"
        axs[0, col].set(xscale="log", yscale="log", xlabel=lab, ylabel="L_c/L (paper: N_c/N)",
                        title=f"relative contacts, {fixed}")
        axs[1, col].set(xscale="log", yscale="log", xlabel=lab, ylabel="ΔT_flash/T0",
                        title=f"flash temperature, {fixed}")
    axs[0, 0].plot([], [], "k-o", ms=3.5, label="[paper] (open: some excluded)")
    axs[0, 0].plot([], [], "k--x", ms=4.5, label="[continuum]")
    axs[0, 0].legend(fontsize=7, ncol=2)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 7: contacts L_c/L (top; N_c/N for the paper "
             "scheme) and ΔT_flash/T0 (bottom) vs F̄ at v̄ = 0.1 (left) and vs v̄ at F̄ = 0.5 "
             "(right) for H from −1 to 3; [paper] scheme solid with circles (open: points with "
             "excluded thermal solves, no state within "
             f"{100 * USABLE_FORCE_RTOL:g} % of the target force), [continuum] scheme dashed "
             "with crosses."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
