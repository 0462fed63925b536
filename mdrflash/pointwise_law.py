"""A viscosity law's functions for pointwise temperatures (docs: model/continuum-thermal).

The kernels of :mod:`mdrflash.kernels_pointwise` need, for the law ``vl``
(:data:`mdrflash.kernels.VL_FIELDS`), three things that do not depend on the state:

* the **free clock** ``Ψ(δ) = ln δ + ζ(ln δ)``, ``ζ(Y) = φ(1 + e^Y) + R(e^Y)``,
  ``R(δ) = ∫_0^δ (φ(1 + x) - 1)/x dx`` (:ref:`eq-pointwise-clock`): a Taylor series below
  ``δ_s = 1e-3/(1 + max|L_j|)``, Chebyshev panels of equal width in ``Y = ln δ`` above it, up
  to ``θ_hi - 1``;
* the **folds** of the free equation ``u(δ) = δ φ(1 + δ)`` (:ref:`eq-pointwise-free`):
  ``u' = 0`` where ``1 + δ d ln φ/dθ = 0``;
* the clock at the points a free part jumps between branches.

:func:`law_arrays` builds them once per law (cached) as two float64 arrays, ``law`` (the
scalars, indices ``LW_*`` below) and ``cheb`` (one row of Chebyshev coefficients per panel).
"""

import functools
import math

import numpy as np

# indices into the ``law`` array the kernels take (after the 9 fields of VL_FIELDS)
LW_YLO = 9      # ln δ_s: the series below, the table above
LW_YHI = 10     # ln(θ_hi - 1): the table's upper end
LW_HY = 11      # panel width in Y
LW_NP = 12      # number of panels
LW_Z1 = 13      # ζ = 1 + z1 δ + z2 δ² + z3 δ³ + z4 δ⁴ + z5 δ⁵ below δ_s
LW_FOLDS = 18   # 1.0 where u has two folds (three branches), else 0.0
LW_DF1 = 19     # δ of the first fold (top of the lower branch: u's local maximum)
LW_DF2 = 20     # δ of the second fold (foot of the upper branch: u's local minimum)
LW_UF1 = 21     # u at the first fold
LW_UF2 = 22     # u at the second fold
LW_DL2 = 23     # the lower root at u = u(F2): where a free part drops from the upper branch
LW_PSI_F2 = 24  # Ψ(δ_F2)
LW_PSI_L2 = 25  # Ψ(δ_L2)
LW_DSER = 26    # δ_s
LW_THTOP = 27   # the top of the range where φ falls with θ (θ_hi, or where d ln φ/dθ = 0)
LW_L1 = 28      # ln φ(1 + δ) = l1 δ + ... + l5 δ⁵ below δ_s
LW_SIZE = 33

#: nodes per Chebyshev panel, and the tail (its last three coefficients, relative to the
#: panel's largest) below which a panel width is accepted: the rounding floor of the
#: node values (~1e-15 of ζ's size near θ_hi)
CHEB_NODES = 20
CHEB_TAIL = 1e-14
#: Gauss-Legendre nodes of the panel integrals (the integrand is analytic on a panel)
GL_NODES = 40
SERIES_ORDER = 5


def _phi_np(theta, vl):
    """φ(θ) of the law tuple (NumPy form of :func:`mdrflash.kernels._phi`)."""
    alpha, p1, p2 = vl[0], vl[1], vl[2]
    lnphi = -p1 * (theta - 1.0) / (theta + p2)
    if alpha != 0.0:
        lnphi = lnphi + alpha * np.log(theta)
    return np.exp(lnphi)


def _dlnphi(theta, vl):
    """``d ln φ/dθ``."""
    alpha, p1, p2 = vl[0], vl[1], vl[2]
    return alpha / theta - p1 * (1.0 + p2) / (theta + p2) ** 2


def lnphi_series(vl, order=SERIES_ORDER):
    """Taylor coefficients ``l_1..l_order`` of ``ln φ(1 + δ)``: ``(-1)^(k+1) (α/k - p1/q^k)``,
    ``q = 1 + p2``."""
    alpha, p1, p2 = vl[0], vl[1], vl[2]
    q = 1.0 + p2
    return [(-1.0) ** (k + 1) * (alpha / k - p1 / q ** k) for k in range(1, order + 1)]


def phi_series(vl, order=SERIES_ORDER):
    """Taylor coefficients ``c_1..c_order`` of ``φ(1 + δ) - 1`` (exact recurrences).

    ``ln φ = Σ l_k δ^k`` with ``l_k = (-1)^(k+1) (α/k - p1/q^k)``, ``q = 1 + p2`` (from
    ``ln(1 + δ)`` and ``δ/(q + δ)``); then ``φ = exp(ln φ)`` by the series recurrence
    ``k c_k = Σ_j j l_j c_(k-j)`` (``c_0 = 1``)."""
    alpha, p1, p2 = vl[0], vl[1], vl[2]
    q = 1.0 + p2
    ell = [0.0] + [(-1.0) ** (k + 1) * (alpha / k - p1 / q ** k) for k in range(1, order + 1)]
    c = [1.0] + [0.0] * order
    for k in range(1, order + 1):
        c[k] = sum(j * ell[j] * c[k - j] for j in range(1, k + 1)) / k
    return c[1:]


