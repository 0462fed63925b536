"""Steady sliding of the Kelvin MDR chain over a rigid rough profile: :func:`slide`.

Conventions
-----------
The model: :doc:`/model/chain`, :doc:`/model/temperature`, :doc:`/model/full-contact`,
:doc:`/model/groups`.

* The rigid surface moves at ``v0`` in +x; in its frame the elastomer moves from site ``i+1``
  to site ``i`` in one step ``dt = dx/v0``.
* ``d_i = z_i + z0`` is the indentation (``z0`` = ``indentation``, the rigid shift of Eq. 19),
  ``w_i >= 0`` the deflection of the elastomer into the body.
* Site force ``f_i = k[(w_i + w_{i+1})/2 + τ_i (w_i - w_{i+1})/dt]`` in contact (Eqs. 13, 47).
* ``F_x = Σ f_i (z_i - z_{i+1})/dx`` (positive resists sliding), ``μ = F_x/F_N`` (Eqs. 20-21).
* Dimensionless inputs: ``vbar = v0 τ0/dx`` (Eq. 14), ``Fbar = F_N/(k h)`` (Eq. 51) with
  ``h`` the RMS height of the given profile.
* Power per site (Eqs. 43-44): ``paper`` (default) ``p_i = f_i (w_i - w_{i+1})/dt`` in contact,
  ``dissipated`` ``p_i = k τ_i ((w_i - w_{i+1})/dt)²``; free sites
  ``p_i = k (w_{i+1}² - w_i²)/(2 dt)``. Temperature ``T_i - T0 = p_i/(2 λ* dx)`` (Eq. 42).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from . import continuum_thermal, kernels, kernels_continuum
from .errors import ConvergenceError, ParameterError, check_finite_positive
from .material import Material
from .status import Status

FORCE_RTOL = 1e-10
MAX_PASSES = 200
POWER_MODELS = ("paper", "dissipated")
ELASTIC_TERMS = ("trapezoid", "paper")
SCHEMES = ("paper", "continuum")
CONDUCTANCES = ("winkler", "peclet")
#: fixed point of the Péclet-aware conductance: iterations and the change of the site
#: factors g (relative to their largest) below which the state is consistent with them
PECLET_MAXIT = 40
PECLET_TOL = 1e-9
#: Anderson mixing of the Péclet fixed point: differences of this many past iterates; joint
#: rounds without a new smallest residual after which that phase is given up (force-controlled
#: rounds: kernels_peclet.FORCED_STALL without halving it, kernels_peclet.PROGRESS; the
#: reference loop _peclet_loop: this many without halving it)
PECLET_DEPTH = 3
PECLET_STALL = 8
#: end the compiled fixed point's force-controlled rounds that return to an earlier round's
#: indentation and residual (:func:`mdrflash.kernels_peclet._returns`: the rounds cycle
#: through contact configurations); False keeps them going until the stall rules
PECLET_RETURNS = True
#: solve force-controlled Péclet-aware coupled rows with the compiled fixed point
#: (:func:`mdrflash.kernels_peclet.peclet_rows_paper`, paper scheme; the continuum scheme's
#: rows always take the loop); False runs the plain-Python loop :func:`_peclet_loop` (the
#: reference the tests compare it with)
PECLET_COMPILED = True


@dataclass
class SlideResult:
    """Steady state of one realisation. SI units; temperatures in kelvin.

    Attributes
    ----------
    mu : float
        Friction coefficient ``F_x/F_N`` (NaN without contact).
    normal_force : float
        Achieved normal force ``Σ f_i`` [N].
    tangential_force : float
        ``F_x`` [N].
    indentation : float
        Rigid shift ``z0`` [m].
    n_contact, contact_fraction : int, float
        ``N_c`` (sites in contact at their vertex) and ``N_c/N``.
    contact_length : float
        Measure of the contact set [m]: ``N_c dx`` for the paper scheme, the sum of the
        segments' contact parts for the continuum scheme.
    contact_slope : float
        RMS slope over the contact (Eq. 23; continuum: weighted by each segment's contact
        measure), NaN without contact.
    rms_slope : float
        Discrete RMS slope of the profile.
    vbar, Fbar : float
        Dimensionless velocity and normal force (achieved).
    force_residual : float or None
        ``(Σ f - F_N)/F_N`` for force control, None for displacement control.
    n_clipped : int
        Sites whose force was clipped at 0 (expected 0 with the trapezoidal term).
    converged : bool
        Whether every tolerance was met; ``status`` says why not.
    status : Status
        Outcome code (an int; :class:`mdrflash.status.Status`); ``status_message`` says it in
        words, ``status_site`` is the site it concerns (-1: none).
    iterations : int
        Number of exact ring passes used.
    w, f, contact : ndarray
        Deflection [m], site force [N], contact mask.
    p, T, tau : ndarray or None
        Site power [W], temperature [K], relaxation time [s] (``p`` always, ``T`` with λ*).
    dT_mean, dT_flash : float or None
        ``mean(T - T0)`` and ``max(T - T0)`` [K].
    residual : float or None
        Self-consistency: ``max_i |T_i - T0 - p_i/(2 λ* dx)| / T0``.
    energy_residual : float
        ``(F_x v0 - Σ p)/(F_x v0)`` for the chosen power model (NaN when ``F_x = 0``).
    released_power : float
        ``E_free`` [W]: elastic power released where the material is free (the free parts'
        ``k' v0 (w_a² - w_b²)/2``; paper scheme: the free sites' powers). With the continuum
        scheme ``Σ p = F_x v0`` exactly for the dissipated power and ``F_x v0 + E_free`` for
        the paper power.
    scheme : str
        ``"paper"`` (sites decide contact, §2) or ``"continuum"`` (exact between sites).
    contact_part : ndarray or None
        Continuum scheme: ``(n, 2)`` start and end [m] of segment ``i``'s contact part,
        measured from site ``i+1`` towards site ``i`` (NaN where there is none).
    contact_measure : ndarray or None
        Continuum scheme: contact length of each segment [m].
    power : str
        Site power model of the solve (``"paper"`` or ``"dissipated"``).
    profile : ndarray
        The profile ``z`` [m] that was solved (this row).
    material : Material
        The material of the solve.
    inputs : dict
        Keyword arguments that re-create the solve: ``slide(profile, dx, material,
        **inputs)`` (the target force of this row, in newtons).
    provenance : dict or None
        Provenance of a state read back with :func:`mdrflash.load_state`.
    conductance : str
        ``"winkler"`` or ``"peclet"`` (:func:`slide`).
    peclet_factor : ndarray or None
        With ``conductance="peclet"``: the factor ``g`` of every site's elastomer
        conductance (1 outside contacts) the state was solved with.
    peclet_residual : float
        Coupled solves with ``conductance="peclet"``: ``max |G - g|/max G``, G the factors of
        the returned state's own contacts and heat (at most ``PECLET_TOL`` = 1e-9 when
        converged); NaN otherwise.
    peclet_rounds : int
        Coupled solves with ``conductance="peclet"``: the rounds of the fixed point after
        the start (one thermal pass each while they are joint, a force-controlled re-solve
        after; docs: model/heat-3d, "Cost of the fixed point"); 0 otherwise.
    """

    mu: float
    normal_force: float
    tangential_force: float
    indentation: float
    n_contact: int
    contact_fraction: float
    contact_length: float
    contact_slope: float
    rms_slope: float
    vbar: float
    Fbar: float
    force_residual: float | None
    n_clipped: int
    converged: bool
    status: Status
    iterations: int
    velocity: float
    dx: float
    isothermal: bool
    power: str
    w: np.ndarray = field(repr=False)
    f: np.ndarray = field(repr=False)
    contact: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    T: np.ndarray | None = field(default=None, repr=False)
    tau: np.ndarray | None = field(default=None, repr=False)
    dT_mean: float | None = None
    dT_flash: float | None = None
    residual: float | None = None
    energy_residual: float = float("nan")
    status_site: int = -1
    released_power: float = float("nan")
    scheme: str = "paper"
    contact_part: np.ndarray | None = field(default=None, repr=False)
    contact_measure: np.ndarray | None = field(default=None, repr=False)
    profile: np.ndarray | None = field(default=None, repr=False)
    material: Material | None = field(default=None, repr=False)
    inputs: dict = field(default_factory=dict, repr=False)
    provenance: dict | None = field(default=None, repr=False)
    conductance: str = "winkler"
    peclet_factor: np.ndarray | None = field(default=None, repr=False)
    peclet_residual: float = float("nan")
    peclet_rounds: int = 0
    T_contact: np.ndarray | None = field(default=None, repr=False)
    T_free: np.ndarray | None = field(default=None, repr=False)
    contact_heat: np.ndarray | None = field(default=None, repr=False)
    free_jump: np.ndarray | None = field(default=None, repr=False)
    grazing_length: np.ndarray | None = field(default=None, repr=False)
    free_jumps: int = 0

    def save(self, path):
        """Write this state to ``path`` (``.npz``): :func:`mdrflash.save_state`."""
        from .state import save_state
        return save_state(self, path)

    @property
    def status_message(self):
        """The status in words, with the site it concerns."""
        return Status(self.status).describe(self.status_site)

    JSON_KEYS = ("mu", "normal_force", "tangential_force", "indentation", "n_contact",
                 "contact_fraction", "contact_slope", "rms_slope", "vbar", "Fbar",
                 "force_residual")
    THERMAL_KEYS = ("dT_mean", "dT_flash", "iterations", "residual", "energy_residual")

    def summary(self, thermal=None):
        """Scalar observables as a JSON-ready dict (NaN becomes None)."""
        keys = list(self.JSON_KEYS)
        if thermal or (thermal is None and self.T is not None):
            keys += list(self.THERMAL_KEYS)
        keys += [k for k in ("converged", "n_clipped", "contact_length", "energy_residual",
                             "released_power", "scheme", "iterations", "free_jumps")
                 if k not in keys]
        out = {"status": Status(self.status).label, "status_message": self.status_message}
        for key in keys:
            v = getattr(self, key)
            if isinstance(v, (np.floating, float)):
                v = float(v)
                v = None if not math.isfinite(v) else v
            elif isinstance(v, (np.integer,)):
                v = int(v)
            out[key] = v
        return out


def _as_profile(profile, copy=True):
    try:
        z = np.array(profile, dtype=np.float64, copy=True if copy else None)
    except (TypeError, ValueError):
        raise ParameterError("profile must be a numeric 1-D or 2-D array of heights [m]") from None
    if z.ndim not in (1, 2):
        raise ParameterError(f"profile must be 1-D (n,) or 2-D (realisations, n), got ndim={z.ndim}")
    if z.shape[-1] < 2:
        raise ParameterError(f"profile must have n >= 2 sites, got n={z.shape[-1]}")
    if z.ndim == 2 and z.shape[0] < 1:
        raise ParameterError("a 2-D profile must have at least one row")
    return np.ascontiguousarray(z)


def _one_of(names, values):
    given = [n for n, v in zip(names, values) if v is not None]
    if len(given) != 1:
        raise ParameterError(f"give exactly one of {', '.join(names)}; got "
                             f"{', '.join(given) if given else 'none'}")
    return given[0]


def slide(profile, dx, material, *, velocity=None, vbar=None, normal_force=None, Fbar=None,
          indentation=None, isothermal=True, power="paper", elastic_term="trapezoid",
          scheme="paper", conductance="winkler", rtol=FORCE_RTOL, strict=True, _table=False):
    """Steady sliding of the Kelvin chain over ``profile`` (:doc:`/model/chain`, :doc:`/model/temperature`).

    Parameters
    ----------
    profile : array_like, shape (n,) or (realisations, n)
        Rigid heights ``z`` [m], positive towards the elastomer, periodic.
    dx : float
        Site spacing [m], > 0.
    material : Material
        Elastomer (G, η0, ν; λ*, T0, Ũ for the thermal solve).
    velocity : float, optional
        Sliding velocity ``v0`` [m/s], > 0. Exclusive with ``vbar``.
    vbar : float, optional
        ``v0 τ0/dx`` (Eq. 14), > 0.
    normal_force : float, optional
        Target ``F_N`` [N], > 0 (force control). Exclusive with ``Fbar`` and ``indentation``.
    Fbar : float, optional
        ``F_N/(k h)`` (Eq. 51), > 0, with ``h`` the profile's RMS height (per row).
    indentation : float, optional
        Rigid shift ``z0`` [m] (displacement control).
    isothermal : bool
        True: viscosity fixed at η0 (temperatures are still evaluated when λ* is finite).
        False: every site's viscosity at its own temperature, solved self-consistently.
    power : {"paper", "dissipated"}
        Site power model (:doc:`/model/temperature`).
    elastic_term : {"trapezoid", "paper"}
        Elastic part of the contact force: ``(w_i + w_{i+1})/2`` (default) or ``w_i``
        (paper scheme only; the continuum scheme integrates the force exactly).
    scheme : {"paper", "continuum"}
        Discretisation: ``"paper"`` (default, the reproduction: contact decided at the
        sites, §2) or ``"continuum"`` (the same physics solved exactly between the sites on
        the piecewise-linear profile, §8: no force jumps, exact energy balance).
    conductance : {"winkler", "peclet"}
        Heat removal of a site: ``"winkler"`` (default, Eq. 38: ``2 λ* dx`` everywhere) or
        ``"peclet"``: the sites of each contact conduct ``2 dx λ_eff(g)``, ``g = T̄(0)/T̄(Pe)``
        of the contact's own heat at ``Pe = v0 a/(2κ)`` (half-width ``a``, the material's
        ``diffusivity`` κ; docs: model/heat-3d), combined with the counter body by the
        material's ``partition``; solved self-consistently with the contact extents.
    rtol : float
        Relative tolerance of the normal force, in (0, 1e-3].
    strict : bool
        Raise :class:`ConvergenceError` when the solve fails (default). With False a failed
        solve returns a result with ``converged=False`` and NaN observables.

    Returns
    -------
    SlideResult or list of SlideResult
        One result per row for a 2-D profile.
    """
    z = _as_profile(profile, copy=not _table)  # (a result keeps its row of the copy)
    dx = check_finite_positive("dx", dx)
    if not isinstance(material, Material):
        raise ParameterError("material must be a mdrflash.Material")
    if power not in POWER_MODELS:
        raise ParameterError(f"power must be one of {POWER_MODELS}, got {power!r}")
    if elastic_term not in ELASTIC_TERMS:
        raise ParameterError(f"elastic_term must be one of {ELASTIC_TERMS}, got {elastic_term!r}")
    if scheme not in SCHEMES:
        raise ParameterError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
    if scheme == "continuum" and elastic_term != "trapezoid":
        raise ParameterError("elastic_term='paper' is an option of scheme='paper' only (the "
                             "continuum scheme integrates the force over each segment)")
    if conductance not in CONDUCTANCES:
        raise ParameterError(f"conductance must be one of {CONDUCTANCES}, got {conductance!r}")
    if conductance == "peclet":
        if material.diffusivity is None:
            raise ParameterError("conductance='peclet' needs the elastomer's diffusivity "
                                 "(Material(diffusivity=...) [m^2/s], > 0)")
        if material.lambda_star is None or not math.isfinite(material.lambda_star):
            raise ParameterError("conductance='peclet' needs a finite conductivity "
                                 "(lambda_star or lambda_elastomer, in (0, inf))")
    rtol = check_finite_positive("rtol", rtol)
    if rtol > 1e-3:
        raise ParameterError(f"rtol must be in (0, 1e-3], got {rtol}")
    tau0 = material.relaxation_time
    if _one_of(("velocity", "vbar"), (velocity, vbar)) == "velocity":
        v0 = check_finite_positive("velocity", velocity)
        vb = v0 * tau0 / dx
    else:
        vb = check_finite_positive("vbar", vbar)
        v0 = vb * dx / tau0
    k = material.stiffness(dx)
    rows = z if z.ndim == 2 else z[None, :]
    nr, n = rows.shape
    slopes = np.empty((nr, n))
    ms = np.empty(nr, dtype=np.int64)
    h = np.empty(nr)
    if kernels.prepare_rows(rows, dx, slopes, ms, h):
        raise ParameterError("profile must be finite (no NaN or inf heights)")
    mode = _one_of(("normal_force", "Fbar", "indentation"), (normal_force, Fbar, indentation))
    if mode == "normal_force":
        FN = np.full(len(rows), check_finite_positive("normal_force", normal_force))
    elif mode == "Fbar":
        fb = check_finite_positive("Fbar", Fbar)
        if np.any(h == 0.0):
            raise ParameterError("Fbar needs a profile with non-zero RMS height; use normal_force")
        FN = fb * k * h
    else:
        try:
            z0_given = float(indentation)
        except (TypeError, ValueError):
            raise ParameterError(f"indentation must be a real number [m], got {indentation!r}") from None
        if not math.isfinite(z0_given):
            raise ParameterError(f"indentation must be finite, got {z0_given!r}")
        FN = None
    thermal_solve = not bool(isothermal)
    if thermal_solve and material.lambda_star is None:
        raise ParameterError("isothermal=False needs lambda_star (or lambda_elastomer) in the "
                             "Material, in (0, inf]")
    ctx = _Context(dx=dx, v0=v0, vbar=vb, k=k, tau0=tau0, material=material, power=power,
                   trap=1.0 if elastic_term == "trapezoid" else 0.0, rtol=rtol, strict=strict,
                   thermal=thermal_solve, scheme=scheme, conductance=conductance)
    solve = _solve_rows if scheme == "paper" else _solve_rows_continuum
    results = solve(rows, slopes, ms, h, FN, None if FN is not None else z0_given, ctx,
                    table=_table)
    return results if z.ndim == 2 or _table else results[0]


def slide_observables(profile, dx, material, **kwargs):
    """The scalar observables of :func:`slide` for every row, as arrays, without the site
    arrays: what a sweep stores (:doc:`/guide/sweeps`), with less work per row.

    Takes the arguments of :func:`slide`. Returns a dict of 1-D arrays, one entry per row of
    ``profile`` (a 1-D profile is one row), named as the :class:`SlideResult` attributes
    ``mu, normal_force, tangential_force, indentation, n_contact, contact_fraction,
    contact_length, contact_slope, rms_slope, Fbar, force_residual, n_clipped, converged,
    status, status_site, iterations, dT_mean, dT_flash, residual, energy_residual,
    released_power, free_jumps``; each is bit for bit the attribute of ``slide``'s result, with NaN
    where that is None (no λ*, no thermal solve, displacement control). ``strict`` as in
    :func:`slide`.
    """
    return slide(profile, dx, material, _table=True, **kwargs)


@dataclass
class _Context:
    dx: float
    v0: float
    vbar: float
    k: float
    tau0: float
    material: Material
    power: str
    trap: float
    rtol: float
    strict: bool
    thermal: bool
    scheme: str = "paper"
    conductance: str = "winkler"

    @property
    def dt(self):
        return self.dx / self.v0

    @property
    def max_passes(self):
        return MAX_PASSES

    @property
    def free_conductivity(self):
        """λ_f [W/(m K)] of heat released in free material: the elastomer's (λ* when only λ*
        is given); it meets no interface (docs: model/heat-3d, "Heat partition")."""
        mat = self.material
        return mat.lambda_elastomer if mat.lambda_elastomer is not None else mat.lambda_star

    @property
    def free_differs(self):
        """True where free material conducts otherwise than contacts (λ_f ≠ λ*)."""
        lam = self.material.lambda_star
        return lam is not None and self.free_conductivity != lam

    @property
    def free_coupling(self):
        """``K = k/(dt C T0)`` of free sites, ``C = 2 λ_f dx`` (0 for λ_f = inf)."""
        lam = self.free_conductivity
        if math.isinf(lam):
            return 0.0
        return 1.0 / (2.0 * lam * self.dx * self.material.T0) * self.k / self.dt

    @property
    def peclet(self):
        return self.conductance == "peclet"

    def site_conductance(self, g):
        """Site conductances ``C_i = 2 dx λ_eff(g_i)`` [W/K] for Péclet factors ``g``."""
        return 2.0 * self.dx * self.material.contact_conductivity(g)

    @property
    def coupling(self):
        """``K = k/(dt C T0)`` of the Winkler conductance ``C = 2 λ* dx``, computed as the
        kernels' callers do (so that sites with ``g = 1`` keep it bit for bit)."""
        mat = self.material
        return 1.0 / (2.0 * mat.lambda_star * self.dx * mat.T0) * self.k / self.dt

    def site_coupling(self, g):
        """Per-site ``K_i = K λ*/λ_eff(g_i)`` (exactly ``K`` where ``g_i = 1``; evaluated on
        the other sites only, the contacts: a few % of the ring)."""
        K = self.coupling
        out = np.full(g.shape, K)
        idx = np.flatnonzero(g != 1.0)
        if idx.size:
            out[idx] = K * self.material.lambda_star / self.material.contact_conductivity(g[idx])
        return out


