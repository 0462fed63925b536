"""Fig. 8's exponents against the thermal coupling Λ = G h²/(λ* τ0 T0), for both schemes.

The exponents of Eq. 57 (Fig. 8) are fitted on the Fig. 7 cuts at one thermal coupling, the
paper set's λ* = 1e-6 W/(m K) (Λ = 1/3). The flash temperature's velocity exponent β_T at
H ≤ 0 depends on Λ: with weak coupling the temperatures are proportional to the isothermal
powers (ΔT ∝ Λ, the viscosity stays at η0), with strong coupling the heated sites soften and
the temperature rises differently with v̄. So the question the paper's β_T ≈ 1.6 (Eq. 58,
H < 0) raises is whether any Λ, with either scheme, gives it.

Couplings: the isothermal solve (temperatures still evaluated at the paper set's λ*) is the
exact Λ → 0 limit of the exponents (ΔT/Λ is then independent of Λ); Λ = 1/30, 1/3 (the
paper set's cuts, shared with Figs. 7-8), 1 and 10/3 (:data:`mdrflash.paper.COUPLING_LAMBDA`;
the quick report runs Λ → 0, 1/3 and 10/3 at the H of
:data:`mdrflash.paper.QUICK_COUPLING_HURST`). Each is a pair of cut sweeps per scheme (the
paper set's 200 realisations at Λ = 1/3, :data:`mdrflash.paper.COUPLING_REALISATIONS` at the
others in the full report; the quick report's cut sizes in the quick one), fitted exactly as
Fig. 8 (:func:`.fig8_exponents.exponents`: whole ranges, least squares of the log mean over
usable realisations, bootstrap over realisations), every coupling on the same realisations
0 .. R−1 (R the smallest count, so the paper set's Λ uses the first R of Fig. 7's 200: the
differences between couplings are then the coupling's, not the sampling's). Excluded solves
are counted per Λ and scheme: the fits rest on the realisations that have a state.
"""

import time

import numpy as np

from mdrflash import paper

from . import _common as C
from .fig7_cuts import configs as paper_cut_configs
from .fig8_exponents import FITS, exponents

NAME = "check_coupling"
#: Eq. 58's β_T for H < 0 (docs/model/fits.md)
PAPER_BETA_T = 1.6
#: "gives the paper's β_T": within this of 1.6 (and within 2 bootstrap σ)
BETA_T_CLOSE = 0.1
#: tolerance of the exponents' Λ-independence where heating is negligible (H >= 2)
SMOOTH_TOL = 0.01


def couplings(quick):
    """The couplings of the study: ``[(label, Λ or 0.0 for the isothermal limit), ...]``."""
    lams = (paper.COUPLING_LAMBDA[-1],) if quick else paper.COUPLING_LAMBDA
    lam0 = paper.SHEAR_MODULUS * paper.RMS_HEIGHT ** 2 / (
        paper.LAMBDA_STAR * (paper.VISCOSITY / paper.SHEAR_MODULUS) * paper.T0)
    out = [("isothermal", 0.0), ("paper", lam0)] + [(f"L{x:.3g}", float(x)) for x in lams]
    return sorted(out, key=lambda t: t[1])


