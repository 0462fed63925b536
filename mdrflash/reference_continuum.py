"""Slow, obvious plain-Python twin of the continuum-consistent scheme (:doc:`/model/continuum`).

Written from :doc:`/model/chain`, :doc:`/model/temperature` and §8 alone, for tests and benchmarks only: plain floats and
lists, one segment at a time, closed forms where they exist and scipy's ``brentq`` for every
scalar root. The compiled kernels of ``scheme="continuum"`` are compared against it.

Conventions
-----------
- Sites ``i = 0..n-1``, spacing ``dx`` [m], periodic. Rigid heights ``z_i`` [m], positive
  towards the elastomer. Indentation ``d_i = z_i + z0`` [m].
- The material moves from site ``i+1`` to site ``i``. Segment ``i`` runs from site ``i+1``
  (``s = 0``) to site ``i`` (``s = dx``); on it ``d(s) = d_a + D s`` with ``d_a = d_{i+1}``
  and ``D = (d_i - d_{i+1})/dx = (z_i - z_{i+1})/dx``. Its relaxation length is
  ``ℓ_i = τ_i v0`` [m] (one τ per segment, the thermal state of site ``i``).
- A continuous Kelvin foundation of stiffness ``k' = k/dx`` [Pa] per unit length, with
  ``k = 2 G dx/(1 - ν)`` the site spring of §2 (so ``k' = 2 G/(1 - ν)``). The deflection
  ``w(s) >= 0`` [m] is measured into the body. The material moves at ``v0``, so
  ``d/dt = v0 d/ds`` and the force density is ``q = k'(w + τ v0 w') = k'(w + ℓ w')`` [N/m].
- Free material (``q = 0``): ``w + ℓ w' = 0``, so ``w(s) = w_a exp(-(s - s_a)/ℓ)``. It touches
  down at the FIRST zero of the gap ``γ(s) = w(s) - d(s)`` on the segment.
- In contact ``w = d``, ``q = k'(d + ℓ D)``, while ``q >= 0``; the material separates where
  ``q`` reaches 0, i.e. ``d(s) = -ℓ D`` (only for ``D < 0``). Material entering a segment in
  contact with ``d_a + ℓ D < 0`` separates at ``s = 0``.
- The vertex ``m`` of largest ``d`` (first index of ``max z``) is in contact at the end of
  its own segment; one pass over segments ``m-1, m-2, ...`` (wrapping round, segment ``m``
  last), starting with "in contact, ``w = d_m``", is the exact steady state. If
  ``max d <= 0`` nothing touches (``w ≡ 0``, everything zero).
- Per segment ``i`` (stored at site ``i``): force ``f_i = k' ∫_contact (d + ℓD) ds`` [N];
  contact length ``L_i`` [m]; tangential force ``D f_i``, so
  ``F_x = Σ_i f_i (z_i - z_{i+1})/dx``; powers [W]: ``dissipated`` = ``k' ℓ v0 D²`` per unit
  contact length plus ``k' v0 (w_a² - w_b²)/2`` per free part from ``w_a`` to ``w_b``;
  ``paper`` = ``v0 D f_i`` plus the same free-part terms; ``e_free`` = the free-part terms.
- Vertex ``i`` is the end (``s = dx``) of segment ``i``: ``w_i`` is the deflection there and
  "site ``i`` in contact" means the material is in contact at ``s = dx`` of segment ``i``.

Why the vertex of largest ``d`` is in contact at the end of its segment
-----------------------------------------------------------------------
On segment ``m`` we have ``D >= 0``. Every deflection is at most ``max d = d_m`` (contact
gives ``w = d <= d_m``, free flight only decays). Entering free with ``w_a <= d_m`` the free
curve has ``w(dx) = w_a e^{-dx/ℓ} < d_m`` (``d_m > 0``), so it touches down on the segment;
at a touchdown ``q >= 0`` (below) and with ``D >= 0`` ``q`` only grows, so it stays in contact
to ``s = dx``. Entering in contact, ``d_a >= 0`` (contact never holds a negative ``d``: a
contact that began by touchdown starts at ``d >= w >= 0``, and with ``D < 0`` it separates at
``d = -ℓD > 0``), so ``d_a + ℓD >= 0`` and ``q`` grows: contact to the end again.

Closed forms used in :func:`segment` (derivations)
--------------------------------------------------
Contact part ``[s1, s2]`` (``w = d``, ``d1 = d(s1)``, ``d2 = d(s2)``, ``L = s2 - s1``):

- force: ``k' ∫ (d + ℓD) ds = k' ((d1 + d2)/2 + ℓD) L`` (``d`` is linear: trapezoid exact);
- dissipated: the damper force density ``k' τ dw/dt`` times ``dw/dt = v0 D``, integrated over
  the part: ``k' τ v0² D² L = k' ℓ v0 D² L``;
- paper (mechanical power of the rigid surface on the foundation): ``q dw/dt`` integrated,
  ``v0 D × force``.

Separation inside a contact part (``D < 0``, contact from ``s1`` with ``d1 + ℓD >= 0``):
``d(s_sep) = -ℓD`` gives ``s_sep = s1 + (d1 + ℓD)/(-D)``, so ``L = (d1 + ℓD)/(-D)`` and the
force is ``k' (d1 + ℓD)/2 · L = k' (d1 + ℓD)²/(2(-D))`` (the density falls linearly to 0).
At ``s_sep`` the free solution starts with ``w = -ℓD`` and ``w' = -w/ℓ = D``: it leaves
tangentially. The gap after it is convex with ``γ = γ' = 0`` at ``s_sep`` and ``w > 0``, so
``γ > 0`` for ``s > s_sep``: no second touchdown on the segment.

Free part from ``(s1, w1)`` to ``s2``: ``w2 = w1 e^{-(s2 - s1)/ℓ}``. Dissipated:
``k' τ v0² ∫ w'² ds = (k' v0/ℓ) ∫ w² ds = (k' v0/ℓ) w1² (ℓ/2)(1 - e^{-2(s2-s1)/ℓ})
= k' v0 (w1² - w2²)/2``; the paper model's free term (released elastic energy, Eqs. 43-44
integrated) is the same expression: the flux ``v0 k' w²/2`` of stored elastic energy in
minus out. Force 0, contact length 0. A free part ending at a touchdown takes ``w2`` from the
free curve, ``w_a e^{-s_td/ℓ}`` (equal to ``d(s_td)`` up to the root's rounding), so that
every free-part term is ``>= 0``.

Touchdown (entering free with ``w_a``): ``γ(s) = w_a e^{-s/ℓ} - d_a - D s`` is convex
(linear if ``w_a = 0``), ``γ' = -(w_a/ℓ) e^{-s/ℓ} - D``. For ``D >= 0`` (or ``w_a = 0``) it
decreases on the whole segment; for ``D < 0`` and ``w_a > 0`` it decreases up to its minimum
``s* = ℓ ln(w_a/(-Dℓ))`` and rises after. So the first zero, if any, lies in
``[0, min(s*, dx)]``: it exists iff ``γ(min(s*, dx)) <= 0`` and is found with ``brentq``
(``w_a = 0``: ``s = -d_a/D``, closed form). If ``γ(0) <= 0`` it is at ``s = 0``. At a
touchdown ``γ`` falls through 0, so ``γ' <= 0``: ``-d/ℓ <= D``, i.e. ``q = k'(d + ℓD) >= 0``.
From the touchdown on it is a contact part as above (it may then separate).

Segment cases, with the parts they are made of (the closed forms above, summed):

- entering in contact: full contact ``[0, dx]``; separation inside
  (contact ``[0, s_sep]`` then free from ``-ℓD``); separation at ``s = 0`` when
  ``d_a + ℓD < 0`` (free from ``w = d_a`` on the whole segment);
- entering free: free throughout; touchdown inside (free ``[0, s_td]`` from ``w_a`` to
  ``d(s_td)``, contact ``[s_td, dx]``); touchdown then separation (free, contact
  ``[s_td, s_sep]``, free from ``-ℓD``).

Energy identities (any ``ℓ_i``): the contact parts' paper power is
``v0 D ∫(d + ℓD) k' = k'ℓ v0 D² L + k' v0 (d2² - d1²)/2``; round the ring ``w`` is continuous
and periodic, so the changes of ``k' v0 w²/2`` over contact parts sum to ``E_free``. Hence
``Σ p_dissipated = F_x v0`` and ``Σ p_paper = F_x v0 + E_free``.

Full contact: ``f_i = k' dx ((d_i + d_{i+1})/2 + ℓ D) = k ((d_i + d_{i+1})/2 + τ (d_i -
d_{i+1})/dt)``, the trapezoidal force of §2 with ``w = d``. The continuum full-contact
criterion is ``d_i + ℓ D_i >= 0`` on every segment, i.e. ``d_i >= d_{i+1}/(1 + dt/τ)``,
stricter than §2's ``d_i >= e^{-dt/τ} d_{i+1}``.

Thermal twin (§3 with §8)
-------------------------
``θ_i = T_i/T0``, ``τ_i = τ0 φ(θ_i)`` with ``φ`` a callable (``φ(1) = 1`` for the activation
law, :func:`activation_phi`). Site equation ``θ_i - 1 = p_i(θ_i)/(C_i T0)``, ``C_i`` the
site's thermal conductance [W/K] (``2 λ* dx`` in the paper), ``p_i`` the segment power of the
chosen model with ``ℓ_i = τ0 φ(θ_i) v0`` and the segment's entering state from the solved
upstream segment. The pass order of the isothermal state makes this one scalar root per
site, no global iteration. Root selection (the kernels follow the same rule), in
:func:`site_theta`: ``g(θ) = θ - 1 - p(θ)/(C T0)``; if ``g(1) = 0`` the root is 1; otherwise
step from ``θ = 1`` upward if ``g(1) < 0`` (heating), downward if ``g(1) > 0`` (the paper
model's local cooling), through the geometric trial points ``θ_k = r^{±k}``
(``r = THETA_RATIO = 2**0.25``), the last trial point clipped to the end of the admissible
range ``[THETA_MIN, θ_max] = [0.05, 100]`` (for the activation law ``θ_max = min(100, Ũ)``
when ``Ũ > 1``, where τ falls with T); stop at the first trial point where ``g`` is 0 or has
changed sign and solve with ``brentq`` between it and the previous point. A trial point where
``φ`` is not finite and positive ends the range. No sign change in range:
:class:`~mdrflash.errors.ConvergenceError` "no positive self-consistent temperature at site
i".

Folds: where a site's equation has several roots (strong heating), this rule and the
kernels' may take different ones, and :func:`solve_force_thermal` (brentq on ``Σ f(z0)``)
raises where the target lies in the jump that the end of a root makes. The kernels then
follow the self-consistent states through the fold (:doc:`/model/continuum`, "Folds"); the
twin does not repeat that search (nested root finding over whole passes, some 10³ passes of
this slow code at n = 5000), it checks its result: :func:`site_residuals` evaluates every
site equation of a given state whichever root each site took.
"""

