"""Fig. 8: exponents of the power laws of Eq. 57 against H, with uncertainties, next to the
paper's empirical fits (Eq. 58, PHYSICS §6), and a table of the differences.

``ΔT_flash/T0 ∝ v̄^β_T F̄^α_T`` and ``N_c/N ∝ v̄^β_N F̄^α_N``, fitted with
:func:`mdrflash.fit.fit_dataset` on the two cuts of Fig. 7 over their whole ranges
(v̄ ∈ [0.01, 10] at F̄ = 0.5, F̄ ∈ [0.5, 50] at v̄ = 0.1): least squares of the log of the mean
over realisations, bootstrap over realisations (± is its standard deviation, [ci] the 95 %
interval). Excluded solves (no state within 5 % of the target force) are left out of the
means (``nan_policy="omit"``, counted).

The paper's fits were read from a garbled text and its fit ranges are not stated: the
comparison is informative. The pass/fail checks are the ones the model's own asymptotics
fix: for smooth surfaces (H ≥ 2) the long wave gives one parabola-like contact per period,
which in the Winkler (MDR) picture has N_c ∝ a ∝ F^(1/3), and at v̄ = 0.1 the hottest
site's power (paper model) is the reversible elastic part k w Δw/dt, largest where
w·slope peaks: ∝ d^(3/2) v0 ∝ F̄ v̄, so α_T = β_T = 1 there.
"""

import time

import numpy as np

from mdrflash.status import USABLE_FORCE_RTOL

from . import _common as C
from .fig7_cuts import configs

NAME = "fig8_exponents"
#: (key, variable, sweep, along, Eq. 58 key)
FITS = (("beta_T", "dT_flash", "vbar_cut", "vbar"), ("alpha_T", "dT_flash", "Fbar_cut", "Fbar"),
        ("beta_N", "contact_fraction", "vbar_cut", "vbar"),
        ("alpha_N", "contact_fraction", "Fbar_cut", "Fbar"))
