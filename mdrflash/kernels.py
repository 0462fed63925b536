"""Compiled (numba) kernels of the steady Kelvin MDR chain. float64 arrays and scalars only.

Conventions
-----------
The model: :doc:`/model/chain`, :doc:`/model/temperature`.

* Sites ``i = 0..n-1``, periodic. Material moves from site ``i+1`` to site ``i`` in one step
  ``dt = dx/v0``; "upstream" of ``i`` is ``i+1``.
* ``d_i = z_i + z0`` is the indentation of the rigid profile, ``w_i >= 0`` the elastomer
  deflection. Free relaxation ``w_i^free = emx_i w_{i+1}`` with ``emx_i = exp(-dt/τ_i)``.
  Site ``i`` is in contact iff ``d_i > 0`` and ``d_i >= w_i^free``; then ``w_i = d_i``.
* Site force in contact ``f_i = k[(w_i + w_{i+1})/2 + (τ_i/dt)(w_i - w_{i+1})]`` (trapezoidal
  elastic term, ``trap = 1``; the paper-literal ``k w_i`` with ``trap = 0``), clipped at 0.
* The site of largest ``z`` (index ``m``) is in contact whenever anything is, so one pass from
  ``m`` towards decreasing ``i`` (wrapping) is the exact steady state.
* ``slope_i = (z_i - z_{i+1})/dx``; tangential force ``F_x = Σ f_i slope_i``.

Status codes returned by the drivers are the values of :class:`mdrflash.status.Status`, as
plain ints (``ST_*`` below): converged, target inside a force jump (residual reported),
iteration limit, a site with no self-consistent contact state, no positive self-consistent
temperature, target inside a window of indentations with no self-consistent thermal state
(the thermal form of a force jump; the nearest self-consistent state is returned with its
residual).

The plain-Python twins used by the tests are in :mod:`mdrflash.reference`.
"""

import math

import numpy as np
from numba import njit

from .status import Status

# plain ints (compile-time constants of the kernels; the drivers return them in int tuples)
ST_OK = int(Status.CONVERGED)
ST_JUMP = int(Status.FORCE_JUMP)
ST_MAXIT = int(Status.ITERATION_LIMIT)
ST_INCONSISTENT = int(Status.INCONSISTENT_CONTACT)
ST_NO_TEMPERATURE = int(Status.NO_TEMPERATURE)
ST_THERMAL_JUMP = int(Status.THERMAL_FORCE_JUMP)

# Free deflections below TINY [m] are flushed to zero: far downstream of a contact the
# relaxation underflows into subnormal numbers, whose arithmetic is ~100x slower. The change
# is below 1e-200 m, i.e. nothing at any physical scale.
TINY = 1e-200


@njit(cache=True, nogil=True, inline="always")
def _contact_force(di, wu, su, ti, k, trap):
    """Force of a contact site and its derivative along the pass (``su = dw_{i+1}/dz0``)."""
    fi = k * (0.5 * (di + wu) * trap + (1.0 - trap) * di + ti * (di - wu))
    dfi = k * (0.5 * (1.0 + su) * trap + (1.0 - trap) + ti * (1.0 - su))
    return fi, dfi


@njit(cache=True, nogil=True)
def ring_sums(z, slope, z0, m, e, tdt, k, trap):
    """Totals of one exact steady pass at fixed ``z0``, uniform τ, storing nothing.

    ``e = exp(-dt/τ)``, ``tdt = τ/dt``. Returns ``(F, dF/dz0, Fx, n_clipped)``. This is the
    hot loop of force control; :func:`ring_state` is the same pass keeping the site arrays.
    """
    n = z.shape[0]
    dm = z[m] + z0
    if dm <= 0.0:
        return 0.0, 0.0, 0.0, 0
    F = 0.0
    dF = 0.0
    Fx = 0.0
    nclip = 0
    wu = dm
    su = 1.0
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m
        for i in range(i0, i1, -1):
            wf = e * wu
            di = z[i] + z0
            if di >= wf and di > 0.0:
                fi, dfi = _contact_force(di, wu, su, tdt, k, trap)
                if fi < 0.0:
                    fi = 0.0
                    dfi = 0.0
                    nclip += 1
                F += fi
                dF += dfi
                Fx += fi * slope[i]
                wu = di
                su = 1.0
            else:
                wu = wf
                su = e * su
                if wu < TINY:  # flush to zero: subnormal arithmetic is ~100x slower
                    wu = 0.0
                    su = 0.0
    fi, dfi = _contact_force(dm, wu, su, tdt, k, trap)
    if fi < 0.0:
        fi = 0.0
        dfi = 0.0
        nclip += 1
    return F + fi, dF + dfi, Fx + fi * slope[m], nclip


@njit(cache=True, nogil=True)
def ring_state(z, z0, m, e, tdt, k, trap, w, f, c):
    """The pass of :func:`ring_sums`, filling deflection ``w``, force ``f``, contact ``c``."""
    n = z.shape[0]
    dm = z[m] + z0
    if dm <= 0.0:
        for i in range(n):
            w[i] = 0.0
            f[i] = 0.0
            c[i] = False
        return
    w[m] = dm
    c[m] = True
    wu = dm
    for part in range(2):
        i0 = m - 1 if part == 0 else n - 1
        i1 = -1 if part == 0 else m
        for i in range(i0, i1, -1):
            wf = e * wu
            di = z[i] + z0
            if di >= wf and di > 0.0:
                fi, _ = _contact_force(di, wu, 1.0, tdt, k, trap)
                w[i] = di
                c[i] = True
                f[i] = max(fi, 0.0)
                wu = di
            else:
                if wf < TINY:
                    wf = 0.0
                w[i] = wf
                c[i] = False
                f[i] = 0.0
                wu = wf
    fi, _ = _contact_force(dm, wu, 1.0, tdt, k, trap)
    f[m] = max(fi, 0.0)


@njit(cache=True, nogil=True)
def full_contact_threshold(z, e):
    """Smallest ``z0`` with ``d_i >= e d_{i+1}`` for all ``i`` (full contact), uniform τ."""
    n = z.shape[0]
    best = -np.inf
    for i in range(n):
        j = i + 1
        if j == n:
            j = 0
        v = e * z[j] - z[i]
        if v > best:
            best = v
    return best / (1.0 - e)


@njit(cache=True, nogil=True, inline="always")
def _next_z0(z0, F, dF, FN, lo, Flo, hi, Fhi, step2):
    """Next indentation of the safeguarded root search on ``Σ f(z0) = FN``.

    Newton (``dF`` = exact slope at fixed τ) while it stays inside the bracket ``(lo, hi)``
    and its step is at most half the step taken two iterations before (``step2``), as in
    the classic safeguarded Newton; otherwise bisection. ``hi = inf``: expand upwards.
    """
    cand = z0 - (F - FN) / dF if dF > 0.0 else np.nan
    if cand > lo and cand < hi and abs(cand - z0) <= 0.5 * step2:
        return cand
    if hi == np.inf:
        return z0 + 2.0 * (z0 - lo) + 1e-300
    return 0.5 * (lo + hi)


