"""Compiled (numba) kernels of the continuum-consistent scheme (``scheme="continuum"``).

The same Kelvin chain as :mod:`mdrflash.kernels`, solved exactly *between* the sites: a
continuous Kelvin foundation (stiffness ``k' = k/dx`` per unit length) over the
piecewise-linear rigid profile through the samples (docs: model/continuum). In full contact it
is identical to the paper's scheme; in partial contact it has no force jumps, every site
equation is continuous in its temperature, and the energy balance holds exactly.

Conventions
-----------
* Segment ``i`` runs from site ``i+1`` (``σ = 0``) to site ``i`` (``σ = 1``), the way the
  material moves; ``σ = s/dx``. On it ``d(σ) = d_a + Δ σ`` with ``d_a = d_{i+1}``,
  ``Δ = d_i - d_{i+1} = z_i - z_{i+1}`` and the segment's relaxation ``t = τ_i/dt``
  (``x = 1/t = dt/τ_i``, ``E = exp(-x)``): free material relaxes as ``w = w_a exp(-x σ)``.
* Touchdown at the first zero of the convex gap ``G(σ) = w_a exp(-xσ) - d(σ)``; in contact
  ``w = d`` while the force density ``ρ(σ) = d(σ) + Δ t`` (``k'(d + ℓ D)`` in units of ``k'``)
  is ``>= 0``; separation where ``ρ = 0`` (only for ``Δ < 0``), tangentially, so no second
  touchdown on the segment.
* Per segment (stored at site ``i``), in scaled units: ``fk = f/k = ∫_contact ρ dσ``,
  ``L`` = contact measure in units of ``dx``, the contact dissipation
  ``Pd = Δ² t L`` and the free-part release ``Ef = Σ (w_a² - w_b²)/2`` (both in m², power
  ``= (k/dt) ×``): dissipated power ``P = Pd + Ef``, the paper's power ``P = Δ fk + Ef``.
* Vertex ``m`` (largest ``z``) is in contact at the end of its segment whatever comes before,
  so one pass ``m-1, m-2, ...`` (wrapping) with segment ``m`` last is the exact steady state.
* Every total derivative along ``z0`` carries ``dd/dz0 = 1`` and ``dw_a/dz0 = s_a`` (the
  upstream deflection's slope); ``_t`` suffixes are partial derivatives in ``t``.

Touchdown root (:func:`_touchdown`): the gap is convex on a segment, so Newton's method
started left of the first zero converges to it monotonically from the left, never
overshooting. Where the exponential is gently curved over the bracket (``x σ_hi <= 1``), the
iteration starts at the first root of the gap's quadratic Taylor model (which lies above the
gap, so its root is right of the gap's: the first Newton step on ``G`` lands left of the
root, then the iterates increase monotonically). Otherwise it is done on
``h(σ) = ln(w(σ)/d(σ))`` from σ = 0 — convex as well (``-ln d`` is convex for linear ``d``)
and nearly linear where the exponential dominates, so it converges in a few steps where
Newton on ``G`` itself would crawl (``G`` is steep and curved for ``x`` up to ~100, i.e.
``v̄ = 0.01``); where ``d <= 0`` at an iterate the step is taken on ``G``. Precision: ``G`` is
evaluated as ``w_a e^{-xσ} - d_a - Δσ`` with the entry values of the pass, ``h`` as the log
of a ratio near 1, and the iteration stops at a relative step of 4 ε, so the root is
exact to rounding (its conditioning is that of the gap: ill-conditioned only at tangency,
where the contact part it opens has zero length and zero force). Cost: one ``exp`` per
iteration (plus one ``log`` in the ``h`` form); measured on H = 0.7, F̄ = 5, five
realisations of n = 5000: 2.2 iterations on average at v̄ = 0.01, 2.9 at 0.1, 3.6 at 1 and
4.1 at 10 (at most 13), for 3-7 touchdowns per pass over 5000 segments — a few hundred
nanoseconds per pass. The rare segments that need it are evaluated by a called (not
inlined) function so that the hot loops of the passes stay small.

The plain-Python twin used by the tests is :mod:`mdrflash.reference_continuum`.
"""

import math

import numpy as np
from numba import njit

from .kernels import (NEWTON_TOL, ST_MAXIT, ST_NO_TEMPERATURE, ST_OK, ST_THERMAL_JUMP, TINY,
                      _dphi, _free_series, _next_z0, _phi, _root_contact, _root_free)

EPS = 2.220446049250313e-16
TOUCH_MAXIT = 100  # a safety net; 3-6 iterations are typical


@njit(cache=True, nogil=True, inline="always")
def _touchdown(wa, da, Dl, x, hi):
    """First zero ``σ1`` in ``(0, hi]`` of ``G(σ) = w_a exp(-xσ) - d_a - Δσ``.

    ``G(0) > 0`` and ``G(hi) <= 0`` (``hi = 1``, or the gap's minimum when ``G(1) > 0``).
    Returns ``(σ1, exp(-x σ1))``.
    """
    if x * hi <= 1.0 and wa > 0.0:
        # gently curved exponential: start at the first root of the quadratic model
        # (which lies above G, so its root is right of G's), then Newton on G itself: its
        # first step lands left of the root (convexity), then it increases monotonically
        g0 = wa - da
        gp0 = -x * wa - Dl
        disc = gp0 * gp0 - 2.0 * g0 * x * x * wa
        s = 2.0 * g0 / (-gp0 + math.sqrt(disc)) if disc > 0.0 and gp0 < 0.0 else hi
        if s > hi:
            s = hi
        for _ in range(8):
            ex = math.exp(-x * s)
            w = wa * ex
            g = w - da - Dl * s
            dg = -x * w - Dl
            if not dg < 0.0:
                break  # at the gap's minimum: use the iteration below
            nxt = s - g / dg
            if not (nxt > 0.0 and nxt <= hi):
                break
            if abs(nxt - s) <= 4.0 * EPS * nxt:
                return nxt, ex * (1.0 - x * (nxt - s))
            s = nxt
    s = 0.0
    for _ in range(TOUCH_MAXIT):
        ex = math.exp(-x * s)
        w = wa * ex
        d = da + Dl * s
        if d > 0.0 and w > 0.0:
            h = math.log(w / d)
            dh = -x - Dl / d
            if h <= 0.0:
                return s, ex
            step = -h / dh if dh < 0.0 else np.inf
        else:
            g = w - d
            dg = -x * w - Dl
            if g <= 0.0:
                return s, ex
            step = -g / dg if dg < 0.0 else np.inf
        nxt = s + step
        if not (nxt < hi):
            nxt = 0.5 * (s + hi)  # safeguard (not reached for a convex gap but for rounding)
        if nxt - s <= 4.0 * EPS * nxt:
            return nxt, math.exp(-x * nxt)
        s = nxt
    return s, math.exp(-x * s)


