"""Compiled kernels of the continuum scheme's thermal states: temperatures where the heat is.

The model: :doc:`/model/continuum-thermal`. The plain-Python twin used by the tests is
:mod:`mdrflash.reference_pointwise`.

Conventions
-----------
As :mod:`mdrflash.kernels_continuum`: segment ``i`` runs from site ``i+1`` (``σ = 0``) to site
``i`` (``σ = 1``), ``d(σ) = d_a + Δ σ``, ``Δ = z_i - z_{i+1}``; deflections in metres, lengths
along the ring in units of ``dx``; ``θ = T/T0``, ``δ = θ - 1``; relaxation length
``t(θ) = t0 φ(θ)`` [dx], ``t0 = v̄``. Couplings ``K = k/(dt C T0)``, ``C = 2 λ dx``: ``Kc[i]``
of segment ``i``'s contact part, ``Kf`` of free material; ``β = Kf/t0``.

* Contact part, dissipated power: ``θc - 1 = Kc Δ² t0 φ(θc)`` (one root, independent of
  ``z0``); paper power: ``θ(σ) - 1 = Kc Δ ρ(σ)``, ``ρ = d + t0 φ(θ) Δ`` at every point.
* Free material: ``u(δ) = δ φ(1 + δ) = β w²``, advanced by the free clock
  ``Ψ = ln δ + ζ(ln δ)`` (:mod:`mdrflash.pointwise_law`): ``σ_b - σ_a = (t0/2)(Ψ_a - Ψ_b)``.
  A free part's derivative along ``z0`` is ``dw/dz0 = κ h(w)``, ``h = w/t``, ``κ`` constant
  along the part (the flow of an autonomous equation).
* Per site (columns ``O_*`` of ``out``): exit deflection, ``fk = f/k = ∫_contact ρ dσ`` [m],
  contact measure [dx], contact part ``(s1, s2)`` [dx], the scaled heats of the contact part
  ``Pc`` and of the free and grazing parts ``Pf`` [m²] (power [W] ``= (k/dt) ×``),
  ``I = ∫ (θ - 1) dσ`` over the segment, the contact part's and the free parts' highest θ,
  the vertex's contact flag, the jump flag and the grazing length [dx].
"""

import math

import numpy as np
from numba import njit

from .kernels import ST_MAXIT, ST_NO_TEMPERATURE, ST_OK, ST_THERMAL_JUMP, TINY, _dphi, _phi, _root_contact
from .kernels_continuum import _next_z0_power, _touchdown, solve_force
from .pointwise_law import (LW_DF1, LW_DF2, LW_DL2, LW_DSER, LW_FOLDS, LW_HY, LW_L1, LW_NP,
                            LW_PSI_F2, LW_PSI_L2, LW_THTOP, LW_UF1, LW_UF2, LW_YLO, LW_Z1)
from .status import Status

EPS = 2.220446049250313e-16
ST_UNSTABLE = int(Status.UNSTABLE_BRANCH)

# per-site outputs (columns of ``out``)
O_W, O_FK, O_L, O_S1, O_S2, O_PC, O_PF, O_I, O_TC, O_TF, O_C, O_J, O_G = range(13)
NOUT = 13
# per-segment cache (columns of ``seg``; NaN until computed): contact θc (dissipated power;
# inf where it runs away), and for falling segments the free gap-minimum's θ*, w*, Ψ(δ*) and
# branch of θ*
C_TC, C_TS, C_WS, C_PS, C_BS = range(5)
NSEG = 5
# branches of the free equation
LOWER, MIDDLE, UPPER = 0, 1, 2
# material modes along the pass
CONTACT, FREE, GRAZE, START = 0, 1, 2, 3
#: Gauss-Legendre nodes of a paper-power contact part and of a grazing part (the integrands
#: are analytic on a part; the error falls as the part's length to the power 2N)
PAPER_NODES = 8
GL8_X = np.array([-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                  -0.1834346424956498, 0.1834346424956498, 0.5255324099163290,
                  0.7966664774136267, 0.9602898564975363])
GL8_W = np.array([0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                  0.2223810344533745, 0.1012285362903763])
ROOT_MAXIT = 100


# --------------------------------------------------------------------------------------
# the law: clock, free roots, branches
# --------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def zeta(d, law, cheb):
    """``ζ(ln δ)`` of the free clock (series below ``δ_s``, Chebyshev panels above)."""
    if d < law[LW_DSER]:
        return _zeta_series(d, law)
    return _zeta_table(math.log(d), law, cheb)


@njit(cache=True, nogil=True, inline="always")
def _zeta_series(d, law):
    return 1.0 + d * (law[LW_Z1] + d * (law[LW_Z1 + 1] + d * (
        law[LW_Z1 + 2] + d * (law[LW_Z1 + 3] + d * law[LW_Z1 + 4]))))


@njit(cache=True, nogil=True, inline="always")
def _lnphi_series(d, law):
    """``ln φ(1 + δ)`` below ``δ_s`` (five Taylor terms)."""
    return d * (law[LW_L1] + d * (law[LW_L1 + 1] + d * (law[LW_L1 + 2] + d * (
        law[LW_L1 + 3] + d * law[LW_L1 + 4]))))


@njit(cache=True, nogil=True, inline="always")
def _exp_small(x):
    """``exp(x)`` for ``|x| < 1e-2`` (Taylor to x⁶: below 1e-19 relative)."""
    return 1.0 + x * (1.0 + x * (0.5 + x * (1.0 / 6.0 + x * (1.0 / 24.0 + x * (
        1.0 / 120.0 + x * (1.0 / 720.0))))))