@njit(cache=True, nogil=True)
def solve_force(z, slope, m, e, tdt, k, trap, FN, rtol, maxit):
    """Force control at uniform τ: find ``z0`` with ``Σ f = FN``.

    Safeguarded Newton with the exact piecewise-linear slope, bracketed between no contact
    (``z0 = -max z``) and the full-contact threshold; beyond the threshold the force is linear
    (slope ``k n``) and is solved in one step.

    Returns ``(z0, F, Fx, n_clipped, passes, status)``.
    """
    n = z.shape[0]
    lo = -z[m]
    Flo = 0.0
    hi = full_contact_threshold(z, e)
    F, dF, Fx, ncl = ring_sums(z, slope, hi, m, e, tdt, k, trap)
    passes = 1
    tol = rtol * FN
    if F <= FN:
        # full contact: Σ f = k n (z0 + mean z) exactly, for either elastic term
        z0 = max(hi, FN / (k * n) - np.mean(z))
        F, dF, Fx, ncl = ring_sums(z, slope, z0, m, e, tdt, k, trap)
        passes += 1
        if abs(F - FN) <= tol:
            return z0, F, Fx, ncl, passes, ST_OK
        # rounding at the threshold: fall back to the bracketed iteration above z0
        while F < FN and passes < maxit:
            lo = z0
            Flo = F
            z0 = z0 + 2.0 * (z0 + z[m]) + 1e-300
            F, dF, Fx, ncl = ring_sums(z, slope, z0, m, e, tdt, k, trap)
            passes += 1
        hi = z0
    Fhi = F
    z0 = hi
    step1 = np.inf
    step2 = np.inf
    while passes < maxit:
        znew = _next_z0(z0, F, dF, FN, lo, Flo, hi, Fhi, step2)
        step2 = step1
        step1 = abs(znew - z0)
        z0 = znew
        F, dF, Fx, ncl = ring_sums(z, slope, z0, m, e, tdt, k, trap)
        passes += 1
        if abs(F - FN) <= tol:
            return z0, F, Fx, ncl, passes, ST_OK
        if F < FN:
            lo = z0
            Flo = F
        else:
            hi = z0
            Fhi = F
        if hi - lo <= 4.0 * 2.220446049250313e-16 * max(abs(lo), abs(hi)):
            # the target lies inside an upward jump of Σ f: return the side nearer to it
            z0 = lo if FN - Flo < Fhi - FN else hi
            F, dF, Fx, ncl = ring_sums(z, slope, z0, m, e, tdt, k, trap)
            passes += 1
            return z0, F, Fx, ncl, passes, ST_JUMP
    return z0, F, Fx, ncl, passes, ST_MAXIT


@njit(cache=True, nogil=True)
def _solve_row(z, slope, m, e, tdt, k, trap, FN, rtol, maxit, w, f, contact, row):
    """:func:`solve_force` then the storing :func:`ring_state` of one row;
    ``row = (z0, F, Fx, nclip, passes, status)``."""
    z0, F, Fx, ncl, passes, st = solve_force(z, slope, m, e, tdt, k, trap, FN, rtol, maxit)
    ring_state(z, z0, m, e, tdt, k, trap, w, f, contact)
    row[0] = z0
    row[1] = F
    row[2] = Fx
    row[3] = ncl
    row[4] = passes
    row[5] = st


@njit(cache=True, nogil=True)
def solve_force_batch(Z, slopes, ms, e, tdt, k, trap, FN, rtol, maxit, W, Fo, C, out):
    """:func:`solve_force` then :func:`ring_state` for each row of ``Z`` (one compiled call).

    ``FN`` holds one target per row; ``out[r] = (z0, F, Fx, nclip, passes, status)``.
    """
    for r in range(Z.shape[0]):
        _solve_row(Z[r], slopes[r], ms[r], e, tdt, k, trap, FN[r], rtol, maxit, W[r], Fo[r],
                   C[r], out[r])


@njit(cache=True, nogil=True, inline="always")
def _site_power(i, w, f, contact, ti, k, inv_dt, dissipated):
    """Power of site ``i`` [W] (:doc:`/model/temperature`): contact ``f (w_i - w_{i+1})/dt`` (paper) or
    ``k τ_i ((w_i - w_{i+1})/dt)²`` (dissipated); free ``k (w_{i+1}² - w_i²)/(2 dt)``.
    Same formula as :func:`mdrflash.solver.site_power`."""
    n = w.shape[0]
    wu = w[i + 1] if i + 1 < n else w[0]
    wi = w[i]
    if contact[i]:
        rate = (wi - wu) * inv_dt
        return k * ti * rate * rate if dissipated else f[i] * rate
    return k * (wu * wu - wi * wi) * (0.5 * inv_dt)


@njit(cache=True, nogil=True, inline="always")
def _phi_near1(theta, vl):
    """φ(θ) (:func:`_phi`); for |θ - 1| <= 1e-5 (almost every free site) from the series
    ``ln φ = L1 δ + L2 δ² + L3 δ³ + O(Ũ δ⁴)`` (activation: ``L1 = 1-Ũ, L2 = Ũ-1/2,
    L3 = 1/3-Ũ``) and a quartic for exp, both truncated below 1e-18 for a law scale
    (:data:`VL_FIELDS` ``scale``) <= 40, instead of a libm call."""
    d = theta - 1.0
    if abs(d) <= 1e-5 and vl[8] <= 40.0:
        L = d * (vl[5] + d * (vl[6] + d * vl[7]))
        return 1.0 + L * (1.0 + L * (0.5 + L * (1.0 / 6.0 + L * (1.0 / 24.0))))
    return _phi(theta, vl)


@njit(cache=True, nogil=True)
def state_summary(z, dx, w, f, contact, theta, tau0, vl, k, dt, dissipated, temps, inv_C,
                  T0, p, tau, T):
    """Site arrays and scalar observables of a steady state, in one pass.

    Fills ``tau`` (``τ0 φ(θ)``, or ``τ0`` where ``theta`` is empty), ``p``
    (:func:`_site_power`) and, if ``temps``, ``T = T0 + p/(2 λ* dx)`` (Eq. 42;
    ``inv_C`` = 1/C with C the site conductance [W/K], ``2 λ* dx`` in the Winkler chain
    (0 for λ* = inf): one value, or one per site) — or ``T = θ T0`` for a thermal state,
    whose ``residual = max |θ T0 - T0 - p/(2 λ* dx)|/T0`` is then recomputed here from the
    final arrays. Returns ``(n_contact, rms_slope, contact_slope, dT_mean, dT_flash,
    residual)`` (NaN where undefined).
    """
    n = z.shape[0]
    thermal = theta.shape[0] == n
    per_site = inv_C.shape[0] == n
    inv_dt = 1.0 / dt  # products instead of divisions in the loop
    nc = 0
    g2 = 0.0
    g2c = 0.0
    dsum = 0.0
    dmax = -np.inf
    res = 0.0
    for i in range(n):
        ip = i + 1 if i + 1 < n else 0
        ti = tau0 * _phi_near1(theta[i], vl) if thermal else tau0
        tau[i] = ti
        dz = z[ip] - z[i]
        if contact[i]:
            nc += 1
            g2c += dz * dz
        pi = _site_power(i, w, f, contact, ti, k, inv_dt, dissipated)
        p[i] = pi
        g2 += dz * dz
        if temps:
            Ti = T0 + pi * (inv_C[i] if per_site else inv_C[0])
            if thermal:
                res = max(res, abs(theta[i] * T0 - Ti))
                Ti = theta[i] * T0
            T[i] = Ti
            dsum += Ti - T0
            dmax = max(dmax, Ti - T0)
    rms = math.sqrt(g2 / n) / dx
    cs = math.sqrt(g2c / nc) / dx if nc > 0 else np.nan
    if temps:
        return nc, rms, cs, dsum / n, dmax, res / T0 if thermal else np.nan
    return nc, rms, cs, np.nan, np.nan, np.nan