#: asymptotic exponents of smooth surfaces (H >= 2), see the module docstring
SMOOTH = {"alpha_N": 1.0 / 3.0, "alpha_T": 1.0, "beta_T": 1.0}
SMOOTH_TOL = 0.05


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    from mdrflash.fit import fit_dataset, paper_exponents
    t0 = time.perf_counter()
    cfgs = configs(quick)
    sw = {k: C.sweep(c, workdir=workdir, workers=workers) for k, c in cfgs.items()}
    n_boot = 200 if quick else 1000
    H = sw["vbar_cut"]["hurst"].values
    paper = paper_exponents(H)
    out = {}
    rows = []
    for key, var, sweep_name, along in FITS:
        ds = sw[sweep_name]
        other = "Fbar" if along == "vbar" else "vbar"
        # the report's mask (converged, or a flagged jump state within USABLE_FORCE_RTOL of
        # the target)
        masked = ds.assign({var: ds[var].where(C.usable(ds))})
        fit = fit_dataset(masked, var, along, n_boot=n_boot, seed=0, mask="none",
                          nan_policy="omit").isel({other: 0})
        omitted = C.failed(ds).isel({other: 0}).mean(("realisation", along))
        p = paper[key]
        # the paper quotes contacts-vs-velocity as a positive exponent (a magnitude)
        diff = (np.abs(fit["exponent"]) if key == "beta_N" else fit["exponent"]) - p
        for f in ("exponent", "exponent_err", "ci_low", "ci_high", "rms_log_residual",
                  "n_points"):
            out[f"{key}_{f}"] = fit[f]
        out[f"{key}_paper"] = (("hurst",), p)
        out[f"{key}_diff"] = diff
        out[f"{key}_omitted_fraction"] = omitted
        for i, h in enumerate(H):
            rows.append([key, float(h), float(fit["exponent"][i]), float(fit["exponent_err"][i]),
                         float(fit["ci_low"][i]), float(fit["ci_high"][i]), float(p[i]),
                         float(diff[i]), float(fit["rms_log_residual"][i]),
                         int(fit["n_points"][i]), float(omitted[i])])
    data = xr.Dataset(out, coords={"hurst": H})
    data.attrs = {"n_boot": n_boot, "fit_ranges": "vbar in [0.01, 10] at Fbar = 0.5; Fbar in "
                  "[0.5, 50] at vbar = 0.1", "nan_policy": "omit",
                  "mask": f"converged, or a flagged jump state within {USABLE_FORCE_RTOL:g} of the target force"}
    smooth = H >= 2.0
    checks = []
    for key, target in SMOOTH.items():
        e = data[f"{key}_exponent"].values[smooth]
        dev = np.abs(e - target)
        # the asymptote is that of one dominant long wave: met at the smoothest surface and
        # approached as H grows (at H = 2 the second mode still has 18 % of the amplitude)
        last = float(dev[-1]) if e.size else np.nan
        approach = bool(e.size and np.all(np.diff(dev) <= SMOOTH_TOL / 5))
        checks.append(C.check(
            f"smooth_{key}", f"{key} at the smoothest surface (H = {H[smooth][-1]:g}): "
            f"|exponent − {target:.4g}|, approached as H grows from 2", last, SMOOTH_TOL,
            bool(last <= SMOOTH_TOL and approach), criterion="|Δ| at max H <= tol and "
            "|Δ| not growing with H (by > tol/5)",
            detail="one long-wave contact: " + ("N_c ∝ F^(1/3) (Winkler parabola)"
                                               if key == "alpha_N" else
                                               "reversible elastic power k w Δw/dt ∝ F̄ v̄")
            + "; values " + ", ".join(f"H={h:g}: {v:.3f}" for h, v in zip(H[smooth], e)),
            digits=3, source=f"data/{NAME}_exponents.nc: {key}_exponent"))
    findings = []
    for key, *_ in FITS:
        d = np.abs(data[f"{key}_diff"].values)
        i = int(np.nanargmax(d))
        findings.append(C.finding(
            f"max_diff_{key}", f"{key}: max |fit − Eq. 58| over H", float(d[i]), digits=3,
            detail=f"largest at H = {H[i]:g} (fit {float(data[f'{key}_exponent'][i]):.3f}, "
                   f"paper {float(data[f'{key}_paper'][i]):.3f})"
                   + ("; compared as |β_N| (the model's contacts fall with v̄)"
                      if key == "beta_N" else ""),
            source=f"data/{NAME}_exponents.nc: {key}_diff"))
    allmax = max(f["value"] for f in findings)
    findings.insert(0, C.finding("max_diff_all", "exponents vs Eq. 58: max |Δ| over the four "
                                 "exponents and H", allmax, digits=3, headline=True,
                                 detail="informative: Eq. 58 is approximate (garbled text, "
                                        "ranges unstated)",
                                 source=f"data/{NAME}_exponents.nc"))
    med = np.nanmedian(np.concatenate([np.abs(data[f"{k}_diff"].values) for k, *_ in FITS]))
    findings.insert(1, C.finding("median_diff_all", "exponents vs Eq. 58: median |Δ|", float(med),
                                 digits=3))
    tab = C.table("Fitted exponents (Eq. 57) and the paper's Eq. 58; Δ = fit − paper "
                  "(|fit| for β_N)", ["exponent", "hurst", "fit", "err", "ci_low", "ci_high",
                                      "paper_eq58", "diff", "rms_log_residual", "n_points",
                                      "omitted_fraction"], rows)
    summary = (
        "Exponents of Eq. 57 fitted over the whole ranges of the Fig. 7 cuts, per H, with "
        "bootstrap uncertainties, against the paper's Eq. 58. The model's smooth-surface "
        "asymptotics (one dominant long wave: α_N = 1/3, α_T = β_T = 1) are "
        + ("met at the largest H and approached from H = 2" if all(c["passed"] for c in checks)
           else "NOT all met (see the checks)") + "; the paper's α_N = 0.5 and "
        "α_T = 0.84 for H > 2 are not reproduced. The contacts-vs-velocity exponent of this model "
        "is small and negative (contacts break slowly with speed), whereas Eq. 58 quotes "
        "β_N = 1 for H < 0. Where log ȳ is curved (large rms_log_residual) the exponent depends "
        "on the range; the paper's ranges are not stated.")
    return C.finish({"name": NAME, "title": "Fig. 8 — fitted exponents vs H and the paper's "
                     "Eq. 58", "quick": quick, "summary": summary,
                     "parameters": {"n_boot": n_boot, "fits": [list(f) for f in FITS],
                                    "sweeps": {k: c.to_dict() for k, c in cfgs.items()}},
                     "checks": checks, "findings": findings, "tables": {"exponents": tab},
                     "data": {"exponents": data}}, t0)


def plot(result, outdir):
    plt = C.pyplot()

    from mdrflash.fit import paper_exponents
    d = result["data"]["exponents"]
    H = d["hurst"].values
    Hf = np.linspace(-1, 3, 401)
    pf = paper_exponents(Hf)
    fig, axs = plt.subplots(2, 2, figsize=(10.5, 7.5), constrained_layout=True)
    layout = {"alpha_N": (0, 0, "N_c/N vs F̄ (v̄ = 0.1)"), "beta_N": (0, 1, "N_c/N vs v̄ (F̄ = 0.5)"),
              "alpha_T": (1, 0, "ΔT_flash vs F̄ (v̄ = 0.1)"),
              "beta_T": (1, 1, "ΔT_flash vs v̄ (F̄ = 0.5)")}
    for key, (r, c, title) in layout.items():
        ax = axs[r, c]
        e = d[f"{key}_exponent"].values
        err = d[f"{key}_exponent_err"].values
        ax.errorbar(H, e, yerr=np.nan_to_num(2 * err), fmt="o", ms=4, capsize=3,
                    label="this model (± 2σ bootstrap)")
        if key == "beta_N":
            ax.plot(H, np.abs(e), "x", color="tab:blue", alpha=0.6, label="|fit|")
        ax.plot(Hf, pf[key], "k-", lw=1, label="paper, Eq. 58")
        if key in ("alpha_N", "alpha_T", "beta_T"):
            from .fig8_exponents import SMOOTH
            ax.plot([2, 3], [SMOOTH[key]] * 2, "g--", lw=1, label="smooth-surface asymptote")
        ax.set(xlabel="H", ylabel=key.replace("_", " "), title=title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 8: fitted exponents of Eq. 57 vs H (bootstrap "
             "± 2σ over realisations) and the paper's Eq. 58."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