@njit(cache=True, nogil=True)
def _zeta_table(y, law, cheb):
    """ζ at ``y = ln δ >= ln δ_s`` from the Chebyshev panels (Clenshaw)."""
    hy = law[LW_HY]
    j = int((y - law[LW_YLO]) / hy)
    npan = int(law[LW_NP])
    if j >= npan:
        j = npan - 1
    x = 2.0 * (y - law[LW_YLO] - j * hy) / hy - 1.0
    c = cheb[j]
    b1 = 0.0
    b2 = 0.0
    x2 = 2.0 * x
    for q in range(c.shape[0] - 1, 0, -1):
        b0 = c[q] + x2 * b1 - b2
        b2 = b1
        b1 = b0
    return c[0] + x * b1 - b2


@njit(cache=True, nogil=True)
def psi(d, law, cheb):
    """The free clock ``Ψ(δ) = ln δ + ζ(ln δ)`` (:ref:`eq-pointwise-clock`)."""
    return math.log(d) + zeta(d, law, cheb)


@njit(cache=True, nogil=True)
def _u_and_slope(d, law):
    """``u = δ φ(1 + δ)`` and ``du/d ln δ = δ u'(δ) / ... = u (1 + δ d ln φ/dθ)``, with ``φ``."""
    th = 1.0 + d
    ph = _phi(th, law)
    dl = _dphi(th, ph, law) / ph
    u = d * ph
    return u, u * (1.0 + d * dl), ph


@njit(cache=True, nogil=True)
def _branch_range(br, law):
    """``(δ_lo, δ_hi)`` of a stable branch (lower: from 0; upper: from the second fold)."""
    top = law[4] - 1.0
    if law[LW_FOLDS] == 0.0:
        return 0.0, top
    if br == LOWER:
        return 0.0, law[LW_DF1]
    return law[LW_DF2], top


@njit(cache=True, nogil=True, inline="always")
def _log_newton_step(y, g, dg, ylo, yhi):
    """One step of the bracketed Newton iterations in ``y = ln δ`` (:func:`free_root`,
    :func:`clock_root`; ``g`` increasing in ``y``): the bracket narrowed by the sign of ``g``,
    the Newton step where it stays inside, else bisection. Returns ``(next, ylo, yhi,
    converged)``, converged at a step of at most 4 ε."""
    if g < 0.0:
        ylo = y
    else:
        yhi = y
    nxt = y - g / dg if dg > 0.0 else np.nan
    if not (nxt > ylo and nxt < yhi):
        nxt = 0.5 * (ylo + yhi)
    return nxt, ylo, yhi, abs(nxt - y) <= 4.0 * EPS * max(1.0, abs(y))


@njit(cache=True, nogil=True)
def free_root(u, br, law):
    """The root ``δ`` of ``δ φ(1 + δ) = u`` on branch ``br`` (LOWER or UPPER), by Newton's
    method in ``ln δ`` bracketed by the branch; NaN where the branch has none below
    ``θ_hi``."""
    if u <= 0.0:
        return 0.0
    lo, hi = _branch_range(br, law)
    if law[LW_FOLDS] != 0.0:
        if br == LOWER and u > law[LW_UF1]:
            return np.nan
        if br == UPPER and u < law[LW_UF2]:
            return np.nan
    uh, _, _ = _u_and_slope(hi, law)
    if u > uh:
        return np.nan
    ylo = math.log(lo) if lo > 0.0 else -745.0
    yhi = math.log(hi)
    lu = math.log(u)
    y = lu if br == LOWER else 0.5 * (ylo + yhi)
    if not (y > ylo and y < yhi):
        y = 0.5 * (ylo + yhi)
    for _ in range(ROOT_MAXIT):
        d = math.exp(y)
        uu, du, _ = _u_and_slope(d, law)
        y, ylo, yhi, conv = _log_newton_step(y, math.log(uu) - lu, du / uu, ylo, yhi)
        if conv:
            return math.exp(y)
    return math.exp(y)


@njit(cache=True, nogil=True)
def _middle_root(u, law):
    """The middle root of ``u(δ) = u`` (``u`` decreasing between the folds), by bisection."""
    a = law[LW_DF1]
    b = law[LW_DF2]
    for _ in range(200):
        c = 0.5 * (a + b)
        if c <= a or c >= b:
            break
        uc, _, _ = _u_and_slope(c, law)
        if uc > u:
            a = c
        else:
            b = c
    return 0.5 * (a + b)


@njit(cache=True, nogil=True)
def branch_of(d, law):
    """Branch of the free equation that the temperature ``δ`` lies on."""
    if law[LW_FOLDS] == 0.0 or d <= law[LW_DF1]:
        return LOWER
    if d >= law[LW_DF2]:
        return UPPER
    return MIDDLE


@njit(cache=True, nogil=True)
def start_root(u, d_side, law):
    """The free part's start (:doc:`/model/continuum-thermal`, "Where a free part starts"):
    the stable root of ``u(δ) = u`` in whose basin the contact side's ``δ_side`` lies (the
    lower one where it is the middle root). Returns ``(δ, branch, jump)``, ``jump`` where
    ``δ_side`` is the middle root itself (to 1e-9: one conductance, the dissipated power) and
    the part starts on the lower root; δ NaN where no root lies below ``θ_hi``."""
    if law[LW_FOLDS] == 0.0:
        return free_root(u, LOWER, law), LOWER, False
    has_lo = u <= law[LW_UF1]
    has_up = u >= law[LW_UF2]
    br = LOWER
    if has_lo and has_up:
        # (the contact side at the middle root itself, to rounding: the lower root)
        if d_side > _middle_root(u, law) * (1.0 + 1e-9):
            br = UPPER
    elif has_up:
        br = UPPER
    d = free_root(u, br, law)
    jump = False
    if has_lo and has_up and br == LOWER:
        mid = _middle_root(u, law)
        jump = abs(d_side - mid) <= 1e-9 * mid
    return d, br, jump