@njit(cache=True, nogil=True)
def state_summary_batch(Z, dx, W, Fo, C, Theta, tau0, vl, k, dt, dissipated, temps,
                        inv_C, T0, Pw, Tau, Tt, out):
    """:func:`state_summary` for every row (one compiled call); ``Theta``/``Tt`` may have
    zero columns (isothermal / no temperatures); ``inv_C[r]`` is row r's ``inv_C`` (one
    value or one per site). ``out[r] = (n_contact, rms_slope,
    contact_slope, dT_mean, dT_flash, residual, released)``, ``released`` = the free sites'
    total power [W] (E_free of the paper scheme)."""
    for r in range(Z.shape[0]):
        _summary_row(out[r], Z[r], dx, W[r], Fo[r], C[r], Theta[r], tau0, vl, k, dt,
                     dissipated, temps, inv_C[r], T0, Pw[r], Tau[r], Tt[r])


@njit(cache=True, nogil=True)
def _summary_row(row, z, dx, w, f, contact, theta, tau0, vl, k, dt, dissipated, temps, inv_C,
                 T0, p, tau, T):
    """:func:`state_summary` of one row stored as ``row = (n_contact, rms_slope,
    contact_slope, dT_mean, dT_flash, residual, released)``."""
    nc, rms, cs, dTm, dTf, res = state_summary(z, dx, w, f, contact, theta, tau0, vl, k, dt,
                                               dissipated, temps, inv_C, T0, p, tau, T)
    rel = 0.0
    for i in range(z.shape[0]):
        if not contact[i]:
            rel += p[i]
    row[0] = nc
    row[1] = rms
    row[2] = cs
    row[3] = dTm
    row[4] = dTf
    row[5] = res
    row[6] = rel


@njit(cache=True, nogil=True)
def prepare_rows(Z, dx, slopes, ms, h):
    """One pass over the rows of a batch: ``slopes[r, i] = (z_i - z_{i+1})/dx``, ``ms[r]`` the
    first index of the largest height, ``h[r]`` the RMS height about the row's mean. Returns
    the number of heights that are not finite (the caller refuses the profile then)."""
    nr, n = Z.shape
    bad = 0
    for r in range(nr):
        row = Z[r]
        total = 0.0
        best = -np.inf
        mi = 0
        for i in range(n):
            v = row[i]
            if not (abs(v) < np.inf):
                bad += 1
            total += v
            if v > best:
                best = v
                mi = i
            j = i + 1 if i + 1 < n else 0
            slopes[r, i] = (v - row[j]) / dx
        mean = total / n
        q = 0.0
        for i in range(n):
            d = row[i] - mean
            q += d * d
        h[r] = math.sqrt(q / n)
        ms[r] = mi
    return bad


@njit(cache=True, nogil=True)
def solve_force_batch_summary(Z, slopes, ms, e, tdt, k, trap, FN, rtol, maxit, W, Fo, C, out,
                              dx, tau0, vl, dt, dissipated, temps, inv_C, T0, Pw, Tau, Tt,
                              summ):
    """:func:`solve_force_batch` with the isothermal :func:`state_summary_batch` of each row
    right after its solve (its arrays are still in cache): one compiled call per batch."""
    th0 = np.empty(0)
    for r in range(Z.shape[0]):
        _solve_row(Z[r], slopes[r], ms[r], e, tdt, k, trap, FN[r], rtol, maxit, W[r], Fo[r],
                   C[r], out[r])
        _summary_row(summ[r], Z[r], dx, W[r], Fo[r], C[r], th0, tau0, vl, k, dt, dissipated,
                     temps, inv_C, T0, Pw[r], Tau[r], Tt[r])


# --------------------------------------------------------------------------------------
# thermal coupling
# --------------------------------------------------------------------------------------
# Dimensionless temperature θ = T/T0. Viscosity factor φ(θ) = η(T)/η0 (the law ``vl``, e.g.
# θ exp(Ũ (1/θ - 1)) for the paper's activation law),
# τ = τ0 φ, x = dt/τ = x0/φ with x0 = dt/τ0. With cth = 1/(2 λ* dx T0) the site equation is
# θ - 1 = cth p(θ). Per site, with upstream deflection u and indentation d:
#   contact: p = A + k τ ((d-u)/dt)^2, A = k (d^2 - u^2)/(2 dt) (paper) or 0 (dissipated)
#            -> g_c(θ) = θ - a - b φ(θ),  a = 1 + cth A,  b = cth k (d-u)^2/(x0 dt)
#   free:    p = k u^2 (1 - exp(-2 x))/(2 dt) -> g_f(θ) = θ - 1 - c (1 - exp(-2 x0/φ)),
#            c = cth k u^2/(2 dt)
# Where τ decreases with T (activation law: θ < Ũ; WLF: everywhere above its singularity)
# both g_c and g_f increase strictly (τ decreases with T), so each branch has at
# most one root there; each is found by a bracketed, safeguarded Newton iteration — except
# on weakly heated free sites (c <= c_fast, most of them), whose free root is a series in c
# (_free_series), and where heating changes exp(-x) by less than 1e-17 (e = exp(-x0) to
# rounding), which keep the pass's serial chain free of exponentials.

THETA_MIN = 0.05   # T > 0.05 T0 (15 K at 300 K): below this no "positive" temperature is accepted
THETA_MAX = 100.0  # T < 100 T0

#: Fields of the viscosity-law tuple ``vl`` every thermal kernel takes (built by
#: :meth:`mdrflash.Material.viscosity_law_tuple`): ``ln φ(θ) = α ln θ - p1 (θ - 1)/(θ + p2)``,
#: admissible temperatures ``θ_lo < θ < θ_hi`` (``θ_lo`` above the law's singularity), the
#: series coefficients of ``ln φ`` at θ = 1 and a scale ``max |L_j|`` bounding them.
VL_FIELDS = ("alpha", "p1", "p2", "theta_lo", "theta_hi", "L1", "L2", "L3", "scale")
NEWTON_TOL = 1e-14
STEP_LIN = 1e-8    # below this Newton step, finish with the step and first-order φ, e


