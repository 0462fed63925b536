"""Compiled (numba) kernel of the Péclet-aware conductance: the factor ``g`` of every site.

The same computation as :func:`mdrflash.conduction.site_peclet_factors` (its plain NumPy
twin, used by the tests), in one pass over the ring: contacts as runs of cells, each run's
centre ``c`` and half-width ``a``, ``Pe = v0 a/(2κ)``, and ``g = T̄(0)/T̄(Pe)`` with
``T̄(Pe) ∝ Σ_cells q1 [F(x_hi) - F(x_lo)]``, ``F(x) = sign(x - c) M(|x - c|/a, Pe)``, ``M`` the
moving disk's mean response (static closed form plus the tabulated dynamic part; the table,
its grid and its interpolation are those of :func:`mdrflash.conduction.disk_mean_response`).

Cells: paper scheme ``[i dx - dx/2, i dx + dx/2]`` for a site in contact at its vertex
(``part`` empty); continuum scheme ``[(i+1) dx - s2, (i+1) dx - s1]`` for a segment with a
contact part ``(s1, s2)`` [m], whose factor is ``1 + (g - 1) w``, ``w = min(1, (s2 - s1)/(ramp
dx))`` (``ramp``: :data:`mdrflash.conduction.PARTIAL_RAMP`; continuous as the part vanishes),
with the contact's ``g`` solved so that the contact's mean is still that of the moving disk,
``Σ A_i/(1 + (g - 1) w_i) = T̄(Pe)`` (``A_i`` the cells' static responses). Neighbouring cells belong to one contact when they touch (paper:
both sites in contact; continuum: both segments have a part and the vertex between them is in
contact).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def _ring(i, n):
    """``i % n`` for ``0 <= i < 2 n`` (the integer modulo cost ~10 ns a site, most of a
    state's factor computation: docs/model/heat-3d.md)."""
    return i - n if i >= n else i


@njit(cache=True, nogil=True, inline="always")
def _response(b, pe, nb, lnpe0, dlnpe, npe, dyn):
    """``M(b, Pe)``, ``b`` in [0, 1] (see the module docstring)."""
    if b < 0.0:
        b = 0.0
    elif b > 1.0:
        b = 1.0
    static = math.asin(b) + b * math.sqrt(max(1.0 - b * b, 0.0))
    if pe <= 0.0:
        return static
    u = b * nb
    ib = int(u)
    if ib > nb - 1:
        ib = nb - 1
    fb = u - ib
    pe0 = math.exp(lnpe0)
    if pe < pe0:
        d = ((1.0 - fb) * dyn[0, ib] + fb * dyn[0, ib + 1]) * pe / pe0
        return static + d
    v = (math.log(pe) - lnpe0) / dlnpe
    jp = int(v)
    if jp > npe - 2:
        jp = npe - 2
    fp = v - jp
    if fp > 1.0:
        fp = 1.0
    d = ((1.0 - fp) * ((1.0 - fb) * dyn[jp, ib] + fb * dyn[jp, ib + 1])
         + fp * ((1.0 - fb) * dyn[jp + 1, ib] + fb * dyn[jp + 1, ib + 1]))
    return static + d


@njit(cache=True, nogil=True, inline="always")
def _F(x, c, a, pe, nb, lnpe0, dlnpe, npe, dyn):
    t = (x - c) / a
    if t >= 0.0:
        return _response(t, pe, nb, lnpe0, dlnpe, npe, dyn)
    return -_response(-t, pe, nb, lnpe0, dlnpe, npe, dyn)


@njit(cache=True, nogil=True)
def _mean_preserving(resp, wts, start, k0, k1, n, target, g0):
    """The ``g`` with ``Σ_i resp_i/(1 + (g - 1) w_i) = target`` over the run's cells ``k0..k1``
    (ring order from ``start``), by Newton from ``g0 = Σ resp/target`` (the value for all
    ``w_i = 1``); ``g0`` if it does not converge to 1e-14 in 50 steps or leaves ``g > 0``."""
    g = g0
    for _ in range(50):
        f = -target
        df = 0.0
        for kk in range(k0, k1 + 1):
            ii = _ring(start + kk, n)
            d = 1.0 + (g - 1.0) * wts[ii]
            f += resp[ii] / d
            df -= resp[ii] * wts[ii] / (d * d)
        if df == 0.0:
            return g0
        step = f / df
        g -= step
        if not g > 0.0:
            return g0
        if abs(step) <= 1e-14 * g:
            return g
    return g0


@njit(cache=True, nogil=True)
def site_factors(contact, p, part, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min, pe_max, ramp, g):
    """Fill ``g`` (one factor per site, 1 outside contacts). ``part`` is ``(n, 2)`` [m] for
    the continuum scheme, empty for the paper's. Returns the largest Pe of a contact (the
    caller refuses values above ``pe_max``; then ``g`` is incomplete)."""
    n = contact.shape[0]
    continuum = part.shape[0] == n
    npe, nb1 = dyn.shape
    nb = nb1 - 1
    for i in range(n):
        g[i] = 1.0
    has = np.zeros(n, dtype=np.bool_)
    lo = np.empty(n)
    hi = np.empty(n)
    wts = np.empty(n if continuum else 0)
    resp = np.empty(n if continuum else 0)
    for i in range(n):
        if continuum:
            s1 = part[i, 0]
            s2 = part[i, 1]
            if s1 == s1 and s2 > s1:
                has[i] = True
                lo[i] = (i + 1) * dx - s2
                hi[i] = (i + 1) * dx - s1
        elif contact[i]:
            has[i] = True
            lo[i] = i * dx - 0.5 * dx
            hi[i] = i * dx + 0.5 * dx
    # a break in the ring: a cell not linked to the next one (i -> i+1)
    start = -1
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        link = has[i] and has[j] and (contact[j] if continuum else True)
        if not link:
            start = j
            break
    if start < 0:
        return 0.0  # one contact around the whole ring: no disk, g = 1
    pe_top = 0.0
    L = n * dx
    k = 0
    while k < n:
        i = _ring(start + k, n)
        if not has[i]:
            k += 1
            continue
        # a run of linked cells from position k (indices in ring order from start)
        k0 = k
        xmin = lo[i] + (L if i < start else 0.0)
        xmax = hi[i] + (L if i < start else 0.0)
        while True:
            j = _ring(start + k + 1, n)
            ii = _ring(start + k, n)
            link = k + 1 < n and has[ii] and has[j] and (contact[j] if continuum else True)
            if not link:
                break
            k += 1
            xmax = hi[j] + (L if j < start else 0.0)
        k1 = k
        c = 0.5 * (xmin + xmax)
        a = 0.5 * (xmax - xmin)
        pe = v0 * a / (2.0 * kappa)
        if pe > pe_top:
            pe_top = pe
        if pe > pe_max:
            return pe_top
        t0 = 0.0
        t1 = 0.0
        a0 = 0.0
        a1 = 0.0
        for kk in range(k0, k1 + 1):
            ii = _ring(start + kk, n)
            sh = L if ii < start else 0.0
            q1 = p[ii] / dx
            d0 = (_F(hi[ii] + sh, c, a, 0.0, nb, lnpe0, dlnpe, npe, dyn)
                  - _F(lo[ii] + sh, c, a, 0.0, nb, lnpe0, dlnpe, npe, dyn))
            d1 = (_F(hi[ii] + sh, c, a, pe, nb, lnpe0, dlnpe, npe, dyn)
                  - _F(lo[ii] + sh, c, a, pe, nb, lnpe0, dlnpe, npe, dyn))
            t0 += q1 * d0
            t1 += q1 * d1
            a0 += abs(q1) * d0
            a1 += abs(q1) * d1
        if t0 * t1 > 0.0 and abs(t0) >= signed_min * a0:
            num = t0
            den = t1
        else:
            num = a0
            den = a1
        gr = num / den if num * den > 0.0 else 1.0
        if continuum and num * den > 0.0:
            # ramp weights of the cells and their static responses A_i (q1 or |q1| as above)
            for kk in range(k0, k1 + 1):
                ii = _ring(start + kk, n)
                sh = L if ii < start else 0.0
                w = (part[ii, 1] - part[ii, 0]) / (ramp * dx)
                wts[ii] = w if w < 1.0 else 1.0
                q1 = p[ii] / dx
                d0 = (_F(hi[ii] + sh, c, a, 0.0, nb, lnpe0, dlnpe, npe, dyn)
                      - _F(lo[ii] + sh, c, a, 0.0, nb, lnpe0, dlnpe, npe, dyn))
                resp[ii] = (q1 if num == t0 else abs(q1)) * d0
            gr = _mean_preserving(resp, wts, start, k0, k1, n, den, gr)
            for kk in range(k0, k1 + 1):
                ii = _ring(start + kk, n)
                g[ii] = 1.0 + (gr - 1.0) * wts[ii]
        else:
            for kk in range(k0, k1 + 1):
                g[_ring(start + kk, n)] = gr
        k = k1 + 1
    return pe_top


@njit(cache=True, nogil=True)
def _least_squares(A, b):
    """``x`` minimising ``|b - A x|`` for a tall ``A`` of a few columns (modified Gram-Schmidt
    QR; a column whose remainder is below ``1e-12`` of its norm, dependent on the others,
    gets ``x_j = 0``). The history of the Anderson step has at most
    :data:`mdrflash.solver.PECLET_DEPTH` columns: this is ~10x cheaper than LAPACK's lstsq
    called from here."""
    m, nc = A.shape
    Q = A.copy()
    R = np.zeros((nc, nc))
    keep = np.zeros(nc, dtype=np.bool_)
    for j in range(nc):
        norm0 = 0.0
        for i in range(m):
            norm0 += Q[i, j] * Q[i, j]
        norm0 = math.sqrt(norm0)
        for k in range(j):
            if not keep[k]:
                continue
            d = 0.0
            for i in range(m):
                d += Q[i, k] * Q[i, j]
            R[k, j] = d
            for i in range(m):
                Q[i, j] -= d * Q[i, k]
        nrm = 0.0
        for i in range(m):
            nrm += Q[i, j] * Q[i, j]
        nrm = math.sqrt(nrm)
        if nrm > 1e-12 * norm0 and nrm > 0.0:
            keep[j] = True
            R[j, j] = nrm
            for i in range(m):
                Q[i, j] /= nrm
    c = np.zeros(nc)
    for j in range(nc):
        if keep[j]:
            d = 0.0
            for i in range(m):
                d += Q[i, j] * b[i]
            c[j] = d
    x = np.zeros(nc)
    for j in range(nc - 1, -1, -1):
        if not keep[j]:
            continue
        v = c[j]
        for k in range(j + 1, nc):
            if keep[k]:
                v -= R[j, k] * x[k]
        x[j] = v / R[j, j]
    return x


@njit(cache=True, nogil=True)
def round_residuals(HG, count, g, G):
    """``(max |G - g|/max G, max |G - G_2|/max G)`` of a round of the Péclet fixed point
    (:func:`mdrflash.solver._peclet_loop`), ``G_2`` the factors two rounds back (column
    ``count - 2`` of the history ``HG`` of :func:`anderson_push_step`; ``inf`` with fewer
    than 2 rounds). One pass over the ring instead of five array operations; NaN in, NaN
    out."""
    n = g.shape[0]
    top = -np.inf
    dg = 0.0
    d2 = 0.0
    two = count >= 2
    nan = False
    for i in range(n):
        Gi = G[i]
        if Gi != Gi or g[i] != g[i]:
            nan = True
        if Gi > top:
            top = Gi
        d = abs(Gi - g[i])
        if d > dg:
            dg = d
        if two:
            d = abs(Gi - HG[i, count - 2])
            if d > d2:
                d2 = d
    if nan:
        return np.nan, np.nan
    return dg / top, (d2 / top if two else np.inf)


@njit(cache=True, nogil=True)
def anderson_push_step(Hg, HG, count, g, G, cand, out):
    """Anderson step of the Péclet fixed point ``g = G(g)`` (:func:`mdrflash.solver._anderson_step`
    documents the method; this is its compiled form). ``Hg``, ``HG`` (``(n, depth + 1)``: one
    row per site) hold the last ``count`` iterates (the factors solved with and those their
    states produced, oldest first) of the sites marked in ``cand``; ``(g, G)`` is appended
    (the oldest dropped when full), the next factors are written to ``out``. Returns the new
    ``count``.

    ``cand`` marks the sites where some ``g`` or ``G`` so far was not 1 (their rows of the
    history are kept; a site joining has had ``g = G = 1`` in every iterate, so its row is
    filled with 1): the others have ``g = G = 1`` throughout. Only sites whose factor moved in
    some iterate take part (sites outside every contact keep their factor bit for bit); ``γ``
    minimises ``|f_k - Δf γ|`` (least squares, ``f = G - g``), the step is ``G_k - ΔG γ`` with
    the correction limited to ``max |f_k|`` (trust region); a step that is not finite or not
    positive falls back to the plain one, ``G``."""
    n, rows = Hg.shape
    full = count == rows
    if full:
        count -= 1
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        out[i] = G[i]
        if not cand[i]:
            if g[i] == 1.0 and G[i] == 1.0:
                continue
            cand[i] = True
            for k in range(rows):
                Hg[i, k] = 1.0
                HG[i, k] = 1.0
        elif full:
            for k in range(count):
                Hg[i, k] = Hg[i, k + 1]
                HG[i, k] = HG[i, k + 1]
        Hg[i, count] = g[i]
        HG[i, count] = G[i]
        v = Hg[i, 0]
        for k in range(count + 1):
            if Hg[i, k] != v or HG[i, k] != v:
                idx[m] = i
                m += 1
                break
    count += 1
    if count < 2 or m == 0:
        return count
    ncol = count - 1
    dF = np.empty((m, ncol))
    dG = np.empty((m, ncol))
    fk = np.empty(m)
    limit = 0.0
    last = count - 1
    for j in range(m):
        i = idx[j]
        for k in range(ncol):
            dF[j, k] = (HG[i, k + 1] - Hg[i, k + 1]) - (HG[i, k] - Hg[i, k])
            dG[j, k] = HG[i, k + 1] - HG[i, k]
        fk[j] = HG[i, last] - Hg[i, last]
        limit = max(limit, abs(fk[j]))
    gamma = _least_squares(dF, fk)
    corr = np.zeros(m)
    size = 0.0
    for j in range(m):
        for k in range(ncol):
            corr[j] += dG[j, k] * gamma[k]
        size = max(size, abs(corr[j]))
    scale = limit / size if size > limit > 0.0 else 1.0
    for j in range(m):
        s = HG[idx[j], last] - corr[j] * scale
        if not (math.isfinite(s) and s > 0.0):
            for jj in range(j):
                out[idx[jj]] = G[idx[jj]]
            return count
        out[idx[j]] = s
    return count
