"""The chain's heat against 3D conduction (:doc:`/model/heat-3d`): the MDR heat pair of a contact, the
conductance of a moving disk, the Péclet factor of the chain and the heat partition.

Conventions
-----------
* Chain (:doc:`/model/surface`, :doc:`/model/chain`, :doc:`/model/temperature`): sites ``i = 0..n-1`` at ``x = i dx`` on a periodic ring of length
  ``L = n dx``; the elastomer material moves from site ``i+1`` to site ``i`` (towards -x in the
  chain's coordinate), so a contact's leading edge (where material enters) is its high-x end
  and the free sites just behind it (material that has left it) lie at lower x.
* A contact is a maximal run of contact sites (``scheme="paper"``: site ``i`` carries
  ``[i dx - dx/2, i dx + dx/2]``) or a maximal contact interval (``scheme="continuum"``:
  ``contact_part[i] = (s_a, s_b)`` on segment ``i``, which runs from site ``i+1`` at ``s = 0``,
  ``x = (i+1) dx``, to site ``i`` at ``s = dx``, ``x(s) = (i+1) dx - s``). Runs wrap around the
  ring. Centre ``c`` [m], half-width ``a`` [m].
* Heat line density ``q1(x) = p_i/dx`` [W/m] on the contact part of site/segment ``i`` (the
  Winkler picture spreads a site's heat uniformly over its cell); the contact's heat flow is
  ``Q = ∫ q1 dx`` over its contact part. Heat of free sites (and of the free parts of partly
  contacting segments) is *outside contacts*: it is released by the relaxing elastomer on its
  free surface, not at an interface, so the disk problem does not apply to it. Every state
  reports the fraction of its heat outside contacts, and each contact the heat of the free
  material behind it (``trailing_heat``: free sites up to the next contact downstream).
* Winkler temperatures ``T1(x) = T_i - T0`` [K] of the same sites (``= q1/(2 λ*)`` for the
  Winkler chain).
* 3D side: the disk ``r < a`` on the half-space, ``Pe = v0 a/(2κ)``, κ the elastomer's
  thermal diffusivity [m²/s].

MDR heat pair (exact at Pe = 0)
-------------------------------
``q3(r) = q1(a)/(π sqrt(a² - r²)) - (1/π) ∫_r^a q1'(x)/sqrt(x² - r²) dx`` (flux [W/m²]) and
``T3(r) = (2/π) ∫_0^r T1(x)/sqrt(r² - x²) dx`` (surface temperature [K]); the disk mean
``(2/a²) ∫_0^a T3 r dr = (4/(π a²)) ∫_0^a T1(x) sqrt(a² - x²) dx``. The maps act on a
function symmetrised about ``c``. For the piecewise-constant functions of a chain,
``f(x) = Σ_j c_j 1[|x| < b_j]`` (a sum of "flat punches" of half-width ``b_j``), every
integral is closed-form (:class:`StepProfile`): a step maps to
``q3 = c_j/(π sqrt(b_j² - r²))`` for ``r < b_j`` (0 outside) and to
``T3 = c_j`` for ``r ≤ b_j``, ``c_j (2/π) arcsin(b_j/r)`` outside.

Nomenclature
------------
``disk_conductance_ratio`` g_iso(Pe) = Q/(4 a λ ΔT) of the moving isothermal disk;
``peclet_conductance_factor`` the factor g of the Péclet-aware chain (§9);
``moving_disk_peak``, ``peclet_peak_factor`` the peak of a contact's heat at Pe and by how much it falls;
``interface_conductivity`` the conductivity of the two-body law, series (Eq. 37) or parallel.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError

__all__ = [
    "StepProfile",
    "symmetrise",
    "Contact",
    "ContactHeat",
    "chain_contacts",
    "disk_conductance_ratio",
    "CONDUCTANCE_TABLE",
    "conductance_ratio_interpolant",
    "interface_conductivity",
    "PARTITIONS",
    "step_mean_temperature",
    "uniform_flux_mean_ratio",
    "peclet_conductance_factor",
    "moving_disk_peak",
    "peclet_peak_factor",
    "flash_peak",
    "disk_peak_response",
    "punch_dynamic_temperature",
    "build_peclet_peak_table",
    "PEAK_PECLET_MAX",
    "JAEGER_CONSTANT",
    "PECLET_MAX",
    "FACTOR_NODES_PER_DECADE",
]

PARTITIONS = ("series", "parallel")
#: relative tolerance under which two edges of a piecewise-constant function coincide
EDGE_RTOL = 1e-9


# --------------------------------------------------------------------------------------------
# piecewise-constant symmetric functions and their Abel maps
# --------------------------------------------------------------------------------------------

def _sqrt_diff(b, r):
    """``sqrt(b² - r²)`` for ``0 <= r <= b`` written as ``sqrt((b - r)(b + r))``."""
    return np.sqrt(np.maximum(b - r, 0.0) * (b + r))


@dataclass(frozen=True)
class StepProfile:
    """A symmetric piecewise-constant function on the chord ``|x| < a`` and its MDR images.

    ``f(x) = values[j]`` for ``edges[j] <= |x| < edges[j+1]``, ``edges[0] = 0``,
    ``edges[-1] = a``; zero for ``|x| >= a``. Written as a sum of steps,
    ``f = Σ_j c_j 1[|x| < b_j]`` with ``b_j = edges[j+1]`` and
    ``c_j = values[j] - values[j+1]`` (``values[m] = 0``).

    Read ``f`` as a heat line density ``q1`` [W/m] for :meth:`flux` (the 3D flux
    ``q3(r)`` [W/m²]) and :meth:`flux_moments`; as a Winkler temperature ``T1`` [K] for
    :meth:`temperature` (``T3(r)`` [K]), :meth:`disk_mean` and :meth:`disk_max`. All maps
    are closed forms (no quadrature).

    Parameters
    ----------
    edges : array_like, shape (m + 1,)
        ``0 = e_0 < e_1 < ... < e_m = a`` [m].
    values : array_like, shape (m,)
        Value on each annulus of the chord (any unit).
    """

    edges: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        e = np.asarray(self.edges, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if e.ndim != 1 or v.ndim != 1 or e.size != v.size + 1 or v.size < 1:
            raise ParameterError("edges must have one entry more than values (at least one annulus)")
        if not (np.all(np.isfinite(e)) and np.all(np.isfinite(v))):
            raise ParameterError("edges and values must be finite")
        if e[0] != 0.0 or np.any(np.diff(e) <= 0.0):
            raise ParameterError("edges must start at 0 and increase strictly")
        object.__setattr__(self, "edges", e)
        object.__setattr__(self, "values", v)

    # -- basic properties ------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Half-width ``a`` of the chord = radius of the disk [m]."""
        return float(self.edges[-1])

    def steps(self):
        """``(b, c)``: step half-widths [m] and heights of ``f = Σ c_j 1[|x| < b_j]`` (zero steps dropped)."""
        v = self.values
        c = v - np.append(v[1:], 0.0)
        b = self.edges[1:]
        keep = c != 0.0
        return b[keep], c[keep]

    def __call__(self, x):
        """``f(x)`` at chord positions ``x`` [m] (even, zero outside ``|x| < a``)."""
        u = np.abs(np.asarray(x, dtype=float))
        j = np.searchsorted(self.edges, u, side="right") - 1
        inside = u < self.radius
        return np.where(inside, self.values[np.clip(j, 0, self.values.size - 1)], 0.0)

    def scaled(self, factor: float) -> "StepProfile":
        """The same profile times ``factor``."""
        return StepProfile(self.edges, self.values * float(factor))

    def line_integral(self) -> float:
        """``∫_{-a}^{a} f dx`` (heat flow [W] for a heat line density)."""
        return float(2.0 * np.sum(self.values * np.diff(self.edges)))

    # -- q1 -> q3 (flux) ---------------------------------------------------------------------
    def flux(self, r):
        """3D flux ``q3(r) = Σ_j c_j/(π sqrt(b_j² - r²)) [r < b_j]`` at radii ``r`` [m], ``0 <= r < a``.

        Units of ``f`` per metre (W/m² for ``f = q1`` in W/m). Integrably singular at every
        step edge approached from inside.
        """
        r = np.asarray(r, dtype=float)
        if np.any(r < 0) or np.any(r >= self.radius):
            raise ParameterError(f"r must lie in [0, a) = [0, {self.radius:g}) m")
        b, c = self.steps()
        rr = r[..., None]
        with np.errstate(divide="ignore", invalid="ignore"):
            term = np.where(rr < b, c / (np.pi * _sqrt_diff(b, np.minimum(rr, b))), 0.0)
        return term.sum(axis=-1)

    def flux_moments(self, rho0, rho1):
        """Exact moments ``m_n = ∫_{rho0}^{rho1} q3(a rho) rho^n d rho``, ``n = 1, 2`` (``rho = r/a``).

        The radial-flux protocol of :func:`fem_reference.solve.disk` (``bc="radial-flux"``).
        Per step, with ``β = b_j/a`` and ``t`` clipped to ``[0, β]``:
        ``∫ ρ/sqrt(β² - ρ²) dρ = -sqrt(β² - ρ²)`` and
        ``∫ ρ²/sqrt(β² - ρ²) dρ = (β²/2) arcsin(ρ/β) - (ρ/2) sqrt(β² - ρ²)``, times ``c_j/(π a)``.

        Parameters
        ----------
        rho0, rho1 : array_like
            Interval ends in units of ``a``, ``0 <= rho0 <= rho1 <= 1``.

        Returns
        -------
        m1, m2 : ndarray
            Units of ``q3`` (W/m² for a heat line density).
        """
        a = self.radius
        r0 = np.asarray(rho0, dtype=float)[..., None]
        r1 = np.asarray(rho1, dtype=float)[..., None]
        b, c = self.steps()
        beta = b / a
        w = c / (np.pi * a)
        t0 = np.minimum(r0, beta)
        t1 = np.minimum(r1, beta)
        s0 = _sqrt_diff(beta, t0)
        s1 = _sqrt_diff(beta, t1)
        # sqrt(β² - t0²) - sqrt(β² - t1²) = (t1² - t0²)/(s0 + s1), no cancellation near the axis
        with np.errstate(invalid="ignore", divide="ignore"):
            m1 = np.where(s0 + s1 > 0, (t1 - t0) * (t1 + t0) / (s0 + s1), 0.0)
        m2 = 0.5 * beta**2 * (np.arcsin(np.clip(t1 / beta, 0, 1)) - np.arcsin(np.clip(t0 / beta, 0, 1))) \
            - 0.5 * (t1 * s1 - t0 * s0)
        return (m1 * w).sum(axis=-1), (m2 * w).sum(axis=-1)

    def moving_disk_mean(self, peclet: float, conductivity: float) -> float:
        """Mean disk temperature [K] of the half-space (``λ`` = ``conductivity``) heated by ``q3`` at Pe.

        ``f`` read as ``q1`` [W/m]; exact for any Pe (:func:`step_mean_temperature`):
        ``T̄ = Σ_j c_j M(b_j/a, Pe)/(π λ)``. At Pe = 0 it equals the :meth:`disk_mean` of
        ``T1 = q1/(2λ)`` (the MDR pair).
        """
        b, c = self.steps()
        return float(np.sum(c * step_mean_temperature(b / self.radius, peclet)) / (np.pi * conductivity))

    def singular_radii(self) -> np.ndarray:
        """Step edges inside the disk in units of ``a`` (where ``q3`` is singular and ``T3`` has a cusp)."""
        b, _ = self.steps()
        return b[b < self.radius] / self.radius

    def disk_heat(self) -> float:
        """``∫_disk q3 dA = Σ_j 2 b_j c_j`` (equals :meth:`line_integral`: total heat is the same on both sides)."""
        b, c = self.steps()
        return float(np.sum(2.0 * b * c))

    # -- T1 -> T3 (temperature) ----------------------------------------------------------------
    def temperature(self, r):
        """Disk surface temperature ``T3(r)`` of the 1D profile ``T1 = f`` at radii ``r`` [m], ``0 <= r <= a``.

        ``T3 = Σ_j c_j`` over steps with ``b_j >= r`` plus ``c_j (2/π) arcsin(b_j/r)`` over the others.
        """
        r = np.asarray(r, dtype=float)
        if np.any(r < 0) or np.any(r > self.radius * (1 + 1e-12)):
            raise ParameterError(f"r must lie in [0, a] = [0, {self.radius:g}] m")
        b, c = self.steps()
        rr = r[..., None]
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(rr <= b, 1.0, (2.0 / np.pi) * np.arcsin(np.clip(b / rr, 0.0, 1.0)))
        return (c * frac).sum(axis=-1)

    def disk_mean(self) -> float:
        """Disk mean ``(2/a²) ∫_0^a T3 r dr = Σ_j c_j (2/(π a²)) [a² arcsin(b_j/a) + b_j sqrt(a² - b_j²)]``."""
        a = self.radius
        b, c = self.steps()
        return float(np.sum(c * (2.0 / (np.pi * a * a))
                            * (a * a * np.arcsin(np.clip(b / a, 0, 1)) + b * _sqrt_diff(a, b))))

    def peak_radius(self) -> float:
        """Where :meth:`temperature` peaks on the disk, in units of ``a`` (:meth:`disk_max`).

        Read as a heat line density ``q1``, this is also where the disk temperature of the
        MDR pair peaks at Pe = 0 (``T1 = q1/(2λ)`` has the same shape):
        :func:`fem_reference.solve.disk` grades its mesh towards it."""
        return self.disk_max(return_position=True)[1] / self.radius

    def disk_max(self, return_position: bool = False):
        """Maximum of ``T3(r)`` over the disk ``0 <= r <= a``.

        ``T3`` is continuous and smooth between the step edges; it is sampled densely on each
        annulus and the best sample refined by bounded Brent minimisation on its annulus.

        Returns
        -------
        float or (float, float)
            ``max T3`` (and its radius [m]).
        """
        from scipy.optimize import minimize_scalar

        e = self.edges
        fr = np.linspace(0.0, 1.0, 33)
        r = (e[:-1, None] + np.diff(e)[:, None] * fr).ravel()
        t = self.temperature(r)
        k = int(np.argmax(t))
        best_r, best_t = float(r[k]), float(t[k])
        j = min(k // fr.size, e.size - 2)
        lo = max(e[j], best_r - np.diff(e)[j] / 32)
        hi = min(e[j + 1], best_r + np.diff(e)[j] / 32)
        if hi > lo:
            res = minimize_scalar(lambda s: -float(self.temperature(np.array([s]))[0]), bounds=(lo, hi),
                                  method="bounded", options={"xatol": 1e-12 * self.radius})
            if -res.fun > best_t:
                best_r, best_t = float(res.x), float(-res.fun)
        return (best_t, best_r) if return_position else best_t


def symmetrise(edges_x, values, centre):
    """Symmetrise a piecewise-constant function of the chord about ``centre``.

    Parameters
    ----------
    edges_x : ndarray, shape (m + 1,)
        Increasing piece edges [m] (a contiguous interval, ``edges_x[0] = c - a``...).
    values : ndarray, shape (m,)
        Value on each piece.
    centre : float
        Symmetry point ``c`` [m], the interval's midpoint.

    Returns
    -------
    profile : StepProfile
        The even part ``(f(c + u) + f(c - u))/2`` as a function of ``|u|``.
    asymmetry : float
        Relative L2 norm of the odd part, ``||f_odd|| / ||f||`` (0 for an even function;
        0 as well for ``f ≡ 0``).
    """
    edges_x = np.asarray(edges_x, dtype=float)
    values = np.asarray(values, dtype=float)
    a = 0.5 * (edges_x[-1] - edges_x[0])
    u = np.abs(edges_x - centre)
    br = np.unique(np.concatenate([[0.0, a], np.minimum(u, a)]))
    keep = np.concatenate([[True], np.diff(br) > EDGE_RTOL * a])  # merge mirror edges met twice
    br = br[keep]
    br[-1] = a
    mid = 0.5 * (br[:-1] + br[1:])

    def at(x):
        j = np.clip(np.searchsorted(edges_x, x, side="right") - 1, 0, values.size - 1)
        return values[j]

    plus, minus = at(centre + mid), at(centre - mid)
    even = 0.5 * (plus + minus)
    odd = 0.5 * (plus - minus)
    w = np.diff(br)
    norm2 = float(np.sum(w * (even**2 + odd**2)))
    asym = float(np.sqrt(np.sum(w * odd**2) / norm2)) if norm2 > 0 else 0.0
    return StepProfile(br, even), asym


# --------------------------------------------------------------------------------------------
# contacts of a chain state
# --------------------------------------------------------------------------------------------

@dataclass
class Contact:
    """One contact of a chain state and its MDR heat pair (:doc:`/model/heat-3d`).

    Attributes
    ----------
    centre : float
        Midpoint ``c`` of the contact [m] in ``[0, L)``.
    half_width : float
        ``a`` [m] (radius of the disk of the MDR pair).
    start, stop : float
        Edges ``c - a`` and ``c + a`` [m] (unwrapped: ``stop`` may exceed ``L``).
    sites : ndarray of int
        Sites (paper scheme) or segments (continuum) that carry the contact, in increasing x.
    heat_flow : float
        ``Q = ∫ q1 dx`` over the contact [W].
    trailing_heat : float
        Heat of the free material behind the contact (lower x, up to the next contact) [W].
    heat : StepProfile
        Symmetrised heat line density ``q1`` [W/m]; ``heat.flux`` is the disk's ``q3``.
    temperature : StepProfile
        Symmetrised Winkler temperature rise ``T1`` [K]; ``temperature.temperature`` is ``T3``.
    heat_asymmetry, temperature_asymmetry : float
        Relative L2 norm of the odd parts lost by symmetrising ``q1`` and ``T1``.
    chain_max_dT : float
        Largest site temperature rise of the contact (unsymmetrised) [K].
    full_ring : bool
        The whole ring is in contact (full contact): a periodic band, not a finite contact; its
        "disk" of radius ``L/2`` is only a formal image.
    """

    centre: float
    half_width: float
    start: float
    stop: float
    sites: np.ndarray = field(repr=False)
    heat_flow: float
    trailing_heat: float
    heat: StepProfile = field(repr=False)
    temperature: StepProfile = field(repr=False)
    heat_asymmetry: float
    temperature_asymmetry: float
    chain_max_dT: float
    full_ring: bool = False

    def peclet(self, velocity: float, diffusivity: float) -> float:
        """``Pe = v0 a/(2κ)``: velocity [m/s], diffusivity κ [m²/s]."""
        return velocity * self.half_width / (2.0 * diffusivity)

    def winkler_disk(self) -> dict:
        """The Winkler temperatures mapped to the disk: ``{"mean_dT", "max_dT"}`` [K] of ``T3``."""
        return {"mean_dT": self.temperature.disk_mean(), "max_dT": self.temperature.disk_max()}

    def moving_peak(self, velocity: float, diffusivity: float, material, return_factor: bool = False):
        """Peak surface temperature rise [K] of the contact's heat on the half-space streaming at its Pe.

        The disk's maximum at rest, ``max T3`` of ``q1/2``, over the material's contact
        conductivity (:meth:`mdrflash.Material.contact_conductivity`) with the contact's peak
        factor ``g_peak = peclet_peak_factor(Pe, heat)`` in place of the mean factor; for a
        material with ``lambda_star`` only this is :func:`moving_disk_peak` at ``λ*`` exactly
        (also where the heat's disk temperature at rest has no positive maximum and there is no
        peak factor: then at the conductivity at rest for any law).
        ``Pe = v0 a/(2κ)`` must be at most :data:`PEAK_PECLET_MAX`; a full-ring contact (no
        disk) gets its chain maximum ``chain_max_dT``. With ``return_factor``: ``(value,
        g_peak)`` (NaN where there is no peak factor, 1 for a full ring).
        """
        if self.full_ring:
            return (self.chain_max_dT, 1.0) if return_factor else self.chain_max_dT
        pe = self.peclet(velocity, diffusivity)
        rest = moving_disk_peak(self.heat, 0.0)
        if rest <= 0.0:
            # heat whose disk temperature at rest has no positive maximum (mixed-sign heat of the
            # paper power): no peak factor; the moving field's maximum at the conductivity at rest
            value, g = moving_disk_peak(self.heat, pe, material.contact_conductivity(1.0)), float("nan")
        else:
            g = rest / moving_disk_peak(self.heat, pe) if pe > 0 else 1.0  # peclet_peak_factor
            value = rest / material.contact_conductivity(g)  # rest: the peak at λ = 1
        return (value, g) if return_factor else value


@dataclass
class ContactHeat:
    """The contacts of a state and its heat accounting.

    Attributes
    ----------
    contacts : list of Contact
        In increasing centre.
    total_heat : float
        ``Σ_i p_i`` over the ring [W].
    contact_heat : float
        Heat inside contacts [W].
    heat_outside_contacts_fraction : float
        ``(total - contact)/total`` (NaN when the total is 0).
    scheme : str
        ``"paper"`` or ``"continuum"``.
    """

    contacts: list
    total_heat: float
    contact_heat: float
    heat_outside_contacts_fraction: float
    scheme: str

    def hottest(self, number: int) -> list:
        """The ``number`` contacts with the largest chain temperature rise, hottest first."""
        return sorted(self.contacts, key=lambda c: -c.chain_max_dT)[:number]


def _pieces(state):
    """Contact pieces ``(x_lo, x_hi, q1, dT, index)`` and free pieces ``(x_mid, heat)`` of a state."""
    contact = np.asarray(state.contact, dtype=bool)
    p = np.asarray(state.p, dtype=float)
    n = p.size
    dx = float(state.dx)
    if state.T is not None:
        dT = np.asarray(state.T, dtype=float) - float(state.material.T0)
    else:
        dT = p / (2.0 * float(state.material.lambda_star) * dx)
    i = np.arange(n)
    scheme = getattr(state, "scheme", "paper")
    if scheme == "continuum":
        part = np.asarray(state.contact_part, dtype=float)
        has = np.isfinite(part[:, 0]) & np.isfinite(part[:, 1]) & (part[:, 1] > part[:, 0])
        lo = (i + 1) * dx - part[:, 1]
        hi = (i + 1) * dx - part[:, 0]
        length = np.where(has, part[:, 1] - part[:, 0], 0.0)
        # pointwise temperatures (docs: model/continuum-thermal): a contact part's own heat
        # over its own length, at its Winkler temperature with its contact conductivity
        pc = np.asarray(state.contact_heat, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            q1 = np.where(has, pc / np.where(has, length, 1.0), 0.0)
        g = getattr(state, "peclet_factor", None)
        lam_c = state.material.contact_conductivity(1.0 if g is None else np.asarray(g))
        dTc = q1 / (2.0 * lam_c) if state.material.lambda_star is not None else np.zeros(n)
        cont = (lo[has], hi[has], q1[has], dTc[has], i[has])
        free = ((i + 0.5) * dx, p - pc)
    elif scheme == "paper":
        cont = ((i[contact] - 0.5) * dx, (i[contact] + 0.5) * dx, p[contact] / dx, dT[contact], i[contact])
        free = (i[~contact] * dx, p[~contact])
    else:
        raise ParameterError(f"state.scheme must be 'paper' or 'continuum', got {scheme!r}")
    return cont, free, n * dx, dx


def chain_contacts(state) -> ContactHeat:
    """The contacts of a chain state, each with its symmetrised MDR heat pair (:doc:`/model/heat-3d`).

    Parameters
    ----------
    state : mdrflash.SlideResult
        One realisation's state (:func:`mdrflash.slide` or :func:`mdrflash.load_state`), or
        any object with its attributes ``dx``, ``scheme``, ``material`` (``T0``,
        ``lambda_star``), ``contact``, ``p``, ``T`` (or None) and, for ``scheme="continuum"``,
        ``contact_part``, ``contact_heat`` and ``peclet_factor`` (or None): a contact part
        carries its own heat over its own length (pointwise temperatures), the rest of a
        segment's heat is free.

    Returns
    -------
    ContactHeat
        Raises :class:`ParameterError` when the state has no contact.
    """
    (lo, hi, q1, dT, idx), (free_x, free_heat), L, dx = _pieces(state)
    total = float(np.sum(state.p))
    if lo.size == 0:
        raise ParameterError("the state has no contact (no site in contact)")
    order = np.argsort(lo)
    lo, hi, q1, dT, idx = lo[order], hi[order], q1[order], dT[order], idx[order]
    tol = EDGE_RTOL * dx
    breaks = np.nonzero(lo[1:] - hi[:-1] > tol)[0] + 1
    runs = np.split(np.arange(lo.size), breaks)
    full_ring = len(runs) == 1 and abs((hi[-1] - lo[0]) - L) <= tol
    if len(runs) > 1 and abs((hi[runs[-1][-1]] - L) - lo[runs[0][0]]) <= tol:
        runs = [np.concatenate([runs[-1], runs[0]])] + runs[1:-1]  # wrap-around run first
        wrapped = True
    else:
        wrapped = False
    contacts = []
    for k, run in enumerate(runs):
        shift = np.zeros(run.size)
        if wrapped and k == 0:
            # the pieces from the end of the ring come first; those from its start move by +L
            first_start = np.nonzero(np.diff(lo[run]) < 0)[0]
            if first_start.size:
                shift[first_start[0] + 1:] = L
        x_lo = lo[run] + shift
        x_hi = hi[run] + shift
        edges = np.concatenate([x_lo, x_hi[-1:]])
        start, stop = float(x_lo[0]), float(x_hi[-1])
        c = 0.5 * (start + stop)
        heat_prof, heat_asym = symmetrise(edges, q1[run], c)
        temp_prof, temp_asym = symmetrise(edges, dT[run], c)
        contacts.append(Contact(
            centre=float(c % L), half_width=0.5 * (stop - start), start=start, stop=stop,
            sites=idx[run].copy(), heat_flow=float(np.sum(q1[run] * (x_hi - x_lo))),
            trailing_heat=0.0, heat=heat_prof, temperature=temp_prof, heat_asymmetry=heat_asym,
            temperature_asymmetry=temp_asym, chain_max_dT=float(np.max(dT[run])), full_ring=full_ring))
    contacts.sort(key=lambda ct: ct.centre)
    # free heat behind each contact: owner = the first contact upstream (at larger x, cyclic)
    if not full_ring and free_x.size:
        starts = np.array([ct.start % L for ct in contacts])
        order = np.argsort(starts)
        s_sorted = starts[order]
        j = np.searchsorted(s_sorted, free_x % L, side="right") % len(contacts)
        owners = order[j]
        for k in range(len(contacts)):
            contacts[k].trailing_heat = float(np.sum(free_heat[owners == k]))
    contact_heat = float(sum(ct.heat_flow for ct in contacts))
    frac = (total - contact_heat) / total if total != 0 else float("nan")
    return ContactHeat(contacts=contacts, total_heat=total, contact_heat=contact_heat,
                       heat_outside_contacts_fraction=float(frac),
                       scheme=getattr(state, "scheme", "paper"))


def flash_peak(state, diffusivity=None) -> float:
    """The state's peak temperature rise on the 3D half-space [K]: the largest :meth:`Contact.moving_peak`.

    Every contact's heat (:func:`chain_contacts`) on the half-space streaming at its own
    ``Pe = v0 a/(2κ)``, with the state's conductivity law and each contact's peak factor
    (:doc:`/model/heat-3d` "The peak of a contact"). ``diffusivity`` [m²/s] defaults to the
    state material's ``diffusivity`` (None there: the contacts at rest, Pe = 0, i.e. the
    largest ``max T3`` of the Winkler picture). A contact with ``Pe > PEAK_PECLET_MAX``
    raises :class:`ParameterError`.
    """
    kappa = diffusivity if diffusivity is not None else getattr(state.material, "diffusivity", None)
    if kappa is not None and not (math.isfinite(float(kappa)) and float(kappa) > 0):
        raise ParameterError(f"diffusivity must be a finite number > 0 [m^2/s], got {kappa!r}")
    at = math.inf if kappa is None else float(kappa)  # κ = ∞: Pe = 0, the factor 1
    return float(max(ct.moving_peak(float(state.velocity), at, state.material)
                     for ct in chain_contacts(state).contacts))

# --------------------------------------------------------------------------------------------
# moving half-space: mean disk temperature of an axisymmetric flux at any Pe
# --------------------------------------------------------------------------------------------

def _psi(c):
    """``ψ(c) = ∫_0^{π/2} Re (1 + i c sin φ)^(-1/2) dφ`` (``π/2`` at ``c = 0``), graded Gauss panels."""
    c = np.asarray(c, dtype=float)
    edges = 0.5 * np.pi * np.concatenate([[0.0], np.geomspace(1e-8, 1.0, 24)])
    g, gw = np.polynomial.legendre.leggauss(12)
    lo, hi = edges[:-1, None], edges[1:, None]
    phi = (0.5 * (hi - lo) * (g + 1.0) + lo).ravel()
    wphi = (0.5 * (hi - lo) * gw).ravel()
    u2 = (c[..., None] * np.sin(phi)) ** 2
    inv = 1.0 / np.sqrt(1.0 + u2)  # |1 + i u|^(-1): Re (1 + i u)^(-1/2) = |.|^(-1/2) cos(arg/2)
    return np.sum(np.sqrt(inv) * np.sqrt(0.5 * (1.0 + inv)) * wphi, axis=-1)


def _wavenumber_grid(peclet):
    """Gauss nodes and weights on ``[0, k_max]`` (units of 1/a) for the Fourier forms below."""
    k_max = 400.0 * max(1.0, math.sqrt(peclet / 5.0))
    k_low = 1e-8 * min(1.0, max(peclet, 1e-3))
    n_geo = int(math.ceil(6 * math.log10(1.0 / k_low)))
    edges = np.concatenate([[0.0], np.geomspace(k_low, 1.0, n_geo),
                            np.linspace(1.0, k_max, int(math.ceil(2 * k_max)) + 1)[1:]])
    g, gw = np.polynomial.legendre.leggauss(12)
    lo, hi = edges[:-1, None], edges[1:, None]
    return (0.5 * (hi - lo) * (g + 1.0) + lo).ravel(), (0.5 * (hi - lo) * gw).ravel()


def step_mean_temperature(beta, peclet):
    """Mean disk temperature of the flux ``1/sqrt(β² - ρ²)`` (``ρ < β``, lengths in ``a``) at any Pe.

    In units of ``a q_scale/λ`` for the flux ``q_scale/sqrt(β² - (r/a)²)``: the surface of the
    half-space streaming at ``Pe = v0 a/(2κ)`` past the disk of radius ``a``, averaged over
    that disk. Parseval with the Hankel transforms of the disk, ``2π J1(k)/k``, and of the
    kernel, ``2π sin(kβ)/k``, and the moving half-space's surface response
    ``1/sqrt(k² + 2 i Pe k_x)`` gives

    ``M(β, Pe) = arcsin β + β sqrt(1 - β²) + (4/π) ∫_0^∞ J1(k) sin(kβ)/k² [ψ(2Pe/k) - π/2] dk``,

    ``ψ(c) = ∫_0^{π/2} Re (1 + i c sin φ)^(-1/2) dφ``; the first two terms are the Pe = 0
    closed form, the bracket decays like ``(Pe/k)²``.

    Parameters
    ----------
    beta : array_like
        Kernel radii in units of ``a``, in ``(0, 1]``.
    peclet : float
        ``Pe >= 0``.

    Returns
    -------
    ndarray
        ``M(β, Pe)``, same shape as ``beta``.
    """
    b = np.asarray(beta, dtype=float)
    pe = float(peclet)
    static = np.arcsin(np.clip(b, 0.0, 1.0)) + b * _sqrt_diff(1.0, np.clip(b, 0.0, 1.0))
    if pe == 0.0:
        return static
    k, kern = _moving_kernel(pe)
    return static + (4.0 / np.pi) * np.sin(np.multiply.outer(b, k)) @ kern


@functools.lru_cache(maxsize=512)
def _moving_kernel(pe: float):
    """Nodes ``k`` and weights ``J1(k)/k² [ψ(2Pe/k) - π/2] dk`` of :func:`step_mean_temperature` (cached per Pe)."""
    from scipy import special

    k, wk = _wavenumber_grid(pe)
    bracket = _psi(2.0 * pe / k) - 0.5 * np.pi
    kern = special.j1(k) / k**2 * bracket * wk
    k.setflags(write=False)
    kern.setflags(write=False)
    return k, kern


def uniform_flux_mean_ratio(peclet):
    """``T̄(0)/T̄(Pe)`` of the uniformly heated disk (the mean surface temperature falls with Pe).

    Real-space exact form ``T̄ = (1/π) ∫_0^2 A(s) exp(-Pe s) I0(Pe s) ds`` (units of q a/λ),
    ``A(s)`` the overlap area of two unit disks ``s`` apart; ``8/(3π)`` at Pe = 0
    (:doc:`/model/heat-3d` quotes 1.280, 1.528, 1.950, 2.885 at Pe = 0.5, 1, 2, 5).

    Parameters
    ----------
    peclet : array_like
        ``Pe >= 0``.

    Returns
    -------
    ndarray
    """
    from scipy import special

    pe = np.asarray(peclet, dtype=float)
    t, w = np.polynomial.legendre.leggauss(200)
    t = 0.5 * (t + 1.0)
    w = 0.5 * w
    s = 2.0 - 2.0 * t * t  # the (2 - s)^(3/2) end behaviour becomes smooth
    area = 2.0 * np.arccos(s / 2.0) - 0.5 * s * np.sqrt(np.maximum(4.0 - s * s, 0.0))
    mean = np.sum(area * special.i0e(np.multiply.outer(pe, s)) * 4.0 * t * w, axis=-1) / np.pi
    return np.where(pe == 0.0, 1.0, (8.0 / (3.0 * np.pi)) / mean)


# --------------------------------------------------------------------------------------------
# the moving isothermal disk: g_iso(Pe) = Q/(4 a λ ΔT)
# --------------------------------------------------------------------------------------------

#: Jaeger's high-Pe constant of the isothermal disk, ``g_iso -> B(1/2, 5/4) sqrt(Pe/π)``
#: (1D conduction into each strip during its transit, integrated over the disk)
JAEGER_CONSTANT = 0.9862434983737286
#: Pe range of :func:`disk_conductance_ratio`
PECLET_MAX = 100.0

#: ``g_iso(Pe)`` of the moving isothermal disk, FEM (3D, SUPG) Richardson-extrapolated.
#: Source: ``fem_reference.crosscheck.conductance_table(TABLE_PECLETS, refines=(0, 1, 2),
#: base_cells=12)`` (meshes of 12, 17 and 24 cells per quarter turn; the ratio divided by the
#: same mesh's Pe = 0 value before extrapolation, which removes the error shared with Pe = 0;
#: boundary-layer subdivision above Pe = 10). Provenance: see CONDUCTANCE_TABLE_PROVENANCE.
CONDUCTANCE_TABLE = {
    "peclet": (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0),
    "g_iso": (1.006341, 1.01263, 1.031187, 1.061156, 1.118106, 1.269808, 1.480575, 1.816911,
              2.542857, 3.401543, 4.647776, 7.16199, 10.02741),
}
#: how the table was made (values to 7 digits; the extrapolation moved the finest mesh's value by
#: 4e-5 at Pe = 0.01 up to 0.43 % at Pe = 100; the same procedure at Pe = 0 gives 1.00029 for the
#: exact 1)
CONDUCTANCE_TABLE_PROVENANCE = ("fem_reference.crosscheck.conductance_table(base_cells=12); mdrflash 0.1.0, "
                                "commit e2e5ca2c3aad992b9adc909205bb494f44e3817e-dirty (this branch, h-fem), "
                                "Python 3.11.7, 2026-12-16, 347 s on 2 shared cores")


def _blend(pe):
    """``f0(Pe) = sqrt(1 + C² Pe) + (2/π - C²/2) Pe/(1 + Pe)``: exact ``1 + 2Pe/π`` slope, ``C sqrt(Pe)`` growth."""
    c2 = JAEGER_CONSTANT**2
    return np.sqrt(1.0 + c2 * pe) + (2.0 / np.pi - 0.5 * c2) * pe / (1.0 + pe)


def conductance_ratio_interpolant(peclets, values):
    """Interpolant of ``g_iso`` through a table, with both exact limits built in.

    ``g(Pe) = f0(Pe) exp(S(Pe))``: ``f0`` (:func:`_blend`) has the exact small-Pe expansion
    ``1 + 2Pe/π + O(Pe²)`` and grows like ``C sqrt(Pe)`` (Jaeger, :data:`JAEGER_CONSTANT`);
    ``S = ln(g/f0)`` is a cubic spline in ``ln Pe`` through the table and, below its first
    node ``Pe_1``, ``S(Pe_1) (Pe/Pe_1)²`` (so ``g(0) = 1`` and ``g'(0) = 2/π`` exactly).

    Parameters
    ----------
    peclets, values : array_like
        Table nodes ``Pe > 0`` (increasing, at least 4) and ``g_iso`` there.

    Returns
    -------
    callable
        ``g(pe)`` for ``0 <= pe <= peclets[-1]`` (array in, array out).
    """
    from scipy.interpolate import CubicSpline

    pe = np.asarray(peclets, dtype=float)
    g = np.asarray(values, dtype=float)
    if pe.ndim != 1 or pe.size < 4 or pe.size != g.size or np.any(np.diff(pe) <= 0) or pe[0] <= 0:
        raise ParameterError("need at least 4 increasing Pe > 0 with one value each")
    spline = CubicSpline(np.log(pe), np.log(g / _blend(pe)))
    s_first = float(np.log(g[0] / _blend(pe[0])))

    def g_iso(p):
        p = np.asarray(p, dtype=float)
        small = p < pe[0]
        with np.errstate(divide="ignore"):
            s = np.where(small, s_first * (p / pe[0]) ** 2, spline(np.log(np.maximum(p, pe[0]))))
        return _blend(p) * np.exp(s)

    return g_iso


def _check_peclet(peclet, upper=PECLET_MAX):
    try:
        pe = np.asarray(peclet, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"peclet must be a number in [0, {upper:g}], got {peclet!r}") from None
    if not np.all(np.isfinite(pe)) or np.any(pe < 0) or np.any(pe > upper):
        raise ParameterError(f"peclet must be in [0, {upper:g}], got {peclet!r}")
    return pe


_G_ISO = []


def disk_conductance_ratio(peclet):
    """``g_iso(Pe) = Q/(4 a λ ΔT)`` of an isothermal disk on a half-space streaming at Pe (:doc:`/model/heat-3d`).

    ``1 + 2Pe/π + O(Pe²)`` for small Pe (matched asymptotics), ``→ 0.98624 sqrt(Pe)`` for
    large Pe (Jaeger); in between the FEM table :data:`CONDUCTANCE_TABLE` through
    :func:`conductance_ratio_interpolant` (within 0.3 % of the FEM's Richardson values).

    Parameters
    ----------
    peclet : array_like
        ``Pe = v0 a/(2κ)`` in ``[0, 100]`` (v0 [m/s], contact radius a [m], κ [m²/s]).

    Returns
    -------
    ndarray or float
        ``g_iso`` (a float for a scalar input).

    Raises
    ------
    ParameterError
        Pe outside ``[0, 100]`` or not finite.
    """
    pe = _check_peclet(peclet)
    if not _G_ISO:
        _G_ISO.append(conductance_ratio_interpolant(CONDUCTANCE_TABLE["peclet"], CONDUCTANCE_TABLE["g_iso"]))
    out = _G_ISO[0](pe)
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------------------------
# heat partition between the two bodies
# --------------------------------------------------------------------------------------------

def interface_conductivity(lambda_elastomer, lambda_rigid, factor=1.0, partition="series"):
    """Effective conductivity of a contact for the Winkler rule ``T - T0 = p/(2 λ_eff dx)`` [W/(m K)].

    ``"series"`` (Eq. 37, the paper's): ``1/λ_eff = 1/(g λ_elastomer) + 1/λ_rigid``, the
    conductance of a passage *through* the contact. ``"parallel"`` (:doc:`/model/heat-3d`): heat generated
    *at* the interface leaves into both bodies at the interface temperature, so
    ``λ_eff = g λ_elastomer + λ_rigid`` (``Q = 4 a ΔT (λ_e g + λ_r)``). ``g`` is the elastomer's
    Péclet factor (the counter body sees its contacts at rest).

    Parameters
    ----------
    lambda_elastomer : float
        λ of the elastomer [W/(m K)], > 0.
    lambda_rigid : float
        λ of the counter body [W/(m K)], > 0; ``inf`` allowed (series: ``g λ_e``; parallel: ``inf``,
        no temperature rise).
    factor : array_like
        Péclet factor ``g >= 1`` of the elastomer side (1: at rest).
    partition : {"series", "parallel"}

    Returns
    -------
    ndarray or float
    """
    le = float(lambda_elastomer)
    lr = float(lambda_rigid)
    if not (math.isfinite(le) and le > 0):
        raise ParameterError(f"lambda_elastomer must be finite and > 0 [W/(m K)], got {lambda_elastomer!r}")
    if not (lr > 0 and not math.isnan(lr)):
        raise ParameterError(f"lambda_rigid must be in (0, inf] [W/(m K)], got {lambda_rigid!r}")
    g = np.asarray(factor, dtype=float)
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        raise ParameterError(f"factor must be finite and > 0, got {factor!r}")
    if partition == "series":
        out = 1.0 / (1.0 / (g * le) + 1.0 / lr)
    elif partition == "parallel":
        out = g * le + lr
    else:
        raise ParameterError(f"partition must be one of {PARTITIONS}, got {partition!r}")
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------------------------
# the Péclet-aware chain's conductance factor
# --------------------------------------------------------------------------------------------

#: nodes of the shape-aware factor in Pe (16 per decade over [0.01, 100]); between them ln g is
#: interpolated linearly in ln Pe (error <= 1e-3), below 0.01 linearly in Pe from g(0) = 1
FACTOR_NODES_PER_DECADE = 16
_FACTOR_NODES = 10.0 ** (np.arange(-2 * FACTOR_NODES_PER_DECADE, 2 * FACTOR_NODES_PER_DECADE + 1) / FACTOR_NODES_PER_DECADE)


def _shape_factor(profile, pe):
    """Shape-aware ``T̄(0)/T̄(Pe)`` of a step profile on the node grid, interpolated (see above)."""
    b, c = profile.steps()
    beta = b / profile.radius
    static = float(np.sum(c * step_mean_temperature(beta, 0.0)))
    nodes = _FACTOR_NODES
    j = np.clip(np.searchsorted(nodes, pe, side="right") - 1, 0, nodes.size - 2)
    need = np.unique(np.concatenate([j, j + 1]))
    ln_g = {int(k): math.log(static / float(np.sum(c * step_mean_temperature(beta, float(nodes[k])))))
            for k in need}
    lo = np.array([ln_g[int(k)] for k in j])
    hi = np.array([ln_g[int(k) + 1] for k in j])
    with np.errstate(divide="ignore"):
        w = (np.log(np.maximum(pe, nodes[0])) - np.log(nodes[j])) / np.log(nodes[j + 1] / nodes[j])
    inside = np.exp(lo + w * (hi - lo))
    below = 1.0 + (math.exp(ln_g[0]) - 1.0) * pe / nodes[0] if 0 in ln_g else inside
    return np.where(pe < nodes[0], below, inside)


def peclet_conductance_factor(peclet, profile=None):
    """Conductance factor ``g(Pe)`` of a contact on the elastomer side: its sites conduct ``2 λ dx g``.

    The chain prescribes heat and asks for temperature, so ``g`` is a ratio of mean disk
    temperatures at fixed heat, ``T̄(0)/T̄(Pe)``, of the contact's own heat distribution
    (``profile``, its symmetrised ``q1``; :meth:`StepProfile.moving_disk_mean`, exact), which is
    what the FEM selects (below). Without ``profile``: the uniformly heated disk's ratio
    (:func:`uniform_flux_mean_ratio`), a shape-blind fallback.

    Measured with the FEM on 11 real contacts (H = 0, 0.7, 2; 1-98 sites; both power models; the
    3D half-space heated by each contact's MDR flux, Pe = 0.01-10; FEM corrected by its own
    same-mesh Pe = 0 error), error of the Péclet-aware mean ``T̄3/g`` against the FEM mean:
    shape-aware within 0.3 % at every Pe; the uniform-flux ratio within 2.6 % up to Pe = 0.1
    but -9..+13 % at Pe = 1 and up to +15 % at Pe = 3 (a contact whose heat sits near its centre
    has a smaller effective radius); the isothermal ``g_iso`` up to +16 % at Pe = 1 and +30 % at
    Pe = 10. No single factor per contact reproduces the maximum: the 3D maximum (downstream of
    the centre) falls much less than the mean, so ``T3max/g`` is up to 13 % low at Pe = 0.3,
    29 % at Pe = 1 and 61 % at Pe = 10 with the shape-aware factor (the isothermal factor, the
    smallest, is still up to 14 %, 30 % and 53 % low). The maximum has its own factor,
    :func:`peclet_peak_factor` (:meth:`Contact.moving_peak`).

    Parameters
    ----------
    peclet : array_like
        ``Pe = v0 a/(2κ)`` of the contact in ``[0, 100]`` (v0 [m/s], half-width a [m], κ [m²/s]).
    profile : StepProfile, optional
        The contact's symmetrised heat line density ``q1`` [W/m] (``Contact.heat``). Evaluated on
        :data:`FACTOR_NODES_PER_DECADE` nodes per decade of Pe and interpolated (error <= 1e-3);
        each node costs one Fourier quadrature (~0.5 s, cached for all profiles), then ~1 ms.

    Returns
    -------
    ndarray or float
        ``g >= 1`` (1 at Pe = 0).
    """
    pe = _check_peclet(peclet)
    if profile is None:
        out = uniform_flux_mean_ratio(pe)
    else:
        out = _shape_factor(profile, np.atleast_1d(pe)).reshape(pe.shape)
    out = np.asarray(out, dtype=float)
    return float(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------------------------
# the Péclet-aware chain, fast: a table of the moving disk's mean response
# --------------------------------------------------------------------------------------------
# The disk mean of any axisymmetric flux is a linear functional of the contact's heat line
# density q1: with M(β, Pe) of :func:`step_mean_temperature` (the mean of one flat punch of
# half-width β a), summation by parts gives
#     T̄(Pe) ∝ ∫ q1(x) dF(x),   F(x) = sign(x - c) M(|x - c|/a, Pe),
# i.e. Σ_cells q1_j [F(x_hi,j) - F(x_lo,j)] for a piecewise-constant q1 — the kernel depends on
# |x - c| only, so the symmetrisation of q1 needs no explicit step. The factor of a contact is
# g = T̄(0)/T̄(Pe), the same number as ``peclet_conductance_factor(Pe, profile)``. M is the
# closed-form static part plus a dynamic part D(β, Pe) read from a table
# (:data:`PECLET_TABLE_FILE`, made by :func:`build_peclet_mean_table`): linear in β on a fine
# grid, linear in ln Pe between nodes, D ∝ Pe below the first node.

#: the table of D(β, Pe), shipped with the package (regenerate with build_peclet_mean_table)
PECLET_TABLE_FILE = "data/peclet_mean_table.npz"
#: Pe range of the Péclet-aware chain's factor
PECLET_CHAIN_MAX = 1000.0
#: below this fraction of the response of |q1|, a contact's signed heat is taken to cancel
SIGNED_HEAT_MIN = 0.01
#: continuum scheme: a segment whose contact part L is shorter than this fraction of dx
#: takes its contact's factor in proportion, ``1 + (g - 1) L/(PARTIAL_RAMP dx)`` (continuous
#: as the part vanishes), and the contact's ``g`` is solved so that its mean disk temperature
#: is still that of the moving disk (docs/model/heat-3d.md)
PARTIAL_RAMP = 1.0


def build_peclet_mean_table(path=None, *, n_beta=2049, nodes_per_decade=16, pe_min=1e-2,
                            pe_max=PECLET_CHAIN_MAX):
    """Compute the table ``D(β, Pe) = M(β, Pe) - M(β, 0)`` of :func:`step_mean_temperature`.

    ``n_beta`` points uniform in β ∈ [0, 1], ``nodes_per_decade`` nodes per decade of Pe in
    ``[pe_min, pe_max]``. Writes ``beta, peclet, dynamic`` and a provenance record to
    ``path`` (default: the package's :data:`PECLET_TABLE_FILE`); a few minutes on 2 cores.
    Returns the path.
    """
    import os
    import time

    from .io import dumps
    from .provenance import provenance
    t0 = time.perf_counter()
    beta = np.linspace(0.0, 1.0, n_beta)
    decades = math.log10(pe_max / pe_min)
    pe = pe_min * 10.0 ** (np.arange(int(round(decades * nodes_per_decade)) + 1) / nodes_per_decade)
    static = step_mean_temperature(beta, 0.0)
    dyn = np.empty((pe.size, n_beta))
    for j, p in enumerate(pe):
        dyn[j] = step_mean_temperature(beta, float(p)) - static
        _moving_kernel.cache_clear()
    if path is None:
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), PECLET_TABLE_FILE)
    prov = provenance({"n_beta": n_beta, "nodes_per_decade": nodes_per_decade, "pe_min": pe_min,
                       "pe_max": pe_max, "source": "mdrflash.conduction.step_mean_temperature"},
                      {"seconds": time.perf_counter() - t0})
    os.makedirs(os.path.dirname(path), exist_ok=True)
    np.savez_compressed(path, beta=beta, peclet=pe, dynamic=dyn, provenance=np.array(dumps(prov)))
    return path


@functools.lru_cache(maxsize=1)
def _peclet_table():
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), PECLET_TABLE_FILE)
    with np.load(path, allow_pickle=False) as d:
        return d["beta"], np.log(d["peclet"]), d["dynamic"]