@njit(cache=True, nogil=True)
def warm_start(w, f, contact, tau0, k, dt, dissipated, cth, th_max, theta):
    """Temperatures ``θ = 1 + cth p`` of a state at uniform τ0 (the warm start of the
    thermal solve), clipped to ``[2 THETA_MIN, th_max]``."""
    inv_dt = 1.0 / dt
    for i in range(w.shape[0]):
        t = 1.0 + cth * _site_power(i, w, f, contact, tau0, k, inv_dt, dissipated)
        theta[i] = min(max(t, 2.0 * THETA_MIN), th_max)
    return theta


@njit(cache=True, nogil=True, inline="always")
def _phi(theta, vl):
    """Viscosity factor ``φ(θ) = η(θ T0)/η0`` of the law ``vl`` (see :data:`VL_FIELDS`):
    ``ln φ = α ln θ - p1 (θ - 1)/(θ + p2)``; the activation law (α = 1, p1 = Ũ, p2 = 0) is
    ``θ exp(-Ũ (θ - 1)/θ)``, WLF (α = 0) ``exp(-p1 (θ - 1)/(θ + p2))``."""
    # Ũ (1/θ - 1) written as -Ũ (θ - 1)/θ: θ - 1 is exact near θ = 1, so the exponent keeps
    # its relative accuracy (1/θ - 1 would carry an absolute error ε, i.e. Ũ ε in φ)
    if vl[0] == 1.0:
        return theta * math.exp(-vl[1] * (theta - 1.0) / (theta + vl[2]))
    return math.exp(-vl[1] * (theta - 1.0) / (theta + vl[2]))


@njit(cache=True, nogil=True, inline="always")
def _dphi(theta, ph, vl):
    """``dφ/dθ`` given ``ph = φ(θ)``: activation ``φ (θ - Ũ)/θ²``, WLF
    ``-φ p1 (1 + p2)/(θ + p2)²``."""
    if vl[0] == 1.0 and vl[2] == 0.0:
        return ph * (theta - vl[1]) / (theta * theta)
    q = theta + vl[2]
    return ph * (vl[0] / theta - vl[1] * (1.0 + vl[2]) / (q * q))


@njit(cache=True, nogil=True)
def _root_contact(a, b, vl, th0):
    """Root of θ - a - b φ(θ); returns ``(θ, φ(θ), ok)``; ``ok`` is False for a root
    outside the law's admissible ``(θ_lo, θ_hi)``."""
    th_lo = vl[3]
    if b == 0.0:
        return a, _phi(max(a, th_lo), vl), a > th_lo and a < vl[4]
    lo = a  # g(a) = -b φ(a) <= 0
    if a < th_lo:
        lo = th_lo
        if lo - a - b * _phi(lo, vl) > 0.0:
            return lo, _phi(lo, vl), False
    hi = np.inf
    th = th0
    if not (th > lo):
        th = lo
    for _ in range(200):
        ph = _phi(th, vl)
        g = th - a - b * ph
        if g == 0.0:
            return th, ph, th < vl[4]
        if g < 0.0:
            lo = th
        else:
            hi = th
        dph = _dphi(th, ph, vl)
        dg = 1.0 - b * dph
        nxt = th - g / dg if dg > 0.0 else np.nan
        step = nxt - th
        if abs(step) <= NEWTON_TOL * th:
            return th, ph, th < vl[4]
        if abs(step) <= STEP_LIN * th and nxt > lo and nxt < hi:
            # the Newton step leaves an error O(step²) ~ 1e-16: take it and carry φ
            # to first order instead of evaluating the exponential once more
            return nxt, ph + dph * step, nxt < vl[4]
        if not (nxt > lo and nxt < hi):
            if hi == np.inf:
                nxt = 2.0 * th if th > 0.5 else 1.0
                if nxt > vl[4]:
                    return th, ph, False
            else:
                nxt = 0.5 * (lo + hi)
        th = nxt
    return th, _phi(th, vl), False


@njit(cache=True, nogil=True)
def _root_free(cc, x0, vl, th0):
    """Root of θ - 1 - c (1 - exp(-2 x0/φ(θ))) in [1, 1 + c].

    Returns ``(θ, φ(θ), exp(-x0/φ(θ)), ok)``; ``ok`` is False also for a root above the law's
    admissible ``θ_hi`` (no admissible temperature on this branch).
    """
    if cc == 0.0:
        return 1.0, 1.0, math.exp(-x0), True
    lo = 1.0
    hi = 1.0 + cc
    th = th0
    if not (th > lo and th < hi):
        th = 0.5 * (lo + hi)
    for _ in range(200):
        ph = _phi(th, vl)
        ex = math.exp(-2.0 * x0 / ph)
        g = th - 1.0 - cc * (1.0 - ex)
        if g == 0.0:
            return th, ph, math.sqrt(ex), th < vl[4]
        if g < 0.0:
            lo = th
        else:
            hi = th
        dph = _dphi(th, ph, vl)
        q = 2.0 * x0 * dph / (ph * ph)  # d(2 x0/φ)/dθ = -q
        dg = 1.0 + cc * ex * q
        nxt = th - g / dg if dg > 0.0 else np.nan
        step = nxt - th
        if abs(step) <= NEWTON_TOL * th:
            return th, ph, math.sqrt(ex), th < vl[4]
        if abs(step) <= STEP_LIN * th and nxt > lo and nxt < hi:
            e = math.sqrt(ex)
            return nxt, ph + dph * step, e * (1.0 + 0.5 * q * step), nxt < vl[4]
        if not (nxt > lo and nxt < hi):
            nxt = 0.5 * (lo + hi)
        th = nxt
    ph = _phi(th, vl)
    return th, ph, math.exp(-x0 / ph), False


@njit(cache=True, nogil=True, inline="always")
def _site_coefficients(d, u, x0, Kcon, Kfree, paper):
    """Coefficients of a site's equations: free ``θ - 1 - c (1 - exp(-2 x0/φ))`` (with the
    free coupling: free heat meets no interface), contact ``θ - a - b φ(θ)`` (with the
    contact coupling; see the block comment above). Returns ``(c, a, b)``."""
    cc = Kfree * u * u * 0.5
    a = 1.0 + (Kcon * (d * d - u * u) * 0.5 if paper else 0.0)
    b = Kcon * (d - u) * (d - u) / x0
    return cc, a, b


