"""Heat released below the contact (fem_reference.subsurface): how far the parallel and the
series laws of the heat partition are from a source spread over a depth of the elastomer.

The chain's contact law takes the frictional heat as released at the interface: either the
parallel law ``Q = 4 a ΔT (λ_e + λ_r)`` (heat at the interface, both bodies at its
temperature; PHYSICS.md §9, :ref:`eq-heat-partition`) or the paper's series law
``Q = 4 a λ* ΔT``, ``1/λ* = 1/λ_e + 1/λ_r`` (:ref:`eq-series-conductivity`). Hysteresis heat is
released inside the rubber within a depth of order ``a``. This script solves that case with
the FEM (:func:`fem_reference.subsurface.subsurface_heat`, Pe = 0, axisymmetric): a source of
power Q uniform in the cylinder ``r < a, -depth < z < 0`` of the elastomer (λ_e = λ1), under a
counter body (λ_r = λ2) that touches it only on the disk ``r < a``, far fields at 0. Per case
it reports the source's heat-weighted mean temperature (what the rubber's viscosity sees) over
the parallel law's ``ΔT = Q/(4a(λ_e+λ_r))`` and over the series law's ``Q/(4aλ*)``, over
depth/a and λ_r/λ_e, with a mesh-refinement estimate of every number (refine levels, observed
order, Richardson). The full run repeats the table for the ``"isothermal"`` lateral shape (the
isothermal disk's flux spread over the depth, whose depth-0 limit is the parallel law exactly).
"""

import math
import time

import numpy as np

from mdrflash.io import dumps

from . import _common as C

NAME = "check_subsurface_heat"
QUICK = {"depths": (0.0, 0.5, 1.0, 2.0), "lambda_ratios": (1.0, 10.0, math.inf), "base_cells": 24,
         "levels": (0, 1, 2), "shapes": ("uniform",), "domain_outer_radii": (40.0, 80.0)}
FULL = {"depths": (0.0, 0.25, 0.5, 1.0, 2.0), "lambda_ratios": (1.0, 10.0, math.inf), "base_cells": 40,
        "levels": (0, 1, 2, 3), "shapes": ("uniform", "isothermal"), "domain_outer_radii": (40.0, 80.0)}
#: conductivity of the elastomer used for the scaled table (the ratios do not depend on it)
LAMBDA1 = 1.0
#: tolerances of the checks
ENERGY_TOL = 1e-9
DEPTH0_TOL = 1e-9
ANALYTIC_TOL = 3e-3  # mesh error of the finest level (measured 1.4e-3 at 40 cells, refine 0; order 2 in h)
MESH_TOL = 0.01  # estimated relative mesh error of the reported (finest) numbers
DOMAIN_TOL = 1e-3  # change of the source mean from outer radius 40 a to 80 a


def _label(ratio):
    return "inf" if math.isinf(ratio) else f"{ratio:g}"


