"""Exact and asymptotic references for the half-space heat problem (:doc:`/model/half-space-heat`).

Conventions
-----------
* Body ``z < 0``, contact disk ``r < a`` on ``z = 0``, surface insulated outside
  the disk, temperature rise ``T -> 0`` far away.
* In the contact's frame the material streams at ``v = (v0, 0, 0)`` (+x), so
  the wake trails towards +x. Steady Eq. 32: ``kappa Laplace(T) = v0 dT/dx``.
* Peclet number of the contact ``Pe = v0 a / (2 kappa)`` (:doc:`/model/half-space-heat`).
* Temperatures are rises above the far field [K]; heat flows ``Q`` [W] are into
  the body; fluxes ``q`` [W m^-2].

Nomenclature
------------
=======================  =======================================================
``a``, ``radius``        contact radius [m]
``lam``, conductivity    thermal conductivity lambda [W m^-1 K^-1]
``lambda_star``          series conductivity, ``1/lambda* = 1/lambda1 + 1/lambda2``
``delta_t``              disk temperature Delta T [K] (isothermal disk)
``q``                    uniform flux into the body on the disk [W m^-2]
``Pe``                   ``v0 a / (2 kappa)``
=======================  =======================================================

Contents
--------
Pe = 0 closed forms: Weber's isothermal disk (``Q = 4 a lambda Delta T``, field,
flux density ``q(r) ~ (1 - r^2/a^2)^(-1/2)``, Eqs. 36-37), bodies in series,
the uniform-flux disk (centre ``q a/lambda``, mean ``8 q a/(3 pi lambda)``,
surface profile via the complete elliptic integral), the MDR transfer rule
for a prescribed ``T(r)`` and its reciprocity twin.

Any Pe: the moving point source (Eq. 33); the uniform-flux disk's surface
temperature (Green's function in polar coordinates around the field point),
its mean (two independent forms: a real-space overlap-area integral and a
Fourier integral) and maximum; the Jaeger-type high-Pe asymptotes and
Tian-Kennedy-type interpolations; the small- and large-Pe asymptotes of the
isothermal-disk conductance.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy import integrate, optimize, special

__all__ = [
    "peclet_number",
    "series_conductivity",
    "isothermal_disk_heat_flow",
    "two_body_heat_flow",
    "isothermal_disk_temperature",
    "isothermal_disk_flux_density",
    "winkler_heat_flow",
    "uniform_flux_centre_temperature",
    "uniform_flux_edge_temperature",
    "parabolic_profile",
    "parabolic_profile_derivative",
    "mdr_transform",
    "mdr_heat_flow",
    "reciprocity_heat_flow",
    "parabolic_profile_heat_flow",
    "moving_point_source_temperature",
    "moving_point_source_scaled",
    "uniform_flux_surface_temperature",
    "uniform_flux_temperature",
    "uniform_flux_mean_temperature",
    "uniform_flux_mean_temperature_fourier",
    "uniform_flux_max_temperature",
    "uniform_flux_mean_temperature_high_peclet",
    "uniform_flux_max_temperature_high_peclet",
    "uniform_flux_mean_temperature_tian_kennedy",
    "uniform_flux_max_temperature_tian_kennedy",
    "conductance_ratio_small_peclet",
    "conductance_ratio_high_peclet",
]


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return value


def _peclet(value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"peclet must be finite and >= 0, got {value!r}")
    return value


def peclet_number(velocity: float, radius: float, diffusivity: float) -> float:
    """Peclet number of a contact, ``Pe = v0 a / (2 kappa)``.

    Parameters
    ----------
    velocity : float
        Sliding speed ``v0`` [m s^-1], ``>= 0``.
    radius : float
        Contact radius ``a`` [m].
    diffusivity : float
        Thermal diffusivity ``kappa = lambda/(rho c)`` [m^2 s^-1].

    Returns
    -------
    float
        ``Pe`` [-].
    """
    if not (np.isfinite(velocity) and velocity >= 0):
        raise ValueError(f"velocity must be finite and >= 0, got {velocity!r}")
    return velocity * _positive("radius", radius) / (2.0 * _positive("diffusivity", diffusivity))


# --------------------------------------------------------------------------- Pe = 0


def series_conductivity(lambda1: float, lambda2: float) -> float:
    """Series conductivity ``lambda* = 1/(1/lambda1 + 1/lambda2)`` (Eq. 37).

    Parameters
    ----------
    lambda1, lambda2 : float
        Conductivities of the two bodies [W m^-1 K^-1], ``> 0``; ``inf`` is
        allowed for a perfectly conducting (rigid) body.

    Returns
    -------
    float
        ``lambda*`` [W m^-1 K^-1].
    """
    l1 = float(lambda1)
    l2 = float(lambda2)
    for name, val in (("lambda1", l1), ("lambda2", l2)):
        if not val > 0 or np.isnan(val):
            raise ValueError(f"{name} must be > 0 (inf allowed), got {val!r}")
    if np.isinf(l1) and np.isinf(l2):
        raise ValueError("lambda1 and lambda2 cannot both be inf")
    return 1.0 / (1.0 / l1 + 1.0 / l2)


def isothermal_disk_heat_flow(radius: float, conductivity: float, delta_t: float) -> float:
    """Weber's result: heat flow of an isothermal disk on an insulated half-space, Pe = 0.

    ``Q = 4 a lambda Delta T`` (Eq. 37).

    Parameters
    ----------
    radius : float
        Contact radius ``a`` [m].
    conductivity : float
        Conductivity ``lambda`` [W m^-1 K^-1].
    delta_t : float
        Disk temperature above the far field [K].

    Returns
    -------
    float
        ``Q`` [W].
    """
    return 4.0 * _positive("radius", radius) * _positive("conductivity", conductivity) * float(delta_t)


def two_body_heat_flow(radius: float, lambda1: float, lambda2: float, delta_t: float) -> float:
    """Heat flow through a disk joining two half-spaces, Pe = 0: ``Q = 4 a lambda* Delta T``.

    Parameters
    ----------
    radius : float
        Contact radius ``a`` [m].
    lambda1, lambda2 : float
        Conductivities [W m^-1 K^-1].
    delta_t : float
        Difference of the two far-field temperatures [K].

    Returns
    -------
    float
        ``Q`` [W].
    """
    return 4.0 * _positive("radius", radius) * series_conductivity(lambda1, lambda2) * float(delta_t)


def winkler_heat_flow(radius: float, conductivity: float, delta_t: float, n_sites: int = 1) -> float:
    """Heat flow of the 1D Winkler chain over the chord ``(-a, a)``: ``sum 2 lambda* dx Delta T``.

    With ``n_sites`` sites of width ``dx = 2a/n_sites`` the sum is
    ``4 a lambda* Delta T`` for every ``n_sites`` (Eqs. 38-41).

    Parameters
    ----------
    radius : float
        Contact half-width ``a`` [m].
    conductivity : float
        Conductivity ``lambda*`` [W m^-1 K^-1].
    delta_t : float
        Temperature rise of every site [K].
    n_sites : int
        Number of sites on the chord.

    Returns
    -------
    float
        ``Q`` [W].
    """
    if int(n_sites) != n_sites or n_sites < 1:
        raise ValueError(f"n_sites must be an integer >= 1, got {n_sites!r}")
    dx = 2.0 * _positive("radius", radius) / n_sites
    return float(np.sum(np.full(int(n_sites), 2.0 * _positive("conductivity", conductivity) * dx * delta_t)))


def isothermal_disk_temperature(r, z, radius: float = 1.0, delta_t: float = 1.0):
    """Temperature field of the isothermal disk at Pe = 0 (oblate spheroidal solution).

    ``T = (2 Delta T/pi) arctan(1/xi)`` with ``xi = sinh(mu)`` the oblate
    spheroidal coordinate of ``(r, z)``, the positive root of
    ``r^2/(1 + xi^2) + z^2/xi^2 = a^2`` (equivalently
    ``(2 Delta T/pi) arcsin(2a/(d1 + d2))``, ``d1,2`` the distances to the rim,
    a form that loses digits next to the disk).

    Parameters
    ----------
    r, z : array_like
        Cylindrical radius and height [m] (either sign of ``z``).
    radius : float
        Contact radius ``a`` [m].
    delta_t : float
        Disk temperature [K].

    Returns
    -------
    ndarray
        Temperature rise [K].
    """
    a = _positive("radius", radius)
    r = np.asarray(r, dtype=float) / a
    z = np.asarray(z, dtype=float) / a
    s = r * r + z * z - 1.0
    d = np.sqrt(s * s + 4.0 * z * z)
    with np.errstate(invalid="ignore", divide="ignore"):
        xi2 = np.where(s >= 0, 0.5 * (s + d), 2.0 * z * z / (d - s))
    return 2.0 * delta_t / np.pi * np.arctan2(1.0, np.sqrt(np.nan_to_num(xi2)))


def isothermal_disk_flux_density(r, radius: float = 1.0, conductivity: float = 1.0, delta_t: float = 1.0):
    """Heat flux density into the body under the isothermal disk, Pe = 0 (Eq. 36).

    ``q(r) = 2 lambda Delta T / (pi sqrt(a^2 - r^2))`` for ``r < a``.

    Parameters
    ----------
    r : array_like
        Radius [m], ``0 <= r < a``.
    radius, conductivity, delta_t : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], ``Delta T`` [K].

    Returns
    -------
    ndarray
        ``q`` [W m^-2]; ``nan`` outside the disk.
    """
    a = _positive("radius", radius)
    r = np.asarray(r, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = 2.0 * conductivity * delta_t / (np.pi * np.sqrt(a * a - r * r))
    return np.where((r >= 0) & (r < a), q, np.nan)


def _flux_scale(radius: float, conductivity: float, q: float) -> float:
    """``q a / lambda`` [K], the temperature unit of the uniformly heated disk."""
    return float(q) * _positive("radius", radius) / _positive("conductivity", conductivity)


def uniform_flux_centre_temperature(*, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Centre temperature of a uniformly heated disk, Pe = 0: ``q a / lambda`` [K]."""
    return _flux_scale(radius, conductivity, q)


