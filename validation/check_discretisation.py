"""Discretisation: how far the paper scheme's numbers are from their dx → 0 limit.

The paper scheme (:doc:`/model/chain`) decides contact at the sites; the continuum scheme (§8) solves
the same chain exactly on the piecewise-linear profile through the samples. Refinement study
(the set-up of ``tests/test_continuum.py``, scaled up): each realisation of the paper's
profile (n = 5000, dx = 2 µm) is resampled linearly at ``dx/r``, r = 1, 2, 4, 8 — the *same*
piecewise-linear profile — and solved with the same v0, G, η0, F_N and λ* (so ``k = 4 G dx/r``,
``v̄ = r v̄_1``, F̄ per site changes; the state is the same physical problem), with both
schemes, isothermal and thermal (λ* = 1e-6 W/(m K), paper power). Observables: μ, the contact
length L_c/L, ΔT_mean/T0 and ΔT_flash/T0, means over realisations.

The reference (the dx → 0 limit of the piecewise-linear profile): the continuum scheme is
exact for the piecewise-linear profile, isothermal and thermal (temperatures pointwise,
:doc:`/model/continuum-thermal`), so it is the same state at every r: μ, L_c, z0, ΔT_mean and
ΔT_flash (checked to 1e-8: ``continuum_invariance``, both solves), and its value *is* the
limit. (The analysis still runs the Richardson extrapolation of :func:`richardson` over the
continuum's r = 2, 4, 8; for an invariant sequence it returns that value with an uncertainty
at rounding.) A paper number is *within* 5 % when it is so for every limit inside the
uncertainty, *outside* when for none, *undetermined* otherwise.

From these: the paper scheme's observed order of convergence (isothermal, against the exact
limit); the v̄ above which the paper's numbers (r = 1: the figures' resolution) are within
:data:`WITHIN` of their limit, per H, F̄, observable and solve; and the exponents of Eq. 57
fitted on the paper scheme's r = 1 numbers against the same fits on the limit (which of
Fig. 8's exponents move when the paper's small-v̄ numbers are replaced by their dx → 0 limit).
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.status import Status

from . import _common as C

NAME = "check_discretisation"
#: the paper's numbers count as converged within this relative distance of their limit
WITHIN = 0.05
#: continuum refinement invariance tolerance (isothermal and thermal states)
INVARIANCE_TOL = 1e-8
#: [K] absolute rounding of a temperature shift stored in kelvin near T0 (as in Fig. 5)
ABS_ROUND = 1e-12
OBS = ("mu", "contact", "dT_mean", "dT_flash")
OBS_TEXT = {"mu": "μ", "contact": "L_c/L", "dT_mean": "ΔT_mean/T0", "dT_flash": "ΔT_flash/T0"}
SOLVES = ("isothermal", "thermal")


def resample(z, r):
    """The piecewise-linear periodic profile through ``z`` sampled at ``dx/r`` (r integer)."""
    n = z.size
    x = np.arange(n * r) / r
    return np.interp(x, np.arange(n + 1), np.append(z, z[0]))


def grid(quick):
    """``(hurst, vbar, Fbar, refinements, realisations)`` of the study."""
    return (paper.DISCRETISATION_HURST, paper.DISCRETISATION_VBAR[quick],
            paper.DISCRETISATION_FBAR[quick], paper.DISCRETISATION_REFINEMENT,
            paper.DISCRETISATION_REALISATIONS[quick])


def solve_realisation(task):
    """Every solve of one realisation: ``task = (hurst, realisation, quick)``; returns the
    arrays of shape (vbar, Fbar, r, scheme, solve) of :data:`OBS`, ``indentation`` (z0/h),
    ``status``, ``force_residual``."""
    import mdrflash
    hurst, k, quick = task
    _, V, F, Rf, R = grid(quick)
    z = paper.profiles(hurst, k + 1)[k]
    h = float(np.sqrt(np.mean((z - z.mean()) ** 2)))
    mat = paper.material()
    tau0 = mat.relaxation_time
    FN = np.asarray(F) * paper.stiffness() * h
    shape = (len(V), len(F), len(Rf), len(C.SCHEMES), len(SOLVES))
    out = {name: np.full(shape, np.nan) for name in OBS + ("indentation", "force_residual")}
    out["status"] = np.full(shape, -1, dtype=np.int8)
    for c, r in enumerate(Rf):
        zr, dxr = resample(z, r), paper.DX / r
        length = zr.size * dxr
        for a, vb in enumerate(V):
            v0 = vb * paper.DX / tau0
            for b, fn in enumerate(FN):
                for s, scheme in enumerate(C.SCHEMES):
                    for t, solve in enumerate(SOLVES):
                        res = mdrflash.slide(zr, dxr, mat, velocity=v0, normal_force=float(fn),
                                             isothermal=(solve == "isothermal"), scheme=scheme,
                                             strict=False)
                        i = (a, b, c, s, t)
                        out["mu"][i] = res.mu
                        out["contact"][i] = res.contact_length / length
                        out["dT_mean"][i] = res.dT_mean / paper.T0
                        out["dT_flash"][i] = res.dT_flash / paper.T0
                        out["indentation"][i] = res.indentation / h
                        out["force_residual"][i] = res.force_residual
                        out["status"][i] = int(res.status)
    return out


_MEMO = {}


def compute(quick, workers=None):
    """The study's raw Dataset (memoised in this process: the report and the tests share it)."""
    if quick in _MEMO:
        return _MEMO[quick]
    import xarray as xr
    H, V, F, Rf, R = grid(quick)
    tasks = [(h, k, quick) for h in H for k in range(R)]
    t = time.perf_counter()
    if workers and workers > 1:
        import concurrent.futures as cf
        import multiprocessing as mp
        with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("forkserver")) as ex:
            results = list(ex.map(solve_realisation, tasks))
    else:
        results = [solve_realisation(task) for task in tasks]
    dims = ("hurst", "realisation", "vbar", "Fbar", "r", "scheme", "solve")
    arrays = {name: np.stack([res[name] for res in results]).reshape(
        (len(H), R) + results[0][name].shape) for name in results[0]}
    ds = xr.Dataset({name: (dims, a) for name, a in arrays.items()},
                    coords={"hurst": list(H), "realisation": np.arange(R), "vbar": list(V),
                            "Fbar": list(F), "r": list(Rf), "scheme": list(C.SCHEMES),
                            "solve": list(SOLVES)})
    from mdrflash.status import usable
    ds["usable"] = usable(ds["status"], ds["force_residual"])
    ds.attrs = {"seconds": time.perf_counter() - t, "n_solves": int(ds["status"].size),
                "lambda_star": paper.LAMBDA_STAR, "power": "paper", "n": paper.N,
                "dx": paper.DX}
    _MEMO[quick] = ds
    return ds


