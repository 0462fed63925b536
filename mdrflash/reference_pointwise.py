"""Slow, obvious plain-Python twin of the pointwise thermal continuum scheme
(:doc:`/model/continuum-thermal`).

Written from the model pages alone, for tests only: plain floats, one segment at a time,
SciPy for every root, quadrature and ODE. The compiled implementation of the pointwise rule
is compared against it; its numerics are deliberately different from a fast one:

- free parts are integrated as the ODE ``dw/ds = -w/ℓ(T(w))`` with
  :func:`scipy.integrate.solve_ivp` (DOP853, ``rtol = 1e-12``), the state augmented by the
  heat ``∫ k' v0 w²/ℓ ds`` and by ``∫ (T - T0) ds``; events for the touchdown (gap
  ``w - d = 0`` falling) and, on the upper branch, for the fold drop (``w = w_fold``);
- at every right-hand-side evaluation the free temperature is the root of
  ``δ φ(1 + δ) = β w²`` (``β = k'/(2 λ_f τ0 T0)``) found by ``brentq`` inside the bracket of
  the current branch;
- the folds of ``u(δ) = δ φ(1 + δ)`` are found by sampling ``u'`` and ``brentq`` on it;
- contact temperatures by ``brentq``; paper-power contact parts by
  :func:`scipy.integrate.quad` with one ``brentq`` per quadrature point; grazing parts by
  ``quad`` with one ``brentq`` (on ``φ(θ) = d/(|D| τ0 v0)``) per point.

The "free clock" of the model page is not used.

Conventions (as :mod:`mdrflash.reference_continuum`)
----------------------------------------------------
Sites ``i = 0..n-1``, spacing ``dx``, periodic; ``d_i = z_i + z0``. Segment ``i`` runs from
site ``i+1`` (``s = 0``) to site ``i`` (``s = dx``), ``d(s) = d_{i+1} + D s``,
``D = (z_i - z_{i+1})/dx``. ``ℓ(θ) = τ0 φ(θ) v0``; ``θ = T/T0``, ``δ = θ - 1``.

Pointwise Winkler law ``T - T0 = p/(2 λ)`` with ``p`` the power per unit length:

- contact, dissipated: ``p = k' ℓ v0 D²`` so ``δ_c = k' τ0 v0² D² φ(θ_c)/(2 λ_c T0)``
  (constant on the part); contact while ``ρ = d + ℓ_c D >= 0``;
- contact, paper: ``p = v0 D k' ρ``, ``ρ = d + ℓ(θ) D``, so at each point
  ``θ - 1 - a d - a ℓ0 D φ(θ) = 0`` with ``a = v0 D k'/(2 λ_c T0)``, ``ℓ0 = τ0 v0``;
  contact while ``D >= 0`` or ``d >= ℓ0 |D|`` (``θ = 1`` where ``ρ = 0``);
- free: ``p = k' v0 w²/ℓ``, so ``δ φ(1 + δ) = β w²``;
- grazing (``w = d``, zero force, ``D < 0``): ``φ(θ) = d/(|D| ℓ0)``; heat ``k' v0 d |D|`` per
  length, like free material; no force, no contact length.

Which state the material takes where it is on the profile (``w = d``)
---------------------------------------------------------------------
At a point with ``w = d`` (entering a segment in contact or grazing, at a touchdown, or at a
separation) the rule of the model page, in this order:

1. contact, if admissible (``ρ >= 0`` with the contact's own temperature; at a separation
   this is skipped: the density has just fallen through 0);
2. free, if admissible: the free temperature ``θ_f`` is the stable root of
   ``u(δ) = β d²`` in whose basin the incoming temperature ``θ_side`` lies (lower root if
   ``θ_side`` is below the middle root, upper if above; the lower root if ``θ_side`` *is*
   the middle root, flagged as a ``jump``), and free material is admissible where it does
   not fall into the profile: ``D >= 0`` or ``d/ℓ(θ_f) <= |D|`` (i.e. ``θ_f <= θ*``); at a
   touchdown this is skipped (the gap is falling there);
3. otherwise grazing. A grazing part on a segment ends where ``d = w* = |D| ℓ(θ*)``
   (free material admissible again, tangentially, at ``θ = θ*``) or at the segment's end.

``θ_side`` is the contact temperature at a separation (``θ_c`` for the dissipated power, 1 for
the paper power at an interior separation, the previous segment's contact temperature at the
vertex at a vertex separation), ``θ*`` at the end of a grazing part, the grazing temperature
when a grazing part ends at a vertex. A free part on the upper branch follows it down to the
second fold and drops there to the lower root at the same ``w``.

Status ``'runaway'``: a contact part of positive length has no contact temperature below the
law's ``θ_hi`` (or, never seen with one conductance, a free part has no admissible root);
every number is then NaN.
"""