def disk_mean_response(beta, peclet):
    """``M(β, Pe)`` of :func:`step_mean_temperature` from the shipped table (vectorised;
    ``beta`` in [0, 1] and ``peclet`` in [0, :data:`PECLET_CHAIN_MAX`] broadcast together)."""
    b = np.clip(np.asarray(beta, dtype=float), 0.0, 1.0)
    pe = np.asarray(peclet, dtype=float)
    if np.any(pe > PECLET_CHAIN_MAX * (1 + 1e-12)) or np.any(pe < 0) or not np.all(np.isfinite(pe)):
        raise ParameterError(f"Péclet number of a contact must be in [0, {PECLET_CHAIN_MAX:g}], "
                             f"got up to {np.max(pe):.4g} (check the diffusivity and velocity)")
    b, pe = np.broadcast_arrays(b, pe)
    grid, lnpe, dyn = _peclet_table()
    nb = grid.size - 1
    u = b * nb
    ib = np.minimum(u.astype(np.int64), nb - 1)
    fb = u - ib
    lp = np.log(np.maximum(pe, math.exp(lnpe[0])))
    v = (lp - lnpe[0]) / (lnpe[1] - lnpe[0])
    jp = np.clip(v.astype(np.int64), 0, lnpe.size - 2)
    fp = np.clip(v - jp, 0.0, 1.0)
    d00, d01 = dyn[jp, ib], dyn[jp, ib + 1]
    d10, d11 = dyn[jp + 1, ib], dyn[jp + 1, ib + 1]
    d = (1 - fp) * ((1 - fb) * d00 + fb * d01) + fp * ((1 - fb) * d10 + fb * d11)
    below = pe < math.exp(lnpe[0])
    d = np.where(below, ((1 - fb) * dyn[0, ib] + fb * dyn[0, ib + 1]) * pe / math.exp(lnpe[0]), d)
    static = np.arcsin(b) + b * np.sqrt(np.maximum(1.0 - b * b, 0.0))
    return static + d