@njit(cache=True, nogil=True, inline="always")
def _segment(da, di, Dl, t, x, E, wa, sa, inc):
    """Exact state of one segment and its derivatives (see the module conventions).

    ``inc``: the material enters in contact (then ``w_a = d_a``, ``s_a = 1``); otherwise it
    enters free with deflection ``wa`` and slope ``sa = dw_a/dz0``.

    Returns ``(fk, fk_t, fk_z, Pd, Pd_t, Pd_z, Ef, Ef_t, Ef_z, wb, wb_t, wb_z, out_contact,
    L, s1, s2)``: scaled force, contact dissipation and free release with their partial
    derivatives in ``t`` and total derivatives in ``z0``; exit deflection and its
    derivatives; whether the material leaves in contact; contact measure; and the contact
    part ``[s1, s2]`` (``-1, -1`` when there is none).
    """
    x2 = x * x
    if inc:
        rb = di + Dl * t
        if rb >= 0.0:  # in contact over the whole segment (always for Δ >= 0)
            return (0.5 * (da + di) + Dl * t, Dl, 1.0, Dl * Dl * t, Dl * Dl, 0.0,
                    0.0, 0.0, 0.0, di, 0.0, 1.0, True, 1.0, 0.0, 1.0)
        ad = -Dl
        ra = da + Dl * t
        if ra <= 0.0:  # separates at the entry: free from d_a
            wb = da * E
            return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    0.5 * (da * da - wb * wb), -wb * wb * x2, da - wb * E,
                    wb, wb * x2, E, False, 0.0, -1.0, -1.0)
        # contact from the entry to the separation point σ2 where ρ = 0, then free
        s2 = ra / ad
        ws = ad * t
        r = 1.0 - s2
        er = math.exp(-x * r)
        wb = ws * er
        wb_t = wb * x2 * r
        return (0.5 * ra * ra / ad, -ra, s2, ad * t * ra, ad * (ra - ad * t), ad * t,
                0.5 * (ws * ws - wb * wb), ws * ad - wb * wb_t, -wb * er,
                wb, wb_t, er, False, s2, 0.0, s2)
    wf = wa * E
    dmax = max(da, di)
    touch = False
    hi = 1.0
    if dmax > 0.0 and dmax >= wf:
        if wf - di <= 0.0:
            touch = True
        elif Dl < 0.0 and -x * wf - Dl > 0.0 and -x * wa - Dl < 0.0:
            # the gap has its minimum inside the segment, at w(σ*) = |Δ| t. Convexity: the
            # gap lies above both end tangents, so their crossing bounds the minimum from
            # below; only where that bound is not positive is σ* computed (one log)
            g0 = wa - da
            gp0 = -x * wa - Dl
            g1 = wf - di
            gp1 = -x * wf - Dl
            sc = (g1 - gp1 - g0) / (gp0 - gp1)
            ad = -Dl
            arg = x * wa / ad
            if g0 + gp0 * sc <= 0.0 and arg > 1.0:
                ss = math.log(arg) / x
                if ad * t - (da + Dl * ss) < 0.0:
                    touch = True
                    hi = ss
    if not touch:
        wb_t = wf * x2
        wb_z = E * sa
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                0.5 * (wa * wa - wf * wf), -wf * wb_t, wa * sa - wf * wb_z,
                wf, wb_t, wb_z, False, 0.0, -1.0, -1.0)
    s1, e1 = _touchdown(wa, da, Dl, x, hi)
    w1 = da + Dl * s1
    r1 = w1 + Dl * t
    if r1 < TINY:
        r1 = TINY  # tangency at rounding level: the contact part is empty
    # σ1 moves with t and z0: r1 σ1_t = w1 σ1 x, r1 σ1_z = t (s_a e1 - 1) (implicit G = 0)
    r1s1_t = w1 * s1 * x
    r1s1_z = t * (sa * e1 - 1.0)
    s1_t = r1s1_t / r1
    s1_z = r1s1_z / r1
    w1_z = 1.0 + Dl * s1_z
    Ef = 0.5 * (wa * wa - w1 * w1)
    Ef_t = -w1 * Dl * s1_t
    Ef_z = wa * sa - w1 * w1_z
    rb = di + Dl * t
    if rb >= 0.0:  # touchdown, then in contact to the end of the segment
        L = 1.0 - s1
        return (L * 0.5 * (r1 + rb), Dl * L - r1s1_t, L - r1s1_z,
                Dl * Dl * t * L, Dl * Dl * (L - t * s1_t), -Dl * Dl * t * s1_z,
                Ef, Ef_t, Ef_z, di, 0.0, 1.0, True, L, s1, 1.0)
    # touchdown, separation at σ2 = (d_a + Δ t)/|Δ| (where d = |Δ| t), then free
    ad = -Dl
    s2 = (da + Dl * t) / ad
    if s2 < s1:
        s2 = s1
    r1_t = Dl * (s1_t + 1.0)
    r1r1_t = Dl * (r1s1_t + r1)
    r1_z = w1_z
    ws = ad * t
    r = 1.0 - s2
    er = math.exp(-x * r)
    wb = ws * er
    wb_t = wb * x2 * r
    return (0.5 * r1 * r1 / ad, r1r1_t / ad, r1 * r1_z / ad,
            ad * t * r1, ad * (r1 + t * r1_t), ad * t * r1_z,
            Ef + 0.5 * (ws * ws - wb * wb), Ef_t + ws * ad - wb * wb_t, Ef_z - wb * er,
            wb, wb_t, er, False, s2 - s1, s1, s2)


@njit(cache=True, nogil=True)
def full_contact_threshold(z, t):
    """Smallest ``z0`` with full contact at uniform ``t = τ/dt``: every segment with
    ``Δ < 0`` keeps ``ρ(1) = d_i + Δ t >= 0``, i.e. ``z0 >= max_i (t max(z_{i+1} - z_i, 0)
    - z_i)``."""
    n = z.shape[0]
    best = -np.inf
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        up = z[j] - z[i]
        v = (t * up if up > 0.0 else 0.0) - z[i]
        if v > best:
            best = v
    return best


@njit(cache=True, nogil=True)
def _segment_called(da, di, Dl, t, x, E, wa, sa, inc):
    """:func:`_segment` as a called (not inlined) function, for the rare segments with a
    touchdown or a separation: keeps the hot loops of the passes small."""
    return _segment(da, di, Dl, t, x, E, wa, sa, inc)


@njit(cache=True, nogil=True, inline="always")
def _store_free(i, w, f, c, L, P, S, wb, ef):
    """Store site ``i`` of a pass as free over its whole segment: deflection ``wb``, no
    force or contact, power ``ef`` (the scaled elastic power released)."""
    w[i] = wb
    f[i] = 0.0
    c[i] = False
    L[i] = 0.0
    P[i] = ef
    S[i, 0] = np.nan
    S[i, 1] = np.nan


@njit(cache=True, nogil=True)
def ring_pass(z, slope, z0, m, t, k, w, f, c, L, P, S, paper):
    """One exact steady pass at fixed ``z0`` and uniform ``t = τ/dt``, storing the state.

    Fills vertex deflection ``w`` [m], force ``f`` [N], vertex contact ``c``, contact
    measure ``L`` [units of dx], scaled power ``P`` of the chosen model (``paper``:
    ``Δ fk + Ef``, else ``Pd + Ef``; power [W] ``= (k/dt) P``) and the contact part
    ``S[i] = (s1, s2)`` (units of dx, NaN where none). Returns ``(F, dF/dz0,
    Fx, E_free, status)``: ``E_free`` scaled as ``P``; status 0, or ``ST_MAXIT`` if the
    last segment does not end in contact (a broken invariant). :func:`ring_sums` is the
    same pass without the arrays.
    """
    n = z.shape[0]
    dm = z[m] + z0
    if dm <= 0.0:
        for i in range(n):
            _store_free(i, w, f, c, L, P, S, 0.0, 0.0)
        return 0.0, 0.0, 0.0, 0.0, 0
    x = 1.0 / t
    E = math.exp(-x)
    F = 0.0
    dF = 0.0
    Fx = 0.0
    Etot = 0.0
    wa = dm
    sa = 1.0
    inc = True
    da = dm
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m - 1
        for i in range(i0, i1, -1):
            di = z[i] + z0
            Dl = di - da
            if inc:
                if Dl >= 0.0 or di + Dl * t >= 0.0:
                    # in contact over the whole segment
                    fk = 0.5 * (da + di) + Dl * t
                    F += fk
                    dF += 1.0
                    Fx += fk * slope[i]
                    w[i] = di
                    f[i] = k * fk
                    c[i] = True
                    L[i] = 1.0
                    P[i] = Dl * fk if paper else Dl * Dl * t
                    S[i, 0] = 0.0
                    S[i, 1] = 1.0
                    wa = di
                    da = di
                    continue
            else:
                wf = wa * E
                if (di < wf and da < wf) or (di <= 0.0 and da <= 0.0):
                    # free over the whole segment (the common case): w >= w_b > d on it;
                    # (squares of deflections below 1e-150 m would be subnormal, ~100x
                    # slower arithmetic, for a contribution below 1e-300 m²)
                    ef = 0.5 * (wa * wa - wf * wf) if wa > 1e-150 else 0.0
                    Etot += ef
                    sa = sa * E
                    if wf < TINY:
                        wf = 0.0
                        sa = 0.0
                    _store_free(i, w, f, c, L, P, S, wf, ef)
                    wa = wf
                    da = di
                    continue
            (fk, _, fk_z, Pd, _, _, ef, _, _, wb, _, wb_z, outc, Li, s1, s2) = _segment_called(
                da, di, Dl, t, x, E, wa, sa, inc)
            F += fk
            dF += fk_z
            Fx += fk * slope[i]
            Etot += ef
            if wb < TINY:
                wb = 0.0
                wb_z = 0.0
            w[i] = wb
            f[i] = k * fk
            c[i] = outc
            L[i] = Li
            P[i] = (Dl * fk if paper else Pd) + ef
            S[i, 0] = s1 if s1 >= 0.0 else np.nan
            S[i, 1] = s2 if s2 >= 0.0 else np.nan
            wa = wb
            sa = wb_z
            inc = outc
            da = di
    return k * F, k * dF, k * Fx, Etot, 0 if inc else ST_MAXIT