@njit(cache=True, nogil=True)
def _site(d, u, th0, x0, e0, vl, Kcon, Kfree, paper):
    """Self-consistent state of one site given its upstream deflection ``u``.

    ``e0 = exp(-x0)``. Returns ``(θ, φ(θ), contact, status, e)`` with ``e = exp(-dt/τ)`` for
    a free site. The
    branch tried first is the contact state the site has at θ = 1 (continuation from the
    isothermal state); the other branch is used only when the first is not self-consistent.
    Status 3: neither branch is self-consistent; status 4: a branch has no positive root and
    the other is not self-consistent.
    """
    cc, a, b = _site_coefficients(d, u, x0, Kcon, Kfree, paper)
    if d <= 0.0:
        th, ph, e, ok = _root_free(cc, x0, vl, th0)
        return th, ph, False, (0 if ok else ST_NO_TEMPERATURE), e
    if d >= u:
        th, ph, ok = _root_contact(a, b, vl, th0)
        return th, ph, True, (0 if ok else ST_NO_TEMPERATURE), 0.0
    first = d >= u * e0
    no_root = False
    for attempt in range(2):
        contact = first if attempt == 0 else not first
        if contact:
            th, ph, ok = _root_contact(a, b, vl, th0)
            e = math.exp(-x0 / ph)
        else:
            th, ph, e, ok = _root_free(cc, x0, vl, th0)
        if ok:
            if (d >= u * e) == contact:
                return th, ph, contact, 0, e
        else:
            no_root = True
    # neither branch is self-consistent; say whether a branch lacked a positive root
    return th, ph, first, (ST_NO_TEMPERATURE if no_root else ST_INCONSISTENT), e


FREE_SERIES_K = 1e-6  # free sites with c <= K/((1+Ũ)(1 + x0(1+Ũ))) use the series


@njit(cache=True, nogil=True)
def _free_series(x0, vl):
    """Series of the free-branch root for small ``c`` (weakly heated free sites).

    With θ = 1 + δ, ``1 - 1/φ = A δ + B δ² + O(δ³)`` (``A = 1 - Ũ``,
    ``B = Ũ - 1/2 - A²/2``), so ``1 - e² = g0 + g1 δ + g2 δ²`` with ``e0 = exp(-x0)``,
    ``g0 = 1 - e0²``, ``g1 = -2 e0² x0 A``, ``g2 = -2 e0² x0 (B + x0 A²)``. Inverting
    ``δ = c (1 - e²)`` gives ``δ = a1 c + a2 c² + a3 c³`` and ``e = e0 (1 + b1 c + b2 c²)``.
    Below ``c_fast`` the dropped terms are below 1e-21 in δ and at rounding (2e-16) in
    ``e`` for x0 in [1e-3, 100], Ũ in [0, 300] (checked in the tests against an
    independent root of the expm1/log1p form; Ũ = 141 is the paper's other value). Returns ``(c_fast, a1, a2, a3, b1, b2)``.
    """
    e02 = math.exp(-2.0 * x0)
    A = vl[5]
    B = vl[6] - 0.5 * A * A
    g0 = 1.0 - e02
    g1 = -2.0 * e02 * x0 * A
    g2 = -2.0 * e02 * x0 * (B + x0 * A * A)
    a1 = g0
    a2 = g1 * g0
    a3 = g1 * a2 + g2 * g0 * g0
    b1 = x0 * A * a1
    b2 = x0 * (A * a2 + B * a1 * a1) + 0.5 * b1 * b1
    c_fast = FREE_SERIES_K / ((1.0 + vl[8]) * (1.0 + x0 * (1.0 + vl[8])))
    return c_fast, a1, a2, a3, b1, b2


@njit(cache=True, nogil=True)
def _margins(d, u, th0, x0, vl, Kcon, Kfree, paper):
    """Contact margins ``min(d, d - u e)`` of a site on each branch's own temperature.

    The contact branch is self-consistent iff its margin is ``>= 0``, the free branch iff
    its margin is ``< 0``; inside a window without a self-consistent state the contact
    margin is negative and the free margin non-negative. Both are smooth in ``z0`` between
    status changes of the upstream sites, which the window-edge search uses. NaN where a
    branch has no positive root.
    """
    cc, a, b = _site_coefficients(d, u, x0, Kcon, Kfree, paper)
    thc, phc, okc = _root_contact(a, b, vl, th0)
    thf, phf, ef, okf = _root_free(cc, x0, vl, th0)
    mc = min(d, d - u * math.exp(-x0 / phc)) if okc else np.nan
    mf = min(d, d - u * ef) if okf else np.nan
    return mc, mf


@njit(cache=True, nogil=True, inline="always")
def _contact_thermal(d, u, su, th, ph, x0, vl, cth_k_dt, paper, k, trap):
    """Force of a self-consistent contact site and its total derivative along the pass.

    ``dθ/dz0`` follows from the site equation θ - a - b φ(θ) = 0 by implicit
    differentiation (``dd/dz0 = 1``, ``du/dz0 = su``), so ``df`` includes the thermal
    feedback through τ(θ).
    """
    ti = ph / x0
    fi = k * (0.5 * (d + u) * trap + (1.0 - trap) * d + ti * (d - u))
    dph = _dphi(th, ph, vl)
    b = _site_coefficients(d, u, x0, cth_k_dt, cth_k_dt, paper)[2]
    da = cth_k_dt * (d - u * su) if paper else 0.0
    db = 2.0 * cth_k_dt * (d - u) * (1.0 - su) / x0
    den = 1.0 - b * dph
    dth = (da + db * ph) / den if den > 1e-12 else 0.0
    dfi = k * (0.5 * (1.0 + su) * trap + (1.0 - trap) + ti * (1.0 - su)
               + dph / x0 * (d - u) * dth)
    return fi, dfi


@njit(cache=True, nogil=True, inline="always")
def _store_free(i, wi, si, th, w, s, c, f, theta):
    """Store a free site (deflection, dw/dz0, θ), flushing deflections below TINY; returns
    the new upstream ``(w, dw/dz0)``."""
    if wi < TINY:
        wi = 0.0
        si = 0.0
    w[i] = wi
    s[i] = si
    c[i] = False
    f[i] = 0.0
    theta[i] = th
    return wi, si


