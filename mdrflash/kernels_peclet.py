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


@njit(cache=True, nogil=True, inline="always")
def _edge_values(x, c, a, pe, pe0, jp, fp, mode, nb, dyn):
    """``(F(x) at rest, F(x) at Pe)`` of one cell edge (:func:`_F` with Pe 0 and Pe, the
    same operations as :func:`_response`; the Péclet interpolation ``mode, jp, fp`` of the
    contact computed once by :func:`_peclet_weights`)."""
    t = (x - c) / a
    sg = 1.0
    if t < 0.0:
        t = -t
        sg = -1.0
    b = t
    if b > 1.0:
        b = 1.0
    static = math.asin(b) + b * math.sqrt(max(1.0 - b * b, 0.0))
    if mode == 0:
        return sg * static, sg * static
    u = b * nb
    ib = int(u)
    if ib > nb - 1:
        ib = nb - 1
    fb = u - ib
    if mode == 1:
        d = ((1.0 - fb) * dyn[0, ib] + fb * dyn[0, ib + 1]) * pe / pe0
    else:
        d = ((1.0 - fp) * ((1.0 - fb) * dyn[jp, ib] + fb * dyn[jp, ib + 1])
             + fp * ((1.0 - fb) * dyn[jp + 1, ib] + fb * dyn[jp + 1, ib + 1]))
    return sg * static, sg * (static + d)


@njit(cache=True, nogil=True, inline="always")
def _peclet_weights(pe, lnpe0, dlnpe, npe):
    """``(mode, jp, fp, pe0)`` of :func:`_response` at ``pe``: mode 0 at rest, 1 below the
    table (linear in Pe), 2 in the table (row ``jp``, weight ``fp``)."""
    pe0 = math.exp(lnpe0)
    if pe <= 0.0:
        return 0, 0, 0.0, pe0
    if pe < pe0:
        return 1, 0, 0.0, pe0
    v = (math.log(pe) - lnpe0) / dlnpe
    jp = int(v)
    if jp > npe - 2:
        jp = npe - 2
    fp = v - jp
    if fp > 1.0:
        fp = 1.0
    return 2, jp, fp, pe0


@njit(cache=True, nogil=True)
def site_factors(contact, p, part, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min, pe_max, ramp, g):
    """Fill ``g`` (one factor per site, 1 outside contacts). ``part`` is ``(n, 2)`` [m] for
    the continuum scheme, empty for the paper's. Returns the largest Pe of a contact (the
    caller refuses values above ``pe_max``; then ``g`` is incomplete). :func:`_factors`
    with unit scales (the same operations: ``1.0 * x`` is ``x``)."""
    return _factors(contact, p, 1.0, part, 1.0, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min,
                    pe_max, ramp, g, np.empty(contact.shape[0] + 1, dtype=np.int64))