@njit(cache=True, nogil=True)
def clock_root(P, d0, P0, br, law, cheb):
    """``δ`` with ``Ψ(δ) = P`` on branch ``br``, below ``d0`` (the part's present δ, whose
    clock is ``P0``): Newton's method in ``ln δ`` (``dΨ/d ln δ = u'(δ)`` > 0 on a stable
    branch), bracketed. Below ``δ_s`` (the series of ζ, weak heating: most free flight) the
    fixed point ``δ = exp(P - ζ(δ))`` instead, which contracts by ``|dζ/d ln δ| < 2e-3``."""
    if d0 < law[LW_DSER]:
        d = d0 * math.exp(P - P0)
        for _ in range(8):
            nxt = math.exp(P - _zeta_series(d, law))
            if abs(nxt - d) <= 4.0 * EPS * nxt:
                return nxt
            d = nxt
        return d
    lo, _ = _branch_range(br, law)
    ylo = math.log(lo) if lo > 0.0 else -745.0
    yhi = math.log(d0)
    y = yhi - (P0 - P)  # exact where ζ is constant (weak heating)
    if not (y > ylo and y < yhi):
        y = 0.5 * (ylo + yhi)
    for _ in range(ROOT_MAXIT):
        d = math.exp(y)
        g = y + (_zeta_table(y, law, cheb) if d >= law[LW_DSER] else _zeta_series(d, law)) - P
        _, du, _ = _u_and_slope(d, law)
        # dΨ/d ln δ = u'(δ) = (du/d ln δ)/δ
        y, ylo, yhi, conv = _log_newton_step(y, g, du / d, ylo, yhi)
        if conv:
            return math.exp(y)
    return math.exp(y)


@njit(cache=True, nogil=True)
def _phi_inverse(v, law):
    """θ with ``φ(θ) = v`` on the range where φ falls with θ (up to ``law[LW_THTOP]``),
    bracketed Newton."""
    lo = law[3]
    hi = law[LW_THTOP]
    th = 1.0
    for _ in range(ROOT_MAXIT):
        ph = _phi(th, law)
        g = math.log(ph) - math.log(v)
        if g > 0.0:
            lo = th
        else:
            hi = th
        dg = _dphi(th, ph, law) / ph
        nxt = th - g / dg if dg < 0.0 else np.nan
        if not (nxt > lo and nxt < hi):
            nxt = 0.5 * (lo + hi)
        if abs(nxt - th) <= 4.0 * EPS * th:
            return nxt
        th = nxt
    return th


# --------------------------------------------------------------------------------------
# per-segment constants (independent of z0)
# --------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def _contact_theta(i, Dl, t0, Kc, law, seg):
    """Segment ``i``'s contact temperature θc (dissipated power), cached; inf where it runs
    away (no root below ``θ_hi``)."""
    th = seg[i, C_TC]
    if th == th:
        return th
    th, _, ok = _root_contact(1.0, Kc[i] * Dl * Dl * t0, law, 1.0)
    if not ok:
        th = np.inf
    seg[i, C_TC] = th
    return th


@njit(cache=True, nogil=True)
def _gap_minimum(i, Dl, t0, Kf, law, cheb, seg):
    """Segment ``i``'s free gap minimum (``Δ < 0``): ``θ*`` (the contact equation with the
    free coupling), ``w* = |Δ| t0 φ(θ*)``, ``Ψ(δ*)`` and the branch of ``θ*``; cached."""
    if seg[i, C_TS] == seg[i, C_TS]:
        return seg[i, C_TS], seg[i, C_WS], seg[i, C_PS], int(seg[i, C_BS])
    th, ph, ok = _root_contact(1.0, Kf * Dl * Dl * t0, law, 1.0)
    if not ok:
        # no θ* below θ_hi: free material is never hotter than it, the gap only rises
        seg[i, C_TS] = np.inf
        seg[i, C_WS] = 0.0
        seg[i, C_PS] = -np.inf
        seg[i, C_BS] = -1.0
        return np.inf, 0.0, -np.inf, -1
    d = th - 1.0
    ws = -Dl * t0 * ph
    br = branch_of(d, law)
    P = psi(d, law, cheb) if d > 0.0 else -np.inf
    seg[i, C_TS] = th
    seg[i, C_WS] = ws
    seg[i, C_PS] = P
    seg[i, C_BS] = br
    return th, ws, P, br


# --------------------------------------------------------------------------------------
# contact parts of the paper power
# --------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def _paper_theta(d, Dl, t0, Kc, law, th0):
    """θ at a contact point of the paper power: the root of
    ``θ - (1 + Kc Δ d) - Kc Δ² t0 φ(θ)``; ``(θ, φ, ok)``."""
    return _root_contact(1.0 + Kc * Dl * d, Kc * Dl * Dl * t0, law, th0)