@njit(cache=True, nogil=True)
def _segment_sums(da, di, Dl, t, x, E, wa, sa, inc):
    """``(fk, dfk/dz0, w_b, dw_b/dz0, out_contact)`` of :func:`_segment` (called)."""
    r = _segment(da, di, Dl, t, x, E, wa, sa, inc)
    return r[0], r[2], r[9], r[11], r[12]


@njit(cache=True, nogil=True)
def ring_sums(z, slope, z0, m, t, k):
    """Totals ``(F, dF/dz0, Fx, status)`` of :func:`ring_pass`, storing nothing: the hot
    loop of force control."""
    n = z.shape[0]
    dm = z[m] + z0
    if dm <= 0.0:
        return 0.0, 0.0, 0.0, 0
    x = 1.0 / t
    E = math.exp(-x)
    F = 0.0
    dF = 0.0
    Fx = 0.0
    wa = dm
    sa = 1.0
    inc = True
    da = dm
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m - 1
        for i in range(i0, i1, -1):
            di = z[i] + z0
            if inc:
                Dl = di - da
                if Dl >= 0.0 or di + Dl * t >= 0.0:
                    fk = 0.5 * (da + di) + Dl * t
                    F += fk
                    dF += 1.0
                    Fx += fk * slope[i]
                    wa = di
                    da = di
                    continue
            else:
                wf = wa * E
                if (di < wf and da < wf) or (di <= 0.0 and da <= 0.0):
                    sa = sa * E
                    if wf < TINY:
                        wf = 0.0
                        sa = 0.0
                    wa = wf
                    da = di
                    continue
            fk, fk_z, wb, wb_z, outc = _segment_sums(da, di, di - da, t, x, E, wa, sa, inc)
            F += fk
            dF += fk_z
            Fx += fk * slope[i]
            if wb < TINY:
                wb = 0.0
                wb_z = 0.0
            wa = wb
            sa = wb_z
            inc = outc
            da = di
    return k * F, k * dF, k * Fx, 0 if inc else ST_MAXIT


@njit(cache=True, nogil=True, inline="always")
def _next_z0_power(z0, F, dF, FN, zc, lo, Flo, hi, Fhi, step2):
    """Next indentation of the force search: the root of the local power law
    ``F (z - zc)^p/(z0 - zc)^p`` through the current point with its slope
    (``p = dF (z0 - zc)/F``, ``zc = -max z`` where contact begins), kept while it stays inside
    the bracket and halves the step of two iterations before; otherwise
    :func:`mdrflash.kernels._next_z0` (Newton or bisection). The model matches value and
    slope, so it converges like Newton near the root, and it is exact for a power law, which
    Σf(z0) resembles from the first touch on (a tip: p ≈ 2) — where plain Newton started
    above the root only shortens the distance by a factor (1 - 1/p) per pass."""
    if F > 0.0 and dF > 0.0 and z0 > zc:
        p = dF * (z0 - zc) / F
        if p > 0.5:
            cand = zc + (z0 - zc) * (FN / F) ** (1.0 / p)
            if cand > lo and cand < hi and abs(cand - z0) <= 0.5 * step2:
                return cand
    return _next_z0(z0, F, dF, FN, lo, Flo, hi, Fhi, step2)


@njit(cache=True, nogil=True)
def solve_force(z, slope, m, t, k, FN, rtol, maxit):
    """Force control at uniform ``t``: find ``z0`` with ``Σ f = FN``.

    ``Σ f(z0)`` is continuous and non-decreasing (strictly increasing once anything
    touches), piecewise smooth. Bracket: no contact (``z0 = -max z``) and the full-contact
    threshold, at and beyond which ``Σ f = k n (z0 + mean z)`` exactly (so a target above it
    is solved in closed form). Inside, from the threshold, the local power-law step of
    :func:`_next_z0_power` (Newton-like with the exact slope, safeguarded by the bracket).
    Returns ``(z0, F, Fx, passes, status)``.
    """
    n = z.shape[0]
    lo = -z[m]
    Flo = 0.0
    hi = full_contact_threshold(z, t)
    zbar = np.mean(z)
    tol = rtol * FN
    Fhi = k * n * (hi + zbar)
    passes = 0
    if Fhi <= FN:
        z0 = max(hi, FN / (k * n) - zbar)
        F, dF, Fx, st = ring_sums(z, slope, z0, m, t, k)
        passes += 1
        if abs(F - FN) <= tol:
            return z0, F, Fx, passes, st
        while F < FN and passes < maxit:
            lo = z0
            Flo = F
            z0 = z0 + 2.0 * (z0 + z[m]) + 1e-300
            F, dF, Fx, st = ring_sums(z, slope, z0, m, t, k)
            passes += 1
        hi = z0
        Fhi = F
    zc = lo
    z0 = hi
    F = Fhi
    dF = k * n  # the slope in full contact
    step1 = np.inf
    step2 = np.inf
    while passes < maxit:
        znew = _next_z0_power(z0, F, dF, FN, zc, lo, Flo, hi, Fhi, step2)
        step2 = step1
        step1 = abs(znew - z0)
        z0 = znew
        F, dF, Fx, st = ring_sums(z, slope, z0, m, t, k)
        passes += 1
        if st != 0:
            return z0, F, Fx, passes, st
        if abs(F - FN) <= tol:
            return z0, F, Fx, passes, ST_OK
        if F < FN:
            lo = z0
            Flo = F
        else:
            hi = z0
            Fhi = F
        if hi - lo <= 4.0 * EPS * max(abs(lo), abs(hi)):
            # Σ f is continuous: the bracket closed at rounding level; the nearer end is the
            # root to the precision of z0 (reported with its residual)
            z0 = lo if FN - Flo < Fhi - FN else hi
            F, dF, Fx, st = ring_sums(z, slope, z0, m, t, k)
            passes += 1
            return z0, F, Fx, passes, ST_OK if abs(F - FN) <= tol else ST_MAXIT
    return z0, F, Fx, passes, ST_MAXIT


# --------------------------------------------------------------------------------------
# thermal coupling
# --------------------------------------------------------------------------------------
# Dimensionless temperature θ = T/T0, viscosity factor φ(θ) (the law ``vl`` of
# :data:`mdrflash.kernels.VL_FIELDS`), t = t0 φ with t0 = τ0/dt = v̄. Site i's equation is
# g(θ) = θ - 1 - K_i P_i(θ) = 0, K_i = k/(dt C_i T0) (C_i = 2 λ* dx, the site's conductance
# [W/K]), P_i the segment's scaled power at t = t0 φ(θ) given the (already solved) upstream
# state. P_i is continuous in θ (touchdown and separation points move continuously), so g
# has a root wherever a positive temperature exists. Two cases carry almost every segment and
# are the paper scheme's site equations: free throughout (g = θ - 1 - c (1 - exp(-2 x0/φ)),
# c = K w_a²/2) and in contact throughout (g = θ - a - b φ, a = 1 + K Δ(d_a + d_i)/2 for the
# paper power, else 1; b = K Δ² t0). Their roots are taken when the segment keeps that
# state at the root (no touchdown / no separation at the root's t); otherwise the segment
# is mixed and g is solved by a bracketed Newton iteration with dg/dθ from the segment's
# exact partial derivatives.

MIXED_MAXIT = 200
# root choice per site of a pass (:func:`thermal_pass_pinned`): the pass's rule, the root
# reached from the warm start, or a prescribed temperature (the fold search of
# :func:`solve_force_thermal`, docs: model/continuum, "Folds")
PIN_NONE = 0
PIN_NEAREST = 1
PIN_THETA = 2


@njit(cache=True, nogil=True, inline="always")
def _power(paper, Dl, fk, fk_t, fk_z, Pd, Pd_t, Pd_z, Ef, Ef_t, Ef_z):
    """Scaled power of the chosen model and its partials: paper ``Δ fk + Ef``, dissipated
    ``Pd + Ef``."""
    if paper:
        return Dl * fk + Ef, Dl * fk_t + Ef_t, Dl * fk_z + Ef_z
    return Pd + Ef, Pd_t + Ef_t, Pd_z + Ef_z


@njit(cache=True, nogil=True, inline="always")
def _site_g(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th):
    """A segment's site residual ``g(θ) = θ - 1 - K P(θ)``, its exact ``dg/dθ = 1 - K
    (∂P/∂t) t0 φ'(θ)`` and ``φ(θ)``."""
    ph = _phi(th, vl)
    t = t0 * ph
    x = 1.0 / t
    (fk, fk_t, fk_z, Pd, Pd_t, Pd_z, Ef, Ef_t, Ef_z, _, _, _, _, _, _, _) = _segment(
        da, di, Dl, t, x, math.exp(-x), wa, sa, inc)
    P, P_t, _ = _power(paper, Dl, fk, fk_t, fk_z, Pd, Pd_t, Pd_z, Ef, Ef_t, Ef_z)
    return th - 1.0 - K * P, 1.0 - K * P_t * t0 * _dphi(th, ph, vl), ph


