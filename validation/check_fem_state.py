"""Flash temperatures against the 3D half-space: the FEM on the contacts the chain produces
(:doc:`/model/heat-3d`, issue 13).

For real chain states (the paper's set-up, H ∈ {0, 0.7, 2}, v̄ up to 10, F̄ = 5, thermal,
both schemes) every chosen contact's symmetrised heat line density ``q1`` (``p_i/dx`` per site in
the paper scheme; in the continuum scheme a contact part's own heat over its own length) is mapped
to the disk flux ``q3`` of the MDR pair and solved by the FEM on the half-space (conductivity
λ*), :func:`fem_reference.chain.state_crosscheck`:

* at Pe = 0 (axisymmetric, default mesh) the FEM must return the Winkler temperatures mapped
  by ``T3`` (mean and maximum of the disk): the check of the Winkler picture on real heat;
* for each state several diffusivities κ, chosen so that the hottest contact's
  ``Pe = v0 a/(2κ)`` runs over 0.01-10 (the other contacts have their own Pe), the FEM's disk
  mean and maximum over (i) the Winkler chain's ``T3`` and (ii) the Péclet-aware chain's:
  ``slide(..., conductance="peclet")`` re-solved from the state's inputs with
  ``Material.diffusivity = κ``, its contacts matched to the state's by overlap, each chain
  against the FEM of its own contact heat. The 3D FEM mean is corrected by its own same-mesh
  Pe = 0 error (``× T3/FEM(0)``), which removes the shared discretisation error. The chain's
  maximum is its *peak*, the moving disk's maximum of its own contact heat
  (``Contact.moving_peak``; the T3 maximum of its site temperatures, with one mean factor per
  contact, is shown beside it); the FEM maximum at Pe > 0 comes from a 3D mesh made for that
  peak (``fem_reference.chain.peak_fem``): graded towards its circle when it sits on a cusp
  inside the disk, where the ungraded mesh is up to 25 % low and the rest correction does not
  carry over; finer and ungraded when it sits at the rim (heat concentrated in the outer
  annulus, as on a continuum contact whose edge segment touches over a short part), where the
  grid is graded towards the rim by construction and the extra grading made the maximum 15 %
  low at Pe = 9 (quick mesh). Re-solves
  that fail are counted and listed, never dropped silently; their rows carry no Péclet-aware
  numbers.

Rubber-like parameters (κ = 1e-7 m²/s, λ_elastomer = 0.2 W/(m K), a counter body with
λ_rigid = 3 λ_elastomer; G, η0, dx, h of the paper; v0 from 1 mm/s to 1 m/s, i.e. v̄ = 5 to
5000): the chain's flash temperature with each conductance (Winkler, Péclet-aware) and each
partition (series, Eq. 37; parallel, §9), all four real coupled chain solves with the
continuum scheme (at v̄ >> 1 the paper scheme's single-site contacts lose most of the heat:
its Winkler/series value and its heat balance are shown for reference). From about 0.1 m/s
on, the contacts are shorter than one site (dx = 2 µm does not resolve them).
"""

import time

import numpy as np

from mdrflash import paper

from . import _common as C

NAME = "check_fem_state"
#: the chain states: (scheme, H, v̄); F̄ = FBAR, thermal, paper power, one realisation (SEED)
STATES = {True: [("paper", 0.7, 1.0), ("paper", 2.0, 1.0), ("continuum", 0.0, 1.0), ("continuum", 0.7, 10.0)],
          False: [(s, h, v) for s in ("paper", "continuum") for h in (0.0, 0.7, 2.0) for v in (1.0, 10.0)]}