#: a refinement sequence whose changes stay below this (relative) counts as settled
SETTLED = 1e-3
#: classification codes of the paper's r = 1 number against its limit
WITHIN_CODE, OUTSIDE_CODE, UNDETERMINED_CODE, EXCLUDED_CODE = "w", "o", "?", "x"


def richardson(q2, q4, q8):
    """The dx → 0 limit of a sequence at r = 2, 4, 8 (arrays), its relative uncertainty and
    the observed order.

    * unchanged (``|q8 − q4| <= 1e-9 |q8|``): the limit is ``q8`` (exact; order ∞);
    * converging monotonically (``ratio = (q2 − q4)/(q4 − q8) > 1``): the Richardson
      extrapolation from r = 4, 8 with the observed order ``log2(ratio)``; uncertainty the
      size of the extrapolation, ``|limit − q8|/|limit|``;
    * oscillating (``ratio < 0``): ``q8``, uncertainty ``max(|q2 − q4|, |q4 − q8|)/|q8|``;
    * settled (both changes at most :data:`SETTLED` of ``q8``, whatever their pattern):
      ``q8``, uncertainty twice the larger change;
    * still growing away (``0 < ratio <= 1``, e.g. the flash of a contact narrower than the
      refined segment, ∝ r): not resolved; ``q8`` is a one-sided bound (the limit lies
      beyond it in the direction of the trend), uncertainty ∞.

    Returns
    -------
    limit, uncertainty, order, trend : ndarray
        ``trend`` is +1/−1 (the unresolved limit lies above/below ``q8``), 0 otherwise.
    """
    q2, q4, q8 = (np.asarray(q, float) for q in (q2, q4, q8))
    d1, d2 = q2 - q4, q4 - q8
    with np.errstate(divide="ignore", invalid="ignore"):
        same = np.abs(d2) <= 1e-9 * np.abs(q8)
        big = np.maximum(np.abs(d1), np.abs(d2)) / np.abs(q8)
        settled = ~same & (big <= SETTLED)
        ratio = d1 / d2
        mono = ~same & ~settled & (ratio > 1.0)
        grow = ~same & ~settled & (ratio > 0.0) & (ratio <= 1.0)
        extra = q8 - d2 / (ratio - 1.0)
        lim = np.where(mono, extra, q8)
        unc = np.where(same, np.abs(d2 / q8), np.where(
            settled, 2 * big, np.where(mono, np.abs((extra - q8) / extra),
                                       np.where(grow, np.inf, big))))
        order = np.where(same, np.inf, np.where(mono, np.log2(ratio), np.nan))
    trend = np.where(grow, -np.sign(d2), 0.0)
    bad = ~np.isfinite(q2 + q4 + q8)
    return (np.where(bad, np.nan, lim), np.where(bad, np.nan, unc), order,
            np.where(bad, 0.0, trend))