import math

from scipy.optimize import brentq

from .errors import ConvergenceError, ParameterError, check_finite_positive

THETA_MIN = 0.05
"""Lower end of the admissible reduced temperature ``θ = T/T0``."""

THETA_MAX = 100.0
"""Upper end of the admissible reduced temperature (before the activation law's ``Ũ``)."""

THETA_RATIO = 2.0 ** 0.25
"""Ratio of the geometric sequence of trial points of the root bracketing."""

_EPS = 2.220446049250313e-16
_POWER_KEYS = {"paper": "p_paper", "dissipated": "p_dissipated"}


def _finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {v!r}")
    return v


# --------------------------------------------------------------------------------------
# one segment
# --------------------------------------------------------------------------------------

def _touchdown(d_a, D, dx, ell, w_a):
    """First zero ``s`` in ``[0, dx]`` of ``γ(s) = w_a e^{-s/ℓ} - d_a - D s``, or None."""
    if w_a - d_a <= 0.0:
        return 0.0
    if w_a == 0.0:                       # γ = -(d_a + D s), linear, γ(0) > 0
        if D > 0.0:
            s = -d_a / D
            return s if s <= dx else None
        return None

    def gap(s):
        return w_a * math.exp(-s / ell) - (d_a + D * s)

    if D < 0.0:
        s_min = ell * math.log(w_a / (-D * ell))      # γ'(s_min) = 0
        if s_min <= 0.0:
            return None                               # γ increasing from γ(0) > 0
        s_end = min(s_min, dx)
    else:
        s_end = dx
    if gap(s_end) > 0.0:
        return None
    return brentq(gap, 0.0, s_end, xtol=dx * 2.0 ** -70, rtol=4 * _EPS, maxiter=500)