def _law_ratio(value, law):
    """``value/law`` with the conventions of SubsurfaceHeatResult (law 0: inf, or nan for 0/0)."""
    if law == 0.0:
        return math.inf if value > 0 else math.nan
    return 0.0 if math.isinf(law) else value / law


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    from fem_reference import forms, solve
    from fem_reference import subsurface as S
    from fem_reference.provenance import provenance as fem_provenance
    t0 = time.perf_counter()
    s = QUICK if quick else FULL
    depths, ratios, shapes, levels = s["depths"], s["lambda_ratios"], s["shapes"], s["levels"]
    kw = {"base_cells": s["base_cells"]}
    shape3 = (len(shapes), len(ratios), len(depths))
    names = ("ratio_parallel", "ratio_series", "ratio_single", "interface_ratio_parallel",
             "heat_fraction_2", "source_mean_temperature", "mean_interface_temperature",
             "max_temperature", "max_temperature_z", "ratio_parallel_extrapolated",
             "ratio_series_extrapolated", "mesh_error", "mesh_change_01", "observed_order",
             "energy_error", "dofs")
    arr = {n: np.full(shape3, np.nan) for n in names}
    results = {}
    # the insulating limit (λ_r = 0): with the conducting one (λ_r = ∞) it fixes every λ_r exactly
    lim = {n: np.full((len(shapes), len(depths)), np.nan) for n in ("c_insulated", "c_insulated_mesh_error")}
    for i, shape in enumerate(shapes):
        for k, d in enumerate(depths):
            conv = S.subsurface_convergence(LAMBDA1, 0.0, d, levels=levels, shape=shape, **kw)
            r = conv["results"][-1]
            results[(shape, 0.0, d)] = (r, conv)
            lim["c_insulated"][i, k] = r.ratio_single
            lim["c_insulated_mesh_error"][i, k] = conv["source_mean_temperature"]["relative_error"][-1]
    for i, shape in enumerate(shapes):
        for j, lr in enumerate(ratios):
            for k, d in enumerate(depths):
                conv = S.subsurface_convergence(LAMBDA1, LAMBDA1 * lr, d, levels=levels, shape=shape, **kw)
                r = conv["results"][-1]
                results[(shape, lr, d)] = (r, conv)
                c = conv["source_mean_temperature"]
                ext = c["extrapolated"]
                arr["ratio_parallel"][i, j, k] = r.ratio_parallel
                arr["ratio_series"][i, j, k] = r.ratio_series
                arr["ratio_single"][i, j, k] = r.ratio_single
                arr["interface_ratio_parallel"][i, j, k] = r.interface_ratio_parallel
                arr["heat_fraction_2"][i, j, k] = r.heat_fraction_2
                arr["source_mean_temperature"][i, j, k] = r.source_mean_temperature
                arr["mean_interface_temperature"][i, j, k] = r.mean_interface_temperature
                arr["max_temperature"][i, j, k] = r.max_temperature
                arr["max_temperature_z"][i, j, k] = r.max_temperature_position[1]
                arr["ratio_parallel_extrapolated"][i, j, k] = _law_ratio(ext, r.dT_parallel)
                arr["ratio_series_extrapolated"][i, j, k] = _law_ratio(ext, r.dT_series)
                arr["mesh_error"][i, j, k] = c["relative_error"][-1] if ext != 0 else 0.0
                arr["mesh_change_01"][i, j, k] = c["relative_change"][0] if ext != 0 else 0.0
                arr["observed_order"][i, j, k] = c["observed_order"]
                arr["energy_error"][i, j, k] = max(abs(x.heat_flow_1 + x.heat_flow_2 - x.heat_flow) / x.heat_flow
                                                  for x in conv["results"])
                arr["dofs"][i, j, k] = r.dofs
    # the exact two-limit identity on every finite λ_r of the table (same level, same mesh)
    dev_mix = 0.0
    for (shape, lr, d), (r, _) in list(results.items()):
        if 0.0 < lr < math.inf:
            r0, ri = results[(shape, 0.0, d)][0], results[(shape, math.inf, d)][0]
            for key in ("source_mean_temperature", "mean_interface_temperature"):
                ref = S.partition_mixture(r.lambda1, r.lambda2, getattr(r0, key), getattr(ri, key))
                dev_mix = max(dev_mix, abs(getattr(r, key) - ref) / abs(ref))
            ref2 = r.lambda2 / (r.lambda1 + r.lambda2) * ri.heat_flow_2
            dev_mix = max(dev_mix, abs(r.heat_flow_2 - ref2) / abs(ref2))
    t1 = time.perf_counter()

    # depth 0 is the flux at the disk: the same numbers as interface_heat with a uniform flux
    dev0 = 0.0
    for lr in ratios:
        if math.isinf(lr):
            continue
        r0 = S.subsurface_heat(LAMBDA1, LAMBDA1 * lr, 0.0, **kw)
        ih = solve.interface_heat(LAMBDA1, LAMBDA1 * lr, forms.PolynomialRadialFlux([1.0 / np.pi]), **kw)
        dev0 = max(dev0, abs(r0.mean_interface_temperature / ih.mean_temperature - 1.0),
                   abs(r0.heat_flow_2 / ih.heat_flow_2 - 1.0))
    # exact anchors: the uniform-flux disk at depth 0 (mean 32/(3 π²) ΔT_parallel), the
    # insulated counter body (λ2 = 0) on the axis against the mirrored cylinder's potential
    fine = {**kw, "refine": levels[-1]}
    r_eq = S.subsurface_heat(LAMBDA1, LAMBDA1, 0.0, **fine)
    dev_uniform = abs(r_eq.ratio_parallel / (32.0 / (3.0 * np.pi**2)) - 1.0)
    r_ins = S.subsurface_heat(LAMBDA1, 0.0, 1.0, **fine)
    p = r_ins.mesh.p
    axis = np.nonzero((p[0] == 0.0) & (p[1] >= -3.0))[0]
    exact = S.insulated_uniform_axis_temperature(p[1, axis], 1.0, conductivity=LAMBDA1)
    dev_axis = float(np.max(np.abs(r_ins.temperature_field[axis] - exact)) / np.max(exact))
    # far-field truncation: outer radius 40 a against 80 a at the deepest source
    d_max = max(depths)
    dom = [S.subsurface_heat(LAMBDA1, 10.0 * LAMBDA1, d_max, outer_radius=ro, **kw).source_mean_temperature
           for ro in s["domain_outer_radii"]]
    dev_domain = abs(dom[1] / dom[0] - 1.0)
    t2 = time.perf_counter()

    iu = shapes.index("uniform")
    j10 = ratios.index(10.0)
    j1 = ratios.index(1.0)
    jinf = ratios.index(math.inf)
    k1 = depths.index(1.0)
    monotone = np.diff(arr["ratio_parallel"][iu, j10])
    finite = np.isfinite(arr["mesh_error"])
    mesh_max = float(np.max(arr["mesh_error"][finite]))
    change_max = float(np.max(arr["mesh_change_01"][finite]))
    orders = arr["observed_order"][np.isfinite(arr["observed_order"])]
    energy_max = float(np.nanmax(arr["energy_error"]))
    checks = [
        C.check("energy_balance", "Heat into the two bodies sums to Q: max |Q1 + Q2 − Q|/Q over all cases and "
                "levels", energy_max, ENERGY_TOL, energy_max <= ENERGY_TOL, criterion="<= tol",
                detail="Q1: outflow of the elastomer's far field; Q2: reaction at the disk; an exact consequence "
                       "of the discrete equations (checks the assembly and the exact source loads)", digits=3,
                source=f"data/{NAME}_table.nc: energy_error"),
        C.check("depth0_interface_heat", "depth = 0 reproduces interface_heat with a uniform flux: max relative "
                "difference of the interface mean and of Q2", dev0, DEPTH0_TOL, dev0 <= DEPTH0_TOL,
                criterion="<= tol", detail="same mesh, same matrix, same load: rounding only", digits=3),
        C.check("depth0_uniform_flux_mean", "depth = 0, λ_r = λ_e: |source mean / (32/(3π²) ΔT_parallel) − 1|",
                dev_uniform, ANALYTIC_TOL, dev_uniform <= ANALYTIC_TOL, criterion="<= tol",
                detail="the uniform-flux disk's mean 8 q a/(3π λ) with λ = λ_e + λ_r (exact at rest); the "
                       "difference is the mesh error of the finest level", digits=3),
        C.check("insulated_axis", "λ_r = 0, depth = a: max axis error against the mirrored cylinder's exact "
                "potential (relative to its maximum)", dev_axis, ANALYTIC_TOL, dev_axis <= ANALYTIC_TOL,
                criterion="<= tol", detail="fem_reference.subsurface.insulated_uniform_axis_temperature; finest level",
                digits=3),
        C.check("parallel_ratio_grows_with_depth", "λ_r = 10 λ_e: smallest increase of the ratio to the parallel "
                "law between successive depths", float(np.min(monotone)), 0.0, bool(np.all(monotone > 0)),
                criterion="> tol", detail="heat released deeper has a longer path to the conducting wall",
                digits=3, source=f"data/{NAME}_table.csv"),
        C.check("two_limit_identity", "Every finite λ_r is the conductivity-weighted mean of the insulating "
                "and the perfectly conducting counter body: max relative deviation (source mean, interface mean, "
                "heat into the counter body)", dev_mix, DEPTH0_TOL, dev_mix <= DEPTH0_TOL, criterion="<= tol",
                detail="T = (λ_e T_ins + λ_r T_wall)/(λ_e + λ_r), Q_r = λ_r/(λ_e + λ_r) Q_wall: exact (the counter "
                       "body is the elastomer's mirror image; fem_reference.subsurface.partition_mixture)",
                digits=3),
        C.check("mesh_error", f"Estimated relative mesh error of the reported source means (refine {levels[-1]}, "
                "Richardson over the levels), max over all cases", mesh_max, MESH_TOL, mesh_max <= MESH_TOL,
                criterion="<= tol", detail=f"levels {list(levels)}, cells per quarter turn "
                f"{s['base_cells']}·√2^level; observed orders {np.min(orders):.2f}–{np.max(orders):.2f} "
                f"in h; largest change refine 0→1: {change_max:.2e}", digits=3,
                source=f"data/{NAME}_table.nc: mesh_error"),
        C.check("domain_size", f"Source mean at depth {d_max:g} a, λ_r = 10 λ_e: relative change from outer "
                f"radius {s['domain_outer_radii'][0]:g} a to {s['domain_outer_radii'][1]:g} a", dev_domain,
                DOMAIN_TOL, dev_domain <= DOMAIN_TOL, criterion="<= tol",
                detail="truncation of the far field (monopole Robin condition)", digits=3),
    ]

    def val(name, j, k, i=iu):
        return float(arr[name][i, j, k])

    findings = [
        C.finding("depth_a_lambda10_parallel", "depth = a, λ_r = 10 λ_e: source mean temperature over the "
                  "parallel law's ΔT", val("ratio_parallel", j10, k1), headline=True, digits=3,
                  detail=f"and {val('ratio_series', j10, k1):.3g} times the series law's; "
                         f"{val('heat_fraction_2', j10, k1):.0%} of the heat enters the counter body",
                  source=f"data/{NAME}_table.csv"),
        C.finding("depth_a_lambda10_series", "depth = a, λ_r = 10 λ_e: source mean temperature over the "
                  "series law's ΔT", val("ratio_series", j10, k1), headline=True, digits=3,
                  source=f"data/{NAME}_table.csv"),
        C.finding("depth_a_lambda1_parallel", "depth = a, λ_r = λ_e: source mean temperature over the parallel "
                  "law's ΔT", val("ratio_parallel", j1, k1), digits=3,
                  detail=f"and {val('ratio_series', j1, k1):.3g} times the series law's",
                  source=f"data/{NAME}_table.csv"),
        C.finding("depth_a_rigid_single", "depth = a, λ_r = ∞ (perfectly conducting counter body): source mean "
                  "temperature over the elastomer-alone ΔT Q/(4aλ_e) (= the series law's)",
                  val("ratio_single", jinf, k1), headline=True, digits=3,
                  detail="the parallel law predicts no temperature rise at all here",
                  source=f"data/{NAME}_table.csv"),
        C.finding("depth0_lambda10_parallel", "depth = 0, λ_r = 10 λ_e: source (= interface) mean over the "
                  "parallel law's ΔT", val("ratio_parallel", j10, 0), digits=4,
                  detail="the uniform-flux disk's 32/(3π²) = 1.081 (the law is for an isothermal contact)",
                  source=f"data/{NAME}_table.csv"),
        C.finding("c_insulated_depth_a", "depth = a: c_ins = 4aλ_e T̄_source/Q with an insulating counter body",
                  float(lim["c_insulated"][iu, k1]), digits=3,
                  detail="ratio to the parallel law = c_ins + (λ_r/λ_e) c_wall, exact for every λ_r",
                  source=f"data/{NAME}_two_limit.csv"),
        C.finding("c_wall_depth_a", "depth = a: c_wall = 4aλ_e T̄_source/Q with a perfectly conducting counter "
                  "body", val("ratio_single", jinf, k1), digits=3, source=f"data/{NAME}_two_limit.csv"),
        C.finding("mesh_error_max", "Largest estimated relative mesh error of the table", mesh_max, digits=2),
    ]
    if "isothermal" in shapes:
        ii = shapes.index("isothermal")
        findings.append(C.finding(
            "depth_a_lambda10_parallel_isothermal", "isothermal lateral shape, depth = a, λ_r = 10 λ_e: source "
            "mean over the parallel law's ΔT", val("ratio_parallel", j10, k1, ii), digits=3,
            detail=f"depth 0: {val('ratio_parallel', j10, 0, ii):.4f} (the parallel law, exact at rest); series "
                   f"ratio at depth a {val('ratio_series', j10, k1, ii):.3g}", source=f"data/{NAME}_table.csv"))

    rows = []
    for i, shape in enumerate(shapes):
        for j, lr in enumerate(ratios):
            for k, d in enumerate(depths):
                rows.append([shape, d, _label(lr)] + [float(arr[n][i, j, k]) for n in (
                    "ratio_parallel", "ratio_series", "ratio_single", "interface_ratio_parallel",
                    "heat_fraction_2", "ratio_parallel_extrapolated", "ratio_series_extrapolated",
                    "mesh_error", "mesh_change_01", "observed_order")])
    tables = {"table": C.table(
        "Source spread over a depth of the elastomer under a counter body (Pe = 0): heat-weighted mean "
        "temperature of the source over the parallel law Q/(4a(λ_e+λ_r)) and the series law Q/(4aλ*), "
        f"finest mesh (refine {levels[-1]}), with the Richardson-extrapolated ratios and the mesh error estimate",
        ["shape", "depth_over_a", "lambda_r_over_lambda_e", "ratio_parallel", "ratio_series", "ratio_single",
         "interface_ratio_parallel", "heat_fraction_counter_body", "ratio_parallel_extrapolated",
         "ratio_series_extrapolated", "mesh_error_estimate", "change_refine_0_to_1", "observed_order"], rows)}
    tables["two_limit"] = C.table(
        "The two limits that fix every counter body exactly: c_ins and c_wall = 4aλ_e T̄_source/Q with an "
        "insulating and a perfectly conducting counter body; T̄_source/ΔT_parallel = c_ins + (λ_r/λ_e) c_wall, "
        "T̄_source/ΔT_series = (c_ins + (λ_r/λ_e) c_wall) λ_e λ_r/(λ_e + λ_r)²",
        ["shape", "depth_over_a", "c_insulated", "c_wall", "mesh_error_c_insulated", "mesh_error_c_wall"],
        [[shape, d, float(lim["c_insulated"][i, k]), float(arr["ratio_single"][i, jinf, k]),
          float(lim["c_insulated_mesh_error"][i, k]), float(arr["mesh_error"][i, jinf, k])]
         for i, shape in enumerate(shapes) for k, d in enumerate(depths)])
    lr_coord = np.array([float(x) for x in ratios])
    data = xr.Dataset({n: (("shape", "lambda_ratio", "depth"), arr[n]) for n in names},
                      coords={"shape": list(shapes), "lambda_ratio": lr_coord, "depth": np.array(depths, float)})
    for n, v in lim.items():
        data[n] = (("shape", "depth"), v)
    data["depth"].attrs = {"units": "a", "long_name": "source depth over the contact radius"}
    data["lambda_ratio"].attrs = {"units": "1", "long_name": "λ_r/λ_e (inf: perfectly conducting)"}
    data.attrs = {"lambda1": LAMBDA1, "power_W": 1.0, "radius_m": 1.0,
                  "fem_provenance": dumps(fem_provenance({"levels": list(levels), **kw,
                                                          "depths": list(depths),
                                                          "lambda_ratios": [_label(x) for x in ratios],
                                                          "shapes": list(shapes)}))}
    r_a = results[("uniform", 10.0, 1.0)][0]
    series_max = float(np.nanmax(arr["ratio_series"]))
    summary = (
        "A heat source spread uniformly over r < a, −depth < z < 0 of the elastomer, under a counter body "
        "touching it on the contact disk only (Pe = 0, axisymmetric FEM, exact source loads). At depth = 0 "
        "the source is the interface flux of interface_heat and its mean sits at the parallel law (times "
        "1.081 for a uniform rather than isothermal flux). With depth the counter body's path gets longer: "
        f"at depth = a with λ_r = 10 λ_e the source's mean temperature is {r_a.ratio_parallel:.3g} times the "
        f"parallel law and {r_a.ratio_series:.3g} times the series law, and "
        f"{r_a.heat_fraction_2:.0%} of the heat still enters the counter body. With a perfectly conducting "
        f"counter body the rise is {val('ratio_single', jinf, k1):.3g} times the elastomer-alone ΔT "
        "(= the series law) at depth a, not zero. Exactly (the counter body is the elastomer's mirror "
        "image), the field for any λ_r is the conductivity-weighted mean of the insulating and the perfectly "
        "conducting counter body, so T̄_source/ΔT_parallel = c_ins + (λ_r/λ_e) c_wall with two numbers per "
        f"depth (at depth a: c_ins = {float(lim['c_insulated'][iu, k1]):.3g}, c_wall = "
        f"{val('ratio_single', jinf, k1):.3g}; at depth 0: {float(lim['c_insulated'][iu, 0]):.4g} and "
        f"{val('ratio_single', jinf, 0):.3g}). The parallel law therefore "
        "underestimates subsurface heating for a well-conducting counter body (without bound as λ_r/λ_e "
        f"grows) and overestimates it for λ_r = λ_e ({val('ratio_parallel', j1, k1):.3g} at depth a); "
        + ("the series law overestimates it in every case of the table (largest ratio "
           f"{series_max:.3g}). " if series_max < 1 else
           f"the ratio to the series law reaches {series_max:.3g}. ")
        + f"Mesh: estimated relative error ≤ {mesh_max:.1e} (observed orders {np.min(orders):.2f}–"
          f"{np.max(orders):.2f} in the cell size).")
    return C.finish({"name": NAME, "title": "Subsurface heat against the parallel and the series law",
                     "quick": quick, "summary": summary,
                     "parameters": {"depths": list(depths), "lambda_ratios": [_label(x) for x in ratios],
                                    "shapes": list(shapes), "levels": list(levels), "base_cells": s["base_cells"],
                                    "domain_outer_radii": list(s["domain_outer_radii"]), "lambda1": LAMBDA1,
                                    "power": 1.0, "radius": 1.0},
                     "checks": checks, "findings": findings, "tables": tables, "data": {"table": data},
                     "fields": {"depth_a_lambda10": r_a},
                     "timings": {"table_s": t1 - t0, "anchors_s": t2 - t1}}, t0)


