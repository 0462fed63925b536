"""Flash temperatures against the 3D half-space: the FEM on the contacts the chain produces
(PHYSICS.md §9).

For real chain states (the paper's set-up, H ∈ {0, 0.7, 2}, v̄ up to 10, F̄ = 5, thermal, both
power models) every chosen contact's symmetrised heat line density ``q1 = p_i/dx`` is mapped to
the disk flux ``q3`` of the MDR pair and solved by the FEM on the half-space (conductivity λ*):

* at Pe = 0 (axisymmetric) the FEM must return the Winkler temperatures mapped by ``T3``
  (mean and maximum of the disk): the check of the Winkler picture on real heat;
* at Pe = v0 a/(2κ) > 0 (3D, the elastomer streaming past the contact), κ chosen per contact
  so that Pe runs over 0.01-10, the FEM's mean and maximum against the Winkler ``T3`` and the
  Péclet-aware ``T3/g`` (fixed heat, ``g = peclet_conductance_factor`` of the contact's own
  heat). The 3D FEM is corrected by its own same-mesh Pe = 0 error (``× T3/FEM(0)``), which
  removes the shared discretisation error (up to 13 % on the maximum, at the cusps of ``T3``).

Rubber-like parameters (κ = 1e-7 m²/s, v0 from 1 mm/s to 1 m/s): the chain's flash temperature
with each conductance (Winkler, Péclet-aware) and each partition (series Eq. 37, parallel §9),
for a counter body with λ_rigid = 3 λ_elastomer and λ* = 1e-6 W/(m K). Only the Winkler/series
column is a chain solve; the others are fixed-heat estimates (the site temperatures of each
contact scaled by λ*/λ_eff) until ``slide(..., conductance="peclet")`` and
``Material(partition=...)`` exist (TODO of the lead, see the report).
"""

import time

import numpy as np

from validation import _common as C

NAME = "check_fem_state"
#: the chain states (quick: one per H); realisation seed of the profile
STATES = {True: [(0.0, 1.0, "paper"), (0.7, 1.0, "paper"), (2.0, 1.0, "paper")],
          False: [(h, vb, pw) for h in (0.0, 0.7, 2.0) for vb in (1.0, 10.0) for pw in ("paper", "dissipated")]}
N_SITES = {True: 512, False: 1024}
CONTACTS_PER_STATE = {True: 1, False: 2}
PECLETS = {True: (0.1, 1.0, 10.0), False: (0.01, 0.1, 0.3, 1.0, 3.0, 10.0)}
FEM_OPTIONS = {True: {"base_cells": 10}, False: {}}
FBAR = 5.0
SEED = 3
#: rubber-like diffusivity [m²/s] and conductivity [W/(m K)] (ρc = 2e6 J/(m³ K)), the
#: velocities of the flash-temperature table [m/s], the counter body's conductivity ratio
RUBBER_KAPPA = 1e-7
RUBBER_LAMBDA = 0.2
RUBBER_V0 = (1e-3, 1e-2, 1e-1, 1.0)
RIGID_OVER_ELASTOMER = 3.0
#: the issue's targets for the Péclet-aware chain (Pe <= 10)
MEAN_TARGET = 0.05
MAX_TARGET = 0.10


def _material(lambda_star=C.LAMBDA_STAR):
    return C.material(lambda_star)


def _states(quick):
    import mdrflash as m
    from mdrflash.conduction import provisional_state

    out = []
    for hurst, vbar, power in STATES[quick]:
        z = m.self_affine_profile(N_SITES[quick], C.PAPER["dx"], C.PAPER["rms_height"], hurst, seed=SEED)
        st = provisional_state(z, C.PAPER["dx"], _material(), vbar=vbar, Fbar=FBAR, isothermal=False, power=power)
        out.append(((hurst, vbar, power), z, st))
    return out


