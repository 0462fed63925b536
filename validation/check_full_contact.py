"""Flash and mean temperatures against the full-contact estimate (Eqs. 55-56).

A table over H and v̄ (at Fig. 5's high force, λ* = 1e-4 W/(m K)) of simulated/estimated
ratios, each with the tolerance it must meet, and where and why they part:

* **isothermal ΔT_mean / Eq. 55** — exact in full contact (the reversible elastic power
  telescopes to zero over the ring): ``|ΔT − Eq55| ≤ 1e-10·Eq55 + 1e-12 K`` (the absolute
  term is the rounding of site temperatures stored in kelvin near T0).
* **thermal ΔT_mean / Eq. 56 exact** — Eq. 56 assumes one temperature for every site. In full
  contact the simulation's mean is exactly ``mean_i B_i τ_i/τ0`` (``B_i`` the site's share of
  Eq. 55), so the ratio must lie in ``[min_i τ_i, max_i τ_i] / τ(T0(1+θ_56))``: the
  site-to-site viscosity spread is the tolerance, computed per solve from its own τ_i.
* **Eq. 56 linearised / exact** — the linearisation error (grows with B).
* **flash / Eq. 55** — not an estimate of the flash: with uniform viscosity and the
  dissipated power the hottest site is the steepest one, flash = Eq55 · max_i s_i²/g² exactly
  (checked); with the paper power it also carries the reversible elastic power ∝ z0 Δz/dt,
  which dominates at small v̄ (flash/mean of 10²–10³).
* **partial contact** — the estimate no longer applies (fewer dissipating sites): the ratios
  part, no tolerance.
"""

import time
import warnings

import numpy as np

from mdrflash import paper
from mdrflash.sweep import log_grid

from . import _common as C
from .fig5_mean_temperature import LAMBDA_STAR, fbar_for

NAME = "check_full_contact"
HURST = {True: (-1.0, 0.0, 0.7, 2.0), False: (-1.0, -0.5, 0.0, 0.5, 0.7, 1.0, 2.0, 3.0)}
VBAR = {True: (0.01, 0.1, 1.0, 10.0, 100.0), False: log_grid(0.01, 1000.0, 11)}
REALISATIONS = {True: 3, False: 20}
ABS_ROUND = 1e-12  # [K] rounding of temperatures stored near T0 = 300 K (ε·T0 = 7e-14 K/site)