@njit(cache=True, nogil=True)
def _dM(ta, tb, law):
    """``∫_{ta}^{tb} (x - 1) φ'(x) dx`` by composite Gauss-Legendre quadrature (panels of at
    most ``0.5/(1 + max|L_j|)`` in θ, where ``ln φ`` changes by at most ~0.5: rounding-level
    accuracy for the analytic integrand)."""
    if ta == tb:
        return 0.0
    width = 0.5 / (1.0 + law[8])
    npan = int(abs(tb - ta) / width) + 1
    h = (tb - ta) / npan
    acc = 0.0
    for j in range(npan):
        mid = ta + (j + 0.5) * h
        for q in range(PAPER_NODES):
            x = mid + 0.5 * h * GL8_X[q]
            ph = _phi(x, law)
            acc += GL8_W[q] * (x - 1.0) * _dphi(x, ph, law)
    return 0.5 * h * acc


@njit(cache=True, nogil=True)
def _paper_part(da, Dl, s1, s2, t0, Kc, law):
    """``(∫ρ dσ, ∫ dρ/dz0 dσ, θ(s1), θ(s2), max θ, ok)`` of a paper-power contact part
    ``[s1, s2]``, exact to rounding: with ``θ - 1 = Kc Δ ρ`` and ``d = ρ - t0 Δ φ(θ)``,
    ``∫ρ dσ = (ρ2² - ρ1²)/(2Δ) - (t0/(Kc Δ)) ∫_{θ1}^{θ2} (x - 1) φ'(x) dx`` (:func:`_dM`) and
    ``∫ dρ/dz0 dσ = (ρ2 - ρ1)/Δ`` (``dρ/dd dd = dρ``); two roots, at the part's ends."""
    d1 = da + Dl * s1
    d2 = da + Dl * s2
    if Kc == 0.0 or Dl == 0.0:
        # no heating (θ = 1), or a flat segment (θ constant along it)
        th, ph, ok = _paper_theta(d1, Dl, t0, Kc, law, 1.0)
        r1 = d1 + t0 * ph * Dl
        r2 = d2 + t0 * ph * Dl
        return 0.5 * (r1 + r2) * (s2 - s1), s2 - s1, th, th, th, ok
    th1, ph1, ok1 = _paper_theta(d1, Dl, t0, Kc, law, 1.0)
    th2, ph2, ok2 = _paper_theta(d2, Dl, t0, Kc, law, th1)
    r1 = d1 + t0 * ph1 * Dl
    r2 = d2 + t0 * ph2 * Dl
    fk = (r2 * r2 - r1 * r1) / (2.0 * Dl) - t0 / (Kc * Dl) * _dM(th1, th2, law)
    return fk, (r2 - r1) / Dl, th1, th2, max(th1, th2), ok1 and ok2


# --------------------------------------------------------------------------------------
# the pass
# --------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def _graze_integral(w0, w1, Dl, t0, law):
    """``(∫ (θ - 1) dσ, θ at w1)`` over a grazing part from ``w0`` down to ``w1`` on a
    profile of slope ``Δ < 0``, where ``φ(θ) = w/(|Δ| t0)``: with ``w = |Δ| t0 φ(θ)`` and
    ``dσ = -dw/|Δ|`` it is ``t0 ∫_{θ1}^{θ0} (x - 1) φ'(x) dx`` (:func:`_dM`)."""
    ad = -Dl
    th0 = _phi_inverse(w0 / (ad * t0), law)
    th1 = _phi_inverse(w1 / (ad * t0), law)
    return t0 * _dM(th1, th0, law), th1