def _conductance_arrays(ctx, nr, n, peclet_batch):
    """``(Inv, G)`` of a batch of rows: the inverse site conductances [K/W] (one column for
    the Winkler conductance, 0 without a conductivity) and the Péclet factors (None for
    Winkler); left empty for the compiled Péclet fixed point, which fills both."""
    if peclet_batch:
        return np.empty((nr, n)), np.empty((nr, n))
    lam = ctx.material.lambda_star
    Inv = np.full((nr, n if ctx.peclet else 1),
                  1.0 / (2.0 * lam * ctx.dx) if lam is not None else 0.0)
    return Inv, (np.ones((nr, n)) if ctx.peclet else None)


def _solve_rows(rows, slopes, ms, h, FN, z0_given, ctx, table=False):
    nr, n = rows.shape
    x0 = 1.0 / ctx.vbar  # dt/τ0
    e = math.exp(-x0)
    tdt = ctx.vbar  # τ0/dt
    W = np.empty((nr, n))
    S = np.empty((nr, n)) if ctx.thermal else None  # dw/dz0, used by the thermal pass only
    Fo = np.empty((nr, n))
    C = np.empty((nr, n), dtype=np.bool_)
    out = np.empty((nr, 6))
    mat = ctx.material
    lam = mat.lambda_star
    temps = lam is not None
    Pw = np.empty((nr, n))
    Tau = np.empty((nr, n))
    Tt = np.empty((nr, n if temps else 0))
    summ = np.empty((nr, 7))
    vl = mat.viscosity_law_tuple()
    peclet_batch = ctx.thermal and ctx.peclet and FN is not None and PECLET_COMPILED
    Inv, G = _conductance_arrays(ctx, nr, n, peclet_batch)
    Pres = np.full(nr, np.nan)
    rounds = np.zeros(nr, dtype=np.int64)
    Theta = np.empty((nr, n if ctx.thermal else 0))
    bad = np.full(nr, -1)
    if FN is not None and not ctx.thermal and not ctx.peclet and not ctx.free_differs:
        # the common case: solve, state and summary of every row in one compiled call
        kernels.solve_force_batch_summary(rows, slopes, ms, e, tdt, ctx.k, ctx.trap, FN,
                                          ctx.rtol, MAX_PASSES, W, Fo, C, out, ctx.dx,
                                          ctx.tau0, vl, ctx.dt, ctx.power == "dissipated",
                                          temps, Inv[0], mat.T0, Pw, Tau, Tt, summ)
    else:
        if FN is not None:
            kernels.solve_force_batch(rows, slopes, ms, e, tdt, ctx.k, ctx.trap, FN, ctx.rtol,
                                      MAX_PASSES, W, Fo, C, out)
        else:
            for r in range(nr):
                F, _, Fx, ncl = kernels.ring_sums(rows[r], slopes[r], z0_given, ms[r], e, tdt,
                                                  ctx.k, ctx.trap)
                kernels.ring_state(rows[r], z0_given, ms[r], e, tdt, ctx.k, ctx.trap, W[r],
                                   Fo[r], C[r])
                out[r] = (z0_given, F, Fx, ncl, 1, kernels.ST_OK)
        if peclet_batch:
            # the whole fixed point of every row in one compiled call
            Pres[:], rounds[:] = _peclet_batch_paper(ctx, rows, slopes, ms, FN, W, S, Fo, C,
                                                     Theta, out, bad, G, Inv)
        elif ctx.thermal:
            for r in range(nr):
                fr = None if FN is None else FN[r]
                # (a Péclet row starts from the Winkler state: starting from the factors of
                # the isothermal state, as the continuum scheme does, cost the paper scheme
                # more passes where its contact set jumps: 153 -> 259 per row at v̄ = 10,
                # F̄ = 50, bench_peclet)
                # (a Péclet row's re-solves keep the window of a thermal force jump while its
                # brackets hold: edges, kernels.solve_force_thermal)
                edges = np.full(5, np.nan) if ctx.peclet else np.empty(0)
                out[r], bad[r] = _thermal_row(rows[r], slopes[r], ms[r], out[r], fr, ctx, W[r],
                                              S[r], Fo[r], C[r], Theta[r], edges=edges)
                if ctx.peclet:
                    def resolve(Kc, prev, r=r, fr=fr, edges=edges):
                        return _thermal_row(rows[r], slopes[r], ms[r], prev, fr, ctx, W[r],
                                            S[r], Fo[r], C[r], Theta[r], Kc=Kc, edges=edges)

                    def heat(g, r=r):  # a self-consistent state: p = (θ - 1) C T0
                        return (Theta[r] - 1.0) * ctx.site_conductance(g) * mat.T0

                    out[r], bad[r], g, Pres[r], rounds[r] = _peclet_loop(
                        ctx, resolve, heat, C[r], lambda: None, out[r], bad[r],
                        np.ones(rows.shape[1]))
                    G[r] = g
                    Inv[r] = 1.0 / ctx.site_conductance(g)
        if ctx.free_differs and temps:
            # free sites conduct into the elastomer alone (λ_f), contact sites with λ*
            if Inv.shape[1] == 1:
                Inv = np.broadcast_to(Inv, (nr, n)).copy()
            Inv[~C] = 1.0 / (2.0 * ctx.free_conductivity * ctx.dx)
        kernels.state_summary_batch(rows, ctx.dx, W, Fo, C, Theta, ctx.tau0, vl, ctx.k,
                                    ctx.dt, ctx.power == "dissipated", temps, Inv, mat.T0, Pw,
                                    Tau, Tt, summ)
        if ctx.peclet and not ctx.thermal:
            _peclet_isothermal(ctx, Pw, C, None, Tt, summ, Inv, (3, 4), G)
    obs = _observables(ctx, h, FN, out[:, 0], out[:, 1], out[:, 2], out[:, 4], out[:, 5], bad,
                       Pw.sum(axis=1), summ[:, 0], summ[:, 0] * ctx.dx, summ[:, 1], summ[:, 2],
                       summ[:, 3], summ[:, 4], summ[:, 5], summ[:, 6], out[:, 3], n)

    def arrays(r):
        return dict(w=W[r], f=Fo[r], contact=C[r], p=Pw[r], tau=Tau[r],
                    T=Tt[r] if temps else None, peclet_factor=None if G is None else G[r],
                    peclet_residual=float(Pres[r]), peclet_rounds=int(rounds[r]))

    return _finish(ctx, rows, FN, out[:, 0], obs, table, arrays)