@njit(cache=True, nogil=True)
def _factors(contact, p, pscale, part, pdx, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min,
             pe_max, ramp, g, cells):
    """:func:`site_factors` of the heat ``pscale p`` [W] and the contact parts ``pdx part``
    [m], scaled where they are read: the continuum batch passes a state's scaled powers
    ``P`` and parts ``S`` [dx] as they are, without filling two arrays of the ring every
    round (``pscale * P[i]`` and ``S[i, j] * dx`` are the products that fill would store).

    One pass over the ring collects the contact cells; the runs are then walked on that
    list, each cell edge evaluated once (neighbouring cells of a run share theirs) and each
    contact's Péclet interpolation once: the same values as :func:`_F` at every edge. (It
    is evaluated every round of the fixed point: on states with a few % of the sites in
    contact this is 3-5 times cheaper than walking the whole ring.) ``cells`` (n + 1 entries)
    receives the contact cells in ascending site order, their number in ``cells[n]``."""
    n = contact.shape[0]
    continuum = part.shape[0] == n
    npe, nb1 = dyn.shape
    nb = nb1 - 1
    for i in range(n):
        g[i] = 1.0
    lo = np.empty(n)
    hi = np.empty(n)
    m = 0
    for i in range(n):
        if continuum:
            s1 = pdx * part[i, 0]
            s2 = pdx * part[i, 1]
            if s1 == s1 and s2 > s1:
                cells[m] = i
                lo[m] = (i + 1) * dx - s2
                hi[m] = (i + 1) * dx - s1
                m += 1
        elif contact[i]:
            cells[m] = i
            lo[m] = i * dx - 0.5 * dx
            hi[m] = i * dx + 0.5 * dx
            m += 1
    cells[n] = m
    if m == 0:
        return 0.0
    # the walk starts after the first site i not linked to i + 1 (linked: both are cells
    # and, continuum scheme, the vertex i + 1 is in contact): at site 1 where site 0 is not a
    # cell, else after the first run; cells before ``start`` are walked last, shifted by L
    if cells[0] != 0:
        qs = 0
        start = 1
    else:
        qs = -1
        for q in range(m):
            if not _linked(cells, q, m, n, contact, continuum):
                qs = q + 1 if q + 1 < m else 0
                start = cells[q] + 1
                break
        if qs < 0:
            return 0.0  # one contact around the whole ring: no disk, g = 1
    d0s = np.empty(m)
    wts = np.empty(m if continuum else 0)
    resp = np.empty(m if continuum else 0)
    pe_top = 0.0
    L = n * dx
    k = 0
    while k < m:
        # a run of linked cells from list position k (positions in walk order from qs)
        k0 = k
        q = _ring(qs + k, m)
        xmin = lo[q] + (L if cells[q] < start else 0.0)
        while k + 1 < m and _linked(cells, _ring(qs + k, m), m, n, contact, continuum):
            k += 1
        k1 = k
        q = _ring(qs + k1, m)
        xmax = hi[q] + (L if cells[q] < start else 0.0)
        c = 0.5 * (xmin + xmax)
        a = 0.5 * (xmax - xmin)
        pe = v0 * a / (2.0 * kappa)
        if pe > pe_top:
            pe_top = pe
        if pe > pe_max:
            return pe_top
        mode, jp, fp, pe0 = _peclet_weights(pe, lnpe0, dlnpe, npe)
        t0 = 0.0
        t1 = 0.0
        a0 = 0.0
        a1 = 0.0
        x_prev = np.nan
        f0_prev = 0.0
        f1_prev = 0.0
        for kk in range(k0, k1 + 1):
            q = _ring(qs + kk, m)
            sh = L if cells[q] < start else 0.0
            q1 = pscale * p[cells[q]] / dx
            xl = lo[q] + sh
            if xl == x_prev:
                f0l = f0_prev
                f1l = f1_prev
            else:
                f0l, f1l = _edge_values(xl, c, a, pe, pe0, jp, fp, mode, nb, dyn)
            x_prev = hi[q] + sh
            f0_prev, f1_prev = _edge_values(x_prev, c, a, pe, pe0, jp, fp, mode, nb, dyn)
            d0 = f0_prev - f0l
            d1 = f1_prev - f1l
            d0s[q] = d0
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
                q = _ring(qs + kk, m)
                ii = cells[q]
                w = (pdx * part[ii, 1] - pdx * part[ii, 0]) / (ramp * dx) if ramp > 0.0 else 1.0
                wts[q] = w if w < 1.0 else 1.0
                q1 = pscale * p[ii] / dx
                resp[q] = (q1 if num == t0 else abs(q1)) * d0s[q]
            gr = _mean_preserving(resp, wts, qs, k0, k1, m, den, gr)
            for kk in range(k0, k1 + 1):
                q = _ring(qs + kk, m)
                g[cells[q]] = 1.0 + (gr - 1.0) * wts[q]
        else:
            for kk in range(k0, k1 + 1):
                g[cells[_ring(qs + kk, m)]] = gr
        k = k1 + 1
    return pe_top


@njit(cache=True, nogil=True, inline="always")
def _linked(cells, q, m, n, contact, continuum):
    """Whether contact cell ``cells[q]`` is linked to the next site ``i + 1`` (ring): that
    site is the next cell of the list and, continuum scheme, its vertex is in contact."""
    i = cells[q]
    j = i + 1 if i + 1 < n else 0
    qn = q + 1 if q + 1 < m else 0
    return cells[qn] == j and (contact[j] if continuum else True)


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
    return _residuals(G, g, HG, count, np.arange(n), n, -1, -np.inf)