@njit(cache=True, nogil=True)
def pointwise_pass(z, slope, z0, m, k, t0, Kc, Kf, paper, law, cheb, seg, out, store):
    """One exact steady pass at fixed ``z0`` with pointwise temperatures.

    ``Kc`` (n,) contact couplings per segment, ``Kf`` the free coupling, ``paper`` the power
    model; ``law, cheb`` from :func:`mdrflash.pointwise_law.law_arrays`; ``seg`` (n,
    :data:`NSEG`) the per-segment cache (NaN-filled for a new ``Kc``, ``Kf``, ``t0`` or
    profile); ``out`` (n, :data:`NOUT`) receives the per-site outputs when ``store``.
    Returns ``(F, dF/dz0, Fx, E_free, θ_max, status, bad_site, n_jumps, n_grazes)``: force,
    its exact slope and the tangential force [N], the free and grazing parts' scaled heat
    [m²], the highest θ anywhere, ``ST_OK`` or ``ST_NO_TEMPERATURE`` (a contact part on a
    runaway segment, ``bad_site`` the segment; no numbers then), the count of jumps and of
    grazing parts.

    Each segment is a small state machine over the parts the material meets, in order:
    on the profile (``CONTACT``/``GRAZE``: a contact where admissible, else a free start),
    a free start (``START``: its root, then grazing while the free material would fall into
    the indenter), free flight (``FREE``: to the segment's end, a fold drop or a touchdown).
    """
    n = z.shape[0]
    dm = z[m] + z0
    if store:
        for i in range(n):
            for q in range(NOUT):
                out[i, q] = 0.0
            out[i, O_S1] = np.nan
            out[i, O_S2] = np.nan
            out[i, O_TC] = np.nan
            out[i, O_TF] = np.nan
    if dm <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 1.0, ST_OK, -1, 0, 0
    beta = Kf / t0
    x0 = 1.0 / t0
    e0 = math.exp(-x0)
    d_cold = 1e-17 / (1.0 + abs(law[LW_Z1]))
    dser = law[LW_DSER]
    e02 = e0 * e0
    F = 0.0
    dF = 0.0
    Fx = 0.0
    Etot = 0.0
    thmax = 1.0
    njump = 0
    ngraze = 0
    # the state entering the next segment: mode, deflection, contact-side θ; free: δ, Ψ,
    # branch, κ (dw/dz0 = κ h(w)), cold (δ below d_cold: exponential relaxation)
    mode = CONTACT
    wa = dm
    da = dm
    mp = m + 1 if m + 1 < n else 0
    Dm = dm - (z[mp] + z0)
    if paper:
        th_side, _, okm = _paper_theta(dm, Dm, t0, Kc[m], law, 1.0)
        if not okm:
            return 0.0, 0.0, 0.0, 0.0, np.nan, ST_NO_TEMPERATURE, m, 0, 0
    else:
        th_side = _contact_theta(m, Dm, t0, Kc, law, seg)
        if th_side == np.inf:
            return 0.0, 0.0, 0.0, 0.0, np.nan, ST_NO_TEMPERATURE, m, 0, 0
    dfree = 0.0
    Pfree = 0.0
    br = LOWER
    kap = 0.0
    cold = True
    # a free part that left the profile on this segment cannot touch down on it again: the
    # gap starts at 0 with a non-negative slope and is convex
    fresh = False
    wsep = 0.0
    kap_new = 0.0
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m - 1
        for i in range(i0, i1, -1):
            di = z[i] + z0
            Dl = di - da
            if mode == FREE and cold:
                # the common case: weakly heated free flight over a whole segment that the
                # profile stays below (no touchdown: it lies under the free curve's lowest
                # point); the relaxation is exponential to rounding
                wb = wa * e0
                if (di < wb and da < wb) or (di <= 0.0 and da <= 0.0):
                    if wa < TINY:
                        wa = 0.0
                        wb = 0.0
                    ef = 0.5 * (wa * wa - wb * wb)
                    Etot += ef
                    if store:
                        out[i, O_W] = wb
                        out[i, O_PF] = ef
                        out[i, O_I] = Kf * ef
                        out[i, O_TF] = 1.0 + dfree
                    thmax = max(thmax, 1.0 + dfree)
                    wa = wb
                    dfree = dfree * e0 * e0
                    da = di
                    continue
            elif mode == FREE and br == LOWER:
                # heated free flight over a whole segment below which the profile stays: the
                # clock advanced by 2/t0
                Pb = Pfree - 2.0 * x0
                if dfree < dser:
                    # below δ_s, in series: δ_b = δ_a e^{-2/t0} exp(ζ_a - ζ_b) (a fixed point
                    # contracting by |dζ/d ln δ| < 2e-3) and w_b/w_a = e^{-1/t0}
                    # sqrt(exp(ζ_a - ζ_b) φ_b/φ_a), no libm call
                    za = _zeta_series(dfree, law)
                    db = dfree * e02
                    for _ in range(6):
                        nxt = dfree * e02 * _exp_small(za - _zeta_series(db, law))
                        conv = abs(nxt - db) <= 4.0 * EPS * nxt
                        db = nxt
                        if conv:
                            break
                    wb = wa * e0 * _exp_small(0.5 * (za - _zeta_series(db, law)
                                                     + _lnphi_series(db, law)
                                                     - _lnphi_series(dfree, law)))
                else:
                    db = clock_root(Pb, dfree, Pfree, LOWER, law, cheb)
                    wb = math.sqrt(db * _phi(1.0 + db, law) / beta)
                if (di < wb and da < wb) or (di <= 0.0 and da <= 0.0):
                    ef = 0.5 * (wa * wa - wb * wb)
                    Etot += ef
                    if store:
                        out[i, O_W] = wb
                        out[i, O_PF] = ef
                        out[i, O_I] = Kf * ef
                        out[i, O_TF] = 1.0 + dfree
                    thmax = max(thmax, 1.0 + dfree)
                    wa = wb
                    Pfree = Pb
                    dfree = db
                    if db < d_cold:
                        cold = True
                    da = di
                    continue
            fk = 0.0
            dfk = 0.0
            Lc = 0.0
            s1 = np.nan
            s2 = np.nan
            Pc = 0.0
            Pf = 0.0
            Ii = 0.0
            Tc = np.nan
            Tf = np.nan
            jump = False
            glen = 0.0
            sig = 0.0  # where the material is on the segment
            fresh = False
            done = False
            for _step in range(12):
                if mode == CONTACT or mode == GRAZE:
                    # on the profile at sig: a contact where admissible
                    d_here = da + Dl * sig
                    thc = 1.0
                    if paper:
                        tcv = t0
                        admissible = Dl >= 0.0 or d_here + t0 * Dl >= 0.0
                    else:
                        thc = _contact_theta(i, Dl, t0, Kc, law, seg)
                        # (a runaway segment: its contact would be hotter than θ_hi, i.e.
                        # relax faster than at θ_hi; it exists only where it has no length)
                        tcv = t0 * _phi(thc if thc < np.inf else law[4], law)
                        admissible = Dl >= 0.0 or d_here + tcv * Dl >= 0.0
                        if admissible and thc == np.inf:
                            return 0.0, 0.0, 0.0, 0.0, np.nan, ST_NO_TEMPERATURE, i, 0, 0
                    if not admissible:
                        # it leaves the profile where it stands (dw/dz0 = 1 there)
                        wsep = d_here
                        kap_new = np.nan
                        mode = START
                        continue
                    se = 1.0 if (Dl >= 0.0 or di + tcv * Dl >= 0.0) else (da + tcv * Dl) / (-Dl)
                    if se < sig:
                        se = sig
                    if paper:
                        fki, dfki, tha, thb, tmx, okp = _paper_part(da, Dl, sig, se, t0, Kc[i],
                                                                    law)
                        if not okp:
                            return 0.0, 0.0, 0.0, 0.0, np.nan, ST_NO_TEMPERATURE, i, 0, 0
                        Pc += Dl * fki
                        Ii += Kc[i] * Dl * fki
                        th_end = thb
                    else:
                        ra = d_here + tcv * Dl
                        rb = da + Dl * se + tcv * Dl
                        fki = 0.5 * (ra + rb) * (se - sig)
                        dfki = se - sig  # (at a separation ρ vanishes: the same)
                        Pc += Dl * Dl * tcv * (se - sig)
                        Ii += (thc - 1.0) * (se - sig)
                        tmx = thc
                        th_end = thc
                    fk += fki
                    dfk += dfki
                    Lc += se - sig
                    if not (s1 == s1):
                        s1 = sig
                    s2 = se
                    Tc = tmx if not (Tc == Tc) else max(Tc, tmx)
                    if se >= 1.0:
                        mode = CONTACT
                        wa = di
                        th_side = th_end
                        done = True
                        break
                    # separation at se: w_s = |Δ| t_c; the contact side at θc (paper: 1)
                    sig = se
                    wsep = -Dl * tcv
                    th_side = thc
                    kap_new = -1.0 / Dl
                    mode = START
                    continue
                if mode == START:
                    # a free part starts at sig with deflection wsep, contact side th_side
                    u = beta * wsep * wsep
                    if u < d_cold:
                        dn = u
                        brn = LOWER
                        jmp = False
                    else:
                        dn, brn, jmp = start_root(u, th_side - 1.0, law)
                        if not (dn == dn):
                            # free material here would be hotter than θ_hi: it cannot leave
                            # the profile (with the paper power or a free conductance below
                            # the contact's); it grazes
                            dn = np.inf
                    if jmp:
                        jump = True
                        njump += 1
                    graze = False
                    if Dl < 0.0 and wsep > 0.0:
                        ths, ws_, Ps_, bs_ = _gap_minimum(i, Dl, t0, Kf, law, cheb, seg)
                        graze = dn == np.inf or (1.0 + dn > ths * (1.0 + 1e-12)
                                                 and wsep > ws_ * (1.0 + 1e-12))
                    if graze:
                        # ride the profile at zero force down to w* (or the segment's end),
                        # where free material at the temperature of the grazing is admissible;
                        # where the grazing would need φ(θ) = w/(|Δ| t0) below the smallest
                        # φ on the falling range first (θ* beyond it) the state does not exist
                        w_hi = -Dl * t0 * _phi(law[LW_THTOP], law)
                        wend = ws_
                        beyond = wend < w_hi
                        if beyond:
                            wend = w_hi
                        se = sig + (wsep - wend) / (-Dl)
                        if beyond and se < 1.0:
                            return 0.0, 0.0, 0.0, 0.0, np.nan, ST_NO_TEMPERATURE, i, 0, 0
                        to_end = se >= 1.0
                        if to_end:
                            se = 1.0
                            wend = di
                        gi, thg = _graze_integral(wsep, wend, Dl, t0, law)
                        Ii += gi
                        Pf += 0.5 * (wsep * wsep - wend * wend)
                        Tf = thg if not (Tf == Tf) else max(Tf, thg)
                        glen += se - sig
                        ngraze += 1
                        sig = se
                        th_side = thg
                        if to_end:
                            mode = GRAZE
                            wa = di
                            done = True
                            break
                        wsep = wend
                        kap_new = -1.0 / Dl
                        continue
                    mode = FREE
                    fresh = True
                    wa = wsep
                    dfree = dn
                    br = brn
                    cold = dn < d_cold
                    Pfree = 0.0 if cold else psi(dn, law, cheb)
                    if kap_new == kap_new:
                        kap = kap_new
                    else:
                        hw = wa / (t0 * _phi(1.0 + dn, law))
                        kap = 1.0 / hw if hw > 0.0 else 0.0
                    continue
                # ---- FREE from sig with (wa, dfree, Pfree, br, kap)
                if wa < TINY:
                    wa = 0.0
                    dfree = 0.0
                    cold = True
                Tf = 1.0 + dfree if not (Tf == Tf) else max(Tf, 1.0 + dfree)
                rest = 1.0 - sig
                d_here = da + Dl * sig
                drop = False
                se = 1.0
                if cold:
                    ex = math.exp(-x0 * rest) if sig > 0.0 else e0
                    wb = wa * ex
                    db = dfree * ex * ex
                    Pb = 0.0
                else:
                    Pb = Pfree - 2.0 * rest / t0
                    if br == UPPER and Pb < law[LW_PSI_F2]:
                        drop = True
                        se = sig + 0.5 * t0 * (Pfree - law[LW_PSI_F2])
                        Pb = law[LW_PSI_F2]
                        db = law[LW_DF2]
                    else:
                        db = clock_root(Pb, dfree, Pfree, br, law, cheb)
                    ub, _, _ = _u_and_slope(db, law)
                    wb = math.sqrt(ub / beta)
                dend = da + Dl * se
                # a touchdown in (sig, se]: the gap at the piece's end, or at its minimum
                touch = False
                hi_s = se
                d_hi = db
                if fresh:
                    touch = False
                elif wa == 0.0:
                    touch = dend > 0.0
                elif (dend < wb and d_here < wb) or (dend <= 0.0 and d_here <= 0.0):
                    touch = False  # the profile stays below the free curve's lowest point
                elif dend >= wb and dend > 0.0:
                    touch = True
                elif Dl < 0.0:
                    ths, ws_, Ps_, bs_ = _gap_minimum(i, Dl, t0, Kf, law, cheb, seg)
                    if bs_ == br and wa > ws_ * (1.0 + 1e-12) and wb < ws_:
                        if cold:
                            sst = sig + t0 * math.log(wa / ws_)
                        else:
                            sst = sig + 0.5 * t0 * (Pfree - Ps_)
                        if sst < se and ws_ - (da + Dl * sst) <= 0.0:
                            touch = True
                            hi_s = sst
                            d_hi = ths - 1.0
                if touch:
                    if wa == 0.0:
                        s_1 = sig + (-d_here / Dl if Dl > 0.0 else 0.0)
                        d1 = 0.0
                    elif cold:
                        st1, _ = _touchdown(wa, d_here, Dl, x0, hi_s - sig)
                        s_1 = sig + st1
                        d1 = dfree * math.exp(-2.0 * x0 * st1)
                    else:
                        s_1, d1 = _touchdown_hot(dfree, Pfree, br, sig, hi_s, d_hi, da, Dl, t0,
                                                 beta, law, cheb)
                    w1 = da + Dl * s_1
                    Pf += 0.5 * (wa * wa - w1 * w1)
                    Ii += Kf * 0.5 * (wa * wa - w1 * w1)
                    # the touchdown point moves along z0: dσ1/dz0 = (κ h1 - 1)/(h1 + Δ)
                    h1 = w1 / (t0 * _phi(1.0 + d1, law)) if w1 > 0.0 else 0.0
                    ds1 = (kap * h1 - 1.0) / (h1 + Dl) if h1 + Dl != 0.0 else 0.0
                    if paper:
                        _, phq, _ = _paper_theta(w1, Dl, t0, Kc[i], law, 1.0)
                        rho1 = w1 + t0 * phq * Dl
                        adm = Dl >= 0.0 or w1 + t0 * Dl >= 0.0
                    else:
                        thc = _contact_theta(i, Dl, t0, Kc, law, seg)
                        rho1 = w1 + (t0 * _phi(thc, law) if thc < np.inf else 0.0) * Dl
                        adm = Dl >= 0.0 or rho1 >= 0.0
                    if adm:
                        dfk -= rho1 * ds1  # the contact part's moving entry
                    th_side = 1.0 + d1
                    sig = s_1
                    mode = GRAZE  # on the profile: the contact test decides
                    continue
                Pf += 0.5 * (wa * wa - wb * wb)
                Ii += Kf * 0.5 * (wa * wa - wb * wb)
                wa = wb
                dfree = db
                Pfree = Pb
                if drop:
                    # the upper branch ends at its fold: drop to the lower root, same w
                    sig = se
                    dfree = law[LW_DL2]
                    Pfree = law[LW_PSI_L2]
                    br = LOWER
                    continue
                if not cold and db < d_cold:
                    cold = True
                done = True
                break
            if not done:
                return 0.0, 0.0, 0.0, 0.0, np.nan, ST_MAXIT, i, 0, 0
            F += fk
            dF += dfk
            Fx += fk * slope[i]
            Etot += Pf
            if Tc == Tc:
                thmax = max(thmax, Tc)
            if Tf == Tf:
                thmax = max(thmax, Tf)
            if store:
                out[i, O_W] = wa
                out[i, O_FK] = fk
                out[i, O_L] = Lc
                out[i, O_S1] = s1
                out[i, O_S2] = s2
                out[i, O_PC] = Pc
                out[i, O_PF] = Pf
                out[i, O_I] = Ii
                out[i, O_TC] = Tc
                out[i, O_TF] = Tf
                out[i, O_C] = 1.0 if mode == CONTACT else 0.0
                out[i, O_J] = 1.0 if jump else 0.0
                out[i, O_G] = glen
            da = di
    st = ST_OK if mode == CONTACT else ST_MAXIT
    return k * F, k * dF, k * Fx, Etot, thmax, st, -1 if st == ST_OK else m, njump, ngraze


