"""Fig. 4: friction coefficient over RMS slope, μ/∇z, over v̄ × F̄ at H = 0.7 (thermal).

The paper's Fig. 4 shows μ normalised by the RMS slope as a function of velocity and normal
force on log axes, with the viscosity adapted to each site's temperature. Here: the map sweep
(shared with Fig. 6 and the thermal-friction check), paper power model, λ* = 1e-6 W/(m K)
(Λ ≈ 0.33), mean over the usable realisations of ``μ_r/g_r`` (``g_r`` the discrete RMS slope
of realisation r), with the failed fraction shown per point; for both schemes (:doc:`/model/chain`
``paper``, the reproduction, and §8 ``continuum``), side by side, with their paired ratio.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C

NAME = "fig4_friction_map"
HURST = paper.MAP_HURST


def map_config(quick, *, isothermal=False, scheme="paper"):
    """The H = 0.7 map of Figs. 4 and 6 (thermal; :func:`mdrflash.paper.map_sweep`, at full
    scale the ``map`` of :func:`mdrflash.paper.paper_sweeps`) or its isothermal twin, for
    ``scheme`` (the continuum's sweeps are named ``..._continuum``)."""
    s = paper.QUICK_MAP if quick else {}
    return paper.map_sweep(**s, name="map_isothermal" if isothermal else "map",
                           isothermal=isothermal, scheme=scheme)


def monotone_steps(values, ok, axis_dim, *, increasing=True):
    """Paired test of monotonicity along ``axis_dim``.

    For each adjacent pair of grid points, the mean over the realisations usable at both of
    ``values[k+1]/values[k]``. Returns (ratios DataArray, worst ratio, number of pairs).
    """
    a = values.isel({axis_dim: slice(1, None)})
    b = values.isel({axis_dim: slice(None, -1)})
    okp = ok.isel({axis_dim: slice(1, None)}).values & ok.isel({axis_dim: slice(None, -1)}).values
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(okp, a.values / b.values, np.nan)
        n = okp.sum(axis=-1)
        m = np.nansum(r, axis=-1) / np.where(n > 0, n, np.nan)
    worst = np.nanmin(m) if increasing else np.nanmax(m)
    return m, float(worst), int(np.isfinite(m).sum())


def _scheme_part(quick, scheme, workdir, workers):
    """Data, checks and findings of one scheme's map (thermal and isothermal)."""
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    cfg = map_config(quick, scheme=scheme)
    ds = C.sweep(cfg, workdir=workdir, workers=workers).isel(hurst=0)
    ok = C.usable(ds)
    mu_g = ds["mu"] / ds["rms_slope"]
    stats = C.point_stats(ds)
    data = stats.assign(
        mu_over_slope_mean=mu_g.where(ok).mean("realisation"),
        mu_over_slope_std=mu_g.where(ok).std("realisation", ddof=1),
        mu_mean=ds["mu"].where(ok).mean("realisation"),
        rms_slope_mean=ds["rms_slope"].mean("realisation"))
    data["mu_over_slope_mean"].attrs = {"units": "1", "long_name": "mean over usable realisations "
                                        "of mu/g (g: discrete RMS slope of the realisation)"}
    data.attrs = {"hurst": HURST, "scheme": scheme, "sweep": cfg.name,
                  "sweep_config_hash": cfg.config_hash(), "lambda_star": paper.LAMBDA_STAR,
                  "T0": paper.T0}
    checks = []
    # friction rises with velocity at every force (viscous branch of Fig. 4): paired steps
    m_v, worst_v, n_v = monotone_steps(mu_g.transpose("Fbar", "vbar", "realisation"),
                                       ok.transpose("Fbar", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        f"mu_increases_with_vbar{sfx}", f"{tg}μ/∇z rises with v̄ at every F̄ (smallest paired "
        "step ratio)", worst_v, 1.0, worst_v > 1.0, criterion="min ratio > tol",
        detail=f"mean over realisations usable at both points of (μ/g)(v̄_k+1)/(μ/g)(v̄_k), "
               f"worst of {n_v} steps (the damper force grows with v̄ over the whole range)", digits=4,
        source=f"data/{NAME}_map{sfx}.nc: mu_over_slope_mean; sweeps/{cfg.name}.nc"))
    icfg = map_config(quick, isothermal=True, scheme=scheme)
    iso = C.sweep(icfg, workdir=workdir, workers=workers).isel(hurst=0)
    iso_ok = C.usable(iso)
    mu_g_iso = iso["mu"] / iso["rms_slope"]
    m_f, worst_f, n_f = monotone_steps(mu_g_iso.transpose("vbar", "Fbar", "realisation"),
                                       iso_ok.transpose("vbar", "Fbar", "realisation"), "Fbar",
                                       increasing=False)
    falling = float(np.nanmean(m_f < 1.0))
    data["mu_over_slope_isothermal_mean"] = mu_g_iso.where(iso_ok).mean("realisation")
    residual = float(ds["residual"].where(ds["converged"]).max())
    checks.append(C.check(
        f"thermal_self_consistency{sfx}", f"{tg}thermal self-consistency residual of every "
        "converged solve", residual, 1e-10, residual <= 1e-10, criterion="max residual <= tol",
        detail="max_i |T_i - T0 - p_i/(2 λ* dx)|/T0 (solver tolerance, not a model tolerance)",
        digits=3, source=f"sweeps/{cfg.name}.nc: residual"))
    nfail = int(C.failed(ds).sum())
    njump = int(C.jump(ds).sum())
    ntot = int(ds["converged"].size)
    findings = [
        C.finding(f"failed_fraction{sfx}", f"{tg}thermal solves excluded over the map (counted)",
                  nfail / ntot, detail=f"{nfail} of {ntot}: no self-consistent state, or the nearest one more than "
                         f"{100 * USABLE_FORCE_RTOL:g} % off the target force; see the bottom panels", digits=3,
                  source=f"data/{NAME}_map{sfx}.nc: failed_fraction"),
        C.finding(f"force_jump_fraction{sfx}", f"{tg}flagged (thermal) force-jump states kept "
                  f"(within {100 * USABLE_FORCE_RTOL:g} % of the target force)",
                  njump / ntot, detail=f"{njump} of {ntot}; residual up to "
                  f"{float(data['max_abs_force_residual'].max()):.2g}", digits=3),
        C.finding(f"mu_falls_with_Fbar{sfx}", f"{tg}fraction of F̄ steps where the isothermal "
                  "μ/∇z falls (paired)", falling, digits=3,
                  detail=f"of {n_f} steps; largest paired step ratio {worst_f:.4f}"
                  + (": at small v̄ and small F̄ (force jumps, few contacts) and at v̄ = 10 and "
                     "small F̄ μ/∇z can rise with load; elsewhere it falls (contact grows "
                     "sub-linearly)" if scheme == "paper" else ""),
                  source=f"sweeps/{icfg.name}.nc"),
        C.finding(f"mu_over_slope_max{sfx}", f"{tg}largest mean μ/∇z on the map",
                  float(data["mu_over_slope_mean"].max()), digits=3),
    ]
    return {"data": data, "checks": checks, "findings": findings, "ds": ds, "iso": iso,
            "config": cfg, "iso_config": icfg}


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    parts = {s: _scheme_part(quick, s, workdir, workers) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    # the discretisation artefact: paired ratio of the two schemes' μ, same realisations
    ratios = {}
    for kind in ("ds", "iso"):
        a, b = parts["paper"][kind], parts["continuum"][kind]
        ok = C.usable(a) & C.usable(b)
        ratios[kind], _, _ = C.paired_ratio(a["mu"], b["mu"], ok)
    data = {"map": parts["paper"]["data"], "map_continuum": parts["continuum"]["data"]}
    for d in data.values():
        d["mu_paper_over_continuum"] = ratios["ds"]
        d["mu_paper_over_continuum_isothermal"] = ratios["iso"]
    ri = ratios["iso"]
    vmin = float(ri["vbar"].min())
    findings.append(C.finding(
        "mu_paper_over_continuum_max", "μ [paper]/μ [continuum], isothermal, paired: largest "
        "over the map", float(ri.max()), digits=3,
        detail=f"at the smallest v̄ = {vmin:g}: " + ", ".join(
            f"F̄={f:.3g}: {float(ri.sel(vbar=vmin, Fbar=f)):.3f}" for f in ri["Fbar"].values)
        + "; at v̄ = 10: " + ", ".join(f"{float(x):.4f}" for x in ri.isel(vbar=-1).values)
        + " (the continuum is the dx → 0 limit of the paper scheme isothermally: see the "
          "Discretisation section)", source=f"data/{NAME}_map.nc: mu_paper_over_continuum_isothermal"))
    findings.append(C.finding(
        "mu_paper_over_continuum_thermal_max", "μ [paper]/μ [continuum], thermal, paired "
        "(realisations usable in both): largest over the map", float(ratios["ds"].max()),
        digits=3, source=f"data/{NAME}_map.nc: mu_paper_over_continuum"))
    rows = []
    for s in C.SCHEMES:
        d = data["map" + C.suffix(s)]
        for v in d["vbar"].values:
            for f in d["Fbar"].values:
                p = d.sel(vbar=v, Fbar=f)
                rows.append([s, v, f, float(p["mu_over_slope_mean"]),
                             float(p["mu_over_slope_std"]),
                             float(p["mu_over_slope_isothermal_mean"]), int(p["n_usable"]),
                             float(p["failed_fraction"]), float(p["force_jump_fraction"]),
                             float(p["mu_paper_over_continuum_isothermal"])])
    tables = {"map": C.table("μ/∇z at H = 0.7 per scheme (mean over usable realisations) and "
                             "the paired isothermal ratio μ[paper]/μ[continuum]",
                             ["scheme", "vbar", "Fbar", "mu_over_slope", "std",
                              "mu_over_slope_isothermal", "n_usable", "failed_fraction",
                              "force_jump_fraction", "mu_paper_over_continuum_isothermal"], rows)}
    fp = next(f for f in findings if f["name"] == "failed_fraction")["value"]
    fc = next(f for f in findings if f["name"] == "failed_fraction_continuum")["value"]
    summary = (
        "μ/∇z over v̄ × F̄ at H = 0.7 with the viscosity of every site at its own temperature "
        f"(paper power model, λ* = {paper.LAMBDA_STAR:g} W/(m K)), for both schemes side by "
        "side (columns: the maps share one colour scale, so the difference is seen directly; "
        "the right column is their paired ratio). μ/∇z grows with velocity (the damper force) "
        "and mostly falls with load (the contact grows sub-linearly). At small v̄ the paper "
        "scheme's friction is well above the continuum's: that excess is the site "
        "discretisation (the continuum is its dx → 0 limit; see the Discretisation section). "
        f"Excluded thermal solves: [paper] {100 * fp:.3g} %, [continuum] {100 * fc:.3g} % of "
        "the map. A solve is excluded from the means, and counted per point in the bottom "
        "panels, when no self-consistent state exists at the target force (paper scheme: a "
        "grazing site whose contact status flips with its own temperature) and the nearest "
        f"state returned is more than {100 * USABLE_FORCE_RTOL:g} % off the target; flagged "
        "(thermal) force-jump states closer than that are kept.")
    return C.finish({"name": NAME, "title": "Fig. 4 — friction coefficient over RMS slope",
                     "quick": quick, "summary": summary,
                     "parameters": {"hurst": HURST, "lambda_star": paper.LAMBDA_STAR,
                                    "sweep": parts["paper"]["config"].to_dict(),
                                    "sweeps": {s: parts[s]["config"].to_dict()
                                               for s in C.SCHEMES}},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": data}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import LogNorm
    dp, dc = result["data"]["map"], result["data"]["map_continuum"]
    v, f = dp["vbar"].values, dp["Fbar"].values
    fig, axs = plt.subplots(2, 3, figsize=(15.5, 8.6), constrained_layout=True)
    zs = [d["mu_over_slope_mean"].transpose("Fbar", "vbar").values for d in (dp, dc)]
    lo = np.nanmin([np.nanmin(z) for z in zs])
    hi = np.nanmax([np.nanmax(z) for z in zs])
    for col, (s, d, z) in enumerate(zip(C.SCHEMES, (dp, dc), zs)):
        pc = axs[0, col].pcolormesh(v, f, z, shading="nearest", norm=LogNorm(lo, hi),
                                    cmap="viridis")
        if min(z.shape) > 2:
            cs = axs[0, col].contour(v, f, z, levels=np.geomspace(lo, hi, 7)[1:-1], colors="w",
                                     linewidths=0.7)
            axs[0, col].clabel(cs, fmt="%.2g", fontsize=7)
        fig.colorbar(pc, ax=axs[0, col], label="μ/∇z")
        axs[0, col].set(xscale="log", yscale="log", xlabel="v̄ = v0 τ0/dx", ylabel="F̄ = F_N/(k h)",
                        title=f"[{s}] μ/∇z, H = 0.7, thermal (mean of usable)")
        ff = d["failed_fraction"].transpose("Fbar", "vbar").values
        pc2 = axs[1, col].pcolormesh(v, f, ff, shading="nearest", vmin=0, vmax=1, cmap="Reds")
        fig.colorbar(pc2, ax=axs[1, col], label="excluded fraction of realisations")
        fj = d["force_jump_fraction"].transpose("Fbar", "vbar").values
        for i in range(len(f)):
            for j in range(len(v)):
                if fj[i, j] > 0:
                    axs[1, col].plot(v[j], f[i], "k.", ms=3)
        axs[1, col].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
                        title=f"[{s}] excluded solves (dots: flagged jump states kept)")
    for row, key, label in ((0, "mu_paper_over_continuum", "thermal"),
                            (1, "mu_paper_over_continuum_isothermal", "isothermal")):
        r = dp[key].transpose("Fbar", "vbar").values
        top = max(float(np.nanmax(r)), 1.01)
        pc3 = axs[row, 2].pcolormesh(v, f, r, shading="nearest", cmap="magma_r",
                                     norm=LogNorm(1.0 / 1.01, top))
        fig.colorbar(pc3, ax=axs[row, 2], label="μ[paper]/μ[continuum] (paired)")
        axs[row, 2].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
                        title=f"paper/continuum μ, {label}")
    C.same_limits(axs, v, f)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 4: μ/∇z over v̄ × F̄ at H = 0.7, thermal, "
             "[paper] scheme (left column) and [continuum] scheme (middle), one colour scale; "
             "bottom: fraction of excluded thermal solves per point for each scheme; right: "
             "paired ratio μ[paper]/μ[continuum], thermal (top) and isothermal (bottom, the pure "
             "discretisation artefact)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