import math
from types import SimpleNamespace

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from .errors import ConvergenceError, ParameterError, check_finite_positive
from .reference_continuum import _profile, _start

_EPS = 2.220446049250313e-16
_RTOL_ROOT = 4 * _EPS
ODE_RTOL = 1e-12
QUAD_EPSREL = 1e-13
ADMIT_TOL = 1e-11          # relative slack of the admissibility tests (tangential cases)
MIDDLE_TOL = 1e-9          # θ_side "is" the middle root within this relative distance

THETA_MIN = 0.05
THETA_MAX = 100.0


class _Runaway(Exception):
    """A contact part (or free part) has no admissible temperature."""


# --------------------------------------------------------------------------------------
# the viscosity law
# --------------------------------------------------------------------------------------

class Law:
    """Viscosity factor ``φ(θ)`` with ``dln φ/dθ``, its admissible range and the folds of
    ``u(δ) = δ φ(1 + δ)``.

    Parameters
    ----------
    phi : callable or sequence
        ``θ -> φ(θ)`` (attributes ``theta_min``/``theta_max`` used if present, else 0.05 and
        100), or a law tuple ``vl`` (:data:`mdrflash.kernels.VL_FIELDS`:
        ``ln φ = α ln θ - p1 (θ - 1)/(θ + p2)``, admissible ``vl[3] < θ < vl[4]``).
    """

    def __init__(self, phi):
        if callable(phi):
            self._phi = phi
            self.vl = None
            self.th_lo = float(getattr(phi, "theta_min", THETA_MIN))
            self.th_hi = float(getattr(phi, "theta_max", THETA_MAX))
        else:
            vl = tuple(float(v) for v in phi)
            if len(vl) < 5:
                raise ParameterError("a law tuple needs at least (alpha, p1, p2, theta_lo, "
                                     "theta_hi)")
            alpha, p1, p2 = vl[0], vl[1], vl[2]
            self.vl = vl

            def _phi(theta):
                x = -p1 * (theta - 1.0) / (theta + p2)
                if alpha != 0.0:
                    x += alpha * math.log(theta)
                return math.exp(x) if x < 709.0 else math.inf
            self._phi = _phi
            self.th_lo, self.th_hi = vl[3], vl[4]
        if not (self.th_lo < 1.0 < self.th_hi):
            raise ParameterError(f"the admissible range ({self.th_lo}, {self.th_hi}) must "
                                 f"contain θ = 1")
        self.d_hi = self.th_hi - 1.0
        self.folds = self._find_folds()
        self.th_mono = self._find_phi_minimum()

    def phi(self, theta):
        return self._phi(theta)

    def dlnphi(self, theta):
        """``d ln φ/dθ``: closed form for a law tuple, else Richardson-extrapolated central
        differences of ``ln φ``."""
        if self.vl is not None:
            alpha, p1, p2 = self.vl[0], self.vl[1], self.vl[2]
            q = theta + p2
            return alpha / theta - p1 * (1.0 + p2) / (q * q)
        h = 1e-3 * theta

        def cd(hh):
            return (math.log(self._phi(theta + hh)) - math.log(self._phi(theta - hh))) / (2 * hh)
        return (4.0 * cd(0.5 * h) - cd(h)) / 3.0

    def u(self, delta):
        return delta * self._phi(1.0 + delta)

    def _du_sign(self, delta):
        """Sign carrier of ``u'(δ) = φ (1 + δ dlnφ)``."""
        return 1.0 + delta * self.dlnphi(1.0 + delta)

    def _find_folds(self):
        """Zeros of ``u'`` in ``(0, θ_hi - 1)``: sampled on a geometric grid, each sign change
        refined by brentq."""
        grid = np.geomspace(1e-9, self.d_hi, 6001)
        vals = [self._du_sign(float(x)) for x in grid]
        folds = []
        for k in range(len(grid) - 1):
            a, b = vals[k], vals[k + 1]
            if a == 0.0:
                folds.append(float(grid[k]))
            elif a * b < 0.0:
                folds.append(brentq(self._du_sign, float(grid[k]), float(grid[k + 1]),
                                    xtol=1e-300, rtol=_RTOL_ROOT, maxiter=500))
        if len(folds) > 2:
            raise ParameterError(f"u(δ) = δ φ(1+δ) has {len(folds)} folds; the twin handles "
                                 f"at most 2")
        return folds

    def _find_phi_minimum(self):
        """Largest θ up to which φ decreases from θ = 1 (``θ_hi`` if it does throughout)."""
        grid = np.geomspace(1.0, self.th_hi, 4001)
        prev = float(grid[0])
        for x in grid[1:]:
            x = float(x)
            if self.dlnphi(x) >= 0.0:
                return brentq(self.dlnphi, prev, x, xtol=1e-300, rtol=_RTOL_ROOT)
            prev = x
        return self.th_hi

    @property
    def theta_folds(self):
        return [1.0 + f for f in self.folds]


