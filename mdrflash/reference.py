"""Slow, obvious plain-Python twins of the compiled kernels, for tests and benchmarks only.

Written independently of :mod:`mdrflash.kernels` from :doc:`/model/chain`, :doc:`/model/temperature`: plain lists, one site
at a time, scipy's ``brentq`` for every scalar root in the thermal twin. Same conventions:
``d_i = z_i + z0``; material moves from site ``i+1`` to ``i``; ``w_i^free = e_i w_{i+1}``;
contact iff ``d_i > 0`` and ``d_i >= w_i^free``; trapezoidal force term.
The continuum scheme of §8 has its own twin, :mod:`mdrflash.reference_continuum`.
"""

import math

from scipy.optimize import brentq


def steady_state(z, z0, e, tdt, k):
    """Exact steady pass at fixed ``z0`` and uniform τ (``e = exp(-dt/τ)``, ``tdt = τ/dt``).

    Returns ``(w, f, contact, slope_w)`` as lists; ``slope_w = dw/dz0``.
    """
    n = len(z)
    d = [zi + z0 for zi in z]
    m = max(range(n), key=lambda i: z[i])
    w = [0.0] * n
    s = [0.0] * n
    contact = [False] * n
    f = [0.0] * n
    if d[m] <= 0.0:
        return w, f, contact, s
    w[m], s[m], contact[m] = d[m], 1.0, True
    for j in range(1, n):
        i = (m - j) % n
        up = (i + 1) % n
        free = e * w[up]
        if d[i] > 0.0 and d[i] >= free:
            w[i], s[i], contact[i] = d[i], 1.0, True
        else:
            w[i], s[i] = free, e * s[up]
    for i in range(n):
        if contact[i]:
            up = (i + 1) % n
            f[i] = max(0.0, k * (0.5 * (w[i] + w[up]) + tdt * (w[i] - w[up])))
    return w, f, contact, s


def totals(z, dx, z0, e, tdt, k):
    """``(F, dF/dz0, Fx)`` of :func:`steady_state`."""
    n = len(z)
    w, f, contact, s = steady_state(z, z0, e, tdt, k)
    F = sum(f)
    dF = 0.0
    for i in range(n):
        if contact[i] and f[i] > 0.0:
            up = (i + 1) % n
            dF += k * (0.5 * (s[i] + s[up]) + tdt * (s[i] - s[up]))
    Fx = sum(f[i] * (z[i] - z[(i + 1) % n]) / dx for i in range(n))
    return F, dF, Fx


def solve_force(z, dx, e, tdt, k, FN, rtol=1e-10, maxit=200):
    """Force control, the same safeguarded Newton as the kernel, written plainly.

    Returns ``(z0, F, Fx, passes)``.
    """
    n = len(z)
    lo = -max(z)
    Flo = 0.0
    hi = max(e * z[(i + 1) % n] - z[i] for i in range(n)) / (1.0 - e)
    F, dF, Fx = totals(z, dx, hi, e, tdt, k)
    passes = 1
    if F <= FN:
        z0 = max(hi, FN / (k * n) - sum(z) / n)
        F, dF, Fx = totals(z, dx, z0, e, tdt, k)
        passes += 1
        if abs(F - FN) <= rtol * FN:
            return z0, F, Fx, passes
        while F < FN:
            lo, Flo = z0, F
            z0 = z0 + 2.0 * (z0 + max(z)) + 1e-300
            F, dF, Fx = totals(z, dx, z0, e, tdt, k)
            passes += 1
        hi = z0
    Fhi, z0 = F, hi
    steps = [float("inf"), float("inf")]
    while passes < maxit:
        newton = z0 - (F - FN) / dF if dF > 0 else float("nan")
        if lo < newton < hi and abs(newton - z0) <= 0.5 * steps[-2]:
            cand = newton
        else:
            cand = 0.5 * (lo + hi)
        steps.append(abs(cand - z0))
        z0 = cand
        F, dF, Fx = totals(z, dx, z0, e, tdt, k)
        passes += 1
        if abs(F - FN) <= rtol * FN:
            break
        if F < FN:
            lo, Flo = z0, F
        else:
            hi, Fhi = z0, F
        if hi - lo <= 4 * 2.220446049250313e-16 * max(abs(lo), abs(hi)):
            z0 = lo if FN - Flo < Fhi - FN else hi
            F, dF, Fx = totals(z, dx, z0, e, tdt, k)
            passes += 1
            break
    return z0, F, Fx, passes