# --------------------------------------------------------------------------------------------
# the moving disk's peak: the surface field of a contact's own heat at any Pe
# --------------------------------------------------------------------------------------------
# A step c_j of q1 at half-width b_j is the flux (c_j/π)/sqrt(b_j² - r²) on the disk ("flat
# punch"); its surface temperature at the point (r, φ) of the half-space streaming at Pe along
# +x (φ from the downstream direction) is (c_j/(2λ)) U(r/b_j, φ; Pe b_j/a): U = 1 on the punch
# and (2/π) arcsin(b_j/r) outside at rest, plus a dynamic part V (kernels_peak.punch_dynamic,
# real-space quadrature of the moving point source; its disk mean is checked against the exact
# Fourier form). The punches of a contact are concentric, so V is tabulated once in polar
# coordinates about the centre (:data:`PEAK_TABLE_FILE`, :func:`build_peclet_peak_table`) and a
# contact's surface field is a sum over its steps; its maximum over the disk is the peak.

#: the table of V(ρ, φ, P), shipped with the package (float32: its interpolation error is 1e-4)
PEAK_TABLE_FILE = "data/peclet_peak_table.npz"
#: Pe range of the peak (that of the FEM reference and of g_iso)
PEAK_PECLET_MAX = 100.0
#: grid of the peak table: ρ uniform on [0, PEAK_RHO_INNER] (PEAK_RHO_STEPS per unit), then
#: logarithmic up to PEAK_RHO_OUTER (PEAK_RHO_PER_DECADE per decade); φ in [0, π] in
#: PEAK_PHI_INTERVALS; ln P uniform over [PEAK_PE_MIN, PEAK_PECLET_MAX], PEAK_PE_PER_DECADE per decade
PEAK_RHO_INNER = 2.0
PEAK_RHO_STEPS = 128
PEAK_RHO_OUTER = 1e3
PEAK_RHO_PER_DECADE = 16
PEAK_PHI_INTERVALS = 32
#: extra ρ nodes at 1 ± PEAK_RIM_WIDTH 2^(-k/2), k < PEAK_RIM_NODES (down to 1e-4 from the rim)
PEAK_RIM_WIDTH = 0.1
PEAK_RIM_NODES = 21
PEAK_PE_MIN = 1e-4
PEAK_PE_PER_DECADE = 8
#: quadrature of the table's kernel (kernels_peak): trapezoid points of the turn inside the
#: punch, Gauss points of the directions outside it, graded σ panels (panels, ratio, order);
#: 1e-6 of the static field against a 10x finer rule at Pe <= 100
PEAK_QUADRATURE = {"n_theta": 192, "n_outside": 96, "sigma": (6, 0.25, 6)}
#: the peak search: radii per disk radius and angles over [0, π] of the coarse grid (plus every
#: step edge), then a local refinement
PEAK_SAMPLES = (129, 33)