N_SITES = {True: 512, False: 1024}
#: contacts per (state, κ) and the Pe of the hottest contact that fixes κ
CONTACTS = {True: "hottest:1", False: "hottest:2"}
PECLETS = {True: (0.01, 1.0, 10.0), False: (0.01, 0.1, 0.3, 1.0, 3.0, 10.0)}
#: 3D meshes (quick: coarse, corrected by the same mesh at rest; full: the default mesh)
FEM_OPTIONS = {True: {"base_cells": 10}, False: {}}
#: contacts per state of the Pe = 0 check (axisymmetric, default mesh)
PE0_CONTACTS = 3
FBAR = 5.0
SEED = 3
#: rubber-like diffusivity [m²/s] and conductivity [W/(m K)] (ρc = 2e6 J/(m³ K)), the
#: velocities of the flash-temperature table [m/s], the counter body's conductivity ratio
RUBBER_KAPPA = 1e-7
RUBBER_LAMBDA = 0.2
RUBBER_V0 = (1e-3, 1e-2, 1e-1, 1.0)
RIGID_OVER_ELASTOMER = 3.0
RUBBER_REALISATIONS = {True: 2, False: 8}
#: scheme of the rubber table: the continuum scheme's heat is exactly F_x v0 (dissipated) or
#: F_x v0 + E_free (paper power); at v̄ >> 1 the paper scheme loses most of it (its single-site
#: contacts are wider than the real ones), shown as a reference column
RUBBER_SCHEME = "continuum"
#: the issue's targets for the Péclet-aware chain (Pe <= PE_TARGET)
MEAN_TARGET = 0.05
MAX_TARGET = 0.10
PE_TARGET = 10.0
#: Pe bands of the summary table
BANDS = ((0.0, 0.03), (0.03, 0.3), (0.3, 3.0), (3.0, 10.0 * (1 + 1e-9)), (10.0 * (1 + 1e-9), np.inf))
CONTACT_COLUMNS = ["scheme", "hurst", "vbar", "state_status", "kappa_m2_s", "contact", "sites", "half_width_m",
                   "peclet", "fem_over_winkler_mean", "fem_over_winkler_max", "peclet_status", "match",
                   "peclet_own", "factor_g", "signed_factor_g", "factor_rule", "heat_net_over_abs", "same_heat",
                   "fem_over_peclet_mean", "fem_over_peclet_max", "peak_factor_g", "fem_over_peclet_max_mean_factor",
                   "fem_over_fixed_heat_mean", "fem_over_fixed_heat_max", "fem_over_fixed_heat_max_peak",
                   "rest_max_error"]
_TEXT = ("scheme", "state_status", "peclet_status", "match", "factor_rule")
#: the chain's factor is the signed heat's shape-aware factor when the two agree to this (their table: 1e-3)
SIGNED_RTOL = 3e-3


def _paper_material():
    return paper.material()


def _state(scheme, hurst, vbar, n):
    import mdrflash as m

    z = m.self_affine_profile(n, paper.DX, paper.RMS_HEIGHT, hurst, seed=SEED)
    return z, m.slide(z, paper.DX, _paper_material(), vbar=vbar, Fbar=FBAR, isothermal=False, scheme=scheme,
                      strict=False)


def _get(d, *keys):
    for k in keys:
        if d is None:
            return np.nan
        d = d.get(k)
    return np.nan if d is None else d


def _contact_rows(key, out):
    """Rows of :data:`CONTACT_COLUMNS` from one :func:`state_crosscheck` output."""
    scheme, hurst, vbar, status = key
    rows = []
    for c in out["contacts"]:
        w, p = c["winkler"], c["peclet_aware"]
        fixed = c.get("peclet_fixed_heat")
        ref = c["fem_corrected"] or c["fem"]
        pst = "converged" if p.get("converged") else p.get("status", "failed")
        if p.get("mean_dT") is None:
            pst = f"no numbers: {p.get('status', p.get('match', 'failed'))}"
        g, gs = _get(p, "factor"), _get(p, "signed_factor")
        rule = p.get("factor_rule") or ("-" if not np.isfinite(g) or not np.isfinite(gs) else
                                        "signed" if abs(g / gs - 1.0) <= SIGNED_RTOL else "abs(q1)")
        rows.append([scheme, hurst, vbar, status, out["diffusivity"], c["index"], c["sites"], c["half_width"],
                     c["peclet"], _get(w, "fem_over_chain", "mean"), _get(w, "fem_over_chain", "max"), pst,
                     p.get("match", "-"), _get(p, "peclet"), g, gs, rule, _get(p, "heat_net_over_abs"),
                     bool(p.get("same_heat", False)), _get(p, "fem_over_chain", "mean"),
                     _get(p, "fem_over_chain", "max"), _get(p, "peak_factor"),
                     _get(p, "fem_over_chain", "max_mean_factor"),
                     _get(ref, "mean_dT") / fixed["mean_dT"] if fixed and ref else np.nan,
                     _get(ref, "max_dT") / fixed["max_dT"] if fixed and ref else np.nan,
                     _get(ref, "max_dT") / fixed["max_dT_peak"] if fixed and ref and "max_dT_peak" in fixed
                     else np.nan,
                     _get(c, "fem_corrected", "rest_max_error")])
    return rows