def uniform_flux_edge_temperature(*, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Rim temperature of a uniformly heated disk, Pe = 0: ``2 q a / (pi lambda)`` [K]."""
    return 2.0 / np.pi * _flux_scale(radius, conductivity, q)


# --------------------------------------------------------------------------- MDR transfer rule


def parabolic_profile(r, radius: float = 1.0, delta_t: float = 1.0):
    """The MDR rule's test profile ``T(r) = Delta T (1 - r^2/a^2)`` [K], ``r`` in [m]."""
    r = np.asarray(r, dtype=float)
    return delta_t * (1.0 - (r / radius) ** 2)


def parabolic_profile_derivative(r, radius: float = 1.0, delta_t: float = 1.0):
    """Derivative ``dT/dr = -2 Delta T r / a^2`` [K m^-1] of :func:`parabolic_profile`."""
    r = np.asarray(r, dtype=float)
    return -2.0 * delta_t * r / radius**2


def _derivative(profile: Callable, r: np.ndarray, radius: float) -> np.ndarray:
    """Fourth-order central difference of ``profile`` at ``r`` (step ``1e-4 a``)."""
    h = 1e-4 * radius
    return (-profile(r + 2 * h) + 8 * profile(r + h) - 8 * profile(r - h) + profile(r - 2 * h)) / (12 * h)


def mdr_transform(profile: Callable, x, radius: float = 1.0, derivative: Callable | None = None, n_quad: int = 64):
    """MDR transfer rule: 1D temperature profile of an axisymmetric surface temperature.

    ``T1(x) = T(0) + |x| int_0^|x| T'(r) / sqrt(x^2 - r^2) dr``
    (:doc:`/model/half-space-heat`), evaluated as
    ``T(0) + |x| int_0^{pi/2} T'(|x| sin(theta)) d(theta)`` by Gauss-Legendre.

    Parameters
    ----------
    profile : callable
        ``T(r)`` [K] for ``r`` [m] in ``[0, a]`` (vectorised).
    x : array_like
        Positions on the 1D chord [m], ``|x| <= a``.
    radius : float
        Contact radius ``a`` [m].
    derivative : callable, optional
        ``T'(r)`` [K m^-1]; default a fourth-order finite difference of
        ``profile`` (which must then accept ``r`` slightly outside ``[0, a]``).
    n_quad : int
        Gauss-Legendre nodes in ``theta``.

    Returns
    -------
    ndarray
        ``T1(x)`` [K].
    """
    a = _positive("radius", radius)
    x = np.abs(np.asarray(x, dtype=float))
    if np.any(x > a * (1 + 1e-12)):
        raise ValueError("x must lie in [-radius, radius]")
    theta, wt = np.polynomial.legendre.leggauss(n_quad)
    theta = 0.25 * np.pi * (theta + 1.0)
    wt = 0.25 * np.pi * wt
    rr = x[..., None] * np.sin(theta)
    dT = derivative(rr) if derivative is not None else _derivative(profile, rr, a)
    return profile(np.zeros(1))[0] + x * np.sum(dT * wt, axis=-1)


def mdr_heat_flow(
    profile: Callable,
    radius: float = 1.0,
    conductivity: float = 1.0,
    derivative: Callable | None = None,
    n_quad: int = 64,
) -> float:
    """Heat flow of a prescribed axisymmetric disk temperature by the MDR rule.

    ``Q = int_{-a}^{a} 2 lambda T1(x) dx`` with ``T1`` from :func:`mdr_transform`.

    Parameters
    ----------
    profile, derivative : callable
        As in :func:`mdr_transform`.
    radius, conductivity : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1].
    n_quad : int
        Gauss-Legendre nodes per integral.

    Returns
    -------
    float
        ``Q`` [W].
    """
    a = _positive("radius", radius)
    lam = _positive("conductivity", conductivity)
    s, ws = np.polynomial.legendre.leggauss(n_quad)
    x = 0.5 * a * (s + 1.0)  # by symmetry, 2 * int_0^a
    t1 = mdr_transform(profile, x, a, derivative=derivative, n_quad=n_quad)
    return float(2.0 * 2.0 * lam * np.sum(t1 * ws) * 0.5 * a)


def reciprocity_heat_flow(profile: Callable, radius: float = 1.0, conductivity: float = 1.0, n_quad: int = 64) -> float:
    """Heat flow of a prescribed disk temperature by Green's reciprocity with Weber's disk.

    ``Q = int T(r) q_iso(r)/Delta T dA = 4 lambda int_0^a T(r) r / sqrt(a^2 - r^2) dr
    = 4 lambda a int_0^{pi/2} T(a sin(theta)) sin(theta) d(theta)``, independent
    of the MDR rule (no derivative of ``T``); equal to :func:`mdr_heat_flow` after an
    integration by parts.

    Parameters
    ----------
    profile : callable
        ``T(r)`` [K] for ``r`` [m] in ``[0, a]``.
    radius, conductivity : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1].
    n_quad : int
        Gauss-Legendre nodes.

    Returns
    -------
    float
        ``Q`` [W].
    """
    a = _positive("radius", radius)
    lam = _positive("conductivity", conductivity)
    s, ws = np.polynomial.legendre.leggauss(n_quad)
    theta = 0.25 * np.pi * (s + 1.0)
    return float(4.0 * lam * a * np.sum(profile(a * np.sin(theta)) * np.sin(theta) * ws) * 0.25 * np.pi)


def parabolic_profile_heat_flow(radius: float, conductivity: float, delta_t: float) -> float:
    """Closed form for ``T(r) = Delta T (1 - r^2/a^2)``: ``Q = (4/3) a lambda Delta T`` [W]."""
    return 4.0 / 3.0 * _positive("radius", radius) * _positive("conductivity", conductivity) * float(delta_t)


# --------------------------------------------------------------------------- any Pe


def moving_point_source_temperature(x, y, z, heat_flow: float, conductivity: float, diffusivity: float, velocity: float):
    """Surface point source on an insulated half-space, material streaming at ``v0`` along +x (Eq. 33).

    ``T = Q / (2 pi lambda R) exp[-v0 (R - x) / (2 kappa)]``, ``R = |(x, y, z)|``.

    Parameters
    ----------
    x, y, z : array_like
        Position relative to the source [m], ``z <= 0``.
    heat_flow : float
        Source strength ``Q`` [W] (into the body).
    conductivity : float
        ``lambda`` [W m^-1 K^-1].
    diffusivity : float
        ``kappa`` [m^2 s^-1].
    velocity : float
        ``v0`` [m s^-1], ``>= 0``.

    Returns
    -------
    ndarray
        Temperature rise [K].
    """
    lam = _positive("conductivity", conductivity)
    kap = _positive("diffusivity", diffusivity)
    if not (np.isfinite(velocity) and velocity >= 0):
        raise ValueError(f"velocity must be finite and >= 0, got {velocity!r}")
    x = np.asarray(x, dtype=float)
    R = np.sqrt(x * x + np.asarray(y, float) ** 2 + np.asarray(z, float) ** 2)
    return heat_flow / (2.0 * np.pi * lam * R) * np.exp(-velocity * (R - x) / (2.0 * kap))


def moving_point_source_scaled(x, y, z, peclet: float):
    """Scaled moving point source, ``T lambda a / Q = exp(Pe (x - R)) / (2 pi R)``, lengths in ``a``.

    Parameters
    ----------
    x, y, z : array_like
        Position relative to the source [units of a].
    peclet : float
        ``Pe = v0 a / (2 kappa)``.

    Returns
    -------
    ndarray
        Temperature in units of ``Q / (lambda a)``.
    """
    pe = _peclet(peclet)
    x = np.asarray(x, dtype=float)
    R = np.sqrt(x * x + np.asarray(y, float) ** 2 + np.asarray(z, float) ** 2)
    return np.exp(pe * (x - R)) / (2.0 * np.pi * R)


def _exprel_neg(s):
    """``(1 - exp(-s))/s`` with the limit 1 at ``s = 0``."""
    s = np.asarray(s, dtype=float)
    out = np.ones_like(s)
    nz = s > 1e-12
    out[nz] = -np.expm1(-s[nz]) / s[nz]
    return out


def _surface_temperature_integrand(phi, px, py, pe):
    """Integrand in the field-point polar angle: ``rho_max E(Pe rho_max (1 + cos phi))``."""
    c, s = np.cos(phi), np.sin(phi)
    pe_dot = px * c + py * s
    disc = pe_dot * pe_dot + 1.0 - (px * px + py * py)
    rho_max = np.maximum(-pe_dot + np.sqrt(np.maximum(disc, 0.0)), 0.0)
    return rho_max * _exprel_neg(pe * rho_max * (1.0 + c))


def uniform_flux_surface_temperature(x, y=0.0, peclet: float = 0.0, n_angle: int | None = None, *,
                                     radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0):
    """Surface temperature of a uniformly heated disk at any Pe [K].

    At Pe = 0 the closed form ``T = (2 q a/(pi lambda)) E(r/a)`` (``E`` the complete
    elliptic integral of the second kind of modulus ``r/a``). For Pe > 0 the exact
    Green's-function integral of Eq. 33 over the disk ``x^2 + y^2 < a^2`` in polar
    coordinates ``(rho, phi)`` centred on the field point ``P`` (:func:`_uniform_flux_polar`):
    the ``1/R`` singularity drops out and the ``rho`` integral is elementary,

    ``T(P) = (q a/lambda) (1/2 pi) int_0^{2 pi} rho_max E(Pe rho_max (1 + cos phi)) d phi``,
    ``E(s) = (1 - exp(-s))/s``, ``rho_max(phi)`` the distance from ``P`` to the rim along
    ``phi`` (lengths in units of ``a``).

    Parameters
    ----------
    x, y : array_like
        Field point on the disk [m], ``x^2 + y^2 <= a^2`` (material streams along +x).
    peclet : float
        ``Pe = v0 a/(2 kappa)``.
    n_angle : int, optional
        Pe > 0: a ``n_angle``-point periodic trapezoidal rule (vectorised,
        spectrally accurate inside the disk); default adaptive quadrature
        (``scipy.integrate.quad``) point by point.
    radius, conductivity, q : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], flux [W m^-2]; the defaults give the
        scaled temperature (units of ``q a/lambda``, lengths in ``a``).

    Returns
    -------
    ndarray
        Temperature rise [K].
    """
    pe = _peclet(peclet)
    a = _positive("radius", radius)
    scale = _flux_scale(radius, conductivity, q)
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float) / a, np.asarray(y, dtype=float) / a)
    if np.any(x * x + y * y > 1.0 + 1e-12):
        raise ValueError("field point must lie on the disk, x^2 + y^2 <= radius^2")
    if pe == 0.0:
        return scale * 2.0 / np.pi * special.ellipe(np.minimum(x * x + y * y, 1.0))
    return scale * _uniform_flux_polar(x, y, pe, n_angle)