def _peak_rho_nodes():
    inner = np.linspace(0.0, PEAK_RHO_INNER, int(round(PEAK_RHO_INNER * PEAK_RHO_STEPS)) + 1)
    # graded towards the rim from both sides (V ~ smooth + (1 - ρ)^(3/2) there)
    rim = PEAK_RIM_WIDTH * 2.0 ** (-np.arange(PEAK_RIM_NODES) / 2.0)
    inner = np.unique(np.concatenate([inner, 1.0 - rim, 1.0 + rim]))
    n_out = int(round(math.log10(PEAK_RHO_OUTER / PEAK_RHO_INNER) * PEAK_RHO_PER_DECADE))
    outer = PEAK_RHO_INNER * (PEAK_RHO_OUTER / PEAK_RHO_INNER) ** (np.arange(1, n_out + 1) / n_out)
    return np.concatenate([inner, outer])


def _peak_pe_nodes():
    n = int(round(math.log10(PEAK_PECLET_MAX / PEAK_PE_MIN) * PEAK_PE_PER_DECADE))
    return PEAK_PE_MIN * (PEAK_PECLET_MAX / PEAK_PE_MIN) ** (np.arange(n + 1) / n)


def _peak_rules():
    from . import kernels_peak as K

    sg, sw = K.sigma_rule(*PEAK_QUADRATURE["sigma"])
    pg, pw = np.polynomial.legendre.leggauss(PEAK_QUADRATURE["n_outside"])
    return PEAK_QUADRATURE["n_theta"], sg, sw, pg, pw