def configs(quick, scheme="paper"):
    """``{label: {"vbar_cut": SweepConfig, "Fbar_cut": SweepConfig}}`` of ``scheme``; the
    paper set's Λ is Fig. 7's cut pair itself."""
    out = {}
    kw = (dict(paper.QUICK_CUTS, hurst=paper.QUICK_COUPLING_HURST) if quick
          else {"realisations": paper.COUPLING_REALISATIONS})
    for label, lam in couplings(quick):
        if label == "paper":
            out[label] = paper_cut_configs(quick, scheme)
            continue
        if label == "isothermal":
            v, f = paper.cut_sweeps(**kw, suffix="_isothermal", isothermal=True, scheme=scheme)
        else:
            v, f = paper.cut_sweeps(**kw, suffix=f"_{label}", scheme=scheme,
                                    lambda_star=paper.lambda_star_for(lam))
        out[label] = {"vbar_cut": v, "Fbar_cut": f}
    return out


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr
    t0 = time.perf_counter()
    n_boot = 200 if quick else 1000
    cps = couplings(quick)
    labels = [lb for lb, _ in cps]
    lam = np.array([x for _, x in cps])
    fits, excluded, params = {}, {}, {}
    n_real = None
    for scheme in C.SCHEMES:
        cfgs = configs(quick, scheme)
        # every coupling on the same realisations 0 .. R-1 (paired: the differences between
        # couplings are the coupling's, not the sampling's)
        n_real = min(c.realisations for pair in cfgs.values() for c in pair.values())
        per = []
        for label in labels:
            sw = {k: C.sweep(c, workdir=workdir, workers=workers).isel(
                realisation=slice(0, n_real)) for k, c in cfgs[label].items()}
            ex = exponents(sw, n_boot)
            vc = sw["vbar_cut"].isel(Fbar=0)
            ex["flash_max"] = (vc["dT_flash"] / paper.T0).where(C.usable(vc)).max(
                ("vbar", "realisation"))
            per.append(ex)
            n_ex = sum(int(C.failed(ds).sum()) for ds in sw.values())
            n_all = sum(int(ds["converged"].size) for ds in sw.values())
            excluded[(scheme, label)] = (n_ex, n_all)
            params[f"{scheme}:{label}"] = {k: c.to_dict() for k, c in cfgs[label].items()}
        common = sorted(set.intersection(*(set(e["hurst"].values.tolist()) for e in per)))
        per = [e.sel(hurst=common) for e in per]
        fits[scheme] = xr.concat(per, dim="Lambda").assign_coords(
            Lambda=("Lambda", lam, {"long_name": "thermal coupling G h^2/(lambda* tau0 T0); 0: "
                                                 "isothermal limit"}),
            coupling=("Lambda", labels))
        fits[scheme].attrs = {"scheme": scheme, "n_boot": n_boot, "realisations": n_real,
                              "Lambda_0": "isothermal solve: the Λ → 0 limit of the exponents"}
    H = fits["paper"]["hurst"].values
    rough = H <= 0.0
    smooth = H >= 2.0
    checks = []
    for scheme in C.SCHEMES:
        d = fits[scheme]
        lim = d.sel(Lambda=0.0)
        dev, where = 0.0, ""
        for key, *_ in FITS:
            x = np.abs(d[f"{key}_exponent"] - lim[f"{key}_exponent"]).values[:, smooth]
            if np.nanmax(x) >= dev:
                k, m = np.unravel_index(int(np.nanargmax(x)), x.shape)
                dev, where = float(x[k, m]), f"{key} at Λ = {lam[k]:.3g}, H = {H[smooth][m]:g}"
        flash = float(max(np.nanmax(d["flash_max"].values[:, smooth]), 0.0))
        checks.append(C.check(
            f"smooth_coupling_invariance{C.suffix(scheme)}", f"{C.tag(scheme)}smooth surfaces "
            "(H ≥ 2): every exponent at every Λ equals its isothermal (Λ → 0) value: max |Δ|",
            dev, SMOOTH_TOL, dev <= SMOOTH_TOL, criterion="max |Δ| <= tol",
            detail=f"largest: {where}; the flash temperatures there stay below "
                   f"ΔT/T0 = {flash:.2g} at every Λ, so the viscosity moves by < (Ũ − 1)·that "
                   "and the coupling must vanish", digits=3,
            source=f"data/{NAME}_exponents{C.suffix(scheme)}.nc"))
    findings = []
    best = None
    for scheme in C.SCHEMES:
        d = fits[scheme]
        bt = d["beta_T_exponent"].values[:, rough]
        er = d["beta_T_exponent_err"].values[:, rough]
        i, j = np.unravel_index(int(np.nanargmax(bt)), bt.shape)
        cand = (float(bt[i, j]), float(er[i, j]), scheme, labels[i], float(H[rough][j]))
        if best is None or cand[0] > best[0]:
            best = cand
        for k, label in enumerate(labels):
            findings.append(C.finding(
                f"beta_T_rough_{label}{C.suffix(scheme)}", f"{C.tag(scheme)}β_T at H ≤ 0, "
                f"{_lam_text(label, lam[k])}",
                float(np.nanmean(bt[k])), digits=3,
                detail="per H: " + ", ".join(f"H={h:g}: {b:.3f}±{e:.2g}" for h, b, e in
                                             zip(H[rough], bt[k], er[k]))
                + f"; mean over H ≤ 0 shown; the paper (Eq. 58): {PAPER_BETA_T:g}",
                source=f"data/{NAME}_exponents{C.suffix(scheme)}.nc: beta_T_exponent"))
    gives = abs(best[0] - PAPER_BETA_T) <= max(BETA_T_CLOSE, 2 * best[1])
    findings.insert(0, C.finding(
        "beta_T_rough_max", "largest β_T at H ≤ 0 over every Λ and both schemes", best[0],
        digits=3, headline=True,
        detail=f"[{best[2]}] at {_lam_text(best[3], lam[labels.index(best[3])])}, H = {best[4]:g} "
               f"(± {best[1]:.2g}); the paper's β_T = {PAPER_BETA_T:g} (H < 0) is "
               + ("reached" if gives else "NOT reached") + f" by any Λ ∈ [0, {lam.max():.3g}] "
               f"with either scheme (criterion |β_T − {PAPER_BETA_T:g}| ≤ max({BETA_T_CLOSE:g}, "
               "2σ))", source=f"data/{NAME}_exponents*.nc"))
    for scheme in C.SCHEMES:
        for k, label in enumerate(labels):
            n_ex, n_all = excluded[(scheme, label)]
            findings.append(C.finding(
                f"excluded_{label}{C.suffix(scheme)}", f"{C.tag(scheme)}solves excluded on the "
                f"two cuts, {_lam_text(label, lam[k])}", n_ex, digits=3,
                detail=f"{n_ex} of {n_all} ({100 * n_ex / max(n_all, 1):.3g} %)"))
    rows = []
    for scheme in C.SCHEMES:
        d = fits[scheme]
        for k, label in enumerate(labels):
            for key, *_ in FITS:
                for m, h in enumerate(H):
                    rows.append([scheme, label, float(lam[k]), key, float(h),
                                 float(d[f"{key}_exponent"].values[k, m]),
                                 float(d[f"{key}_exponent_err"].values[k, m]),
                                 float(d[f"{key}_rms_log_residual"].values[k, m]),
                                 float(d[f"{key}_omitted_fraction"].values[k, m])])
    tab = C.table("Exponents of Eq. 57 per scheme, thermal coupling Λ and H (Λ = 0: isothermal "
                  "limit); fits as Fig. 8", ["scheme", "coupling", "Lambda", "exponent", "hurst",
                                             "fit", "err", "rms_log_residual",
                                             "omitted_fraction"], rows)
    trend = []
    for scheme in C.SCHEMES:
        bt = fits[scheme]["beta_T_exponent"].values[:, rough]
        lo, hi = float(np.nanmean(bt[0])), float(np.nanmean(bt[-1]))
        trend.append(f"[{scheme}] {lo:.3g} at Λ → 0 and {hi:.3g} at Λ = {lam.max():.3g} "
                     f"({'rises' if hi > lo else 'falls'} with Λ)")
    dN = max(float(np.nanmax(np.abs(fits[s][f"{k}_exponent"].values
                                    - fits[s][f"{k}_exponent"].values[:1])))
             for s in C.SCHEMES for k in ("alpha_N", "beta_N"))
    strong = [(s, *excluded[(s, labels[-1])]) for s in C.SCHEMES]
    summary = (
        "The four exponents of Fig. 8 refitted at several thermal couplings Λ = G h²/(λ* τ0 T0), "
        "from the isothermal limit (Λ → 0) through the paper set's Λ = 1/3 to Λ = "
        f"{lam.max():.3g}, for both schemes, every coupling on the same {n_real} realisations "
        "(paired; at the paper set's Λ the first of Fig. 7's). The flash temperature's velocity exponent at rough "
        "surfaces (H ≤ 0, mean over those H): " + "; ".join(trend) + ". The contact exponents "
        f"move by at most {dN:.2g} over the couplings. Largest β_T at H ≤ 0: "
        f"{best[0]:.3g} ± {best[1]:.2g} ([{best[2]}], {_lam_text(best[3], lam[labels.index(best[3])])}, "
        f"H = {best[4]:g}), so the paper's β_T ≈ {PAPER_BETA_T:g} is "
        + ("reached" if gives else "not reached") + " by any of these couplings with either "
        "scheme. Excluded solves at the strongest coupling: "
        + ", ".join(f"[{s}] {n} of {m}" for s, n, m in strong)
        + " (counted per Λ and scheme below; the fits rest on the realisations with a state).")
    return C.finish({"name": NAME, "title": "Fig. 8's exponents against the thermal coupling Λ",
                     "quick": quick, "summary": summary,
                     "parameters": {"couplings": [[lb, float(x)] for lb, x in cps],
                                    "n_boot": n_boot, "realisations": n_real, "sweeps": params,
                                    "paper_beta_T": PAPER_BETA_T, "close": BETA_T_CLOSE},
                     "checks": checks, "findings": findings, "tables": {"exponents": tab},
                     "data": {"exponents": fits["paper"],
                              "exponents_continuum": fits["continuum"]}}, t0)