def law_from(phi):
    """A :class:`Law` from a callable, a law tuple or a :class:`Law`."""
    return phi if isinstance(phi, Law) else Law(phi)


# --------------------------------------------------------------------------------------
# temperatures
# --------------------------------------------------------------------------------------

def contact_theta(c, law):
    """Root of ``θ - 1 = c φ(θ)`` (``c >= 0``) in ``[1, θ_hi)``, or None (runaway)."""
    if c == 0.0:
        return 1.0

    def g(th):
        return th - 1.0 - c * law.phi(th)
    if not g(law.th_hi) > 0.0:
        return None
    return brentq(g, 1.0, law.th_hi, xtol=1e-300, rtol=_RTOL_ROOT, maxiter=500)


class _Free:
    """Roots of ``u(δ) = c`` by branch: 0 lower, 1 middle, 2 upper."""

    def __init__(self, law):
        self.law = law
        f = law.folds
        self.nf = len(f)
        self.df1 = f[0] if self.nf >= 1 else law.d_hi
        self.df2 = f[1] if self.nf >= 2 else law.d_hi
        self.u1 = law.u(self.df1)                     # local max (or u at the cap)
        self.u2 = law.u(self.df2) if self.nf >= 1 else math.inf   # local min
        self.u_hi = law.u(law.d_hi)

    def bracket(self, branch):
        if branch == 0:
            return 0.0, self.df1
        if branch == 1:
            return self.df1, self.df2
        return self.df2, self.law.d_hi

    def root(self, c, branch, clamp=False):
        """δ on ``branch`` with ``u(δ) = c``; with ``clamp`` a ``c`` outside the branch's
        range gives the nearer end (integrator stages a hair past an event)."""
        if c == 0.0 and branch == 0:
            return 0.0
        lo, hi = self.bracket(branch)
        u = self.law.u
        flo, fhi = u(lo) - c, u(hi) - c
        if flo == 0.0:
            return lo
        if fhi == 0.0:
            return hi
        if flo * fhi > 0.0:
            if not clamp:
                raise _Runaway(f"no free root on branch {branch} for u = {c!r}")
            return lo if abs(flo) < abs(fhi) else hi
        return brentq(lambda x: u(x) - c, lo, hi, xtol=1e-300, rtol=_RTOL_ROOT, maxiter=500)

    def start(self, c, theta_side):
        """Stable root of ``u = c`` in whose basin ``θ_side`` lies: ``(branch, δ, jump)``."""
        if c == 0.0:
            return 0, 0.0, False
        if self.nf == 0 or c < self.u2:
            if c > self.u1:
                raise _Runaway("free temperature above the admissible range")
            return 0, self.root(c, 0), False
        if c > self.u1:                              # only the upper root
            if c > self.u_hi or self.nf < 2:
                raise _Runaway("free temperature above the admissible range")
            return 2, self.root(c, 2), False
        dm = self.root(c, 1)                          # three roots: the middle one
        ds = theta_side - 1.0
        if abs(ds - dm) <= MIDDLE_TOL * dm:
            return 0, self.root(c, 0), True
        if ds < dm:
            return 0, self.root(c, 0), False
        if self.nf < 2 or c > self.u_hi:
            raise _Runaway("free temperature above the admissible range")
        if c <= self.u2 * (1.0 + 4 * _EPS):          # upper root at the fold itself
            return 0, self.root(c, 0), False
        return 2, self.root(c, 2), False


# --------------------------------------------------------------------------------------
# one segment
# --------------------------------------------------------------------------------------