def zeta_series(vl, order=SERIES_ORDER):
    """Coefficients ``z_k`` of ``ζ(ln δ) = 1 + Σ z_k δ^k``: ``φ - 1 = Σ c_k δ^k`` and
    ``R = Σ c_k δ^k/k`` give ``z_k = c_k (1 + 1/k)``."""
    c = phi_series(vl, order)
    return [ck * (1.0 + 1.0 / k) for k, ck in enumerate(c, start=1)]


def folds(vl):
    """The folds of ``u(δ) = δ φ(1 + δ)`` for ``δ > 0`` below ``θ_hi``: ``(δ_F1, δ_F2)``
    (u's local maximum and minimum), or None where ``u`` increases throughout.

    ``u'(δ) = φ (1 + δ d ln φ/dθ)``; its sign changes are bracketed on a fine grid in
    ``ln δ`` and refined by bisection to rounding."""
    th_hi = vl[4]
    dd = np.exp(np.linspace(math.log(1e-8), math.log(th_hi - 1.0), 20001))

    def q(d):
        return 1.0 + d * _dlnphi(1.0 + d, vl)

    v = q(dd)
    idx = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))
    if idx.size == 0:
        return None
    if idx.size != 2 or not (v[idx[0]] > 0 > v[idx[0] + 1]):
        raise ValueError("the free equation of this viscosity law has more than two folds "
                         "below theta_hi; not supported")
    out = []
    for j in idx:
        a, b = dd[j], dd[j + 1]
        qa = q(a)
        for _ in range(200):
            c = 0.5 * (a + b)
            if c <= a or c >= b:
                break
            if (q(c) > 0) == (qa > 0):
                a = c
            else:
                b = c
        out.append(0.5 * (a + b))
    return out[0], out[1]


def falling_top(vl):
    """The top of the admissible range on which φ falls with θ: the root of
    ``d ln φ/dθ = α/θ - p1 (1 + p2)/(θ + p2)² = 0`` above 1 (activation law: θ = Ũ, where τ
    starts to rise again), or ``θ_hi`` where there is none below it (or where φ does not fall
    at θ = 1: a constant law)."""
    th_hi = vl[4]
    th = np.linspace(1.0, th_hi, 100001)
    g = _dlnphi(th, vl)
    if not g[0] < 0.0:
        return float(th_hi)  # φ does not fall at θ = 1 (a constant law): no top below θ_hi
    idx = np.flatnonzero(g[1:] >= 0.0)
    if idx.size == 0:
        return float(th_hi)
    a, b = th[idx[0]], th[idx[0] + 1]
    for _ in range(200):
        c = 0.5 * (a + b)
        if c <= a or c >= b:
            break
        if _dlnphi(c, vl) < 0.0:
            a = c
        else:
            b = c
    return float(0.5 * (a + b))


def _gl(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return x, w


def _panel_integrals(y0, y1, vl, nodes):
    """``∫_{y0}^{y1} (φ(1 + e^y) - 1) dy`` for arrays ``y0 < y1`` (Gauss-Legendre)."""
    x, w = nodes
    half = 0.5 * (y1 - y0)
    mid = 0.5 * (y1 + y0)
    y = mid[..., None] + half[..., None] * x
    f = np.expm1(np.log(_phi_np(1.0 + np.exp(y), vl)))
    return half * (f @ w)


def _cheb_points(n):
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)


def _cheb_coefficients(values):
    """Chebyshev coefficients (first kind) of the values at the first-kind points (DCT-II),
    along the last axis."""
    n = values.shape[-1]
    j = np.arange(n)
    T = np.cos(np.pi * np.outer(j, j + 0.5) / n)  # T_k(x_j)
    c = (2.0 / n) * values @ T.T
    c[..., 0] *= 0.5
    return c


def _zeta_table(vl, y_lo, y_hi, R_lo, panels):
    """ζ's Chebyshev coefficients on ``panels`` equal panels of ``[y_lo, y_hi]``."""
    nodes = _gl(GL_NODES)
    edges = np.linspace(y_lo, y_hi, panels + 1)
    inc = _panel_integrals(edges[:-1], edges[1:], vl, nodes)
    R_edge = R_lo + np.concatenate(([0.0], np.cumsum(inc)))
    x = _cheb_points(CHEB_NODES)
    h = edges[1] - edges[0]
    ynode = edges[:-1, None] + 0.5 * h * (x[None, :] + 1.0)
    R_node = R_edge[:-1, None] + _panel_integrals(np.broadcast_to(edges[:-1, None], ynode.shape),
                                                  ynode, vl, nodes)
    zeta = _phi_np(1.0 + np.exp(ynode), vl) + R_node
    return _cheb_coefficients(zeta), zeta


