"""The paper's outlook, part 1: friction with and without the thermal coupling — how much the
flash heating lowers μ.

Each realisation is solved twice at the same (v̄, F̄): isothermal (η = η0 everywhere) and
thermal (every site's viscosity at its own temperature, paper power, λ* = 1e-6 W/(m K)). The
relative change ``μ_thermal/μ_isothermal − 1`` is averaged over the realisations usable in
both (paired, so the profile-to-profile scatter cancels). Over the H = 0.7 map of Figs. 4/6
and at the headline point v̄ = 10, F̄ = 5 (own small sweep, same realisations).
"""

import time

import numpy as np

from mdrflash import paper

from . import _common as C
from .fig4_friction_map import HURST, map_config

NAME = "check_thermal_friction"
POINT = (10.0, 5.0)  # headline (v̄, F̄)
REALISATIONS = {True: 16, False: 200}
WEAK = 1e-4  # ΔT_flash/T0 below which the thermal coupling must not change μ by > 1e-3


def point_configs(quick):
    R = REALISATIONS[quick]
    v = (0.1, 1.0, 10.0)
    f = (0.5, 5.0, 50.0)
    return {"thermal": paper.sweep_config("friction_points", (HURST,), v, f, R),
            "isothermal": paper.sweep_config("friction_points_isothermal", (HURST,), v, f, R,
                                         isothermal=True)}