def _uniform_flux_polar(x, y, pe: float, n_angle: int | None = None):
    """The polar Green's-function quadrature of :func:`uniform_flux_surface_temperature` (scaled, any Pe)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    if n_angle is not None:
        phi = 2.0 * np.pi * np.arange(n_angle) / n_angle
        vals = _surface_temperature_integrand(phi, x[..., None], y[..., None], pe)
        return vals.mean(axis=-1)
    out = np.empty(x.shape)
    for idx in np.ndindex(x.shape):
        px, py = float(x[idx]), float(y[idx])
        f = lambda p: float(_surface_temperature_integrand(np.array(p), px, py, pe))  # noqa: E731
        # the integrand is even in phi when py = 0; integrate over [0, 2 pi] in two halves
        v1, _ = integrate.quad(f, 0.0, np.pi, limit=200, epsabs=1e-13, epsrel=1e-11)
        v2, _ = integrate.quad(f, np.pi, 2 * np.pi, limit=200, epsabs=1e-13, epsrel=1e-11)
        out[idx] = (v1 + v2) / (2.0 * np.pi)
    return out


def uniform_flux_temperature(x, y, z, peclet: float, n_r: int = 48, n_theta: int = 128, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0):
    """Temperature of the uniformly heated disk anywhere at least ``a/4`` away from the disk.

    Direct Gauss-Legendre (radius) times trapezoidal (angle) quadrature of Eq. 33
    over the disk, ``T = (1/2 pi) int_disk exp(Pe (d_x - |d|)) / |d| dA'`` with
    ``d = P - X'``; the integrand is smooth at such distances. Use it for the
    far field; on the disk use :func:`uniform_flux_surface_temperature`.

    Parameters
    ----------
    x, y, z : array_like
        Field point [m], ``z <= 0``, distance to the disk ``>= a/4``.
    peclet : float
        ``Pe``.
    n_r, n_theta : int
        Quadrature nodes in radius and angle.
    radius, conductivity, q : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], flux [W m^-2]; the defaults give the
        scaled value (units of ``q a/lambda``, lengths in ``a``).

    Returns
    -------
    ndarray
        Temperature rise [K].
    """
    pe = _peclet(peclet)
    a = _positive("radius", radius)
    scale = _flux_scale(radius, conductivity, q)
    x, y, z = np.broadcast_arrays(*(np.asarray(c, dtype=float) / a for c in (x, y, z)))
    if np.any(z > 0):
        raise ValueError("z must be <= 0 (the body)")
    rxy = np.hypot(x, y)
    dist = np.hypot(np.maximum(rxy - 1.0, 0.0), z)
    if np.any(dist < 0.25):
        raise ValueError("field point must be at least a/4 away from the disk")
    g, gw = np.polynomial.legendre.leggauss(n_r)
    r = 0.5 * (g + 1.0)
    wr = 0.5 * gw * r
    th = 2.0 * np.pi * np.arange(n_theta) / n_theta
    xs = (r[:, None] * np.cos(th)).ravel()
    ys = (r[:, None] * np.sin(th)).ravel()
    ws = (wr[:, None] * np.full(n_theta, 2.0 * np.pi / n_theta)).ravel()
    dx = x[..., None] - xs
    d = np.sqrt(dx**2 + (y[..., None] - ys) ** 2 + z[..., None] ** 2)
    return scale * np.sum(np.exp(pe * (dx - d)) / d * ws, axis=-1) / (2.0 * np.pi)


def _overlap_area(s):
    """Area of two unit disks whose centres are ``s`` apart, ``0 <= s <= 2``."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 2.0)
    return 2.0 * np.arccos(s / 2.0) - 0.5 * s * np.sqrt(4.0 - s * s)