def punch_dynamic_temperature(xi, eta, peclet):
    """Dynamic part ``V = U(Pe) - U(0)`` of the unit punch's surface temperature, computed directly.

    The flux ``1/sqrt(1 - ρ²)`` on the unit disk (lengths in its radius) on the half-space
    streaming at ``peclet`` along ``+x``; ``V`` at the surface points ``(xi, eta)`` in units of
    ``c/(2λ)`` for the flux ``(c/π)/sqrt(b² - r²)`` (:mod:`mdrflash.kernels_peak`, the quadrature
    :data:`PEAK_QUADRATURE`). About 0.05 ms a point; the peak functions read a table of it.

    Parameters
    ----------
    xi, eta : array_like
        Surface points (broadcast together).
    peclet : float
        ``P >= 0`` (the punch's own Péclet number, in units of its radius).

    Returns
    -------
    ndarray
    """
    from . import kernels_peak as K

    x, y = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(eta, dtype=float))
    try:
        pe = float(peclet)
    except (TypeError, ValueError):
        raise ParameterError(f"peclet must be a finite number >= 0, got {peclet!r}") from None
    if not (math.isfinite(pe) and pe >= 0):
        raise ParameterError(f"peclet must be a finite number >= 0, got {peclet!r}")
    out = K.punch_dynamic_grid(np.ascontiguousarray(x.ravel()), np.ascontiguousarray(y.ravel()),
                               np.array([pe]), *_peak_rules())
    return out[0].reshape(x.shape)