class _Segment:
    """Constants of one segment and the parts the material makes on it."""

    def __init__(self, P, i, d_a, D, lam_c):
        self.P, self.i, self.d_a, self.D = P, i, d_a, D
        law = P.law
        self.Kc = 0.0 if lam_c == math.inf else P.kp * P.tau0 * P.v0 ** 2 / (2 * lam_c * P.T0)
        self.a_paper = (0.0 if lam_c == math.inf
                        else P.v0 * D * P.kp / (2 * lam_c * P.T0))   # 1/m
        if P.paper:
            self.th_c = None
            self.ell_c = None
        else:
            self.th_c = contact_theta(self.Kc * D * D, law)
            self.ell_c = None if self.th_c is None else P.ell0 * law.phi(self.th_c)
        # θ*: the contact equation with the free conductance (the gap's minimum)
        th_s = contact_theta(P.Kf * D * D, law)
        self.th_star = math.inf if th_s is None else th_s
        self.w_star = 0.0 if th_s is None else abs(D) * P.ell0 * law.phi(th_s)
        self.parts = []

    def d(self, s):
        return self.d_a + self.D * s

    # ---- contact -------------------------------------------------------------------
    def paper_theta(self, d):
        """Contact temperature at a point with indentation ``d``, paper power."""
        a = self.a_paper
        if a == 0.0:
            return 1.0
        law = self.P.law
        b = a * self.P.ell0 * self.D                # >= 0
        lo = 1.0 + a * d

        def g(th):
            return th - 1.0 - a * d - b * law.phi(th)
        if self.D > 0.0:
            if lo >= law.th_hi:
                raise _Runaway(f"paper contact temperature above θ_hi on segment {self.i}")
            hi = lo + b * law.phi(lo)          # the root, φ decreasing on [lo, hi]
            if hi > law.th_mono or hi >= law.th_hi:
                hi = law.th_hi
            if g(hi) < 0.0:
                raise _Runaway(f"paper contact temperature above θ_hi on segment {self.i}")
        else:                                  # θ in [1 + a d, 1] where ρ >= 0
            hi = 1.0
            if lo <= law.th_lo:
                lo = law.th_lo * (1.0 + 1e-12)
                if g(lo) > 0.0:
                    raise ConvergenceError(f"paper contact temperature below θ_lo on "
                                           f"segment {self.i}")
        glo, ghi = g(lo), g(hi)
        if glo >= 0.0:
            return lo
        if ghi <= 0.0:
            return hi
        return brentq(g, lo, hi, xtol=1e-300, rtol=_RTOL_ROOT, maxiter=500)

    def contact_ok(self, s, d):
        """Contact admissible at ``(s, d)`` with the contact's own temperature. A segment
        without a contact temperature (dissipated, runaway) raises where a contact part of
        positive length would start."""
        if self.D >= 0.0:
            ok = True
        elif self.P.paper:
            ok = d >= self.P.ell0 * (-self.D)
        elif self.ell_c is None:                     # runaway: hotter than any admissible θ
            ok = d + self.P.ell0 * self.P.law.phi(self.P.law.th_hi) * self.D > 0.0
        else:
            ok = d + self.ell_c * self.D >= 0.0
        if ok and not self.P.paper and self.th_c is None and s < self.P.dx:
            raise _Runaway(f"no contact temperature below θ_hi on segment {self.i}")
        return ok

    def contact_part(self, s1):
        """Contact from ``s1`` to its separation or the segment's end; returns
        ``(s_end, separated, θ at s_end)``."""
        P, D = self.P, self.D
        d1 = self.d(s1)
        if P.paper:
            if D >= 0.0:
                s2 = P.dx
            else:
                s2 = min(P.dx, s1 + (d1 - P.ell0 * (-D)) / (-D))
        else:
            rho1 = d1 + self.ell_c * D
            s2 = P.dx if D >= 0.0 else min(P.dx, s1 + rho1 / (-D))
        s2 = max(s2, s1)
        separated = s2 < P.dx
        L = s2 - s1
        if P.paper:
            th1 = self.paper_theta(d1)
            th2 = 1.0 if separated else self.paper_theta(self.d(s2))
            if L > 0.0:
                def rho(s):
                    d = self.d(s)
                    return d + P.ell0 * P.law.phi(self.paper_theta(d)) * D
                I, _ = quad(rho, s1, s2, epsabs=0.0, epsrel=QUAD_EPSREL, limit=200)
                force = P.kp * I
                heat = P.v0 * D * force
                # T - T0 = p/(2 λ_c) pointwise, so ∫(T - T0) = heat/(2 λ_c) = T0 a ∫ρ
                int_dT = P.T0 * self.a_paper * I
                self.parts.append(dict(kind="contact", s0=s1, s1=s2, T_start=P.T0 * th1,
                                       T_end=P.T0 * th2, w_start=d1, w_end=self.d(s2),
                                       force=force, heat=heat, int_dT=int_dT, jump=False))
            return s2, separated, (1.0 if separated else th2)
        th = self.th_c
        if L > 0.0:
            d2 = self.d(s2)
            force = P.kp * (0.5 * (d1 + d2) + self.ell_c * D) * L
            heat = P.kp * self.ell_c * P.v0 * D * D * L
            self.parts.append(dict(kind="contact", s0=s1, s1=s2, T_start=P.T0 * th,
                                   T_end=P.T0 * th, w_start=d1, w_end=d2, force=force,
                                   heat=heat,
                                   int_dT=P.T0 * (th - 1.0) * L, jump=False))
        return s2, separated, th

    # ---- free ----------------------------------------------------------------------
    def free_ok(self, d, delta_f):
        if self.D >= 0.0:
            return True
        ell_f = self.P.ell0 * self.P.law.phi(1.0 + delta_f)
        return d <= ell_f * (-self.D) * (1.0 + ADMIT_TOL)

    def free_part(self, s0, w0, branch, delta0, jump):
        """Free material from ``(s0, w0)`` on ``branch``; returns
        ``('end', w, branch, δ)`` or ``('touch', s, θ_f)``."""
        P = self.P
        fr = P.free
        beta, ell0, kp, v0, T0 = P.beta, P.ell0, P.kp, P.v0, P.T0
        s, w, br, dl, jmp = s0, w0, branch, delta0, jump
        for _ in range(4):
            if s >= P.dx:
                return ("end", w, br, dl)
            if w == 0.0:                               # nothing to relax
                self.parts.append(dict(kind="free", s0=s, s1=P.dx, T_start=T0, T_end=T0,
                                       w_start=0.0, w_end=0.0, force=0.0, heat=0.0,
                                       int_dT=0.0, jump=jmp, branch=0))
                return ("end", 0.0, 0, 0.0)
            brc = br

            def delta_of(ww, brc=brc):
                return fr.root(beta * ww * ww, brc, clamp=True) if beta > 0.0 else 0.0

            def rhs(_s, y, delta_of=delta_of):
                ww = y[0]
                dd = delta_of(ww)
                ell = ell0 * P.law.phi(1.0 + dd)
                return [-ww / ell, kp * v0 * ww * ww / ell, T0 * dd]

            def ev_touch(_s, y):
                return y[0] - self.d(_s)
            ev_touch.terminal, ev_touch.direction = True, -1.0
            events = [ev_touch]
            if br == 2:
                w_fold = math.sqrt(fr.u2 / beta)

                def ev_fold(_s, y, w_fold=w_fold):
                    return y[0] - w_fold
                ev_fold.terminal, ev_fold.direction = True, -1.0
                events.append(ev_fold)
            h_scale = max(0.5 * kp * v0 * w * w, 1e-280)
            i_scale = T0 * max(dl, 1e-100) * P.dx
            sol = solve_ivp(rhs, (s, P.dx), [w, 0.0, 0.0], method="DOP853", rtol=ODE_RTOL,
                            atol=[1e-300, 1e-15 * h_scale, 1e-15 * i_scale], events=events)
            if sol.status < 0:
                raise ConvergenceError(f"free-part ODE failed on segment {self.i}: "
                                       f"{sol.message}")
            kind, s_end, y_end = "end", P.dx, sol.y[:, -1]
            if len(sol.t_events[0]):
                kind, s_end, y_end = "touch", float(sol.t_events[0][0]), sol.y_events[0][0]
            elif len(events) > 1 and len(sol.t_events[1]):
                kind, s_end, y_end = "fold", float(sol.t_events[1][0]), sol.y_events[1][0]
            w_end = float(y_end[0])          # at a touchdown = d(s) up to the event's accuracy
            if kind == "fold":
                w_end = math.sqrt(fr.u2 / beta)
            d_end = delta_of(w_end)
            if kind == "fold":
                d_end = fr.df2
            self.parts.append(dict(kind="free", s0=s, s1=s_end, T_start=T0 * (1.0 + dl),
                                   T_end=T0 * (1.0 + d_end), w_start=w, w_end=w_end,
                                   force=0.0,
                                   heat=float(y_end[1]), int_dT=float(y_end[2]), jump=jmp,
                                   branch=br))
            if kind == "end":
                return ("end", w_end, br, d_end)
            if kind == "touch":
                return ("touch", s_end, 1.0 + d_end)
            # fold: drop to the lower root at the same w
            s, w, br, dl, jmp = s_end, w_end, 0, fr.root(beta * w_end * w_end, 0), False
        raise ConvergenceError(f"free part on segment {self.i}: too many branch changes")

    # ---- grazing -------------------------------------------------------------------
    def graze_theta(self, d):
        """``θ`` with ``φ(θ) = d/(|D| ℓ0)`` (φ decreasing on ``[1, θ_mono]``)."""
        law = self.P.law
        target = d / ((-self.D) * self.P.ell0)
        if target >= 1.0:
            return 1.0
        lt = math.log(target)

        def g(th):
            return math.log(law.phi(th)) - lt
        if g(law.th_mono) > 0.0:
            raise ConvergenceError(f"no grazing temperature on segment {self.i}")
        return brentq(g, 1.0, law.th_mono, xtol=1e-300, rtol=_RTOL_ROOT, maxiter=500)

    def graze_part(self, s0):
        """Grazing from ``s0`` to ``d = w*`` or the segment's end; returns
        ``(s_end, ended_free, θ at s_end)``."""
        P, D = self.P, self.D
        d0 = self.d(s0)
        s_w = s0 + (d0 - self.w_star) / (-D) if self.w_star < d0 else s0
        s1 = min(P.dx, s_w)
        ended = s1 < P.dx
        th_end = self.th_star if ended else self.graze_theta(self.d(s1))
        if s1 > s0:
            ell0, kp, v0, T0 = P.ell0, P.kp, P.v0, P.T0

            def heat_density(s):
                d = self.d(s)
                return kp * v0 * d * d / (ell0 * P.law.phi(self.graze_theta(d)))

            def dT(s):
                return T0 * (self.graze_theta(self.d(s)) - 1.0)
            heat, _ = quad(heat_density, s0, s1, epsabs=0.0, epsrel=QUAD_EPSREL, limit=200)
            int_dT, _ = quad(dT, s0, s1, epsabs=0.0, epsrel=QUAD_EPSREL, limit=200)
            self.parts.append(dict(kind="graze", s0=s0, s1=s1,
                                   T_start=T0 * self.graze_theta(d0), T_end=T0 * th_end,
                                   w_start=d0, w_end=self.d(s1), force=0.0, heat=heat,
                                   int_dT=int_dT, jump=False))
        return s1, ended, th_end

    # ---- the segment ---------------------------------------------------------------
    def run(self, mode, w, theta, branch, delta):
        """Material entering with ``mode`` in {'contact', 'graze', 'free'} (deflection ``w``,
        temperature ``theta``; free: ``branch`` and ``δ``). Returns the exit state
        ``(mode, w, θ, branch, δ)`` at ``s = dx``."""
        P = self.P
        s = 0.0
        jump = False
        at_sep = at_touch = False         # how the material came onto the profile
        if mode == "free" and w - self.d_a <= 0.0:     # arrives touching: decide in full
            mode = "on"
        elif mode in ("contact", "graze"):
            mode = "on"
        for _ in range(12):
            if mode == "on":                           # w = d at s: decide
                dd = self.d(s)
                if not at_sep and self.contact_ok(s, dd):
                    mode = "contact"
                elif at_touch:
                    mode = "graze"
                else:
                    try:
                        br, dl, jmp = P.free.start(P.beta * dd * dd, theta)
                    except _Runaway:           # no admissible free root: it would fall in
                        mode = "graze"
                    else:
                        if self.free_ok(dd, dl):
                            mode, w, branch, delta, jump = "free", dd, br, dl, jmp
                        else:
                            mode = "graze"
                at_sep = at_touch = False
                continue
            if mode == "contact":
                s, separated, theta = self.contact_part(s)
                if not separated:
                    return ("contact", self.d(P.dx), theta, None, None)
                mode, at_sep = "on", True
                continue
            if mode == "graze":
                s, ended, theta = self.graze_part(s)
                if not ended:
                    return ("graze", self.d(P.dx), theta, None, None)
                dd = self.d(s)
                br, dl, jump = P.free.start(P.beta * dd * dd, self.th_star)
                mode, w, branch, delta = "free", dd, br, dl
                continue
            if mode == "free":
                r = self.free_part(s, w, branch, delta, jump)
                jump = False
                if r[0] == "end":
                    return ("free", r[1], 1.0 + r[3], r[2], r[3])
                s, theta = r[1], r[2]
                mode, at_touch = "on", True
                continue
        raise ConvergenceError(f"segment {self.i}: too many state changes")