def _peclet_kernel_args(ctx):
    """Arguments shared by the compiled Péclet fixed points: the factor table, its grid and
    the bounds of :func:`mdrflash.conduction.site_peclet_factors`."""
    from . import conduction
    _, lnpe, dyn = conduction._peclet_table()
    mat = ctx.material
    return (ctx.dx, ctx.v0, mat.diffusivity, float(lnpe[0]), float(lnpe[1] - lnpe[0]), dyn,
            conduction.SIGNED_HEAT_MIN, conduction.PECLET_CHAIN_MAX)


def _revisit():
    """The return rule of the compiled fixed point's force-controlled rounds
    (:data:`mdrflash.kernels_peclet.REVISIT`; :data:`PECLET_RETURNS` False: off)."""
    from .kernels_peclet import REVISIT
    return (float(REVISIT[0]), float(REVISIT[1])) if PECLET_RETURNS else (-1.0, -1.0)


def _peclet_batch_paper(ctx, rows, slopes, ms, FN, W, S, Fo, C, Theta, out, bad, G, Inv):
    """Péclet-aware coupled rows of the paper scheme from their isothermal states (in ``W,
    Fo, C, out``): :func:`mdrflash.kernels_peclet.peclet_rows_paper` (fills the factors ``G``
    and the inverse site conductances ``Inv``). Returns the residuals and the rounds per row;
    refuses a contact Péclet number above the table's range."""
    from . import conduction
    from .kernels_peclet import peclet_rows_paper
    mat = ctx.material
    nr = rows.shape[0]
    Pres = np.full(nr, np.nan)
    rounds = np.zeros(nr, dtype=np.int64)
    r_bad, pe = peclet_rows_paper(
        rows, slopes, ms, ctx.k, ctx.trap, 1.0 / ctx.vbar, mat.viscosity_law_tuple(),
        ctx.coupling, ctx.free_coupling, ctx.power == "paper", FN, ctx.rtol, MAX_PASSES, ctx.tau0, ctx.dt,
        ctx.power == "dissipated", 1.0 / (2.0 * mat.lambda_star * ctx.dx * mat.T0),
        _warm_start_max(mat), *_peclet_kernel_args(ctx), mat.conductivity_law_tuple(), mat.T0,
        PECLET_TOL, PECLET_MAXIT, PECLET_DEPTH, PECLET_STALL, _revisit(), W, S, Fo, C, Theta,
        out, bad, G, Pres, rounds, Inv)
    if r_bad >= 0:
        conduction.check_chain_peclet(pe)
    return Pres, rounds


