"""Fig. 5: mean temperature shift ΔT_mean/T0 vs v̄ for several H at high force.

Set-up: the paper's surface and material, F̄ high enough that every realisation is in full
contact at the smallest v̄ (checked with ``analytic.full_contact_min_force``), and
λ* = 1e-4 W/(m K) (Λ ≈ 3.3e-3), so that B = ΔT_mean/T0 of Eq. 55 spans ~1e-8 … 1 over the
velocity range while the full-contact range stays weakly heated (B ≲ 0.01, where Eq. 56 holds).

Three sweeps over H × v̄: thermal with the paper power model (the paper's set-up),
isothermal (η fixed at η0; temperatures evaluated), and thermal with the ``dissipated``
power model. Compared with the full-contact estimates: Eq. 55 (isothermal, exact in full
contact), Eq. 56 linearised and exact (uniform temperature). Fitted slopes (Eq. 57 form,
bootstrap over realisations): the v̄² range (full contact) and the partial-contact range.
"""

import math
import time

import numpy as np

from mdrflash import paper
from mdrflash.status import USABLE_FORCE_RTOL
from mdrflash.sweep import log_grid

from . import _common as C

NAME = "fig5_mean_temperature"
LAMBDA_STAR = 1e-4
HURST = {True: (-1.0, 0.0, 0.7, 2.0), False: (-1.0, -0.5, 0.0, 0.5, 0.7, 1.0, 2.0, 3.0)}
VBAR = {True: (0.01, 1000.0, 11), False: (0.01, 1000.0, 21)}
REALISATIONS = {True: 8, False: 200}
#: smallest force used; raised if a realisation needs more for full contact at the lowest v̄
FBAR_MIN = 3e4
SLOPE_TOL = 0.05


def fbar_for(quick):
    """F̄ of the sweeps (both schemes): ≥ 1.2 × the largest full-contact minimum force (Eq. 46;
    the continuum's criterion is the stricter) at the lowest v̄ over every H and realisation,
    and ≥ FBAR_MIN; rounded up to two digits."""
    from mdrflash import analytic
    k = paper.stiffness()
    vmin = VBAR[quick][0]
    need = 0.0
    for H in HURST[quick]:
        for z in paper.profiles(H, REALISATIONS[quick]):
            for scheme in C.SCHEMES:
                need = max(need, analytic.full_contact_min_force(z, k, vmin, scheme)
                           / (k * paper.RMS_HEIGHT))
    fb = max(FBAR_MIN, 1.2 * need)
    mag = 10 ** math.floor(math.log10(fb) - 1)
    return float(math.ceil(fb / mag) * mag), float(need)


def configs(quick, scheme="paper"):
    """The three sweeps of ``scheme`` (thermal paper power, isothermal paper power, thermal
    dissipated power); the continuum's are named ``..._continuum``."""
    fb, _ = fbar_for(quick)
    grid = log_grid(*VBAR[quick])
    R = REALISATIONS[quick]
    kw = dict(lambda_star=LAMBDA_STAR, scheme=scheme)
    sfx = C.suffix(scheme)
    return {"thermal": paper.sweep_config("fig5_thermal" + sfx, HURST[quick], grid, (fb,), R,
                                          **kw),
            "isothermal": paper.sweep_config("fig5_isothermal" + sfx, HURST[quick], grid, (fb,),
                                             R, isothermal=True, **kw),
            "dissipated": paper.sweep_config("fig5_dissipated" + sfx, HURST[quick], grid, (fb,),
                                             R, power="dissipated", **kw)}