@njit(cache=True, nogil=True)
def _mixed_root(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th0):
    """Root of ``g(θ) = θ - 1 - K P(θ)`` for a segment whose state changes with θ.

    Bracketed Newton from ``th0`` on the admissible range ``(θ_lo, θ_hi)`` of the law, with
    ``dg/dθ = 1 - K (∂P/∂t) t0 φ'(θ)`` (exact); bisection where Newton leaves the bracket,
    outward steps while one end is not yet bracketed. Converged when ``|g| <= 4 ε θ`` at an
    evaluated point, or after a Newton step below ``NEWTON_TOL θ`` (then evaluated once
    more). Returns ``(θ, φ, ok)``.
    """
    lo = vl[3]
    hi = vl[4]
    lo_ok = False  # g(lo) < 0 verified
    hi_ok = False  # g(hi) > 0 verified
    th = min(max(th0, lo + 1e-3 * (1.0 - lo)), 0.5 * (1.0 + hi))
    last = False
    for _ in range(MIXED_MAXIT):
        g, dg, ph = _site_g(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th)
        if last or abs(g) <= 4.0 * EPS * th:
            return th, ph, True
        if g < 0.0:
            lo = th
            lo_ok = True
        else:
            hi = th
            hi_ok = True
        nxt = th - g / dg if dg > 0.0 else np.nan
        if not (nxt > lo and nxt < hi):
            if g < 0.0 and not hi_ok:
                nxt = min(2.0 * th, 0.5 * (th + hi)) if th < hi else np.nan
            elif g > 0.0 and not lo_ok:
                nxt = max(0.5 * th, 0.5 * (th + lo)) if th > lo else np.nan
            else:
                nxt = 0.5 * (lo + hi)
            if not (nxt == nxt) or (hi - lo) <= 4.0 * EPS * hi:
                # an end of the admissible range reached without a sign change
                return th, ph, lo_ok and hi_ok
        elif abs(nxt - th) <= NEWTON_TOL * th:
            last = True
        th = nxt
    return th, _phi(th, vl), False


@njit(cache=True, nogil=True)
def _nearest_root(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th0):
    """The root of ``g(θ) = θ - 1 - K P(θ)`` that Newton's method reaches from ``th0``,
    whatever the sign of ``dg/dθ`` there (so also a middle root of a folded equation,
    which :func:`_mixed_root` does not take): Newton steps until one changes the sign of
    ``g``, then bisection-safeguarded Newton inside that bracket. Converged as
    :func:`_mixed_root`. Returns ``(θ, φ, ok)``; not ok where an iterate leaves the
    admissible range or the iteration does not converge."""
    th = th0
    a = np.nan  # the bracket [a, b] once g changed sign, g(a) < 0 < g(b)
    b = np.nan
    prev = np.nan
    gprev = 0.0
    last = False
    for _ in range(MIXED_MAXIT):
        g, dg, ph = _site_g(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th)
        if last or abs(g) <= 4.0 * EPS * th:
            return th, ph, True
        if a == a:
            if g < 0.0:
                a = th
            else:
                b = th
        elif prev == prev and (g < 0.0) != (gprev < 0.0):
            a, b = (th, prev) if g < 0.0 else (prev, th)
        nxt = th - g / dg if dg != 0.0 else np.nan
        if a == a and not (nxt > min(a, b) and nxt < max(a, b)):
            nxt = 0.5 * (a + b)
        if not (nxt > vl[3] and nxt < vl[4]):
            break
        last = abs(nxt - th) <= NEWTON_TOL * th
        prev = th
        gprev = g
        th = nxt
    return th, _phi(th, vl), False


@njit(cache=True, nogil=True)
def _thermal_segment(da, di, Dl, wa, sa, inc, t0, x0, vl, K, paper, th0):
    """Self-consistent state of one segment given its upstream state (called, not inlined:
    the general path of :func:`thermal_pass`).

    Tries the closed-form branch of the entering state (contact throughout, or free
    throughout), keeps it when the segment keeps that state at the root (then its outputs
    are the branch's closed forms, with the relaxation factor of the root), and otherwise
    solves the mixed segment (:func:`_mixed_root`). Returns ``(θ, ok, fk, dfk/dz0, w_b,
    dw_b/dz0, out_contact, L, P, Ef, s1, s2)`` with total derivatives along ``z0``
    (``dθ/dz0 = K P_z/(1 - K P_t t_θ)``, ``t_θ = t0 φ'(θ)``).
    """
    dmax = max(da, di)
    done = False
    if inc:
        a = 1.0 + (K * Dl * 0.5 * (da + di) if paper else 0.0)
        b = K * Dl * Dl * t0
        th, ph, ok = _root_contact(a, b, vl, th0)
        t = t0 * ph
        if ok and (Dl >= 0.0 or di + Dl * t >= 0.0):
            # in contact throughout (the paper scheme's contact site)
            fk = 0.5 * (da + di) + Dl * t
            fk_t, fk_z = Dl, 1.0
            Pd, Pd_t, Pd_z = Dl * Dl * t, Dl * Dl, 0.0
            ef, Ef_t, Ef_z = 0.0, 0.0, 0.0
            wb, wb_t, wb_z, outc, Li, s1, s2 = di, 0.0, 1.0, True, 1.0, 0.0, 1.0
            done = True
    else:
        th, ph, e, ok = _root_free(K * wa * wa * 0.5, x0, vl, th0)
        if ok:
            t = t0 * ph
            x = 1.0 / t
            if dmax < e * wa or dmax <= 0.0:
                # free throughout (the paper scheme's free site)
                wb = e * wa
                wb_t = wb * x * x
                wb_z = e * sa
                fk, fk_t, fk_z, Pd, Pd_t, Pd_z = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                ef = 0.5 * (wa * wa - wb * wb)
                Ef_t = -wb * wb_t
                Ef_z = wa * sa - wb * wb_z
                outc, Li, s1, s2 = False, 0.0, -1.0, -1.0
                done = True
            else:
                (fk, fk_t, fk_z, Pd, Pd_t, Pd_z, ef, Ef_t, Ef_z, wb, wb_t, wb_z, outc, Li, s1,
                 s2) = _segment(da, di, Dl, t, x, e, wa, sa, inc)
                done = s1 < 0.0  # no touchdown at this temperature
    if not done:
        th, ph, ok = _mixed_root(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th0 if ok else 1.0)
        t = t0 * ph
        x = 1.0 / t
        (fk, fk_t, fk_z, Pd, Pd_t, Pd_z, ef, Ef_t, Ef_z, wb, wb_t, wb_z, outc, Li, s1,
         s2) = _segment(da, di, Dl, t, x, math.exp(-x), wa, sa, inc)
    Pi, P_t, P_z = _power(paper, Dl, fk, fk_t, fk_z, Pd, Pd_t, Pd_z, ef, Ef_t, Ef_z)
    t_th = t0 * _dphi(th, ph, vl)
    den = 1.0 - K * P_t * t_th
    dth = K * P_z / den if den > 1e-12 else 0.0
    return (th, ok, fk, fk_z + fk_t * t_th * dth, wb, wb_z + wb_t * t_th * dth, outc, Li, Pi,
            ef, s1, s2)


@njit(cache=True, nogil=True)
def _pinned_segment(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th0, mode):
    """:func:`_thermal_segment` with another root choice (:func:`thermal_pass_pinned`):
    ``mode`` :data:`PIN_NEAREST`, the root :func:`_nearest_root` reaches from ``th0`` (at a
    folded equation the one the warm start is on, the middle one too); :data:`PIN_THETA`,
    no root: ``θ = th0`` is prescribed and does not move with ``z0``. Returns the outputs of
    :func:`_thermal_segment` and the site's residual ``g = θ - 1 - K P`` with ``dg/dz0`` at
    fixed ``θ``; ``dθ/dz0 = K P_z/(1 - K P_t t_θ)`` for :data:`PIN_NEAREST` wherever the
    denominator is not ~0 (negative on a middle root), 0 for :data:`PIN_THETA`."""
    if mode == PIN_THETA:
        th = th0
        ok = th > vl[3] and th < vl[4]
        ph = _phi(th, vl) if ok else 1.0
    else:
        th, ph, ok = _nearest_root(da, di, Dl, wa, sa, inc, t0, vl, K, paper, th0)
    t = t0 * ph
    x = 1.0 / t
    (fk, fk_t, fk_z, Pd, Pd_t, Pd_z, ef, Ef_t, Ef_z, wb, wb_t, wb_z, outc, Li, s1,
     s2) = _segment(da, di, Dl, t, x, math.exp(-x), wa, sa, inc)
    Pi, P_t, P_z = _power(paper, Dl, fk, fk_t, fk_z, Pd, Pd_t, Pd_z, ef, Ef_t, Ef_z)
    t_th = t0 * _dphi(th, ph, vl)
    den = 1.0 - K * P_t * t_th
    dth = K * P_z / den if abs(den) > 1e-12 and mode == PIN_NEAREST else 0.0
    return (th, ok, fk, fk_z + fk_t * t_th * dth, wb, wb_z + wb_t * t_th * dth, outc, Li, Pi,
            ef, s1, s2, th - 1.0 - K * Pi, -K * P_z)