def build_peclet_peak_table(path=None):
    """Compute the table ``V(ρ, φ, P)`` of :func:`punch_dynamic_temperature` (polar about the punch's centre).

    Grid: :func:`_peak_rho_nodes` x ``PEAK_PHI_INTERVALS + 1`` angles x :func:`_peak_pe_nodes`.
    Writes ``rho, phi_intervals, peclet, dynamic[P, ρ, φ]`` (float32) and a provenance record to
    ``path`` (default: the package's :data:`PEAK_TABLE_FILE`); about a minute on 2 cores.
    Returns the path.
    """
    import os
    import time

    from . import kernels_peak as K
    from .io import dumps
    from .provenance import provenance
    t0 = time.perf_counter()
    rho = _peak_rho_nodes()
    phi = np.linspace(0.0, np.pi, PEAK_PHI_INTERVALS + 1)
    pe = _peak_pe_nodes()
    R, F = np.meshgrid(rho, phi, indexing="ij")
    dyn = K.punch_dynamic_grid((R * np.cos(F)).ravel(), (R * np.sin(F)).ravel(), pe, *_peak_rules())
    dyn = dyn.reshape(pe.size, rho.size, phi.size).astype(np.float32)
    if path is None:
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), PEAK_TABLE_FILE)
    prov = provenance({"rho_inner": PEAK_RHO_INNER, "rho_steps": PEAK_RHO_STEPS, "rho_outer": PEAK_RHO_OUTER,
                       "rim_width": PEAK_RIM_WIDTH, "rim_nodes": PEAK_RIM_NODES,
                       "rho_per_decade": PEAK_RHO_PER_DECADE, "phi_intervals": PEAK_PHI_INTERVALS,
                       "pe_min": PEAK_PE_MIN, "pe_max": PEAK_PECLET_MAX, "pe_per_decade": PEAK_PE_PER_DECADE,
                       "quadrature": PEAK_QUADRATURE, "source": "mdrflash.kernels_peak.punch_dynamic"},
                      {"seconds": time.perf_counter() - t0})
    os.makedirs(os.path.dirname(path), exist_ok=True)
    np.savez_compressed(path, rho=rho, phi_intervals=np.array(PEAK_PHI_INTERVALS), peclet=pe, dynamic=dyn,
                        provenance=np.array(dumps(prov)))
    return path