@njit(cache=True, nogil=True)
def _residuals(G, g, HG, count, rows, m, skip, top):
    """``(max |G - g|/max G, max |G - G_2|/max G)`` over the entries ``rows[j]`` (history
    row ``j``), ``j < m``, except ``skip``; ``top`` the largest ``G`` of the entries left out
    (-inf: none). NaN in, NaN out."""
    dg = 0.0
    d2 = 0.0
    two = count >= 2
    nan = False
    for j in range(m):
        i = rows[j]
        if i == skip:
            continue
        Gi = G[i]
        if Gi != Gi or g[i] != g[i]:
            nan = True
        if Gi > top:
            top = Gi
        d = abs(Gi - g[i])
        if d > dg:
            dg = d
        if two:
            d = abs(Gi - HG[j, count - 2])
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
    if count >= 2 and m > 0:
        _anderson_mix(HG, Hg, count, idx, m, out)
    return count


# ---------------------------------------------------------------------------------------
# The whole fixed point of coupled rows, compiled (:func:`peclet_rows_paper`,
# the paper scheme's): the thermal passes, the factors of every new state, the
# residuals and the Anderson steps in one call per batch of rows, no Python per round. The
# rounds are *joint*: one thermal pass each, the factors and the indentation updated
# together (docs: model/heat-3d, "Cost of the fixed point"). The plain-Python loop
# :func:`mdrflash.solver._peclet_loop` (a force-controlled re-solve every round) is the
# reference they are tested against (tests/test_peclet_fused.py) and solves the rows at a
# given indentation, and the continuum scheme's rows (pointwise temperatures,
# :mod:`mdrflash.continuum_thermal`).

from . import kernels as _kp  # noqa: E402  (the thermal kernels of the two schemes)

#: ``action`` codes of :func:`joint_update` (SETTLED: the factors have, the force of the
#: joint pass not yet)
CONVERGED, GIVE_UP, GO_ON, SETTLED = 0, 1, 2, 3
#: the mixed step is replaced by the plain one where it would move less than this fraction
#: of the residual (it returns to the iterate, which repeats the round exactly)
STEP_MIN = 0.1
#: a force-controlled round (a whole re-solve) makes progress when its residual is below
#: this fraction of the residual of the last round that did (joint rounds, one pass each:
#: any new smallest residual); ``stall`` rounds without progress end the phase
#: (:func:`joint_update`). With any new smallest residual, rows whose factors hop between
#: contact configurations crept on for 40 rounds at residuals 0.05-1 (bench_peclet, paper,
#: κ = 1e-9, (v̄, F̄) = (10, 5): 116 passes a row against 45 with 0.5; with this rule,
#: :data:`RESCUE_MAX` and :data:`FORCED_STALL` as many rows converge per case as without them
#: on 3 sets of 20 realisations × 20 cases, 1003 of 1200; 0.25 lost one; 0.5 in the joint
#: rounds too lost a continuum row at (10, 50) that converges in round 25)
PROGRESS = 0.5
#: joint rounds that give up with a smallest residual above this end the row (status
#: iteration_limit): the force-controlled re-solves after them rescue rows stalled near the
#: tolerance (the noise of factors of states off the force target), not rows whose factors
#: hop between contact configurations (continuum κ = 1e-9, (10, 50): 23.2 -> 18.8 passes a
#: row; converged rows: :data:`PROGRESS`)
RESCUE_MAX = 1e-3
#: ``stall`` of the force-controlled rounds (each a whole re-solve, 15-30 passes):
#: 6 of :data:`mdrflash.solver.PECLET_STALL`'s 8 (4 lost a row that converges in round 39;
#: paper κ = 1e-9, (10, 5): 45 -> 40 passes a row; converged rows: :data:`PROGRESS`)
FORCED_STALL = 6


@njit(cache=True, nogil=True, inline="always")
def _lam_eff(g, law):
    """Effective conductivity of a site with factor ``g``: ``law = (mode, λ*, λ_e, λ_r)``,
    mode 0 ``g λ*``, 1 parallel ``g λ_e + λ_r``, 2 series ``1/(1/(g λ_e) + 1/λ_r)``
    (:meth:`mdrflash.material.Material.contact_conductivity`, the same operations)."""
    mode = law[0]
    if mode == 0.0:
        return g * law[1]
    if mode == 1.0:
        return g * law[2] + law[3]
    return 1.0 / (1.0 / (g * law[2]) + 1.0 / law[3])


@njit(cache=True, nogil=True, inline="always")
def _coupling(gi, K, law):
    """``K λ*/λ_eff(g)``, exactly ``K`` where ``g = 1``."""
    return K if gi == 1.0 else K * law[1] / _lam_eff(gi, law)