def segment(d_a, D, dx, ell, w_a, enter_contact, kp, v0):
    """Exact steady state of the material on one segment (:doc:`/model/continuum`).

    Parameters
    ----------
    d_a : float
        Indentation at the segment's start ``s = 0`` (site ``i+1``) [m].
    D : float
        Slope of the indentation along the segment, ``(d_i - d_{i+1})/dx`` (dimensionless).
    dx : float
        Segment length [m], > 0.
    ell : float
        Relaxation length ``ℓ = τ v0`` [m], > 0.
    w_a : float
        Deflection of the material entering the segment [m], >= 0; ignored (``w = d_a``)
        when ``enter_contact``.
    enter_contact : bool
        Whether the material enters the segment in contact.
    kp : float
        Foundation stiffness per unit length ``k' = k/dx`` [Pa], > 0.
    v0 : float
        Sliding velocity [m/s], > 0.

    Returns
    -------
    dict
        ``force`` [N], ``contact_length`` [m], ``w_end`` [m] (deflection at ``s = dx``),
        ``exit_contact`` (bool, in contact at ``s = dx``), ``p_dissipated`` [W],
        ``p_paper`` [W], ``e_free`` [W] (the free-part terms), ``touchdown`` and
        ``separation`` (position ``s`` [m] in ``[0, dx]`` or None).
    """
    d_a = _finite("d_a", d_a)
    D = _finite("D", D)
    dx = check_finite_positive("dx", dx)
    ell = check_finite_positive("ell", ell)
    kp = check_finite_positive("kp", kp)
    v0 = check_finite_positive("v0", v0)
    enter_contact = bool(enter_contact)
    if not enter_contact:
        w_a = check_finite_positive("w_a", w_a, allow_zero=True)

    force = 0.0
    length = 0.0
    e_free = 0.0
    touchdown = None
    separation = None

    if enter_contact:
        s1, d1 = 0.0, d_a
        in_contact = True
    else:
        s_td = _touchdown(d_a, D, dx, ell, w_a)
        if s_td is None:                               # free throughout
            w_end = w_a * math.exp(-dx / ell)
            e_free = 0.5 * kp * v0 * (w_a * w_a - w_end * w_end)
            in_contact = False
        else:
            touchdown = s_td
            s1 = s_td
            d1 = d_a if s_td == 0.0 else d_a + D * s_td
            if s_td > 0.0:                             # free part [0, s_td]
                w_td = w_a * math.exp(-s_td / ell)     # = d(s_td) up to the root's rounding
                e_free = 0.5 * kp * v0 * (w_a * w_a - w_td * w_td)
            in_contact = True

    if in_contact:                                     # contact from (s1, d1)
        q1 = d1 + ell * D                              # force density / k' at s1
        if q1 < 0.0:                                   # separates at once
            separation = s1
            w_end = d1 * math.exp(-(dx - s1) / ell)
            e_free += 0.5 * kp * v0 * (d1 * d1 - w_end * w_end)
            exit_contact = False
        else:
            s_sep = s1 + q1 / (-D) if D < 0.0 else math.inf
            if s_sep < dx:                             # contact [s1, s_sep], free after
                separation = s_sep
                length = s_sep - s1
                force = kp * 0.5 * q1 * length
                w_sep = -ell * D
                w_end = w_sep * math.exp(-(dx - s_sep) / ell)
                e_free += 0.5 * kp * v0 * (w_sep * w_sep - w_end * w_end)
                exit_contact = False
            else:                                      # contact [s1, dx]
                d2 = d_a + D * dx
                length = dx - s1
                force = kp * (0.5 * (d1 + d2) + ell * D) * length
                w_end = d2
                exit_contact = True
    else:
        exit_contact = False

    p_dissipated = kp * ell * v0 * D * D * length + e_free
    p_paper = v0 * D * force + e_free
    return {"force": force, "contact_length": length, "w_end": w_end,
            "exit_contact": exit_contact, "p_dissipated": p_dissipated, "p_paper": p_paper,
            "e_free": e_free, "touchdown": touchdown, "separation": separation}