@functools.lru_cache(maxsize=1)
def _peak_table():
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), PEAK_TABLE_FILE)
    with np.load(path, allow_pickle=False) as d:
        rho, n_phi, pe, dyn = d["rho"], int(d["phi_intervals"]), d["peclet"], d["dynamic"]
    if not (np.array_equal(rho, _peak_rho_nodes()) and n_phi == PEAK_PHI_INTERVALS
            and np.allclose(pe, _peak_pe_nodes(), rtol=1e-12, atol=0)):
        raise RuntimeError(f"{PEAK_TABLE_FILE} does not match the PEAK_* grid constants: rebuild it with "
                           "mdrflash.conduction.build_peclet_peak_table()")
    lnp = np.log(pe)
    return rho, n_phi, float(lnp[0]), float(lnp[1] - lnp[0]), np.ascontiguousarray(dyn, dtype=np.float64)


def _field(beta, c, pe, r, phi):
    from . import kernels_peak as K

    r, phi = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(phi, dtype=float))
    out = K.contact_field(np.ascontiguousarray(r.ravel()), np.ascontiguousarray(np.abs(phi).ravel()),
                          np.ascontiguousarray(beta, dtype=float), np.ascontiguousarray(c, dtype=float), float(pe),
                          *_peak_table())
    return out.reshape(r.shape)


def disk_peak_response(rho, phi, peclet):
    """Surface temperature ``U(ρ, φ; P)`` of the unit punch from the table (static closed form + ``V``).

    Units of ``c/(2λ)`` for the flux ``(c/π)/sqrt(b² - r²)``; ``ρ = r/b``, ``φ`` the angle from
    the downstream direction (``|φ| <= π``), ``P = Pe b/a`` the punch's own Péclet number in
    ``[0, PEAK_PECLET_MAX]``. Linear in ρ, cubic in φ and in ln P between the table's nodes,
    ``V ∝ P`` below :data:`PEAK_PE_MIN` and ``∝ 1/ρ`` beyond :data:`PEAK_RHO_OUTER`.
    Vectorised over ``rho`` and ``phi``.
    """
    pe = float(_check_peclet(peclet, PEAK_PECLET_MAX))
    r, f = np.asarray(rho, dtype=float), np.asarray(phi, dtype=float)
    if not (np.all(np.isfinite(r)) and np.all(r >= 0)):
        raise ParameterError("rho must be finite and >= 0 (radius in units of the punch's)")
    if not (np.all(np.isfinite(f)) and np.all(np.abs(f) <= np.pi * (1 + 1e-12))):
        raise ParameterError("phi must be an angle in [-pi, pi] (from the downstream direction)")
    return _field(np.array([1.0]), np.array([1.0]), pe, r, np.minimum(np.abs(f), np.pi))


def moving_disk_peak(profile, peclet, conductivity=1.0, return_position=False):
    """Maximum surface temperature of the disk heated by the MDR flux of ``profile`` at Pe.

    ``profile`` (a :class:`StepProfile`) read as the heat line density ``q1`` [W/m] of a
    contact of half-width ``a`` (its disk flux ``q3`` is :meth:`StepProfile.flux`); the
    half-space of conductivity ``conductivity`` [W/(m K)] streams at ``Pe = v0 a/(2κ)`` past
    the disk. The surface field is the sum over the profile's steps (:func:`disk_peak_response`);
    its maximum over the disk is searched on a polar grid (:data:`PEAK_SAMPLES`, plus every
    step edge, where the field has a cusp) and refined locally (Nelder-Mead in the cell of the
    best node, Brent along a cusp circle). At ``Pe = 0`` this is :meth:`StepProfile.disk_max`
    of ``T1 = q1/(2λ)`` (the MDR pair). At ``Pe > 0`` the maximum moves downstream, on the
    streaming axis for heat that peaks inside the disk, off it for heat concentrated at the
    rim (the material crosses the hot ring along its flanks longest).

    Parameters
    ----------
    profile : StepProfile
        ``q1`` [W/m].
    peclet : float
        ``Pe`` in ``[0, PEAK_PECLET_MAX]``.
    conductivity : float
        ``λ`` [W/(m K)].
    return_position : bool
        Also return where the maximum sits, ``(x/a, |y|/a)`` (``x > 0`` downstream).

    Returns
    -------
    float or (float, (float, float))
        Temperature rise [K] (and position).
    """
    from scipy.optimize import minimize, minimize_scalar

    pe = float(_check_peclet(peclet, PEAK_PECLET_MAX))
    b, c = profile.steps()
    beta = b / profile.radius
    if pe == 0.0:
        t, r = profile.disk_max(return_position=True)
        value = t / (2.0 * float(conductivity))
        return (value, (r / profile.radius, 0.0)) if return_position else value
    nr, nphi = PEAK_SAMPLES
    rr = np.unique(np.concatenate([np.linspace(0.0, 1.0, nr), beta[beta <= 1.0]]))
    ph = np.linspace(0.0, np.pi, nphi)
    T = _field(beta, c, pe, rr[:, None], ph[None, :])
    i, k = np.unravel_index(int(np.argmax(T)), T.shape)
    best = (float(T[i, k]), float(rr[i]), float(ph[k]))
    r_lo, r_hi = float(rr[max(i - 1, 0)]), float(rr[min(i + 1, rr.size - 1)])
    f_lo, f_hi = float(ph[max(k - 1, 0)]), float(ph[min(k + 1, ph.size - 1)])
    # inside the neighbouring cells (the field is smooth there) ...
    res = minimize(lambda z: -float(_field(beta, c, pe, z[0], z[1])), x0=[best[1], best[2]], method="Nelder-Mead",
                   bounds=[(r_lo, r_hi), (f_lo, f_hi)], options={"xatol": 1e-9, "fatol": 1e-12 * abs(best[0])})
    if -res.fun > best[0]:
        best = (float(-res.fun), float(res.x[0]), float(res.x[1]))
    # ... and along the node's circle when that is a cusp (a step edge or the rim)
    if np.any(np.isclose(rr[i], beta, rtol=0, atol=1e-14)) and f_hi > f_lo:
        r0 = float(rr[i])
        res = minimize_scalar(lambda f: -float(_field(beta, c, pe, r0, f)), bounds=(f_lo, f_hi), method="bounded",
                              options={"xatol": 1e-10})
        if -res.fun > best[0]:
            best = (float(-res.fun), r0, float(res.x))
    value = best[0] / (2.0 * float(conductivity))
    pos = (best[1] * math.cos(best[2]), best[1] * math.sin(best[2]))
    return (value, pos) if return_position else value