def compare(th, iso):
    """Paired relative change of μ and of ΔT_flash (thermal vs isothermal) per point."""
    import xarray as xr
    ok = C.usable(th) & C.usable(iso)
    dmu, dmu_se, n = C.paired_ratio(th["mu"], iso["mu"], ok)
    dfl, _, _ = C.paired_ratio(th["dT_flash"], iso["dT_flash"], ok)
    return xr.Dataset({"mu_change": dmu - 1, "mu_change_se": dmu_se, "n_paired": n,
                       "flash_change": dfl - 1,
                       "iso_flash": (iso["dT_flash"] / paper.T0).where(ok).mean("realisation"),
                       "iso_mu": iso["mu"].where(ok).mean("realisation"),
                       "thermal_mu": th["mu"].where(ok).mean("realisation"),
                       "failed_fraction": C.failed(th).mean("realisation")})


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    th = C.sweep(map_config(quick), workdir=workdir, workers=workers).isel(hurst=0)
    iso = C.sweep(map_config(quick, isothermal=True), workdir=workdir, workers=workers).isel(hurst=0)
    mp = compare(th, iso)
    pc = point_configs(quick)
    pt = compare(C.sweep(pc["thermal"], workdir=workdir, workers=workers).isel(hurst=0),
                 C.sweep(pc["isothermal"], workdir=workdir, workers=workers).isel(hurst=0))
    p = pt.sel(vbar=POINT[0], Fbar=POINT[1])
    R = REALISATIONS[quick]
    weak = mp["iso_flash"] < WEAK
    # at the same force: pairs where both solves converged (a kept flagged jump state may sit
    # up to JUMP_RTOL off the target force, which alone changes μ by more than 1e-3)
    strict = th["converged"].astype(bool) & iso["converged"].astype(bool)
    same_force, _, _ = C.paired_ratio(th["mu"], iso["mu"], strict)
    wdev = float(abs(same_force - 1).where(weak).max())
    drop_ok = mp["mu_change"].where(mp["n_paired"] > 0)
    worst_up = float(drop_ok.max())
    checks = [
        C.check("weak_heating_limit", f"|μ_thermal/μ_iso − 1| where ΔT_flash/T0 < {WEAK:g} "
                "(pairs converged at the target force)",
                wdev, 1e-3, wdev <= 1e-3, criterion="max <= tol",
                detail="no heating, no change: the coupling must vanish smoothly "
                       "(Eq. 28: Δη/η ≈ −(Ũ − 1) ΔT/T0 < 1e-3)", digits=3,
                source=f"data/{NAME}_map.nc: mu_change"),
        C.check("heating_lowers_mu", f"μ drop at v̄ = {POINT[0]:g}, F̄ = {POINT[1]:g} in units "
                "of its standard error", float(-p["mu_change"] / p["mu_change_se"]), 2.0,
                bool(-p["mu_change"] / p["mu_change_se"] >= 2.0), criterion="drop/s.e. >= tol",
                detail="hotter sites are less viscous (less damper force): the drop must be "
                       "resolved by the paired realisations", digits=3,
                source=f"data/{NAME}_points.nc: mu_change, mu_change_se"),
    ]
    findings = [
        C.finding("mu_drop_headline", f"μ drop from flash heating at v̄ = {POINT[0]:g}, "
                  f"F̄ = {POINT[1]:g} (H = 0.7)", -100 * float(p["mu_change"]), unit="%",
                  detail=f"± {100 * float(p['mu_change_se']):.2g} % (standard error), paired over "
                         f"{int(p['n_paired'])} of {R} realisations usable in both solves; "
                         f"μ_iso = {float(p['iso_mu']):.4g}, μ_thermal = "
                         f"{float(p['thermal_mu']):.4g}; ΔT_flash lowered by "
                         f"{-100 * float(p['flash_change']):.3g} %", digits=3, headline=True,
                  source=f"data/{NAME}_points.nc: mu_change at vbar=10, Fbar=5"),
        C.finding("mu_drop_max", "largest μ drop over the map", -100 * float(drop_ok.min()),
                  unit="%", digits=3, source=f"data/{NAME}_map.nc: mu_change"),
        C.finding("mu_rise_max", "largest μ rise over the map (paired mean)", 100 * worst_up,
                  unit="%", detail="tiny rises where heating is weak: the thermal state has "
                  "slightly faster relaxation and a shifted contact set", digits=3),
        C.finding("failed_at_point", f"thermal solves excluded at v̄ = {POINT[0]:g}, "
                  f"F̄ = {POINT[1]:g}", float(p["failed_fraction"]), digits=3,
                  detail="the pairing leaves them out; the drop of the hottest realisations "
                         "(excluded most) is not represented"),
    ]
    rows = [[float(v), float(f), float(pt["iso_mu"].sel(vbar=v, Fbar=f)),
             float(pt["thermal_mu"].sel(vbar=v, Fbar=f)),
             100 * float(pt["mu_change"].sel(vbar=v, Fbar=f)),
             100 * float(pt["mu_change_se"].sel(vbar=v, Fbar=f)),
             float(pt["iso_flash"].sel(vbar=v, Fbar=f)),
             int(pt["n_paired"].sel(vbar=v, Fbar=f)),
             float(pt["failed_fraction"].sel(vbar=v, Fbar=f))]
            for v in pt["vbar"].values for f in pt["Fbar"].values]
    tab = C.table("μ with and without the thermal coupling (H = 0.7, paired means)",
                  ["vbar", "Fbar", "mu_isothermal", "mu_thermal", "change_percent",
                   "change_se_percent", "flash_isothermal_over_T0", "n_paired",
                   "thermal_failed_fraction"], rows)
    summary = (
        f"The thermal coupling lowers μ by {-100 * float(p['mu_change']):.3g} % at v̄ = "
        f"{POINT[0]:g}, F̄ = {POINT[1]:g} (H = 0.7, λ* = {paper.LAMBDA_STAR:g} W/(m K)); below "
        f"ΔT_flash/T0 = {WEAK:g} it stays below 0.1 % (checked). The comparison pairs each "
        "realisation's thermal and isothermal solves; thermal solves without a state near the "
        "target are left out and counted, so at the hottest points the drop is that of the "
        "realisations kept.")
    return C.finish({"name": NAME, "title": "Outlook 1 — friction with and without the thermal "
                     "coupling", "quick": quick, "summary": summary,
                     "parameters": {"map": map_config(quick).to_dict(),
                                    "points": {k: c.to_dict() for k, c in pc.items()},
                                    "point": POINT},
                     "checks": checks, "findings": findings, "tables": {"points": tab},
                     "data": {"map": mp, "points": pt}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import SymLogNorm
    d = result["data"]["map"]
    v, f = d["vbar"].values, d["Fbar"].values
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    z = 100 * d["mu_change"].transpose("Fbar", "vbar").values
    lim = max(np.nanmax(np.abs(z)), 1e-3)
    pc = axs[0].pcolormesh(v, f, z, shading="nearest", cmap="RdBu",
                           norm=SymLogNorm(linthresh=1e-2, vmin=-lim, vmax=lim))
    fig.colorbar(pc, ax=axs[0], label="μ_thermal/μ_isothermal − 1 [%]")
    axs[0].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
               title="change of μ by flash heating, H = 0.7")
    pt = result["data"]["points"]
    for fb, c in zip(pt["Fbar"].values, ("tab:blue", "tab:green", "tab:red")):
        s = pt.sel(Fbar=fb)
        axs[1].errorbar(s["vbar"], -100 * s["mu_change"], yerr=200 * s["mu_change_se"], fmt="o-",
                        color=c, capsize=3, label=f"F̄ = {fb:g}")
    axs[1].set(xscale="log", yscale="symlog", xlabel="v̄", ylabel="μ drop [%]",
               title="μ drop (paired, ± 2 s.e.)")
    axs[1].set_yscale("symlog", linthresh=0.01)
    axs[1].legend(fontsize=8)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "How much flash heating lowers friction: relative change "
             "of μ over the H = 0.7 map (left) and at selected points (right)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
