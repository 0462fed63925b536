"""The continuum scheme's claims (:doc:`/model/continuum`), checked in every solve of the report's sweeps.

1. **Energy balance in every state.** With the dissipated power the dampers dissipate exactly
   the input power, ``Σp = F_x v0``; with the paper power ``Σp = F_x v0 + E_free`` (the
   elastic energy released at the free parts, ``released_power``). From the stored sweep
   variables: ``energy_residual = (F_x v0 − Σp)/(F_x v0)``, so the identities read
   ``energy_residual = 0`` and ``energy_residual + E_free/(F_x v0) = 0``. Tolerance 1e-12 of
   the largest power the sum contains: a sum of floating-point numbers is exact only to ε
   times its largest terms, and the reversible elastic power in the site powers (paper power)
   and in the site forces (``F_x``) is ``κ = |z0|/(v̄ dx g)`` times ``F_x v0`` (the
   cancellation ratio already used by the power-model check), so the criterion is
   ``|identity| <= 1e-12 max(1, κ)``. The worst solve is re-run and its actual gross power
   ``Σ|p_i|/(F_x v0)`` reported next to κ. The raw maxima are findings.
2. **Self-consistency where the paper scheme has none.** The issue's claim: on the maps and
   cuts of Figs. 4-8 (λ* = 1e-6 W/(m K)), and on the power-model and friction-point sweeps of
   the same coupling, every continuum thermal solve converged (zero excluded solves at every
   point), meets its force to the solver tolerance and every site equation to 1e-12
   (``residual``: the contact parts' temperature equations with pointwise temperatures,
   docs: model/continuum-thermal). A solve whose state does not exist (thermal runaway: a
   contact part's or, with the paper power, free material's temperature has no root below
   the admissible cap; status ``no_temperature``, its segment named) is counted apart, as
   a finding with its reproducer.
3. **Beyond the claim** (stated, not judged): Fig. 5's sweeps (λ* = 1e-4 W/(m K), v̄ up to
   1000, ΔT/T0 up to ~100) and the coupling study's strong couplings. Their failures are
   counted with a reproducer of the first one.
"""

import json
import time

import numpy as np

from mdrflash import paper
from mdrflash.status import Status

from . import _common as C

NAME = "check_continuum"
ENERGY_TOL = 1e-12
RESIDUAL_TOL = 1e-12
FORCE_TOL = 1e-10


def claim_configs(quick):
    """The continuum sweeps of the claim: maps (Figs. 4, 6; thermal and isothermal), cuts
    (Figs. 7, 8), power models, friction points (all at λ* = 1e-6 W/(m K))."""
    from .check_power_models import configs as power_configs
    from .check_thermal_friction import point_configs
    from .fig4_friction_map import map_config
    from .fig7_cuts import configs as cut_configs
    s = "continuum"
    return [map_config(quick, scheme=s), map_config(quick, isothermal=True, scheme=s),
            *cut_configs(quick, s).values(), *power_configs(quick, s).values(),
            *point_configs(quick, s).values()]


def beyond_configs(quick):
    """The continuum sweeps beyond the claim: Fig. 5's and the coupling study's other Λ."""
    from .check_coupling import configs as coupling_configs
    from .fig5_mean_temperature import configs as fig5_configs
    out = list(fig5_configs(quick, "continuum").values())
    for label, pair in coupling_configs(quick, "continuum").items():
        if label != "paper":
            out += list(pair.values())
    return out


def _power(ds, cfg):
    """The power model of every solve (a DataArray or a str)."""
    return ds["power"] if "power" in ds.dims else cfg.power


def energy_terms(ds, cfg):
    """Per solve: the identity's residual (``energy_residual`` [+ E_free/(F_x v0)]) and κ."""
    import xarray as xr
    tau0 = cfg.viscosity / cfg.shear_modulus
    v0 = ds["vbar"] * cfg.dx / tau0
    work = ds["tangential_force"] * v0
    paper_power = xr.DataArray(_power(ds, cfg) == "paper") if isinstance(_power(ds, cfg), str) \
        else (ds["power"] == "paper")
    ident = ds["energy_residual"] + xr.where(paper_power, ds["released_power"] / work, 0.0)
    kappa = abs(ds["indentation"]) / (ds["vbar"] * cfg.dx * ds["rms_slope"])
    return abs(ident), kappa, paper_power


