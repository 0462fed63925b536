"""FEM cross-check of the Winkler conductance (fem_reference) and what it implies for the
range of v̄ and dx where the 1D local thermal model holds.

The 1D model gives every site the conductance ``2 λ* dx`` (Eqs. 38-41): a contact of
half-width ``a`` conducts ``4 a λ* ΔT``, the 3D result of an isothermal disk on a half-space
at rest (Eq. 37). With sliding, the material streams past the contact at ``v0``; the 3D
convection-diffusion solution (Eq. 32, :func:`fem_reference.winkler_crosscheck`) gives
``Q_FEM/(4 a λ ΔT)`` over the Péclet number ``Pe = v0 a/(2κ)``, and the Pe up to which the
Winkler value holds within 1 % and 5 %. (The ratio is taken relative to the same mesh's
Pe = 0 value, which removes the shared discretisation error.)

Implication: the local model needs ``v0 a/(2κ) ≤ Pe_1%``, i.e.
``v̄ = v0 τ0/dx ≤ 2 κ τ0 Pe_1% / (a dx)``. For a single-site contact ``a = dx/2`` this is
``v̄ ≤ 4 κ τ0 Pe_1%/dx²``. κ is not a parameter of the 1D model (λ* alone enters); the table
uses κ = 1e-7 m²/s, typical of elastomers (λ ≈ 0.2 W/(m K), ρc ≈ 2e6 J/(m³ K)).
"""

import time

import numpy as np

from mdrflash import paper
from mdrflash.io import dumps

from . import _common as C

NAME = "check_fem_winkler"
KAPPA = 1e-7  # [m²/s] elastomer thermal diffusivity assumed for the implication table
TAU0 = paper.VISCOSITY / paper.SHEAR_MODULUS
QUICK = {"pecletes": (0.0, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0), "base_cells": 12, "locate": False,
         "sensitivity_base_cells": 16, "sensitivity_pecletes": (0.0, 0.01, 0.03, 0.1),
         "field_base_cells": 12}
FULL = {"pecletes": (0.0, 0.003, 0.01, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0),
        "base_cells": None, "locate": True, "sensitivity_base_cells": 16,
        "sensitivity_pecletes": (0.0, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0), "field_base_cells": None}
DX_LIST = (0.5e-6, 1e-6, 2e-6, 5e-6, 10e-6)
SITES = (1, 10, 100)  # contact length in sites: a = sites · dx / 2


def vbar_limit(pe_limit, a, dx, kappa=KAPPA, tau0=TAU0):
    """Largest v̄ = v0 τ0/dx with ``v0 a/(2κ) <= pe_limit`` (a, dx [m], κ [m²/s], τ0 [s])."""
    return 2.0 * kappa * tau0 * pe_limit / (a * dx)