def _rubber_rows(quick):
    """Flash temperature [K] at rubber-like κ for v0 over 1 mm/s .. 1 m/s, per conductance and partition."""
    import mdrflash as m
    from mdrflash.conduction import (chain_contacts, interface_conductivity, peclet_conductance_factor,
                                     provisional_state)

    le = RUBBER_LAMBDA
    lr = RIGID_OVER_ELASTOMER * le
    mat = m.Material(C.PAPER["shear_modulus"], C.PAPER["viscosity"], lambda_elastomer=le, lambda_rigid=lr,
                     T0=C.PAPER["T0"], activation=C.PAPER["activation"])
    z = m.self_affine_profile(N_SITES[quick], C.PAPER["dx"], C.PAPER["rms_height"], 0.7, seed=SEED)
    rows = []
    for v0 in RUBBER_V0:
        try:
            st = provisional_state(z, C.PAPER["dx"], mat, velocity=v0, Fbar=FBAR, isothermal=False)
        except m.ConvergenceError as exc:
            rows.append([v0, v0 * C.PAPER["viscosity"] / C.PAPER["shear_modulus"] / C.PAPER["dx"]] + [np.nan] * 7
                        + [f"no self-consistent state: {exc}"])
            continue
        heat = chain_contacts(st)
        lam_star = st.material.lambda_star
        free = ~np.asarray(st.contact, dtype=bool)
        free_flash = float(np.max(st.T[free] - st.material.T0)) if free.any() else 0.0
        est = {}
        for conductance in ("winkler", "peclet"):
            for partition in ("series", "parallel"):
                flash = 0.0
                for c in heat.contacts:
                    pe = min(c.peclet(v0, RUBBER_KAPPA), 100.0)
                    g = peclet_conductance_factor(pe, profile=c.heat) if conductance == "peclet" else 1.0
                    lam = interface_conductivity(le, lr, g, partition)
                    flash = max(flash, c.chain_max_dT * lam_star / lam)
                est[(conductance, partition)] = max(flash, free_flash)
        pes = [c.peclet(v0, RUBBER_KAPPA) for c in heat.contacts]
        rows.append([v0, v0 * C.PAPER["viscosity"] / C.PAPER["shear_modulus"] / C.PAPER["dx"], float(st_flash(st)),
                     est[("winkler", "series")], est[("winkler", "parallel")], est[("peclet", "series")],
                     est[("peclet", "parallel")], float(np.max(pes)), float(np.median(pes)), len(heat.contacts)])
        rows[-1].append("full contact (one periodic band; the disk image is formal)"
                        if any(c.full_ring for c in heat.contacts) else "")
    return rows, {"lambda_elastomer": le, "lambda_rigid": lr}


