"""The Winkler cross-check, mesh-convergence and domain-size studies.

Conventions as in :mod:`fem_reference.solve`: ``Pe = v0 a / (2 kappa)``,
``conductance_ratio = Q / (4 a lambda Delta T)`` for the isothermal disk, the
3D heat flow over the 1D model's ``sum 2 lambda* dx Delta T`` on the chord of
length ``2a`` (Eqs. 38-41).

Functions
---------
:func:`winkler_crosscheck`
    Table of the ratio over Pe and the Pe up to which the Winkler
    conductance holds within 1% and 5%.
:func:`convergence_study`
    Error (or successive change) against mesh size, observed order by
    ``np.polyfit`` on log-log data, Richardson extrapolation.
:func:`domain_size_study`
    Dependence on the outer radius; truncation error at the default radius.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import optimize

from fem_reference import analytic, solve
from fem_reference import mesh as fmesh
from fem_reference.provenance import provenance

__all__ = [
    "DEFAULT_PECLETS",
    "CrosscheckTable",
    "winkler_crosscheck",
    "observed_order",
    "convergence_study",
    "domain_size_study",
    "TABLE_PECLETS",
    "richardson",
    "conductance_table",
]

DEFAULT_PECLETS = (0.0, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0)


class CrosscheckTable(list):
    """Rows of :func:`winkler_crosscheck` (a ``list`` of dicts) with the summary attached.

    Attributes
    ----------
    limits : dict
        ``{"1%": Pe_1, "5%": Pe_5}``: largest Pe with ``|ratio - 1|`` within
        the tolerance (``None`` if not bracketed by the table).
    reference : dict
        The same-mesh 3D ratio at Pe = 0 and the axisymmetric one, with the
        exact value 1.
    provenance : dict
        Version, commit, parameters, total time.
    """

    def __init__(self, rows, limits, reference, provenance_):
        super().__init__(rows)
        self.limits = limits
        self.reference = reference
        self.provenance = provenance_

    def as_dict(self) -> dict:
        """JSON-serialisable form: ``rows``, ``limits``, ``reference``, provenance."""
        return {"rows": list(self), "limits": dict(self.limits), "reference": dict(self.reference), **self.provenance}


def _ratio_3d(pe, refine, base_cells, outer_radius):
    r = solve.disk("isothermal", peclet=pe, refine=refine, base_cells=base_cells, outer_radius=outer_radius, method="3d")
    return r


def winkler_crosscheck(
    peclets=DEFAULT_PECLETS,
    refine: int = 0,
    base_cells: int | None = None,
    outer_radius: float | None = None,
    locate: bool = True,
    tolerances=(0.01, 0.05),
) -> CrosscheckTable:
    """Cross-check the Winkler conductance ``4 a lambda*`` against 3D field solutions.

    For every Pe the isothermal disk is solved in 3D and
    ``Q_FEM / (sum 2 lambda dx Delta T) = Q_FEM / (4 a lambda Delta T)`` is
    reported twice: raw, and divided by the same mesh's Pe = 0 ratio
    (``conductance_ratio_corrected``), which removes the discretisation error
    shared by all Pe (at the default mesh the raw Pe = 0 ratio is about 1.006,
    as large as the physical effect at Pe = 0.01). The Pe limits are taken on
    the corrected ratio.

    Parameters
    ----------
    peclets : sequence of float
        Peclet numbers ``v0 a/(2 kappa)``; 0 is added if missing.
    refine : int
        Refinement level of the 3D mesh.
    base_cells : int, optional
        Cells per quarter turn at ``refine = 0`` (default ``mesh.N_NU_3D``).
    outer_radius : float, optional
        Outer radius [units of a] (default ``solve.OUTER_RADIUS_3D``).
    locate : bool
        Refine each limit by root finding in ``log Pe`` with further 3D solves
        (relative tolerance 1% in Pe); otherwise interpolate ``log(ratio - 1)``
        linearly in ``log Pe`` between the bracketing table entries.
    tolerances : sequence of float
        Relative deviations for which the limiting Pe is reported.

    Returns
    -------
    CrosscheckTable
        A list of dicts with keys ``peclet, conductance_ratio,
        conductance_ratio_corrected, small_peclet_asymptote,
        high_peclet_asymptote, dofs, seconds``; attributes ``limits``,
        ``reference``, ``provenance``.
    """
    start = time.perf_counter()
    pes = sorted({solve._check_peclet(p) for p in peclets} | {0.0})
    for tol in tolerances:
        if not 0 < float(tol) < 1:
            raise ValueError(f"tolerances must lie in (0, 1), got {tol!r}")
    results = {pe: _ratio_3d(pe, refine, base_cells, outer_radius) for pe in pes}
    q0 = results[0.0].conductance_ratio
    axi = solve.disk("isothermal", peclet=0.0)
    rows = []
    for pe in pes:
        r = results[pe]
        rows.append(
            {
                "peclet": pe,
                "conductance_ratio": r.conductance_ratio,
                "conductance_ratio_corrected": r.conductance_ratio / q0,
                "small_peclet_asymptote": float(analytic.conductance_ratio_small_peclet(pe)),
                "high_peclet_asymptote": float(analytic.conductance_ratio_high_peclet(pe)),
                "dofs": r.dofs,
                "seconds": r.seconds,
            }
        )

    def deviation(pe):
        return _ratio_3d(pe, refine, base_cells, outer_radius).conductance_ratio / q0 - 1.0

    limits = {}
    extra = []
    for tol in tolerances:
        key = f"{100 * tol:g}%"
        dev = np.array([row["conductance_ratio_corrected"] - 1.0 for row in rows])
        above = np.nonzero(np.abs(dev) > tol)[0]
        if above.size == 0 or above[0] == 0:
            limits[key] = None
            continue
        i = above[0]
        p_lo, p_hi = rows[i - 1]["peclet"], rows[i]["peclet"]
        d_lo, d_hi = dev[i - 1], dev[i]
        if p_lo > 0 and d_lo > 0 and d_hi > 0:
            w = (np.log(tol) - np.log(d_lo)) / (np.log(d_hi) - np.log(d_lo))
            guess = float(np.exp(np.log(p_lo) + w * (np.log(p_hi) - np.log(p_lo))))
        else:
            guess = p_lo + (tol - abs(d_lo)) / (abs(d_hi) - abs(d_lo)) * (p_hi - p_lo)
        if locate and p_lo > 0:
            f = lambda lp: abs(deviation(float(np.exp(lp)))) - tol  # noqa: E731
            lp = optimize.brentq(f, np.log(p_lo), np.log(p_hi), xtol=0.01, rtol=1e-3)
            limits[key] = float(np.exp(lp))
        else:
            limits[key] = guess
        extra.append({"tolerance": tol, "interpolated": guess, "located": limits[key] if locate else None})
    reference = {
        "exact": 1.0,
        "three_d_pe0": q0,
        "axisymmetric_pe0": axi.conductance_ratio,
        "axisymmetric_dofs": axi.dofs,
        "limit_search": extra,
    }
    params = {
        "peclets": pes,
        "refine": refine,
        "base_cells": base_cells if base_cells is not None else fmesh.N_NU_3D,
        "outer_radius": results[0.0].outer_radius,
        "locate": locate,
        "tolerances": list(tolerances),
    }
    prov = provenance(params)
    prov["seconds"] = time.perf_counter() - start
    prov["timings"] = {"table": float(sum(row["seconds"] for row in rows)), "total": prov["seconds"]}
    return CrosscheckTable(rows, limits, reference, prov)


def observed_order(h, errors) -> float:
    """Observed convergence order: slope of ``log|error|`` against ``log h`` by ``np.polyfit``.

    Parameters
    ----------
    h : array_like
        Mesh sizes (any consistent unit), at least 2.
    errors : array_like
        Errors (or successive differences) at those sizes, nonzero.

    Returns
    -------
    float
        Fitted exponent ``p`` in ``|error| ~ h**p``.
    """
    h = np.asarray(h, dtype=float)
    e = np.abs(np.asarray(errors, dtype=float))
    if h.size < 2 or h.size != e.size:
        raise ValueError("need at least two (h, error) pairs of equal length")
    if np.any(e <= 0) or np.any(h <= 0):
        raise ValueError("errors and h must be nonzero")
    return float(np.polyfit(np.log(h), np.log(e), 1)[0])


def _quantity(bc, peclet, result):
    """Quantity studied and its exact value (``None`` where none is known)."""
    if bc == "isothermal":
        return result.conductance_ratio, (1.0 if peclet == 0 else None)
    if bc == "flux":
        return result.mean_temperature_scaled, analytic.uniform_flux_mean_temperature(peclet)
    if bc == "profile":
        return result.heat_flow_scaled, (4.0 / 3.0 if peclet == 0 else None)
    if bc == "two-body":
        return result.conductance_ratio, 1.0
    raise ValueError(f"bc must be 'isothermal', 'flux', 'profile' or 'two-body', got {bc!r}")


def convergence_study(
    bc: str = "isothermal",
    peclet: float = 0.0,
    refines=(0, 1, 2, 3),
    base_cells: int | None = None,
    method: str = "auto",
    lambdas=(1.0, 3.0),
) -> dict:
    """Mesh-convergence study with the observed order of convergence.

    Studied quantity: ``conductance_ratio`` (isothermal, two-body), mean
    temperature in units of ``q a/lambda`` (flux) or ``Q/(a lambda Delta T)``
    (profile, default MDR parabola). Where an exact value is known the errors
    are fitted; otherwise the successive differences ``|v_{k+1} - v_k|``
    (which scale like ``h**p`` as well). Mesh size ``h = (pi/2)/cells``, the
    angular cell size.

    Parameters
    ----------
    bc : {"isothermal", "flux", "profile", "two-body"}
    peclet : float
        Peclet number (``two-body``: must be 0).
    refines : sequence of int
        At least three refinement levels.
    base_cells : int, optional
        Cells per quarter turn at ``refine = 0``.
    method : {"auto", "axisymmetric", "3d"}
        Passed to :func:`fem_reference.solve.disk`.
    lambdas : (float, float)
        Conductivities for ``bc="two-body"``.

    Returns
    -------
    dict
        ``rows`` (refine, cells, h, dofs, value, error, seconds), ``order``,
        ``exact`` (or ``None``), ``extrapolated`` (Richardson with the
        observed order from the two finest levels), provenance.
    """
    refines = [int(k) for k in refines]
    if len(refines) < 3:
        raise ValueError(f"refines needs at least 3 levels, got {refines!r}")
    start = time.perf_counter()
    rows = []
    exact = None
    for k in refines:
        if bc == "two-body":
            if peclet != 0:
                raise ValueError("peclet must be 0 for bc='two-body'")
            r = solve.two_body(lambdas[0], lambdas[1], refine=k, base_cells=base_cells)
        else:
            r = solve.disk(bc, peclet=peclet, refine=k, base_cells=base_cells, method=method)
        value, exact = _quantity(bc, peclet, r)
        rows.append({"refine": k, "cells": r.cells, "h": 0.5 * np.pi / r.cells, "dofs": r.dofs, "value": value, "seconds": r.seconds})
    h = np.array([row["h"] for row in rows])
    v = np.array([row["value"] for row in rows])
    if exact is not None:
        err = v - exact
        for row, e in zip(rows, err):
            row["error"] = float(e)
        order = observed_order(h, err)
    else:
        diffs = np.diff(v)
        for row, e in zip(rows, np.concatenate([[np.nan], diffs])):
            row["error"] = None if np.isnan(e) else float(e)
        order = observed_order(h[1:], diffs)
    ratio = h[-2] / h[-1]
    extrapolated = float(v[-1] + (v[-1] - v[-2]) / (ratio**order - 1.0))
    params = {"bc": bc, "peclet": peclet, "refines": refines, "base_cells": base_cells, "method": method}
    prov = provenance(params)
    prov["seconds"] = time.perf_counter() - start
    return {"rows": rows, "order": order, "exact": exact, "extrapolated": extrapolated, **prov}


def domain_size_study(
    bc: str = "isothermal",
    peclet: float = 0.0,
    outer_radii=(5.0, 10.0, 20.0, 40.0, 80.0),
    refine: int = 2,
    base_cells: int | None = None,
    method: str = "auto",
    mu_c: float = 1e3,
) -> dict:
    """Far-field truncation error: the result against the outer radius ``R``.

    The mesh keeps its near field fixed as ``R`` grows (the radial steps
    are identical up to the last one) and uses uniform log-polar cells in the
    far field (``mu_c`` large), so that the added shells are resolved as
    well as the inner ones and the change with ``R`` is the truncation
    error of the far-field condition, not the discretisation error of coarse
    outer cells. The error at each ``R`` is taken against the largest one.

    Parameters
    ----------
    bc : {"isothermal", "flux", "profile"}
    peclet : float
        ``Pe``.
    outer_radii : sequence of float
        Outer radii [units of a], at least 3, increasing.
    refine, base_cells, method
        Mesh resolution and formulation, as in :func:`fem_reference.solve.disk`.
    mu_c : float
        Radial grading length (large: uniform log-polar far field).

    Returns
    -------
    dict
        ``rows`` (outer_radius, value, change = value - value at the largest
        R, dofs, seconds), ``decay_exponent`` (fit of ``|change| ~ R**-p`` on
        all but the largest R; ``None`` if the changes are at round-off),
        provenance.
    """
    radii = [float(R) for R in outer_radii]
    if len(radii) < 3 or np.any(np.diff(radii) <= 0):
        raise ValueError(f"outer_radii must be at least 3 increasing values, got {outer_radii!r}")
    start = time.perf_counter()
    rows = []
    for R in radii:
        r = solve.disk(bc, peclet=peclet, refine=refine, base_cells=base_cells, method=method, outer_radius=R, mu_c=mu_c)
        value, _ = _quantity(bc, peclet, r)
        rows.append({"outer_radius": r.outer_radius, "value": value, "dofs": r.dofs, "seconds": r.seconds})
    v_inf = rows[-1]["value"]
    for row in rows:
        row["change"] = row["value"] - v_inf
    ch = np.array([abs(row["change"]) for row in rows[:-1]])
    Rs = np.array([row["outer_radius"] for row in rows[:-1]])
    decay = None
    if np.all(ch > 1e-12 * abs(v_inf)):
        decay = -observed_order(Rs, ch)
    params = {"bc": bc, "peclet": peclet, "outer_radii": radii, "refine": refine, "base_cells": base_cells, "method": method, "mu_c": mu_c}
    prov = provenance(params)
    prov["seconds"] = time.perf_counter() - start
    return {"rows": rows, "decay_exponent": decay, **prov}


#: Peclet numbers of the isothermal-disk conductance table (mdrflash.conduction.CONDUCTANCE_TABLE)
TABLE_PECLETS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def richardson(values, ratio: float = np.sqrt(2.0), order_bounds=(1.0, 2.5), default_order: float = 1.8) -> dict:
    """Richardson extrapolation of three results on meshes refined by ``ratio``.

    The observed order ``p = log((v1 - v0)/(v2 - v1))/log(ratio)`` is used when the
    differences have the same sign and ``p`` lies within ``order_bounds``; otherwise
    ``default_order`` (the order measured on the isothermal disk, 1.76-1.84) and
    ``order_used = "default"``.

    Parameters
    ----------
    values : sequence of 3 float
        Coarse, medium, fine.
    ratio : float
        Refinement ratio of the cell size between levels.

    Returns
    -------
    dict
        ``extrapolated``, ``order``, ``order_used`` (``"observed"`` or ``"default"``),
        ``error_estimate`` (extrapolated minus finest).
    """
    v0, v1, v2 = (float(v) for v in values)
    d1, d2 = v1 - v0, v2 - v1
    order, used = default_order, "default"
    if d1 != 0 and d2 != 0 and d1 * d2 > 0:
        p = float(np.log(d1 / d2) / np.log(ratio))
        if order_bounds[0] <= p <= order_bounds[1]:
            order, used = p, "observed"
    ext = v2 + d2 / (ratio**order - 1.0)
    return {"extrapolated": ext, "order": order, "order_used": used, "error_estimate": ext - v2}


def conductance_table(peclets=TABLE_PECLETS, refines=(0, 1, 2), base_cells: int | None = None) -> dict:
    """The moving isothermal disk's conductance ``g_iso(Pe) = Q/(4 a lambda Delta T)``, Richardson-extrapolated.

    For every Pe the 3D problem is solved on three meshes (``refine`` levels, cell
    size ratio ``sqrt(2)``; above ``solve.BOUNDARY_LAYER_PECLET`` the meshes get
    the boundary-layer subdivision of :func:`fem_reference.solve.boundary_layer_first_step`).
    Two extrapolations: of the raw ratio, and of the ratio divided by the same mesh's
    Pe = 0 value (``corrected``, which removes the discretisation error shared with
    Pe = 0; exact value 1 at Pe = 0). The table of ``mdrflash.conduction`` is the
    extrapolated corrected ratio.

    Parameters
    ----------
    peclets : sequence of float
        Pe values in ``(0, PECLET_MAX]``.
    refines : sequence of 3 int
        Refinement levels.
    base_cells : int, optional
        Cells per quarter turn at ``refine = 0`` (default ``mesh.N_NU_3D``).

    Returns
    -------
    dict
        ``rows`` (peclet, raw per level, corrected per level, extrapolated raw and
        corrected, orders, dofs, seconds), ``pe0`` (the Pe = 0 rows and the raw
        extrapolation's deviation from 1), provenance.
    """
    refines = [int(k) for k in refines]
    if len(refines) != 3:
        raise ValueError(f"refines needs exactly 3 levels, got {refines!r}")
    start = time.perf_counter()
    pe0 = [solve.disk("isothermal", peclet=0.0, method="3d", refine=k, base_cells=base_cells) for k in refines]
    g0 = [r.conductance_ratio for r in pe0]
    rows = []
    for pe in peclets:
        pe = solve._check_peclet(pe)
        if pe == 0:
            continue
        res = []
        for k in refines:
            res.append(solve.disk("isothermal", peclet=pe, refine=k, base_cells=base_cells))
            solve.clear_cache()
        raw = [r.conductance_ratio for r in res]
        cor = [g / g_0 for g, g_0 in zip(raw, g0)]
        ext_raw = richardson(raw)
        ext_cor = richardson(cor)
        rows.append({"peclet": pe, "raw": raw, "corrected": cor,
                     "extrapolated_raw": ext_raw["extrapolated"], "order_raw": ext_raw["order"],
                     "extrapolated": ext_cor["extrapolated"], "order": ext_cor["order"],
                     "order_used": ext_cor["order_used"], "error_estimate": ext_cor["error_estimate"],
                     "mu_first": solve.boundary_layer_first_step(pe),
                     "dofs": [r.dofs for r in res], "seconds": [r.seconds for r in res]})
    ext0 = richardson(g0)
    params = {"peclets": list(peclets), "refines": refines, "base_cells": base_cells or fmesh.N_NU_3D}
    prov = provenance(params)
    prov["seconds"] = time.perf_counter() - start
    return {"rows": rows, "pe0": {"raw": g0, "extrapolated": ext0["extrapolated"], "order": ext0["order"],
                                  "dofs": [r.dofs for r in pe0]}, **prov}