@njit(cache=True, nogil=True)
def site_couplings(g, K, law, Kc):
    """Per-site couplings ``K_i = K λ*/λ_eff(g_i)``, exactly ``K`` where ``g_i = 1``
    (:meth:`mdrflash.solver._Context.site_coupling`)."""
    for i in range(g.shape[0]):
        Kc[i] = _coupling(g[i], K, law)
    return Kc


@njit(cache=True, nogil=True)
def site_inverse_conductances(g, law, dx, inv):
    """``inv_i = 1/(2 dx λ_eff(g_i))`` [K/W], the operations of
    :meth:`mdrflash.solver._Context.site_conductance` (so the temperatures ``T0 + p inv`` of
    the compiled and the NumPy path agree bit for bit)."""
    for i in range(g.shape[0]):
        inv[i] = 1.0 / (2.0 * dx * _lam_eff(g[i], law))
    return inv


@njit(cache=True, nogil=True)
def _reset(sites, slot_of, ns, ga, Kc, K):
    """Empty the history of the previous row: its entries back to 1 in ``ga`` (coupling
    ``K``), no slots. Returns the new slot count, 0."""
    n = Kc.shape[0]
    for j in range(ns):
        i = sites[j]
        slot_of[i] = -1
        ga[i] = 1.0
        if i < n:
            Kc[i] = K
    return 0


@njit(cache=True, nogil=True)
def _workspace(n, depth, max_rounds):
    """Work arrays of the fixed point of a batch of rows: ``(ga, Hc, HGc, sites, slot_of,
    work, idx, Gn, th_save, seen)`` (:func:`joint_update`; ``seen``: ``(z0, residual)`` of a
    row's force-controlled rounds, :func:`_advance`)."""
    return (np.ones(n + 1), np.empty((n + 1, depth + 1)), np.empty((n + 1, depth + 1)),
            np.empty(n + 1, dtype=np.int64), np.full(n + 1, -1, dtype=np.int64),
            np.empty((2, n + 1)), np.empty(n + 1, dtype=np.int64), np.empty(n), np.empty(n),
            np.empty((max_rounds, 2)))


@njit(cache=True, nogil=True, inline="always")
def _swap(G, tidx, tval, nt):
    for k in range(nt):
        i = tidx[k]
        v = G[i]
        G[i] = tval[k]
        tval[k] = v