def st_flash(st):
    """The chain's flash temperature rise ``max_i (T_i - T0)`` [K]."""
    return np.max(st.T - st.material.T0)


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    from fem_reference import chain
    from mdrflash.conduction import chain_contacts, peclet_conductance_factor
    t0 = time.perf_counter()
    lam = C.LAMBDA_STAR
    pes = PECLETS[quick]
    rows, pe0_rows, fields, states = [], [], {}, {}
    outside = []
    hottest = None
    for (hurst, vbar, power), z, st in _states(quick):
        heat = chain_contacts(st)
        outside.append([hurst, vbar, power, heat.heat_outside_contacts_fraction, len(heat.contacts)])
        key = f"H{hurst:g}_v{vbar:g}_{power}"
        from validation._common import chain_state
        states[key] = {**chain_state(z, C.PAPER["dx"], _slide_like(st), hurst=hurst, vbar=vbar, power=power)}
        for c in heat.hottest(CONTACTS_PER_STATE[quick]):
            r0 = chain.contact_fem(c, 0.0, lam)  # axisymmetric, aligned default mesh
            w = c.winkler_disk()
            pe0_rows.append([hurst, vbar, power, int(c.sites.size), c.half_width, w["mean_dT"], w["max_dT"],
                             r0.mean_temperature, r0.max_temperature, r0.mean_temperature / w["mean_dT"] - 1,
                             r0.max_temperature / w["max_dT"] - 1, c.heat_asymmetry])
            for row in chain.peclet_factor_study([c], pes, lam, **FEM_OPTIONS[quick]):
                g = float(peclet_conductance_factor(row["peclet"], profile=c.heat))
                v0 = C.PAPER["dx"] * vbar * C.PAPER["shear_modulus"] / C.PAPER["viscosity"]
                rows.append([hurst, vbar, power, int(c.sites.size), c.half_width, row["peclet"],
                             v0 * c.half_width / (2 * row["peclet"]), g,
                             row["fem_mean_corrected"] / row["t3_mean"], row["fem_max_corrected"] / row["t3_max"],
                             row["fem_mean_corrected"] / (row["t3_mean"] / g),
                             row["fem_max_corrected"] / (row["t3_max"] / g),
                             row["fem_mean"] / row["fem_mean_corrected"] - 1])
            if hottest is None or c.chain_max_dT > hottest[0].chain_max_dT:
                hottest = (c, key)
    t1 = time.perf_counter()
    c, key = hottest
    field = chain.contact_fem(c, 1.0, lam, **FEM_OPTIONS[quick])
    fields["hottest_contact_pe1_3d"] = field
    t2 = time.perf_counter()
    rubber, rubber_params = _rubber_rows(quick)
    t3 = time.perf_counter()

    R = np.array([r[5:] for r in rows], dtype=float)
    pe_all, ratio_mean_w, ratio_max_w, ratio_mean_p, ratio_max_p = R[:, 0], R[:, 3], R[:, 4], R[:, 5], R[:, 6]
    err_mean = np.abs(1.0 / ratio_mean_p - 1.0)  # Péclet-aware / FEM - 1
    err_max = np.abs(1.0 / ratio_max_p - 1.0)
    P0 = np.array([r[9:11] for r in pe0_rows], dtype=float)
    worst_mean = float(np.max(err_mean))
    worst_max = float(np.max(err_max))
    small = pe_all <= 0.1 + 1e-12
    small_max = float(np.max(err_max[small])) if np.any(small) else float(np.max(err_max[pe_all == pe_all.min()]))
    pe_max_ok = [float(p) for p in sorted(set(pe_all)) if np.all(err_max[pe_all == p] <= MAX_TARGET)]
    checks = [
        C.check("pe0_mean", "Pe = 0: |FEM mean / T3 mean − 1| on real contacts (axisymmetric, default mesh)",
                float(np.max(np.abs(P0[:, 0]))), 5e-3, bool(np.max(np.abs(P0[:, 0])) <= 5e-3), criterion="<= tol",
                detail="the FEM heated by the MDR flux q3 of the contact's heat returns the Winkler temperatures "
                       "mapped by T3 (PHYSICS.md §9)", digits=3, headline=True, source=f"data/{NAME}_pe0.csv"),
        C.check("pe0_max", "Pe = 0: |FEM max / T3 max − 1| on real contacts (default aligned mesh)",
                float(np.max(np.abs(P0[:, 1]))), 3e-2, bool(np.max(np.abs(P0[:, 1])) <= 3e-2), criterion="<= tol",
                detail="T3 peaks on a cusp (a step edge of the piecewise-constant heat) where P1 converges "
                       "slowly: measured <= 2.6 % over 52 contacts on the default mesh, 1.1 % at base_cells=56; "
                       "the issue's 0.5 % is not met for the maximum (finding pe0_max_target)",
                digits=3, source=f"data/{NAME}_pe0.csv"),
        C.check("peclet_mean", f"Péclet-aware chain: worst |T̄3/g / FEM mean − 1| for Pe <= {max(pes):g} (target 5 %)",
                worst_mean, MEAN_TARGET, worst_mean <= MEAN_TARGET, criterion="<= tol",
                detail="g = peclet_conductance_factor(Pe, profile=contact.heat) (fixed heat)", digits=3,
                headline=True, source=f"data/{NAME}_contacts.csv"),
        C.check("peclet_max_small_pe", "Péclet-aware chain: worst |T3max/g / FEM max − 1| for Pe <= 0.1",
                small_max, MAX_TARGET, small_max <= MAX_TARGET, criterion="<= tol",
                detail="where the maximum still falls like the mean", digits=3, source=f"data/{NAME}_contacts.csv"),
    ]
    fracs = np.array([o[3] for o in outside], dtype=float)
    findings = [
        C.finding("peclet_max_target", f"issue target (10 %) for the Péclet-aware maximum, Pe <= {max(pes):g}: worst "
                  "|T3max/g / FEM max − 1| (not met)", worst_max,
                  detail="one factor per contact cannot follow the maximum: the 3D maximum (near the trailing edge, "
                         "where the material arrives preheated) falls much less than the mean; the target holds up "
                         f"to Pe = {max(pe_max_ok) if pe_max_ok else 0:g} here", digits=3, headline=True,
                  source=f"data/{NAME}_contacts.csv"),
        C.finding("pe0_max_target", "issue target (0.5 %) for the FEM maximum at Pe = 0: worst |FEM max / T3 max − 1|",
                  float(np.max(np.abs(P0[:, 1]))), detail="met for the mean, not for the maximum (cusps of T3)",
                  digits=3, source=f"data/{NAME}_pe0.csv"),
        C.finding("heat_outside_contacts", "heat released outside contacts (free sites), range over the states",
                  float(np.max(fracs)), detail=f"min {np.min(fracs):.3g}; not mapped to a disk (released on the free "
                  "surface behind each contact)", digits=3, headline=True, source=f"data/{NAME}_outside.csv"),
        C.finding("winkler_mean_at_pe10", "FEM/Winkler mean ratio at the largest Pe (median over contacts)",
                  float(np.median(ratio_mean_w[pe_all == max(pes)])), digits=3),
        C.finding("winkler_max_at_pe10", "FEM/Winkler max ratio at the largest Pe (median over contacts)",
                  float(np.median(ratio_max_w[pe_all == max(pes)])), digits=3),
    ]
    cols = ["hurst", "vbar", "power", "sites", "half_width_m", "peclet", "kappa_m2_s", "factor_g",
            "fem_over_winkler_mean", "fem_over_winkler_max", "fem_over_peclet_mean", "fem_over_peclet_max",
            "fem_raw_over_corrected_mean_minus_1"]
    tables = {
        "contacts": C.table("Per contact and Pe: FEM (3D, corrected by its same-mesh Pe = 0 error) over the "
                            "Winkler T3 and over the Péclet-aware T3/g, mean and maximum of the disk", cols, rows),
        "pe0": C.table("Pe = 0 (axisymmetric): FEM against T3 per contact",
                       ["hurst", "vbar", "power", "sites", "half_width_m", "t3_mean_K", "t3_max_K", "fem_mean_K",
                        "fem_max_K", "mean_rel_err", "max_rel_err", "heat_asymmetry"], pe0_rows),
        "outside": C.table("Heat outside contacts per state", ["hurst", "vbar", "power", "fraction", "contacts"],
                           outside),
        "rubber": C.table(f"Flash temperature rise [K] at κ = {RUBBER_KAPPA:g} m²/s, λ_elastomer = {RUBBER_LAMBDA:g} "
                          f"W/(m K) (H = 0.7, F̄ = {FBAR:g}, λ_rigid = {RIGID_OVER_ELASTOMER:g} λ_elastomer, "
                          "thermal chain with Eq. 37's λ*): chain solve "
                          "(Winkler, series) and fixed-heat estimates for the others (TODO: re-solve once "
                          "slide(conductance=...) and Material(partition=...) exist)",
                          ["v0_m_s", "vbar", "chain_flash_K", "winkler_series_K", "winkler_parallel_K",
                           "peclet_series_K", "peclet_parallel_K", "pe_max", "pe_median", "contacts", "note"], rubber),
    }
    data = {"contacts": xr.Dataset({name: ("row", np.array([r[i] for r in rows], dtype=float))
                                    for i, name in enumerate(cols) if name != "power"})}
    ok = bool(worst_mean <= MEAN_TARGET)
    summary = (
        f"The FEM heated by the MDR flux of real chain contacts reproduces the mapped Winkler mean at rest "
        f"(worst {np.max(np.abs(P0[:, 0])):.2%}) and the maximum to {np.max(np.abs(P0[:, 1])):.2%} (cusps of T3). "
        f"With the elastomer streaming past the contact the 3D mean falls to {np.median(ratio_mean_w[pe_all == max(pes)]):.2f} "
        f"of the Winkler value at Pe = {max(pes):g}; the Péclet-aware chain with the contact's own fixed-heat "
        f"factor {'meets' if ok else 'misses'} the mean target (worst {worst_mean:.2%}) but no single factor per "
        f"contact follows the maximum (worst {worst_max:.0%}; the 3D hot spot at the trailing edge cools less "
        f"than the mean). Heat outside contacts: {np.min(fracs):.1%}-{np.max(fracs):.1%} of the total.")
    return C.finish({"name": NAME, "title": "Flash temperatures against the 3D half-space", "quick": quick,
                     "summary": summary,
                     "parameters": {"states": STATES[quick], "n": N_SITES[quick], "Fbar": FBAR, "seed": SEED,
                                    "peclets": list(pes), "contacts_per_state": CONTACTS_PER_STATE[quick],
                                    "fem_options": FEM_OPTIONS[quick], "lambda_star": lam,
                                    "rubber_kappa": RUBBER_KAPPA, "rubber_v0": list(RUBBER_V0), **rubber_params},
                     "checks": checks, "findings": findings, "tables": tables, "data": data, "states": states,
                     "fields": fields,
                     "timings": {"contacts_s": t1 - t0, "field_s": t2 - t1, "rubber_s": t3 - t2}}, t0)


