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

from .kernels import ST_MAXIT, ST_OK, TINY, _next_z0, _phi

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