@njit(cache=True, nogil=True)
def _touchdown_hot(d0, P0, br, sig, s_hi, d_hi, da, Dl, t0, beta, law, cheb):
    """First zero of the gap on ``(sig, s_hi]`` for a heated free part (δ ``d0`` and clock
    ``P0`` at ``sig``; ``d_hi`` its δ at ``s_hi``, where the gap is ``<= 0``). The gap falls
    on the bracket, and σ and w are explicit in ``y = ln δ``, so a bracketed Newton iteration
    in ``y`` converges to the only zero. Returns ``(σ1, δ1)``."""
    yhi = math.log(d0)
    ylo = math.log(d_hi)
    y = ylo
    for _ in range(ROOT_MAXIT):
        d = math.exp(y)
        u, du, ph = _u_and_slope(d, law)
        w = math.sqrt(u / beta)
        s = sig + 0.5 * t0 * (P0 - y - zeta(d, law, cheb))
        g = w - (da + Dl * s)
        if g <= 0.0:
            ylo = y
        else:
            yhi = y
        # dg/dy = (u'/2)(w/φ + Δ t0), u' = (du/d ln δ)/δ
        dg = 0.5 * (du / d) * (w / ph + Dl * t0)
        nxt = y - g / dg if dg != 0.0 else np.nan
        if not (nxt > ylo and nxt < yhi):
            nxt = 0.5 * (ylo + yhi)
        conv = abs(nxt - y) <= 4.0 * EPS * max(1.0, abs(y))
        y = nxt
        if conv or yhi - ylo <= 4.0 * EPS * max(1.0, abs(y)):
            break
    d = math.exp(y)
    s = sig + 0.5 * t0 * (P0 - y - zeta(d, law, cheb))
    return min(max(s, sig), s_hi), d