def _thermal_row(z, slope, m, out_prev, FN, ctx, w, s, f, c, theta, Kc=None, edges=None):
    """Self-consistent thermal state of one row; fills ``theta``. Without ``Kc`` from the
    row's isothermal state (``w, f, c`` on entry, warm start from its temperatures), with
    ``Kc`` (per-site couplings) from the previous thermal state (``theta`` the warm start,
    its indentation the start). ``edges`` (5 values) records the window of a thermal force
    jump and is the hint of the next solve (:func:`mdrflash.kernels.solve_force_thermal`).
    Returns ``((z0, F, Fx, n_clipped, passes, status), bad_site)``, the passes of
    ``out_prev`` included."""
    mat = ctx.material
    cth = 1.0 / (2.0 * mat.lambda_star * ctx.dx * mat.T0)
    cth_k_dt = ctx.free_coupling  # free sites; contact sites: Kc where given, else the same
    x0 = 1.0 / ctx.vbar
    paper = ctx.power == "paper"
    vl = mat.viscosity_law_tuple()
    z0_prev, passes_prev = out_prev[0], out_prev[4]
    if Kc is None:
        Kc = np.full(z.shape[0], ctx.coupling) if ctx.free_differs else np.empty(0)
        # warm start: the temperatures of the isothermal state (w, f, c hold it on entry)
        kernels.warm_start(w, f, c, ctx.tau0, ctx.k, ctx.dt, ctx.power == "dissipated", cth,
                           _warm_start_max(mat), theta)
    if FN is None:
        F, _, Fx, ncl, st, bad, _, _ = kernels.thermal_pass(
            z, slope, z0_prev, m, ctx.k, ctx.trap, x0, vl, cth_k_dt, Kc, paper, theta,
            w, s, f, c)
        return (z0_prev, F, Fx, ncl, passes_prev + 1, st), bad
    z0, F, Fx, ncl, passes, st, bad = kernels.solve_force_thermal(
        z, slope, m, ctx.k, ctx.trap, x0, vl, cth_k_dt, Kc, paper, FN, z0_prev,
        ctx.rtol, MAX_PASSES, theta, w, s, f, c, np.empty(0) if edges is None else edges)
    return (z0, F, Fx, ncl, passes_prev + passes, st), bad