def estimates(ds):
    """Eq. 55 (B per realisation) and Eq. 56 (linearised, exact) per point of a sweep."""
    import xarray as xr

    from mdrflash import analytic
    mat = paper.material(LAMBDA_STAR)
    k = mat.stiffness(paper.DX)
    tau0 = mat.relaxation_time
    v0 = ds["vbar"] * paper.DX / tau0
    B = xr.apply_ufunc(np.vectorize(lambda v, g: analytic.full_contact_B(
        k, tau0, v, g, LAMBDA_STAR, paper.DX, paper.T0)), v0, ds["rms_slope"])
    Bm = B.mean("realisation")
    lin = xr.apply_ufunc(np.vectorize(lambda b: analytic.theta_linearised(b, paper.ACTIVATION)), Bm)

    def exact(b):
        try:
            return analytic.theta_exact(b, paper.ACTIVATION)
        except Exception:  # no root below θ = 100 (far outside full contact): not plotted
            return np.nan
    ex = xr.apply_ufunc(np.vectorize(exact), Bm)
    return B, Bm, lin, ex


def _fit(x, y, xs, n_boot):
    from mdrflash.fit import fit_power_law
    if len(xs) < 3:
        return None
    return fit_power_law(x, y, xmin=min(xs), xmax=max(xs), n_boot=n_boot, seed=0,
                         nan_policy="omit")