def _lam_text(label, lam):
    if label == "isothermal":
        return "Λ → 0 (isothermal)"
    if label == "paper":
        return f"Λ = {lam:.3g} (the paper set)"
    return f"Λ = {lam:.3g}"


def plot(result, outdir):
    plt = C.pyplot()
    from mdrflash.fit import paper_exponents
    dp, dc = result["data"]["exponents"], result["data"]["exponents_continuum"]
    lam = dp["Lambda"].values
    H = dp["hurst"].values
    colors = plt.cm.plasma(np.linspace(0, 0.85, len(lam)))
    fig, axs = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    Hf = np.linspace(-1, 3, 401)
    pf = paper_exponents(Hf)
    layout = {"alpha_N": (0, 0), "beta_N": (0, 1), "alpha_T": (1, 0), "beta_T": (1, 1)}
    for key, (r, c) in layout.items():
        ax = axs[r, c]
        for k, L in enumerate(lam):
            lab = dp["coupling"].values[k]
            text = _lam_text(lab, L)
            for d, st, dx in ((dp, "o-", -0.02), (dc, "s--", 0.02)):
                ax.errorbar(H + dx, d[f"{key}_exponent"].values[k],
                            yerr=np.nan_to_num(2 * d[f"{key}_exponent_err"].values[k]), fmt=st,
                            ms=3.5, lw=0.9, capsize=2, color=colors[k],
                            label=text if d is dp else None)
        ax.plot(Hf, pf[key], "k-", lw=1, label="paper, Eq. 58")
        ax.set(xlabel="H", ylabel=key.replace("_", " "), title=f"{key} (o/solid [paper], "
               "s/dashed [continuum]; ± 2σ)")
        ax.grid(alpha=0.3)
    axs[1, 1].legend(fontsize=7)
    p1 = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    x = np.where(lam > 0, lam, lam[lam > 0].min() / 10)
    rough = H <= 0.0
    hcol = plt.cm.coolwarm(np.linspace(0, 0.35, rough.sum()))
    for ax, key in zip(axs, ("beta_T", "alpha_T")):
        for m, h in enumerate(H[rough]):
            j = int(np.nonzero(H == h)[0][0])
            for d, st in ((dp, "o-"), (dc, "s--")):
                ax.errorbar(x, d[f"{key}_exponent"].values[:, j],
                            yerr=np.nan_to_num(2 * d[f"{key}_exponent_err"].values[:, j]),
                            fmt=st, color=hcol[m], capsize=2, ms=4,
                            label=f"H = {h:g}" if d is dp else None)
        target = PAPER_BETA_T if key == "beta_T" else float(paper_exponents(np.array([-0.5]))[key][0])
        ax.axhline(target, color="k", lw=1, ls=":", label=f"paper, Eq. 58 (H < 0): {target:g}")
        ax.set(xscale="log", xlabel="Λ = G h²/(λ* τ0 T0) (leftmost: isothermal limit Λ → 0)",
               ylabel=key.replace("_", " "), title=f"{key} at H ≤ 0 vs Λ (o [paper], s [continuum])")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    p2 = C.save_png(fig, f"{outdir}/{NAME}_rough.png", result, "rough surfaces vs coupling")
    return [{"file": str(p1), "caption": "Fig. 8's exponents vs H at every thermal coupling Λ "
             "(colour), [paper] scheme (circles, solid) and [continuum] scheme (squares, dashed), "
             "± 2 bootstrap σ, with Eq. 58."},
            {"file": str(p2), "caption": "β_T and α_T at the rough surfaces (H ≤ 0) against Λ, "
             "[paper] (circles) and [continuum] (squares) scheme; the isothermal limit is drawn "
             "at the left edge; dotted: the paper's value."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