def _solve(z, mat, vb, fb, isothermal, power, scheme="paper"):
    import mdrflash
    try:
        return mdrflash.slide(z, paper.DX, mat, vbar=vb, Fbar=fb, isothermal=isothermal,
                              power=power, scheme=scheme, strict=False)
    except ArithmeticError:  # solver bug (reported); counted as failed
        return None


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    parts = {s: _scheme_part(quick, s) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    dp, dc = parts["paper"]["data"], parts["continuum"]["data"]
    full = (dp["contact_fraction"] == 1.0) & (dc["contact_fraction"] == 1.0)
    big = full & (dp["eq55"] >= 1e-3 * paper.T0)
    same = float(abs(dc["iso_paper_ratio"] / dp["iso_paper_ratio"] - 1).where(big).max())
    # everywhere in full contact: 1e-12 relative plus the absolute rounding of ΔT in kelvin
    excess = float((abs(dc["iso_paper_ratio"] - dp["iso_paper_ratio"]) * dp["eq55"]
                    - 1e-12 * abs(dp["iso_paper_ratio"]) * dp["eq55"]).where(full).max())
    nfull = int(full.sum())
    checks.append(C.check(
        "schemes_agree_full_contact", "[paper] vs [continuum]: isothermal ΔT_mean "
        "[continuum]/[paper] − 1 where both are in full contact (max |·|, ΔT ≥ 1e-3 T0)", same,
        1e-12, bool(same <= 1e-12 and excess <= ABS_ROUND and nfull > 0),
        criterion="max <= tol, and every full-contact solve within tol + 1e-12 K",
        detail=f"{nfull} solves (worst absolute excess {excess:.2g} K); in full contact the "
               "continuum scheme is the paper's chain (:doc:`/model/continuum`), so every number agrees to "
               "rounding", digits=3,
        source=f"data/{NAME}_ratios.nc, data/{NAME}_ratios_continuum.nc: iso_paper_ratio"))
    rows = parts["paper"]["rows"] + parts["continuum"]["rows"]
    fb, R = parts["paper"]["Fbar"], parts["paper"]["realisations"]
    Hs, vbs = parts["paper"]["hurst"], parts["paper"]["vbar"]
    tab = C.table(f"Simulated/estimated ratios at F̄ = {fb:g}, λ* = {LAMBDA_STAR:g} W/(m K) "
                  f"(means over {R} realisations) per scheme, and the tolerance each meets",
                  ["scheme", "hurst", "vbar", "contact_fraction", "regime", "B", "iso_mean/Eq55",
                   "tolerance_iso", "thermal_mean/Eq56exact", "tolerance_thermal(spread)",
                   "thermal_dissipated_mean/Eq56exact", "Eq56lin/Eq56exact",
                   "iso_flash_paper/Eq55", "iso_flash_dissipated/Eq55", "thermal_failed_fraction"],
                  rows)
    summary = (
        f"Ratios of simulated to estimated temperatures over H and v̄ at F̄ = {fb:g} "
        f"(λ* = {LAMBDA_STAR:g} W/(m K)), for both schemes (every check is stated for each; in "
        "full contact the two schemes are the same chain, checked to rounding). In full "
        "contact: the isothermal mean equals Eq. 55 to rounding; the thermal mean sits inside "
        "the bracket set by its own site-to-site viscosity spread around Eq. 56 (the spread, not "
        "the linearisation, is the larger effect here); Eq. 56 linearised departs from exact as "
        "B grows. The flash temperature is not estimated by Eq. 55: it is the hottest site, by "
        "a factor max s²/g² for the dissipated power and far more for the paper power "
        "(reversible elastic part). In partial contact the estimates part (fewer dissipating "
        "sites, ratio < 1), and the paper scheme's paper-power thermal solve often finds no "
        "state near the target force (grazing sites; excluded and counted); the continuum "
        "scheme's does.")
    return C.finish({"name": NAME, "title": "Flash and mean temperatures vs the full-contact "
                     "estimate", "quick": quick, "summary": summary,
                     "parameters": {"Fbar": fb, "lambda_star": LAMBDA_STAR, "hurst": list(Hs),
                                    "vbar": list(vbs), "realisations": R,
                                    "schemes": list(C.SCHEMES)},
                     "checks": checks, "findings": findings, "tables": {"ratios": tab},
                     "data": {"ratios": dp, "ratios_continuum": dc},
                     "states": {**parts["paper"]["states"], **parts["continuum"]["states"]}}, t0)


def _scheme_part(quick, scheme):
    """Every solve, check and finding of one scheme."""
    import xarray as xr

    from mdrflash import analytic
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    T0, U = paper.T0, paper.ACTIVATION
    fb, _ = fbar_for(quick)
    mat = paper.material(LAMBDA_STAR)
    k = mat.stiffness(paper.DX)
    tau0 = mat.relaxation_time
    Hs, vbs, R = HURST[quick], VBAR[quick], REALISATIONS[quick]
    shape = (len(Hs), len(vbs), R)
    names = ("contact_fraction", "B", "iso_paper_ratio", "iso_paper_absdev", "iso_diss_ratio",
             "iso_diss_absdev", "eq55", "th_paper_ratio", "th_paper_lo", "th_paper_hi",
             "th_diss_ratio", "th_diss_lo", "th_diss_hi", "lin_over_exact", "flash_paper_ratio",
             "flash_diss_ratio", "flash_diss_identity", "th_paper_failed", "th_diss_failed",
             "th_paper_full", "th_diss_full")
    A = {n: np.full(shape, np.nan) for n in names}
    for i, H in enumerate(Hs):
        Z = paper.profiles(H, R)
        for j, vb in enumerate(vbs):
            v0 = vb * paper.DX / tau0
            for r, z in enumerate(Z):
                g = float(np.sqrt(np.mean(((np.roll(z, -1) - z) / paper.DX) ** 2)))
                B = analytic.full_contact_B(k, tau0, v0, g, LAMBDA_STAR, paper.DX, T0)
                eq55 = B * T0
                try:
                    th_e = analytic.theta_exact(B, U)
                except Exception:
                    th_e = np.nan
                A["B"][i, j, r] = B
                A["eq55"][i, j, r] = eq55
                A["lin_over_exact"][i, j, r] = (analytic.theta_linearised(B, U) / th_e
                                                if np.isfinite(th_e) else np.nan)
                ip = _solve(z, mat, vb, fb, True, "paper", scheme)
                idd = _solve(z, mat, vb, fb, True, "dissipated", scheme)
                A["contact_fraction"][i, j, r] = ip.contact_fraction
                A["iso_paper_ratio"][i, j, r] = ip.dT_mean / eq55
                A["iso_paper_absdev"][i, j, r] = abs(ip.dT_mean - eq55)
                A["iso_diss_ratio"][i, j, r] = idd.dT_mean / eq55
                A["iso_diss_absdev"][i, j, r] = abs(idd.dT_mean - eq55)
                A["flash_paper_ratio"][i, j, r] = ip.dT_flash / eq55
                A["flash_diss_ratio"][i, j, r] = idd.dT_flash / eq55
                s2 = ((z - np.roll(z, -1)) / paper.DX) ** 2
                A["flash_diss_identity"][i, j, r] = idd.dT_flash / (eq55 * s2.max() / g ** 2)
                for key, power in (("paper", "paper"), ("diss", "dissipated")):
                    th = _solve(z, mat, vb, fb, False, power, scheme)
                    bad = th is None or not th.converged
                    A[f"th_{key}_failed"][i, j, r] = float(bad)
                    if bad or not np.isfinite(th_e):
                        continue
                    A[f"th_{key}_full"][i, j, r] = float(th.contact_fraction == 1.0)
                    A[f"th_{key}_ratio"][i, j, r] = th.dT_mean / (T0 * th_e)
                    r56 = float(mat.viscosity_at(T0 * (1 + th_e)) / mat.viscosity)
                    A[f"th_{key}_lo"][i, j, r] = th.tau.min() / tau0 / r56
                    A[f"th_{key}_hi"][i, j, r] = th.tau.max() / tau0 / r56
    dims = ("hurst", "vbar", "realisation")
    data = xr.Dataset({n: (dims, a) for n, a in A.items()},
                      coords={"hurst": list(Hs), "vbar": list(vbs), "realisation": np.arange(R)})
    data.attrs = {"Fbar": fb, "lambda_star": LAMBDA_STAR, "T0": T0, "activation": U,
                  "abs_rounding_K": ABS_ROUND, "scheme": scheme}
    full = A["contact_fraction"] == 1.0
    eq55 = A["eq55"]
    big = full & (eq55 >= 1e-3 * T0)
    checks = []
    for key, label in (("paper", "paper power"), ("diss", "dissipated power")):
        dev = np.where(big, abs(A[f"iso_{key}_ratio"] - 1), np.nan)
        exc = np.where(full, A[f"iso_{key}_absdev"] - 1e-10 * eq55, np.nan)
        ok = bool(np.nanmax(exc) <= ABS_ROUND) and bool(full.any())
        checks.append(C.check(
            f"iso_eq55_{key}{sfx}", f"{tg}isothermal ΔT_mean/Eq. 55 in full contact ({label}): max "
            "|ratio − 1| (ΔT ≥ 1e-3 T0)", float(np.nanmax(dev)), 1e-10,
            bool(np.nanmax(dev) <= 1e-10) and ok, criterion="max dev <= tol and every solve "
            "|ΔT − Eq55| <= 1e-10 Eq55 + 1e-12 K",
            detail=f"{int(full.sum())} full-contact solves; worst absolute excess "
                   f"{np.nanmax(exc):.2g} K", digits=3,
            source=f"data/{NAME}_ratios{sfx}.nc: iso_{key}_ratio"))
    for key, label in (("paper", "paper power"), ("diss", "dissipated power")):
        fullt = A[f"th_{key}_full"] == 1.0
        rt, lo, hi = A[f"th_{key}_ratio"], A[f"th_{key}_lo"], A[f"th_{key}_hi"]
        # slack: relative rounding, and the absolute rounding of ΔT (K) relative to Eq. 56
        slack = 1e-12 + ABS_ROUND / (A["B"] * T0)
        inside = (rt >= lo - slack) & (rt <= hi + slack)
        frac = float(inside[fullt].mean()) if fullt.any() else np.nan
        spread = float(np.nanmax(np.where(fullt, np.maximum(hi - 1, 1 - lo), np.nan)))
        checks.append(C.check(
            f"thermal_eq56_{key}{sfx}", f"{tg}thermal ΔT_mean/Eq. 56 exact in full contact ({label}) "
            "within the site viscosity spread", frac, 1.0, frac == 1.0,
            criterion="fraction inside [min τ_i, max τ_i]/τ(θ56) (± 1e-12 K/ΔT rounding) == tol",
            detail=f"{int(fullt.sum())} converged full-contact solves; largest spread half-width "
                   f"{spread:.3g}; worst |ratio − 1| "
                   f"{np.nanmax(np.where(fullt, abs(rt - 1), np.nan)):.3g}", digits=4,
            headline=(key == "paper" and scheme == "paper"),
            source=f"data/{NAME}_ratios{sfx}.nc: th_{key}_ratio"))
    fid = np.where(big, abs(A["flash_diss_identity"] - 1), np.nan)
    checks.append(C.check(
        f"flash_dissipated_identity{sfx}", f"{tg}isothermal dissipated flash = Eq. 55 · max s²/g² in full "
        "contact: max |ratio − 1| (ΔT ≥ 1e-3 T0)", float(np.nanmax(fid)), 1e-10,
        bool(np.nanmax(fid) <= 1e-10), criterion="max dev <= tol",
        detail="the hottest site of a uniform-viscosity full contact is the steepest one",
        digits=3, source=f"data/{NAME}_ratios{sfx}.nc: flash_diss_identity"))
    fullt = A["th_paper_full"] == 1.0
    findings = [
        C.finding(f"thermal_eq56_dev_paper{sfx}", f"{tg}thermal (paper power) ΔT_mean/Eq. 56 exact − 1 in full "
                  "contact: largest |deviation|",
                  float(np.nanmax(np.where(fullt, abs(A["th_paper_ratio"] - 1), np.nan))),
                  detail="the simulation runs hotter than the uniform estimate: the reversible "
                         "elastic power heats and cools sites strongly, and the convex τ(T) "
                         "raises the mean viscosity", digits=3),
        C.finding(f"linearisation_max{sfx}", f"{tg}Eq. 56 linearised/exact − 1 in the full-contact range: "
                  "largest |deviation|",
                  float(np.nanmax(np.where(full, abs(A["lin_over_exact"] - 1), np.nan))),
                  digits=3),
        C.finding(f"flash_over_mean_paper_min_v{sfx}", f"{tg}isothermal paper-power flash/Eq. 55 at the lowest v̄ "
                  "(full contact), smallest over H",
                  float(np.nanmin(np.nanmean(A["flash_paper_ratio"][:, 0, :], axis=-1))),
                  detail="reversible elastic power dominates the hottest site at small v̄",
                  digits=3),
        C.finding(f"partial_iso_ratio_min{sfx}", f"{tg}isothermal ΔT_mean/Eq. 55 in partial contact: "
                  "smallest mean", float(np.nanmin(np.where(~full, A["iso_paper_ratio"], np.nan))),
                  detail="the estimate parts: fewer sites dissipate", digits=3),
        C.finding(f"thermal_failed_partial{sfx}", f"{tg}thermal (paper power) excluded fraction in partial contact",
                  float(np.nanmean(np.where(~full, A["th_paper_failed"], np.nan))), digits=3),
    ]
    # a representative full-contact chain state (H = 0.7, v̄ = 1, thermal, paper power)
    z = paper.profiles(0.7, 1)[0]
    st = _solve(z, mat, 1.0, fb, False, "paper", scheme)
    states = {f"full_contact_H0.7_v1{sfx}": C.chain_state(
        z, paper.DX, st, hurst=0.7, vbar=1.0, Fbar=fb, lambda_star=LAMBDA_STAR, power="paper",
        realisation=0, scheme=scheme)} if st is not None else {}
    rows = []

    def m(a):
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(a, axis=-1)
    cf = m(A["contact_fraction"])
    cols = {n: m(A[n]) for n in ("B", "iso_paper_ratio", "th_paper_ratio", "th_paper_lo",
                                     "th_paper_hi", "th_diss_ratio", "lin_over_exact",
                                 "flash_paper_ratio", "flash_diss_ratio", "th_paper_failed")}
    for i, H in enumerate(Hs):
        for j, vb in enumerate(vbs):
            fc = bool(full[i, j].all())
            rows.append([scheme, H, vb, cf[i, j], "full" if fc else "partial", cols["B"][i, j],
                         cols["iso_paper_ratio"][i, j], "1 ± 1e-10" if fc else "parts",
                         cols["th_paper_ratio"][i, j],
                         f"[{cols['th_paper_lo'][i, j]:.4g}, {cols['th_paper_hi'][i, j]:.4g}]"
                         if fc and np.isfinite(cols["th_paper_lo"][i, j]) else
                         ("failed" if cols["th_paper_failed"][i, j] == 1 else "parts"),
                         cols["th_diss_ratio"][i, j], cols["lin_over_exact"][i, j],
                         cols["flash_paper_ratio"][i, j], cols["flash_diss_ratio"][i, j],
                         cols["th_paper_failed"][i, j]])
    return {"data": data, "checks": checks, "findings": findings, "rows": rows,
            "states": states, "Fbar": fb, "realisations": R, "hurst": Hs, "vbar": vbs}


def plot(result, outdir):
    plt = C.pyplot()
    fig, axs = plt.subplots(2, 3, figsize=(14, 8.2), constrained_layout=True)
    for row, scheme in enumerate(C.SCHEMES):
        d = result["data"]["ratios" + C.suffix(scheme)]
        v = d["vbar"].values
        colors = plt.cm.viridis(np.linspace(0, 0.92, d.sizes["hurst"]))
        for i, H in enumerate(d["hurst"].values):
            s = d.isel(hurst=i).mean("realisation")
            c = colors[i]
            axs[row, 0].plot(v, s["iso_paper_ratio"], "-o", color=c, ms=3, label=f"H = {H:g}")
            axs[row, 1].plot(v, s["th_paper_ratio"] - 1, "o", color=c, ms=4)
            axs[row, 1].fill_between(v, s["th_paper_lo"] - 1, s["th_paper_hi"] - 1, color=c,
                                     alpha=0.15)
            axs[row, 1].plot(v, s["lin_over_exact"] - 1, "--", color=c, lw=0.8)
            axs[row, 2].plot(v, s["flash_paper_ratio"], "-o", color=c, ms=3)
            axs[row, 2].plot(v, s["flash_diss_ratio"], ":s", color=c, ms=3)
        tg = f"[{scheme}] "
        axs[row, 0].set(xscale="log", yscale="log", xlabel="v̄", ylabel="ΔT_mean / Eq. 55",
                        title=tg + "isothermal mean / Eq. 55 (=1 in full contact)")
        axs[row, 0].legend(fontsize=7)
        axs[row, 1].set(xscale="log", xlabel="v̄", ylabel="ratio − 1",
                        title=tg + "thermal/Eq. 56 exact − 1 (band: viscosity spread)\n"
                                   "dashed: Eq. 56 linearised/exact − 1")
        axs[row, 1].set_yscale("symlog", linthresh=1e-6)
        axs[row, 2].set(xscale="log", yscale="log", xlabel="v̄", ylabel="ΔT_flash / Eq. 55",
                        title=tg + "isothermal flash / Eq. 55\n(o: paper power, s: dissipated)")
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Simulated over estimated temperatures, [paper] scheme "
             "(top) and [continuum] scheme (bottom): isothermal mean vs Eq. 55 (left), thermal "
             "mean vs Eq. 56 with the site-viscosity bracket and the linearisation error "
             "(middle), flash vs Eq. 55 (right)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