def _anderson_step(Hg, HG, cand, count, g, G):
    """Next factors of the Péclet fixed point ``g = G(g)`` by Anderson mixing over the last
    iterates (``Hg``, ``HG``: one row of :data:`PECLET_DEPTH` + 1 per site, the last ``count``
    columns the factors solved with and those their states produced, kept for the sites
    marked in ``cand``, those where some factor was not 1; ``(g, G)`` is appended). Returns
    ``(next factors, new count)``; compiled: :func:`mdrflash.kernels_peclet.anderson_push_step`.

    With one iterate it is the plain step ``G``. Otherwise it takes ``G_k - ΔG γ`` with ``γ``
    minimising ``|f_k - Δf γ|`` (``f = G - g``, ``Δ`` the differences of successive iterates):
    for a fixed point that contracts with an alternating sign (a site whose contact part
    grows with its own factor: measured factors -0.5 to -0.6 per step) plain iteration needs
    ~20 steps, this 6-10 (depth 3; depths 4-5 measured the same, 1 worse; restarting the
    history where the residual grows was worse too). Sites whose factor is the same in every
    iterate keep it exactly (so sites outside contacts keep g = 1 bit for bit). The mixing's
    correction is limited to the size of the current residual (a trust region: measured 4
    instead of 5 non-converged rows of 20 at v̄ = 10, F̄ = 50, κ = 1e-9, continuum), and a step
    that is not finite or not positive falls back to the plain one. (In NumPy this step cost
    about 0.4 ms a round at n = 5000, as much as two ring passes: docs/model/heat-3d.md.)"""
    from .kernels_peclet import anderson_push_step
    out = np.empty_like(G)
    count = anderson_push_step(Hg, HG, count, g, G, cand, out)
    return out, count