def run(quick=False, *, workdir=None, workers=None):
    import xarray as xr

    from fem_reference import analytic as fa
    from fem_reference import solve
    from fem_reference.crosscheck import winkler_crosscheck
    t0 = time.perf_counter()
    s = QUICK if quick else FULL
    tab = winkler_crosscheck(peclets=s["pecletes"], refine=0, base_cells=s["base_cells"],
                             locate=s["locate"])
    t1 = time.perf_counter()
    sens = winkler_crosscheck(peclets=s["sensitivity_pecletes"], refine=0,
                              base_cells=s["sensitivity_base_cells"], locate=False)
    t2 = time.perf_counter()
    axi = solve.disk("isothermal", peclet=0.0)
    moving = solve.disk("isothermal", peclet=1.0, base_cells=s["field_base_cells"])
    t3 = time.perf_counter()
    pe = np.array([r["peclet"] for r in tab])
    cor = np.array([r["conductance_ratio_corrected"] for r in tab])
    raw = np.array([r["conductance_ratio"] for r in tab])
    small = np.array([r["small_peclet_asymptote"] for r in tab])
    p1, p5 = tab.limits.get("1%"), tab.limits.get("5%")
    q1 = sens.limits.get("1%")
    data = xr.Dataset({"conductance_ratio": ("peclet", raw),
                       "conductance_ratio_corrected": ("peclet", cor),
                       "small_peclet_asymptote": ("peclet", small),
                       "high_peclet_asymptote": ("peclet", np.array(
                           [float(r["high_peclet_asymptote"]) for r in tab])),
                       "dofs": ("peclet", np.array([r["dofs"] for r in tab]))},
                      coords={"peclet": pe})
    data.attrs = {"pe_limit_1pct": np.nan if p1 is None else p1,
                  "pe_limit_5pct": np.nan if p5 is None else p5,
                  "three_d_pe0_raw": tab.reference["three_d_pe0"],
                  "axisymmetric_pe0": tab.reference["axisymmetric_pe0"],
                  "fem_provenance": dumps(tab.provenance)}
    i01 = int(np.argmin(abs(pe - 0.01)))
    dev_small = float(abs(cor[i01] - fa.conductance_ratio_small_peclet(pe[i01])))
    axi_dev = float(abs(axi.conductance_ratio - 1.0))
    mesh_dev = float(abs(p1 / q1 - 1)) if p1 and q1 else np.nan
    checks = [
        C.check("pe0_exact", "Pe = 0 (axisymmetric): |Q_FEM/(4 a λ ΔT) − 1| (Eq. 37)", axi_dev,
                5e-3, axi_dev <= 5e-3, criterion="<= tol",
                detail=f"{axi.dofs} nodes; the exact 3D constriction result 4 a λ ΔT, which the "
                       "Winkler chain reproduces by construction", digits=3,
                source=f"data/{NAME}_table.csv"),
        C.check("small_pe_asymptote", f"Pe = {pe[i01]:g}: |ratio − (1 + 2 Pe/π)|", dev_small,
                1e-3, dev_small <= 1e-3, criterion="<= tol",
                detail="small-Pe expansion of the moving isothermal disk "
                       "(fem_reference.analytic.conductance_ratio_small_peclet)", digits=3,
                source=f"data/{NAME}_table.csv"),
        C.check("pe_limit_mesh", "1 % limit: relative change with the mesh "
                f"({s['base_cells'] or 'default'} vs {s['sensitivity_base_cells']} cells)",
                mesh_dev, 0.05, bool(np.isfinite(mesh_dev) and mesh_dev <= 0.05),
                criterion="<= tol", digits=3),
    ]
    findings = [
        C.finding("pe_1pct", "Winkler conductance within 1 % up to Pe", p1 if p1 else np.nan,
                  detail="Pe = v0 a/(2κ); the moving contact conducts more than 4 a λ ΔT above",
                  digits=3, headline=True, source=f"data/{NAME}_table.nc: attrs pe_limit_1pct"),
        C.finding("pe_5pct", "Winkler conductance within 5 % up to Pe", p5 if p5 else np.nan,
                  digits=3, headline=True, source=f"data/{NAME}_table.nc: attrs pe_limit_5pct"),
        C.finding("vbar_max_single_site", "1D local model (1 %) holds for single-site contacts "
                  "at dx = 2 µm up to v̄", vbar_limit(p1, 1e-6, paper.DX) if p1 else np.nan,
                  detail=f"κ = {KAPPA:g} m²/s, τ0 = {TAU0:g} s: v̄ ≤ 4 κ τ0 Pe_1%/dx²; for a "
                         "contact of 10 sites ≤ "
                         f"{vbar_limit(p1, 10e-6, paper.DX) if p1 else np.nan:.3g}",
                  digits=3, headline=True),
    ]
    rows = []
    for dx in DX_LIST:
        for nsite in SITES:
            a = nsite * dx / 2
            rows.append([dx, nsite, a, vbar_limit(p1, a, dx) if p1 else np.nan,
                         vbar_limit(p5, a, dx) if p5 else np.nan,
                         vbar_limit(p1, a, dx) * dx / TAU0 if p1 else np.nan])
    tables = {
        "table": C.table("Q_FEM/(4 a λ ΔT) of the isothermal disk over Pe (3D, corrected by the "
                         "same mesh's Pe = 0 value)",
                         ["peclet", "conductance_ratio", "conductance_ratio_corrected",
                          "small_peclet_asymptote", "dofs"],
                         [[float(r["peclet"]), float(r["conductance_ratio"]),
                           float(r["conductance_ratio_corrected"]),
                           float(r["small_peclet_asymptote"]), int(r["dofs"])] for r in tab]),
        "implication": C.table(f"Largest v̄ of the 1D local thermal model (κ = {KAPPA:g} m²/s, "
                               f"τ0 = {TAU0:g} s); contact half-width a = sites · dx/2",
                               ["dx_m", "contact_sites", "a_m", "vbar_max_1pct", "vbar_max_5pct",
                                "v0_max_1pct_m_s"], rows),
    }
    summary = (
        f"The Winkler conductance 4 a λ* is exact at rest (FEM: {axi.conductance_ratio:.4f}) and "
        f"holds within 1 % up to Pe = v0 a/(2κ) = {p1:.3g} and within 5 % up to {p5:.3g}; "
        "beyond, a moving contact conducts more heat than the chain's 2 λ* dx per site and the "
        "1D temperatures are too high. For κ = 1e-7 m²/s, τ0 = 10 ms, dx = 2 µm this bounds "
        f"single-site contacts to v̄ ≲ {vbar_limit(p1, 1e-6, paper.DX):.3g} and ten-site contacts "
        f"to v̄ ≲ {vbar_limit(p1, 10e-6, paper.DX):.3g}; the bound scales as 1/(a dx), so finer "
        "discretisation raises it for single sites but not for a given physical contact size. "
        "The paper's upper v̄ = 10 is therefore near the edge of validity for multi-site "
        "contacts (for this κ).")
    return C.finish({"name": NAME, "title": "FEM cross-check of the Winkler conductance",
                     "quick": quick, "summary": summary,
                     "parameters": {**{k: v for k, v in s.items()}, "kappa": KAPPA, "tau0": TAU0},
                     "checks": checks, "findings": findings, "tables": tables,
                     "data": {"table": data},
                     "fields": {"disk_pe0_axisymmetric": axi, "disk_pe1_3d": moving},
                     "timings": {"crosscheck_s": t1 - t0, "sensitivity_s": t2 - t1,
                                 "fields_s": t3 - t2}}, t0)