def _scheme_part(quick, scheme, workdir, workers):
    """Curves, slopes, checks and findings of one scheme's three sweeps."""
    import xarray as xr

    from mdrflash import analytic
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    T0 = paper.T0
    cfgs = configs(quick, scheme)
    fb, need = fbar_for(quick)
    sw = {key: C.sweep(c, workdir=workdir, workers=workers).isel(Fbar=0) for key, c in cfgs.items()}
    B, Bm, lin, ex = estimates(sw["isothermal"])
    out = {"B": Bm, "theta_linearised": lin, "theta_exact": ex}
    for key, ds in sw.items():
        ok = C.usable(ds)
        st = C.point_stats(ds)
        out[f"{key}_dT_mean"] = (ds["dT_mean"] / T0).where(ok).mean("realisation")
        out[f"{key}_dT_mean_std"] = (ds["dT_mean"] / T0).where(ok).std("realisation", ddof=1)
        out[f"{key}_contact_fraction"] = ds["contact_fraction"].where(ok).mean("realisation")
        out[f"{key}_full_contact"] = ((ds["contact_fraction"] == 1.0) | ~ok).all("realisation") & (st["n_usable"] > 0)
        out[f"{key}_n_usable"] = st["n_usable"]
        out[f"{key}_failed_fraction"] = st["failed_fraction"]
    iso = sw["isothermal"]
    full_iso = iso["contact_fraction"] == 1.0
    ratio55 = iso["dT_mean"] / (B * T0)
    out["isothermal_over_eq55"] = ratio55.mean("realisation")
    out["isothermal_over_eq55_maxdev_full"] = abs(ratio55 - 1).where(full_iso).max("realisation")
    out["isothermal_minus_eq55_maxabs_full"] = abs(iso["dT_mean"] - B * T0).where(full_iso).max("realisation")
    th = sw["thermal"]
    out["thermal_over_eq56_exact"] = ((th["dT_mean"] / T0).where(C.usable(th)) / ex).mean("realisation")
    # analytic full-contact criterion (uniform τ0) against the isothermal solves
    k = paper.stiffness()
    FN = fb * k * paper.RMS_HEIGHT
    pred = np.zeros(iso["contact_fraction"].shape, dtype=bool)
    for i, H in enumerate(iso["hurst"].values):
        Z = paper.profiles(float(H), iso.sizes["realisation"])
        for j, v in enumerate(iso["vbar"].values):
            pred[i, j] = [FN >= analytic.full_contact_min_force(z, k, float(v), scheme)
                          for z in Z]
    agree = pred == full_iso.values
    out["predicted_full_contact_fraction"] = (("hurst", "vbar"), pred.mean(axis=-1))
    data = xr.Dataset(out)
    data.attrs = {"Fbar": fb, "lambda_star": LAMBDA_STAR, "T0": T0, "scheme": scheme,
                  "Lambda": analytic.thermal_group(paper.SHEAR_MODULUS, paper.RMS_HEIGHT,
                                                   LAMBDA_STAR, paper.VISCOSITY / paper.SHEAR_MODULUS, T0),
                  "sweeps": ", ".join(c.name for c in cfgs.values())}
    # ---- slopes
    n_boot = 200 if quick else 1000
    x = th["vbar"].values
    rows, fits = [], {}
    for i, H in enumerate(th["hurst"].values):
        fc = data["thermal_full_contact"].isel(hurst=i).values & (data["thermal_n_usable"].isel(hurst=i).values >= 0.9 * th.sizes["realisation"])
        xs_full = x[fc]
        # contiguous full-contact range from the lowest v̄
        if fc[0]:
            last = np.argmin(fc) - 1 if not fc.all() else len(fc) - 1
            xs_full = x[: last + 1]
        y = (th["dT_mean"] / T0).where(C.usable(th)).isel(hurst=i).values
        f_full = _fit(x, y, xs_full, n_boot)
        f_ex = _fit(x, data["theta_exact"].isel(hurst=i).values, xs_full, 0)
        part = data["isothermal_contact_fraction"].isel(hurst=i).values < 0.99
        xs_part = x[part]
        f_part = _fit(x, (iso["dT_mean"] / T0).isel(hurst=i).values, xs_part, n_boot)
        dis = sw["dissipated"]
        part_d = data["dissipated_contact_fraction"].isel(hurst=i).values < 0.99
        f_part_d = _fit(x, (dis["dT_mean"] / T0).where(C.usable(dis)).isel(hurst=i).values,
                        x[part_d], n_boot)
        crossover = float(x[fc.argmin()]) if not fc.all() else np.nan
        fail_part = float(data["thermal_failed_fraction"].isel(hurst=i).values[part].mean()) if part.any() else np.nan
        fits[float(H)] = {"full": f_full, "eq56": f_ex, "partial_iso": f_part,
                          "partial_dissipated": f_part_d}
        g = lambda f, a="exponent": getattr(f, a) if f is not None else np.nan  # noqa: E731
        rows.append([float(H), float(xs_full.max()) if len(xs_full) else np.nan, crossover,
                     g(f_full), g(f_full, "exponent_err"), g(f_ex),
                     float(Bm.isel(hurst=i).values[: len(xs_full)].max()) if len(xs_full) else np.nan,
                     g(f_part), g(f_part, "exponent_err"), g(f_part_d), fail_part])
    slopes = np.array([r[3] for r in rows])
    d56 = np.array([r[3] - r[5] for r in rows])
    eq55 = B * T0
    big = full_iso & (eq55 >= 1e-3 * T0)
    dev = float(abs(ratio55 - 1).where(big).max())
    excess = float((abs(iso["dT_mean"] - eq55) - 1e-10 * eq55).where(full_iso).max())
    checks = [
        C.check(f"full_contact_at_lowest_vbar{sfx}", f"{tg}every realisation in full contact "
                "at the lowest v̄ (isothermal)", float(full_iso.isel(vbar=0).mean()), 1.0,
                bool(full_iso.isel(vbar=0).all()), criterion="fraction == tol",
                detail=f"F̄ = {fb:g} ≥ 1.2 × max full_contact_min_force/(k h) = {1.2 * need:.4g}",
                digits=3),
        C.check(f"isothermal_eq55{sfx}", f"{tg}full contact, isothermal: max |ΔT_mean/Eq. 55 "
                "− 1| (ΔT_mean ≥ 1e-3 T0)", dev, 1e-10, dev <= 1e-10, criterion="max dev <= tol",
                detail="exact identity in full contact (the reversible elastic power sums to "
                       "zero over the ring); rounding only", digits=3, headline=(scheme == "paper"),
                source=f"sweeps/{cfgs['isothermal'].name}.nc: dT_mean vs Eq. 55 of rms_slope"),
        C.check(f"isothermal_eq55_all{sfx}", f"{tg}full contact, isothermal, every solve: max "
                "of |ΔT_mean − Eq. 55| − 1e-10·Eq. 55 [K]", excess, 1e-12, excess <= 1e-12,
                criterion="max excess <= tol [K]",
                detail="site temperatures are stored in kelvin near T0 = 300 K, so ΔT carries an "
                       "absolute rounding of ~ε·T0 = 7e-14 K; at the smallest v̄ and smooth H "
                       "ΔT_mean is ~1e-12 K and only this absolute bound applies", digits=3,
                source=f"sweeps/{cfgs['isothermal'].name}.nc"),
        C.check(f"v2_slope{sfx}", f"{tg}v̄² range: worst |slope − 2| over H (thermal, paper "
                "power)",
                float(np.nanmax(abs(slopes - 2))), SLOPE_TOL,
                bool(np.nanmax(abs(slopes - 2)) <= SLOPE_TOL and np.isfinite(slopes).all()),
                criterion="max |slope − 2| <= tol",
                detail="slopes " + ", ".join(f"H={r[0]:g}: {r[3]:.4f}±{r[4]:.1g}" for r in rows),
                digits=3, headline=(scheme == "paper"),
                source=f"data/{NAME}_slopes.csv: slope_full_thermal"),
        C.check(f"crossover_prediction{sfx}", f"{tg}isothermal full contact ⇔ F_N ≥ "
                "full_contact_min_force (all H, v̄, realisations)", float(agree.mean()), 1.0, bool(agree.all()),
                criterion="agreement == tol", detail="exact criterion of Eq. 46 at uniform τ0"
                + (" (continuum: the last segment's contact part reaches its end, "
                   "analytic.full_contact_threshold(scheme='continuum'))" if scheme != "paper" else ""),
                digits=4, source=f"data/{NAME}_curves{sfx}.nc: predicted_full_contact_fraction"),
    ]
    part = np.array([r[7] for r in rows])
    part_ok = part[np.isfinite(part)]
    part_fail = np.array([r[10] for r in rows])
    findings = [
        C.finding(f"partial_slope_range{sfx}", f"{tg}partial-contact slope of ΔT_mean "
                  "(isothermal), smallest over H", float(part_ok.min()) if part_ok.size else np.nan,
                  detail="per H: " + ", ".join(f"H={r[0]:g}: {r[7]:.2f}" for r in rows
                                               if np.isfinite(r[7]))
                  + "; the paper: 'the dependence is linear'", digits=3,
                  headline=(scheme == "paper")),
        C.finding(f"v2_slope_vs_eq56{sfx}", f"{tg}v̄² range: worst |slope − slope of Eq. 56 "
                  "exact| over H",
                  float(np.nanmax(abs(d56))), digits=3,
                  detail="Eq. 56 (uniform temperature) gives the softening of the slope below 2 "
                         "as B grows; the remainder is the site-to-site viscosity spread (the "
                         "ratio itself is checked against its spread bracket in "
                         "check_full_contact)", source=f"data/{NAME}_slopes.csv"),
        C.finding(f"partial_slope_max{sfx}", f"{tg}partial-contact slope (isothermal), largest "
                  "over H",
                  float(part_ok.max()) if part_ok.size else np.nan, digits=3),
        C.finding(f"thermal_failed_partial{sfx}", f"{tg}thermal (paper power) excluded fraction "
                  "in partial contact at this force", float(np.nanmean(part_fail)), digits=3,
                  detail="no self-consistent state within "
                         f"{100 * USABLE_FORCE_RTOL:g} % of the target force"
                  + (": the reversible elastic power (∝ z0, large at this force) cools "
                     "unloading sites, so a grazing site is hotter free than in contact and has "
                     "no consistent state; the dissipated model (all p ≥ 0) converges there"
                     if scheme == "paper" else
                     ": the continuum's site equations are continuous in T (:doc:`/model/continuum`); what "
                     "fails here fails at extreme heating (see check_continuum)"),
                  headline=False),
    ]
    for r in rows:
        r.insert(0, scheme)
    excluded = {key: int(C.failed(ds).sum()) for key, ds in sw.items()}
    return {"data": data, "checks": checks, "findings": findings, "rows": rows, "fits": fits,
            "configs": cfgs, "excluded": excluded,
            "solves": {key: int(ds["converged"].size) for key, ds in sw.items()}}


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    fb, _ = fbar_for(quick)
    parts = {s: _scheme_part(quick, s, workdir, workers) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    data = {"curves" + C.suffix(s): parts[s]["data"] for s in C.SCHEMES}
    Lam = data["curves"].attrs["Lambda"]
    for s in C.SCHEMES:
        ex = parts[s]["excluded"]
        n = parts[s]["solves"]
        findings.append(C.finding(
            f"excluded{C.suffix(s)}", f"{C.tag(s)}solves excluded (thermal paper power, thermal "
            "dissipated, isothermal)", ex["thermal"] + ex["dissipated"] + ex["isothermal"],
            detail=f"thermal paper power {ex['thermal']} of {n['thermal']}, thermal dissipated "
                   f"{ex['dissipated']} of {n['dissipated']}, isothermal {ex['isothermal']} of "
                   f"{n['isothermal']}", digits=3))
    findings += [C.finding("Fbar", "F̄ of the sweeps (both schemes)", fb, digits=3),
                 C.finding("Lambda", "thermal coupling Λ", Lam, digits=3)]
    tab = C.table("Slopes of ΔT_mean/T0 vs v̄ per scheme and H (fits of log mean over "
                  "realisations; ± bootstrap standard deviation)",
                  ["scheme", "hurst", "full_contact_up_to_vbar", "first_partial_vbar",
                   "slope_full_thermal", "slope_full_err", "slope_eq56_exact_same_range",
                   "B_max_in_full_range", "slope_partial_isothermal", "slope_partial_err",
                   "slope_partial_dissipated_thermal", "thermal_failed_fraction_partial"],
                  parts["paper"]["rows"] + parts["continuum"]["rows"])
    fp = next(f for f in findings if f["name"] == "thermal_failed_partial")["value"]
    fc = next(f for f in findings if f["name"] == "thermal_failed_partial_continuum")["value"]
    summary = (
        f"ΔT_mean/T0 against v̄ at F̄ = {fb:g} (full contact at the lowest v̄ for every "
        f"realisation and both schemes), λ* = {LAMBDA_STAR:g} W/(m K) (Λ = {Lam:.3g}); the "
        "two schemes overlaid (they are the same chain in full contact, so the overlay shows "
        "where they part). In full contact the isothermal mean temperature equals Eq. 55 to "
        "rounding in both schemes and the thermal one follows v̄² (Eq. 56 softens it slightly as "
        "B grows). Contact turns partial at a v̄ that grows with H (rough surfaces first), as "
        "the paper states; beyond, the mean shift grows sub-quadratically (slopes in the table). "
        "With the paper power model the paper scheme's thermal solve finds no state near the "
        f"target force in many partial-contact states at this high force ({100 * fp:.3g} % "
        "excluded in partial contact; open markers); the continuum scheme excludes "
        f"{100 * fc:.3g} % there, so it shows the partial-contact branch with the paper power "
        "too (at v̄ ≥ 100 for the roughest surfaces, ΔT_flash/T0 reaches 10-100, far outside "
        "any physical range: see the continuum check for the solves that fail there).")
    return C.finish({"name": NAME, "title": "Fig. 5 — mean temperature vs velocity, full "
                     "contact and beyond", "quick": quick, "summary": summary,
                     "parameters": {"Fbar": fb, "lambda_star": LAMBDA_STAR,
                                    "hurst": list(HURST[quick]), "vbar_grid": list(VBAR[quick]),
                                    "realisations": REALISATIONS[quick],
                                    "sweeps": {f"{s}:{k}": c.to_dict() for s in C.SCHEMES
                                               for k, c in parts[s]["configs"].items()}},
                     "checks": checks, "findings": findings, "tables": {"slopes": tab},
                     "data": data, "fits": {s: parts[s]["fits"] for s in C.SCHEMES}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    d = result["data"]["curves"]
    dc = result["data"]["curves_continuum"]
    v = d["vbar"].values
    fig, axs = plt.subplots(2, 2, figsize=(11.5, 8.5), constrained_layout=True)
    colors = plt.cm.viridis(np.linspace(0, 0.92, d.sizes["hurst"]))
    for i, H in enumerate(d["hurst"].values):
        c = colors[i]
        s = d.isel(hurst=i)
        sc = dc.isel(hurst=i)
        ex, lin = s["theta_exact"].values, s["theta_linearised"].values
        for ax, key in ((axs[0, 0], "thermal"), (axs[0, 1], "dissipated")):
            y = s[f"{key}_dT_mean"].values
            allok = s[f"{key}_failed_fraction"].values == 0
            ax.plot(v[allok], y[allok], "o", color=c, ms=4, label=f"H = {H:g}")
            ax.plot(v[~allok], y[~allok], "o", mfc="none", color=c, ms=5)
            ax.plot(v, sc[f"{key}_dT_mean"].values, "x", color=c, ms=6)
            fc = s["isothermal_full_contact"].values
            fc = fc | np.concatenate([[False], fc[:-1]])  # and the first partial point
            ax.plot(v[fc], ex[fc], ":", color=c, lw=1)
            ax.plot(v[fc], lin[fc], "--", color=c, lw=0.8)
            ax.plot(v, s["isothermal_dT_mean"].values, "-", color=c, lw=0.6, alpha=0.6)
        axs[1, 0].plot(v, s["isothermal_contact_fraction"].values, "-", color=c, label=f"H = {H:g}")
        axs[1, 0].plot(v, sc["isothermal_contact_fraction"].values, "--", color=c)
        axs[1, 0].plot(v, s["dissipated_contact_fraction"].values, "s", color=c, ms=3, mfc="none")
        axs[1, 1].plot(v, s["thermal_over_eq56_exact"].values, "o", color=c, ms=4)
        axs[1, 1].plot(v, sc["thermal_over_eq56_exact"].values, "x", color=c, ms=6)
        axs[1, 1].plot(v, s["isothermal_over_eq55"].values, "-", color=c, lw=1)
        axs[1, 1].plot(v, sc["isothermal_over_eq55"].values, "--", color=c, lw=1)
    for ax, t in ((axs[0, 0], "thermal, paper power (open: some [paper] excluded)"),
                  (axs[0, 1], "thermal, dissipated power")):
        ax.set(xscale="log", yscale="log", xlabel="v̄", ylabel="ΔT_mean/T0", title=t)
        ax.plot([], [], "ko", ms=4, label="[paper] scheme")
        ax.plot([], [], "kx", ms=6, label="[continuum] scheme")
        ax.plot([], [], "k:", label="Eq. 56 exact (full contact)")
        ax.plot([], [], "k--", lw=0.8, label="Eq. 56 linearised")
        ax.plot([], [], "k-", lw=0.6, label="isothermal solve [paper]")
        ax.legend(fontsize=7, ncol=2)
        ax.set_ylim(max(np.nanmin(d["B"].values) / 3, 1e-12), 2)
    axs[1, 0].set(xscale="log", xlabel="v̄", ylabel="N_c/N",
                  title="N_c/N: isothermal [paper] (line), [continuum] (dashed);\n"
                        "[paper] dissipated thermal (squares)")
    axs[1, 0].legend(fontsize=7)
    axs[1, 1].axhline(1, color="k", lw=0.6)
    axs[1, 1].set(xscale="log", yscale="log", xlabel="v̄", ylabel="simulated / estimate",
                  title="isothermal/Eq. 55 (line [paper], dashed [continuum]);\n"
                        "thermal/Eq. 56 exact (o [paper], x [continuum])")
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": f"Fig. 5: ΔT_mean/T0 vs v̄ at F̄ = "
             f"{d.attrs['Fbar']:g} for several H, [paper] scheme (circles) and [continuum] "
             "scheme (crosses) overlaid, with the full-contact estimates (Eq. 56), the contact "
             "fraction, and the ratio to Eq. 55/56."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
