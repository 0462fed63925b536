"""Fig. 6: flash temperature ΔT_flash/T0 over v̄ × F̄ at H = 0.7 (200 realisations).

Same map sweeps as Fig. 4 (thermal, paper power model, λ* = 1e-6 W/(m K), Λ ≈ 0.33), for both
schemes (:doc:`/model/chain` ``paper``, §8 ``continuum``) side by side. The
flash temperature is the hottest site of a realisation; shown is its mean over the usable
realisations. The paper reports "a rise of up to 5 %" at H = 0.7. Also: three representative
chain states (profile, deflection, site temperature) written for ParaView.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C
from .fig4_friction_map import HURST, map_config, monotone_steps

NAME = "fig6_flash_map"
#: (label, v̄, F̄) of the chain states shown and exported
STATES = (("hot_v10_F5", 10.0, 5.0), ("cool_v0.1_F0.5", 0.1, 0.5), ("loaded_v1_F50", 1.0, 50.0))
#: the paper's quoted maximum (Section 3.2: "a rise of up to 5% of the temperature")
PAPER_MAX_FLASH = 0.05


def _scheme_part(quick, scheme, workdir, workers):
    """Data, checks and findings of one scheme's flash map."""
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    cfg = map_config(quick, scheme=scheme)
    ds = C.sweep(cfg, workdir=workdir, workers=workers).isel(hurst=0)
    T0 = paper.T0
    ok = C.usable(ds)
    flash = ds["dT_flash"] / T0
    data = C.point_stats(ds).assign(
        flash_mean=flash.where(ok).mean("realisation"),
        flash_std=flash.where(ok).std("realisation", ddof=1),
        flash_max=flash.where(ok).max("realisation"),
        mean_shift_mean=(ds["dT_mean"] / T0).where(ok).mean("realisation"),
        contact_fraction_mean=ds["contact_fraction"].where(ok).mean("realisation"))
    data["flash_mean"].attrs = {"units": "1", "long_name": "mean over usable realisations of "
                                "max_i(T_i - T0)/T0"}
    data.attrs = {"hurst": HURST, "scheme": scheme, "sweep": cfg.name,
                  "sweep_config_hash": cfg.config_hash(), "lambda_star": paper.LAMBDA_STAR,
                  "T0": T0}
    fm = data["flash_mean"]
    imax = np.unravel_index(int(np.nanargmax(fm.values)), fm.shape)
    where = {d: float(fm[d].values[i]) for d, i in zip(fm.dims, imax)}
    checks = []
    # the mean flash temperature rises with velocity and with load at every point (paired)
    _, worst_v, n_v = monotone_steps(flash.transpose("Fbar", "vbar", "realisation"),
                                     ok.transpose("Fbar", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        f"flash_increases_with_vbar{sfx}", f"{tg}ΔT_flash rises with v̄ at every F̄ (smallest "
        "paired step ratio)", worst_v, 1.0, worst_v > 1.0, criterion="min ratio > tol",
        detail=f"power ∝ velocity; worst of {n_v} steps, realisations usable at both points",
        source=f"sweeps/{cfg.name}.nc: dT_flash"))
    _, worst_f, n_f = monotone_steps(flash.transpose("vbar", "Fbar", "realisation"),
                                     ok.transpose("vbar", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        f"flash_increases_with_Fbar{sfx}", f"{tg}ΔT_flash rises with F̄ at every v̄ (smallest "
        "paired step ratio)", worst_f, 1.0, worst_f > 1.0, criterion="min ratio > tol",
        detail=f"deeper indentation, larger site forces; worst of {n_f} steps",
        source=f"sweeps/{cfg.name}.nc: dT_flash"))
    hot = data["flash_mean"] >= 0.01
    R = ds.sizes["realisation"]
    nval_at = int(data["n_usable"].sel(vbar=where["vbar"], Fbar=where["Fbar"]))
    reliable = fm.where(data["failed_fraction"] <= 0.1)
    jr = np.unravel_index(int(np.nanargmax(reliable.values)), fm.shape)
    wr = {d: float(fm[d].values[i]) for d, i in zip(fm.dims, jr)}
    findings = [
        C.finding(f"flash_max{sfx}", f"{tg}largest mean ΔT_flash/T0 on the map",
                  float(np.nanmax(fm.values)),
                  detail=f"at v̄ = {where['vbar']:g}, F̄ = {where['Fbar']:g}: mean of the "
                         f"{nval_at} of {R} realisations usable there (biased if many are "
                         f"excluded: the hottest ones are); the paper: up to {PAPER_MAX_FLASH:g} "
                         "at H = 0.7",
                  digits=3, source=f"data/{NAME}_map{sfx}.nc: flash_mean"),
        C.finding(f"flash_max_reliable{sfx}", f"{tg}largest mean ΔT_flash/T0 where ≤ 10 % of "
                  "the realisations are excluded"
                  + (", refinement-converged (pointwise temperatures: the same at every dx, "
                     "the Discretisation section)" if scheme == "continuum" else
                     ", at the paper's resolution (it moves with dx: the Discretisation "
                     "section)"), float(np.nanmax(reliable.values)),
                  detail=f"at v̄ = {wr['vbar']:g}, F̄ = {wr['Fbar']:g}; the paper: up to "
                         f"{PAPER_MAX_FLASH:g} at H = 0.7", digits=3, headline=True,
                  source=f"data/{NAME}_map{sfx}.nc: flash_mean, failed_fraction"),
        C.finding(f"failed_fraction_hot{sfx}", f"{tg}excluded fraction where mean "
                  "ΔT_flash/T0 ≥ 0.01",
                  float(data["failed_fraction"].where(hot).mean()) if bool(hot.any()) else np.nan,
                  digits=3, source=f"data/{NAME}_map{sfx}.nc: failed_fraction"),
        C.finding(f"failed_fraction_cool{sfx}", f"{tg}excluded fraction where mean "
                  "ΔT_flash/T0 < 0.01",
                  float(data["failed_fraction"].where(~hot).mean()), digits=3,
                  source=f"data/{NAME}_map{sfx}.nc: failed_fraction"),
        C.finding(f"all_failed_points{sfx}", f"{tg}map points where every realisation is "
                  "excluded", int((data["n_usable"] == 0).sum()), digits=3),
    ]
    return {"data": data, "checks": checks, "findings": findings, "ds": ds, "config": cfg,
            "max": (float(np.nanmax(fm.values)), where)}