def _site_factors(ctx, contact, p, part, ramp=None):
    """Péclet factors of a state's contacts (``contact``/``part``) and site powers ``p`` [W]
    (:func:`mdrflash.conduction.site_peclet_factors` with the row's spacing, velocity and
    diffusivity): the iterates of :func:`_peclet_loop` and, for the continuum scheme, its
    start from the isothermal state."""
    from . import conduction
    return conduction.site_peclet_factors(contact, p, ctx.dx, ctx.v0, ctx.material.diffusivity,
                                          part, ramp=ramp)


def _peclet_loop(ctx, resolve, heat, contact, part, out_row, bad, g_start):
    """Fixed point of the Péclet-aware conductance for one coupled row, in plain Python with
    a force-controlled re-solve every round: the reference of the compiled fixed point
    (:func:`mdrflash.kernels_peclet.peclet_rows_paper`, which the paper scheme's
    force-controlled rows use; ``PECLET_COMPILED = False`` selects this one), the solver of
    the continuum scheme's rows (:func:`_peclet_continuum`) and of rows at a given
    indentation.

    ``heat(g)`` gives the site powers [W] of the current state (solved with factors ``g``),
    ``contact``/``part()`` its contacts, ``resolve(Kc, out_row)`` re-solves the row with the
    per-site couplings ``Kc`` from the current state; ``out_row`` is the state solved with
    ``g_start`` (all 1: the Winkler state, for both schemes). Iterates, with Anderson mixing over the
    last :data:`PECLET_DEPTH` iterates (:func:`_anderson_step`), until the factors of the
    state it produced equal (to :data:`PECLET_TOL`) those it was solved with. Returns
    ``(out_row, bad, g, residual)``: ``residual = max |G(g) - g|/max G(g)`` of the returned
    state (G: the factors of its own contacts and heat). A row whose factors do not settle
    in :data:`PECLET_MAXIT` iterations, or in :data:`PECLET_STALL` rounds without progress (a
    residual below :data:`mdrflash.kernels_peclet.PROGRESS` times that of the last round
    that made progress; the paper scheme's contact set is discrete: the mixing then hops
    between configurations), or whose factors ``G`` alternate between two values
    (two contact configurations, each giving the other's factors: e.g. two contacts that
    merge with one conductance and split with the other — the factor of a contact jumps where
    it merges, and a fixed point need not exist), gets status ``ITERATION_LIMIT`` and its
    residual. The method, its cost per round and what was measured not to pay (a looser force
    tolerance in the intermediate rounds, a looser :data:`PECLET_TOL`):
    :doc:`/model/heat-3d` ("Self-consistency", "Cost of the fixed point").
    """
    from .kernels_peclet import PROGRESS, round_residuals
    g = np.asarray(g_start, dtype=float)
    Hg = np.ones((g.size, PECLET_DEPTH + 1))  # the last iterates: factors solved with,
    HG = np.ones_like(Hg)  # and those their states produced (oldest first)
    cand = np.zeros(g.size, dtype=np.bool_)  # sites kept in them: some factor was not 1
    count = 0
    best, since = np.inf, 0
    residual = np.nan
    rounds = 0
    for _ in range(PECLET_MAXIT):
        if int(out_row[5]) not in (kernels.ST_OK, kernels.ST_JUMP, kernels.ST_THERMAL_JUMP):
            return out_row, bad, g, residual, rounds
        pt = part()
        g_new = _site_factors(ctx, contact, heat(g), pt, ramp=None if pt is None else 0.0)
        residual, two_back = round_residuals(HG, count, g, g_new)
        if residual <= PECLET_TOL:
            return out_row, bad, g, residual, rounds
        if two_back <= PECLET_TOL:
            break  # G alternates between two contact configurations: no fixed point between them
        if residual < PROGRESS * best:
            best, since = residual, 0
        else:
            since += 1
            if since >= PECLET_STALL:
                break  # no progress: the mixing hops between discrete contact configurations
        g, count = _anderson_step(Hg, HG, cand, count, g, g_new)
        out_row, bad = resolve(ctx.site_coupling(g), out_row)
        rounds += 1
    out_row = np.array(out_row, dtype=float)
    out_row[5] = kernels.ST_MAXIT
    return out_row, bad, g, residual, rounds


def _peclet_isothermal(ctx, Pw, C, parts, Tt, summ, Inv, cols, G):
    """Temperatures of isothermal rows with the Péclet-aware conductance (no feedback on
    the mechanics): per row the contacts' factors from its powers, then ``T = T0 + p/C_i``;
    ``cols`` = the summary's (dT_mean, dT_flash) columns."""
    from . import conduction
    mat = ctx.material
    for r in range(Pw.shape[0]):
        g = conduction.site_peclet_factors(C[r], Pw[r], ctx.dx, ctx.v0, mat.diffusivity,
                                           None if parts is None else parts[r])
        G[r] = g
        Inv[r] = 1.0 / ctx.site_conductance(g)
        if ctx.free_differs:
            Inv[r][~C[r]] = 1.0 / (2.0 * ctx.free_conductivity * ctx.dx)
        Tt[r] = mat.T0 + Pw[r] * Inv[r]
        summ[r, cols[0]] = float(np.mean(Tt[r] - mat.T0))
        summ[r, cols[1]] = float(np.max(Tt[r] - mat.T0))


def _warm_start_max(mat):
    """Upper clip of the warm-start temperatures θ: below Ũ for the activation law (where τ
    falls with T), 10 otherwise."""
    if mat.viscosity_law == "activation" and mat.activation > 1:
        return min(mat.activation, 10.0)
    return 10.0


def site_power(w, f, contact, tau, k, dt, model):
    """Power per site [W] from a steady state (:doc:`/model/temperature`).

    Parameters
    ----------
    w, f : ndarray
        Deflection [m] and site force [N].
    contact : ndarray of bool
        Contact mask.
    tau : float or ndarray
        Relaxation time(s) [s].
    k : float
        Spring constant [N/m].
    dt : float
        Time step ``dx/v0`` [s].
    model : {"paper", "dissipated"}
    """
    wu = np.roll(w, -1)
    rate = (w - wu) / dt
    free = k * (wu * wu - w * w) / (2.0 * dt)
    if model == "paper":
        pc = f * rate
    else:
        pc = k * tau * rate * rate
    return np.where(contact, pc, free)