def uniform_flux_mean_temperature(peclet: float = 0.0, n_quad: int = 200, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Mean surface temperature of a uniformly heated disk at any Pe (real-space exact integral).

    Averaging the Green's function over source and field points gives the
    disk's autocorrelation (overlap area ``A(s)`` of two unit disks ``s`` apart),
    and the angular integral of Eq. 33 is ``2 pi I0(Pe s) exp(-Pe s)``:

    ``T_mean = (1/pi) int_0^2 A(s) exp(-Pe s) I0(Pe s) ds``  [units of q a/lambda],

    ``8/(3 pi)`` at Pe = 0. Evaluated by composite Gauss-Legendre.

    Parameters
    ----------
    peclet : float
        ``Pe = v0 a/(2 kappa)``.
    n_quad : int
        Gauss-Legendre nodes (the integrand is smooth except for a
        ``(2 - s)^(3/2)`` end point behaviour, handled by ``s = 2 - 2 t^2``).
    radius, conductivity, q : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], flux [W m^-2]; the defaults give the
        scaled value (units of ``q a/lambda``).

    Returns
    -------
    float
        ``T_mean`` [K]; exactly ``8 q a/(3 pi lambda)`` at Pe = 0.
    """
    pe = _peclet(peclet)
    scale = _flux_scale(radius, conductivity, q)
    if pe == 0.0:
        return 8.0 / (3.0 * np.pi) * scale
    t, w = np.polynomial.legendre.leggauss(n_quad)
    t = 0.5 * (t + 1.0)
    w = 0.5 * w
    s = 2.0 - 2.0 * t * t  # ds = -4 t dt
    f = _overlap_area(s) * special.i0e(pe * s) * 4.0 * t
    return float(scale * np.sum(f * w) / np.pi)


def _psi(c: np.ndarray, n_panels: int = 24, n_gl: int = 12) -> np.ndarray:
    """``int_0^{pi/2} Re (1 + i c sin(phi))^(-1/2) d phi`` on geometrically graded panels."""
    c = np.asarray(c, dtype=float)
    edges = 0.5 * np.pi * np.concatenate([[0.0], np.geomspace(1e-8, 1.0, n_panels)])
    g, gw = np.polynomial.legendre.leggauss(n_gl)
    lo, hi = edges[:-1, None], edges[1:, None]
    phi = (0.5 * (hi - lo) * (g + 1.0) + lo).ravel()
    wphi = (0.5 * (hi - lo) * gw).ravel()
    z = 1.0 + 1j * c[..., None] * np.sin(phi)
    return np.sum(np.real(z ** -0.5) * wphi, axis=-1)


def uniform_flux_mean_temperature_fourier(peclet: float, k_max: float | None = None, panels_per_unit: int = 2, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Mean surface temperature of a uniformly heated disk at any Pe (Fourier-space integral).

    With ``T_hat = q_hat / gamma``, ``gamma = sqrt(k^2 + 2 i Pe k_x)`` and
    ``q_hat = 2 pi J1(k)/k``, Parseval gives

    ``T_mean = 8/(3 pi) + (4/pi) int_0^inf J1(k)^2/k^2 [psi(2 Pe/k) - pi/2] dk``,
    ``psi(c) = int_0^{pi/2} Re (1 + i c sin phi)^(-1/2) d phi``,

    in units of ``q a / lambda``. Independent of :func:`uniform_flux_mean_temperature`
    (spectral instead of real space); the bracket decays like ``(Pe/k)^2``, so
    truncation at ``k_max`` costs ``O(Pe^2 / k_max^4)``.

    Parameters
    ----------
    peclet : float
        ``Pe``.
    k_max : float, optional
        Truncation wavenumber [1/a]; default ``400 max(1, sqrt(Pe/5))``, which
        keeps the truncation error below ~1e-9 relative.
    panels_per_unit : int
        Gauss-Legendre panels (12 nodes each) per unit of ``k``.

    radius, conductivity, q : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], flux [W m^-2]; the defaults give the
        scaled value (units of ``q a/lambda``).

    Returns
    -------
    float
        ``T_mean`` [K].
    """
    pe = _peclet(peclet)
    scale = _flux_scale(radius, conductivity, q)
    if pe == 0.0:
        return 8.0 / (3.0 * np.pi) * scale
    if k_max is None:
        k_max = 400.0 * max(1.0, np.sqrt(pe / 5.0))
    n_panels = int(np.ceil(k_max * panels_per_unit))
    # the bracket varies on the scale k ~ Pe (and like sqrt(k) at k = 0): grade towards 0
    k_low = 1e-8 * min(1.0, pe)
    n_geo = int(np.ceil(6 * np.log10(1.0 / k_low)))
    edges = np.concatenate([[0.0], np.geomspace(k_low, 1.0, n_geo), np.linspace(1.0, k_max, n_panels + 1)[1:]])
    g, gw = np.polynomial.legendre.leggauss(12)
    lo, hi = edges[:-1, None], edges[1:, None]
    k = (0.5 * (hi - lo) * (g + 1.0) + lo).ravel()
    wk = (0.5 * (hi - lo) * gw).ravel()
    bracket = _psi(2.0 * pe / k) - 0.5 * np.pi
    j1k = special.j1(k) / k
    return float(scale * (8.0 / (3.0 * np.pi) + 4.0 / np.pi * np.sum(j1k * j1k * bracket * wk)))


