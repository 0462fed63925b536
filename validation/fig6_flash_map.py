"""Fig. 6: flash temperature ΔT_flash/T0 over v̄ × F̄ at H = 0.7 (200 realisations).

Same map sweep as Fig. 4 (thermal, paper power model, λ* = 1e-6 W/(m K), Λ ≈ 0.33). The
flash temperature is the hottest site of a realisation; shown is its mean over the usable
realisations. The paper reports "a rise of up to 5 %" at H = 0.7. Also: three representative
chain states (profile, deflection, site temperature) written for ParaView.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C
from .fig4_friction_map import HURST, map_config

NAME = "fig6_flash_map"
#: (label, v̄, F̄) of the chain states shown and exported
STATES = (("hot_v10_F5", 10.0, 5.0), ("cool_v0.1_F0.5", 0.1, 0.5), ("loaded_v1_F50", 1.0, 50.0))
#: the paper's quoted maximum (Section 3.2: "a rise of up to 5% of the temperature")
PAPER_MAX_FLASH = 0.05


def run(quick=False, *, workdir=None, workers=None):
    import mdrflash
    t0 = time.perf_counter()
    cfg = map_config(quick)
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
    data.attrs = {"hurst": HURST, "sweep": cfg.name, "sweep_config_hash": cfg.config_hash(),
                  "lambda_star": paper.LAMBDA_STAR, "T0": T0}
    fm = data["flash_mean"]
    imax = np.unravel_index(int(np.nanargmax(fm.values)), fm.shape)
    where = {d: float(fm[d].values[i]) for d, i in zip(fm.dims, imax)}
    checks = []
    # the mean flash temperature rises with velocity and with load at every point (paired)
    from .fig4_friction_map import monotone_steps
    _, worst_v, n_v = monotone_steps(flash.transpose("Fbar", "vbar", "realisation"),
                                     ok.transpose("Fbar", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        "flash_increases_with_vbar", "ΔT_flash rises with v̄ at every F̄ (smallest paired step "
        "ratio)", worst_v, 1.0, worst_v > 1.0, criterion="min ratio > tol",
        detail=f"power ∝ velocity; worst of {n_v} steps, realisations usable at both points",
        source=f"sweeps/{cfg.name}.nc: dT_flash"))
    _, worst_f, n_f = monotone_steps(flash.transpose("vbar", "Fbar", "realisation"),
                                     ok.transpose("vbar", "Fbar", "realisation"), "Fbar")
    checks.append(C.check(
        "flash_increases_with_Fbar", "ΔT_flash rises with F̄ at every v̄ (smallest paired step "
        "ratio)", worst_f, 1.0, worst_f > 1.0, criterion="min ratio > tol",
        detail=f"deeper indentation, larger site forces; worst of {n_f} steps",
        source=f"sweeps/{cfg.name}.nc: dT_flash"))
    hot = data["flash_mean"] >= 0.01
    R = ds.sizes["realisation"]
    nval_at = int(data["n_usable"].sel(vbar=where["vbar"], Fbar=where["Fbar"]))
    reliable = fm.where(data["failed_fraction"] <= 0.1)
    jr = np.unravel_index(int(np.nanargmax(reliable.values)), fm.shape)
    wr = {d: float(fm[d].values[i]) for d, i in zip(fm.dims, jr)}
    findings = [
        C.finding("flash_max", "largest mean ΔT_flash/T0 on the map", float(np.nanmax(fm.values)),
                  detail=f"at v̄ = {where['vbar']:g}, F̄ = {where['Fbar']:g}: mean of the "
                         f"{nval_at} of {R} realisations usable there (biased if many are "
                         f"excluded: the hottest ones are); the paper: up to {PAPER_MAX_FLASH:g} "
                         "at H = 0.7",
                  digits=3, source=f"data/{NAME}_map.nc: flash_mean"),
        C.finding("flash_max_reliable", "largest mean ΔT_flash/T0 where ≤ 10 % of the "
                  "realisations are excluded", float(np.nanmax(reliable.values)),
                  detail=f"at v̄ = {wr['vbar']:g}, F̄ = {wr['Fbar']:g}; the paper: up to "
                         f"{PAPER_MAX_FLASH:g} at H = 0.7", digits=3, headline=True,
                  source=f"data/{NAME}_map.nc: flash_mean, failed_fraction"),
        C.finding("failed_fraction_hot", "excluded fraction where mean ΔT_flash/T0 ≥ 0.01",
                  float(data["failed_fraction"].where(hot).mean()) if bool(hot.any()) else np.nan,
                  digits=3, source=f"data/{NAME}_map.nc: failed_fraction"),
        C.finding("failed_fraction_cool", "excluded fraction where mean ΔT_flash/T0 < 0.01",
                  float(data["failed_fraction"].where(~hot).mean()), digits=3,
                  source=f"data/{NAME}_map.nc: failed_fraction"),
        C.finding("all_failed_points", "map points where every realisation is excluded",
                  int((data["n_usable"] == 0).sum()), digits=3),
    ]
    rows = [[float(v), float(f), float(data["flash_mean"].sel(vbar=v, Fbar=f)),
             float(data["flash_std"].sel(vbar=v, Fbar=f)),
             float(data["mean_shift_mean"].sel(vbar=v, Fbar=f)),
             int(data["n_usable"].sel(vbar=v, Fbar=f)),
             float(data["failed_fraction"].sel(vbar=v, Fbar=f))]
            for v in data["vbar"].values for f in data["Fbar"].values]
    tables = {"map": C.table("ΔT_flash/T0 at H = 0.7 (mean over usable realisations)",
                             ["vbar", "Fbar", "flash_over_T0", "std", "mean_shift_over_T0",
                              "n_usable", "failed_fraction"], rows)}
    # representative chain states: the first realisation of the map that converged there
    Z = paper.profiles(HURST, 8)
    mat = paper.material()
    states = {}
    for label, vb, fb in STATES:
        for k, z in enumerate(Z):
            r = mdrflash.slide(z, paper.DX, mat, vbar=vb, Fbar=fb, isothermal=False,
                               strict=False)
            if r.converged:
                break
        states[label] = C.chain_state(z, paper.DX, r, hurst=HURST, vbar=vb, Fbar=fb,
                                      lambda_star=paper.LAMBDA_STAR, power="paper", realisation=k)
    summary = (
        "Mean flash temperature ΔT_flash/T0 over v̄ × F̄ at H = 0.7 (same sweep as Fig. 4). "
        f"The largest mean is {np.nanmax(fm.values):.3g} at v̄ = {where['vbar']:g}, "
        f"F̄ = {where['Fbar']:g} (the paper: up to 5 %). Where heating is strong (v̄ ≳ 3, "
        "F̄ ≳ 5) many thermal solves have no self-consistent state at the target force (a "
        "grazing site's status flips with its own temperature) and the nearest state is far "
        f"off target (> {100 * USABLE_FORCE_RTOL:g} %); these are excluded and counted (right panel), "
        "and the mean of the rest is biased there (the hottest realisations are excluded most). With the "
        "paper power model the hottest site is often a loaded site whose power includes the "
        "reversible elastic part f·Δw/dt, not only the damper's dissipation (see the power-model "
        "check).")
    return C.finish({"name": NAME, "title": "Fig. 6 — flash temperature map", "quick": quick,
                     "summary": summary,
                     "parameters": {"hurst": HURST, "sweep": cfg.to_dict(),
                                    "lambda_star": paper.LAMBDA_STAR, "states": STATES},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": {"map": data}, "states": states}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import LogNorm
    d = result["data"]["map"]
    v, f = d["vbar"].values, d["Fbar"].values
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    z = d["flash_mean"].transpose("Fbar", "vbar").values
    pc = axs[0].pcolormesh(v, f, z, shading="nearest", norm=LogNorm(np.nanmin(z), np.nanmax(z)),
                           cmap="inferno")
    fig.colorbar(pc, ax=axs[0], label="ΔT_flash/T0")
    allbad = d["n_usable"].transpose("Fbar", "vbar").values == 0
    for i, j in zip(*np.nonzero(allbad)):
        axs[0].text(v[j], f[i], "×", ha="center", va="center", color="tab:cyan", fontsize=9)
    levels = [lv for lv in (1e-4, 1e-3, 1e-2, 0.03, 0.05) if np.nanmin(z) < lv < np.nanmax(z)]
    if levels and min(z.shape) > 2:
        cs = axs[0].contour(v, f, z, levels=levels, colors="w", linewidths=0.7)
        axs[0].clabel(cs, fmt="%g", fontsize=7)
    axs[0].set(xscale="log", yscale="log", xlabel="v̄ = v0 τ0/dx", ylabel="F̄ = F_N/(k h)",
               title="ΔT_flash/T0, H = 0.7 (× : every realisation excluded)")
    ff = d["failed_fraction"].transpose("Fbar", "vbar").values
    pc2 = axs[1].pcolormesh(v, f, ff, shading="nearest", vmin=0, vmax=1, cmap="Reds")
    fig.colorbar(pc2, ax=axs[1], label="excluded fraction of realisations")
    axs[1].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
               title="excluded thermal solves")
    p1 = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    # chain states: a window around the hottest site
    st = result["states"]
    fig, axs = plt.subplots(2, len(st), figsize=(4.2 * len(st), 5.6), sharex=False,
                            constrained_layout=True)
    for k, (label, s) in enumerate(st.items()):
        T = s["T"] - result_T0(result)
        i = int(np.nanargmax(T)) if np.isfinite(T).any() else 0
        lo, hi = max(i - 60, 0), min(i + 60, len(T))
        x = s["x"][lo:hi] * 1e6
        ax = axs[0, k]
        ax.plot(x, s["indentation"][lo:hi] * 1e6, "k-", lw=1, label="rigid z + z0")
        ax.plot(x, s["w"][lo:hi] * 1e6, "r--", lw=1, label="elastomer w")
        c = s["contact"][lo:hi] > 0
        ax.plot(x[c], s["w"][lo:hi][c] * 1e6, "r.", ms=3, label="contact")
        ax.set(ylabel="height [µm]", title=f"v̄ = {s['parameters']['vbar']:g}, "
               f"F̄ = {s['parameters']['Fbar']:g} (realisation {s['parameters']['realisation']})")
        ax.legend(fontsize=7)
        axs[1, k].plot(x, T[lo:hi] / result_T0(result), "-", color="tab:orange", lw=1)
        axs[1, k].axhline(0, color="0.6", lw=0.6)
        axs[1, k].set(xlabel="x [µm] (material moves to −x)", ylabel="(T_i − T0)/T0")
    p2 = C.save_png(fig, f"{outdir}/{NAME}_states.png", result, "chain states")
    return [{"file": str(p1), "caption": "Fig. 6: mean ΔT_flash/T0 over v̄ × F̄ at H = 0.7 "
             "(left) and the fraction of excluded thermal solves (right)."},
            {"file": str(p2), "caption": "Representative chain states (first converged realisation, H = 0.7): "
             "120 sites around the hottest one; rigid indentation, elastomer deflection and "
             "site temperature (paper power model: loaded sites heat, unloading ones cool)."}]


def result_T0(result):
    return paper.T0


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