def classify(value, limit, uncertainty, trend):
    """The paper's number against its limit: within :data:`WITHIN` (also allowing for the
    limit's uncertainty), outside it, undetermined, or excluded (the paper has no number)."""
    value, limit = np.asarray(value, float), np.asarray(limit, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = value / limit - 1.0
        fin = np.isfinite(uncertainty)
        within = fin & (np.abs(err) + uncertainty <= WITHIN)
        outside = (fin & (np.abs(err) - uncertainty > WITHIN)) | (
            (trend != 0) & (np.sign(err) * trend < 0) & (np.abs(err) > WITHIN))
    code = np.where(within, WITHIN_CODE, np.where(outside, OUTSIDE_CODE, UNDETERMINED_CODE))
    return np.where(np.isfinite(value) & np.isfinite(limit), code, EXCLUDED_CODE), err


def analyse(ds):
    """Means over the paired realisations, limits, uncertainties, errors and the paper's
    classification (an xarray.Dataset over hurst, vbar, Fbar, solve and, for the per-r
    values, r)."""
    import xarray as xr
    ok = ds["usable"]
    # realisations usable for the paper scheme at r = 1 and for the continuum at every r
    keep = ok.sel(scheme="paper", r=1, drop=True) & ok.sel(scheme="continuum", drop=True).all("r")
    out = {}
    for name in OBS + ("indentation",):
        m = ds[name].where(keep).mean("realisation")
        cont = m.sel(scheme="continuum", drop=True)
        pap = m.sel(scheme="paper", drop=True)
        lim, unc, order, trend = xr.apply_ufunc(
            richardson, cont.sel(r=2, drop=True), cont.sel(r=4, drop=True),
            cont.sel(r=8, drop=True), output_core_dims=[[], [], [], []])
        code, err = xr.apply_ufunc(classify, pap.sel(r=1, drop=True), lim, unc, trend,
                                   output_core_dims=[[], []])
        out[f"{name}_paper"] = pap
        out[f"{name}_continuum"] = cont
        out[f"{name}_limit"] = lim
        out[f"{name}_uncertainty"] = unc
        out[f"{name}_trend"] = trend
        out[f"{name}_continuum_order"] = order
        out[f"{name}_paper_error"] = pap / lim - 1.0
        out[f"{name}_continuum_error"] = cont / lim - 1.0
        out[f"{name}_class"] = code
    out["n_kept"] = keep.sum("realisation")
    return xr.Dataset(out)


def threshold(codes, err, vbar):
    """The v̄ from which on the paper's numbers stay within :data:`WITHIN` of their limit.

    Scans down from the largest v̄ while the classification is "within" (points where the
    paper has no number are skipped). Returns ``(text, value)``: ``value`` is the
    log-interpolated crossing when the scan stops at a point outside (the first within point
    if the error there is not finite), the smallest v̄ if every point is within, NaN with
    text "none ≤ v̄_max" if the largest point is outside, and an upper bound ("≤ v̄_j") when
    the scan stops at an undetermined point.
    """
    codes = [str(c) for c in codes]
    idx = [i for i, c in enumerate(codes) if c != EXCLUDED_CODE]
    if not idx:
        return "no paper number", np.nan
    last = idx[-1]
    if codes[last] == OUTSIDE_CODE:
        return f"none ≤ {vbar[last]:g}", np.nan
    if codes[last] == UNDETERMINED_CODE:
        return "undetermined", np.nan
    j = last
    for i in reversed(idx[:-1]):
        if codes[i] != WITHIN_CODE:
            if codes[i] == UNDETERMINED_CODE:
                return f"≤ {vbar[j]:g} (undetermined below)", float(vbar[j])
            e0, e1 = abs(err[i]), abs(err[j])
            x0, x1 = np.log(vbar[i]), np.log(vbar[j])
            t = 1.0
            if e0 > WITHIN > 0 and e1 > 0 and e0 != e1:
                t = (np.log(WITHIN) - np.log(e0)) / (np.log(e1) - np.log(e0))
            x = float(np.exp(x0 + min(max(t, 0.0), 1.0) * (x1 - x0)))
            return f"{vbar[j]:g} (crossing ≈ {x:.2g})", x
        j = i
    return f"all (≥ {vbar[j]:g})", float(vbar[j])


def _tilted_fit(x, y, u):
    """Exponent of a power-law fit of ``y`` over ``x`` and the largest change of it when each
    point moves by its relative uncertainty ``u`` tilted against the trend (a bound)."""
    from mdrflash.fit import fit_power_law
    e = fit_power_law(x, y, n_boot=0).exponent
    t = np.linspace(-1.0, 1.0, len(x))
    d = max(abs(fit_power_law(x, y * (1 + s * t * u), n_boot=0).exponent - e) for s in (1, -1))
    return e, d


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    ds = compute(quick, workers)
    an = analyse(ds)
    H, V, F, Rf, R = grid(quick)
    V = np.asarray(V)
    checks = []
    # ---- continuum isothermal refinement invariance (r = 2, 4, 8 against r = 1, per solve)
    cont = ds.sel(scheme="continuum")
    base = cont.sel(r=1)
    okc = cont["usable"].all("r")
    dev = 0.0
    dev_by = {}
    for solve in SOLVES:
        for name in ("mu", "contact", "indentation", "dT_mean", "dT_flash"):
            d = abs(cont[name] / base[name] - 1).where(okc & (base[name] != 0)).sel(solve=solve)
            dev_by[(solve, name)] = float(d.max())
            dev = max(dev, dev_by[(solve, name)])
    n_ok = int(okc.sum())
    # a thermal runaway has no state at any r (no_temperature at every r): not a failure
    runaway = (cont["status"] == int(Status.NO_TEMPERATURE)).all("r")
    n_run = int(runaway.sum())
    checks.append(C.check(
        "continuum_invariance", "[continuum] isothermal and thermal states on the same profile "
        "resampled at dx/2, dx/4, dx/8: max relative change of μ, z0, L_c, ΔT_mean, ΔT_flash",
        dev, INVARIANCE_TOL, bool(dev <= INVARIANCE_TOL and n_ok + n_run == base["mu"].size),
        criterion="max <= tol, every solve converged at every r or a runaway at every r",
        headline=True,
        detail=f"{n_ok} realisation-points × solves × 3 refinements ({n_run} thermal runaways, "
               "without a state at any r); the scheme is exact for "
               "the piecewise-linear profile, temperatures pointwise "
               "(:doc:`/model/continuum-thermal`); worst per observable, thermal: "
               + ", ".join(f"{OBS_TEXT.get(nm, 'z0/h')} {dev_by[('thermal', nm)]:.2g}"
                           for nm in ("mu", "contact", "indentation", "dT_mean", "dT_flash")),
        digits=3, source=f"data/{NAME}_solves.nc"))
    # ---- the paper scheme converges to the exact isothermal limit: observed order
    orders = {}
    for name in ("mu", "contact"):
        p = ds[name].sel(scheme="paper", solve="isothermal").where(
            ds["usable"].sel(scheme="paper", solve="isothermal")).mean("realisation")
        ref = an[f"{name}_limit"].sel(solve="isothermal")
        err = abs(p / ref - 1)
        big = (err.sel(r=1) > 1e-3) & (err.sel(r=8) > 0)
        logr = np.log(np.asarray(Rf, float))
        e = err.transpose("hurst", "vbar", "Fbar", "r").values.reshape(-1, len(Rf))
        sel = big.transpose("hurst", "vbar", "Fbar").values.ravel()
        fitted = [float(-np.polyfit(logr, np.log(row), 1)[0]) for row in e[sel]
                  if np.all(row > 0)]
        orders[name] = fitted
        an[f"{name}_paper_order"] = (("hurst", "vbar", "Fbar"), np.where(
            big.transpose("hurst", "vbar", "Fbar").values,
            -np.polyfit(logr, np.log(np.maximum(e.T, 1e-300)), 1)[0].reshape(
                big.transpose("hurst", "vbar", "Fbar").shape), np.nan))
    conv = [float(abs(ds[n].sel(scheme="paper", solve="isothermal").where(
        ds["usable"].sel(scheme="paper", solve="isothermal")).mean("realisation").sel(r=r)
        / an[f"{n}_limit"].sel(solve="isothermal") - 1).max()) for n in ("mu",) for r in Rf]
    checks.append(C.check(
        "paper_converges", "[paper] isothermal μ approaches the continuum (its dx → 0 limit): "
        "worst |μ/μ_limit − 1| at r = 8 over r = 1", conv[-1] / conv[0], 1.0,
        bool(conv[-1] < conv[0]), criterion="ratio < tol",
        detail="worst over H, v̄, F̄ of the realisation means: "
               + ", ".join(f"r={r}: {c:.3g}" for r, c in zip(Rf, conv)), digits=3,
        source=f"data/{NAME}_analysis.nc: mu_paper_error"))
    findings = []
    for name in ("mu", "contact"):
        o = np.asarray(orders[name])
        findings.append(C.finding(
            f"paper_order_{name}", f"[paper] observed order of convergence of the isothermal "
            f"{OBS_TEXT[name]} (median over points with > 0.1 % error at r = 1)",
            float(np.median(o)) if o.size else np.nan, digits=3,
            detail=(f"range {o.min():.2f} … {o.max():.2f} over {o.size} (H, v̄, F̄) points; "
                    "fit of log|paper/limit − 1| vs log r, r = 1 … 8" if o.size else
                    "no point with an error above 0.1 %"),
            source=f"data/{NAME}_analysis.nc: {name}_paper_order"))
    # ---- the paper scheme's coupled numbers converge to the continuum's (its dx → 0 limit)
    for name in ("mu", "dT_mean", "dT_flash"):
        err = abs(an[f"{name}_paper_error"].sel(solve="thermal"))
        e1 = float(err.sel(r=1).max())
        e8 = float(err.sel(r=Rf[-1]).max())
        findings.append(C.finding(
            f"paper_thermal_{name}", f"[paper] thermal {OBS_TEXT[name]}: worst |value/limit − 1| "
            f"at r = 1 and r = {Rf[-1]} (the limit: the continuum's, the same at every r)",
            e1, digits=3, headline=(name == "dT_flash"),
            detail=f"r = 1: {e1:.3g}, r = {Rf[-1]}: {e8:.3g}, over the (H, v̄, F̄) points "
                   "(realisation means); the paper scheme converges to the continuum's "
                   "refinement-invariant flash temperature",
            source=f"data/{NAME}_analysis.nc: {name}_paper_error"))
    checks.append(C.check(
        "paper_flash_converges", "[paper] thermal ΔT_flash approaches the continuum's: worst "
        f"|ΔT_flash/limit − 1| at r = {Rf[-1]} over r = 1",
        float(abs(an["dT_flash_paper_error"].sel(solve="thermal", r=Rf[-1])).max())
        / max(float(abs(an["dT_flash_paper_error"].sel(solve="thermal", r=1)).max()), 1e-300),
        1.0, bool(float(abs(an["dT_flash_paper_error"].sel(solve="thermal", r=Rf[-1])).max())
                  < float(abs(an["dT_flash_paper_error"].sel(solve="thermal", r=1)).max())),
        criterion="ratio < tol", digits=3,
        detail="worst over H, v̄, F̄ of the realisation means; the limit is the continuum "
               "scheme's flash temperature (refinement-invariant)",
        source=f"data/{NAME}_analysis.nc: dT_flash_paper_error"))
    # ---- thresholds: the v̄ above which the paper's r = 1 numbers are within 5 %
    rows = []
    agg = {}
    for solve in SOLVES:
        for name in OBS:
            for h in H:
                for f in F:
                    sel = dict(solve=solve, hurst=h, Fbar=f)
                    codes = an[f"{name}_class"].sel(**sel).values
                    err = an[f"{name}_paper_error"].sel(r=1, **sel).values
                    text, x = threshold(codes, err, V)
                    rows.append([solve, OBS_TEXT[name], h, f, text, x, "".join(codes),
                                 float(err[0]), float(err[-1])])
                    a = agg.setdefault((solve, name), {"max": -np.inf, "none": 0, "open": 0,
                                                       "n": 0, "never": []})
                    a["n"] += 1
                    if text.startswith("none"):
                        a["none"] += 1
                        a["never"].append(f"H={h:g}, F̄={f:g}")
                    elif np.isfinite(x):
                        a["max"] = max(a["max"], x)
                        a["open"] += text.startswith("≤")
                    else:
                        a["open"] += 1
    for (solve, name), a in agg.items():
        findings.append(C.finding(
            f"vbar_within5_{name}_{solve}", f"[paper] {solve} {OBS_TEXT[name]}: v̄ from which on "
            f"the paper's numbers stay within {100 * WITHIN:g} % of their dx → 0 limit "
            "(largest over the (H, F̄) that have one)",
            a["max"] if np.isfinite(a["max"]) else np.nan, digits=3,
            headline=(name == "mu" and solve == "thermal"),
            detail=f"over {a['n']} (H, F̄) pairs: {a['none']} not within even at "
                   f"v̄ = {V[-1]:g}" + (" (" + ", ".join(a["never"]) + ")" if a["never"] else "")
                   + f", {a['open']} undetermined or only bounded (the limit's uncertainty at "
                   "r = 8 straddles 5 %); per (H, F̄) and v̄ in the thresholds table",
            source=f"data/{NAME}_thresholds.csv"))
    thr = C.table(f"v̄ from which on the [paper] scheme's numbers at the paper's resolution "
                  f"(r = 1) stay within {100 * WITHIN:g} % of their dx → 0 limit; per v̄ "
                  f"({', '.join(f'{v:g}' for v in V)}): w within, o outside, ? undetermined "
                  "(the limit's uncertainty straddles 5 %), x the paper has no number (every "
                  "realisation excluded)",
                  ["solve", "observable", "hurst", "Fbar", "within_from_vbar",
                   "vbar_crossing", "per_vbar", "error_at_smallest_vbar",
                   "error_at_largest_vbar"], rows)
    # ---- exponents of Eq. 57 on the paper's numbers against the limit
    vcut = min(F, key=lambda x: abs(x - paper.FBAR_CUT))
    fcut = min(V, key=lambda x: abs(x - paper.VBAR_CUT))
    erows = []
    moved = []
    from mdrflash.fit import fit_power_law
    for solve in SOLVES:
        for key, name, along in (("beta_T", "dT_flash", "vbar"), ("alpha_T", "dT_flash", "Fbar"),
                                 ("beta_N", "contact", "vbar"), ("alpha_N", "contact", "Fbar")):
            for h in H:
                sel = {"solve": solve, "hurst": h}
                sel.update({"Fbar": vcut} if along == "vbar" else {"vbar": fcut})
                x = np.asarray(V if along == "vbar" else F, float)
                yp = an[f"{name}_paper"].sel(r=1, **sel).values
                yc = an[f"{name}_continuum"].sel(**sel)
                yl = an[f"{name}_limit"].sel(**sel).values
                ul = an[f"{name}_uncertainty"].sel(**sel).values
                ep = fit_power_law(x, yp, n_boot=0).exponent if np.isfinite(yp).all() else np.nan
                e1 = fit_power_law(x, yc.sel(r=1).values, n_boot=0).exponent \
                    if np.isfinite(yc.sel(r=1).values).all() else np.nan
                ok = np.isfinite(yl).all() and np.isfinite(ul).all() and ul.max() <= WITHIN
                el, de = _tilted_fit(x, yl, ul) if ok else (np.nan, np.nan)
                erows.append([solve, key, h, ep, e1, el, de, el - ep])
                if ok and np.isfinite(ep) and abs(el - ep) > max(0.05, de):
                    moved.append(f"{solve} {key} at H = {h:g}: {ep:.2f} → {el:.2f} (± {de:.2g})")
    etab = C.table(f"Exponents of Eq. 57 from this study (means over {R} realisations, whole "
                   f"grid ranges; vs v̄ at F̄ = {vcut:g}, vs F̄ at v̄ = {fcut:g}): [paper] "
                   "scheme at r = 1, [continuum] at r = 1, and the dx → 0 limit with the bound "
                   "of its uncertainty (nan: a limit on the range is not known to 5 %)",
                   ["solve", "exponent", "hurst", "paper_r1", "continuum_r1", "limit",
                    "limit_uncertainty", "limit_minus_paper"], erows)
    findings.append(C.finding(
        "exponents_moved", "exponents of Eq. 57 that move by > max(0.05, their limit's "
        "uncertainty) when the paper's numbers are replaced by their dx → 0 limit (count)",
        len(moved), digits=3,
        detail=("; ".join(moved) if moved else "none") + " (exponents whose limit is not known "
               "to 5 % on the whole range are not counted: see the table)",
        source=f"data/{NAME}_exponents.csv"))
    nsolve = int(ds.attrs["n_solves"])
    nfail = {s: int((~ds["usable"].sel(scheme=s)).sum()) for s in C.SCHEMES}
    for s in C.SCHEMES:
        findings.append(C.finding(
            f"excluded{C.suffix(s)}", f"{C.tag(s)}solves of the study excluded (no state within "
            "5 % of the target force)", nfail[s], digits=3,
            detail=f"of {nsolve // 2}; excluded realisations are left out of every mean of "
                   "their point (the comparison is paired)"))
    an.attrs = {"within": WITHIN, "realisations": R, "refinements": list(Rf),
                "reference": "continuum r = 1 where invariant, else Richardson extrapolation "
                "of the continuum from r = 4, 8 (order from r = 2, 4, 8) where it converges "
                "monotonically, else the continuum at r = 8 with its uncertainty"}
    th = {sv: next(f for f in findings if f["name"] == f"vbar_within5_mu_{sv}")
          for sv in SOLVES}
    grow = {}
    for sv in SOLVES:
        unc = an["dT_flash_uncertainty"].sel(solve=sv).transpose("hurst", ...).values
        hs = an["hurst"].values
        grow[sv] = {sign: (int(np.isinf(unc[sel]).sum()), int(unc[sel].size))
                    for sign, sel in (("rough", hs < 0), ("smooth", hs > 0))}
    lc = an["contact_paper_error"].sel(solve="isothermal", r=1)
    rough = lc["hurst"] < 0
    fail_c = ~ds["usable"].sel(scheme="continuum")
    first = None
    if bool(fail_c.any()):
        idx = np.argwhere(fail_c.values)[0]
        pt = {d: fail_c[d].values[i] for d, i in zip(fail_c.dims, idx)}
        first = (f"H = {pt['hurst']:g}, realisation {int(pt['realisation'])}, v̄ = "
                 f"{pt['vbar']:g}, F̄ = {pt['Fbar']:g}, r = {int(pt['r'])}, {pt['solve']} "
                 f"(status {Status(int(ds['status'].sel(scheme='continuum', **pt))).label})")
    findings.append(C.finding(
        "continuum_failures", "[continuum] solves of the study without a state (count)",
        nfail["continuum"], digits=3,
        detail=(f"first: {first}; reproducer at r = 1: mdrflash.slide(paper.profiles(H, "
                "realisation + 1)[realisation], paper.DX, paper.material(), vbar=v̄, Fbar=F̄, "
                "isothermal=False, scheme='continuum', strict=False)" if first else "none")))
    summary = (
        f"The paper's profile (n = 5000) resampled linearly at dx/r, r = {', '.join(map(str, Rf))} "
        f"(same v0, G, η0, F_N, λ*), {R} realisation(s) at H ∈ "
        f"{{{', '.join(f'{h:g}' for h in H)}}}, {len(V)} v̄ and {len(F)} F̄, both schemes, "
        f"isothermal and thermal. The continuum's state, isothermal and thermal, is the same at "
        f"every r (max relative change {dev:.2g}): it is the dx → 0 limit the paper scheme converges to "
        "(observed orders in the findings). The paper scheme's friction at small v̄ is a "
        f"discretisation artefact: its isothermal μ is within {100 * WITHIN:g} % of the limit "
        f"from v̄ ≈ {th['isothermal']['value']:.2g} on (the worst H and F̄), the thermal one "
        f"from v̄ ≈ {th['thermal']['value']:.2g} where it gets there at all ("
        + ("; ".join(agg[("thermal", "mu")]["never"]) + ": never within at v̄ ≤ "
           f"{V[-1]:g}" if agg[("thermal", "mu")]["never"] else "every (H, F̄) gets there")
        + "). The contact length is the other way round: the paper "
        "counts a whole site per contact, so at rough surfaces its isothermal L_c/L is "
        f"{float(lc.where(rough).isel(vbar=0).min()) + 1:.3g}–"
        f"{float(lc.where(rough).isel(vbar=0).max()) + 1:.3g}× the limit at the smallest v̄ and "
        f"{float(lc.where(rough).isel(vbar=-1).min()) + 1:.3g}–"
        f"{float(lc.where(rough).isel(vbar=-1).max()) + 1:.3g}× at the largest (over F̄), worst "
        "at high v̄ where the contacts shrink to the peaks. The continuum's temperatures are "
        "pointwise, so its thermal states are as refinement-invariant as its isothermal ones "
        f"(the flash temperature included: max change {dev_by[('thermal', 'dT_flash')]:.2g}); "
        "the paper scheme's flash temperatures converge to it. The exponents table refits "
        "Eq. 57 on the paper's r = 1 numbers and on the limits: what moves is listed in the "
        "findings.")
    return C.finish({"name": NAME, "title": "Discretisation — the paper scheme against its "
                     "dx → 0 limit", "quick": quick, "summary": summary,
                     "parameters": {"hurst": list(H), "vbar": list(V), "Fbar": list(F),
                                    "refinements": list(Rf), "realisations": R,
                                    "lambda_star": paper.LAMBDA_STAR, "power": "paper",
                                    "within": WITHIN,
                                    "invariance_tol": INVARIANCE_TOL},
                     "checks": checks, "findings": findings,
                     "tables": {"thresholds": thr, "exponents": etab},
                     "data": {"solves": ds, "analysis": an},
                     "timings": {"solves_s": ds.attrs["seconds"]}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    an = result["data"]["analysis"]
    H = an["hurst"].values
    V = an["vbar"].values
    F = an["Fbar"].values
    figs = []
    # 1. error of the paper's r = 1 numbers against the limit, vs v̄
    fig, axs = plt.subplots(len(SOLVES), len(OBS), figsize=(4.0 * len(OBS), 7.6),
                            squeeze=False, constrained_layout=True)
    hc = plt.cm.coolwarm(np.linspace(0, 1, len(H)))
    styles = ("o-", "s--", "^:", "v-.", "d-")
    for t, solve in enumerate(SOLVES):
        for o, name in enumerate(OBS):
            ax = axs[t, o]
            for c, h in enumerate(H):
                for b, f in enumerate(F):
                    e = an[f"{name}_paper_error"].sel(solve=solve, hurst=h, Fbar=f, r=1).values
                    ax.plot(V, np.clip(np.abs(e), 1e-4, 1e3), styles[b % len(styles)],
                            color=hc[c], ms=3.5, lw=1,
                            label=f"H = {h:g}, F̄ = {f:g}" if (t, o) == (0, 0) else None)
            ax.axhline(WITHIN, color="k", lw=0.8, ls=":")
            ax.set(xscale="log", yscale="log", xlabel="v̄ (at r = 1)", ylim=(5e-5, 2e3),
                   ylabel="|[paper] r=1 / limit − 1|", title=f"{solve}: {OBS_TEXT[name]}")
    axs[0, 0].legend(fontsize=6, ncol=2)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    figs.append({"file": str(p), "caption": "Distance of the [paper] scheme's numbers at the "
                 "paper's resolution (r = 1) from their dx → 0 limit, vs v̄ (colour: H, marker "
                 "and line: F̄), isothermal (top) and thermal (bottom); dotted: 5 %; clipped to "
                 "1e-4 … 1e3. Missing points: no limit (still growing with r at r = 8) or no "
                 "paper number (every realisation excluded)."})
    # 2. refinement curves at a few points: value(r)/limit for both schemes
    from matplotlib.ticker import NullLocator
    pts = [(h, V[0], F[0]) for h in H] + [(h, 1.0 if 1.0 in V else V[len(V) // 2], F[-1])
                                          for h in H]
    fig, axs = plt.subplots(2, len(OBS), figsize=(4.2 * len(OBS), 7.5), squeeze=False,
                            constrained_layout=True)
    pc = plt.cm.tab10(np.arange(len(pts)))
    r = an["r"].values
    for t, solve in enumerate(SOLVES):
        for o, name in enumerate(OBS):
            ax = axs[t, o]
            for k, (h, v, f) in enumerate(pts):
                lim = float(an[f"{name}_limit"].sel(solve=solve, hurst=h, vbar=v, Fbar=f))
                if not np.isfinite(lim):
                    lim = float(an[f"{name}_continuum"].sel(solve=solve, hurst=h, vbar=v, Fbar=f,
                                                            r=8))
                for s, st in (("paper", "o-"), ("continuum", "s--")):
                    y = an[f"{name}_{s}"].sel(solve=solve, hurst=h, vbar=v, Fbar=f).values
                    ax.plot(r, np.clip(y / lim, 1e-3, 1e3), st, color=pc[k], ms=4, lw=1,
                            label=f"H={h:g}, v̄={v:g}, F̄={f:g}" if s == "paper" else None)
            ax.axhline(1, color="k", lw=0.6)
            ax.set_xscale("log", base=2)
            ax.set_yscale("log")
            ax.set(xticks=list(r), xticklabels=[str(int(x)) for x in r],
                   xlabel="refinement r (dx/r)", ylabel="value / limit (or / continuum r=8)",
                   title=f"{solve} {OBS_TEXT[name]}: o [paper], s [continuum]")
            ax.xaxis.set_minor_locator(NullLocator())
            ax.title.set_fontsize(9)
    axs[0, 0].legend(fontsize=6)
    p = C.save_png(fig, f"{outdir}/{NAME}_refinement.png", result, "refinement")
    figs.append({"file": str(p), "caption": "Refinement curves at six points: each observable "
                 "over its dx → 0 limit (where it is not resolved, over the continuum at r = 8) "
                 "against r, [paper] scheme (circles) and [continuum] scheme (squares); "
                 "isothermal (top) and thermal (bottom)."})
    return figs


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