@njit(cache=True, nogil=True)
def joint_update(ga, Gn, tidx, tval, nt, cells, Hc, HGc, sites, slot_of, ns, count, best,
                 since, z0, F, dF, FN, tol_f, zref, span, tol, stall, progress, joint, work,
                 idx):
    """One round's bookkeeping of the fixed point (:func:`mdrflash.solver._peclet_loop`
    documents the method; this is its compiled form, shared by both schemes).

    The iterate is ``ga = (g, u)``: the factors the state was solved with and its scaled
    indentation ``u = 1 + (z0 - zref)/span`` (written to ``ga[n]`` here); its image
    ``(Gn, U)``: the factors of the state's own contacts and heat and, in ``joint`` rounds
    (one pass each, not solved for the force), ``U`` from the pass's Newton step
    ``z0 + (FN - F)/dF`` (``U = u`` otherwise). The history ``Hc, HGc`` holds the last
    ``count`` iterates and images of the ``ns`` slots (``sites[j]`` the entry of slot ``j``,
    ``slot_of`` the inverse, -1 for entries that were 1 in every iterate so far): only the
    entries that ever differed from 1 (the contact sites, a few % of the ring, and ``u``)
    are kept, so a round costs one comparison per site beyond O(contact sites).
    ``work`` (2 rows) and ``idx`` are scratch. ``Gn`` holds the images that are mixed; at the
    ``nt`` entries ``tidx[:nt]`` (the continuum scheme's partial cells' Newton images,
    :func:`partial_images`) the true images are ``tval[:nt]``: the residual is always that of
    the true images, the alternation test compares the mixed ones two rounds apart.
    ``cells`` (continuum scheme: the state's contact cells from :func:`_factors`, their number
    in ``cells[n]``; empty: every entry) are the entries checked for joining the history once
    it holds any: after a row's first round every entry whose factor left 1 is in it, and
    the images differ from 1 only at contact cells.

    Returns ``(action, residual, count, best, since, ns)``: :data:`CONVERGED` when
    ``max |Gn - g|/max Gn <= tol`` (and, in joint rounds, the force within ``tol_f``;
    :data:`SETTLED` when only the factors are),
    :data:`GIVE_UP` when the factors alternate between two configurations
    (``max |Gn - G_2|/max Gn <= tol`` with the residual above ``tol``) or after ``stall``
    rounds without progress (a residual below ``progress`` times ``best``, the residual
    of the last round that made progress), else :data:`GO_ON` with the next iterate in
    ``ga``: the Anderson step of :func:`anderson_push_step` over ``g`` and ``u`` together,
    or the plain step ``(Gn, U)`` where the mixed one would move less than
    :data:`STEP_MIN` of the residual (it returns to the iterate)."""
    n = Gn.shape[0]
    rows = Hc.shape[1]
    u = 1.0 + (z0 - zref) / span
    ga[n] = u
    U = u
    if joint and dF != np.inf:
        if dF > 0.0 and math.isfinite(dF):
            U = 1.0 + (z0 + (FN - F) / dF - zref) / span
    # entries joining the history: some value not 1 for the first time (rows of 1 before),
    # in ascending order either way
    scan_all = ns == 0 or cells.shape[0] == 0
    nq = n + 1 if scan_all else cells[n] + 1
    for q in range(nq):
        i = q if scan_all else (cells[q] if q < nq - 1 else n)
        if slot_of[i] < 0:
            Gi = U if i == n else Gn[i]
            if Gi != 1.0 or ga[i] != 1.0:
                slot_of[i] = ns
                sites[ns] = i
                for k in range(rows):
                    Hc[ns, k] = 1.0
                    HGc[ns, k] = 1.0
                ns += 1
    # residuals over the factors (entries outside the history have g = G = 1)
    top = -np.inf if ns - (1 if slot_of[n] >= 0 else 0) == n else 1.0
    if nt > 0:
        _swap(Gn, tidx, tval, nt)  # the true images, for the residual
        residual = _residuals(Gn, ga, HGc, count, sites, ns, n, top)[0]
        _swap(Gn, tidx, tval, nt)
        two_back = _residuals(Gn, ga, HGc, count, sites, ns, n, top)[1]
    else:
        residual, two_back = _residuals(Gn, ga, HGc, count, sites, ns, n, top)
    if residual <= tol:
        if not joint or abs(F - FN) <= tol_f:
            return CONVERGED, residual, count, best, since, ns
        return SETTLED, residual, count, best, since, ns
    if two_back <= tol and residual > tol:
        return GIVE_UP, residual, count, best, since, ns
    if residual < progress * best:
        best = residual
        since = 0
    else:
        since += 1
        if since >= stall:
            return GIVE_UP, residual, count, best, since, ns
    # push (g, G) of every slot, the oldest dropped when full
    full = count == rows
    if full:
        count -= 1
    nxt = work[0]  # the next values and the images of the slots; idx: slots whose entry
    img = work[1]  # moved in some iterate
    m = 0
    for j in range(ns):
        i = sites[j]
        gi = u if i == n else ga[i]
        Gi = U if i == n else Gn[i]
        img[j] = Gi
        nxt[j] = Gi
        if full:
            for k in range(count):
                Hc[j, k] = Hc[j, k + 1]
                HGc[j, k] = HGc[j, k + 1]
        Hc[j, count] = gi
        HGc[j, count] = Gi
        v = Hc[j, 0]
        for k in range(count + 1):
            if Hc[j, k] != v or HGc[j, k] != v:
                idx[m] = j
                m += 1
                break
    count += 1
    if count >= 2 and m > 0:
        _anderson_mix(HGc, Hc, count, idx, m, nxt)
    # the plain step where the mixed one returns to the iterate
    step = 0.0
    size = 0.0
    for j in range(ns):
        i = sites[j]
        gi = u if i == n else ga[i]
        step = max(step, abs(nxt[j] - gi))
        size = max(size, abs(img[j] - gi))
    plain = step < STEP_MIN * size
    for j in range(ns):
        ga[sites[j]] = img[j] if plain else nxt[j]
    return GO_ON, residual, count, best, since, ns