def admissible(vl):
    """The law tuple with its admissible top ``θ_hi`` lowered to :func:`falling_top`: with
    pointwise temperatures a state is admissible only where the viscosity falls with the
    temperature (activation law: θ < Ũ; above it τ rises again, and a hotter free part would
    relax more slowly: the free trajectory's convexity and the gap's monotony in θ, which the
    touchdown and grazing rules use, are lost). Hotter parts are runaways."""
    vl = tuple(float(v) for v in vl)
    return vl[:4] + (min(vl[4], falling_top(vl)),) + vl[5:]


@functools.lru_cache(maxsize=32)
def _law_arrays(vl):
    vl = admissible(vl)
    scale = vl[8]
    d_s = 1e-3 / (1.0 + scale)
    y_lo = math.log(d_s)
    y_hi = math.log(vl[4] - 1.0)
    zs = zeta_series(vl)
    c = phi_series(vl)
    R_lo = sum(ck * d_s ** k / k for k, ck in enumerate(c, start=1))
    panels = 32
    while True:
        coef, _ = _zeta_table(vl, y_lo, y_hi, R_lo, panels)
        size = np.maximum(1.0, np.max(np.abs(coef), axis=1))
        if np.all(np.max(np.abs(coef[:, -3:]), axis=1) <= CHEB_TAIL * size) or panels >= 4096:
            break
        panels *= 2
    law = np.zeros(LW_SIZE)
    law[:9] = vl
    law[LW_YLO] = y_lo
    law[LW_YHI] = y_hi
    law[LW_HY] = (y_hi - y_lo) / panels
    law[LW_NP] = panels
    law[LW_Z1:LW_Z1 + 5] = zs[:5]
    law[LW_DSER] = d_s
    law[LW_THTOP] = falling_top(vl)
    law[LW_L1:LW_L1 + 5] = lnphi_series(vl)[:5]
    fd = folds(vl)
    if fd is not None:
        d1, d2 = fd
        law[LW_FOLDS] = 1.0
        law[LW_DF1] = d1
        law[LW_DF2] = d2
        u = lambda d: d * _phi_np(1.0 + d, vl)  # noqa: E731
        law[LW_UF1] = u(d1)
        law[LW_UF2] = u(d2)
        # the lower root at u(F2): bisection on [0, δ_F1] (u increases there)
        a, b = 0.0, d1
        for _ in range(200):
            mid = 0.5 * (a + b)
            if mid <= a or mid >= b:
                break
            if u(mid) < law[LW_UF2]:
                a = mid
            else:
                b = mid
        law[LW_DL2] = 0.5 * (a + b)
        law[LW_PSI_F2] = psi(d2, law, coef)
        law[LW_PSI_L2] = psi(law[LW_DL2], law, coef)
    law.setflags(write=False)
    coef.setflags(write=False)
    return law, np.ascontiguousarray(coef)


def law_arrays(vl):
    """``(law, cheb)`` of the viscosity-law tuple ``vl`` for the pointwise kernels (cached
    per law; read-only), its admissible range that of :func:`admissible`."""
    return _law_arrays(tuple(float(v) for v in vl))


def zeta(delta, law, cheb):
    """``ζ(ln δ)`` from the arrays (the kernels' evaluation, in NumPy; scalar ``δ > 0``)."""
    if delta < law[LW_DSER]:
        z = law[LW_Z1:LW_Z1 + 5]
        return 1.0 + delta * (z[0] + delta * (z[1] + delta * (z[2] + delta * (z[3] + delta * z[4]))))
    y = math.log(delta)
    j = min(int((y - law[LW_YLO]) / law[LW_HY]), int(law[LW_NP]) - 1)
    x = 2.0 * (y - law[LW_YLO] - j * law[LW_HY]) / law[LW_HY] - 1.0
    return float(np.polynomial.chebyshev.chebval(x, cheb[j]))


def psi(delta, law, cheb):
    """The free clock ``Ψ(δ) = ln δ + ζ(ln δ)`` (:ref:`eq-pointwise-clock`)."""
    return math.log(delta) + zeta(delta, law, cheb)


def psi_reference(delta, vl):
    """``Ψ(δ)`` by adaptive quadrature (scipy), for the tests: ``ln δ + φ(1 + δ) +
    ∫_0^δ (φ(1 + x) - 1)/x dx``."""
    from scipy.integrate import quad

    def f(y):
        return math.expm1(math.log(float(_phi_np(1.0 + math.exp(y), vl))))

    y = math.log(delta)
    c = phi_series(vl)
    y0 = min(y, math.log(1e-12))
    R0 = sum(ck * math.exp(y0) ** k / k for k, ck in enumerate(c, start=1))
    R, _ = quad(f, y0, y, epsabs=1e-15, epsrel=1e-14, limit=500) if y > y0 else (0.0, 0.0)
    return y + float(_phi_np(1.0 + delta, vl)) + R0 + R
