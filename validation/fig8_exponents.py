"""Fig. 8: exponents of the power laws of Eq. 57 against H, with uncertainties, next to the
paper's empirical fits (Eq. 58, :doc:`/model/fits`), and a table of the differences; for both schemes
(:doc:`/model/chain` ``paper``, §8 ``continuum``), overlaid, with the shift of each exponent between them.

``ΔT_flash/T0 ∝ v̄^β_T F̄^α_T`` and ``N_c/N ∝ v̄^β_N F̄^α_N`` (contacts as ``L_c/L``, the
paper scheme's N_c/N and the continuum's measure of its contact parts), fitted with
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
#: (key, variable, sweep, along); contacts are L_c/L (:func:`_common.contact_length_fraction`)
FITS = (("beta_T", "dT_flash", "vbar_cut", "vbar"), ("alpha_T", "dT_flash", "Fbar_cut", "Fbar"),
        ("beta_N", "contact", "vbar_cut", "vbar"),
        ("alpha_N", "contact", "Fbar_cut", "Fbar"))
#: asymptotic exponents of smooth surfaces (H >= 2), see the module docstring
SMOOTH = {"alpha_N": 1.0 / 3.0, "alpha_T": 1.0, "beta_T": 1.0}
SMOOTH_TOL = 0.05
#: an exponent "moves" between the schemes when the difference exceeds both this and
#: 2 combined bootstrap standard deviations
MOVE_MIN = 0.05


def exponents(sw, n_boot):
    """The four exponents of Eq. 57 per H from a pair of cut sweeps.

    Parameters
    ----------
    sw : dict
        ``{"vbar_cut": Dataset, "Fbar_cut": Dataset}`` (sweep datasets).
    n_boot : int
        Bootstrap replicates (over realisations).

    Returns
    -------
    xarray.Dataset
        Over ``hurst``: ``<key>_exponent, _exponent_err, _ci_low, _ci_high,
        _rms_log_residual, _n_points, _omitted_fraction`` for every key of :data:`FITS`.
    """
    import xarray as xr

    from mdrflash.fit import fit_dataset
    out = {}
    for key, var, sweep_name, along in FITS:
        ds = sw[sweep_name]
        other = "Fbar" if along == "vbar" else "vbar"
        ds = ds.assign(contact=C.contact_length_fraction(ds))
        # the report's mask (converged, or a flagged jump state within USABLE_FORCE_RTOL of
        # the target)
        masked = ds.assign({var: ds[var].where(C.usable(ds))})
        fit = fit_dataset(masked, var, along, n_boot=n_boot, seed=0, mask="none",
                          nan_policy="omit").isel({other: 0})
        for f in ("exponent", "exponent_err", "ci_low", "ci_high", "rms_log_residual",
                  "n_points"):
            out[f"{key}_{f}"] = fit[f]
        out[f"{key}_omitted_fraction"] = C.failed(ds).isel({other: 0}).mean(("realisation", along))
    return xr.Dataset(out)


def _scheme_part(quick, scheme, workdir, workers, n_boot):
    from mdrflash.fit import paper_exponents
    sfx, tg = C.suffix(scheme), C.tag(scheme)
    cfgs = configs(quick, scheme)
    sw = {k: C.sweep(c, workdir=workdir, workers=workers) for k, c in cfgs.items()}
    data = exponents(sw, n_boot)
    H = data["hurst"].values
    paper = paper_exponents(H)
    rows = []
    for key, *_ in FITS:
        p = paper[key]
        e = data[f"{key}_exponent"]
        # the paper quotes contacts-vs-velocity as a positive exponent (a magnitude)
        diff = (np.abs(e) if key == "beta_N" else e) - p
        data[f"{key}_paper"] = (("hurst",), p)
        data[f"{key}_diff"] = diff
        for i, h in enumerate(H):
            rows.append([scheme, key, float(h), float(e[i]),
                         float(data[f"{key}_exponent_err"][i]), float(data[f"{key}_ci_low"][i]),
                         float(data[f"{key}_ci_high"][i]), float(p[i]), float(diff[i]),
                         float(data[f"{key}_rms_log_residual"][i]),
                         int(data[f"{key}_n_points"][i]),
                         float(data[f"{key}_omitted_fraction"][i])])
    data.attrs = {"scheme": scheme, "n_boot": n_boot, "fit_ranges": "vbar in [0.01, 10] at "
                  "Fbar = 0.5; Fbar in [0.5, 50] at vbar = 0.1", "nan_policy": "omit",
                  "contacts": "L_c/L (paper scheme: N_c/N)",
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
            f"smooth_{key}{sfx}", f"{tg}{key} at the smoothest surface (H = {H[smooth][-1]:g}): "
            f"|exponent − {target:.4g}|, approached as H grows from 2", last, SMOOTH_TOL,
            bool(last <= SMOOTH_TOL and approach), criterion="|Δ| at max H <= tol and "
            "|Δ| not growing with H (by > tol/5)",
            detail="one long-wave contact: " + ("L_c ∝ F^(1/3) (Winkler parabola)"
                                               if key == "alpha_N" else
                                               "reversible elastic power k w Δw/dt ∝ F̄ v̄")
            + "; values " + ", ".join(f"H={h:g}: {v:.3f}" for h, v in zip(H[smooth], e)),
            digits=3, source=f"data/{NAME}_exponents{sfx}.nc: {key}_exponent"))
    findings = []
    for key, *_ in FITS:
        d = np.abs(data[f"{key}_diff"].values)
        i = int(np.nanargmax(d))
        findings.append(C.finding(
            f"max_diff_{key}{sfx}", f"{tg}{key}: max |fit − Eq. 58| over H", float(d[i]),
            digits=3, detail=f"largest at H = {H[i]:g} (fit "
                             f"{float(data[f'{key}_exponent'][i]):.3f}, paper "
                             f"{float(data[f'{key}_paper'][i]):.3f})"
            + ("; compared as |β_N| (the model's contacts fall with v̄)" if key == "beta_N" else ""),
            source=f"data/{NAME}_exponents{sfx}.nc: {key}_diff"))
    allmax = max(f["value"] for f in findings)
    findings.insert(0, C.finding(f"max_diff_all{sfx}", f"{tg}exponents vs Eq. 58: max |Δ| over "
                                 "the four exponents and H", allmax, digits=3,
                                 headline=(scheme == "paper"),
                                 detail="informative: Eq. 58 is approximate (garbled text, "
                                        "ranges unstated)",
                                 source=f"data/{NAME}_exponents{sfx}.nc"))
    med = np.nanmedian(np.concatenate([np.abs(data[f"{k}_diff"].values) for k, *_ in FITS]))
    findings.insert(1, C.finding(f"median_diff_all{sfx}", f"{tg}exponents vs Eq. 58: median |Δ|",
                                 float(med), digits=3))
    return {"data": data, "checks": checks, "findings": findings, "rows": rows, "configs": cfgs}


def moved(a, b, key):
    """Which H an exponent moves at between two exponent datasets (``b − a``): the difference,
    its combined bootstrap error and the H where ``|Δ| > max(MOVE_MIN, 2 σ)``."""
    d = b[f"{key}_exponent"] - a[f"{key}_exponent"]
    err = np.sqrt(a[f"{key}_exponent_err"] ** 2 + b[f"{key}_exponent_err"] ** 2)
    big = (abs(d) > MOVE_MIN) & (abs(d) > 2 * err)
    return d, err, [float(h) for h in d["hurst"].values[big.values]]


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    n_boot = 200 if quick else 1000
    parts = {s: _scheme_part(quick, s, workdir, workers, n_boot) for s in C.SCHEMES}
    checks = [c for s in C.SCHEMES for c in parts[s]["checks"]]
    findings = [f for s in C.SCHEMES for f in parts[s]["findings"]]
    dp, dc = parts["paper"]["data"], parts["continuum"]["data"]
    moves = {}
    for key, *_ in FITS:
        d, err, hs = moved(dp, dc, key)
        dc[f"{key}_minus_paper"] = d
        dc[f"{key}_minus_paper_err"] = err
        moves[key] = hs
        i = int(np.nanargmax(np.abs(d.values)))
        findings.append(C.finding(
            f"scheme_shift_{key}", f"{key}: [continuum] − [paper], largest |Δ| over H",
            float(d.values[i]), digits=3,
            detail=f"at H = {float(d['hurst'][i]):g} (± {float(err[i]):.2g}, combined bootstrap "
                   "σ); moves (|Δ| > max(" f"{MOVE_MIN:g}, 2σ)) at H = "
                   + (", ".join(f"{h:g}" for h in hs) if hs else "none")
                   + "; per H: " + ", ".join(f"{float(h):g}: {float(x):+.3f}"
                                             for h, x in zip(d["hurst"].values, d.values)),
            source=f"data/{NAME}_exponents_continuum.nc: {key}_minus_paper"))
    rows = parts["paper"]["rows"] + parts["continuum"]["rows"]
    tab = C.table("Fitted exponents (Eq. 57) per scheme and the paper's Eq. 58; Δ = fit − paper "
                  "(|fit| for β_N); contacts L_c/L", ["scheme", "exponent", "hurst", "fit", "err",
                                                      "ci_low", "ci_high", "paper_eq58", "diff",
                                                      "rms_log_residual", "n_points",
                                                      "omitted_fraction"], rows)
    ok_all = all(c["passed"] for c in checks)
    moving = [k for k, hs in moves.items() if hs]
    summary = (
        "Exponents of Eq. 57 fitted over the whole ranges of the Fig. 7 cuts, per H, with "
        "bootstrap uncertainties, for both schemes (overlaid) against the paper's Eq. 58. The "
        "model's smooth-surface asymptotics (one dominant long wave: α_N = 1/3, α_T = β_T = 1) "
        "are " + ("met by both schemes at the largest H and approached from H = 2" if ok_all
                  else "NOT all met (see the checks)") + "; the paper's α_N = 0.5 and "
        "α_T = 0.84 for H > 2 are not reproduced. The contacts-vs-velocity exponent of this model "
        "is small and negative (contacts break slowly with speed), whereas Eq. 58 quotes "
        "β_N = 1 for H < 0. Replacing the paper scheme by the continuum (the isothermal dx → 0 "
        "limit of the contacts, see the Discretisation section) moves "
        + (", ".join(f"{k} (at H = {', '.join(f'{h:g}' for h in moves[k])})" for k in moving)
           if moving else "no exponent") +
        f" by more than max({MOVE_MIN:g}, 2σ). Where log ȳ is curved (large rms_log_residual) "
        "the exponent depends on the range; the paper's ranges are not stated.")
    return C.finish({"name": NAME, "title": "Fig. 8 — fitted exponents vs H and the paper's "
                     "Eq. 58", "quick": quick, "summary": summary,
                     "parameters": {"n_boot": n_boot, "fits": [list(f) for f in FITS],
                                    "move_min": MOVE_MIN,
                                    "sweeps": {s + ":" + k: c.to_dict() for s in C.SCHEMES
                                               for k, c in parts[s]["configs"].items()}},
                     "checks": checks, "findings": findings, "tables": {"exponents": tab},
                     "data": {"exponents": dp, "exponents_continuum": dc}}, t0)


def plot(result, outdir):
    plt = C.pyplot()

    from mdrflash.fit import paper_exponents
    Hf = np.linspace(-1, 3, 401)
    pf = paper_exponents(Hf)
    fig, axs = plt.subplots(2, 2, figsize=(10.5, 7.5), constrained_layout=True)
    layout = {"alpha_N": (0, 0, "L_c/L vs F̄ (v̄ = 0.1)"), "beta_N": (0, 1, "L_c/L vs v̄ (F̄ = 0.5)"),
              "alpha_T": (1, 0, "ΔT_flash vs F̄ (v̄ = 0.1)"),
              "beta_T": (1, 1, "ΔT_flash vs v̄ (F̄ = 0.5)")}
    styles = {"paper": dict(fmt="o", color="tab:blue", dx=-0.03),
              "continuum": dict(fmt="s", color="tab:red", dx=0.03)}
    for key, (r, c, title) in layout.items():
        ax = axs[r, c]
        for s in C.SCHEMES:
            d = result["data"]["exponents" + C.suffix(s)]
            H = d["hurst"].values
            e = d[f"{key}_exponent"].values
            err = d[f"{key}_exponent_err"].values
            st = styles[s]
            ax.errorbar(H + st["dx"], e, yerr=np.nan_to_num(2 * err), fmt=st["fmt"], ms=4,
                        capsize=3, color=st["color"], label=f"[{s}] (± 2σ bootstrap)")
            if key == "beta_N":
                ax.plot(H + st["dx"], np.abs(e), "x", color=st["color"], alpha=0.6,
                        label=f"[{s}] |fit|")
        ax.plot(Hf, pf[key], "k-", lw=1, label="paper, Eq. 58")
        if key in SMOOTH:
            ax.plot([2, 3], [SMOOTH[key]] * 2, "g--", lw=1, label="smooth-surface asymptote")
        ax.set(xlabel="H", ylabel=key.replace("_", " "), title=title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Fig. 8: fitted exponents of Eq. 57 vs H (bootstrap "
             "± 2σ over realisations), [paper] scheme (circles) and [continuum] scheme "
             "(squares, shifted right by 0.03 in H for legibility), and the paper's Eq. 58."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
