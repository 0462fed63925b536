"""The paper's outlook, part 2: collapse onto the dimensionless groups v̄, F̄, Λ, Ũ.

:doc:`/model/groups`: a state is fixed by (profile/h, v̄, F̄, Λ, Ũ, power model). Two physical parameter
sets that differ in every dimensional input (G, η0, dx, h, T0, λ*, v0, F_N) but share the
groups must give the same dimensionless numbers: μ/∇z, N_c/N, z0/h, ΔT_mean/T0,
ΔT_flash/T0, the achieved F̄, and the same convergence status and iteration counts. The
groups are computed with :mod:`mdrflash.analytic` (``vbar``, ``Fbar``, ``thermal_group``)
from the physical inputs, which are derived from the groups for set B.

μ itself is not a group: ``μ = Σ f s/Σ f`` scales with the slope ``h/dx`` (checked). A
negative control (Λ changed by 1 %) shows the comparison resolves real differences.
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.io import dumps

from . import _common as C

NAME = "check_collapse"
#: set A: the paper's; set B: every dimensional input different (ν = 1/2 in both)
SET_A = {"shear_modulus": paper.SHEAR_MODULUS, "viscosity": paper.VISCOSITY, "dx": paper.DX,
         "rms_height": paper.RMS_HEIGHT, "T0": paper.T0}
SET_B = {"shear_modulus": 3.7e6, "viscosity": 220.0, "dx": 7e-6, "rms_height": 0.3e-6, "T0": 250.0}
LAMBDA = 0.33      # thermal group Λ
ACTIVATION = paper.ACTIVATION  # Ũ
POINTS = ((0.1, 0.5), (1.0, 5.0), (10.0, 5.0), (10.0, 0.5), (0.01, 50.0))
HURST = {True: (0.7,), False: (-0.5, 0.7, 2.0)}
REALISATIONS = {True: 3, False: 8}
TOL = 1e-9
#: denominators of the relative differences: temperatures are stored in kelvin (absolute
#: rounding ~ε of T/T0), so ΔT/T0 is compared relative to max(|ΔT/T0|, 1e-5)
FLOOR = np.array([1e-300, 1e-300, 1e-300, 1e-5, 1e-5, 1e-300, 1e-300])
OBSERVABLES = ("mu_over_slope", "contact_fraction", "indentation_over_h", "dT_mean_over_T0",
               "dT_flash_over_T0", "Fbar_achieved", "contact_slope_dx_over_h")


def _material(p, Lambda=LAMBDA):
    import mdrflash
    tau0 = p["viscosity"] / p["shear_modulus"]
    lam = p["shear_modulus"] * p["rms_height"] ** 2 / (Lambda * tau0 * p["T0"])
    return mdrflash.Material(p["shear_modulus"], p["viscosity"], lambda_star=lam, T0=p["T0"],
                             activation=ACTIVATION)


def _solve(p, H, R, vb, fb, isothermal, power, scheme, Lambda=LAMBDA):
    """Solve in physical units (v0 [m/s], F_N [N]) derived from the groups."""
    import mdrflash
    from mdrflash.surface import self_affine_profiles
    mat = _material(p, Lambda)
    Z = self_affine_profiles(paper.N, p["dx"], p["rms_height"], H, R, paper.SEED)
    tau0 = mat.relaxation_time
    k = mat.stiffness(p["dx"])
    v0 = vb * p["dx"] / tau0
    FN = fb * k * p["rms_height"]
    rs = mdrflash.slide(Z, p["dx"], mat, velocity=v0, normal_force=FN, isothermal=isothermal,
                        power=power, scheme=scheme, strict=False)
    h, dx, T0 = p["rms_height"], p["dx"], p["T0"]
    obs = np.array([[r.mu / r.rms_slope, r.contact_fraction, r.indentation / h,
                     r.dT_mean / T0, r.dT_flash / T0, r.Fbar, r.contact_slope * dx / h]
                    for r in rs])
    meta = [(bool(r.converged), int(r.status), int(r.iterations)) for r in rs]
    mu = np.array([r.mu for r in rs])
    return obs, meta, mu, (mat, k, v0, FN)


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    from mdrflash import analytic
    t0 = time.perf_counter()
    Hs, R = HURST[quick], REALISATIONS[quick]
    cases = [(H, vb, fb, iso, pw, sch) for sch in C.SCHEMES for H in Hs for vb, fb in POINTS
             for iso in (True, False) for pw in ("paper", "dissipated")]
    diffs = np.full((len(cases), len(OBSERVABLES)), np.nan)
    same_meta, diterations, mu_scale, control = [], [], [], []
    groups = []
    for c, (H, vb, fb, iso, pw, sch) in enumerate(cases):
        oa, ma, mua, (mat_a, ka, va, Fa) = _solve(SET_A, H, R, vb, fb, iso, pw, sch)
        ob, mb, mub, (mat_b, kb, vbb, Fb) = _solve(SET_B, H, R, vb, fb, iso, pw, sch)
        both = np.array([a[0] and b[0] for a, b in zip(ma, mb)])
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(oa - ob) / np.maximum(np.abs(oa), FLOOR)
        rel = np.where(np.isfinite(oa) & np.isfinite(ob), rel, np.where(
            np.isnan(oa) & np.isnan(ob), 0.0, np.inf))
        diffs[c] = np.max(rel[both], axis=0) if both.any() else np.nan
        same_meta.append(all(a[:2] == b[:2] for a, b in zip(ma, mb)))
        diterations.append(max(abs(a[2] - b[2]) for a, b in zip(ma, mb)))
        scale = (SET_B["rms_height"] / SET_B["dx"]) / (SET_A["rms_height"] / SET_A["dx"])
        with np.errstate(invalid="ignore"):
            mu_scale.append(float(np.nanmax(np.abs(mub / mua / scale - 1)[both])) if both.any() else np.nan)
        if not iso and H == Hs[0] and pw == "paper":
            oc, mc, _, _ = _solve(SET_B, H, R, vb, fb, iso, pw, sch, Lambda=LAMBDA * 1.01)
            okc = both & np.array([c_[0] for c_ in mc])
            if okc.any():
                control.append(float(np.max(np.abs(oc[okc, 3] - oa[okc, 3]) / np.abs(oa[okc, 3]))))
        if c == 0:
            for name, p, mat, k, v0, FN in (("A", SET_A, mat_a, ka, va, Fa),
                                            ("B", SET_B, mat_b, kb, vbb, Fb)):
                groups.append([name, p["shear_modulus"], p["viscosity"], p["dx"],
                               p["rms_height"], p["T0"], mat.lambda_star, v0, FN,
                               analytic.vbar(v0, mat.relaxation_time, p["dx"]),
                               analytic.Fbar(FN, k, p["rms_height"]),
                               analytic.thermal_group(p["shear_modulus"], p["rms_height"],
                                                      mat.lambda_star, mat.relaxation_time,
                                                      p["T0"]), ACTIVATION])
    worst = float(np.nanmax(diffs))
    gA, gB = np.array(groups[0][9:12], float), np.array(groups[1][9:12], float)
    gdiff = float(np.max(np.abs(gA - gB) / np.abs(gA)))
    checks = [
        C.check("collapse", "[paper] and [continuum]: max relative difference of the "
                "dimensionless observables between the two physical sets", worst, TOL, worst <= TOL,
                criterion="max <= tol",
                detail=f"{len(cases)} cases × {R} realisations (both schemes, H, points, "
                       "isothermal/thermal, both power models); tolerance: the normal force is converged to "
                       "rtol = 1e-10, so two solves of one dimensionless problem agree to "
                       "~1e-10 × the observables' sensitivity to F; ΔT/T0 relative to "
                       "max(|ΔT/T0|, 1e-5) (site temperatures are stored in kelvin)", digits=3,
                headline=True,
                source=f"data/{NAME}_diffs.csv"),
        C.check("collapse_status", "[paper] and [continuum]: same convergence flag and status in "
                "both sets (fraction of cases)", float(np.mean(same_meta)), 1.0, all(same_meta),
                criterion="fraction == tol", digits=3),
        C.check("groups_equal", "v̄, F̄, Λ computed from the physical inputs: max relative "
                "difference A vs B", gdiff, 1e-12, gdiff <= 1e-12, criterion="max <= tol",
                digits=3),
        C.check("mu_scales_with_slope", "[paper] and [continuum]: μ_B/μ_A = "
                "(h_B/dx_B)/(h_A/dx_A): max |ratio − 1|",
                float(np.nanmax(mu_scale)), TOL, bool(np.nanmax(mu_scale) <= TOL),
                criterion="max <= tol", detail="μ is not a group; μ/∇z is", digits=3),
        C.check("negative_control", "[paper] and [continuum]: Λ changed by 1 %: smallest "
                "relative change of ΔT_mean/T0",
                float(min(control)) if control else np.nan, 1e-3,
                bool(control) and min(control) >= 1e-3, criterion="min >= tol",
                detail="the comparison resolves a real difference (ΔT ∝ Λ to first order)",
                digits=3),
    ]
    rows = [[sch, H, vb, fb, "isothermal" if iso else "thermal", pw, *diffs[c]]
            for c, (H, vb, fb, iso, pw, sch) in enumerate(cases)]
    tables = {
        "diffs": C.table("Max relative difference A vs B per case and observable",
                         ["scheme", "hurst", "vbar", "Fbar", "solve", "power", *OBSERVABLES],
                         rows),
        "sets": C.table("The two physical parameter sets and their groups",
                        ["set", "G_Pa", "eta0_Pa_s", "dx_m", "h_m", "T0_K", "lambda_star_W_mK",
                         "v0_m_s", "F_N_N", "vbar", "Fbar", "Lambda", "activation"], groups),
    }
    data = xr.Dataset({"max_rel_diff": (("case", "observable"), diffs)},
                      coords={"case": np.arange(len(cases)), "observable": list(OBSERVABLES)})
    data.attrs = {"cases": dumps([list(c) for c in cases]), "tolerance": TOL}
    summary = (
        "Both schemes: two physical parameter sets that share v̄, F̄, Λ and Ũ (set B: G = 3.7 MPa, "
        "η0 = 220 Pa s, dx = 7 µm, h = 0.3 µm, T0 = 250 K) give the same μ/∇z, N_c/N, z0/h, "
        f"ΔT/T0 and convergence history to {worst:.2g} (relative), at the level of the solver's "
        "force tolerance; μ itself scales with h/dx. A 1 % change of Λ changes ΔT/T0 by ≥ "
        f"{min(control) if control else np.nan:.2g}, far above the collapse error: the four "
        "groups (with the profile shape and the power model) are the whole parameter space.")
    return C.finish({"name": NAME, "title": "Outlook 2 — collapse onto v̄, F̄, Λ, Ũ",
                     "quick": quick, "summary": summary,
                     "parameters": {"set_A": SET_A, "set_B": SET_B, "Lambda": LAMBDA,
                                    "activation": ACTIVATION, "points": POINTS,
                                    "hurst": list(Hs), "realisations": R},
                     "checks": checks, "findings": [C.finding(
                         "iterations_difference", "largest difference of the iteration counts A vs B",
                         int(max(diterations)), digits=3,
                         detail="a force-jump solve bisects z0 until the bracket reaches rounding, "
                                "so its pass count can differ by a few between the sets; the "
                                "states agree (collapse check)")], "tables": tables,
                     "data": {"diffs": data}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    d = result["data"]["diffs"]["max_rel_diff"].values
    fig, ax = plt.subplots(figsize=(8, 3.8), constrained_layout=True)
    with np.errstate(divide="ignore"):
        im = ax.imshow(np.log10(np.maximum(d.T, 1e-17)), aspect="auto", cmap="viridis",
                       vmin=-17, vmax=-8)
    fig.colorbar(im, ax=ax, label="log10 max relative difference A vs B")
    ax.set_yticks(range(len(OBSERVABLES)), OBSERVABLES, fontsize=7)
    ax.set_xlabel("case (scheme [paper, then continuum] × H × (v̄, F̄) × isothermal/thermal × "
                  "power model)")
    ax.set_title(f"collapse onto the dimensionless groups (tolerance {TOL:g})")
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Relative difference of every dimensionless observable "
             "between two physical parameter sets with the same groups (0 shown as 1e-17); "
             "[paper] scheme cases first, then [continuum]."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
