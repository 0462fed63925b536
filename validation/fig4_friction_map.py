"""Fig. 4: friction coefficient over RMS slope, μ/∇z, over v̄ × F̄ at H = 0.7 (thermal).

The paper's Fig. 4 shows μ normalised by the RMS slope as a function of velocity and normal
force on log axes, with the viscosity adapted to each site's temperature. Here: the map sweep
(shared with Fig. 6 and the thermal-friction check), paper power model, λ* = 1e-6 W/(m K)
(Λ ≈ 0.33), mean over the usable realisations of ``μ_r/g_r`` (``g_r`` the discrete RMS slope
of realisation r), with the failed fraction shown per point.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C

NAME = "fig4_friction_map"
HURST = paper.MAP_HURST


def map_config(quick, *, isothermal=False):
    """The H = 0.7 map of Figs. 4 and 6 (thermal; :func:`mdrflash.paper.map_sweep`, at full
    scale the ``map`` of :func:`mdrflash.paper.paper_sweeps`) or its isothermal twin."""
    s = paper.QUICK_MAP if quick else {}
    return paper.map_sweep(**s, name="map_isothermal" if isothermal else "map",
                           isothermal=isothermal)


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


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    cfg = map_config(quick)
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
    data.attrs = {"hurst": HURST, "sweep": cfg.name, "sweep_config_hash": cfg.config_hash(),
                  "lambda_star": paper.LAMBDA_STAR, "T0": paper.T0}
    checks = []
    # friction rises with velocity at every force (viscous branch of Fig. 4): paired steps
    m_v, worst_v, n_v = monotone_steps(mu_g.transpose("Fbar", "vbar", "realisation"),
                                       ok.transpose("Fbar", "vbar", "realisation"), "vbar")
    checks.append(C.check(
        "mu_increases_with_vbar", "μ/∇z rises with v̄ at every F̄ (smallest paired step ratio)",
        worst_v, 1.0, worst_v > 1.0, criterion="min ratio > tol",
        detail=f"mean over realisations usable at both points of (μ/g)(v̄_k+1)/(μ/g)(v̄_k), "
               f"worst of {n_v} steps (the damper force grows with v̄ over the whole range)", digits=4,
        source=f"data/{NAME}_map.nc: mu_over_slope_mean; sweeps/{cfg.name}.nc"))
    iso = C.sweep(map_config(quick, isothermal=True), workdir=workdir, workers=workers).isel(hurst=0)
    iso_ok = C.usable(iso)
    mu_g_iso = iso["mu"] / iso["rms_slope"]
    m_f, worst_f, n_f = monotone_steps(mu_g_iso.transpose("vbar", "Fbar", "realisation"),
                                       iso_ok.transpose("vbar", "Fbar", "realisation"), "Fbar",
                                       increasing=False)
    falling = float(np.nanmean(m_f < 1.0))
    data["mu_over_slope_isothermal_mean"] = mu_g_iso.where(iso_ok).mean("realisation")
    residual = float(ds["residual"].where(ds["converged"]).max())
    checks.append(C.check(
        "thermal_self_consistency", "thermal self-consistency residual of every converged solve",
        residual, 1e-10, residual <= 1e-10, criterion="max residual <= tol",
        detail="max_i |T_i - T0 - p_i/(2 λ* dx)|/T0 (solver tolerance, not a model tolerance)",
        digits=3, source=f"sweeps/{cfg.name}.nc: residual"))
    nfail = int(C.failed(ds).sum())
    njump = int(C.jump(ds).sum())
    ntot = int(ds["converged"].size)
    findings = [
        C.finding("failed_fraction", "thermal solves excluded over the map (counted)",
                  nfail / ntot, detail=f"{nfail} of {ntot}: no self-consistent state, or the nearest one more than "
                         f"{100 * USABLE_FORCE_RTOL:g} % off the target force; see the right panel", digits=3,
                  source=f"data/{NAME}_map.nc: failed_fraction"),
        C.finding("force_jump_fraction", "flagged (thermal) force-jump states kept (within "
                  f"{100 * USABLE_FORCE_RTOL:g} % of the target force)",
                  njump / ntot, detail=f"{njump} of {ntot}; residual up to "
                  f"{float(data['max_abs_force_residual'].max()):.2g}", digits=3),
        C.finding("mu_falls_with_Fbar", "fraction of F̄ steps where the isothermal μ/∇z falls "
                  "(paired)", falling, digits=3,
                  detail=f"of {n_f} steps; largest paired step ratio {worst_f:.4f}: at small v̄ "
                         "and small F̄ (force jumps, few contacts) and at v̄ = 10 and small F̄ "
                         "μ/∇z can rise with load; elsewhere it falls (contact grows "
                         "sub-linearly)", source="sweeps/map_isothermal.nc"),
        C.finding("mu_over_slope_max", "largest mean μ/∇z on the map",
                  float(data["mu_over_slope_mean"].max()), digits=3),
    ]
    rows = []
    for v in data["vbar"].values:
        for f in data["Fbar"].values:
            p = data.sel(vbar=v, Fbar=f)
            rows.append([v, f, float(p["mu_over_slope_mean"]), float(p["mu_over_slope_std"]),
                         float(p["mu_over_slope_isothermal_mean"]), int(p["n_usable"]),
                         float(p["failed_fraction"]), float(p["force_jump_fraction"])])
    tables = {"map": C.table("μ/∇z at H = 0.7 (mean over usable realisations)",
                             ["vbar", "Fbar", "mu_over_slope", "std", "mu_over_slope_isothermal",
                              "n_usable", "failed_fraction", "force_jump_fraction"], rows)}
    summary = (
        "μ/∇z over v̄ × F̄ at H = 0.7 with the viscosity of every site at its own temperature "
        f"(paper power model, λ* = {paper.LAMBDA_STAR:g} W/(m K)). μ/∇z grows with velocity (the "
        "damper force) and mostly falls with load (the contact grows sub-linearly; exceptions "
        "at the smallest loads are listed below). A solve is excluded from the means, and "
        "counted per point in the right panel, when no self-consistent state exists at the "
        "target force (a grazing site whose contact status flips with its own temperature) and "
        f"the nearest state returned is more than {100 * USABLE_FORCE_RTOL:g} % off the target; "
        "flagged (thermal) force-jump states closer than that are kept.")
    return C.finish({"name": NAME, "title": "Fig. 4 — friction coefficient over RMS slope",
                     "quick": quick, "summary": summary,
                     "parameters": {"hurst": HURST, "sweep": cfg.to_dict(),
                                    "lambda_star": paper.LAMBDA_STAR},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": {"map": data}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    from matplotlib.colors import LogNorm
    d = result["data"]["map"]
    v, f = d["vbar"].values, d["Fbar"].values
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    z = d["mu_over_slope_mean"].transpose("Fbar", "vbar").values
    pc = axs[0].pcolormesh(v, f, z, shading="nearest", norm=LogNorm(np.nanmin(z), np.nanmax(z)),
                           cmap="viridis")
    cs = axs[0].contour(v, f, z, levels=np.geomspace(np.nanmin(z), np.nanmax(z), 7)[1:-1],
                        colors="w", linewidths=0.7)
    axs[0].clabel(cs, fmt="%.2g", fontsize=7)
    fig.colorbar(pc, ax=axs[0], label="μ/∇z")
    axs[0].set(xscale="log", yscale="log", xlabel="v̄ = v0 τ0/dx", ylabel="F̄ = F_N/(k h)",
               title="μ/∇z, H = 0.7, thermal (mean of usable)")
    ff = d["failed_fraction"].transpose("Fbar", "vbar").values
    pc2 = axs[1].pcolormesh(v, f, ff, shading="nearest", vmin=0, vmax=1, cmap="Reds")
    fig.colorbar(pc2, ax=axs[1], label="excluded fraction of realisations")
    fj = d["force_jump_fraction"].transpose("Fbar", "vbar").values
    for i in range(len(f)):
        for j in range(len(v)):
            if fj[i, j] > 0:
                axs[1].plot(v[j], f[i], "k.", ms=3)
    axs[1].set(xscale="log", yscale="log", xlabel="v̄", ylabel="F̄",
               title="excluded solves (dots: flagged jump states kept)")
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 4: μ/∇z over v̄ × F̄ at H = 0.7 (left) and the "
             "fraction of excluded thermal solves per point (right)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