class _slide_like:
    """The attributes of a slide result that :func:`validation._common.chain_state` reads."""

    def __init__(self, st):
        self.w, self.f, self.p, self.T, self.contact = st.w, st.f, st.p, st.T, st.contact
        self.indentation = st.indentation
        self.mu = float("nan")
        self.contact_fraction = float(np.mean(st.contact))
        self.dT_mean = float(np.mean(st.T - st.material.T0))
        self.dT_flash = float(np.max(st.T - st.material.T0))
        self.converged, self.status = True, "converged"


def plot(result, outdir):
    plt = C.pyplot()
    t = result["tables"]["contacts"]
    cols = t["columns"]
    R = {c: np.array([r[cols.index(c)] for r in t["rows"]], dtype=float) for c in cols if c != "power"}
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True, sharex=True)
    for ax, what in zip(axs, ("mean", "max")):
        ax.semilogx(R["peclet"], R[f"fem_over_winkler_{what}"], "o", mfc="none", label="FEM / Winkler T3")
        ax.semilogx(R["peclet"], R[f"fem_over_peclet_{what}"], "s", ms=4, label="FEM / Péclet-aware T3/g")
        tol = MEAN_TARGET if what == "mean" else MAX_TARGET
        ax.axhspan(1 / (1 + tol), 1 / (1 - tol), color="tab:green", alpha=0.15, label=f"target ±{tol:.0%}")
        ax.axhline(1.0, color="k", lw=0.7)
        ax.set(xlabel="Pe = v0 a/(2κ)", ylabel=f"disk {what} temperature ratio",
               title=f"{what} of the contact disk (3D FEM, real chain contacts)")
        ax.legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Per contact of real chain states (H = 0, 0.7, 2): the 3D FEM disk "
             "temperature heated by the contact's MDR flux over the Winkler T3 and over the Péclet-aware T3/g "
             "(fixed heat), mean (left) and maximum (right), against Pe; shaded: the targets."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