@njit(cache=True, nogil=True)
def thermal_pass(z, slope, z0, m, k, t0, vl, K0, Kc, paper, theta, w, s, f, c, L, P, S):
    """One exact steady pass at fixed ``z0`` with every segment at its own temperature.

    ``K0 = k/(dt C T0)`` (uniform conductance) or, if ``Kc`` is not empty, ``K_i = Kc[i]``.
    ``theta`` holds the warm start on entry and the self-consistent θ on exit; ``s`` gets
    the total derivative ``dw/dz0`` (thermal feedback included); the other arrays as in
    :func:`ring_pass` (always stored). Returns ``(F, dF/dz0, Fx, E_free, status,
    bad_site)``; status ``ST_NO_TEMPERATURE`` where a site has no admissible root.

    Weakly heated free segments (most of them) take the paper kernel's series for the free
    root (:func:`mdrflash.kernels._free_series`) when the whole segment stays free at it;
    every other segment goes through :func:`_thermal_segment`. Every site takes the root of
    the pass's rule (docs: model/continuum, "Thermal states"); :func:`thermal_pass_pinned`
    chooses others at some sites.
    """
    F, dF, Fx, Et, st, bad, _, _ = thermal_pass_pinned(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                       paper, theta, w, s, f, c, L, P, S, None)
    return F, dF, Fx, Et, st, bad


@njit(cache=True, nogil=True)
def thermal_sums(z, slope, z0, m, k, t0, vl, K0, Kc, paper, theta, w, s, f, c, L, P, S):
    """:func:`thermal_pass` writing only ``theta`` (the other arrays are left as they
    were): the trial passes of the force search, whose states are not kept. Same arithmetic
    as :func:`thermal_pass`, so the same ``(F, dF/dz0, Fx, E_free, status, bad_site)`` and
    ``theta`` bit for bit."""
    F, dF, Fx, Et, st, bad, _, _ = thermal_pass_pinned(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                       paper, theta, w, s, f, c, L, P, S, None,
                                                       False)
    return F, dF, Fx, Et, st, bad


@njit(cache=True, nogil=True)
def thermal_pass_pinned(z, slope, z0, m, k, t0, vl, K0, Kc, paper, theta, w, s, f, c, L, P, S,
                        modes, store=True):
    """:func:`thermal_pass` with other root choices at some sites.

    ``modes``: None (every site on the pass's rule; the compiled pass is then
    :func:`thermal_pass`'s, numba prunes the branches on ``modes is None``), or one code per
    site: :data:`PIN_NONE` the pass's rule; :data:`PIN_NEAREST` the root of the site's
    equation that Newton's method reaches from its warm start ``theta[i]``
    (:func:`_nearest_root`: where the equation has several roots, the one the warm start is
    on, the middle one too; docs: model/continuum, "Folds"); :data:`PIN_THETA` (one site at
    most) ``θ_i = theta[i]`` is prescribed, and the site's equation holds only up to the
    returned residual. Returns
    ``(F, dF/dz0, Fx, E_free, status, bad_site, g, dg/dz0)``: the totals as
    :func:`thermal_pass` (``dF/dz0`` at fixed prescribed ``θ``) and the residual
    ``g = θ - 1 - K P`` of the :data:`PIN_THETA` site with its total derivative along
    ``z0`` at fixed ``θ`` (``θ - 1`` and 0 where nothing touches; 0, 0 without one).
    With ``store`` False only ``theta`` is written (:func:`thermal_sums`): the same
    arithmetic, so the same totals and temperatures bit for bit.
    """
    n = z.shape[0]
    per_site = Kc.shape[0] == n
    g_pin = 0.0
    dg_pin = 0.0
    dm = z[m] + z0
    if dm <= 0.0:
        for i in range(n):
            if store:
                _store_free(i, w, f, c, L, P, S, 0.0, 0.0)
                s[i] = 0.0
            if modes is None:
                theta[i] = 1.0
            elif modes[i] == PIN_THETA:
                g_pin = theta[i] - 1.0  # p = 0: the prescribed θ stays
            else:
                theta[i] = 1.0
        return 0.0, 0.0, 0.0, 0.0, 0, -1, g_pin, 0.0
    x0 = 1.0 / t0
    e0 = math.exp(-x0)
    c_fast, a1, a2, a3, b1, b2 = _free_series(x0, vl)
    kc = 0.5 * K0  # c = kc u²: the series in powers of u² (uniform conductance)
    u2_fast = c_fast / kc if kc > 0.0 else np.inf
    ba1 = a1 * kc
    ba2 = a2 * kc * kc
    ba3 = a3 * kc * kc * kc
    be1 = e0 * b1 * kc
    be2 = e0 * b2 * kc * kc
    if kc > 0.0:
        u2_cold = min(u2_fast, 1e-17 * e0 / (abs(be1) + u2_fast * abs(be2) + 1e-300))
    else:
        u2_cold = np.inf
    F = 0.0
    dF = 0.0
    Fx = 0.0
    Etot = 0.0
    status = 0
    bad = -1
    wa = dm
    sa = 1.0
    inc = True
    da = dm
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m - 1
        for i in range(i0, i1, -1):
            di = z[i] + z0
            Ki = Kc[i] if per_site else K0
            if modes is None:
                mode = PIN_NONE
            else:
                mode = modes[i]
            if not inc and Ki == K0 and mode == PIN_NONE:
                u2 = wa * wa
                if u2 < 1e-290:
                    u2 = 0.0  # below 1e-145 m: keep u² out of subnormal (slow) arithmetic
                done = False
                if u2 <= u2_cold and di <= 0.0 and da <= 0.0:
                    # heating changes e by less than 1e-17: e = e0 to rounding
                    wb = e0 * wa
                    sb = sa * (e0 + 2.0 * u2 * be1)
                    th = 1.0 + u2 * (ba1 + u2 * ba2)
                    done = True
                elif u2 <= u2_fast:
                    e = e0 + u2 * (be1 + u2 * be2)
                    wb = e * wa
                    if (di < wb and da < wb) or (di <= 0.0 and da <= 0.0):
                        sb = sa * (e + 2.0 * u2 * (be1 + 2.0 * u2 * be2))
                        th = 1.0 + u2 * (ba1 + u2 * (ba2 + u2 * ba3))
                        done = True
                if done:
                    ef = 0.5 * (u2 - wb * wb) if u2 > 0.0 else 0.0
                    if wb < TINY:
                        wb = 0.0
                        sb = 0.0
                    if store:
                        _store_free(i, w, f, c, L, P, S, wb, ef)
                        s[i] = sb
                    theta[i] = th
                    Etot += ef
                    wa = wb
                    sa = sb
                    da = di
                    continue
            if mode == PIN_NONE:
                (th, ok, fk, dfk, wb, sb, outc, Li, Pi, ef, s1, s2) = _thermal_segment(
                    da, di, di - da, wa, sa, inc, t0, x0, vl, Ki, paper, theta[i])
            else:
                (th, ok, fk, dfk, wb, sb, outc, Li, Pi, ef, s1, s2, gi, dgi) = _pinned_segment(
                    da, di, di - da, wa, sa, inc, t0, vl, Ki, paper, theta[i], mode)
                if mode == PIN_THETA:
                    g_pin = gi
                    dg_pin = dgi
            if not ok and status == 0:
                status = ST_NO_TEMPERATURE
                bad = i
            if wb < TINY:
                wb = 0.0
                sb = 0.0
            F += fk
            dF += dfk
            Fx += fk * slope[i]
            Etot += ef
            if store:
                w[i] = wb
                s[i] = sb
                f[i] = k * fk
                c[i] = outc
                L[i] = Li
                P[i] = Pi
                S[i, 0] = s1 if s1 >= 0.0 else np.nan
                S[i, 1] = s2 if s2 >= 0.0 else np.nan
            theta[i] = th
            wa = wb
            sa = sb
            inc = outc
            da = di
    if not inc and status == 0:
        status = ST_MAXIT  # the vertex of largest d must be in contact: broken invariant
        bad = m
    return k * F, k * dF, k * Fx, Etot, status, bad, g_pin, dg_pin