def run(quick=False, *, workdir=None, workers=None):
    import mdrflash
    t0 = time.perf_counter()
    parts = {s: _scheme_part(quick, s, workdir, workers) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    a, b = parts["paper"]["ds"], parts["continuum"]["ds"]
    ratio, _, npair = C.paired_ratio(a["dT_flash"], b["dT_flash"], C.usable(a) & C.usable(b))
    data = {"map": parts["paper"]["data"], "map_continuum": parts["continuum"]["data"]}
    for d in data.values():
        d["flash_paper_over_continuum"] = ratio
    findings.append(C.finding(
        "flash_paper_over_continuum_range", "ΔT_flash [paper]/[continuum], paired over the "
        "realisations usable in both: largest over the map", float(ratio.max()), digits=3,
        detail=f"smallest {float(ratio.min()):.3g}; at v̄ = 10: "
               + ", ".join(f"F̄={f:.3g}: {float(ratio.sel(vbar=10.0, Fbar=f)):.3f}"
                           for f in ratio["Fbar"].values if np.isfinite(ratio.sel(vbar=10.0, Fbar=f)))
               + " (the paired mean leaves out the realisations the paper scheme excludes)",
        source=f"data/{NAME}_map.nc: flash_paper_over_continuum"))
    rows = []
    for s in C.SCHEMES:
        d = data["map" + C.suffix(s)]
        rows += [[s, float(v), float(f), float(d["flash_mean"].sel(vbar=v, Fbar=f)),
                  float(d["flash_std"].sel(vbar=v, Fbar=f)),
                  float(d["mean_shift_mean"].sel(vbar=v, Fbar=f)),
                  int(d["n_usable"].sel(vbar=v, Fbar=f)),
                  float(d["failed_fraction"].sel(vbar=v, Fbar=f)),
                  float(d["flash_paper_over_continuum"].sel(vbar=v, Fbar=f))]
                 for v in d["vbar"].values for f in d["Fbar"].values]
    tables = {"map": C.table("ΔT_flash/T0 at H = 0.7 per scheme (mean over usable realisations) "
                             "and the paired ratio [paper]/[continuum]",
                             ["scheme", "vbar", "Fbar", "flash_over_T0", "std",
                              "mean_shift_over_T0", "n_usable", "failed_fraction",
                              "flash_paper_over_continuum"], rows)}
    # representative chain states: the first realisation of the map that converged there
    Z = paper.profiles(HURST, 8)
    mat = paper.material()
    states = {}
    for scheme in C.SCHEMES:
        for label, vb, fb in STATES:
            for k, z in enumerate(Z):
                r = mdrflash.slide(z, paper.DX, mat, vbar=vb, Fbar=fb, isothermal=False,
                                   scheme=scheme, strict=False)
                if r.converged:
                    break
            states[label + C.suffix(scheme)] = C.chain_state(
                z, paper.DX, r, hurst=HURST, vbar=vb, Fbar=fb, lambda_star=paper.LAMBDA_STAR,
                power="paper", realisation=k, scheme=scheme)
    (mp, wp), (mc, wc) = parts["paper"]["max"], parts["continuum"]["max"]
    nall = next(f for f in findings if f["name"] == "all_failed_points")["value"]
    nall_c = next(f for f in findings if f["name"] == "all_failed_points_continuum")["value"]
    fc_all = float(C.failed(parts["continuum"]["ds"]).mean())
    summary = (
        "Mean flash temperature ΔT_flash/T0 over v̄ × F̄ at H = 0.7 (same sweeps as Fig. 4), "
        "both schemes side by side (columns, one colour scale). The largest mean is "
        f"[paper] {mp:.3g} at v̄ = {wp['vbar']:g}, F̄ = {wp['Fbar']:g} and [continuum] {mc:.3g} "
        f"at v̄ = {wc['vbar']:g}, F̄ = {wc['Fbar']:g} (the paper: up to 5 %). With the paper "
        "scheme, where heating is strong (v̄ ≳ 3, F̄ ≳ 5) many thermal solves have no "
        "self-consistent state at the target force (a grazing site's status flips with its own "
        f"temperature) and the nearest state is far off target (> {100 * USABLE_FORCE_RTOL:g} %); "
        f"these are excluded and counted (bottom panels; {nall} point(s) with every realisation "
        "excluded), and the mean of the rest is biased there (the hottest realisations are "
        "excluded most). " + (
            "The continuum scheme has a self-consistent state in every solve of the map, so its "
            "map is complete and unbiased. " if nall_c == 0 and fc_all == 0 else
            f"The continuum scheme excludes {100 * fc_all:.3g} % of the map's solves "
            f"({nall_c} point(s) with every realisation excluded). ")
        + "With the paper power model the hottest site is often a "
        "loaded site whose power includes the reversible elastic part f·Δw/dt, not only the "
        "damper's dissipation (see the power-model check).")
    return C.finish({"name": NAME, "title": "Fig. 6 — flash temperature map", "quick": quick,
                     "summary": summary,
                     "parameters": {"hurst": HURST, "sweep": parts["paper"]["config"].to_dict(),
                                    "sweeps": {s: parts[s]["config"].to_dict()
                                               for s in C.SCHEMES},
                                    "lambda_star": paper.LAMBDA_STAR, "states": STATES},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": data, "states": states}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import LogNorm
    dp, dc = result["data"]["map"], result["data"]["map_continuum"]
    v, f = dp["vbar"].values, dp["Fbar"].values
    fig, axs = plt.subplots(2, 3, figsize=(15.5, 8.6), constrained_layout=True)
    zs = [d["flash_mean"].transpose("Fbar", "vbar").values for d in (dp, dc)]
    lo = np.nanmin([np.nanmin(z) for z in zs])
    hi = np.nanmax([np.nanmax(z) for z in zs])
    for col, (s, d, z) in enumerate(zip(C.SCHEMES, (dp, dc), zs)):
        pc = axs[0, col].pcolormesh(v, f, z, shading="nearest", norm=LogNorm(lo, hi),
                                    cmap="inferno")
        fig.colorbar(pc, ax=axs[0, col], label="ΔT_flash/T0")
        allbad = d["n_usable"].transpose("Fbar", "vbar").values == 0
        for i, j in zip(*np.nonzero(allbad)):
            axs[0, col].text(v[j], f[i], "×", ha="center", va="center", color="tab:cyan",
                             fontsize=9)
        levels = [lv for lv in (1e-4, 1e-3, 1e-2, 0.03, 0.05) if np.nanmin(z) < lv < np.nanmax(z)]
        if levels and min(z.shape) > 2:
            cs = axs[0, col].contour(v, f, z, levels=levels, colors="w", linewidths=0.7)
            axs[0, col].clabel(cs, fmt="%g", fontsize=7)
        axs[0, col].set(xscale="log", yscale="log", xlabel="v̄ = v0 τ0/dx",
                        ylabel="F̄ = F_N/(k h)",
                        title=f"[{s}] ΔT_flash/T0, H = 0.7 (×: all excluded)")
        ff = d["failed_fraction"].transpose("Fbar", "vbar").values
        pc2 = axs[1, col].pcolormesh(v, f, ff, shading="nearest", vmin=0, vmax=1, cmap="Reds")
        fig.colorbar(pc2, ax=axs[1, col], label="excluded fraction of realisations")
        axs[1, col].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
                        title=f"[{s}] excluded thermal solves")
    r = dp["flash_paper_over_continuum"].transpose("Fbar", "vbar").values
    lim = max(float(np.nanmax(np.abs(np.log10(r)))), 0.01)
    pc3 = axs[0, 2].pcolormesh(v, f, r, shading="nearest", cmap="RdBu_r",
                               norm=LogNorm(10 ** -lim, 10 ** lim))
    fig.colorbar(pc3, ax=axs[0, 2], label="ΔT_flash [paper]/[continuum] (paired)")
    axs[0, 2].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
                  title="paper/continuum flash (realisations usable in both)")
    axs[1, 2].axis("off")
    C.same_limits(axs[:, :2], v, f)
    C.same_limits(axs[0, 2], v, f)
    p1 = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    # chain states: a window around the hottest site; one row pair per scheme
    st = result["states"]
    labels = [lb for lb, _, _ in STATES]
    fig, axs = plt.subplots(4, len(labels), figsize=(4.2 * len(labels), 10.5), squeeze=False,
                            constrained_layout=True)
    for row, scheme in enumerate(C.SCHEMES):
        for k, label in enumerate(labels):
            s = st.get(label + C.suffix(scheme))
            if s is None:
                continue
            T = s["T"] - result_T0(result)
            i = int(np.nanargmax(T)) if np.isfinite(T).any() else 0
            lo, hi = max(i - 60, 0), min(i + 60, len(T))
            x = s["x"][lo:hi] * 1e6
            ax = axs[2 * row, k]
            ax.plot(x, s["indentation"][lo:hi] * 1e6, "k-", lw=1, label="rigid z + z0")
            ax.plot(x, s["w"][lo:hi] * 1e6, "r--", lw=1, label="elastomer w")
            c = s["contact"][lo:hi] > 0
            ax.plot(x[c], s["w"][lo:hi][c] * 1e6, "r.", ms=3, label="contact (vertex)")
            ax.set(ylabel="height [µm]", title=f"[{scheme}] v̄ = {s['parameters']['vbar']:g}, "
                   f"F̄ = {s['parameters']['Fbar']:g} (realisation "
                   f"{s['parameters']['realisation']})")
            ax.legend(fontsize=6)
            axs[2 * row + 1, k].plot(x, T[lo:hi] / result_T0(result), "-", color="tab:orange",
                                     lw=1)
            axs[2 * row + 1, k].axhline(0, color="0.6", lw=0.6)
            axs[2 * row + 1, k].set(xlabel="x [µm] (material moves to −x)",
                                    ylabel="(T_i − T0)/T0")
    p2 = C.save_png(fig, f"{outdir}/{NAME}_states.png", result, "chain states")
    return [{"file": str(p1), "caption": "Fig. 6: mean ΔT_flash/T0 over v̄ × F̄ at H = 0.7, "
             "[paper] scheme (left) and [continuum] scheme (middle), one colour scale; bottom: "
             "fraction of excluded thermal solves per scheme; right: paired ratio of the flash "
             "temperatures [paper]/[continuum]."},
            {"file": str(p2), "caption": "Representative chain states (first converged "
             "realisation, H = 0.7), [paper] scheme (top two rows) and [continuum] scheme (bottom "
             "two rows): 120 sites around the hottest one; rigid indentation, elastomer deflection "
             "(contact: at the site's vertex) and site temperature (paper power model: loaded "
             "sites heat, unloading ones cool)."}]


def result_T0(result):
    return paper.T0


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