def _column(rows, name):
    i = CONTACT_COLUMNS.index(name)
    return np.array([np.nan if r[i] is None else r[i] for r in rows], dtype=float if name not in _TEXT else object)


def _worst(values):
    """Largest value (NaN when there is none: the check then fails)."""
    return float(np.max(values)) if np.size(values) else float("nan")


def _rubber_material(partition):
    import mdrflash as m

    return m.Material(paper.SHEAR_MODULUS, paper.VISCOSITY, lambda_elastomer=RUBBER_LAMBDA,
                      lambda_rigid=RIGID_OVER_ELASTOMER * RUBBER_LAMBDA, partition=partition,
                      diffusivity=RUBBER_KAPPA, T0=paper.T0, activation=paper.ACTIVATION)


def _rubber_rows(quick):
    """Flash temperature rise [K] at rubber-like parameters for v0 over 1 mm/s .. 1 m/s, per
    conductance and partition (continuum scheme, energy-consistent): mean over realisations of
    usable coupled chain solves; and the paper scheme's Winkler/series value with its energy
    ratio ``Σp/(F_x v0)``."""
    import mdrflash as m
    from mdrflash.conduction import chain_contacts, flash_peak

    R = RUBBER_REALISATIONS[quick]
    Z = paper.profiles(0.7, R, n=paper.N, seed=SEED)
    tau0 = paper.VISCOSITY / paper.SHEAR_MODULUS
    combos = [(c, p) for c in ("winkler", "peclet") for p in ("series", "parallel")]
    rows = []
    for v0 in RUBBER_V0:
        flash, bad, gmax, pes, length, peak = {}, {}, 0.0, [], [], {}
        for conductance, partition in combos:
            res = m.slide(Z, paper.DX, _rubber_material(partition), velocity=v0, Fbar=FBAR, isothermal=False,
                          conductance=conductance, scheme=RUBBER_SCHEME, strict=False)
            ok = [r for r in res if m.usable(r.status, r.force_residual)]
            flash[(conductance, partition)] = float(np.mean([r.dT_flash for r in ok])) if ok else np.nan
            bad[(conductance, partition)] = len(res) - len(ok)
            if conductance == "peclet":
                gmax = max([gmax] + [float(np.max(r.peclet_factor)) for r in ok])
                peaks = []
                for r in ok:
                    try:
                        peaks.append(flash_peak(r))
                    except m.ParameterError:  # a contact beyond the peak's Pe range
                        peaks.append(np.nan)
                peak[partition] = float(np.mean(peaks)) if peaks else np.nan
            elif partition == "series":
                for r in ok:
                    cts = [c for c in chain_contacts(r).contacts if not c.full_ring]
                    pes += [c.peclet(v0, RUBBER_KAPPA) for c in cts]
                    length += [2.0 * c.half_width for c in cts]
        ref = m.slide(Z, paper.DX, _rubber_material("series"), velocity=v0, Fbar=FBAR, isothermal=False,
                      strict=False)
        ref_ok = [r for r in ref if m.usable(r.status, r.force_residual)]
        rows.append([v0, v0 * tau0 / paper.DX] + [flash[k] for k in combos]
                    + [peak["series"], peak["parallel"]]
                    + [float(np.median(length)) / paper.DX if length else np.nan,
                       float(np.max(pes)) if pes else np.nan, float(np.median(pes)) if pes else np.nan, gmax,
                       sum(bad.values()),
                       float(np.mean([r.dT_flash for r in ref_ok])) if ref_ok else np.nan,
                       float(np.mean([np.sum(r.p) / (r.tangential_force * v0) for r in ref_ok])) if ref_ok
                       else np.nan])
    columns = (["v0_m_s", "vbar"] + [f"flash_{c}_{p}_K" for c, p in combos]
               + ["peak_peclet_series_K", "peak_peclet_parallel_K"]
               + ["contact_length_median_dx", "pe_max", "pe_median", "factor_max", "not_usable",
                  "paper_scheme_flash_winkler_series_K", "paper_scheme_heat_over_FxV0"])
    return rows, columns


