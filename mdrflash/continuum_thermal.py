"""Temperatures of continuum-scheme states, pointwise (docs: model/continuum-thermal).

The drivers between :func:`mdrflash.slide` and the kernels of
:mod:`mdrflash.kernels_pointwise`: the couplings of contact parts and free material, the
coupled rows (Winkler and Péclet-aware conductance), and the pointwise temperatures of
isothermal states (viscosity fixed at η0: the mechanics of :mod:`mdrflash.kernels_continuum`,
the temperatures evaluated where the heat is, in NumPy).

Every function returns the per-site arrays of :data:`SITE_FIELDS` in SI units:
``T`` the mean temperature over each segment [K], ``T_contact`` the temperature of its contact
part (the part's maximum for the paper power), ``T_free`` the highest temperature of its free
and grazing parts (NaN where a segment has none), ``contact_heat`` the heat of its contact part
[W], ``free_jump`` whether a free part started on the lower root from a middle-branch
temperature, ``grazing_length`` [m].
"""

import math

import numpy as np

from . import kernels_pointwise as KP
from .pointwise_law import law_arrays

SITE_FIELDS = ("T_contact", "T_free", "contact_heat", "free_jump", "grazing_length")
#: the force tolerance of a coupled row's isothermal start (it is only the start)
START_RTOL = 1e-3


def couplings(ctx):
    """``(Kc, Kf)``: ``K = k/(dt C T0)`` of contact parts (``C = 2 λ* dx``; 0 where λ* is
    infinite) and of free material (``C = 2 λ_f dx``, ``λ_f`` the elastomer's conductivity,
    or λ* when only λ* is given): free heat meets no interface."""
    mat = ctx.material
    scale = ctx.k / (ctx.dt * 2.0 * ctx.dx * mat.T0)
    lam_c = mat.lambda_star
    lam_f = mat.lambda_elastomer if mat.lambda_elastomer is not None else mat.lambda_star
    Kc = 0.0 if math.isinf(lam_c) else scale / lam_c
    Kf = 0.0 if math.isinf(lam_f) else scale / lam_f
    return Kc, Kf


def _law(ctx, isothermal=False):
    vl = ctx.material.viscosity_law_tuple()
    if isothermal:
        vl = (0.0, 0.0) + tuple(vl[2:5]) + (0.0, 0.0, 0.0, 0.0)  # φ ≡ 1
    return law_arrays(vl)


def _unpack(ctx, OUT):
    """SI site arrays of the kernels' outputs ``OUT`` (rows, n, NOUT)."""
    T0 = ctx.material.T0
    pscale = ctx.k / ctx.dt
    with np.errstate(invalid="ignore"):
        dT = T0 * OUT[:, :, KP.O_I]
        arrays = dict(dT_site=dT,
            w=OUT[:, :, KP.O_W].copy(), f=ctx.k * OUT[:, :, KP.O_FK],
            contact=OUT[:, :, KP.O_C] > 0.5, contact_measure=ctx.dx * OUT[:, :, KP.O_L],
            contact_part=ctx.dx * OUT[:, :, KP.O_S1:KP.O_S2 + 1],
            p=pscale * (OUT[:, :, KP.O_PC] + OUT[:, :, KP.O_PF]),
            contact_heat=pscale * OUT[:, :, KP.O_PC], T=T0 + dT,
            T_contact=T0 * OUT[:, :, KP.O_TC], T_free=T0 * OUT[:, :, KP.O_TF],
            free_jump=OUT[:, :, KP.O_J] > 0.5, grazing_length=ctx.dx * OUT[:, :, KP.O_G])
    return arrays


def coupled_rows(ctx, rows, slopes, ms, FN, Kc_rows=None):
    """Coupled force-controlled rows: :func:`mdrflash.kernels_pointwise.pointwise_rows`.

    ``Kc_rows`` (rows, n): per-site contact couplings (Péclet factors); default the uniform
    Winkler coupling. Returns ``(arrays, res)``: the SI site arrays and per row
    ``(z0, F, dF/dz0, Fx, E_free, θ_max, passes, status, bad, n_jumps, n_grazes)``."""
    nr, n = rows.shape
    Kc, Kf = couplings(ctx)
    if Kc_rows is None:
        Kc_rows = np.full((nr, n), Kc)
    law, cheb = _law(ctx)
    OUT = np.empty((nr, n, KP.NOUT))
    res = np.empty((nr, 11))
    KP.pointwise_rows(rows, slopes, ms, ctx.k, ctx.vbar, np.ascontiguousarray(Kc_rows), Kf,
                      ctx.power == "paper", law, cheb, np.asarray(FN, dtype=float),
                      max(ctx.rtol, START_RTOL), ctx.rtol, ctx.max_passes, OUT, res)
    return _unpack(ctx, OUT), res