def _first(mask, ds):
    """Coordinates of the first True entry of ``mask`` (dict) or None."""
    idx = np.argwhere(mask.values)
    if not len(idx):
        return None
    return {d: (ds[d].values[i].item() if hasattr(ds[d].values[i], "item") else ds[d].values[i])
            for d, i in zip(mask.dims, idx[0])}


def reproducer(cfg, point):
    """A one-line reproducer of one solve of a report sweep (the same profile, parameters)."""
    lam = cfg.lambda_star
    power = point.get("power", cfg.power)
    return (f"mdrflash.slide(paper.profiles({point['hurst']:g}, {point['realisation'] + 1})"
            f"[{point['realisation']}], paper.DX, paper.material({lam:g}), vbar={point['vbar']:g}, "
            f"Fbar={point['Fbar']:g}, isothermal={bool(cfg.isothermal)}, power={power!r}, "
            "scheme='continuum', strict=False)")


def _survey(cfgs, workdir, workers):
    """Per sweep: counts, energy identity, self-consistency; and the worst solves."""
    rows, worst = [], {"energy": (-1.0, None, None), "raw": (-1.0, None, None)}
    tot = {"solves": 0, "states": 0, "excluded": 0, "thermal": 0, "converged_thermal": 0,
           "runaway": 0, "first_runaway": None,
           "energy_raw_max": 0.0, "energy_norm_max": 0.0, "energy_raw_kappa_le1": 0.0,
           "n_raw_above": 0, "kappa_min_above": np.inf, "residual_max": 0.0, "force_max": 0.0, "first_failure": None,
           "points_with_excluded": 0, "points": 0}
    for cfg in cfgs:
        ds = C.sweep(cfg, workdir=workdir, workers=workers)
        have = ds["status"] >= 0
        state = have & C.usable(ds)
        ident, kappa, _ = energy_terms(ds, cfg)
        norm = ident / np.maximum(1.0, kappa)
        e_raw = float(ident.where(state).max())
        e_norm = float(norm.where(state).max())
        if e_norm > worst["energy"][0]:
            worst["energy"] = (e_norm, cfg, _first(norm.where(state) == e_norm, ds))
        if e_raw > worst["raw"][0]:
            worst["raw"] = (e_raw, cfg, _first(ident.where(state) == e_raw, ds))
        thermal = bool(cfg.thermal and not cfg.isothermal)
        # a thermal runaway (no state below the admissible cap: no_temperature, the segment
        # named) is the model's answer that the state does not exist, not a solver failure
        runaway = (ds["status"] == int(Status.NO_TEMPERATURE)) if thermal else \
            (ds["status"] != ds["status"])
        n_run = int(runaway.sum())
        tot["runaway"] += n_run
        if n_run and tot["first_runaway"] is None:
            tot["first_runaway"] = (cfg, _first(runaway, ds), "no_temperature")
        failed = C.failed(ds) & ~runaway
        n_fail = int(failed.sum())
        res_max = float(ds["residual"].where(ds["converged"]).max()) if thermal else np.nan
        frc = float(abs(ds["force_residual"]).where(ds["converged"]).max())
        codes = {Status(int(s)).label: int((ds["status"] == s).sum())
                 for s in np.unique(ds["status"].values)}
        per_point = failed.any("realisation")
        tot["points"] += int(per_point.size)
        tot["points_with_excluded"] += int(per_point.sum())
        tot["solves"] += int(ds["status"].size)
        tot["states"] += int(state.sum())
        tot["excluded"] += n_fail
        if thermal:
            tot["thermal"] += int(ds["status"].size) - n_run
            tot["converged_thermal"] += int(ds["converged"].sum())
            tot["residual_max"] = max(tot["residual_max"], res_max)
        tot["force_max"] = max(tot["force_max"], frc)
        tot["energy_raw_max"] = max(tot["energy_raw_max"], e_raw)
        tot["energy_norm_max"] = max(tot["energy_norm_max"], e_norm)
        tot["energy_raw_kappa_le1"] = max(tot["energy_raw_kappa_le1"], float(
            ident.where(state & (kappa <= 1.0)).max()) if bool((state & (kappa <= 1.0)).any())
            else 0.0)
        above = state & (ident > ENERGY_TOL)
        tot["n_raw_above"] += int(above.sum())
        if bool(above.any()):
            tot["kappa_min_above"] = min(tot["kappa_min_above"], float(kappa.where(above).min()))
        if n_fail and tot["first_failure"] is None:
            pt = _first(failed, ds)
            tot["first_failure"] = (cfg, pt, Status(int(ds["status"].sel(
                {k: v for k, v in pt.items()}).item())).label)
        rows.append([cfg.name, "thermal" if thermal else "isothermal",
                     "+".join(cfg.power) if isinstance(cfg.power, tuple) else cfg.power,
                     float(cfg.lambda_star), int(ds["status"].size), n_fail,
                     int(per_point.sum()), json.dumps(codes), e_raw, e_norm, res_max, frc])
    return rows, tot, worst