def uniform_flux_max_temperature(peclet: float = 0.0, return_position: bool = False, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0):
    """Maximum surface temperature of a uniformly heated disk at any Pe.

    By symmetry the maximum lies on the centre line ``y = 0``; at Pe = 0 it is
    the centre value 1, for Pe > 0 it moves downstream (``x > 0``) towards the
    trailing edge. Found with a bounded scalar maximisation of
    :func:`uniform_flux_surface_temperature` (adaptive quadrature).

    Parameters
    ----------
    peclet : float
        ``Pe``.
    return_position : bool
        Also return the position ``x`` [m] of the maximum.
    radius, conductivity, q : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1], flux [W m^-2]; the defaults give the
        scaled value (units of ``q a/lambda``, lengths in ``a``).

    Returns
    -------
    float or (float, float)
        ``T_max`` [K] (and its ``x`` [m]).
    """
    pe = _peclet(peclet)
    a = _positive("radius", radius)
    scale = _flux_scale(radius, conductivity, q)
    if pe == 0.0:
        return (scale, 0.0) if return_position else scale
    f = lambda x: -float(_uniform_flux_polar(x, 0.0, pe)[()])  # noqa: E731
    res = optimize.minimize_scalar(f, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-7})
    if not res.success:
        raise RuntimeError(f"maximisation of the surface temperature did not converge at Pe={pe}")
    # the maximum may sit at the rim for very large Pe; compare with the end point
    t_max, x_max = -res.fun, res.x
    t_edge = -f(1.0)
    if t_edge > t_max:
        t_max, x_max = t_edge, 1.0
    return (scale * t_max, a * x_max) if return_position else scale * t_max


