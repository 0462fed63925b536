"""Compiled (numba) kernel of the moving disk's surface temperature: the peak of a contact at Pe.

The field of one "flat punch" of heat, the flux ``1/sqrt(1 - ρ²)`` on the unit disk
(``ρ = r/a``), on the surface of a half-space streaming at ``Pe`` along ``+x``, at a point
``p = (ξ, η)`` of the surface (lengths in units of the punch radius). With the moving point
source's surface field ``exp(-Pe (R - X))/(2π λ R)`` (Rosenthal; ``X`` the point's distance
downstream of the source, ``R`` their distance; lengths in units of ``a``, ``Pe = v0 a/(2κ)``)
and polar coordinates ``(ρ, θ)`` about ``p`` (source at ``p + ρ e_θ``, so ``R - X = ρ(1 + cos θ)``),
the temperature in units of ``c/(2λ)`` for the flux ``(c/π)/sqrt(a² - r²)`` is

``U(p, Pe) = (1/π²) ∫_0^{2π} dθ ∫_chord w(ρ) exp(-Pe ρ (1 + cos θ)) dρ``,
``w = 1/sqrt(1 - |p + ρ e_θ|²) = 1/sqrt((ρ+ - ρ)(ρ - ρ-))``,

``ρ± = -s ± sqrt(s² + 1 - |p|²)``, ``s = p·e_θ``. The static part (``Pe = 0``) is closed form
(1 on the punch, ``(2/π) arcsin(1/|p|)`` outside); this kernel returns the *dynamic* part
``V = U(Pe) - U(0)``, whose integrand ``w (exp(-Pe ρ(1 + cos θ)) - 1)`` is bounded apart from
the chord's integrable end singularities. ``ρ = m + d sin σ`` (``m = -s``, ``d = sqrt(s² + 1 -
|p|²)``) takes them out (``w dρ = dσ``); σ runs from the chord's first point (``ρ = 0`` inside
the punch, ``ρ-`` outside) to ``π/2`` on geometrically graded Gauss panels (the exponential
has a layer of width ``1/(Pe (1 + cos θ))`` at ``ρ = 0``). θ: inside the punch the trapezoidal
rule over the whole turn (periodic, smooth); outside, Gauss-Legendre in ``φ`` over the
directions that meet the punch, ``θ = θc + θm sin φ``.

Used to build the table of :func:`mdrflash.conduction.build_peclet_peak_table`; the tests check
it against the exact Fourier form of the disk mean (:func:`mdrflash.conduction.step_mean_temperature`).
"""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, nogil=True)
def _chord(xi, eta, ct, st, pe, sg, sw):
    """``∫_chord w (exp(-Pe ρ(1 + cos θ)) - 1) dρ`` along direction ``(ct, st)`` from ``(ξ, η)``."""
    s = xi * ct + eta * st
    q = 1.0 - xi * xi - eta * eta
    disc = s * s + q
    if disc <= 0.0:
        return 0.0
    d = math.sqrt(disc)
    m = -s
    if q > 0.0:
        # inside: the chord starts at ρ = 0
        x0 = s / d
        if x0 > 1.0:
            x0 = 1.0
        elif x0 < -1.0:
            x0 = -1.0
        s0 = math.asin(x0)
    else:
        if m + d <= 0.0:
            return 0.0
        s0 = -0.5 * math.pi
    alpha = pe * (1.0 + ct)
    span = 0.5 * math.pi - s0
    acc = 0.0
    for k in range(sg.size):
        sig = s0 + span * sg[k]
        rho = m + d * math.sin(sig)
        if rho < 0.0:
            rho = 0.0
        acc += sw[k] * (math.exp(-alpha * rho) - 1.0)
    return acc * span


@njit(cache=True, nogil=True)
def punch_dynamic(xi, eta, pe, n_theta, sg, sw, pg, pw):
    """Dynamic surface temperature ``V(ξ, η; Pe)`` of the unit punch (module docstring).

    ``sg, sw``: nodes in [0, 1] and weights of the graded σ rule; ``pg, pw``: Gauss-Legendre
    nodes and weights on [-1, 1] for the directions outside the punch; ``n_theta`` trapezoid
    points of the turn inside it.
    """
    if pe <= 0.0:
        return 0.0
    r2 = xi * xi + eta * eta
    if abs(r2 - 1.0) < 1e-9:
        # on the rim: the rule of the points outside (the trapezoid's integrand has kinks at
        # the tangent directions there)
        r = math.sqrt(r2)
        xi /= r
        eta /= r
        r2 = 1.0
    acc = 0.0
    if r2 < 1.0:
        h = 2.0 * math.pi / n_theta
        for j in range(n_theta):
            th = j * h
            acc += _chord(xi, eta, math.cos(th), math.sin(th), pe, sg, sw)
        acc *= h
    else:
        r = math.sqrt(r2)
        tc = math.atan2(-eta, -xi)  # towards the punch's centre
        tm = math.asin(min(1.0, 1.0 / r))
        for j in range(pg.size):
            phi = 0.5 * math.pi * pg[j]
            th = tc + tm * math.sin(phi)
            jac = tm * math.cos(phi) * 0.5 * math.pi * pw[j]
            acc += jac * _chord(xi, eta, math.cos(th), math.sin(th), pe, sg, sw)
    return acc / (math.pi * math.pi)