# --------------------------------------------------------------------------------------
# force control
# --------------------------------------------------------------------------------------

#: before the search has an upper bound a step may at most multiply the contact depth
#: ``z0 + max z`` by this (heating softens; the first pass can carry far less than the target)
DEPTH_GROWTH = 2.0


@njit(cache=True, nogil=True)
def solve_force_pointwise(z, slope, m, k, t0, Kc, Kf, paper, law, cheb, seg, FN, z0_start,
                          rtol, maxit, out):
    """Force control of a thermal state: ``z0`` with ``Σ f = FN``, from ``z0_start``.

    ``Σ f(z0)`` and its exact slope come from :func:`pointwise_pass`; the step is the
    continuum scheme's local power law (:func:`mdrflash.kernels_continuum._next_z0_power`),
    safeguarded by the bracket. A pass with a contact on a runaway segment bounds the search
    from above; where the bracket closes on such a bound the target has no state
    (``ST_NO_TEMPERATURE``, the runaway segment in ``bad``). Where it closes to rounding
    between two states without meeting the force (a jump of ``Σ f``) the nearer side is
    returned with ``ST_THERMAL_JUMP``; a state with ``dF/dz0 < 0`` is returned with
    ``ST_UNSTABLE``. A final storing pass fills ``out``.
    Returns ``(z0, F, dF, Fx, E_free, θ_max, passes, status, bad, n_jumps, n_grazes)``.
    """
    lo = -z[m]
    zc = lo
    Flo = 0.0
    hi = np.inf
    Fhi = np.inf
    z0 = z0_start
    tol = rtol * FN
    span = z[m] - np.min(z)
    grow = 1e-6 * span
    step1 = np.inf
    step2 = np.inf
    passes = 0
    status = ST_MAXIT
    bad_fail = -1  # the segment of the last pass without a state
    while passes < maxit:
        F, dF, Fx, Et, thm, st, bad, nj, ng = pointwise_pass(z, slope, z0, m, k, t0, Kc, Kf,
                                                            paper, law, cheb, seg, out, False)
        passes += 1
        if st != ST_OK:
            bad_fail = bad
        if st == ST_OK:
            if abs(F - FN) <= tol:
                status = ST_OK
                break
            if F < FN:
                lo = z0
                Flo = F
            else:
                hi = z0
                Fhi = F
        else:
            if z0 <= lo:
                status = st
                break
            hi = z0
            Fhi = np.inf
        if hi < np.inf and hi - lo <= 4.0 * EPS * max(abs(lo), abs(hi)):
            if Fhi == np.inf:
                # beyond lo no state exists (a runaway): the target force has none
                z0 = lo
                status = ST_NO_TEMPERATURE
            else:
                z0 = lo if FN - Flo < Fhi - FN else hi
                status = ST_THERMAL_JUMP
            break
        if st == ST_OK:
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
        step1 = np.inf if capped else abs(znew - z0)
        z0 = znew
    F, dF, Fx, Et, thm, st, bad, nj, ng = pointwise_pass(z, slope, z0, m, k, t0, Kc, Kf, paper,
                                                        law, cheb, seg, out, True)
    passes += 1
    if st != ST_OK:
        status = st
    elif status == ST_OK and dF < 0.0:
        status = ST_UNSTABLE
    if status != ST_OK and bad < 0:
        bad = bad_fail
    return z0, F, dF, Fx, Et, thm, passes, status, bad, nj, ng