@njit(cache=True, nogil=True)
def thermal_pass(z, slope, z0, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c,
                 probe=-1):
    """One exact steady pass at fixed ``z0`` with every site at its own temperature.

    ``cth_k_dt`` is the coupling ``k/(dt C T0)`` of a uniform site conductance ``C``: that of
    free sites always (free heat meets no interface: ``C = 2 λ_f dx``), and of contact sites
    unless ``Kc`` is not empty: then contact site ``i`` has ``Kc[i]`` (a per-site contact
    conductance: the Péclet-aware one, or the pair's λ* where it differs from the
    elastomer's λ_f). ``theta`` holds the warm start on entry and the self-consistent θ on exit; ``s`` gets
    the total derivative ``dw/dz0`` (thermal feedback included). At site ``probe`` (if
    ``>= 0``) both branch margins of :func:`_margins` are evaluated as well. Returns
    ``(F, dF/dz0, Fx, n_clipped, status, bad_site, margin_contact, margin_free)``.
    """
    n = z.shape[0]
    per_site = Kc.shape[0] == n
    F = 0.0
    dF = 0.0
    Fx = 0.0
    nclip = 0
    status = 0
    bad = -1
    mc = np.nan
    mf = np.nan
    dm = z[m] + z0
    if dm <= 0.0:
        for i in range(n):
            w[i] = 0.0
            s[i] = 0.0
            f[i] = 0.0
            c[i] = False
            theta[i] = 1.0
        return 0.0, 0.0, 0.0, 0, 0, -1, np.nan, np.nan
    w[m] = dm
    s[m] = 1.0
    c[m] = True
    wu = dm
    su = 1.0
    e0 = math.exp(-x0)
    c_fast, a1, a2, a3, b1, b2 = _free_series(x0, vl)
    kc = 0.5 * cth_k_dt  # c = kc u²: the series in powers of u²
    u2_fast = c_fast / kc if kc > 0.0 else np.inf
    ba1 = a1 * kc
    ba2 = a2 * kc * kc
    ba3 = a3 * kc * kc * kc
    be1 = e0 * b1 * kc
    be2 = e0 * b2 * kc * kc
    if kc > 0.0:
        u2_cold = min(u2_fast, 1e-17 * e0 / (abs(be1) + u2_fast * abs(be2) + 1e-300))
    else:
        u2_cold = np.inf  # no heating (λ* = inf): every free site is the isothermal one
    i = m
    for _ in range(n - 1):
        i -= 1
        if i < 0:
            i = n - 1
        di = z[i] + z0
        Ki = Kc[i] if per_site else cth_k_dt
        if i == probe:
            mc, mf = _margins(di, wu, theta[i], x0, vl, Ki, cth_k_dt, paper)
        u2 = wu * wu
        if u2 < 1e-290:
            u2 = 0.0  # below 1e-145 m: keep u² out of subnormal (slow) arithmetic
        if u2 <= u2_cold and di <= 0.0:
            # heating changes e by less than 1e-17: e = e0 to rounding, the chain is one
            # product as in the isothermal pass (θ still carries its O(c) rise)
            wu, su = _store_free(i, e0 * wu, su * (e0 + 2.0 * u2 * be1),
                                 1.0 + u2 * (ba1 + u2 * ba2), w, s, c, f, theta)
            continue
        if u2 <= u2_fast:
            # weakly heated site: the free branch's root as a series in c = K u²
            # (_free_series), no exponential on the serial chain; used when the free
            # branch is the one _site would select (d below both the cold and the heated
            # free deflection), otherwise the full site solve below decides
            e = e0 + u2 * (be1 + u2 * be2)
            wi = e * wu
            if di < wi and di < wu * e0 or di <= 0.0:
                wu, su = _store_free(i, wi, su * (e + 2.0 * u2 * (be1 + 2.0 * u2 * be2)),
                                     1.0 + u2 * (ba1 + u2 * (ba2 + u2 * ba3)), w, s, c, f,
                                     theta)
                continue
        th, ph, contact, st, e = _site(di, wu, theta[i], x0, e0, vl, Ki, cth_k_dt, paper)
        if st != 0 and status == 0:
            status = st
            bad = i
        theta[i] = th
        if contact:
            fi, dfi = _contact_thermal(di, wu, su, th, ph, x0, vl, Ki, paper, k, trap)
            if fi < 0.0:
                fi = 0.0
                dfi = 0.0
                nclip += 1
            w[i] = di
            s[i] = 1.0
            c[i] = True
            f[i] = fi
            F += fi
            dF += dfi
            Fx += fi * slope[i]
            wu = di
            su = 1.0
        else:
            # free: θ - 1 - c (1 - e²) = 0 with c = cth k u²/(2 dt), w = e u, e = exp(-x0/φ)
            q = x0 / (ph * ph) * _dphi(th, ph, vl)  # d(x0/φ)/dθ = -q
            cc = cth_k_dt * wu * wu * 0.5
            den = 1.0 + cc * e * e * 2.0 * q
            # den <= 0 only outside the monotone range of the site equation; the slope is a
            # Newton aid (the search is bracketed), so drop the feedback term there
            dth = cth_k_dt * wu * su * (1.0 - e * e) / den if den > 1e-12 else 0.0
            wu, su = _store_free(i, e * wu, e * su + wu * e * q * dth, th, w, s, c, f, theta)
    Km = Kc[m] if per_site else cth_k_dt
    _, a, b = _site_coefficients(dm, wu, x0, Km, cth_k_dt, paper)
    th, ph, ok = _root_contact(a, b, vl, theta[m])
    if not ok and status == 0:
        status = ST_NO_TEMPERATURE
        bad = m
    theta[m] = th
    fi, dfi = _contact_thermal(dm, wu, su, th, ph, x0, vl, Km, paper, k, trap)
    if fi < 0.0:
        fi = 0.0
        dfi = 0.0
        nclip += 1
    f[m] = fi
    F += fi
    dF += dfi
    Fx += fi * slope[m]
    return F, dF, Fx, nclip, status, bad, mc, mf


EDGE_REL = 2.0 ** -20  # window edge located to 2^-20 of the initial bracket
EDGE_MAXPASS = 100     # pass budget of one edge search (a safety net; ~5-25 are used)


@njit(cache=True, nogil=True, inline="always")
def _branch_margin(contact, mc, mf):
    """Margin of the tracked branch, signed so that ``>= 0`` means self-consistent."""
    return mc if contact else -mf - 1e-300


@njit(cache=True, nogil=True)
def _edge(z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, zc, zi, probe, known_i, mci, mfi,
          f_stop, theta, w, s, f, c):
    """Edge of a window of indentations without a self-consistent thermal state.

    ``zc`` is self-consistent, ``zi`` is not, ``probe`` is the site that fails at ``zi``
    (its margins there are ``mci, mfi`` if ``known_i``, else ``zi`` is evaluated again).
    The bracket is narrowed by the pass status alone, as in bisection, so the result is
    always a self-consistent state next to an inconsistent one. Trial points come from the
    Illinois form of regula falsi on the margin (:func:`_margins`) of the site that fails at
    the inconsistent end, on the branch it has at the consistent end: that margin is smooth
    in ``z0`` and changes sign at the edge. When another site starts to fail, the probe
    moves to it and bisection is used until its margins are known at both ends; bisection
    also whenever regula falsi has not halved the bracket in three steps. Stops when the
    bracket is ``EDGE_REL`` of its initial width, or (``pruned``) as soon as an
    inconsistent trial has a force ``>= f_stop``.

    Returns ``(z_c, F_c, z_i, passes, mc_i, mf_i, branch, pruned)``: the final
    self-consistent end and its force, the inconsistent end, the probe's margins there and
    its branch at ``z_c`` (True: contact).
    """
    passes = 1
    r = thermal_pass(z, slope, zc, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c,
                     probe)
    Fc = r[0]
    mcc, mfc = r[6], r[7]
    brc = c[probe] if probe >= 0 else False
    pc = probe
    pi = probe if known_i else -2
    if not known_i:
        r = thermal_pass(z, slope, zi, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c,
                         probe)
        passes += 1
        if r[5] == probe:
            mci, mfi = r[6], r[7]
            pi = probe
        elif r[5] >= 0:
            probe = r[5]
    tol = EDGE_REL * abs(zi - zc)
    side = 0
    slow = 0
    width_ref = abs(zi - zc)
    while abs(zi - zc) > tol and passes < EDGE_MAXPASS:
        lo = min(zc, zi)
        hi = max(zc, zi)
        gc = _branch_margin(brc, mcc, mfc)
        gi = _branch_margin(brc, mci, mfi)
        regula = pc == probe and pi == probe and gc >= 0.0 and gi < 0.0 and slow < 3
        if regula:
            x = zc - gc * (zi - zc) / (gi - gc)
            x = min(max(x, lo + 0.5 * tol), hi - 0.5 * tol)
            slow += 1
        else:
            x = 0.5 * (zc + zi)
            side = 0
            slow = 0
            width_ref = hi - lo
        if x <= lo or x >= hi:
            break
        r = thermal_pass(z, slope, x, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c,
                         probe)
        passes += 1
        if r[4] == 0:
            zc = x
            Fc = r[0]
            mcc, mfc = r[6], r[7]
            brc = c[probe] if probe >= 0 else False
            pc = probe
            if side == 1:
                mci *= 0.5  # Illinois: the same end kept twice, halve its margin
                mfi *= 0.5
            side = 1
        else:
            if r[0] >= f_stop:
                return zc, Fc, x, passes, r[6], r[7], brc, True
            zi = x
            if r[5] != probe:
                probe = r[5]  # another site decides this edge: follow it
                pi = -2
                side = 0
            else:
                mci, mfi = r[6], r[7]
                pi = probe
                if side == -1:
                    mcc *= 0.5
                    mfc *= 0.5
                side = -1
        if abs(zi - zc) <= 0.5 * width_ref:
            slow = 0
            width_ref = abs(zi - zc)
    return zc, Fc, zi, passes, mci, mfi, brc, False