@njit(cache=True, nogil=True)
def _fold_site(m, lo_theta, hi_theta):
    """The site where a thermal force jump happens: the first one in pass order (``m-1``,
    ``m-2``, ... wrapping) whose θ differs between the two sides of the jump by more than
    1e-3 of the largest difference (the sites before it differ at rounding level, those
    after it only through it). -1 where the two sides have the same temperatures."""
    n = lo_theta.shape[0]
    big = 0.0
    for i in range(n):
        big = max(big, abs(lo_theta[i] - hi_theta[i]))
    if not big > 0.0:
        return -1
    for j in range(1, n + 1):
        i = (m - j) % n
        if abs(lo_theta[i] - hi_theta[i]) > 1e-3 * big:
            return i
    return -1


@njit(cache=True, nogil=True)
def _pinned_indentation(z, slope, m, k, t0, vl, K0, Kc, paper, modes, site, th, z0, zl, zh,
                        maxit, theta, w, s, f, c, L, P, S):
    """The indentation at which site ``site`` (``modes[site] = PIN_THETA``), at the
    prescribed temperature ``th``, meets its own equation, the other sites on their
    ``modes`` (:func:`thermal_pass_pinned`): a bracketed Newton iteration on the site's
    residual ``g(z0)`` (exact slope at fixed θ) from ``z0``, inside ``(zl, zh)`` where
    ``g(zl) > 0 > g(zh)`` (bisection where Newton leaves it). Converged when
    ``|g| <= 4 ε θ`` or the Newton step is below the rounding of ``z0``; the arrays then hold
    that state. Returns ``(z0, F, Fx, E_free, passes, ok)``; not ok where a pass fails or the
    iteration does not converge within ``maxit`` passes."""
    passes = 0
    while passes < maxit:
        theta[site] = th
        F, _, Fx, Et, st, _, g, dg = thermal_pass_pinned(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                         paper, theta, w, s, f, c, L, P, S,
                                                         modes)
        passes += 1
        if st != 0:
            break
        if abs(g) <= 4.0 * EPS * th:
            return z0, F, Fx, Et, passes, True
        if g > 0.0:
            zl = z0
        else:
            zh = z0
        nxt = z0 - g / dg if dg < 0.0 else np.nan
        if abs(nxt - z0) <= 4.0 * EPS * abs(z0):
            return z0, F, Fx, Et, passes, True
        if not (nxt > zl and nxt < zh):
            nxt = 0.5 * (zl + zh)
            if nxt <= zl or nxt >= zh:
                break  # the bracket closed without a root
        z0 = nxt
    return z0, 0.0, 0.0, 0.0, passes, False


#: the fold search (:func:`_fold_search`): folds in a row that it follows; a bracket on a
#: site's θ narrower than FOLD_CLOSE (relative) across which ``Σ f`` still differs by more
#: than FOLD_GAP ``F_N`` holds a jump (a continuous ``Σ f`` would differ by ~1e-8 ``F_N``)
FOLD_STAGES = 6
#: before the force search has an upper bound, a step may at most multiply the contact depth
#: ``z0 + max z`` by this (docs: model/continuum, "Force control of thermal states"): the
#: first thermal pass, on the isothermal state's indentation, can carry far less force than
#: the target (strong softening) with a slope from one or two contacts, and the unbounded
#: step then went to full contact, a pass 50-100x dearer than one near the root
DEPTH_GROWTH = 2.0
#: the force search's trial passes store only θ (:func:`thermal_sums`); the pass after one
#: within this relative force residual of the target stores the whole state (it usually
#: ends the search: Newton's next residual is ~ its square)
STORE_NEAR = 3e-5
FOLD_CLOSE = 1e-9
FOLD_GAP = 1e-5


@njit(cache=True, nogil=True)
def _fold_search(z, slope, m, k, t0, vl, K0, Kc, paper, FN, tol, lo, Flo, lo_theta, hi, Fhi,
                 hi_theta, maxit, theta, w, s, f, c, L, P, S):
    """Force control across folds of site equations (docs: model/continuum, "Folds").

    ``[lo, hi]`` is closed to rounding on a jump of ``Σ f(z0)`` (``Flo < FN < Fhi``, the
    temperatures of the two passes in ``lo_theta``, ``hi_theta``), made at one site ``j``
    (:func:`_fold_site`) whose followed root ends there. The self-consistent states near the
    fold form one continuous curve (the cold branch, the middle root, the hot branch)
    parametrised by ``θ_j``: for each ``θ_j`` between its values on the two sides, the
    indentation where site ``j``'s equation holds is :func:`_pinned_indentation` (the other
    sites on the pass's rule). ``Σ f`` is continuous along it, ``< FN`` at one end and
    ``> FN`` at the other, so an Illinois (modified regula falsi) iteration on ``θ_j`` meets
    ``FN``; the other sites start from the upper side's temperatures. Where ``Σ f`` jumps
    along that curve too (another site folds as ``θ_j`` moves: the bracket on ``θ_j``
    closes to rounding), site ``j`` keeps the root it is on (:data:`PIN_NEAREST`) and the
    search goes on the same way along the temperature of the site that jumps (which may be
    one followed before), up to :data:`FOLD_STAGES` stages of ``maxit`` passes at most.
    Returns ``(found, z0, F, Fx, E_free, passes, site)`` (``site`` the first folding site);
    when found the arrays hold that state, every site equation holds (the prescribed site's
    to ``4 ε θ`` or the rounding of ``z0``) and ``|F - FN| <= tol``. Not found where the
    temperatures of the two sides are equal, where the folding site's θ is not above 1 on
    both sides (the bracket of :func:`_pinned_indentation` assumes heating), where a pass
    fails or a budget ends, and where a jump along the curve is not another site's (the
    indentation itself jumps).
    """
    n = z.shape[0]
    modes = np.zeros(n, dtype=np.int64)  # PIN_NONE everywhere
    ta_all = lo_theta.copy()  # θ of the states at the two ends of the current bracket
    tb_all = hi_theta.copy()
    ra = Flo - FN  # the force residuals at the two ends
    rb = Fhi - FN
    za = lo
    zb = hi
    zfloor = -z[m]  # nothing touches: g = θ_j - 1 > 0
    zceil = hi + (z[m] - np.min(z))
    passes = 0
    first = -1
    prev = -1
    for _ in range(FOLD_STAGES):
        j = _fold_site(m, ta_all, tb_all)
        if first < 0:
            first = j
        if j < 0 or j == prev:
            break
        ta = ta_all[j]
        tb = tb_all[j]
        if not (ta > 1.0 and tb > 1.0):
            break
        if prev >= 0:
            modes[prev] = PIN_NEAREST  # the site of the stage before keeps its root
        modes[j] = PIN_THETA
        prev = j
        theta[:] = tb_all
        fa = ra  # the Illinois iteration's (modified) end values
        fb = rb
        side = 0
        same = 0  # steps in a row that moved the same end
        budget = passes + maxit
        while passes < budget:
            th = (ta * fb - tb * fa) / (fb - fa)
            if same >= 3 or not (th > min(ta, tb) and th < max(ta, tb)):
                th = 0.5 * (ta + tb)  # bisection where regula falsi stalls (a jump inside)
            near_a = abs(th - ta) < abs(th - tb)
            theta[:] = ta_all if near_a else tb_all
            z0, F, Fx, Et, used, ok = _pinned_indentation(
                z, slope, m, k, t0, vl, K0, Kc, paper, modes, j, th, za if near_a else zb,
                zfloor, zceil, budget - passes, theta, w, s, f, c, L, P, S)
            passes += used
            if not ok:
                return False, z0, F, Fx, Et, passes, first
            fc = F - FN
            if abs(fc) <= tol:
                return True, z0, F, Fx, Et, passes, first
            if fc < 0.0:
                ta, fa, ra, za = th, fc, fc, z0
                ta_all[:] = theta
                if side == -1:
                    fb *= 0.5
                same = same + 1 if side == -1 else 0
                side = -1
            else:
                tb, fb, rb, zb = th, fc, fc, z0
                tb_all[:] = theta
                if side == 1:
                    fa *= 0.5
                same = same + 1 if side == 1 else 0
                side = 1
            width = abs(tb - ta) / max(ta, tb)
            if width <= 4.0 * EPS or (width <= FOLD_CLOSE and rb - ra > FOLD_GAP * FN):
                break  # Σf jumps along the curve as well: the next stage
        if passes >= budget:
            break
    return False, lo, Flo, 0.0, 0.0, passes, first