def _gross(cfg, point):
    """Re-run one solve: ``(gross, |identity|)`` of its state, ``gross`` the larger of
    ``Σ|p_i|/(F_x v0)`` and ``Σ|f_i D_i|/|F_x|`` (the sums the identity is made of)."""
    import mdrflash
    z = paper.profiles(point["hurst"], point["realisation"] + 1)[point["realisation"]]
    power = point.get("power", cfg.power)
    r = mdrflash.slide(z, paper.DX, paper.material(cfg.lambda_star), vbar=point["vbar"],
                       Fbar=point["Fbar"], isothermal=bool(cfg.isothermal), power=power,
                       scheme="continuum", strict=False)
    work = r.tangential_force * r.velocity
    extra = r.released_power if power == "paper" else 0.0
    slope = (z - np.roll(z, -1)) / paper.DX
    gross = max(np.sum(np.abs(r.p)) / work,
                np.sum(np.abs(r.f * slope)) / abs(r.tangential_force))
    return float(gross), float(abs(np.sum(r.p) - work - extra) / work)


def run(quick=False, *, workdir=None, workers=None):
    t0 = time.perf_counter()
    claim = claim_configs(quick)
    beyond = beyond_configs(quick)
    rows_c, tc, wc = _survey(claim, workdir, workers)
    rows_b, tb, wb = _survey(beyond, workdir, workers)
    checks, findings = [], []
    # ---- energy balance: every state of every continuum sweep
    e_norm = max(tc["energy_norm_max"], tb["energy_norm_max"])
    w = wc["raw"] if wc["raw"][0] >= wb["raw"][0] else wb["raw"]
    gross, again = _gross(w[1], w[2]) if w[2] is not None else (np.nan, np.nan)
    n_states = tc["states"] + tb["states"]
    checks.append(C.check(
        "energy_balance", "[continuum] energy balance in every state (dissipated: Σp = F_x v0; "
        "paper power: Σp = F_x v0 + E_free), relative to the largest power summed",
        e_norm, ENERGY_TOL, e_norm <= ENERGY_TOL,
        criterion="max |identity|/max(1, κ) <= tol",
        detail=f"{n_states} states of {len(claim) + len(beyond)} continuum sweeps; κ = |z0|/(v̄ dx "
               "g) is the ratio of the reversible elastic power to F_x v0 (its cancellation "
               "limits any floating-point sum); the solve with the largest raw |identity|, "
               f"re-run: |identity| = {again:.3g} of F_x v0, gross power (Σ|p_i|/(F_x v0) or "
               f"Σ|f_i D_i|/|F_x|) = {gross:.4g} against κ = {_kappa_at(w):.4g}, so the "
               f"residual is {again / max(gross, 1.0):.2g} of the gross power; at "
               f"({_fmt_point(w[2])}) of sweep {w[1].name if w[1] else '–'}",
        digits=3, headline=True, source="sweeps/*_continuum.nc: energy_residual, released_power"))
    findings += [
        C.finding("energy_raw_max", "[continuum] largest |identity| (relative to F_x v0) over "
                  "every state", max(tc["energy_raw_max"], tb["energy_raw_max"]), digits=3,
                  detail=f"{tc['n_raw_above'] + tb['n_raw_above']} of {n_states} states above "
                         f"{ENERGY_TOL:g} before scaling by κ, all at κ ≥ "
                         f"{min(tc['kappa_min_above'], tb['kappa_min_above']):.3g} (full contact "
                         "at Fig. 5's high force, smooth surfaces at high load)"),
        C.finding("energy_raw_max_kappa1", "[continuum] largest |identity| where κ <= 1 "
                  "(no cancellation)", max(tc["energy_raw_kappa_le1"], tb["energy_raw_kappa_le1"]),
                  digits=3),
    ]
    # ---- self-consistency on the claim's sweeps
    checks.append(C.check(
        "no_excluded_solve", "[continuum] excluded solves on the maps, cuts, power-model and "
        "friction-point sweeps (λ* = 1e-6 W/(m K)), thermal runaways apart", tc["excluded"],
        0.0, tc["excluded"] == 0, criterion="count == tol",
        detail=f"{tc['solves']} solves at {tc['points']} points; points with an excluded solve: "
               f"{tc['points_with_excluded']}; thermal runaways (no state below the admissible "
               f"temperature cap, the segment named: a finding below): {tc['runaway']}"
               + (f"; first: {tc['first_failure'][2]} at {_fmt_point(tc['first_failure'][1])} of "
                  f"{tc['first_failure'][0].name}: {reproducer(*tc['first_failure'][:2])}"
                  if tc["first_failure"] else ""),
        digits=3, headline=True, source="sweeps/{map,vbar_cut,Fbar_cut,...}_continuum.nc: status"))
    checks.append(C.check(
        "every_thermal_solve_converged", "[continuum] thermal solves converged (fraction) where "
        "a state exists, same sweeps", tc["converged_thermal"] / max(tc["thermal"], 1), 1.0,
        tc["converged_thermal"] == tc["thermal"], criterion="fraction == tol",
        detail=f"{tc['converged_thermal']} of {tc['thermal']} (status converged: force to the "
               "solver tolerance, every contact part's temperature equation solved); "
               f"{tc['runaway']} further solves have no state (thermal runaway)", digits=4))
    fr = tc["first_runaway"]
    findings.append(C.finding(
        "claim_runaways", "[continuum] thermal solves without a state (runaway: a contact part or "
        "free material hotter than the admissible cap), maps, cuts, power-model and "
        "friction-point sweeps", tc["runaway"], digits=3,
        detail=(f"first: at {_fmt_point(fr[1])} of {fr[0].name}: {reproducer(*fr[:2])}"
                if fr else "none")))
    checks.append(C.check(
        "site_equations", "[continuum] thermal self-consistency residual of every converged "
        "thermal solve, same sweeps", tc["residual_max"], RESIDUAL_TOL,
        tc["residual_max"] <= RESIDUAL_TOL, criterion="max residual <= tol",
        detail="dissipated power max |θc − 1 − K_c Δ² t0 φ(θc)| over the contact parts; paper "
               "power the same equation at each part's hottest end", digits=3,
        source="sweeps/*_continuum.nc: residual"))
    checks.append(C.check(
        "force_met", "[continuum] |Σf − F_N|/F_N of every converged solve, same sweeps",
        tc["force_max"], FORCE_TOL, tc["force_max"] <= FORCE_TOL, criterion="max <= tol",
        detail="no force jumps: every target force is met to the solver tolerance", digits=3,
        source="sweeps/*_continuum.nc: force_residual"))
    # ---- beyond the claim
    ff = tb["first_failure"]
    findings += [
        C.finding("beyond_excluded", "[continuum] solves excluded beyond the claim (Fig. 5 at "
                  "λ* = 1e-4 W/(m K) up to v̄ = 1000; the coupling study's other Λ)",
                  tb["excluded"], digits=3,
                  detail=f"of {tb['solves']} ({100 * tb['excluded'] / max(tb['solves'], 1):.3g} %) "
                         f"at {tb['points_with_excluded']} of {tb['points']} points"
                  + (f"; first: {ff[2]} at {_fmt_point(ff[1])} of {ff[0].name}: "
                     f"{reproducer(*ff[:2])}" if ff else ""),
                  headline=True),
        C.finding("beyond_residual_max", "[continuum] largest thermal self-consistency residual "
                  "beyond the claim (converged solves)", tb["residual_max"], digits=3,
                  detail="the residual is absolute in units of T0; at ΔT/T0 of 10-100 "
                         "(Fig. 5 at v̄ ≥ 100) the temperatures themselves are that large"),
    ]
    tab = C.table("Every continuum sweep of the report: solves, excluded solves (no state within "
                  "5 % of the target force) and the points they fall on, status counts, the "
                  "energy identity (raw max relative to F_x v0, and relative to the gross power), "
                  "the site-equation residual and the force residual",
                  ["sweep", "solve", "power", "lambda_star", "solves", "excluded",
                   "points_with_excluded", "status_counts", "energy_identity_max",
                   "energy_identity_over_gross_max", "site_residual_max", "force_residual_max"],
                  [["claim"] + r for r in rows_c] + [["beyond"] + r for r in rows_b])
    tab["columns"].insert(0, "scope")
    summary = (
        f"Every continuum solve of the report, {tc['solves'] + tb['solves']} in "
        f"{len(claim) + len(beyond)} sweeps. Energy balance: the dissipated power equals F_x v0 "
        "and the paper power F_x v0 + E_free in every state, to "
        f"{e_norm:.2g} of the largest power summed (raw: "
        f"{max(tc['energy_raw_max'], tb['energy_raw_max']):.2g} of F_x v0, where the reversible "
        "elastic power is κ ≫ 1 times F_x v0). On the maps, cuts and the other sweeps at the "
        f"paper set's coupling: {tc['excluded']} excluded solves, "
        f"{tc['converged_thermal']} of {tc['thermal']} thermal solves converged, site equations "
        f"to {tc['residual_max']:.2g}"
        + (" — the issue's claim holds." if tc["excluded"] == 0 and
           tc["residual_max"] <= RESIDUAL_TOL else " — the issue's claim FAILS here (see the "
           "checks and the reproducer).")
        + f" Beyond it (Fig. 5 up to v̄ = 1000, the coupling study's strong Λ): {tb['excluded']} "
        "excluded solves, all where the heating is extreme (a reproducer of the first is in the "
        "findings).")
    return C.finish({"name": NAME, "title": "Continuum scheme — energy balance and "
                     "self-consistency in every solve", "quick": quick, "summary": summary,
                     "parameters": {"claim": [c.name for c in claim],
                                    "beyond": [c.name for c in beyond],
                                    "energy_tol": ENERGY_TOL, "residual_tol": RESIDUAL_TOL,
                                    "force_tol": FORCE_TOL},
                     "checks": checks, "findings": findings, "tables": {"sweeps": tab}}, t0)