@njit(cache=True, parallel=True)
def punch_dynamic_grid(xi, eta, pe, n_theta, sg, sw, pg, pw):
    """:func:`punch_dynamic` at points ``(xi[i], eta[i])`` for every ``pe[j]``: shape ``(pe.size, xi.size)``."""
    out = np.empty((pe.size, xi.size))
    total = pe.size * xi.size
    for t in prange(total):
        j = t // xi.size
        i = t - j * xi.size
        out[j, i] = punch_dynamic(xi[i], eta[i], pe[j], n_theta, sg, sw, pg, pw)
    return out


def sigma_rule(n_panels=7, ratio=0.25, order=8):
    """Nodes in [0, 1] and weights, Gauss-Legendre panels graded geometrically towards 0."""
    edges = np.concatenate([[0.0], ratio ** np.arange(n_panels - 1, -1, -1)])
    g, w = np.polynomial.legendre.leggauss(order)
    lo, hi = edges[:-1, None], edges[1:, None]
    return (0.5 * (hi - lo) * (g + 1.0) + lo).ravel(), (0.5 * (hi - lo) * w).ravel()


# --------------------------------------------------------------------------------------------
# the table of V in polar coordinates about the punch's centre, and a contact's field from it
# --------------------------------------------------------------------------------------------
# Nodes: radius ρ (units of the punch radius) uniform on [0, rho_inner] with n_inner intervals,
# then logarithmic up to rho_outer with n_outer intervals (linear between nodes; beyond
# rho_outer V ∝ 1/ρ); angle φ from the downstream direction (0) to upstream (π), n_phi
# intervals, cubic Lagrange (V is even in φ); ln P uniform from ln P_min with step dlnp, cubic
# Lagrange, V ∝ P below P_min.


@njit(cache=True, nogil=True, inline="always")
def _lagrange4(t):
    """Weights of the cubic through nodes -1, 0, 1, 2 at ``0 <= t <= 1``."""
    return (-t * (t - 1.0) * (t - 2.0) / 6.0, (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0, (t + 1.0) * t * (t - 1.0) / 6.0)


@njit(cache=True, nogil=True)
def table_dynamic(rho, phi, pe, rho_nodes, n_phi, lnp0, dlnp, dyn):
    """``V(ρ, φ, P)`` from the table ``dyn[P, ρ, φ]`` (see above); ``0 <= φ <= π``."""
    if pe <= 0.0:
        return 0.0
    nr = rho_nodes.size
    scale = 1.0
    if rho >= rho_nodes[nr - 1]:
        scale = rho_nodes[nr - 1] / rho
        rho = rho_nodes[nr - 1]
    # ρ interval by bisection (the nodes are not uniform beyond rho_inner)
    lo = 0
    hi = nr - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if rho_nodes[mid] <= rho:
            lo = mid
        else:
            hi = mid
    fr = (rho - rho_nodes[lo]) / (rho_nodes[hi] - rho_nodes[lo])
    # φ: cubic, reflected at 0 and π
    u = phi / math.pi * n_phi
    k = int(u)
    if k > n_phi - 1:
        k = n_phi - 1
    tphi = u - k
    wphi = _lagrange4(tphi)
    # ln P: cubic on four nodes inside the table
    npn = dyn.shape[0]
    below = 1.0
    if pe < math.exp(lnp0):
        below = pe / math.exp(lnp0)
        v = 0.0
    else:
        v = (math.log(pe) - lnp0) / dlnp
    j = int(v)
    if j > npn - 2:
        j = npn - 2
    j0 = j - 1
    if j0 < 0:
        j0 = 0
    if j0 > npn - 4:
        j0 = npn - 4
    tp = v - (j0 + 1)
    wp = _lagrange4(tp)
    acc = 0.0
    for a in range(4):
        jp = j0 + a
        for b in range(4):
            kk = k - 1 + b
            if kk < 0:
                kk = -kk
            elif kk > n_phi:
                kk = 2 * n_phi - kk
            val = (1.0 - fr) * dyn[jp, lo, kk] + fr * dyn[jp, hi, kk]
            acc += wp[a] * wphi[b] * val
    return acc * scale * below


@njit(cache=True, nogil=True)
def contact_field(r, phi, beta, c, pe, rho_nodes, n_phi, lnp0, dlnp, dyn):
    """``Σ_j c_j U(r/β_j, φ; Pe β_j)`` at the points ``(r[k], phi[k])`` (radius in units of the disk's)."""
    out = np.empty(r.size)
    for k in range(r.size):
        acc = 0.0
        for j in range(beta.size):
            rho = r[k] / beta[j]
            if rho <= 1.0:
                static = 1.0
            else:
                static = (2.0 / math.pi) * math.asin(1.0 / rho)
            acc += c[j] * (static + table_dynamic(rho, phi[k], pe * beta[j], rho_nodes, n_phi, lnp0, dlnp, dyn))
        out[k] = acc
    return out