@njit(cache=True, nogil=True, inline="always")
def _trial_stored(z, slope, z0, m, k, t0, vl, K0, Kc, paper, warm, theta, w, s, f, c, L, P, S):
    """The state of a trial pass (:func:`thermal_sums` from the warm start ``warm``) stored:
    the pass repeated from that warm start by :func:`thermal_pass`, bit for bit the same."""
    theta[:] = warm
    return thermal_pass(z, slope, z0, m, k, t0, vl, K0, Kc, paper, theta, w, s, f, c, L, P, S)


@njit(cache=True, nogil=True)
def solve_force_thermal(z, slope, m, k, t0, vl, K0, Kc, paper, FN, z0_start, rtol, maxit,
                        theta, w, s, f, c, L, P, S):
    """Force control of the self-consistent thermal state (continuum scheme).

    ``Σ f(z0)`` is continuous (every segment's state is), so a safeguarded Newton iteration
    with the exact total slope of :func:`thermal_pass`, bracketed, reaches every target.
    Starts at ``z0_start`` (the isothermal solution) with ``theta`` as the warm start. Where
    thermal softening makes ``Σ f`` fall with ``z0`` and Newton's step vanishes before an
    upper bracket exists, the search expands upwards by growing steps. A trial indentation
    at which some site has no admissible temperature (strong heating, e.g. after a long
    Newton step) bounds the search from above, and the warm start is restored from the last
    complete pass; only when the bracket closes on such a point is the solve a failure
    (status ``ST_NO_TEMPERATURE``, the arrays then hold the failed pass). Where the bracket
    closes on a jump of ``Σ f`` (a site's equation folds at strong heating and the root the
    search follows ends), :func:`_fold_search` follows the states through the fold to the
    target (``FOLD_STAGES × maxit`` more passes at most); only if it fails is the state next
    to the jump returned, with status ``ST_THERMAL_JUMP`` and the folding site. A closed
    bracket whose upper end is a pass without an admissible temperature is first retried
    once from the state at ``lo`` (that pass may have failed only from another state's
    warm start). Returns ``(z0, F, Fx, E_free, passes, status, bad_site)``; the arrays hold
    the returned state.
    """
    n = z.shape[0]
    lo = -z[m]
    zc = lo
    Flo = 0.0
    z0 = z0_start
    lo_theta = np.empty(n)  # θ of the passes at lo and hi (the initial warm start until then)
    hi_theta = np.empty(n)
    for i in range(n):
        lo_theta[i] = theta[i]
    last_lo = True  # which of the two holds the last complete pass
    retried = np.nan  # the failed upper bound retried from the state at lo
    # trial passes write only θ (thermal_sums); the warm start of the last one is kept, and
    # where its state is returned the pass is repeated, storing, from that warm start (the
    # same state bit for bit); a pass expected to end the search is a storing one
    warm = theta.copy()
    F, dF, Fx, Et, st, bad = thermal_sums(z, slope, z0, m, k, t0, vl, K0, Kc, paper, theta,
                                          w, s, f, c, L, P, S)
    stored = False
    passes = 1
    tol = rtol * FN
    hi = np.inf
    Fhi = np.inf
    span = z[m] - np.min(z)
    grow = 1e-6 * span
    step1 = np.inf
    step2 = np.inf
    while passes < maxit:
        if st == 0:
            if abs(F - FN) <= tol:
                if not stored:
                    F, dF, Fx, Et, st, bad = _trial_stored(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                           paper, warm, theta, w, s, f, c, L,
                                                           P, S)
                    passes += 1
                return z0, F, Fx, Et, passes, ST_OK, bad
            if F < FN:
                lo = z0
                Flo = F
                lo_theta[:] = theta
                last_lo = True
            else:
                hi = z0
                Fhi = F
                hi_theta[:] = theta
                last_lo = False
        else:
            # no admissible temperature at this indentation: an upper bound of the search
            if z0 <= lo:
                if not stored:
                    F, dF, Fx, Et, st, bad = _trial_stored(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                           paper, warm, theta, w, s, f, c, L,
                                                           P, S)
                    passes += 1
                return z0, F, Fx, Et, passes, st, bad
            hi = z0
            Fhi = np.inf
            theta[:] = lo_theta if last_lo else hi_theta
        if hi < np.inf and hi - lo <= 4.0 * EPS * max(abs(lo), abs(hi)):
            if Fhi == np.inf and lo > zc and hi != retried:
                # the upper bound is a pass without an admissible temperature, reached from
                # another state's warm start (a mixed segment takes the root its Newton
                # iteration reaches from it): try it once from the state at lo
                retried = hi
                z0 = hi
                theta[:] = lo_theta
                hi = np.inf
                warm[:] = theta
                F, dF, Fx, Et, st, bad = thermal_sums(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                      paper, theta, w, s, f, c, L, P, S)
                stored = False
                passes += 1
                continue
            z0 = lo if FN - Flo < Fhi - FN else hi
            start = theta.copy()
            F, dF, Fx, Et, st, bad = thermal_pass(z, slope, z0, m, k, t0, vl, K0, Kc, paper,
                                                  theta, w, s, f, c, L, P, S)
            passes += 1
            if st != 0:
                return z0, F, Fx, Et, passes, st, bad
            if abs(F - FN) <= tol:
                return z0, F, Fx, Et, passes, ST_OK, bad
            # the bracket closed on a discontinuity of Σf: at strong heating a site's
            # equation can fold (the root followed ends), the thermal form of a force jump.
            # Follow the states through the fold (both sides complete passes)
            if lo > zc and Fhi < np.inf:
                found, zf, Ff, Fxf, Etf, used, site = _fold_search(
                    z, slope, m, k, t0, vl, K0, Kc, paper, FN, tol, lo, Flo, lo_theta, hi,
                    Fhi, hi_theta, maxit, theta, w, s, f, c, L, P, S)
                passes += used
                if found:
                    return zf, Ff, Fxf, Etf, passes, ST_OK, -1
                # not resolved: the state next to the jump, self-consistent, off the target
                theta[:] = start
                F, dF, Fx, Et, st, bad = thermal_pass(z, slope, z0, m, k, t0, vl, K0, Kc,
                                                      paper, theta, w, s, f, c, L, P, S)
                passes += 1
                bad = site
            return z0, F, Fx, Et, passes, ST_THERMAL_JUMP if st == 0 else st, bad
        if st == 0:
            znew = _next_z0_power(z0, F, dF, FN, zc, lo, Flo, hi, Fhi, step2)
            capped = False
            if hi == np.inf:
                if znew - z0 <= 1e-12 * span:
                    znew = z0 + grow
                    grow *= 2.0
                elif z0 > zc and znew > zc + DEPTH_GROWTH * (z0 - zc):
                    znew = zc + DEPTH_GROWTH * (z0 - zc)
                    capped = True
        else:
            znew = 0.5 * (lo + hi)
            capped = False
        step2 = step1
        # a capped step is not a Newton step: the next ones are not held to halving it
        step1 = np.inf if capped else abs(znew - z0)
        # the last pass within STORE_NEAR of the target: this one will likely end the search
        stored = st == 0 and abs(F - FN) <= STORE_NEAR * FN
        z0 = znew
        if stored:
            F, dF, Fx, Et, st, bad = thermal_pass(z, slope, z0, m, k, t0, vl, K0, Kc, paper,
                                                  theta, w, s, f, c, L, P, S)
        else:
            warm[:] = theta
            F, dF, Fx, Et, st, bad = thermal_sums(z, slope, z0, m, k, t0, vl, K0, Kc, paper,
                                                  theta, w, s, f, c, L, P, S)
        passes += 1
    if not stored:
        F, dF, Fx, Et, st, bad = _trial_stored(z, slope, z0, m, k, t0, vl, K0, Kc, paper, warm,
                                               theta, w, s, f, c, L, P, S)
        passes += 1
    return z0, F, Fx, Et, passes, ST_MAXIT if st == 0 else st, bad