def _kappa_at(w):
    _, cfg, pt = w
    if pt is None:
        return np.nan
    ds = C.sweep(cfg)
    sel = {k: v for k, v in pt.items()}
    return float(abs(ds["indentation"].sel(sel)) / (pt["vbar"] * cfg.dx * ds["rms_slope"].sel(sel)))


def _fmt_point(pt):
    if not pt:
        return "–"
    return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in pt.items())


def plot(result, outdir):
    plt = C.pyplot()
    tab = result["tables"]["sweeps"]
    cols = tab["columns"]
    rows = tab["rows"]
    names = [r[cols.index("sweep")] for r in rows]
    fig, axs = plt.subplots(1, 2, figsize=(13, 0.28 * len(rows) + 1.6), constrained_layout=True)
    y = np.arange(len(rows))
    e = [max(r[cols.index("energy_identity_over_gross_max")], 1e-18) for r in rows]
    raw = [max(r[cols.index("energy_identity_max")], 1e-18) for r in rows]
    axs[0].barh(y, raw, color="0.75", label="|identity|/(F_x v0)")
    axs[0].barh(y, e, color="tab:blue", height=0.5, label="|identity|/max(F_x v0, gross power)")
    axs[0].axvline(ENERGY_TOL, color="k", ls=":", lw=1, label=f"tol {ENERGY_TOL:g}")
    axs[0].set(xscale="log", yticks=y, xlabel="max over the sweep's states",
               title="[continuum] energy identity per sweep")
    axs[0].set_yticklabels(names, fontsize=7)
    axs[0].legend(fontsize=7)
    ex = [r[cols.index("excluded")] / r[cols.index("solves")] for r in rows]
    axs[1].barh(y, ex, color=["tab:green" if r[0] == "claim" else "tab:orange" for r in rows])
    axs[1].set(yticks=y, xlabel="excluded fraction of the sweep's solves",
               title="[continuum] excluded solves (green: the claim's sweeps, orange: beyond)")
    axs[1].set_yticklabels(names, fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Continuum scheme, per sweep of the report: the largest "
             "energy-identity residual (grey raw, blue relative to the gross power) and the "
             "excluded fraction of the solves."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