def uniform_flux_mean_temperature_high_peclet(peclet: float, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Jaeger-type high-Pe asymptote of the uniform-flux disk's mean temperature.

    Each surface strip at ``y`` is heated for ``(x + sqrt(1-y^2)) a / v0``
    seconds by 1D conduction, ``T = 2 q sqrt(kappa t/pi)/lambda``; averaging over
    the disk gives ``T_mean = (8/(3 pi)) B(1/2, 7/4) / sqrt(pi Pe)``
    ``= 1.2205 / sqrt(pi Pe)`` [units of q a/lambda].
    """
    pe = _peclet(peclet)
    return _flux_scale(radius, conductivity, q) * 8.0 / (3.0 * np.pi) * special.beta(0.5, 1.75) / np.sqrt(np.pi * pe)


def uniform_flux_max_temperature_high_peclet(peclet: float, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Jaeger-type high-Pe asymptote of the maximum (trailing edge): ``2 / sqrt(pi Pe)`` [q a/lambda]."""
    pe = _peclet(peclet)
    return _flux_scale(radius, conductivity, q) * 2.0 / np.sqrt(np.pi * pe)


def uniform_flux_mean_temperature_tian_kennedy(peclet: float, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Tian-Kennedy-style interpolation of the mean temperature, ``A / sqrt(pi (c + Pe))``.

    ``A = (8/(3 pi)) B(1/2, 7/4)`` is the high-Pe coefficient and ``c`` is set so
    that Pe = 0 gives ``8/(3 pi)`` exactly (``c = 0.6580``). The form is that of
    the Tian & Kennedy (1994) interpolations; both constants are derived here
    from the two exact limits, not taken from their paper.
    """
    pe = _peclet(peclet)
    A = 8.0 / (3.0 * np.pi) * special.beta(0.5, 1.75)
    c = (A / (8.0 / (3.0 * np.pi))) ** 2 / np.pi
    return _flux_scale(radius, conductivity, q) * A / np.sqrt(np.pi * (c + pe))


def uniform_flux_max_temperature_tian_kennedy(peclet: float, *, radius: float = 1.0, conductivity: float = 1.0, q: float = 1.0) -> float:
    """Tian-Kennedy-style interpolation of the maximum, ``2 / sqrt(pi (4/pi + Pe))`` [q a/lambda].

    Exact at Pe = 0 (centre value 1) and at Pe -> inf (:func:`uniform_flux_max_temperature_high_peclet`).
    """
    pe = _peclet(peclet)
    return _flux_scale(radius, conductivity, q) * 2.0 / np.sqrt(np.pi * (4.0 / np.pi + pe))


def conductance_ratio_small_peclet(peclet: float) -> float:
    """Leading-order small-Pe conductance of the isothermal disk, ``Q/(4 a lambda Delta T) = 1 + 2 Pe/pi``.

    Matched asymptotics: seen from the Oseen scale ``kappa/v0``, the contact is
    the point source of Eq. 33, whose inner expansion
    ``Q/(2 pi lambda) (1/R - Pe/a + ...)`` shows the near field a uniform
    depression ``Q Pe/(2 pi lambda a)``; the disk therefore sits
    ``Delta T + Q Pe/(2 pi lambda a)`` above its surroundings and
    ``Q = 4 a lambda Delta T (1 + 2 Pe/pi + O(Pe^2))``. The same argument gives
    ``d T_mean/d Pe = -1/2`` for the uniform-flux disk, which the exact integral
    :func:`uniform_flux_mean_temperature` confirms.
    """
    return 1.0 + 2.0 * _peclet(peclet) / np.pi


def conductance_ratio_high_peclet(peclet: float) -> float:
    """Jaeger-type high-Pe conductance of the isothermal disk, ``Q/(4 a lambda Delta T) -> B(1/2, 5/4) sqrt(Pe/pi)``.

    1D conduction into each strip, ``q = lambda Delta T / sqrt(pi kappa t)``,
    integrated over the disk; ``B(1/2, 5/4)/sqrt(pi) = 0.98624``.
    """
    return special.beta(0.5, 1.25) * np.sqrt(_peclet(peclet) / np.pi)