@njit(cache=True, nogil=True)
def _hinted_jump(z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, FN, rtol, theta, w, s, f, c,
                 edges):
    """Re-check of a thermal force jump from the window edges of a previous solve of the
    same row with slightly different couplings (``edges = (z_a, z_ai, z_b, z_bi, z_p)``,
    :func:`solve_force_thermal`): the lower edge holds if ``z_a`` is still self-consistent
    below the target and ``z_ai`` still is not; the upper one if ``z_b`` is self-consistent
    at or above the target and ``z_bi`` is not, or, where the previous search pruned it
    (``z_b = inf``), if the inconsistent pass at ``z_p`` still exceeds the target by more
    than the lower edge falls short. Then the nearer edge is the answer to the precision of
    the previous brackets, in 3-5 passes instead of a new search (~30). Passes are ordered
    so that the returned state is the last one evaluated where possible.

    Returns ``(ok, z0, F, Fx, n_clipped, passes, bad_site)``; ``ok`` False where an edge
    moved out of its bracket (the caller then searches afresh)."""
    za, zai, zb, zbi, zp = edges[0], edges[1], edges[2], edges[3], edges[4]
    upper = math.isfinite(zb)
    if not upper and not math.isfinite(zp):
        return False, za, 0.0, 0.0, 0, 0, -1  # the previous search left the upper edge open
    tol = rtol * FN
    passes = 0
    Fp = np.inf
    r = thermal_pass(z, slope, zai, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c)
    passes += 1
    if r[4] != ST_INCONSISTENT:
        return False, za, 0.0, 0.0, 0, passes, -1
    bad = r[5]
    if upper:
        r = thermal_pass(z, slope, zbi, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f,
                         c)
        passes += 1
        if r[4] != ST_INCONSISTENT:
            return False, za, 0.0, 0.0, 0, passes, bad
        rb = thermal_pass(z, slope, zb, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f,
                          c)
        passes += 1
        Fb = rb[0]
        if rb[4] != 0 or Fb < FN + tol:
            return False, za, 0.0, 0.0, 0, passes, bad
    else:
        rp = thermal_pass(z, slope, zp, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f,
                          c)
        passes += 1
        if rp[4] != ST_INCONSISTENT:
            return False, za, 0.0, 0.0, 0, passes, bad
        Fp = rp[0]
        Fb = np.inf
    ra = thermal_pass(z, slope, za, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c)
    passes += 1
    Fa = ra[0]
    if ra[4] != 0 or Fa > FN - tol:
        return False, za, 0.0, 0.0, 0, passes, bad
    if not upper and Fp < FN + (FN - Fa):
        return False, za, 0.0, 0.0, 0, passes, bad  # the pruned upper edge may be nearer now
    if abs(Fa - FN) <= abs(Fb - FN):
        return True, za, Fa, ra[2], ra[3], passes, bad
    rb = thermal_pass(z, slope, zb, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s, f, c)
    passes += 1
    if rb[4] != 0:
        return False, za, 0.0, 0.0, 0, passes, bad
    return True, zb, rb[0], rb[2], rb[3], passes, bad


@njit(cache=True, nogil=True)
def solve_force_thermal(z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, FN, z0_start, rtol,
                        maxit, theta, w, s, f, c, edges):
    """Force control of the self-consistent thermal state.

    Bracketed, safeguarded Newton on ``z0`` with the exact total slope of the thermal pass,
    starting at ``z0_start`` (the isothermal solution); ``theta`` is the warm start.

    Where the search ends in a window of indentations without a self-consistent state (a
    grazing site whose contact status flips with its own temperature: the thermal form of
    the force jump), the self-consistent state at the window's lower edge is located
    (:func:`_edge`), then the upper one, and the one whose force is nearer the target is
    returned with status ``ST_THERMAL_JUMP`` (its force residual tells how far). As the
    Newton bracket does, this takes the pass force to increase with ``z0`` (inconsistent
    passes included): the upper edge is not searched further once a pass below it exceeds
    the target by more than the lower edge falls short.

    ``edges`` (5 values, or empty: not used) records the window of a thermal force jump:
    ``(z_a, z_ai, z_b, z_bi, z_p)``, the self-consistent lower edge and the inconsistent
    indentation next to it, the same for the upper edge (``z_b = inf`` where it was not
    searched to the end), ``z_p`` the inconsistent pass whose force pruned the upper search
    (NaN if none); ``z_a = NaN`` after any other outcome. On entry a finite ``z_a`` is a
    hint from a previous solve of the row (the fixed point of the Péclet-aware couplings
    re-solves a row with slightly changed ``Kc``): :func:`_hinted_jump` re-checks those
    brackets first and answers from them when they hold, else the search below runs from
    ``z0_start``.

    Returns ``(z0, F, Fx, n_clipped, passes, status, bad_site)``.
    """
    record = edges.shape[0] == 5
    hint_passes = 0
    if record and math.isfinite(edges[0]):
        ok, z0, F, Fx, ncl, hint_passes, bad = _hinted_jump(
            z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, FN, rtol, theta, w, s, f, c,
            edges)
        if ok:  # (the brackets in edges still hold)
            return z0, F, Fx, ncl, hint_passes, ST_THERMAL_JUMP, bad
    if record:
        edges[0] = np.nan
    z0, F, Fx, ncl, passes, st, bad = _solve_force_thermal(
        z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, FN, z0_start, rtol, maxit, theta, w,
        s, f, c, edges, record)
    return z0, F, Fx, ncl, passes + hint_passes, st, bad