@njit(cache=True, nogil=True)
def solve_force_thermal_batch(Z, slopes, ms, k, t0, vl, K0, paper, FN, rtol_start, rtol, maxit,
                              th_min, th_max, Theta, W, Fo, C, Lo, Po, So, out, bad, dx, tau0,
                              pscale, inv_C, T0, Tau, Pw, Tt, summ):
    """Coupled rows (uniform conductance), in one compiled call: per row the isothermal
    state by :func:`solve_force` to ``rtol_start`` (it is only the start), one more step of
    that search (:func:`_next_z0_power`, bracketed by the first touch only; none where the
    state meets ``FN`` exactly), then :func:`solve_force_thermal` to ``rtol`` from
    there with the warm start ``θ = clip(1 + K0 P, th_min, th_max)`` of the isothermal
    powers ``P``. On exit the arrays hold the thermal states, ``Theta`` their θ,
    ``out[r] = (z0, F, Fx, E_free, passes, status)`` (passes of both searches) and ``bad[r]``
    the site a status refers to; each row's :func:`state_summary` (``Tau``, ``Pw``, ``Tt``,
    ``summ[r]``, with the uniform ``inv_C``) follows its solve, while its arrays are still in
    cache."""
    n = Z.shape[1]
    s = np.empty(n)  # dw/dz0 of a pass (scratch)
    Kc = np.empty(0)
    for r in range(Z.shape[0]):
        z = Z[r]
        m = ms[r]
        P = Po[r]
        z0, F, _, passes0, _ = solve_force(z, slopes[r], m, t0, k, FN[r], rtol_start, maxit)
        F, dF, _, _, _ = ring_pass(z, slopes[r], z0, m, t0, k, W[r], Fo[r], C[r], Lo[r], P,
                                   So[r], paper)
        if F != FN[r]:
            z0 = _next_z0_power(z0, F, dF, FN[r], -z[m], -z[m], 0.0, np.inf, np.inf, np.inf)
        th = Theta[r]
        for i in range(n):
            th[i] = min(max(1.0 + K0 * P[i], th_min), th_max)
        z0, F, Fx, Et, passes, st, b = solve_force_thermal(
            z, slopes[r], m, k, t0, vl, K0, Kc, paper, FN[r], z0, rtol, maxit, th, W[r], s,
            Fo[r], C[r], Lo[r], P, So[r])
        out[r, 0] = z0
        out[r, 1] = F
        out[r, 2] = Fx
        out[r, 3] = Et
        out[r, 4] = passes0 + passes
        out[r, 5] = st
        bad[r] = b
        _summary_row(summ[r], z, dx, C[r], Lo[r], P, th, tau0, vl, pscale, inv_C, T0, True,
                     Tau[r], Pw[r], Tt[r], So[r])


@njit(cache=True, nogil=True)
def _solve_row(z, slope, m, t, k, paper, FN, rtol, maxit, w, f, c, L, P, S, row):
    """:func:`solve_force` then the storing :func:`ring_pass` of one row;
    ``row = (z0, F, Fx, E_free, passes, status)``."""
    z0, F, Fx, passes, st = solve_force(z, slope, m, t, k, FN, rtol, maxit)
    _, _, _, Et, st2 = ring_pass(z, slope, z0, m, t, k, w, f, c, L, P, S, paper)
    row[0] = z0
    row[1] = F
    row[2] = Fx
    row[3] = Et
    row[4] = passes
    row[5] = st if st != 0 else st2


@njit(cache=True, nogil=True)
def solve_force_batch(Z, slopes, ms, t, k, paper, FN, rtol, maxit, W, Fo, C, Lo, Po, So, out):
    """:func:`solve_force` then the storing :func:`ring_pass` for each row of ``Z``.

    ``FN`` holds one target per row; ``out[r] = (z0, F, Fx, E_free, passes, status)``.
    """
    for r in range(Z.shape[0]):
        _solve_row(Z[r], slopes[r], ms[r], t, k, paper, FN[r], rtol, maxit, W[r], Fo[r], C[r],
                   Lo[r], Po[r], So[r], out[r])


@njit(cache=True, nogil=True)
def solve_force_batch_summary(Z, slopes, ms, t, k, paper, FN, rtol, maxit, W, Fo, C, Lo, Po,
                              So, out, dx, tau0, vl, pscale, inv_C, T0, temps, Tau, Pw, Tt,
                              summ):
    """:func:`solve_force_batch` with the isothermal :func:`state_summary` of each row right
    after its solve (its arrays are still in cache): one compiled call per batch."""
    th0 = np.empty(0)
    for r in range(Z.shape[0]):
        _solve_row(Z[r], slopes[r], ms[r], t, k, paper, FN[r], rtol, maxit, W[r], Fo[r], C[r],
                   Lo[r], Po[r], So[r], out[r])
        _summary_row(summ[r], Z[r], dx, C[r], Lo[r], Po[r], th0, tau0, vl, pscale, inv_C, T0,
                     temps, Tau[r], Pw[r], Tt[r], So[r])


@njit(cache=True, nogil=True)
def state_summary_batch(Z, dx, C, Lo, Po, Theta, tau0, vl, pscale, inv_C, T0, temps, Tau, Pw,
                        Tt, out, So):
    """:func:`state_summary` for every row; ``Theta``/``Tt`` may have zero columns;
    ``inv_C[r]`` is row r's ``inv_C`` (one value or one per site).
    ``out[r] = (n_contact, contact_length, rms_slope, contact_slope, dT_mean, dT_flash,
    residual)``."""
    for r in range(Z.shape[0]):
        _summary_row(out[r], Z[r], dx, C[r], Lo[r], Po[r], Theta[r], tau0, vl, pscale,
                     inv_C[r], T0, temps, Tau[r], Pw[r], Tt[r], So[r])


@njit(cache=True, nogil=True)
def _summary_row(row, z, dx, c, L, P, theta, tau0, vl, pscale, inv_C, T0, temps, tau, p, T,
                 S):
    """:func:`state_summary` of one row stored as ``row = (n_contact, contact_length,
    rms_slope, contact_slope, dT_mean, dT_flash, residual)``."""
    nc, lc, rms, cs, dTm, dTf, res = state_summary(z, dx, c, L, P, theta, tau0, vl, pscale,
                                                   inv_C, T0, temps, tau, p, T, S)
    row[0] = nc
    row[1] = lc
    row[2] = rms
    row[3] = cs
    row[4] = dTm
    row[5] = dTf
    row[6] = res


@njit(cache=True, nogil=True)
def state_summary(z, dx, c, L, P, theta, tau0, vl, pscale, inv_C, T0, temps, tau, p, T, S):
    """Site arrays and scalar observables of a continuum state, in one pass.

    Fills ``tau`` (``τ0 φ(θ)``, or ``τ0`` where ``theta`` is empty), the site power
    ``p = pscale P`` [W] (``pscale = k/dt``; ``p`` may be ``P`` itself, scaled in place)
    and, if ``temps``, ``T = T0 + p/C_i``
    (``inv_C`` = 1/C [1/(W/K)], one value or one per site) — or ``T = θ T0`` for a thermal
    state, whose ``residual = max_i |θ_i T0 - T0 - p_i/C_i|/T0`` is recomputed here; turns the
    contact measures ``L`` and parts ``S`` from units of dx into metres (in place). Returns
    ``(n_contact, contact_length [m], rms_slope, contact_slope, dT_mean, dT_flash,
    residual)``; the contact slope is the RMS slope weighted by each segment's contact
    measure (NaN without contact).
    """
    n = z.shape[0]
    thermal = theta.shape[0] == n
    per_site = inv_C.shape[0] == n
    nc = 0
    lsum = 0.0
    g2 = 0.0
    g2c = 0.0
    dsum = 0.0
    dmax = -np.inf
    res = 0.0
    for i in range(n):
        ip = i + 1 if i + 1 < n else 0
        # φ(1) = 1 exactly for either law: no libm call for the unheated sites (most of them)
        tau[i] = tau0 * _phi(theta[i], vl) if thermal and theta[i] != 1.0 else tau0
        dz = z[ip] - z[i]
        if c[i]:
            nc += 1
        lsum += L[i]
        g2c += L[i] * dz * dz
        g2 += dz * dz
        L[i] = L[i] * dx
        S[i, 0] = S[i, 0] * dx
        S[i, 1] = S[i, 1] * dx
        pi = pscale * P[i]
        p[i] = pi
        if temps:
            Ti = T0 + pi * (inv_C[i] if per_site else inv_C[0])
            if thermal:
                res = max(res, abs(theta[i] * T0 - Ti))
                Ti = theta[i] * T0
            T[i] = Ti
            dsum += Ti - T0
            dmax = max(dmax, Ti - T0)
    rms = math.sqrt(g2 / n) / dx
    cs = math.sqrt(g2c / lsum) / dx if lsum > 0.0 else np.nan
    if temps:
        return nc, lsum * dx, rms, cs, dsum / n, dmax, res / T0 if thermal else np.nan
    return nc, lsum * dx, rms, cs, np.nan, np.nan, np.nan