@njit(cache=True, nogil=True)
def _anderson_mix(HGc, Hc, count, idx, m, nxt):
    """The mixed step over the ``m`` moved rows ``idx`` of a history (``Hc`` the iterates,
    ``HGc`` their images, ``count`` columns; :func:`anderson_push_step`, :func:`joint_update`):
    writes ``nxt`` at those rows, or leaves the plain values there where the step is not
    finite or not positive."""
    ncol = count - 1
    dF = np.empty((m, ncol))
    dG = np.empty((m, ncol))
    fk = np.empty(m)
    limit = 0.0
    last = count - 1
    for jj in range(m):
        j = idx[jj]
        for k in range(ncol):
            dF[jj, k] = (HGc[j, k + 1] - Hc[j, k + 1]) - (HGc[j, k] - Hc[j, k])
            dG[jj, k] = HGc[j, k + 1] - HGc[j, k]
        fk[jj] = HGc[j, last] - Hc[j, last]
        limit = max(limit, abs(fk[jj]))
    gamma = _least_squares(dF, fk)
    corr = np.zeros(m)
    size = 0.0
    for jj in range(m):
        for k in range(ncol):
            corr[jj] += dG[jj, k] * gamma[k]
        size = max(size, abs(corr[jj]))
    scale = limit / size if size > limit > 0.0 else 1.0
    for jj in range(m):
        v = HGc[idx[jj], last] - corr[jj] * scale
        if not (math.isfinite(v) and v > 0.0):
            return
        corr[jj] = v
    for jj in range(m):
        nxt[idx[jj]] = corr[jj]


@njit(cache=True, nogil=True, inline="always")
def _status_ok(st):
    return st == _kp.ST_OK or st == _kp.ST_JUMP or st == _kp.ST_THERMAL_JUMP


@njit(cache=True, nogil=True)
def _apply(ga, g, sites, ns, n, K, law, Kc):
    """The factors of the new iterate and their couplings (only history entries change)."""
    for j in range(ns):
        i = sites[j]
        if i < n:
            g[i] = ga[i]
            Kc[i] = _coupling(g[i], K, law)


@njit(cache=True, nogil=True)
def _next_round(action, joint, nround, count, best, since, z0, z_start, th, th_save, ga, g,
                sites, ns, K, law, Kc):
    """What a row does after :func:`joint_update`: returns ``(stop, done, joint, count,
    best, since, z0)``; with ``stop`` False the next round's factors and couplings are set
    (``g``, ``Kc``) and ``joint`` says whether it is one pass or a force-controlled
    re-solve (from ``z0`` and ``th``)."""
    if action == CONVERGED:
        return True, True, joint, count, best, since, z0
    if action == SETTLED:
        # the factors have settled, the force of the joint pass not: solve it under force
        # control with them (right after the start from the start's indentation and warm
        # start, so that factors of 1 give the Winkler state bit for bit)
        if nround == 0:
            th[:] = th_save
            z0 = z_start
        return False, False, False, count, best, since, z0
    if action == GIVE_UP:
        if not joint or best > RESCUE_MAX:
            return True, False, joint, count, best, since, z0
        # the joint rounds do not settle near the tolerance (the noise of the factors of
        # states not solved for the force): go on with force-controlled re-solves, with a
        # fresh history (with the iterate's factors: the image of a state solved for the
        # force; starting from the plain step instead lost 4 converged rows of 1003 on the
        # three realisation sets)
        return False, False, False, 0, np.inf, 0, z0
    _apply(ga, g, sites, ns, g.shape[0], K, law, Kc)
    return False, False, joint, count, best, since, z0


@njit(cache=True, nogil=True)
def _advance(ga, Gn, tidx, tval, nt, cells, Hc, HGc, sites, slot_of, ns, count, best, since,
             z0, F, dF, FN, tol_f, zref, span, tol, stall, joint, work, idx, nround, z_start,
             th, th_save, g, K, law, Kc, seen, nseen, revisit):
    """:func:`joint_update` (joint rounds: ``stall`` rounds without a new smallest residual;
    force-controlled ones: :data:`FORCED_STALL` at most without a residual below
    :data:`PROGRESS` times the last that made progress, and none that returns to an earlier
    one, :func:`_returns`) then :func:`_next_round`:
    ``(stop, done, joint, count, best, since, z0, ns, residual, nround, z_try, nseen)``.
    Unless ``stop``, ``nround`` counts the new round and, for a joint one, ``z_try`` is the
    indentation of its pass (the iterate's ``u``, :func:`joint_update`) and ``th_save`` holds
    the warm start to return to where that pass is not self-consistent. ``seen[:nseen]``
    holds ``(z0, residual)`` of the row's force-controlled rounds so far."""
    action, residual, count, best, since, ns = joint_update(
        ga, Gn, tidx, tval, nt, cells, Hc, HGc, sites, slot_of, ns, count, best, since, z0, F,
        dF, FN, tol_f, zref,
        span, tol, stall if joint else min(stall, FORCED_STALL), 1.0 if joint else PROGRESS,
        joint, work, idx)
    if not joint:
        if action == GO_ON and residual > RESCUE_MAX and _returns(seen, nseen, z0, residual,
                                                                  span, revisit):
            action = GIVE_UP
        if nseen < seen.shape[0]:
            seen[nseen, 0] = z0
            seen[nseen, 1] = residual
            nseen += 1
    stop, done, joint, count, best, since, z0 = _next_round(
        action, joint, nround, count, best, since, z0, z_start, th, th_save, ga, g, sites, ns,
        K, law, Kc)
    z_try = z0
    if not stop:
        nround += 1
        if joint:
            z_try = zref + (ga[g.shape[0]] - 1.0) * span
            th_save[:] = th
    return stop, done, joint, count, best, since, z0, ns, residual, nround, z_try, nseen