# --------------------------------------------------------------------------------------
# the ring
# --------------------------------------------------------------------------------------

def _nan_state(n, status, message=""):
    nan = np.full(n, np.nan)
    return {"w": nan.copy(), "f": nan.copy(), "L": nan.copy(), "part": np.full((n, 2), np.nan),
            "p_contact": nan.copy(), "p_free": nan.copy(), "T": nan.copy(),
            "T_contact": nan.copy(), "T_free": nan.copy(),
            "contact": np.zeros(n, dtype=bool), "jump": np.zeros(n, dtype=bool),
            "graze": nan.copy(), "F": math.nan, "Fx": math.nan, "dT_flash": math.nan,
            "dT_mean": math.nan, "E_free": math.nan, "status": status, "message": message,
            "parts": None}


def _conductivity(name, v):
    v = float(v)
    if v == math.inf:
        return v
    return check_finite_positive(name, v)


def thermal_state(z, dx, z0, tau0, v0, kp, phi, T0, lam_contact, lam_free,
                  power="dissipated"):
    """Pointwise thermal steady state at fixed indentation ``z0``.

    Parameters
    ----------
    z : sequence of float, shape (n,)
        Heights [m], periodic, positive towards the elastomer.
    dx : float
        Site spacing [m].
    z0 : float
        Rigid shift [m], ``d_i = z_i + z0``.
    tau0 : float
        ``η0/G`` [s].
    v0 : float
        Sliding velocity [m/s].
    kp : float
        Foundation stiffness per unit length ``k' = k/dx`` [Pa].
    phi : callable, law tuple or :class:`Law`
        Viscosity factor ``θ -> η(θ T0)/η0``.
    T0 : float
        Ambient temperature [K].
    lam_contact : float or sequence of float
        Contact conductivity ``λ_c`` [W/(m K)], one or one per segment (``inf``: contacts
        stay at ``T0``).
    lam_free : float
        Free conductivity ``λ_f`` [W/(m K)] (``inf`` allowed).
    power : {"dissipated", "paper"}

    Returns
    -------
    dict
        Per segment/site ``i`` (arrays of length n): ``w`` (deflection at vertex ``i``),
        ``f`` (force [N]), ``L`` (contact measure [m]), ``part`` ((n, 2) contact part
        start/end [m from site i+1], NaN if none), ``p_contact``, ``p_free`` (heat of the
        contact part and of the free + grazing parts [W]), ``T`` (segment mean
        temperature [K]), ``T_contact`` (temperature of the contact part, its maximum for
        the paper power; NaN if none), ``T_free`` (highest temperature of the free and
        grazing parts; NaN if none), ``contact`` (bool, vertex ``i`` in contact), ``jump``
        (bool, a free part started on the lower root because the contact-side temperature
        was the middle root), ``graze`` (grazing length [m]); scalars ``F``, ``Fx`` [N],
        ``dT_flash`` [K] (``max_s T - T0``), ``dT_mean`` [K] (``(1/(n dx)) ∫ (T - T0) ds``),
        ``E_free`` [W] (free + grazing heat), ``status`` ('ok' or 'runaway'); ``parts``
        (per segment the list of its parts: kind, s0, s1, T_start, T_end, force, heat,
        int_dT, jump) and ``law`` (the :class:`Law`).
    """
    z = _profile(z)
    n = len(z)
    P = SimpleNamespace()
    P.dx = check_finite_positive("dx", dx)
    z0 = float(z0)
    P.tau0 = check_finite_positive("tau0", tau0)
    P.v0 = check_finite_positive("v0", v0)
    P.kp = check_finite_positive("kp", kp)
    P.T0 = check_finite_positive("T0", T0)
    if power not in ("dissipated", "paper"):
        raise ParameterError(f"power must be 'dissipated' or 'paper', got {power!r}")
    P.paper = power == "paper"
    P.law = law_from(phi)
    P.free = _Free(P.law)
    P.ell0 = P.tau0 * P.v0
    try:
        lam_c = [_conductivity("lam_contact", v) for v in lam_contact]
    except TypeError:
        lam_c = [_conductivity("lam_contact", lam_contact)] * n
    if len(lam_c) != n:
        raise ParameterError(f"lam_contact must be a scalar or have {n} values")
    lam_f = _conductivity("lam_free", lam_free)
    P.beta = 0.0 if lam_f == math.inf else P.kp / (2 * lam_f * P.tau0 * P.T0)
    P.Kf = 0.0 if lam_f == math.inf else P.kp * P.tau0 * P.v0 ** 2 / (2 * lam_f * P.T0)

    d = [zi + z0 for zi in z]
    w = [0.0] * n
    contact = [False] * n
    parts = [[] for _ in range(n)]
    m = _start(z)
    if d[m] > 0.0:
        try:
            segs = {}

            def seg(i):
                if i not in segs:
                    up = (i + 1) % n
                    segs[i] = _Segment(P, i, d[up], (z[i] - z[up]) / P.dx, lam_c[i])
                return segs[i]
            sm = seg(m)                                 # contact temperature at vertex m
            if P.paper:
                th_m = sm.paper_theta(d[m])
            else:
                th_m = sm.th_c
                if th_m is None and sm.D > 0.0:
                    raise _Runaway(f"no contact temperature below θ_hi on segment {m}")
                th_m = 1.0 if th_m is None else th_m
            state = ("contact", d[m], th_m, None, None)
            for j in range(1, n + 1):
                i = (m - j) % n
                sg = seg(i)
                state = sg.run(*state)
                w[i] = state[1]
                contact[i] = state[0] == "contact"
                parts[i] = sg.parts
        except _Runaway as exc:
            out = _nan_state(n, "runaway", str(exc))
            out["law"] = P.law
            return out
        if not contact[m]:
            raise AssertionError("the vertex of largest d must end its segment in contact")
    else:
        for i in range(n):
            parts[i] = [dict(kind="free", s0=0.0, s1=P.dx, T_start=P.T0, T_end=P.T0,
                             w_start=0.0, w_end=0.0, force=0.0, heat=0.0, int_dT=0.0,
                             jump=False, branch=0)]

    f = np.zeros(n)
    L = np.zeros(n)
    part = np.full((n, 2), np.nan)
    pc = np.zeros(n)
    pf = np.zeros(n)
    T = np.zeros(n)
    Tc = np.full(n, np.nan)
    Tf = np.full(n, np.nan)
    jump = np.zeros(n, dtype=bool)
    graze = np.zeros(n)
    tmax = -math.inf
    int_total = 0.0
    for i in range(n):
        idt = 0.0
        for p in parts[i]:
            idt += p["int_dT"]
            hot = max(p["T_start"], p["T_end"])
            tmax = max(tmax, hot)
            if p["kind"] == "contact":
                if not math.isnan(part[i, 0]):
                    raise AssertionError(f"two contact parts on segment {i}")
                part[i] = (p["s0"], p["s1"])
                f[i] += p["force"]
                L[i] += p["s1"] - p["s0"]
                pc[i] += p["heat"]
                Tc[i] = hot
            else:
                pf[i] += p["heat"]
                Tf[i] = hot if math.isnan(Tf[i]) else max(Tf[i], hot)
                if p["kind"] == "graze":
                    graze[i] += p["s1"] - p["s0"]
                if p.get("jump"):
                    jump[i] = True
        T[i] = P.T0 + idt / P.dx
        int_total += idt
    Fx = sum(f[i] * (z[i] - z[(i + 1) % n]) / P.dx for i in range(n))
    return {"w": np.array(w), "f": f, "L": L, "part": part, "p_contact": pc, "p_free": pf,
            "T": T, "T_contact": Tc, "T_free": Tf, "contact": np.array(contact, dtype=bool),
            "jump": jump, "graze": graze, "F": float(f.sum()), "Fx": float(Fx),
            "dT_flash": tmax - P.T0, "dT_mean": int_total / (n * P.dx),
            "E_free": float(pf.sum()), "status": "ok", "message": "", "parts": parts,
            "law": P.law}