def _inputs(ctx, FN, z0):
    """Keyword arguments of :func:`slide` that re-create a row's solve."""
    d = dict(velocity=ctx.v0, isothermal=not ctx.thermal, power=ctx.power, scheme=ctx.scheme,
             elastic_term="trapezoid" if ctx.trap == 1.0 else "paper", rtol=ctx.rtol,
             conductance=ctx.conductance)
    if FN is None:
        d["indentation"] = float(z0)
    else:
        d["normal_force"] = float(FN)
    return d


def _observables(ctx, h, FN, z0, F, Fx, passes, st, bad, ptot, nc, contact_length, rms, cs,
                 dT_mean, dT_flash, residual, released, ncl, n):
    """Scalar observables of a solved batch, one entry per row (status, residuals, the
    handling of failed rows): what :class:`SlideResult` holds and a sweep stores.

    Every input is an array over the rows (``FN`` None for displacement control); the
    summary's temperature columns are ignored without λ*, its residual without the thermal
    solve (the entries are then NaN). Rows whose solve failed (iteration limit, no
    consistent contact set, no admissible temperature) get NaN ``mu``,
    ``tangential_force``, ``indentation``, ``contact_slope`` and temperatures; with
    ``ctx.strict`` the first of them raises :class:`ConvergenceError` instead.
    """
    nr = z0.shape[0]
    temps = ctx.material.lambda_star is not None
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(F > 0, Fx / F, np.nan)
        fxv = Fx * ctx.v0
        e_res = np.where(Fx != 0, (fxv - ptot) / fxv, np.nan)
        force_res = np.full(nr, np.nan) if FN is None else (F - FN) / FN
        Fbar = np.where(h > 0, F / (ctx.k * h), np.nan)
    jump = (st == kernels.ST_JUMP) | (st == kernels.ST_THERMAL_JUMP)
    ok = (st == kernels.ST_OK) | (jump & (np.abs(force_res) <= ctx.rtol))
    at_site = ((st == kernels.ST_INCONSISTENT) | (st == kernels.ST_NO_TEMPERATURE)
               | (st == kernels.ST_THERMAL_JUMP))
    site = np.where(at_site & (bad >= 0), bad, -1)
    failed = ~ok & ((st == kernels.ST_MAXIT) | (st == kernels.ST_INCONSISTENT)
                    | (st == kernels.ST_NO_TEMPERATURE))
    if ctx.strict and failed.any():
        r = int(np.flatnonzero(failed)[0])
        fr = None if FN is None else float(force_res[r])
        raise ConvergenceError(f"slide did not converge: "
                               f"{Status(int(st[r])).describe(int(site[r]))}; force residual "
                               f"{fr}, {int(passes[r])} passes")
    nan = np.full(nr, np.nan)
    n_contact = nc.astype(np.int64)
    out = dict(
        mu=np.where(failed, np.nan, mu), normal_force=np.asarray(F, dtype=float),
        tangential_force=np.where(failed, np.nan, Fx),
        indentation=np.where(failed, np.nan, z0),
        n_contact=n_contact, contact_fraction=n_contact / n,
        contact_length=np.asarray(contact_length, dtype=float),
        contact_slope=np.where(failed, np.nan, cs), rms_slope=np.asarray(rms, dtype=float),
        Fbar=Fbar, force_residual=force_res, n_clipped=np.asarray(ncl).astype(np.int64),
        converged=ok, status=st.astype(np.int64), status_site=site,
        iterations=passes.astype(np.int64),
        dT_mean=np.where(failed, np.nan, dT_mean) if temps else nan,
        dT_flash=np.where(failed, np.nan, dT_flash) if temps else nan,
        residual=np.asarray(residual, dtype=float) if temps and ctx.thermal else nan,
        energy_residual=e_res, released_power=np.asarray(released, dtype=float),
        free_jumps=np.zeros(nr, dtype=np.int64))
    return out


def _finish(ctx, rows, FN, z0, obs, table, arrays):
    """The rows' results: ``obs`` (:func:`_observables`) as a table of arrays, or one
    :class:`SlideResult` per row with its site arrays ``arrays(r)`` (``z0``: the solved
    indentations, for the inputs that re-create a row)."""
    if table:
        return obs
    temps = ctx.material.lambda_star is not None
    col = {name: v.tolist() for name, v in obs.items()}  # Python scalars, value for value
    z0 = z0.tolist()
    same = dict(vbar=ctx.vbar, velocity=ctx.v0, dx=ctx.dx, isothermal=not ctx.thermal,
                power=ctx.power, scheme=ctx.scheme, material=ctx.material,
                conductance=ctx.conductance)
    results = []
    for r in range(rows.shape[0]):
        fr = None if FN is None else col["force_residual"][r]
        results.append(SlideResult(
            mu=col["mu"][r], normal_force=col["normal_force"][r],
            tangential_force=col["tangential_force"][r], indentation=col["indentation"][r],
            n_contact=col["n_contact"][r], contact_fraction=col["contact_fraction"][r],
            contact_length=col["contact_length"][r], contact_slope=col["contact_slope"][r],
            rms_slope=col["rms_slope"][r], Fbar=col["Fbar"][r], force_residual=fr,
            n_clipped=col["n_clipped"][r], converged=col["converged"][r],
            status=Status(col["status"][r]), iterations=col["iterations"][r],
            dT_mean=col["dT_mean"][r] if temps else None,
            dT_flash=col["dT_flash"][r] if temps else None,
            residual=col["residual"][r] if temps and ctx.thermal else None,
            energy_residual=col["energy_residual"][r], status_site=col["status_site"][r],
            released_power=col["released_power"][r], profile=rows[r],
            inputs=_inputs(ctx, None if FN is None else FN[r], z0[r]), **same, **arrays(r)))
    return results


# --------------------------------------------------------------------------------------
# continuum scheme (§8)
# --------------------------------------------------------------------------------------