#: a force-controlled round *returns* to an earlier one when its indentation is within
#: ``REVISIT[0]`` span of that round's and its residual within ``REVISIT[1]`` of it
#: (:func:`_returns`). Measured on the rows that cycle (paper scheme, κ = 1e-9, (v̄, F̄) =
#: (10, 5)): the same window edge comes back to 1e-15, the edges of neighbouring contact
#: configurations to ~1e-6 span. On 3 sets of 20 realisations × the 10 paper-scheme bench
#: cases (600 rows, histories recorded) no row that reaches a fixed point has such a return
#: (the round just before excluded) and the rows that end by it would have taken 614 more
#: passes (1e-7 span: 349)
REVISIT = (1e-5, 0.1)


@njit(cache=True, nogil=True)
def _returns(seen, nseen, z0, residual, span, revisit):
    """Whether a force-controlled round at ``(z0, residual)`` returns to one of the row's
    earlier ones (``seen[:nseen]``; ``revisit`` = :data:`REVISIT`, negative values: never):
    its re-solve came back to the same indentation (a window edge of a thermal force jump,
    which does not move with the factors) with factors no nearer their image, so the rounds
    go round a cycle of contact configurations. The caller checks it only above
    :data:`RESCUE_MAX`; the round just before is not compared: two rounds in a row at one
    edge with the same residual (to 1e-5) can be followed by convergence (one row of 40,
    n = 2048, paper scheme, κ = 1e-9, (v̄, F̄) = (10, 5): 5.7e-3 twice, then 2.5e-9)."""
    dz, dr = revisit
    for q in range(nseen - 1):  # not the round just before (see above)
        if (abs(seen[q, 0] - z0) <= dz * span
                and abs(seen[q, 1] - residual) <= dr * residual):
            return True
    return False


@njit(cache=True, nogil=True)
def _store(out, bad, Pres, rounds, r, z0, F, Fx, third, passes, st, done, b, residual,
           nround):
    """A row's result: ``out[r] = (z0, F, Fx, third, passes, status)`` (status
    ``ST_MAXIT`` where the fixed point did not end), its site, residual and rounds."""
    out[r, 0] = z0
    out[r, 1] = F
    out[r, 2] = Fx
    out[r, 3] = third
    out[r, 4] = passes
    out[r, 5] = st if done else _kp.ST_MAXIT
    bad[r] = b
    Pres[r] = residual
    rounds[r] = nround