def peclet_peak_factor(peclet, profile):
    """``T_max(0)/T_max(Pe)``: by how much the disk's peak falls at Pe, at fixed heat (:func:`moving_disk_peak`).

    The counterpart for the maximum of the shape-aware mean factor
    (:func:`peclet_conductance_factor`): the peak sits downstream, where the material arrives
    preheated, and falls much less than the mean (for a uniform flux 1.207, 1.365, 1.622,
    2.209 at Pe = 0.5, 1, 2, 5 against the mean's 1.280, 1.528, 1.950, 2.885).

    Parameters
    ----------
    peclet : float
        ``Pe`` in ``[0, PEAK_PECLET_MAX]``.
    profile : StepProfile
        The contact's symmetrised heat line density ``q1`` (``Contact.heat``); its disk
        temperature at rest must have a positive maximum.

    Returns
    -------
    float
    """
    rest = moving_disk_peak(profile, 0.0)
    if not rest > 0:
        raise ParameterError("the profile's disk temperature at rest has no positive maximum: no peak factor")
    return rest / moving_disk_peak(profile, peclet)

def contact_runs(contact, dx, part=None):
    """The contacts of a chain state as runs of cells, vectorised (the contacts of
    :func:`chain_contacts`, without their heat).

    Parameters
    ----------
    contact : ndarray of bool, (n,)
        Contact at each site's vertex.
    dx : float
        Site spacing [m].
    part : ndarray, (n, 2), optional
        Continuum scheme: the contact part ``(s1, s2)`` [m] of each segment (NaN: none).

    Returns
    -------
    cells, lo, hi, run, centre, half_width
        Sites with a contact cell, their cell ``[lo, hi]`` [m] (unwrapped so that a run is
        contiguous), the run index of each, and per run the centre [m] and half-width [m]
        (half-width ``inf`` for a contact around the whole ring).
    """
    contact = np.asarray(contact, dtype=bool)
    n = contact.size
    i = np.arange(n)
    if part is None:
        has = contact
        lo = i * dx - 0.5 * dx
        hi = i * dx + 0.5 * dx
        link = contact & np.roll(contact, -1)  # site i and site i+1 touch
    else:
        part = np.asarray(part, dtype=float)
        has = np.isfinite(part[:, 0]) & (part[:, 1] > part[:, 0])
        lo = (i + 1) * dx - np.where(has, part[:, 1], 0.0)
        hi = (i + 1) * dx - np.where(has, part[:, 0], 0.0)
        # segment i+1 ends at vertex i+1 = x (i+1) dx, where segment i starts
        link = has & np.roll(has, -1) & np.roll(contact, -1)
    if not has.any():
        empty = np.empty(0)
        return np.empty(0, dtype=np.int64), empty, empty, np.empty(0, dtype=np.int64), empty, empty
    if link.all():
        cells = i
        c = np.array([0.5 * n * dx])
        return cells, lo, hi, np.zeros(n, dtype=np.int64), c, np.array([np.inf])
    start = (int(np.argmin(link)) + 1) % n  # a break: start the ring there
    order = (start + i) % n
    h = has[order]
    lk = link[order]
    shift = np.where(order < start, n * dx, 0.0)
    cells = order[h]
    lo_u = (lo[order] + shift)[h]
    hi_u = (hi[order] + shift)[h]
    first = np.concatenate([[True], ~lk[:-1]])[h]  # a cell not linked to the one before
    run = np.cumsum(first) - 1
    starts = np.nonzero(first)[0]
    xmin = np.minimum.reduceat(lo_u, starts)
    xmax = np.maximum.reduceat(hi_u, starts)
    return cells, lo_u, hi_u, run, 0.5 * (xmin + xmax), 0.5 * (xmax - xmin)


def check_chain_peclet(top):
    """Refuse a chain state whose largest contact Péclet number ``top`` exceeds
    :data:`PECLET_CHAIN_MAX` (:class:`mdrflash.errors.ParameterError` naming the range)."""
    if top > PECLET_CHAIN_MAX:
        raise ParameterError(f"Péclet number of a contact must be in [0, {PECLET_CHAIN_MAX:g}],"
                             f" got {top:.4g} (check the diffusivity and velocity)")


def site_peclet_factors(contact, p, dx, velocity, diffusivity, part=None, *, compiled=True,
                        ramp=None):
    """Péclet factor ``g`` of every site of a chain state (1 outside contacts).

    Each contact (:func:`contact_runs`) gets ``g = T̄(0)/T̄(Pe)`` of its own heat line
    density ``q1 = p_i/dx`` at ``Pe = v0 a/(2κ)`` — the shape-aware factor of
    :func:`peclet_conductance_factor`, evaluated through :func:`disk_mean_response`. Sites of
    a contact conduct ``g`` times their elastomer conductance at rest; with the continuum
    scheme a segment whose contact part ``L_i`` is shorter than ``PARTIAL_RAMP dx`` conducts
    ``1 + (g - 1) L_i/(PARTIAL_RAMP dx)`` times it, so that a site's factor is continuous as
    its contact part appears or vanishes, and the contact's ``g`` solves
    ``Σ_i A_i/(1 + (g - 1) w_i) = T̄(Pe)`` (``A_i`` its cells' static responses, ``w_i`` their
    ramp weights), so that its mean is still the moving disk's. Where the paper power
    makes a contact's heat change sign so that its signed mean response nearly cancels
    (net below :data:`SIGNED_HEAT_MIN` of the response of ``|q1|``), the distribution of
    ``|q1|`` gives the factor; a contact around the whole ring (full contact: no disk) keeps
    ``g = 1``.

    Parameters
    ----------
    contact : ndarray of bool
        Contact at each vertex.
    p : ndarray
        Site powers [W].
    dx, velocity, diffusivity : float
        Spacing [m], sliding velocity v0 [m/s], elastomer diffusivity κ [m²/s].
    part : ndarray, optional
        Continuum scheme: contact parts ``(n, 2)`` [m].
    compiled : bool
        Use the compiled kernel :func:`mdrflash.kernels_peclet.site_factors` (default); False
        runs this function's NumPy form (its twin, for the tests).
    ramp : float, optional
        The partial cells' ramp in units of dx (default :data:`PARTIAL_RAMP`); 0: none, every
        contact part conducts with its contact's factor (pointwise temperatures:
        :doc:`/model/continuum-thermal`, whose ``p`` is then the contact parts' heat).
    """
    ramp = PARTIAL_RAMP if ramp is None else float(ramp)
    n = np.asarray(p).size
    if compiled:
        from .kernels_peclet import site_factors
        _, lnpe, dyn = _peclet_table()
        g = np.empty(n)
        top = site_factors(np.ascontiguousarray(contact, dtype=np.bool_),
                           np.ascontiguousarray(p, dtype=float),
                           np.empty((0, 2)) if part is None else np.ascontiguousarray(part, float),
                           float(dx), float(velocity), float(diffusivity), float(lnpe[0]),
                           float(lnpe[1] - lnpe[0]), dyn, SIGNED_HEAT_MIN, PECLET_CHAIN_MAX,
                           ramp, g)
        check_chain_peclet(top)
        return g
    g = np.ones(n)
    cells, lo, hi, run, c, a = contact_runs(contact, dx, part)
    if cells.size == 0:
        return g
    finite = np.isfinite(a)
    pe_run = np.where(finite, velocity * np.where(finite, a, 0.0) / (2.0 * diffusivity), 0.0)
    ar = np.where(finite, a, 1.0)[run]
    b1 = (lo - c[run]) / ar
    b2 = (hi - c[run]) / ar
    q1 = np.asarray(p, dtype=float)[cells] / dx
    pe = pe_run[run]

    def F(beta, pes):
        return np.sign(beta) * disk_mean_response(np.abs(beta), pes)

    zero = np.zeros_like(pe)
    d0 = F(b2, zero) - F(b1, zero)
    d1 = F(b2, pe) - F(b1, pe)
    t0 = np.bincount(run, q1 * d0, minlength=c.size)
    t1 = np.bincount(run, q1 * d1, minlength=c.size)
    a0 = np.bincount(run, np.abs(q1) * d0, minlength=c.size)
    a1 = np.bincount(run, np.abs(q1) * d1, minlength=c.size)
    # signed heat where it does not nearly cancel, else the distribution of |q1|
    signed = (t0 * t1 > 0.0) & (np.abs(t0) >= SIGNED_HEAT_MIN * a0)
    num = np.where(signed, t0, a0)
    den = np.where(signed, t1, a1)
    ok = finite & (num * den > 0.0)
    g_run = np.where(ok, num / np.where(ok, den, 1.0), 1.0)
    if part is None:
        g[cells] = g_run[run]
    else:  # a vanishing contact part takes the factor in proportion (PARTIAL_RAMP), the
        # contact's g keeps its mean that of the moving disk
        part = np.asarray(part, dtype=float)
        w = (np.minimum((part[cells, 1] - part[cells, 0]) / (ramp * dx), 1.0) if ramp > 0
             else np.ones(cells.size))
        resp = np.where(signed[run], q1, np.abs(q1)) * d0
        for j in np.flatnonzero(ok):
            on = run == j
            g_run[j] = _mean_preserving_factor(resp[on], w[on], den[j], g_run[j])
        g[cells] = 1.0 + (g_run[run] - 1.0) * w
    return g


def _mean_preserving_factor(resp, w, target, g0):
    """``g`` with ``Σ resp/(1 + (g - 1) w) = target`` (the twin of
    :func:`mdrflash.kernels_peclet._mean_preserving`, by SciPy's secant method from ``g0``;
    ``g0`` if that fails or leaves ``g > 0``)."""
    from scipy.optimize import root_scalar

    def excess(g):
        return float(np.sum(resp / (1.0 + (g - 1.0) * w)) - target)

    try:
        sol = root_scalar(excess, x0=g0, x1=g0 * (1.0 + 1e-6), method="secant", xtol=1e-15 * g0,
                          rtol=1e-15, maxiter=100)
    except (ZeroDivisionError, FloatingPointError):
        return g0
    return float(sol.root) if sol.converged and sol.root > 0.0 else g0