# --------------------------------------------------------------------------------------
# the ring
# --------------------------------------------------------------------------------------

def _as_list(name, value, n):
    """A float or a length-``n`` sequence of positive finite floats, as a list."""
    try:
        seq = [float(v) for v in value]
    except TypeError:
        seq = [float(value)] * n
    if len(seq) != n:
        raise ParameterError(f"{name} must be a scalar or have one value per site ({n}), "
                             f"got {len(seq)}")
    return [check_finite_positive(name, v) for v in seq]


def _profile(z):
    zz = [_finite("z", v) for v in z]
    if len(zz) < 1:
        raise ParameterError("z must have at least one site")
    return zz


def _start(z):
    """First index of the largest height."""
    top = max(z)
    return next(i for i, v in enumerate(z) if v == top)


def steady_state(z, dx, z0, ell, kp, v0):
    """Exact isothermal (or given-ℓ) steady state of the periodic ring at fixed ``z0``.

    Parameters
    ----------
    z : sequence of float
        Rigid heights [m], positive towards the elastomer.
    dx : float
        Site spacing [m].
    z0 : float
        Rigid shift [m]; ``d_i = z_i + z0``.
    ell : float or sequence of float
        Relaxation length ``τ v0`` [m], one value or one per segment.
    kp : float
        Foundation stiffness per unit length [Pa].
    v0 : float
        Sliding velocity [m/s].

    Returns
    -------
    dict
        Per site (segment ``i`` / vertex ``i``) lists ``d``, ``w`` [m], ``contact`` (bool, at
        the vertex), ``f`` [N], ``L`` [m], ``p_dissipated``, ``p_paper``, ``e_free`` [W],
        ``touchdown``, ``separation`` (s [m] or None), ``ell`` [m]; totals ``F`` [N],
        ``Fx`` [N], ``mu`` (``Fx/F``, NaN without contact), ``contact_length`` [m]
        (``Σ L``), ``n_contact`` (vertices in contact), ``P_dissipated``, ``P_paper``,
        ``E_free`` [W].
    """
    z = _profile(z)
    n = len(z)
    dx = check_finite_positive("dx", dx)
    z0 = _finite("z0", z0)
    ells = _as_list("ell", ell, n)
    kp = check_finite_positive("kp", kp)
    v0 = check_finite_positive("v0", v0)
    d = [zi + z0 for zi in z]
    w = [0.0] * n
    contact = [False] * n
    f = [0.0] * n
    L = [0.0] * n
    pd = [0.0] * n
    pp = [0.0] * n
    ef = [0.0] * n
    td = [None] * n
    sep = [None] * n
    m = _start(z)
    if d[m] > 0.0:
        w[m], contact[m] = d[m], True                  # entering state of segment m-1
        for j in range(1, n + 1):
            i = (m - j) % n
            up = (i + 1) % n
            D = (z[i] - z[up]) / dx
            r = segment(d[up], D, dx, ells[i], w[up], contact[up], kp, v0)
            w[i], contact[i] = r["w_end"], r["exit_contact"]
            f[i], L[i] = r["force"], r["contact_length"]
            pd[i], pp[i], ef[i] = r["p_dissipated"], r["p_paper"], r["e_free"]
            td[i], sep[i] = r["touchdown"], r["separation"]
        if not contact[m]:
            raise AssertionError("the vertex of largest d must end its segment in contact")
    F = sum(f)
    Fx = sum(f[i] * (z[i] - z[(i + 1) % n]) / dx for i in range(n))
    return {"d": d, "w": w, "contact": contact, "f": f, "L": L, "p_dissipated": pd,
            "p_paper": pp, "e_free": ef, "touchdown": td, "separation": sep, "ell": ells,
            "F": F, "Fx": Fx, "mu": Fx / F if F > 0.0 else math.nan,
            "contact_length": sum(L), "n_contact": sum(contact),
            "P_dissipated": sum(pd), "P_paper": sum(pp), "E_free": sum(ef)}