def rows_at(ctx, rows, slopes, ms, z0s, Kc_rows=None, isothermal=False):
    """Rows at given indentations ``z0s`` (one per row): one pass each. ``isothermal``: the
    viscosity at η0 (φ ≡ 1), temperatures still pointwise; the pass's mechanics then equal
    the isothermal kernels' to rounding. Returns ``(arrays, res)`` as :func:`coupled_rows`."""
    nr, n = rows.shape
    Kc, Kf = couplings(ctx)
    if Kc_rows is None:
        Kc_rows = np.full((nr, n), Kc)
    law, cheb = _law(ctx, isothermal)
    OUT = np.empty((nr, n, KP.NOUT))
    res = np.empty((nr, 11))
    seg = np.empty((n, KP.NSEG))
    for r in range(nr):
        seg[:] = np.nan
        out = KP.pointwise_pass(rows[r], slopes[r], float(z0s[r]), int(ms[r]), ctx.k, ctx.vbar,
                                np.ascontiguousarray(Kc_rows[r], dtype=float), Kf,
                                ctx.power == "paper", law, cheb, seg, OUT[r], True)
        res[r] = (z0s[r],) + tuple(out[:5]) + (1,) + tuple(out[5:])
    return _unpack(ctx, OUT), res


def solve_row(ctx, z, slope, m, FN, z0_start, Kc_row):
    """One coupled row from ``z0_start`` with per-site contact couplings ``Kc_row``: the
    re-solve of a Péclet round. Returns ``(OUT (n, NOUT), res (11,))``."""
    n = z.shape[0]
    _, Kf = couplings(ctx)
    law, cheb = _law(ctx)
    OUT = np.empty((n, KP.NOUT))
    seg = np.full((n, KP.NSEG), np.nan)
    res = KP.solve_force_pointwise(z, slope, int(m), ctx.k, ctx.vbar,
                                   np.ascontiguousarray(Kc_row, dtype=float), Kf,
                                   ctx.power == "paper", law, cheb, seg, float(FN),
                                   float(z0_start), ctx.rtol, ctx.max_passes, OUT)
    return OUT, np.array(res, dtype=float)


def summary(ctx, rows, arrays, theta_max, z0, Kc_rows=None):
    """Per row ``(n_contact, contact_length [m], rms_slope, contact_slope, dT_mean [K],
    dT_flash [K], residual)`` of pointwise states (the layout of the kernels' summaries).

    ``residual``: the largest residual of the contact parts' temperature equations,
    re-evaluated here from the returned temperatures: dissipated power
    ``|θc - 1 - Kc Δ² t0 φ(θc)|``; paper power at each part's end ``s2`` (where its
    temperature is highest, ``T_contact``), ``|θ - 1 - Kc Δ (d(s2) + t0 φ(θ) Δ)|``."""
    from .pointwise_law import _phi_np
    mat = ctx.material
    T0 = mat.T0
    nr, n = rows.shape
    dz = np.roll(rows, -1, axis=1) - rows
    L = arrays["contact_measure"]
    lsum = L.sum(axis=1)
    out = np.empty((nr, 7))
    out[:, 0] = arrays["contact"].sum(axis=1)
    out[:, 1] = lsum
    out[:, 2] = np.sqrt(np.mean(dz * dz, axis=1)) / ctx.dx
    with np.errstate(invalid="ignore", divide="ignore"):
        out[:, 3] = np.where(lsum > 0, np.sqrt((L * dz * dz).sum(axis=1) / lsum) / ctx.dx,
                             np.nan)
    out[:, 4] = arrays["dT_site"].mean(axis=1)  # (not T - T0: no rounding of T0 in it)
    out[:, 5] = T0 * (np.asarray(theta_max) - 1.0)
    Kc, _ = couplings(ctx)
    Kc_rows = np.full((nr, n), Kc) if Kc_rows is None else Kc_rows
    th = arrays["T_contact"] / T0
    has = np.isfinite(th)
    thv = np.where(has, th, 1.0)
    phi = _phi_np(thv, mat.viscosity_law_tuple())
    Dl = -dz  # Δ_i = z_i - z_{i+1}
    if ctx.power == "paper":
        s2 = np.where(has, arrays["contact_part"][..., 1], 0.0) / ctx.dx
        d2 = np.roll(rows, -1, axis=1) + np.asarray(z0)[:, None] + Dl * s2
        g = thv - 1.0 - Kc_rows * Dl * (d2 + ctx.vbar * phi * Dl)
    else:
        g = thv - 1.0 - Kc_rows * Dl * Dl * ctx.vbar * phi
    out[:, 6] = np.max(np.where(has, np.abs(g), 0.0), axis=1)
    return out


def factor_heat(ctx, contact_heat, contact_measure):
    """The contact parts' heat as the Péclet factors read it: ``p_c dx/L``, the part's own
    line density ``p_c/L`` on its part (0 where a segment has none), since
    :func:`mdrflash.conduction.site_peclet_factors` spreads a site's ``p`` over ``dx``.
    ``ctx`` is anything with the spacing ``dx`` [m] (a solve's context or its result)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(contact_measure > 0, contact_heat * ctx.dx / contact_measure, 0.0)