def plot(result, outdir):
    plt = C.pyplot()
    d = result["data"]["table"]
    depth = d["depth"].values
    fig, axs = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    colours = {1.0: "tab:blue", 10.0: "tab:orange", math.inf: "tab:red"}
    styles = {"uniform": "o-", "isothermal": "s--"}
    for shape in d["shape"].values:
        for lr in d["lambda_ratio"].values:
            lr = float(lr)
            c = colours.get(lr, "k")
            lab = f"λ_r/λ_e = {_label(lr)}" + ("" if shape == "uniform" else f" ({shape})")
            sel = d.sel(shape=shape, lambda_ratio=lr)
            if math.isfinite(lr):
                axs[0].plot(depth, sel["ratio_parallel"].values, styles[shape], color=c, label=lab)
            axs[1].plot(depth, sel["ratio_series"].values, styles[shape], color=c, label=lab)
            axs[2].plot(depth, sel["ratio_single"].values, styles[shape], color=c, label=lab)
        axs[2].plot(depth, d["c_insulated"].sel(shape=shape).values, styles[shape], color="0.4",
                    label="λ_r/λ_e = 0 (c_ins)" + ("" if shape == "uniform" else f" ({shape})"))
    axs[0].axhline(1.0, color="k", lw=0.7)
    axs[0].set(xlabel="depth / a", ylabel="T̄_source / [Q/(4a(λ_e+λ_r))]", title="against the parallel law")
    axs[1].set(xlabel="depth / a", ylabel="T̄_source / [Q/(4aλ*)]", title="against the series law")
    axs[2].set(xlabel="depth / a", ylabel="T̄_source / [Q/(4aλ_e)]", title="against the elastomer alone")
    for ax in axs:
        ax.legend(fontsize=7)
        ax.set_ylim(bottom=0.0)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    return [{"file": str(p), "caption": "Heat-weighted mean temperature of a source spread over r < a, "
             "−depth < z < 0 of the elastomer under a counter body touching it on the disk, over the parallel "
             "law's ΔT (left; infinite for a perfectly conducting counter body, not drawn), the series law's "
             "(middle) and the elastomer-alone ΔT (right; with the insulating counter body, c_ins), vs "
             "depth/a (Pe = 0, FEM, finest mesh). Any λ_r follows exactly from the two limits: "
             "T̄/ΔT_parallel = c_ins + (λ_r/λ_e) c_wall."}]


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