def plot(result, outdir):
    plt = C.pyplot()

    from fem_reference import analytic as fa
    d = result["data"]["table"]
    pe = d["peclet"].values
    pos = pe > 0
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.3), constrained_layout=True)
    ax = axs[0]
    ax.semilogx(pe[pos], d["conductance_ratio_corrected"].values[pos], "o-",
                label="3D FEM (relative to its Pe = 0)")
    ax.semilogx(pe[pos], d["conductance_ratio"].values[pos], "x", color="0.5", label="3D FEM raw")
    fine = np.geomspace(pe[pos].min() / 2, pe.max() * 2, 200)
    ax.semilogx(fine, [fa.conductance_ratio_small_peclet(p) for p in fine], "--",
                label="1 + 2 Pe/π")
    ax.axhline(1, color="k", lw=0.7)
    for key, ls in (("pe_limit_1pct", "-."), ("pe_limit_5pct", "--")):
        lim = d.attrs.get(key)
        if lim and np.isfinite(lim):
            ax.axvline(lim, color="tab:red", ls=ls, lw=0.8, label=f"{key[9:].replace('pct', ' %')}"
                       f" limit: Pe = {lim:.3g}")
    ax.set(xlabel="Pe = v0 a/(2κ)", ylabel="Q_FEM / (4 a λ ΔT)",
           title="Winkler conductance of a moving isothermal contact")
    ax.set_ylim(0.95, max(1.2, float(np.nanmax(d["conductance_ratio"].values)) * 1.05))
    ax.legend(fontsize=7)
    ax = axs[1]
    p1 = d.attrs["pe_limit_1pct"]
    dxs = np.geomspace(0.3e-6, 20e-6, 100)
    for nsite, c in zip(SITES, ("tab:blue", "tab:green", "tab:red")):
        ax.loglog(dxs * 1e6, vbar_limit(p1, nsite * dxs / 2, dxs), color=c,
                  label=f"contact of {nsite} site{'s' if nsite > 1 else ''}")
    ax.axhline(10, color="0.5", ls=":", label="v̄ = 10 (paper's largest)")
    ax.axvline(2, color="0.5", ls="--", lw=0.7)
    ax.set(xlabel="dx [µm]", ylabel="largest v̄ of the local model (1 %)",
           title=f"where the 1D local thermal model holds (κ = {KAPPA:g} m²/s)")
    ax.legend(fontsize=7)
    p = C.save_png(fig, f"{outdir}/{NAME}.png", result)
    figs = [{"file": str(p), "caption": "Left: FEM heat flow of a moving isothermal disk over "
             "the Winkler value 4 a λ ΔT vs Pe. Right: the largest v̄ for which the 1D model's "
             "local conductance stays within 1 %, vs dx, for contacts of 1, 10, 100 sites."}]
    try:  # off-screen pyvista rendering of the 3D field (needs a working VTK off-screen backend)
        from fem_reference.export import surface_png
        q = surface_png(result["fields"]["disk_pe1_3d"], f"{outdir}/{NAME}_surface_pe1.png")
        figs.append({"file": str(q), "caption": "Surface temperature of the isothermal disk at "
                     "Pe = 1 (3D FEM; material streams to +x, the wake trails downstream)."})
    except Exception as exc:  # report without the rendering rather than fail
        result.setdefault("notes", []).append(f"surface rendering skipped: {exc}")
    return figs


def main(argv=None):
    import sys
    return C.script_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