def _solve_z0(total_force, FN, lo, hi, xtol):
    """brentq on the continuous, non-decreasing ``total_force(z0) - FN`` in ``[lo, hi]``."""
    return brentq(lambda x: total_force(x) - FN, lo, hi, xtol=xtol, rtol=4 * _EPS, maxiter=500)


def solve_force(z, dx, ell, kp, v0, FN, xtol=None, rtol=1e-10):
    """Force control: the ``z0`` with ``Σ f_i(z0) = FN``, by brentq on the continuous force.

    ``Σ f(z0)`` is 0 at ``z0 = -max z`` and continuous and non-decreasing; the upper bracket
    starts at the full-contact value ``FN/(k' dx n) - mean z`` (Eq. 49, the ``ℓD`` terms
    sum to 0 round the ring) and is doubled away from ``-max z`` until it holds ``FN``.

    Parameters
    ----------
    z, dx, ell, kp, v0
        As in :func:`steady_state`.
    FN : float
        Normal force [N], > 0.
    xtol : float, optional
        Absolute tolerance on ``z0`` [m]; default ``1e-16`` times the profile's span plus
        the full-contact ``z0``.
    rtol : float
        Relative force residual above which :class:`ConvergenceError` is raised.

    Returns
    -------
    z0 : float
        Rigid shift [m].
    state : dict
        :func:`steady_state` at ``z0``.
    """
    z = _profile(z)
    n = len(z)
    FN = check_finite_positive("FN", FN)
    kp = check_finite_positive("kp", kp)
    dx = check_finite_positive("dx", dx)
    lo = -max(z)
    z_fc = FN / (kp * dx * n) - sum(z) / n
    span = max(z) - min(z)
    if xtol is None:
        xtol = 1e-16 * (span + abs(z_fc)) + 1e-300

    def total(z0):
        return steady_state(z, dx, z0, ell, kp, v0)["F"]

    hi = max(z_fc, lo + span + abs(z_fc - lo) * 1e-3)
    for _ in range(200):
        if total(hi) >= FN:
            break
        hi = lo + 2.0 * (hi - lo)
    else:
        raise ConvergenceError("solve_force: no upper bracket for z0 found")
    z0 = _solve_z0(total, FN, lo, hi, xtol)
    state = steady_state(z, dx, z0, ell, kp, v0)
    if abs(state["F"] - FN) > rtol * FN:
        raise ConvergenceError(f"solve_force: force residual {state['F'] - FN!r} N exceeds "
                               f"rtol={rtol} of FN={FN}")
    return z0, state