# --------------------------------------------------------------------------------------
# thermal twin
# --------------------------------------------------------------------------------------

def _phi(theta, U):
    return theta * math.exp(U * (1.0 / theta - 1.0))


def site_temperature(d, u, x0, U, cth, k, dt, paper):
    """Self-consistent ``(θ, contact)`` of one site with brentq, per :doc:`/model/temperature`.

    ``cth = 1/(2 λ* dx T0)``. The branch with the site's contact status at θ = 1 is tried
    first; returns ``(None, None)`` when neither branch is self-consistent.
    """
    def p_contact(th):
        tau_dt = _phi(th, U) / x0
        rate_dt = d - u
        elastic = k * (d * d - u * u) / (2 * dt) if paper else 0.0
        return elastic + k * tau_dt * rate_dt * rate_dt / dt

    def p_free(th):
        return k * u * u * (1 - math.exp(-2 * x0 / _phi(th, U))) / (2 * dt)

    def root(p):
        g = lambda th: th - 1.0 - cth * p(th)  # noqa: E731
        lo, hi = 0.05, min(U, 100.0) if U > 1 else 100.0
        if g(lo) > 0 or g(hi) < 0:
            return None
        return brentq(g, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=500)

    def status(th):
        return d > 0 and d >= u * math.exp(-x0 / _phi(th, U))

    first = status(1.0)
    for contact in (first, not first):
        th = root(p_contact if contact else p_free)
        if th is not None and status(th) == contact:
            return th, contact
    return None, None


def thermal_state(z, dx, z0, x0, U, cth, k, dt, paper):
    """Self-consistent steady pass at fixed ``z0``: ``(w, f, contact, theta)`` lists.

    Raises RuntimeError where a site has no self-consistent state.
    """
    n = len(z)
    d = [zi + z0 for zi in z]
    m = max(range(n), key=lambda i: z[i])
    w = [0.0] * n
    th = [1.0] * n
    contact = [False] * n
    f = [0.0] * n
    if d[m] <= 0.0:
        return w, f, contact, th
    w[m], contact[m] = d[m], True
    order = [(m - j) % n for j in range(1, n)] + [m]
    for i in order:
        up = (i + 1) % n
        if i == m:
            t, c = site_temperature(d[m], w[up], x0, U, cth, k, dt, paper)
            if not c:
                raise RuntimeError("max site must be in contact")
        else:
            t, c = site_temperature(d[i], w[up], x0, U, cth, k, dt, paper)
        if t is None:
            raise RuntimeError(f"site {i} has no self-consistent state")
        th[i], contact[i] = t, c
        if c:
            w[i] = d[i]
        else:
            w[i] = w[up] * math.exp(-x0 / _phi(t, U))
    for i in range(n):
        if contact[i]:
            up = (i + 1) % n
            tdt = _phi(th[i], U) / x0
            f[i] = max(0.0, k * (0.5 * (w[i] + w[up]) + tdt * (w[i] - w[up])))
    return w, f, contact, th


def solve_force_thermal(z, dx, x0, U, cth, k, dt, paper, FN, z0_lo, z0_hi, xtol=1e-22):
    """Force control of the thermal twin with brentq on ``z0`` in ``[z0_lo, z0_hi]``.

    Returns ``(z0, w, f, contact, theta)``.
    """
    def resid(z0):
        return sum(thermal_state(z, dx, z0, x0, U, cth, k, dt, paper)[1]) - FN

    z0 = brentq(resid, z0_lo, z0_hi, xtol=xtol, rtol=4 * 2.220446049250313e-16, maxiter=500)
    return (z0,) + tuple(thermal_state(z, dx, z0, x0, U, cth, k, dt, paper))
