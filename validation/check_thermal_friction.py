"""The paper's outlook, part 1: friction with and without the thermal coupling — how much the
flash heating lowers μ.

Each realisation is solved twice at the same (v̄, F̄): isothermal (η = η0 everywhere) and
thermal (every site's viscosity at its own temperature, paper power, λ* = 1e-6 W/(m K)). The
relative change ``μ_thermal/μ_isothermal − 1`` is averaged over the realisations usable in
both (paired, so the profile-to-profile scatter cancels). Over the H = 0.7 map of Figs. 4/6
and at the headline point v̄ = 10, F̄ = 5 (own small sweep, same realisations); for both
schemes (:doc:`/model/chain` ``paper``, §8 ``continuum``).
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


def point_configs(quick, scheme="paper"):
    R = REALISATIONS[quick]
    v = (0.1, 1.0, 10.0)
    f = (0.5, 5.0, 50.0)
    sfx = C.suffix(scheme)
    return {"thermal": paper.sweep_config("friction_points" + sfx, (HURST,), v, f, R,
                                          scheme=scheme),
            "isothermal": paper.sweep_config("friction_points_isothermal" + sfx, (HURST,), v, f,
                                             R, isothermal=True, scheme=scheme)}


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


def _scheme_part(quick, scheme, workdir, workers):
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    th = C.sweep(map_config(quick, scheme=scheme), workdir=workdir,
                 workers=workers).isel(hurst=0)
    iso = C.sweep(map_config(quick, isothermal=True, scheme=scheme), workdir=workdir,
                  workers=workers).isel(hurst=0)
    mp = compare(th, iso)
    pc = point_configs(quick, scheme)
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
        C.check(f"weak_heating_limit{sfx}", f"{tg}|μ_thermal/μ_iso − 1| where ΔT_flash/T0 < {WEAK:g} "
                "(pairs converged at the target force)",
                wdev, 1e-3, wdev <= 1e-3, criterion="max <= tol",
                detail="no heating, no change: the coupling must vanish smoothly "
                       "(Eq. 28: Δη/η ≈ −(Ũ − 1) ΔT/T0 < 1e-3)", digits=3,
                source=f"data/{NAME}_map{sfx}.nc: mu_change"),
        C.check(f"heating_lowers_mu{sfx}", f"{tg}μ drop at v̄ = {POINT[0]:g}, F̄ = {POINT[1]:g} in units "
                "of its standard error", float(-p["mu_change"] / p["mu_change_se"]), 2.0,
                bool(-p["mu_change"] / p["mu_change_se"] >= 2.0), criterion="drop/s.e. >= tol",
                detail="hotter sites are less viscous (less damper force): the drop must be "
                       "resolved by the paired realisations", digits=3,
                source=f"data/{NAME}_points{sfx}.nc: mu_change, mu_change_se"),
    ]
    findings = [
        C.finding(f"mu_drop_headline{sfx}", f"{tg}μ drop from flash heating at v̄ = {POINT[0]:g}, "
                  f"F̄ = {POINT[1]:g} (H = 0.7)", -100 * float(p["mu_change"]), unit="%",
                  detail=f"± {100 * float(p['mu_change_se']):.2g} % (standard error), paired over "
                         f"{int(p['n_paired'])} of {R} realisations usable in both solves; "
                         f"μ_iso = {float(p['iso_mu']):.4g}, μ_thermal = "
                         f"{float(p['thermal_mu']):.4g}; ΔT_flash lowered by "
                         f"{-100 * float(p['flash_change']):.3g} %", digits=3, headline=True,
                  source=f"data/{NAME}_points{sfx}.nc: mu_change at vbar=10, Fbar=5"),
        C.finding(f"mu_drop_max{sfx}", f"{tg}largest μ drop over the map",
                  -100 * float(drop_ok.min()), unit="%", digits=3,
                  source=f"data/{NAME}_map{sfx}.nc: mu_change"),
        C.finding(f"mu_rise_max{sfx}", f"{tg}largest μ rise over the map (paired mean)", 100 * worst_up,
                  unit="%", detail="tiny rises where heating is weak: the thermal state has "
                  "slightly faster relaxation and a shifted contact set", digits=3),
        C.finding(f"failed_at_point{sfx}", f"{tg}thermal solves excluded at v̄ = {POINT[0]:g}, "
                  f"F̄ = {POINT[1]:g}", float(p["failed_fraction"]), digits=3,
                  detail="the pairing leaves them out; the drop of the hottest realisations "
                         "(excluded most) is not represented"),
    ]
    rows = [[scheme, float(v), float(f), float(pt["iso_mu"].sel(vbar=v, Fbar=f)),
             float(pt["thermal_mu"].sel(vbar=v, Fbar=f)),
             100 * float(pt["mu_change"].sel(vbar=v, Fbar=f)),
             100 * float(pt["mu_change_se"].sel(vbar=v, Fbar=f)),
             float(pt["iso_flash"].sel(vbar=v, Fbar=f)),
             int(pt["n_paired"].sel(vbar=v, Fbar=f)),
             float(pt["failed_fraction"].sel(vbar=v, Fbar=f))]
            for v in pt["vbar"].values for f in pt["Fbar"].values]
    return {"checks": checks, "findings": findings, "rows": rows, "map": mp, "points": pt,
            "p": p, "configs": pc}


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    parts = {s: _scheme_part(quick, s, workdir, workers) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    tab = C.table("μ with and without the thermal coupling per scheme (H = 0.7, paired means)",
                  ["scheme", "vbar", "Fbar", "mu_isothermal", "mu_thermal", "change_percent",
                   "change_se_percent", "flash_isothermal_over_T0", "n_paired",
                   "thermal_failed_fraction"], parts["paper"]["rows"] + parts["continuum"]["rows"])
    pp, pcn = parts["paper"]["p"], parts["continuum"]["p"]
    summary = (
        f"The thermal coupling lowers μ at v̄ = {POINT[0]:g}, F̄ = {POINT[1]:g} (H = 0.7, "
        f"λ* = {paper.LAMBDA_STAR:g} W/(m K)) by [paper] {-100 * float(pp['mu_change']):.3g} % "
        f"({int(pp['n_paired'])} realisations paired) and [continuum] "
        f"{-100 * float(pcn['mu_change']):.3g} % ({int(pcn['n_paired'])} paired); below "
        f"ΔT_flash/T0 = {WEAK:g} it stays below 0.1 % in both schemes (checked). The comparison "
        "pairs each realisation's thermal and isothermal solves; thermal solves without a state "
        "near the target are left out and counted, so for the paper scheme the drop at the "
        "hottest points is that of the realisations kept (the continuum keeps every "
        "realisation).")
    return C.finish({"name": NAME, "title": "Outlook 1 — friction with and without the thermal "
                     "coupling", "quick": quick, "summary": summary,
                     "parameters": {"map": map_config(quick).to_dict(),
                                    "points": {f"{s}:{k}": c.to_dict() for s in C.SCHEMES
                                               for k, c in parts[s]["configs"].items()},
                                    "point": POINT, "schemes": list(C.SCHEMES)},
                     "checks": checks, "findings": findings, "tables": {"points": tab},
                     "data": {"map": parts["paper"]["map"], "points": parts["paper"]["points"],
                              "map_continuum": parts["continuum"]["map"],
                              "points_continuum": parts["continuum"]["points"]}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import SymLogNorm
    fig, axs = plt.subplots(2, 2, figsize=(11, 8.4), constrained_layout=True)
    for row, scheme in enumerate(C.SCHEMES):
        d = result["data"]["map" + C.suffix(scheme)]
        v, f = d["vbar"].values, d["Fbar"].values
        z = 100 * d["mu_change"].transpose("Fbar", "vbar").values
        lim = max(np.nanmax(np.abs(z)), 1e-3)
        pc = axs[row, 0].pcolormesh(v, f, z, shading="nearest", cmap="RdBu",
                                    norm=SymLogNorm(linthresh=1e-2, vmin=-lim, vmax=lim))
        fig.colorbar(pc, ax=axs[row, 0], label="μ_thermal/μ_isothermal − 1 [%]")
        axs[row, 0].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
                        title=f"[{scheme}] change of μ by flash heating, H = 0.7")
        C.same_limits(axs[row, 0], v, f)
        pt = result["data"]["points" + C.suffix(scheme)]
        for fb, c in zip(pt["Fbar"].values, ("tab:blue", "tab:green", "tab:red")):
            s = pt.sel(Fbar=fb)
            axs[row, 1].errorbar(s["vbar"], -100 * s["mu_change"], yerr=200 * s["mu_change_se"],
                                 fmt="o-", color=c, capsize=3, label=f"F̄ = {fb:g}")
        axs[row, 1].set(xscale="log", xlabel="v̄", ylabel="μ drop [%]",
                        title=f"[{scheme}] μ drop (paired, ± 2 s.e.)")
        axs[row, 1].set_yscale("symlog", linthresh=0.01)
        axs[row, 1].legend(fontsize=8)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "How much flash heating lowers friction, [paper] scheme "
             "(top) and [continuum] scheme (bottom): relative change of μ over the H = 0.7 map "
             "(left) and at selected points (right)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
