"""Power models: the ``paper`` and ``dissipated`` flash temperatures side by side, and the
energy-balance residual of each.

* ``paper`` (Eqs. 43-44, default): contact power ``p_i = f_i (w_i − w_{i+1})/dt`` — the
  whole rate of work on the site, including the reversible elastic part (a site being
  loaded heats, one being unloaded cools).
* ``dissipated``: contact power ``k τ_i ((w_i − w_{i+1})/dt)²`` — the damper's dissipation,
  every p_i ≥ 0.
Free sites release their elastic energy in both.

Energy residual ``(F_x v0 − Σ p_i)/(F_x v0)``: the share of the input power that the model
does not attribute to a site. In full contact both models balance exactly (the elastic
power telescopes); in partial contact neither does: the deflection of a site jumps where it
meets the profile, and that work appears in neither model's site powers.

Sweeps: H = 0.7, v̄ over [0.01, 10], F̄ ∈ {0.5, 5}, both models as an axis, thermal
(λ* = 1e-6 W/(m K)) and isothermal; the full-contact balance uses Fig. 5's sweeps. Both schemes:
the continuum scheme (:doc:`/model/continuum`) has no deflection jumps, so there the residual is an exact
identity (0 for the dissipated power, −E_free/(F_x v0) for the paper power; checked per solve
in ``check_continuum``).
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.sweep import log_grid

from . import _common as C

NAME = "check_power_models"
HURST = 0.7
FBARS = (0.5, 5.0)
N_GRID = {True: 6, False: 16}
REALISATIONS = {True: 12, False: 200}
KAPPA_MAX = 1e4  # conditioning of the telescoping sums below which rounding is < 1e-10
EPS = float(np.finfo(float).eps)


def configs(quick, scheme="paper"):
    """The thermal and isothermal sweeps of ``scheme`` (both power models as an axis)."""
    grid = log_grid(0.01, 10.0, N_GRID[quick])
    R = REALISATIONS[quick]
    sfx = C.suffix(scheme)
    return {"thermal": paper.sweep_config("power_models" + sfx, (HURST,), grid, FBARS, R,
                                          power=("paper", "dissipated"), scheme=scheme),
            "isothermal": paper.sweep_config("power_models_isothermal" + sfx, (HURST,), grid,
                                             FBARS, R, power=("paper", "dissipated"),
                                             isothermal=True, scheme=scheme)}


def full_contact_energy(quick, scheme, workdir, workers):
    """Worst absolute energy residual in full contact over Fig. 5's sweeps of ``scheme``: where well
    conditioned (κ <= KAPPA_MAX), and normalised by its rounding bound everywhere."""
    from . import fig5_mean_temperature as F5
    worst, worst_all, n_full = 0.0, 0.0, 0
    for key, c in F5.configs(quick, scheme).items():
        ds = C.sweep(c, workdir=workdir, workers=workers).isel(Fbar=0)
        full = (ds["contact_fraction"] == 1.0) & C.usable(ds)
        # conditioning of Σ f_i s_i and Σ p_i: elastic terms ~ z0/(v̄ dx g) times the viscous ones
        kappa = ds["indentation"] / (ds["vbar"] * paper.DX * ds["rms_slope"])
        er = abs(ds["energy_residual"]).where(full)
        worst = max(worst, float(er.where(kappa <= KAPPA_MAX).max()))
        worst_all = max(worst_all, float((er / (1e-10 + 1e3 * EPS * kappa)).max()))
        n_full += int(full.sum())
    return worst, worst_all, n_full


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    t0 = time.perf_counter()
    T0 = paper.T0
    cfgs = configs(quick)
    sw = {k: C.sweep(c, workdir=workdir, workers=workers).isel(hurst=0) for k, c in cfgs.items()}
    out = {}
    for key, ds in sw.items():
        ok = C.usable(ds)
        out[f"{key}_flash"] = (ds["dT_flash"] / T0).where(ok).mean("realisation")
        out[f"{key}_mean_shift"] = (ds["dT_mean"] / T0).where(ok).mean("realisation")
        er = ds["energy_residual"].where(ok)
        out[f"{key}_energy_residual_mean"] = er.mean("realisation")
        out[f"{key}_energy_residual_min"] = er.min("realisation")
        out[f"{key}_energy_residual_max"] = er.max("realisation")
        out[f"{key}_failed_fraction"] = C.failed(ds).mean("realisation")
        out[f"{key}_contact_fraction"] = ds["contact_fraction"].where(ok).mean("realisation")
    data = xr.Dataset(out)
    # full contact: Fig. 5's sweeps (both models, thermal and isothermal), both schemes
    checks = []
    for scheme in C.SCHEMES:
        worst, worst_all, n_full = full_contact_energy(quick, scheme, workdir, workers)
        checks.append(C.check(
            f"energy_full_contact{C.suffix(scheme)}", f"{C.tag(scheme)}full contact: max "
            "|energy residual| (both power models, thermal and isothermal)", worst, 1e-10,
            worst <= 1e-10 and worst_all <= 1.0,
            criterion=f"max <= tol where κ <= {KAPPA_MAX:g}, and <= 1e-10 + 1e3 ε κ everywhere",
            detail=f"{n_full} full-contact solves of Fig. 5's sweeps; κ = z0/(v̄ dx g) is the "
                   "cancellation ratio of the telescoping elastic sums (worst normalised residual "
                   f"{worst_all:.3g} of the rounding bound)", digits=3,
            source=f"sweeps/fig5_*{C.suffix(scheme)}.nc: energy_residual"))
    th = sw["thermal"]
    okt = C.usable(th)
    res_p = th["energy_residual"].sel(power="paper").where(okt.sel(power="paper"))
    res_d = th["energy_residual"].sel(power="dissipated").where(okt.sel(power="dissipated"))
    dmin = float(res_d.min())
    checks.append(C.check(
        "dissipated_residual_positive", f"{C.tag('paper')}dissipated power never exceeds the "
        "input power (min energy residual, partial contact)", dmin, 0.0, dmin >= 0.0,
        criterion="min >= tol", detail="the dampers cannot dissipate more than F_x v0",
        digits=3, source="sweeps/power_models.nc: energy_residual"))
    fp = float(data["thermal_flash"].sel(power="paper").max())
    fd = float(data["thermal_flash"].sel(power="dissipated").max())
    findings = [
        C.finding("residual_paper_mean", "energy residual, paper power: mean over the sweep",
                  float(res_p.mean()), detail=f"range [{float(res_p.min()):.3g}, "
                  f"{float(res_p.max()):.3g}] over realisations (either sign)", digits=3,
                  headline=True, source=f"data/{NAME}_curves.nc: thermal_energy_residual_mean"),
        C.finding("residual_dissipated_mean", "energy residual, dissipated power: mean over "
                  "the sweep", float(res_d.mean()), detail=f"range [{float(res_d.min()):.3g}, "
                  f"{float(res_d.max()):.3g}] (always ≥ 0)", digits=3, headline=True,
                  source=f"data/{NAME}_curves.nc: thermal_energy_residual_mean"),
        C.finding("flash_ratio_small_v", "flash paper/dissipated at the smallest v̄ (thermal)",
                  float((data["thermal_flash"].sel(power="paper")
                         / data["thermal_flash"].sel(power="dissipated")).isel(vbar=0).min()),
                  detail="reversible elastic power dominates at small v̄", digits=3),
        C.finding("flash_ratio_large_v", "flash paper/dissipated at v̄ = 10 (thermal)",
                  float((data["thermal_flash"].sel(power="paper")
                         / data["thermal_flash"].sel(power="dissipated")).isel(vbar=-1).min()),
                  digits=3),
        C.finding("flash_max_paper", "largest mean ΔT_flash/T0, paper power", fp, digits=3),
        C.finding("flash_max_dissipated", "largest mean ΔT_flash/T0, dissipated power", fd,
                  digits=3),
    ]
    for f in findings:
        f["label"] = C.tag("paper") + f["label"]
    # the continuum scheme: the same sweeps; its residuals are exact identities (§8)
    ccfg = configs(quick, "continuum")
    csw = {k: C.sweep(c, workdir=workdir, workers=workers).isel(hurst=0) for k, c in ccfg.items()}
    cth = csw["thermal"]
    cok = C.usable(cth)
    v0 = cth["vbar"] * paper.DX / (paper.VISCOSITY / paper.SHEAR_MODULUS)
    efree = (cth["released_power"] / (cth["tangential_force"] * v0)).where(cok)
    cres_p = cth["energy_residual"].sel(power="paper").where(cok.sel(power="paper"))
    cres_d = cth["energy_residual"].sel(power="dissipated").where(cok.sel(power="dissipated"))
    for key, ds in csw.items():
        ok = C.usable(ds)
        out[f"continuum_{key}_flash"] = (ds["dT_flash"] / T0).where(ok).mean("realisation")
        out[f"continuum_{key}_energy_residual_mean"] = ds["energy_residual"].where(ok).mean("realisation")
        out[f"continuum_{key}_failed_fraction"] = C.failed(ds).mean("realisation")
    data = xr.Dataset(out)
    data.attrs = {"hurst": HURST, "lambda_star": paper.LAMBDA_STAR, "T0": T0,
                  "schemes": "variables without a prefix: paper scheme; continuum_*: continuum"}
    ef = efree.sel(power="paper")
    pt = ef.sel(vbar=1.0, Fbar=5.0, method="nearest")
    findings += [
        C.finding("residual_paper_mean_continuum", f"{C.tag('continuum')}energy residual, paper "
                  "power: mean over the sweep", float(cres_p.mean()),
                  detail=f"range [{float(cres_p.min()):.3g}, {float(cres_p.max()):.3g}]; it is "
                         "exactly −E_free/(F_x v0) (:doc:`/model/continuum`: the paper power counts the "
                         "elastic energy stored in a contact where it is stored and again where "
                         "it is released; checked in check_continuum)", digits=3,
                  source=f"sweeps/{ccfg['thermal'].name}.nc: energy_residual"),
        C.finding("released_over_work_continuum", f"{C.tag('continuum')}E_free/(F_x v0) near "
                  f"v̄ = 1, F̄ = 5 (mean over realisations)",
                  float(pt.mean("realisation")), digits=3,
                  detail=f"at v̄ = {float(pt['vbar']):.3g}; :doc:`/model/continuum` quotes Σp = 1.10 F_x v0 "
                         "at H = 0.7, v̄ = 1, F̄ = 5 (one realisation, independent "
                         "implementation); over the sweep E_free/(F_x v0) ranges over "
                         f"[{float(ef.min()):.3g}, {float(ef.max()):.3g}]",
                  source=f"sweeps/{ccfg['thermal'].name}.nc: released_power"),
        C.finding("residual_dissipated_max_continuum", f"{C.tag('continuum')}energy residual, "
                  "dissipated power: max |·| over the sweep", float(abs(cres_d).max()),
                  detail="the dampers dissipate exactly F_x v0 (checked per solve in "
                         "check_continuum); the paper scheme's positive residual is the work "
                         "lost where a site's deflection jumps at a contact edge, which the "
                         "continuum does not have", digits=3),
        C.finding("flash_max_paper_continuum", f"{C.tag('continuum')}largest mean ΔT_flash/T0, "
                  "paper power", float(data["continuum_thermal_flash"].sel(power="paper").max()),
                  digits=3),
        C.finding("flash_max_dissipated_continuum", f"{C.tag('continuum')}largest mean "
                  "ΔT_flash/T0, dissipated power",
                  float(data["continuum_thermal_flash"].sel(power="dissipated").max()), digits=3),
    ]
    rows = []
    for scheme, pre in (("paper", ""), ("continuum", "continuum_")):
        for f in FBARS:
            for v in data["vbar"].values:
                x = data.sel(vbar=v, Fbar=f)
                rows.append([scheme, v, f, float(x[f"{pre}thermal_flash"].sel(power="paper")),
                             float(x[f"{pre}thermal_flash"].sel(power="dissipated")),
                             float(x[f"{pre}isothermal_flash"].sel(power="paper")),
                             float(x[f"{pre}isothermal_flash"].sel(power="dissipated")),
                             float(x[f"{pre}thermal_energy_residual_mean"].sel(power="paper")),
                             float(x[f"{pre}thermal_energy_residual_mean"].sel(power="dissipated")),
                             float(x[f"{pre}thermal_failed_fraction"].sel(power="paper")),
                             float(x[f"{pre}thermal_failed_fraction"].sel(power="dissipated"))])
    tab = C.table("Flash temperatures and energy residuals of the two power models per scheme "
                  "(H = 0.7, means over usable realisations)",
                  ["scheme", "vbar", "Fbar", "flash_paper", "flash_dissipated",
                   "flash_paper_isothermal", "flash_dissipated_isothermal",
                   "energy_residual_paper", "energy_residual_dissipated", "failed_paper",
                   "failed_dissipated"], rows)
    summary = (
        "The paper and dissipated flash temperatures at H = 0.7 side by side, for both schemes. "
        "At small v̄ the paper model's hottest site is a loaded site heated by reversible elastic "
        f"power, {findings[2]['value']:.3g}× the dissipated flash ([paper] scheme); at v̄ = 10 "
        f"the ratio is {findings[3]['value']:.3g}. [paper] scheme: both models balance energy "
        "exactly in full contact (checked to rounding); in partial contact the paper model's "
        "residual takes either sign, the dissipated model's is always positive (the dampers "
        "dissipate less than F_x v0; the remainder is lost where a site's deflection jumps at a "
        "contact edge), and the thermal solve is excluded more often with the paper model (its "
        "local cooling creates grazing sites without a consistent state). [continuum] scheme: "
        "no deflection jumps, so the dissipated power balances F_x v0 exactly in every state and "
        "the paper power exceeds it by exactly the released elastic power E_free (the check "
        "'dissipated residual ≥ 0' of the paper scheme does not apply: the residual is zero to "
        "rounding, of either sign; both identities are checked per solve in check_continuum).")
    return C.finish({"name": NAME, "title": "Power models: paper vs dissipated", "quick": quick,
                     "summary": summary,
                     "parameters": {f"{sch}:{k}": c.to_dict()
                                    for sch, cs in (("paper", cfgs), ("continuum", ccfg))
                                    for k, c in cs.items()},
                     "checks": checks, "findings": findings, "tables": {"power_models": tab},
                     "data": {"curves": data}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    d = result["data"]["curves"]
    v = d["vbar"].values
    fig, axs = plt.subplots(1, 3, figsize=(15.5, 4.4), constrained_layout=True)
    for f, c in zip(FBARS, ("tab:blue", "tab:red")):
        s = d.sel(Fbar=f)
        for power, mk in (("paper", "o-"), ("dissipated", "s--")):
            axs[0].plot(v, s["thermal_flash"].sel(power=power), mk, color=c, ms=4,
                        label=f"[paper] {power} power, F̄ = {f:g}")
            axs[0].plot(v, s["continuum_thermal_flash"].sel(power=power), "x", color=c, ms=6)
            y = s["thermal_energy_residual_mean"].sel(power=power)
            lo = s["thermal_energy_residual_min"].sel(power=power)
            hi = s["thermal_energy_residual_max"].sel(power=power)
            axs[1].plot(v, y, mk, color=c, ms=4, label=f"{power} power, F̄ = {f:g}")
            axs[1].fill_between(v, lo, hi, color=c, alpha=0.08)
            axs[2].plot(v, s["continuum_thermal_energy_residual_mean"].sel(power=power), mk,
                        color=c, ms=4, label=f"{power} power, F̄ = {f:g}")
    axs[0].plot([], [], "kx", ms=6, label="[continuum] (either power)")
    axs[0].set(xscale="log", yscale="log", xlabel="v̄", ylabel="ΔT_flash/T0",
               title="flash temperature, H = 0.7 (thermal)")
    axs[0].legend(fontsize=6)
    for ax, sch in ((axs[1], "paper"), (axs[2], "continuum")):
        ax.axhline(0, color="k", lw=0.6)
        ax.set(xscale="log", xlabel="v̄", ylabel="(F_x v0 − Σ p)/(F_x v0)",
               title=f"[{sch}] energy residual" + (": mean, band = realisation range"
                                                   if sch == "paper" else
                                                   ": mean (paper power: −E_free/(F_x v0))"))
        ax.legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Paper vs dissipated power model at H = 0.7: flash "
             "temperature of both schemes (left; crosses: [continuum]) and energy-balance "
             "residual of the [paper] scheme (middle) and the [continuum] scheme (right: zero "
             "for the dissipated power, −E_free/(F_x v0) for the paper power)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