@njit(cache=True, nogil=True)
def _solve_force_thermal(z, slope, m, k, trap, x0, vl, cth_k_dt, Kc, paper, FN, z0_start, rtol,
                         maxit, theta, w, s, f, c, edges, record):
    """The search of :func:`solve_force_thermal` (no hint); fills ``edges`` if ``record``."""
    lo = -z[m]
    Flo = 0.0
    z0 = z0_start
    F, dF, Fx, ncl, st, bad, mc, mf = thermal_pass(z, slope, z0, m, k, trap, x0, vl, cth_k_dt,
                                                   Kc, paper, theta, w, s, f, c)
    probe = -1
    passes = 1
    if st == ST_NO_TEMPERATURE:
        return z0, F, Fx, ncl, passes, st, bad
    tol = rtol * FN
    hi = np.inf
    Fhi = np.inf
    span = z[m] - np.min(z)  # peak-to-valley height: the scale of z0
    grow = 1e-6 * span
    lo_c = lo  # nearest self-consistent indentations below / above the target
    hi_c = np.inf
    step1 = np.inf
    step2 = np.inf
    collapsed = False
    while passes < maxit:
        if st == 0:
            if F < FN and z0 > lo_c:
                lo_c = z0
            elif F >= FN and z0 < hi_c:
                hi_c = z0
        if abs(F - FN) <= tol:
            if st == 0:
                return z0, F, Fx, ncl, passes, st, bad
            collapsed = True
            break
        if F < FN:
            lo = z0
            Flo = F
        else:
            hi = z0
            Fhi = F
        if hi < np.inf and hi - lo <= 4.0 * 2.220446049250313e-16 * max(abs(lo), abs(hi)):
            z0 = lo if FN - Flo < Fhi - FN else hi
            probe = bad
            F, dF, Fx, ncl, st, bad, mc, mf = thermal_pass(z, slope, z0, m, k, trap, x0, vl,
                                                           cth_k_dt, Kc, paper, theta, w, s, f, c,
                                                           probe)
            passes += 1
            if st == 0:
                return z0, F, Fx, ncl, passes, ST_JUMP, bad
            collapsed = True
            break
        znew = _next_z0(z0, F, dF, FN, lo, Flo, hi, Fhi, step2)
        if hi == np.inf and znew - z0 <= 1e-12 * span:
            # no upper bracket yet and no progress (a huge thermal slope dF/dz0 near the
            # end of a site's monotone range makes Newton's step vanish): expand upwards
            znew = z0 + grow
            grow *= 2.0
        step2 = step1
        step1 = abs(znew - z0)
        z0 = znew
        probe = bad  # margins of the last failing site, for the edge search
        F, dF, Fx, ncl, st, bad, mc, mf = thermal_pass(z, slope, z0, m, k, trap, x0, vl,
                                                       cth_k_dt, Kc, paper, theta, w, s, f, c,
                                                       probe)
        passes += 1
        if st == ST_NO_TEMPERATURE:
            return z0, F, Fx, ncl, passes, st, bad
    if not collapsed:
        if st == 0:
            return z0, F, Fx, ncl, passes, ST_MAXIT, bad
    if st != ST_INCONSISTENT:
        return z0, F, Fx, ncl, passes, st, bad
    # inside a window without a self-consistent state: find its self-consistent edges
    zstar = z0
    bad_star = bad
    Fstar = F
    known = probe == bad_star and probe >= 0
    za, Fa, zai, extra, mca, mfa, br_lo, _ = _edge(z, slope, m, k, trap, x0, vl, cth_k_dt, Kc,
                                                   paper, lo_c, zstar, bad_star, known, mc,
                                                   mf, np.inf, theta, w, s, f, c)
    passes += extra
    f_stop = FN + (FN - Fa)  # an upper state at or beyond this force is not nearer
    zb = np.inf
    zbi_end = np.nan
    Fb = np.inf
    pruned = Fstar >= f_stop
    z_prune = zstar if pruned else np.nan
    if hi_c == np.inf and not pruned:
        # no self-consistent state above seen yet: step up, guided by a linear extrapolation
        # of the probe's other-branch margin (which changes sign at the upper edge), with
        # steps at least doubling so that the search always ends
        if not known:
            r = thermal_pass(z, slope, zstar, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s,
                             f, c, bad_star)
            passes += 1
            mc, mf = r[6], r[7]
        z_in = zstar
        g_in = _branch_margin(not br_lo, mc, mf)
        z_pr = zai
        g_pr = _branch_margin(not br_lo, mca, mfa)
        probe_up = bad_star
        step = 0.5e-9 * (abs(zstar) + abs(zstar - lo_c))
        for _ in range(60):
            step *= 2.0
            if g_pr != g_in and z_in != z_pr and g_in < 0.0:
                ze = z_in - g_in * (z_in - z_pr) / (g_in - g_pr)
                if ze > z_in and 1.5 * (ze - z_in) > step:
                    step = 1.5 * (ze - z_in)
            cand = z_in + step
            r = thermal_pass(z, slope, cand, m, k, trap, x0, vl, cth_k_dt, Kc, paper, theta, w, s,
                             f, c, probe_up)
            passes += 1
            if r[4] == 0:
                hi_c = cand
                break
            if r[0] >= f_stop:
                pruned = True
                z_prune = cand
                break
            z_pr = z_in
            g_pr = g_in
            z_in = cand
            g_in = _branch_margin(not br_lo, r[6], r[7])
            probe_up = r[5]
        zbi = z_in
        known_up = False
    else:
        zbi = zstar
        probe_up = bad_star
        known_up = known
    if hi_c < np.inf and not pruned:
        zb, Fb, zbi_end, extra, _, _, _, pruned = _edge(z, slope, m, k, trap, x0, vl, cth_k_dt,
                                                        Kc, paper, hi_c, zbi, probe_up,
                                                        known_up and zbi == zstar, mc, mf,
                                                        f_stop, theta, w, s, f, c)
        passes += extra
        if pruned:
            z_prune = zbi_end
            zb = np.inf
            Fb = np.inf
    if abs(Fa - FN) <= abs(Fb - FN):
        zfin = za
        away = -1.0
    else:
        zfin = zb
        away = 1.0
    # At the edge the status is decided by margins at rounding level, which the warm start
    # can tip: if the chosen end comes out inconsistent now, step away from the window.
    dz = 4.0 * 2.220446049250313e-16 * (abs(zfin) + abs(zstar - lo_c))
    for _ in range(40):
        F, dF, Fx, ncl, st, bad, _, _ = thermal_pass(z, slope, zfin, m, k, trap, x0, vl,
                                                     cth_k_dt, Kc, paper, theta, w, s, f, c)
        passes += 1
        if st == 0:
            if record:
                if away < 0.0:
                    za = zfin
                else:
                    zb = zfin
                edges[0] = za
                edges[1] = zai
                edges[2] = zb
                edges[3] = zbi_end if math.isfinite(zb) else np.nan
                edges[4] = z_prune
            return zfin, F, Fx, ncl, passes, ST_THERMAL_JUMP, bad_star
        zfin += away * dz
        dz *= 4.0
    return zstar, F, Fx, ncl, passes, ST_INCONSISTENT, bad_star