def _solve_rows_continuum(rows, slopes, ms, h, FN, z0_given, ctx, table=False):
    """The continuum scheme's rows: isothermal mechanics from
    :mod:`mdrflash.kernels_continuum`, thermal states and every temperature pointwise
    (:mod:`mdrflash.continuum_thermal`, docs: model/continuum-thermal)."""
    KC = kernels_continuum
    CT = continuum_thermal
    nr, n = rows.shape
    t = ctx.vbar  # τ0/dt
    paper = ctx.power == "paper"
    mat = ctx.material
    pscale = ctx.k / ctx.dt
    temps = mat.lambda_star is not None
    vl = mat.viscosity_law_tuple()
    bad = np.full(nr, -1)
    G = np.ones((nr, n)) if ctx.peclet else None
    Pres = np.full(nr, np.nan)
    rounds = np.zeros(nr, dtype=np.int64)
    njumps = np.zeros(nr, dtype=np.int64)
    site = {}
    if not ctx.thermal:
        W = np.empty((nr, n))
        Fo = np.empty((nr, n))
        C = np.empty((nr, n), dtype=np.bool_)
        Lo = np.empty((nr, n))
        Po = np.empty((nr, n))
        So = np.empty((nr, n, 2))
        out = np.empty((nr, 6))
        Tau = np.empty((nr, n))
        Tt = np.empty((nr, n if temps else 0))
        summ = np.empty((nr, 7))
        Inv = np.zeros((nr, 1))
        if FN is not None:
            KC.solve_force_batch_summary(rows, slopes, ms, t, ctx.k, paper, FN, ctx.rtol,
                                         MAX_PASSES, W, Fo, C, Lo, Po, So, out, ctx.dx, ctx.tau0,
                                         vl, pscale, Inv[0], mat.T0, False, Tau, Po, Tt, summ)
        else:
            for r in range(nr):
                F, _, Fx, Et, st = KC.ring_pass(rows[r], slopes[r], z0_given, ms[r], t, ctx.k,
                                                W[r], Fo[r], C[r], Lo[r], Po[r], So[r], paper)
                out[r] = (z0_given, F, Fx, Et, 1, st)
            KC.state_summary_batch(rows, ctx.dx, C, Lo, Po, np.empty((nr, 0)), ctx.tau0, vl,
                                   pscale, Inv, mat.T0, False, Tau, Po, Tt, summ, So)
        Pw = Po
        if temps:
            # temperatures where the heat is, at the viscosity η0 (the mechanics stay the
            # isothermal kernels'); Péclet-aware: the factors of the contacts' own heat
            Kc_rows = None
            z0s = out[:, 0]
            arr, res = CT.rows_at(ctx, rows, slopes, ms, z0s, isothermal=True)
            if ctx.peclet:
                for r in range(nr):
                    G[r] = _site_factors(ctx, C[r], CT.factor_heat(ctx, arr["contact_heat"][r],
                                                                     Lo[r]), So[r], ramp=0.0)
                Kc_rows = ctx.site_coupling(G.ravel()).reshape(G.shape)
                arr, res = CT.rows_at(ctx, rows, slopes, ms, z0s, Kc_rows, isothermal=True)
            Tt[:] = arr["T"]
            ps = CT.summary(ctx, rows, arr, res[:, 5], res[:, 0], Kc_rows)
            summ[:, 4:6] = ps[:, 4:6]
            site = {key: arr[key] for key in CT.SITE_FIELDS}
            njumps[:] = res[:, 9]
    else:
        if FN is not None:
            arr, res = CT.coupled_rows(ctx, rows, slopes, ms, FN)
        else:
            arr, res = CT.rows_at(ctx, rows, slopes, ms, np.full(nr, z0_given))
        Kc_rows = None
        if ctx.peclet:
            Kc_rows = _peclet_continuum(ctx, rows, slopes, ms, FN, arr, res, G, Pres, rounds)
        W, Fo, C, Lo, So, Pw, Tt = (arr[key] for key in ("w", "f", "contact", "contact_measure",
                                                         "contact_part", "p", "T"))
        site = {key: arr[key] for key in CT.SITE_FIELDS}
        summ = CT.summary(ctx, rows, arr, res[:, 5], res[:, 0], Kc_rows)
        out = np.column_stack([res[:, 0], res[:, 1], res[:, 3], res[:, 4], res[:, 6],
                               res[:, 7]])
        bad[:] = res[:, 8]
        njumps[:] = res[:, 9]
        # relaxation time per site: at the segment's mean temperature
        from .pointwise_law import _phi_np
        Tau = ctx.tau0 * _phi_np(np.maximum(Tt / mat.T0, vl[3] * (1 + 1e-12)), vl)
    obs = _observables(ctx, h, FN, out[:, 0], out[:, 1], out[:, 2], out[:, 4], out[:, 5], bad,
                       Pw.sum(axis=1), summ[:, 0], summ[:, 1], summ[:, 2], summ[:, 3],
                       summ[:, 4], summ[:, 5], summ[:, 6], pscale * out[:, 3], np.zeros(nr), n)
    obs["free_jumps"][:] = njumps

    def arrays(r):
        extra = {key: v[r] for key, v in site.items()}
        return dict(w=W[r], f=Fo[r], contact=C[r], p=Pw[r], tau=Tau[r],
                    T=Tt[r] if temps else None, contact_part=So[r], contact_measure=Lo[r],
                    peclet_factor=None if G is None else G[r], peclet_residual=float(Pres[r]),
                    peclet_rounds=int(rounds[r]), free_jumps=int(njumps[r]), **extra)

    return _finish(ctx, rows, FN, out[:, 0], obs, table, arrays)


def _peclet_continuum(ctx, rows, slopes, ms, FN, arr, res, G, Pres, rounds):
    """Péclet-aware coupled continuum rows (pointwise temperatures): per row the fixed point
    of the contact factors (:func:`_peclet_loop`) from the Winkler state in ``arr``/``res``,
    each round a force-controlled re-solve with the contact couplings ``K λ*/λ_eff(g)``;
    ``arr``, ``res``, ``G``, ``Pres``, ``rounds`` are updated in place. Returns the rows'
    contact couplings. Rows at a given indentation (``FN`` None) are re-solved there."""
    CT = continuum_thermal
    nr, n = rows.shape
    Kc_rows = np.empty((nr, n))
    for r in range(nr):
        def store(OUT, rr, r=r):
            one = CT._unpack(ctx, OUT[None])
            for key, v in one.items():
                arr[key][r] = v[0]
            res[r] = rr

        def resolve(Kc, prev, r=r):
            if FN is None:
                a1, r1 = CT.rows_at(ctx, rows[r:r + 1], slopes[r:r + 1], ms[r:r + 1],
                                    res[r:r + 1, 0], Kc[None])
                for key, v in a1.items():
                    arr[key][r] = v[0]
                r1[0, 6] += res[r, 6]
                res[r] = r1[0]
            else:
                OUT, rr = CT.solve_row(ctx, rows[r], slopes[r], ms[r], FN[r], res[r, 0], Kc)
                rr[6] += res[r, 6]  # the passes of every round
                store(OUT, rr)
            Kc_rows[r] = Kc
            return _pointwise_row(res[r]), int(res[r, 8])

        out_row, bad_r, g, Pres[r], rounds[r] = _peclet_loop(
            ctx, resolve, lambda g, r=r: CT.factor_heat(ctx, arr["contact_heat"][r],
                                                        arr["contact_measure"][r]),
            arr["contact"][r],
            lambda r=r: arr["contact_part"][r], _pointwise_row(res[r]), int(res[r, 8]),
            np.ones(n))
        G[r] = g
        Kc_rows[r] = ctx.site_coupling(g)
        res[r, 7] = out_row[5]
    return Kc_rows


def _pointwise_row(rr):
    """``(z0, F, Fx, E_free, passes, status)`` of a pointwise result row."""
    return np.array([rr[0], rr[1], rr[3], rr[4], rr[6], rr[7]])