@njit(cache=True, nogil=True)
def peclet_rows_paper(Z, slopes, ms, k, trap, x0, vl, K, Kf, paper, FN, rtol, maxit, tau0, dt,
                      dissipated, cth, th_max, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min,
                      pe_max, law, T0, tol, max_rounds, depth, stall, revisit, W, S, Fo, C,
                      Theta, out, bad, G, Pres, rounds, Inv):
    """Péclet-aware coupled rows of the paper scheme, in one compiled call.

    On entry ``W, Fo, C`` and ``out`` hold each row's isothermal state; per row: one
    thermal pass at its indentation with the factors 1 (warm start
    :func:`mdrflash.kernels.warm_start`), then the fixed point (:func:`joint_update`; the
    heat of a state is ``p = (θ - 1) 2 dx λ_eff(g) T0``): joint rounds of one
    :func:`mdrflash.kernels.thermal_pass` each (factors and indentation updated together)
    while those passes are consistent, force-controlled re-solves
    (:func:`mdrflash.kernels.solve_force_thermal`) from the first that is not (and from the
    start where its pass is not). On exit the arrays hold the states, ``G[r]`` the factors,
    ``Pres[r]`` the residual, ``rounds[r]`` the rounds, ``Inv[r]`` the inverse site
    conductances (:func:`site_inverse_conductances`). ``K`` is the contact sites' coupling at
    the factor 1, ``Kf`` the free sites' (free heat meets no interface). Returns ``(-1, 0)``,
    or ``(r, Pe)`` for the first row with a contact's Péclet number above ``pe_max`` (the rows
    from ``r`` on are then not solved)."""
    nr, n = Z.shape
    empty = np.empty(0)
    no_part = np.empty((0, 2))
    no_idx = np.empty(0, dtype=np.int64)  # no Newton images (joint_update)
    no_val = np.empty(0)
    Kc = np.full(n, K)
    p = np.empty(n)
    ga, Hc, HGc, sites, slot_of, work, idx, Gn, th_save, seen = _workspace(n, depth,
                                                                           max_rounds)
    lam1 = _lam_eff(1.0, law)
    edges = np.full(5, np.nan)  # window of the last thermal force jump (solve_force_thermal)
    ns = 0
    for r in range(nr):
        z = Z[r]
        w = W[r]
        s = S[r]
        f = Fo[r]
        c = C[r]
        th = Theta[r]
        g = G[r]
        ns = _reset(sites, slot_of, ns, ga, Kc, K)
        g[:] = 1.0
        edges[0] = np.nan  # no thermal force jump of this row yet (the re-solves' hint)
        _kp.warm_start(w, f, c, tau0, k, dt, dissipated, cth, th_max, th)
        z0 = out[r, 0]
        z_start = z0
        th_save[:] = th
        Kc0 = empty if Kf == K else Kc
        F, dF, Fx, ncl, st, b, _, _ = _kp.thermal_pass(z, slopes[r], z0, ms[r], k, trap, x0,
                                                       vl, Kf, Kc0, paper, th, w, s, f, c)
        passes = 1
        joint = st == 0
        if not joint:
            th[:] = th_save
            z0, F, Fx, ncl, extra, st, b = _kp.solve_force_thermal(
                z, slopes[r], ms[r], k, trap, x0, vl, Kf, Kc0, paper, FN[r], out[r, 0], rtol,
                maxit, th, w, s, f, c, edges)
            passes += extra
            joint = st == _kp.ST_OK
            dF = np.inf
        passes += out[r, 4]
        count, best, since, residual, nround, done = 0, np.inf, 0, np.nan, 0, False
        nseen = 0
        zref = z0
        span = z[ms[r]] - np.min(z)
        for _ in range(max_rounds):
            if not _status_ok(st):
                done = True
                break
            for i in range(n):
                lam_i = lam1 if g[i] == 1.0 else _lam_eff(g[i], law)
                p[i] = (th[i] - 1.0) * (2.0 * dx * lam_i) * T0
            top = site_factors(c, p, no_part, dx, v0, kappa, lnpe0, dlnpe, dyn, signed_min,
                               pe_max, 0.0, Gn)
            if top > pe_max:
                return r, top
            (stop, done, joint, count, best, since, z0, ns, residual, nround, z_try,
             nseen) = _advance(
                ga, Gn, no_idx, no_val, 0, no_idx, Hc, HGc, sites, slot_of, ns, count, best,
                since, z0, F, dF, FN[r], rtol * FN[r], zref, span, tol, stall, joint, work,
                idx, nround, z_start, th, th_save, g, K, law, Kc, seen, nseen, revisit)
            if stop:
                break
            if joint:
                Fj, dFj, Fxj, nj, stj, bj, _, _ = _kp.thermal_pass(
                    z, slopes[r], z_try, ms[r], k, trap, x0, vl, Kf, Kc, paper, th, w, s, f,
                    c)
                passes += 1
                if stj == 0:
                    z0, F, dF, Fx, ncl, st, b = z_try, Fj, dFj, Fxj, nj, 0, bj
                    continue
                th[:] = th_save
                joint = False  # from here the rounds are force-controlled re-solves
            z0, F, Fx, ncl, extra, st, b = _kp.solve_force_thermal(
                z, slopes[r], ms[r], k, trap, x0, vl, Kf, Kc, paper, FN[r], z0, rtol, maxit,
                th, w, s, f, c, edges)
            passes += extra
        _store(out, bad, Pres, rounds, r, z0, F, Fx, ncl, passes, st, done, b, residual,
               nround)
        site_inverse_conductances(g, law, dx, Inv[r])
    return -1, 0.0