@njit(cache=True, nogil=True)
def pointwise_rows(Z, slopes, ms, k, t0, Kc, Kf, paper, law, cheb, FN, rtol_start, rtol, maxit,
                   OUT, res):
    """Coupled rows with pointwise temperatures in one compiled call: per row the
    isothermal state (:func:`mdrflash.kernels_continuum.solve_force` to ``rtol_start``, only
    the start) and :func:`solve_force_pointwise` from its indentation. ``Kc`` (rows, n) the
    contact couplings; ``OUT[r]`` the per-site outputs; ``res[r] = (z0, F, dF, Fx, E_free,
    θ_max, passes, status, bad, n_jumps, n_grazes)``."""
    n = Z.shape[1]
    seg = np.empty((n, NSEG))
    for r in range(Z.shape[0]):
        z = Z[r]
        m = ms[r]
        seg[:, :] = np.nan
        z0, _, _, p0, _ = solve_force(z, slopes[r], m, t0, k, FN[r], rtol_start, maxit)
        (z0, F, dF, Fx, Et, thm, passes, st, bad, nj, ng) = solve_force_pointwise(
            z, slopes[r], m, k, t0, Kc[r], Kf, paper, law, cheb, seg, FN[r], z0, rtol, maxit,
            OUT[r])
        res[r, 0] = z0
        res[r, 1] = F
        res[r, 2] = dF
        res[r, 3] = Fx
        res[r, 4] = Et
        res[r, 5] = thm
        res[r, 6] = passes + p0
        res[r, 7] = st
        res[r, 8] = bad
        res[r, 9] = nj
        res[r, 10] = ng