def _bands(rows):
    """Per Pe band (the state's contact Pe): count and the ranges of the four ratios."""
    pe = _column(rows, "peclet")
    out = []
    for lo, hi in BANDS:
        sel = (pe >= lo) & (pe < hi)
        line = [lo, hi if np.isfinite(hi) else 1e300, int(np.count_nonzero(sel))]
        for name in ("fem_over_winkler_mean", "fem_over_winkler_max", "fem_over_peclet_mean", "fem_over_peclet_max"):
            v = _column(rows, name)[sel]
            v = v[np.isfinite(v)]
            line += [float(v.min()), float(v.max())] if v.size else [np.nan, np.nan]
        out.append(line)
    return out


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    import mdrflash as m
    from fem_reference import chain
    from mdrflash.conduction import chain_contacts
    t0 = time.perf_counter()
    lam = paper.LAMBDA_STAR
    n = N_SITES[quick]
    rows, pe0_rows, outside, states, failures = [], [], [], {}, []
    hottest = None
    for scheme, hurst, vbar in STATES[quick]:
        z, st = _state(scheme, hurst, vbar, n)
        key = f"{scheme}_H{hurst:g}_v{vbar:g}"
        states[key] = C.chain_state(z, paper.DX, st, scheme=scheme, hurst=hurst, vbar=vbar, Fbar=FBAR)
        if not m.usable(st.status, st.force_residual):
            outside.append([scheme, hurst, vbar, st.status.label, np.nan, 0])
            continue
        heat = chain_contacts(st)
        outside.append([scheme, hurst, vbar, st.status.label, heat.heat_outside_contacts_fraction,
                        len(heat.contacts)])
        for c in heat.hottest(PE0_CONTACTS):
            r0 = chain.contact_fem(c, 0.0, lam)  # axisymmetric default mesh (aligned, graded to the peak)
            w = c.winkler_disk()
            pe0_rows.append([scheme, hurst, vbar, int(c.sites.size), c.half_width, w["mean_dT"], w["max_dT"],
                             r0.mean_temperature, r0.max_temperature, r0.mean_temperature / w["mean_dT"] - 1,
                             r0.max_temperature / w["max_dT"] - 1, c.heat_asymmetry])
        hot = heat.hottest(1)[0]
        if hottest is None or hot.chain_max_dT > hottest[0].chain_max_dT:
            hottest = (hot, key, st.velocity)
        for pe in PECLETS[quick]:
            kappa = st.velocity * hot.half_width / (2.0 * pe)
            out = chain.state_crosscheck(st, kappa, contacts=CONTACTS[quick], **FEM_OPTIONS[quick])
            rows += _contact_rows((scheme, hurst, vbar, st.status.label), out)
            rec = out["chains"]["peclet_aware"]
            if not rec["converged"]:
                failures.append([scheme, hurst, vbar, kappa, pe, rec.get("status", "error"), bool(rec["usable"]),
                                 rec.get("iterations", -1), rec.get("error", rec.get("status_message", ""))])
    t1 = time.perf_counter()
    hot, hot_key, hot_v0 = hottest
    field = chain.contact_fem(hot, 1.0, lam, **FEM_OPTIONS[quick])  # κ with Pe = 1 for that contact
    t2 = time.perf_counter()
    rubber, rubber_cols = _rubber_rows(quick)
    t3 = time.perf_counter()

    pe = _column(rows, "peclet_own")
    pe_state = _column(rows, "peclet")
    err_mean = np.abs(1.0 / _column(rows, "fem_over_peclet_mean") - 1.0)  # Péclet-aware / FEM - 1
    err_max = np.abs(1.0 / _column(rows, "fem_over_peclet_max") - 1.0)
    fixed_mean = np.abs(1.0 / _column(rows, "fem_over_fixed_heat_mean") - 1.0)
    ok = np.isfinite(err_mean) & (pe <= PE_TARGET)
    signed = ok & (_column(rows, "factor_rule") == "signed")
    worst_mean = _worst(err_mean[signed])
    worst_mean_all = _worst(err_mean[ok])
    n_abs = int(np.count_nonzero(ok & (_column(rows, "factor_rule") == "abs(q1)")))
    worst_max = _worst(err_max[ok])
    err_max_mean_factor = np.abs(1.0 / _column(rows, "fem_over_peclet_max_mean_factor") - 1.0)
    worst_max_mean_factor = _worst(err_max_mean_factor[ok & np.isfinite(err_max_mean_factor)])
    small = ok & (pe <= 0.1 * (1 + 1e-9))
    small_max = _worst(err_max[small])
    w_mean = _column(rows, "fem_over_winkler_mean")
    w_max = _column(rows, "fem_over_winkler_max")
    tiny = np.isfinite(w_mean) & (pe_state <= 0.0101)
    worst_w_tiny = _worst(np.abs(w_mean[tiny] - 1.0))
    top = np.isfinite(w_mean) & (pe_state >= 0.99 * PE_TARGET) & (pe_state <= 1.01 * PE_TARGET)
    P0 = np.array([r[9:11] for r in pe0_rows], dtype=float)
    fracs = np.array([o[4] for o in outside], dtype=float)
    fracs = fracs[np.isfinite(fracs)]
    n_resolves = len(STATES[quick]) * len(PECLETS[quick])
    n_unusable = sum(1 for f in failures if not f[6])
    checks = [
        C.check("pe0_mean", "Pe = 0: |FEM mean / T3 mean − 1| on real contacts (axisymmetric, default mesh)",
                float(np.max(np.abs(P0[:, 0]))), 5e-3, bool(np.max(np.abs(P0[:, 0])) <= 5e-3), criterion="<= tol",
                detail="the FEM heated by the MDR flux q3 of the contact's heat returns the Winkler temperatures "
                       "mapped by T3 (:doc:`/model/heat-3d`)", digits=3, source=f"data/{NAME}_pe0.csv"),
        C.check("pe0_max", "Pe = 0: |FEM max / T3 max − 1| on real contacts (default mesh, graded towards the peak)",
                float(np.max(np.abs(P0[:, 1]))), 5e-3, bool(np.max(np.abs(P0[:, 1])) <= 5e-3), criterion="<= tol",
                detail="T3 peaks on a cusp (a step edge of the piecewise-constant heat) or at the rim, where the "
                       "P1 nodal value converges slowly on the aligned mesh alone (1.8 % worst over 36 test "
                       "contacts); the default axisymmetric mesh is graded algebraically towards the peak "
                       "(StepProfile.peak_radius; :doc:`/model/heat-3d`)",
                digits=3, source=f"data/{NAME}_pe0.csv"),
        C.check("winkler_small_pe", "Pe = 0.01: |FEM mean / Winkler T3 mean − 1| (3D, corrected)",
                worst_w_tiny, 2e-2, worst_w_tiny <= 2e-2, criterion="<= tol",
                detail="the Winkler conductance holds where the contact's Pe is small (isothermal disk: "
                       "1 + 2Pe/π, 0.6 % at Pe = 0.01)", digits=3, source=f"data/{NAME}_contacts.csv"),
        C.check("peclet_mean", f"Péclet-aware chain (re-solved): worst |T̄3 / FEM mean − 1| for Pe <= {PE_TARGET:g} "
                f"(issue target {MEAN_TARGET:.0%}), contacts whose factor is that of their signed heat",
                worst_mean, MEAN_TARGET, worst_mean <= MEAN_TARGET,
                criterion="<= tol", detail="slide(conductance='peclet') from the state's inputs, each contact's "
                "T3 of its own temperatures against the 3D FEM of its own heat; the contacts where the chain "
                "takes the factor of |q1| (finding peclet_mean_all) are left out here", digits=3, headline=True,
                source=f"data/{NAME}_contacts.csv"),
        C.check("peclet_max", f"Péclet-aware chain: worst |peak / FEM max − 1| for Pe <= {PE_TARGET:g} (issue "
                f"target {MAX_TARGET:.0%})", worst_max, MAX_TARGET, worst_max <= MAX_TARGET, criterion="<= tol",
                detail="the chain's peak: the moving disk's maximum of the re-solved chain's own contact heat "
                       "(Contact.moving_peak, its peak factor in place of the mean factor); the FEM maximum on a 3D "
                       "mesh made for the moving peak (fem_reference.chain.peak_fem: graded towards its circle for a "
                       "peak on a cusp inside the disk, finer and ungraded for a peak at the rim), whose own mesh "
                       "error there is a few per cent (convergence studies: :doc:`/model/heat-3d`, "
                       "fem_reference.chain.PEAK_FEM and RIM_PEAK_FEM)", digits=3, headline=True, source=f"data/{NAME}_contacts.csv"),
        C.check("peclet_max_small_pe", "Péclet-aware chain: worst |peak / FEM max − 1| for Pe <= 0.1",
                small_max, MAX_TARGET, small_max <= MAX_TARGET, criterion="<= tol",
                detail="where the maximum hardly moves", digits=3, source=f"data/{NAME}_contacts.csv"),
    ]
    findings = [
        C.finding("peclet_mean_all", f"Péclet-aware chain: worst |T̄3 / FEM mean − 1| for Pe <= {PE_TARGET:g}, all "
                  f"contacts ({'met' if worst_mean_all <= MEAN_TARGET else 'not met'})", worst_mean_all,
                  detail=f"{n_abs} contact row(s) where the paper power's heat changes sign so much (its signed "
                  "disk response below SIGNED_HEAT_MIN = 1 % of that of |q1|) that the chain takes the factor of "
                  "|q1|, which is not the factor of the 3D disk mean; the shape-aware factor of the signed heat "
                  "follows the FEM there too (finding fixed_heat_mean)", digits=3, headline=True, source=f"data/{NAME}_contacts.csv"),
        C.finding("peclet_max_mean_factor", f"the same maximum from the chain's site temperatures (T3 max of "
                  f"T1 = q1/(2 λ* g), one mean factor per contact): worst |T3max / FEM max − 1|, Pe <= {PE_TARGET:g}",
                  worst_max_mean_factor, detail="one mean factor per contact cannot follow the maximum: the 3D "
                  "maximum (downstream, where the material arrives preheated) falls much less than the mean; hence "
                  "the peak factor", digits=3, headline=True, source=f"data/{NAME}_contacts.csv"),
        C.finding("winkler_mean_at_pe10", f"FEM / Winkler mean ratio at Pe = {PE_TARGET:g} (median over contacts)",
                  float(np.median(w_mean[top])) if np.any(top) else np.nan, digits=3, headline=True),
        C.finding("winkler_max_at_pe10", f"FEM / Winkler max ratio at Pe = {PE_TARGET:g} (median over contacts)",
                  float(np.median(w_max[top])) if np.any(top) else np.nan, digits=3),
        C.finding("fixed_heat_mean", f"fixed-heat estimate T3/g (no re-solve): worst |estimate / FEM mean − 1|, "
                  f"Pe <= {PE_TARGET:g}", float(np.nanmax(np.where(pe_state <= PE_TARGET, fixed_mean, np.nan))),
                  detail="the state's own heat kept: the re-solve's heat differs where the viscosity follows the "
                  "temperature", digits=3),
        C.finding("peclet_resolve_not_converged", f"Péclet-aware re-solves not converged (of {n_resolves}; "
                  f"{n_unusable} without a usable state)", len(failures),
                  detail="listed in the table resolve_failures; their contacts carry no Péclet-aware numbers "
                  "unless the state is a flagged force-jump state within 5 % of the target force",
                  source=f"data/{NAME}_resolve_failures.csv"),
        C.finding("heat_outside_contacts", "heat released outside contacts (free sites), largest over the states",
                  float(np.max(fracs)), detail=f"smallest {np.min(fracs):.3g}; not put on any disk (released on the "
                  "free surface behind each contact)", digits=3, source=f"data/{NAME}_outside.csv"),
    ]
    for j, (conductance, partition) in enumerate([(c, p) for c in ("winkler", "peclet") for p in ("series", "parallel")]):
        findings.append(C.finding(f"rubber_flash_{conductance}_{partition}",
                                  f"rubber-like flash temperature rise at v0 = {RUBBER_V0[-1]:g} m/s, {conductance} "
                                  f"conductance, {partition} partition", rubber[-1][2 + j], unit="K", digits=3,
                                  source=f"data/{NAME}_rubber.csv"))
    for j, partition in enumerate(("series", "parallel")):
        findings.append(C.finding(f"rubber_peak_peclet_{partition}",
                                  f"rubber-like peak temperature rise of the Péclet-aware contacts on the streaming "
                                  f"half-space at v0 = {RUBBER_V0[-1]:g} m/s, {partition} partition",
                                  rubber[-1][6 + j], unit="K", digits=3, source=f"data/{NAME}_rubber.csv"))
    tables = {
        "contacts": C.table("Per contact and κ: the FEM (3D, corrected by its same-mesh Pe = 0 error) over each "
                            "chain's disk temperatures, mean and maximum: the Winkler state and the Péclet-aware "
                            "re-solve (its own contact, its own heat), and over the fixed-heat estimate T3/g",
                            CONTACT_COLUMNS, rows),
        "bands": C.table("Ranges per band of the state's contact Pe: FEM / Winkler and FEM / Péclet-aware, mean and "
                         "maximum", ["pe_from", "pe_to", "rows", "fem_over_winkler_mean_min", "fem_over_winkler_mean_max",
                                     "fem_over_winkler_max_min", "fem_over_winkler_max_max",
                                     "fem_over_peclet_mean_min", "fem_over_peclet_mean_max",
                                     "fem_over_peclet_max_min", "fem_over_peclet_max_max"], _bands(rows)),
        "pe0": C.table("Pe = 0 (axisymmetric): FEM against T3 per contact",
                       ["scheme", "hurst", "vbar", "sites", "half_width_m", "t3_mean_K", "t3_max_K", "fem_mean_K",
                        "fem_max_K", "mean_rel_err", "max_rel_err", "heat_asymmetry"], pe0_rows),
        "outside": C.table("Per state: status and heat outside contacts",
                           ["scheme", "hurst", "vbar", "status", "fraction", "contacts"], outside),
        "resolve_failures": C.table("Péclet-aware re-solves that did not converge",
                                    ["scheme", "hurst", "vbar", "kappa_m2_s", "peclet_hottest", "status", "usable",
                                     "iterations", "message"], failures),
        "rubber": C.table(f"Flash temperature rise [K] at κ = {RUBBER_KAPPA:g} m²/s, λ_elastomer = {RUBBER_LAMBDA:g} "
                          f"W/(m K), λ_rigid = {RIGID_OVER_ELASTOMER:g} λ_elastomer (H = 0.7, F̄ = {FBAR:g}, n = "
                          f"{paper.N}, mean over {RUBBER_REALISATIONS[quick]} realisations; G, η0, dx, h of the "
                          f"paper): coupled {RUBBER_SCHEME}-scheme chain solves with each conductance and partition "
                          "(flash: the chain's largest site temperature rise; peak: the Péclet-aware chain's "
                          "largest contact peak on the streaming half-space, conduction.flash_peak); "
                          "contact length and Pe of the Winkler/series contacts; the paper scheme's Winkler/series "
                          "flash and its heat over F_x v0 for reference", rubber_cols, rubber),
    }
    num = [c for c in CONTACT_COLUMNS if c not in _TEXT]
    data = {"contacts": xr.Dataset({c: ("row", _column(rows, c).astype(float)) for c in num})}
    summary = (
        f"The FEM heated by the MDR flux of real chain contacts reproduces the mapped Winkler mean at rest "
        f"(worst {np.max(np.abs(P0[:, 0])):.2%}) and the maximum to {np.max(np.abs(P0[:, 1])):.2%} (mesh graded "
        f"towards the peak of T3). "
        f"With the elastomer streaming past the contact the 3D mean falls to "
        f"{np.median(w_mean[top]) if np.any(top) else np.nan:.2f} of the Winkler value at Pe = {PE_TARGET:g}. "
        f"The Péclet-aware chain, re-solved from each state's inputs, {'meets' if worst_mean <= MEAN_TARGET else 'misses'}"
        f" the mean target (worst {worst_mean:.2%} for Pe <= {PE_TARGET:g}) where its factor is that of the "
        f"contact's signed heat ({worst_mean_all:.2%} with the {n_abs} row(s) where it takes |q1|); its peak (the "
        f"moving disk's maximum of its own heat) {'meets' if worst_max <= MAX_TARGET else 'misses'} the maximum "
        f"target (worst {worst_max:.1%} against the FEM on a mesh graded towards the peak), where the chain's "
        f"site temperatures with one mean factor per contact are up to {worst_max_mean_factor:.0%} off (the 3D hot "
        f"spot downstream cools less than the mean). "
        f"{len(failures)} of {n_resolves} re-solves did not converge (listed). Heat outside contacts: "
        f"{np.min(fracs):.1%}-{np.max(fracs):.1%} of the total. Rubber-like parameters at 1 m/s: flash rise "
        f"{rubber[-1][2]:.3g} K (Winkler, series) against {rubber[-1][4]:.3g} K (Péclet-aware, series), "
        f"{rubber[-1][3]:.3g} K and {rubber[-1][5]:.3g} K in parallel; the Péclet-aware contacts' peak on the "
        f"streaming half-space {rubber[-1][6]:.3g} K (series) and {rubber[-1][7]:.3g} K (parallel).")
    return C.finish({"name": NAME, "title": "Flash temperatures against the 3D half-space", "quick": quick,
                     "summary": summary,
                     "parameters": {"states": STATES[quick], "n": n, "Fbar": FBAR, "seed": SEED,
                                    "peclets_of_hottest": list(PECLETS[quick]), "contacts": CONTACTS[quick],
                                    "fem_options": FEM_OPTIONS[quick], "lambda_star": lam,
                                    "rubber": {"kappa": RUBBER_KAPPA, "lambda_elastomer": RUBBER_LAMBDA,
                                               "lambda_rigid": RIGID_OVER_ELASTOMER * RUBBER_LAMBDA,
                                               "v0": list(RUBBER_V0), "realisations": RUBBER_REALISATIONS[quick],
                                               "n": paper.N},
                                    "hottest_contact": {"state": hot_key, "sites": int(hot.sites.size),
                                                        "half_width": hot.half_width, "peclet": 1.0,
                                                        "kappa": hot_v0 * hot.half_width / 2.0}},
                     "checks": checks, "findings": findings, "tables": tables, "data": data, "states": states,
                     "fields": {"hottest_contact_pe1_3d": field},
                     "timings": {"contacts_s": t1 - t0, "field_s": t2 - t1, "rubber_s": t3 - t2}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    t = result["tables"]["contacts"]
    cols = t["columns"]

    def col(name):
        i = cols.index(name)
        return np.array([np.nan if r[i] is None else r[i] for r in t["rows"]], dtype=float)

    fallback = np.array([r[cols.index("factor_rule")] == "abs(q1)" for r in t["rows"]], dtype=bool)
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.3), constrained_layout=True)
    for ax, what in zip(axs[:2], ("mean", "max")):
        ax.semilogx(col("peclet"), col(f"fem_over_winkler_{what}"), "o", mfc="none", label="FEM / Winkler T3")
        pe, ratio = col("peclet_own"), col(f"fem_over_peclet_{what}")
        ax.semilogx(pe[~fallback], ratio[~fallback], "s", ms=4, color="tab:orange",
                    label="FEM / Péclet-aware chain (re-solved; max: its peak)")
        if fallback.any():
            ax.semilogx(pe[fallback], ratio[fallback], "x", ms=6, color="tab:red",
                        label="... chain factor of |q1| (mixed-sign heat)")
        if what == "max":
            ax.semilogx(pe, col("fem_over_peclet_max_mean_factor"), "^", ms=4, mfc="none", color="tab:purple",
                        label="FEM / T3 max of the chain's site temperatures (mean factor)")
        tol = MEAN_TARGET if what == "mean" else MAX_TARGET
        ax.axhspan(1 / (1 + tol), 1 / (1 - tol), color="tab:green", alpha=0.15, label=f"target ±{tol:.0%}")
        ax.axhline(1.0, color="k", lw=0.7)
        ax.set(xlabel="Pe = v0 a/(2κ)", ylabel=f"disk {what} temperature ratio",
               title=f"{what} of the contact disk (3D FEM, real chain contacts)")
        ax.legend(fontsize=7)
    r = result["tables"]["rubber"]
    rc = r["columns"]
    v0 = np.array([row[0] for row in r["rows"]], dtype=float)
    for name, style in (("flash_winkler_series_K", "o-"), ("flash_winkler_parallel_K", "o--"),
                        ("flash_peclet_series_K", "s-"), ("flash_peclet_parallel_K", "s--"),
                        ("peak_peclet_series_K", "^:"), ("peak_peclet_parallel_K", "v:")):
        y = np.array([row[rc.index(name)] for row in r["rows"]], dtype=float)
        what, rest = name[:-2].split("_", 1)
        axs[2].loglog(v0, y, style, mfc="none" if what == "peak" else None,
                      label=f"{what}: {rest.replace('_', ', ')}")
    y = np.array([row[rc.index("paper_scheme_flash_winkler_series_K")] for row in r["rows"]], dtype=float)
    axs[2].loglog(v0, y, ":", color="0.5", label="winkler, series, paper scheme")
    axs[2].set(xlabel="v0 [m/s]", ylabel="flash temperature rise [K]",
               title=f"rubber-like: κ = {RUBBER_KAPPA:g} m²/s, λ = {RUBBER_LAMBDA:g} W/(m K)")
    axs[2].legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Left and centre: per contact of real chain states (H = 0, 0.7, 2; both "
             "schemes) the 3D FEM disk temperature heated by the contact's MDR flux over the Winkler T3 and over "
             "the Péclet-aware chain (re-solved, its own heat: T3 mean; for the maximum its peak, and, triangles, "
             "the T3 maximum of its site temperatures), against Pe; shaded: the "
             "issue's targets; crosses: contacts whose mixed-sign heat makes the chain take the factor of |q1|. "
             "Right: the flash temperature rise of rubber-like parameters against v0 with each conductance and "
             "partition (continuum scheme; open triangles: the Péclet-aware contacts' peak on the streaming "
             "half-space; grey dotted: the paper scheme, which loses most of the heat at v̄ >> 1)."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