def solve_force(z, dx, tau0, v0, kp, phi, T0, lam_contact, lam_free, power, FN, z0_lo,
                z0_hi, xtol=None):
    """Force control: the ``z0`` in ``[z0_lo, z0_hi]`` with ``Σ f(z0) = FN`` by brentq.

    The bracket must hold the target (``F(z0_lo) <= FN <= F(z0_hi)``, both states 'ok').
    ``xtol`` defaults to ``1e-15 (|z0_lo| + |z0_hi|)``. Returns ``(z0, state)``.
    """
    FN = check_finite_positive("FN", FN)
    law = law_from(phi)
    z0_lo, z0_hi = float(z0_lo), float(z0_hi)
    if xtol is None:
        xtol = 1e-15 * (abs(z0_lo) + abs(z0_hi)) + 1e-300

    def state_at(x):
        return thermal_state(z, dx, x, tau0, v0, kp, law, T0, lam_contact, lam_free, power)

    def resid(x):
        st = state_at(x)
        if st["status"] != "ok":
            raise ConvergenceError(f"solve_force: state at z0={x!r} is {st['status']}")
        return st["F"] - FN
    r_lo, r_hi = resid(z0_lo), resid(z0_hi)
    if not (r_lo <= 0.0 <= r_hi):
        raise ParameterError(f"[z0_lo, z0_hi] must bracket FN={FN}: F - FN = {r_lo} at "
                             f"z0_lo, {r_hi} at z0_hi")
    z0 = brentq(resid, z0_lo, z0_hi, xtol=xtol, rtol=_RTOL_ROOT, maxiter=500)
    return z0, state_at(z0)
