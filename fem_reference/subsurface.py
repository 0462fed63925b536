"""Frictional heat released *below* the contact: a volumetric source in the elastomer.

The heat partition of :doc:`/model/heat-3d` (PHYSICS.md §9) has two limits for the chain's
contact law: the *parallel* law ``Q = 4 a Delta T (lambda_1 + lambda_2)`` (heat released
on the interface, both bodies at the interface temperature, :ref:`eq-heat-partition`) and
the paper's *series* law ``Q = 4 a lambda* Delta T``, ``1/lambda* = 1/lambda_1 + 1/lambda_2``
(:ref:`eq-series-conductivity`, a passage through the contact). Hysteresis heat is released
inside the rubber within a depth of order ``a``, not on the interface. This module solves
that case at Pe = 0 and says how far its temperatures are from each law.

Problem
-------
Axisymmetric, steady, Pe = 0, lengths in units of the contact radius ``a`` inside the
solver (:mod:`fem_reference.mesh` conventions):

* body 1 (the elastomer, ``z < 0``, ``lambda1``) carries a heat source of total power
  ``Q`` (``power``, default 1 W) in the cylinder ``r < a, -depth < z < 0`` (uniform in
  ``z``; its lateral distribution is ``shape``, below);
* body 2 (the counter body, ``z > 0``, ``lambda2``) touches body 1 only on the disk
  ``r < a``; outside it the plane ``z = 0`` is an insulating slit
  (:func:`fem_reference.mesh.two_body_meridian_mesh`); ``lambda2 = inf`` is a perfectly
  conducting counter body (``T = 0`` on the disk, a Dirichlet condition on body 1 alone),
  ``lambda2 = 0`` an insulating one (body 1 alone, its surface insulated everywhere);
* both far fields at ``T = 0`` (monopole Robin condition on the outer spheroid,
  :func:`fem_reference.forms.robin_monopole_axisymmetric`).

Source shapes (``shape``), ``s(r, z)`` [W m^-3] for ``r < a, -depth < z < 0``:

* ``"uniform"``: ``s = Q/(pi a^2 depth)``; at ``depth = 0`` the uniform surface flux
  ``Q/(pi a^2)`` on the disk. At rest its interface mean is ``32/(3 pi^2) = 1.081`` times
  the parallel law's ``Delta T`` (the uniform-flux disk's mean over the isothermal one's,
  :ref:`eq-uniform-flux-disk`), so the ratios at ``depth = 0`` are not 1.
* ``"isothermal"``: ``s = Q/(2 pi a depth sqrt(a^2 - r^2))``: the lateral distribution of
  the isothermal disk's flux (:ref:`eq-isothermal-disk-flux`), i.e. the MDR image of a
  uniform heat line density of the chain, spread uniformly over the depth. At
  ``depth = 0`` the interface is isothermal and the parallel law exact (to the mesh
  error): the ratios isolate the effect of the depth.

``depth = 0`` is the flux on the disk itself, loaded exactly as
:func:`fem_reference.solve.interface_heat` loads it (same mesh, same matrix): the two
agree to rounding.

Discretisation and its error
----------------------------
P1 triangles on the graded oblate-spheroidal meridian mesh of
:mod:`fem_reference.mesh` (40 cells per quarter turn at ``refine = 0``, square cells of
size ``~h = (pi/2)/40`` under the disk centre, ``~h^2`` at the rim where the temperature
has its ``rho^(1/2)`` edge singularity). The mesh is not aligned with the source's
boundary (``z = -depth`` and ``r = a``); the source loads are integrated *exactly* over the
intersection of every triangle with the source cylinder instead (each triangle is cut
into vertical slabs between its vertices and the points where its edges cross
``z = -depth``, clipped at ``r = a``; in each slab the chord is linear in ``r``, and the
``r`` integral is a Gauss-Legendre rule of ``GAUSS_POINTS`` points in ``theta = arcsin(r/a)``,
which removes the ``1/sqrt(a^2 - r^2)`` of the isothermal shape and is exact to rounding
on the slabs' widths). So the generated power is ``Q`` to rounding, and the heat-weighted
mean temperature of the source, ``int s T dV / Q = sum_i F_i T_i`` (``F_i`` the loads), is
the exact mean of the P1 field. What remains is the discretisation error of the field,
measured by :func:`subsurface_convergence` (``refine`` 0, 1, 2, ...: cells per direction
times ``sqrt 2`` per level; observed order and a Richardson estimate). Measured on the
validation grid (``validation/check_subsurface_heat.py``, depth/a in {0, 0.25, 0.5, 1, 2},
lambda2/lambda1 in {1, 10, inf}, both shapes): the source mean converges with order
1.8-2.0 in the cell size, from below (the P1 field is too cold); its error at
``refine = 0`` (40 cells) is 0.12-0.77 % for the uniform shape and up to 1.0 % for the
isothermal one (largest for ``lambda2 = inf`` at ``depth = a/4``, where the source's corner
meets the wall's edge singularity), the change from ``refine = 0`` to ``1`` at most 4.8e-3,
and the estimated error at ``refine = 3`` at most 1.6e-3. The far field (outer radius 40 a against
80 a) moves it by < 1e-4 at ``depth = 2a``.

An exact partition identity
---------------------------
Body 2 is the mirror image of body 1 (same disk, same slit, same far field), so its
Dirichlet-to-Neumann map on the disk is ``lambda2/lambda1`` times that of body 1 without
the source. Eliminating the disk flux, the field in body 1 is the conductivity-weighted
mean of the two limits of the counter body,

    T(lambda2) = (lambda1 T_insulated + lambda2 T_conducting) / (lambda1 + lambda2),

``T_insulated`` the field with ``lambda2 = 0`` and ``T_conducting`` with ``lambda2 = inf``
(:func:`partition_mixture`), and the heat into the counter body is
``lambda2/(lambda1 + lambda2)`` times the perfectly conducting one's. At ``depth = 0``
(``T_conducting = 0``, all heat into a conducting wall) this is the parallel law's split.
The mesh of body 2 is the exact mirror of body 1's, so the identity holds for the discrete
solutions too, to rounding: every ``lambda2`` follows from the two limits, which depend only
on ``depth/a``, ``shape`` and ``lambda1``.

Heat flows: ``heat_flow_2`` (into the counter body) is the variationally consistent
reaction of body 1 at the disk nodes, ``sum_{i in disk} (f - K_1 T)_i``; ``heat_flow_1``
(the part that leaves body 1 through its own far field) is the outflow of its Robin
condition. Both are exact consequences of the discrete equations, so
``heat_flow_1 + heat_flow_2 = Q`` to the solver's residual (a check of the assembly, not
of the mesh).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import skfem
from skfem import Basis, ElementTriP1, FacetBasis, asm

from fem_reference import analytic, forms
from fem_reference import mesh as fmesh
from fem_reference import solve as fsolve
from fem_reference._threads import single_threaded_blas

__all__ = [
    "SubsurfaceHeatResult",
    "subsurface_heat",
    "subsurface_convergence",
    "insulated_uniform_axis_temperature",
    "partition_mixture",
    "source_loads",
    "SHAPES",
    "DEPTH_MAX",
    "GAUSS_POINTS",
]

#: lateral distributions of the source (module docstring)
SHAPES = ("uniform", "isothermal")
#: largest source depth [units of a]
DEPTH_MAX = 5.0
#: the source must lie well inside the outer boundary: depth <= outer_radius * DEPTH_OUTER_FRACTION
DEPTH_OUTER_FRACTION = 0.125
#: Gauss-Legendre points per slab of the exact source integration
GAUSS_POINTS = 8


# --------------------------------------------------------------------------- exact source loads


class _IsothermalFlux:
    """``q(rho) = 1/(2 pi sqrt(1 - rho^2))`` on the unit disk (total ``2 pi int q rho = 1``),
    with the exact moments of the radial-flux protocol (:func:`fem_reference.forms.radial_hat_loads`)."""

    @staticmethod
    def flux_moments(rho0, rho1):
        rho0 = np.clip(np.asarray(rho0, dtype=float), 0.0, 1.0)
        rho1 = np.clip(np.asarray(rho1, dtype=float), 0.0, 1.0)
        c0, c1 = np.sqrt(1.0 - rho0**2), np.sqrt(1.0 - rho1**2)
        # int rho/sqrt(1-rho^2) = c0 - c1 = (rho1^2 - rho0^2)/(c0 + c1) (no cancellation at the rim)
        den = c0 + c1
        m1 = np.where(den > 0, (rho1**2 - rho0**2) / np.where(den > 0, den, 1.0), 0.0)
        m2 = 0.5 * ((np.arcsin(rho1) - np.arcsin(rho0)) - (rho1 * c1 - rho0 * c0))
        return m1 / (2.0 * np.pi), m2 / (2.0 * np.pi)


def _surface_flux(shape: str):
    """The ``depth = 0`` limit of ``shape`` as a radial flux on the unit disk, ``2 pi int q rho = 1``."""
    if shape == "uniform":
        return forms.PolynomialRadialFlux([1.0 / np.pi])
    return _IsothermalFlux()


def _edge(ra, za, rb, zb):
    """Slope and intercept data of the edge ``(ra, za) -> (rb, zb)`` as a function of ``r``."""
    dr = rb - ra
    slope = np.where(dr > 0, (zb - za) / np.where(dr > 0, dr, 1.0), 0.0)
    return ra, za, slope


def _edge_z(e, r):
    ra, za, slope = e
    return za[..., None] + (r - ra[..., None]) * slope[..., None]


def _crossing(e, depth, lo, hi):
    """``r`` in ``(lo, hi)`` where the edge meets ``z = -depth``; ``lo`` where it does not."""
    ra, za, slope = e
    ok = slope != 0.0
    r = ra + np.where(ok, (-depth - za) / np.where(ok, slope, 1.0), 0.0)
    inside = ok & (r > lo) & (r < hi)
    return np.where(inside, r, lo)


def source_loads(p: np.ndarray, t: np.ndarray, depth: float, shape: str = "uniform",
                 n_gauss: int = GAUSS_POINTS) -> np.ndarray:
    """Exact loads ``F_i = int sigma phi_i r dr dz`` of the source cylinder on a P1 meridian mesh.

    ``sigma`` is the scaled source density of ``shape`` (module docstring) in the cylinder
    ``r < 1, -depth < z < 0`` (units of ``a``), normalised so that
    ``2 pi int sigma r dr dz = 1``; ``phi_i`` the hat functions of the triangles ``t``.

    Parameters
    ----------
    p : ndarray, shape (2, n_nodes)
        Node coordinates ``(r, z)`` [units of a].
    t : ndarray, shape (3, n_triangles)
        The triangles that may carry the source (those of body 1, ``z <= 0``).
    depth : float
        Source depth [units of a], ``> 0``.
    shape : {"uniform", "isothermal"}
        Lateral distribution.
    n_gauss : int
        Gauss-Legendre points per slab (in ``theta = arcsin r``).

    Returns
    -------
    ndarray, shape (n_nodes,)
        ``F_i`` [dimensionless]; ``2 pi sum F_i = 1`` to rounding.
    """
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {SHAPES}, got {shape!r}")
    if not (np.isfinite(depth) and depth > 0):
        raise ValueError(f"depth must be a finite number > 0 (units of a), got {depth!r}")
    n = p.shape[1]
    F = np.zeros(n)
    P = p[:, t]  # (2, 3, ne)
    cand = (P[0].min(axis=0) < 1.0) & (P[1].max(axis=0) > -depth)
    t = t[:, cand]
    P = P[:, :, cand]
    if t.shape[1] == 0:
        return F
    r, z = P[0], P[1]
    # hat functions phi_i(r, z) = [1, r, z] . c_i with M c_i = e_i, M = [[1, r_j, z_j]]
    M = np.stack([np.ones_like(r), r, z], axis=-1).transpose(1, 0, 2)  # (ne, 3 vertices, 3)
    C = np.linalg.inv(M)  # columns: coefficients of phi_i
    order = np.argsort(r, axis=0, kind="stable")
    rs = np.take_along_axis(r, order, axis=0)
    zs = np.take_along_axis(z, order, axis=0)
    e01 = _edge(rs[0], zs[0], rs[1], zs[1])
    e02 = _edge(rs[0], zs[0], rs[2], zs[2])
    e12 = _edge(rs[1], zs[1], rs[2], zs[2])
    x, w = np.polynomial.legendre.leggauss(int(n_gauss))
    for (lo, hi), (ea, eb) in (((rs[0], rs[1]), (e01, e02)), ((rs[1], rs[2]), (e12, e02))):
        c1 = _crossing(ea, depth, lo, hi)
        c2 = _crossing(eb, depth, lo, hi)
        bounds = np.sort(np.stack([lo, c1, c2, hi]), axis=0)
        bounds = np.clip(bounds, 0.0, 1.0)
        for k in range(3):
            th0 = np.arcsin(bounds[k])
            th1 = np.arcsin(bounds[k + 1])
            half = 0.5 * (th1 - th0)
            theta = th0[:, None] + half[:, None] * (x[None, :] + 1.0)  # (ne, nq)
            wq = half[:, None] * w[None, :]
            rq = np.sin(theta)
            za, zb = _edge_z(ea, rq), _edge_z(eb, rq)
            zlo = np.maximum(np.minimum(za, zb), -depth)
            zhi = np.minimum(np.maximum(np.maximum(za, zb), -depth), 0.0)
            length = np.maximum(zhi - zlo, 0.0)
            zmid = 0.5 * (zlo + zhi)
            # sigma dr = dens d theta: uniform sigma = 1/(pi d), dr = cos(theta) d theta;
            # isothermal sigma = 1/(2 pi d cos(theta)), so sigma dr = d theta/(2 pi d)
            dens = np.cos(theta) / (np.pi * depth) if shape == "uniform" else np.full_like(theta, 0.5 / (np.pi * depth))
            base = wq * dens * rq * length  # (ne, nq)
            for i in range(3):
                phi = C[:, 0, i, None] + C[:, 1, i, None] * rq + C[:, 2, i, None] * zmid
                np.add.at(F, t[i], np.sum(base * phi, axis=1))
    return F


# --------------------------------------------------------------------------- analytic reference


def insulated_uniform_axis_temperature(z, depth: float, radius: float = 1.0, conductivity: float = 1.0,
                                       power: float = 1.0):
    """Axis temperature of the uniform source under an insulated surface (``lambda2 = 0``), exact.

    With the plane ``z = 0`` insulated everywhere the half-space problem is the full space
    with the source mirrored (the cylinder ``r < a, |z| < depth``, density
    ``s = Q/(pi a^2 depth)``). Its potential on the axis is elementary:
    ``T(0, z) = s/(2 lambda) [G(z + d) - G(z - d)]``,
    ``G(u) = (u sqrt(a^2 + u^2) + a^2 asinh(u/a))/2 - u |u|/2``. At ``depth -> 0`` and
    ``z = 0`` it is the uniform-flux disk's centre ``q a/lambda`` with ``q = Q/(pi a^2)``.

    Parameters
    ----------
    z : array_like
        Heights on the axis [m], ``z <= 0``.
    depth : float
        Source depth [m], ``> 0``.
    radius : float
        ``a`` [m].
    conductivity : float
        ``lambda1`` [W m^-1 K^-1].
    power : float
        ``Q`` [W].

    Returns
    -------
    ndarray
        Temperature rise [K].
    """
    a = fsolve._check_positive("radius", radius)
    d = fsolve._check_positive("depth", depth)
    lam = fsolve._check_positive("conductivity", conductivity)
    q = fsolve._check_positive("power", power)
    z = np.asarray(z, dtype=float)

    def G(u):
        return 0.5 * (u * np.sqrt(a * a + u * u) + a * a * np.arcsinh(u / a)) - 0.5 * u * np.abs(u)

    s = q / (np.pi * a * a * d)
    return s / (2.0 * lam) * (G(z + d) - G(z - d))


def partition_mixture(lambda1: float, lambda2: float, insulated, conducting):
    """The exact two-limit form of the subsurface problem (module docstring).

    ``(lambda1 insulated + lambda2 conducting)/(lambda1 + lambda2)``: any linear functional
    of body 1's temperature (the source mean, the interface mean, a nodal field) for a counter
    body of conductivity ``lambda2``, from its values with an insulating (``lambda2 = 0``)
    and a perfectly conducting (``lambda2 = inf``) counter body.

    Parameters
    ----------
    lambda1 : float
        Conductivity of the elastomer [W m^-1 K^-1], finite and ``> 0``.
    lambda2 : float
        Conductivity of the counter body [W m^-1 K^-1] in ``[0, inf]``.
    insulated, conducting : float or ndarray
        The functional with ``lambda2 = 0`` and with ``lambda2 = inf`` [K].

    Returns
    -------
    float or ndarray
        The functional at ``lambda2`` [K] (``conducting`` for ``lambda2 = inf``).
    """
    l1 = fsolve._check_positive("lambda1", lambda1)
    l2 = _check_lambda2(lambda2)
    if math.isinf(l2):
        return conducting
    return (l1 * np.asarray(insulated) + l2 * np.asarray(conducting)) / (l1 + l2)


# --------------------------------------------------------------------------- result


@dataclass
class SubsurfaceHeatResult:
    """Heat released in a layer of the elastomer under a conducting counter body (Pe = 0).

    Attributes
    ----------
    lambda1, lambda2 : float
        Conductivities of body 1 (elastomer, ``z < 0``, carries the source) and body 2
        (counter body, ``z > 0``) [W m^-1 K^-1]; ``lambda2`` may be ``0`` (insulating) or
        ``inf`` (perfectly conducting).
    depth : float
        Source depth [m].
    radius : float
        Contact radius ``a`` [m].
    shape : str
        Lateral distribution of the source (``"uniform"`` or ``"isothermal"``).
    method : str
        ``"two-body"`` (``0 < lambda2 < inf``), ``"dirichlet"`` (``lambda2 = inf``) or
        ``"single-body"`` (``lambda2 = 0``).
    heat_flow : float
        Generated power ``Q`` [W] (the sum of the exact loads).
    heat_flow_1, heat_flow_2 : float
        Heat leaving through body 1's far field and heat entering body 2 through the disk [W].
    mean_interface_temperature, max_interface_temperature : float
        Area mean and maximum of the disk temperature [K] (far fields at 0).
    source_mean_temperature : float
        Heat-weighted mean temperature of the source, ``int s T dV / Q`` [K]: the
        temperature the rubber's viscosity sees where it dissipates.
    max_temperature : float
        Largest nodal temperature of the whole field [K].
    max_temperature_position : tuple of float
        ``(r, z)`` of that node [m].
    dT_parallel, dT_series, dT_single : float
        The laws' contact temperatures [K]: ``Q/(4 a (lambda1 + lambda2))`` (0 for
        ``lambda2 = inf``), ``Q/(4 a lambda*)`` (inf for ``lambda2 = 0``; ``lambda* = lambda1``
        for ``lambda2 = inf``) and ``Q/(4 a lambda1)``.
    refine, cells, outer_radius, dofs, seconds, residual
        Refinement level, cells per quarter turn, outer radius [units of a], nodes, wall
        time [s], backward error of the linear solve.
    mesh, temperature_field, disk_nodes, body, surface_nodes
        The field (meridian plane, units of a), for export (:func:`fem_reference.export.write_vtu`).
    """

    lambda1: float
    lambda2: float
    depth: float
    radius: float
    shape: str
    method: str
    heat_flow: float
    heat_flow_1: float
    heat_flow_2: float
    mean_interface_temperature: float
    max_interface_temperature: float
    source_mean_temperature: float
    max_temperature: float
    max_temperature_position: tuple
    dT_parallel: float
    dT_series: float
    dT_single: float
    refine: int
    cells: int
    outer_radius: float
    dofs: int
    seconds: float
    residual: float
    mesh: skfem.Mesh = field(repr=False)
    temperature_field: np.ndarray = field(repr=False)
    disk_nodes: np.ndarray = field(repr=False)
    body: np.ndarray = field(repr=False)
    surface_nodes: np.ndarray = field(repr=False)

    bc = "subsurface-heat"
    peclet = 0.0

    @staticmethod
    def _ratio(value: float, law: float) -> float:
        if law == 0.0:
            return math.inf if value > 0 else math.nan
        if math.isinf(law):
            return 0.0
        return value / law

    @property
    def ratio_parallel(self) -> float:
        """``source_mean_temperature / dT_parallel`` (inf for ``lambda2 = inf``; nan there at ``depth = 0``)."""
        return self._ratio(self.source_mean_temperature, self.dT_parallel)

    @property
    def ratio_series(self) -> float:
        """``source_mean_temperature / dT_series`` (0 for ``lambda2 = 0``)."""
        return self._ratio(self.source_mean_temperature, self.dT_series)

    @property
    def ratio_single(self) -> float:
        """``source_mean_temperature / dT_single`` (the elastomer alone, ``Q/(4 a lambda1)``)."""
        return self._ratio(self.source_mean_temperature, self.dT_single)

    @property
    def interface_ratio_parallel(self) -> float:
        """``mean_interface_temperature / dT_parallel``."""
        return self._ratio(self.mean_interface_temperature, self.dT_parallel)

    @property
    def interface_ratio_series(self) -> float:
        """``mean_interface_temperature / dT_series``."""
        return self._ratio(self.mean_interface_temperature, self.dT_series)

    @property
    def heat_fraction_2(self) -> float:
        """Share of the heat that enters the counter body, ``heat_flow_2 / heat_flow``."""
        return self.heat_flow_2 / self.heat_flow

    @property
    def points(self) -> np.ndarray:
        """Node coordinates in 3D [m] on the meridian plane ``y = 0``, shape (3, n)."""
        p = self.mesh.p * self.radius
        return np.vstack([p[0], np.zeros_like(p[0]), p[1]])

    @property
    def heat_flux_field(self) -> np.ndarray:
        """Element heat flux ``-lambda grad T`` [W m^-2], ``(q_r, 0, q_z)``, shape (3, nelements)."""
        lam = np.where(self.body == 1, self.lambda1, self.lambda2 if math.isfinite(self.lambda2) else 0.0)
        g = fsolve.p1_gradients(self.mesh, self.temperature_field) / self.radius
        return -lam * np.vstack([g[0], np.zeros_like(g[0]), g[1]])

    def as_dict(self) -> dict:
        """Scalar results as a JSON-serialisable dict (``inf``/``nan`` as floats)."""
        return {"bc": self.bc, "lambda1": self.lambda1, "lambda2": self.lambda2, "depth": self.depth,
                "radius": self.radius, "shape": self.shape, "method": self.method,
                "heat_flow": self.heat_flow, "heat_flow_1": self.heat_flow_1, "heat_flow_2": self.heat_flow_2,
                "heat_fraction_2": self.heat_fraction_2,
                "mean_interface_temperature": self.mean_interface_temperature,
                "max_interface_temperature": self.max_interface_temperature,
                "source_mean_temperature": self.source_mean_temperature,
                "max_temperature": self.max_temperature,
                "max_temperature_position": list(self.max_temperature_position),
                "dT_parallel": self.dT_parallel, "dT_series": self.dT_series, "dT_single": self.dT_single,
                "ratio_parallel": self.ratio_parallel, "ratio_series": self.ratio_series,
                "ratio_single": self.ratio_single, "interface_ratio_parallel": self.interface_ratio_parallel,
                "interface_ratio_series": self.interface_ratio_series,
                "refine": self.refine, "cells": self.cells, "outer_radius": self.outer_radius,
                "dofs": self.dofs, "seconds": self.seconds, "residual": self.residual}


# --------------------------------------------------------------------------- solver


def _check_lambda2(value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"lambda2 must be a number in [0, inf] (inf: perfectly conducting), got {value!r}") from None
    if math.isnan(v) or v < 0:
        raise ValueError(f"lambda2 must be a number in [0, inf] (inf: perfectly conducting), got {value!r}")
    return v


def _check_depth(depth, radius: float, outer_radius: float) -> float:
    try:
        d = float(depth)
    except (TypeError, ValueError):
        raise ValueError(f"depth must be a finite number >= 0 [m], got {depth!r}") from None
    if not (math.isfinite(d) and d >= 0):
        raise ValueError(f"depth must be a finite number >= 0 [m], got {depth!r}")
    top = min(DEPTH_MAX, DEPTH_OUTER_FRACTION * outer_radius)
    if d / radius > top * (1 + 1e-12):
        raise ValueError(f"depth must be in [0, {top:g}] radii (at most {DEPTH_MAX:g} and "
                         f"{DEPTH_OUTER_FRACTION:g} of outer_radius = {outer_radius:g}), got {d / radius:g} radii")
    return d


def _outer_facet_basis(m, body, element):
    nodes = m.outer_nodes_by_body[body]
    mask = np.zeros(m.mesh.nvertices, bool)
    mask[nodes] = True
    fac = m.outer_facets[np.all(mask[m.mesh.facets[:, m.outer_facets]], axis=0)]
    return FacetBasis(m.mesh, element, facets=fac, intorder=3)


def subsurface_heat(
    lambda1: float,
    lambda2: float,
    depth: float,
    radius: float = 1.0,
    shape: str = "uniform",
    refine: int = 0,
    base_cells: int | None = None,
    outer_radius: float | None = None,
    solver: str = "auto",
    power: float = 1.0,
) -> SubsurfaceHeatResult:
    """Steady temperatures of a heat source spread over a depth of the elastomer, Pe = 0.

    A source of total power ``Q = power`` fills the cylinder ``r < a, -depth < z < 0`` of
    body 1 (``lambda1``), under body 2 (``lambda2``) that touches it only on the disk
    ``r < a`` (insulating slit outside); far fields at 0 (module docstring). Compares the
    source's heat-weighted mean temperature with the parallel and the series laws.

    Parameters
    ----------
    lambda1 : float
        Conductivity of the elastomer [W m^-1 K^-1], finite and ``> 0``.
    lambda2 : float
        Conductivity of the counter body [W m^-1 K^-1] in ``[0, inf]``: ``inf`` is a
        perfectly conducting counter body (``T = 0`` on the disk), ``0`` an insulating one.
    depth : float
        Source depth [m] in ``[0, min(DEPTH_MAX, outer_radius/8) a]``; ``0`` is the flux
        on the disk (:func:`fem_reference.solve.interface_heat`'s load).
    radius : float
        Contact radius ``a`` [m], finite and ``> 0``.
    shape : {"uniform", "isothermal"}
        Lateral distribution of the source (module docstring); uniform in depth.
    refine : int
        Refinement level in ``[0, REFINE_MAX]``: cells per direction
        ``base_cells * 2**(refine/2)``.
    base_cells : int, optional
        Cells per quarter turn at ``refine = 0`` (default ``mesh.N_NU_2D`` = 40).
    outer_radius : float, optional
        Outer radius of both bodies [units of a] in ``[3, 1e4]``; default
        ``solve.OUTER_RADIUS_2D`` (40).
    solver : {"auto", "direct", "amg", "gmres"}
        Linear solver (``"auto"``: SuperLU).
    power : float
        Generated power ``Q`` [W], finite and ``> 0``.

    Returns
    -------
    SubsurfaceHeatResult

    Raises
    ------
    ValueError
        Bad input (the message names the parameter and its range).
    fem_reference.solve.SolverError
        The linear solve failed.
    """
    start = time.perf_counter()
    l1 = fsolve._check_positive("lambda1", lambda1)
    l2 = _check_lambda2(lambda2)
    a = fsolve._check_positive("radius", radius)
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {SHAPES}, got {shape!r}")
    refine, n_nu = fsolve._cells(refine, base_cells, three_d=False)
    outer = fsolve._check_outer_radius(fsolve.OUTER_RADIUS_2D if outer_radius is None else outer_radius)
    d = _check_depth(depth, a, outer)
    if solver not in fsolve.SOLVERS:
        raise ValueError(f"solver must be one of {fsolve.SOLVERS}, got {solver!r}")
    q_total = fsolve._check_positive("power", power)
    dirichlet = math.isinf(l2)
    two = 0.0 < l2 < math.inf
    method = "two-body" if two else ("dirichlet" if dirichlet else "single-body")

    with single_threaded_blas():
        m = fmesh.two_body_meridian_mesh(n_nu, outer) if two else fmesh.meridian_mesh(n_nu, outer)
        mesh = m.mesh
        e = ElementTriP1()
        body1 = np.nonzero(m.body == 1)[0]
        basis1 = Basis(mesh, e, intorder=2, elements=body1)
        K1 = asm(forms.diffusion_axisymmetric, basis1, k=l1)
        R1 = asm(forms.robin_monopole_axisymmetric, _outer_facet_basis(m, 1, e), k=l1)
        K = K1 + R1
        if two:
            basis2 = Basis(mesh, e, intorder=2, elements=np.nonzero(m.body == 2)[0])
            K = K + asm(forms.diffusion_axisymmetric, basis2, k=l2)
            K = K + asm(forms.robin_monopole_axisymmetric, _outer_facet_basis(m, 2, e), k=l2)
        D = m.disk_nodes
        rho = mesh.p[0, D]
        F = np.zeros(mesh.nvertices)
        if d == 0.0:
            F[D] = forms.radial_hat_loads(rho, _surface_flux(shape))
        else:
            F = source_loads(mesh.p, mesh.t[:, body1], d / a, shape)
        f = (q_total / a) * F
        lin = "direct" if solver == "auto" else solver
        if dirichlet:
            T, res = fsolve._dirichlet_solve(K, f, D, np.zeros(D.size), lin)
        else:
            T, res = fsolve.LinearSolver(K, lin).solve(f)
    sym = 2.0 * np.pi
    q_gen = sym * a * float(F.sum()) * (q_total / a)
    q2 = sym * a * float(np.sum((f - K1 @ T)[D]))
    q1 = sym * a * float(np.sum(R1 @ T))
    w = fsolve._radial_weights(rho)
    mean_i = float(np.dot(T[D], w) / w.sum())
    src_mean = float(sym * np.dot(F, T) / (sym * F.sum()))
    imax = int(np.argmax(T))
    lam_sum = l1 + l2
    lam_star = l1 if dirichlet else (0.0 if l2 == 0.0 else analytic.series_conductivity(l1, l2))
    dT_par = 0.0 if dirichlet else q_total / (4.0 * a * lam_sum)
    dT_ser = math.inf if lam_star == 0.0 else q_total / (4.0 * a * lam_star)
    return SubsurfaceHeatResult(
        lambda1=l1, lambda2=l2, depth=d, radius=a, shape=shape, method=method,
        heat_flow=q_gen, heat_flow_1=q1, heat_flow_2=q2,
        mean_interface_temperature=mean_i, max_interface_temperature=float(np.max(T[D])),
        source_mean_temperature=src_mean, max_temperature=float(T[imax]),
        max_temperature_position=(float(mesh.p[0, imax] * a), float(mesh.p[1, imax] * a)),
        dT_parallel=dT_par, dT_series=dT_ser, dT_single=q_total / (4.0 * a * l1),
        refine=refine, cells=n_nu, outer_radius=float(m.grid.outer_radius), dofs=int(mesh.nvertices),
        seconds=time.perf_counter() - start, residual=float(res),
        mesh=mesh, temperature_field=T, disk_nodes=D, body=m.body, surface_nodes=m.surface_nodes)


# --------------------------------------------------------------------------- mesh convergence


#: quantities followed by :func:`subsurface_convergence`
CONVERGENCE_KEYS = ("source_mean_temperature", "mean_interface_temperature", "max_temperature")


def subsurface_convergence(lambda1: float, lambda2: float, depth: float, levels=(0, 1, 2), **kwargs) -> dict:
    """Mesh refinement study of :func:`subsurface_heat` at fixed far field.

    Each level multiplies the cells per direction by ``sqrt 2`` (``h`` by ``1/sqrt 2``).
    For every quantity of :data:`CONVERGENCE_KEYS`: the values per level, the relative
    change between successive levels, the observed order
    ``p = log(|v1 - v0| / |v2 - v1|) / log(sqrt 2)`` of the last three levels, and the
    Richardson estimate ``v2 + (v2 - v1)/(sqrt2^p - 1)`` (with ``p`` clipped to ``[1, 4]``,
    and ``p = 2`` if the differences do not decrease monotonically) with the estimated
    relative error of each level against it.

    Parameters
    ----------
    lambda1, lambda2, depth
        As in :func:`subsurface_heat`.
    levels : sequence of int
        Refinement levels, at least two, increasing by one.
    **kwargs
        Passed to :func:`subsurface_heat` (``radius``, ``shape``, ``base_cells``, ...).

    Returns
    -------
    dict
        ``{"levels", "cells", "dofs", "seconds", "results", key: {"values",
        "relative_change", "observed_order", "order_used", "extrapolated",
        "relative_error"}}``; ``results`` holds the :class:`SubsurfaceHeatResult` of each
        level (the finest last).
    """
    levels = [int(k) for k in levels]
    if len(levels) < 2 or any(b - a != 1 for a, b in zip(levels, levels[1:])):
        raise ValueError(f"levels must be at least two consecutive refinement levels, got {levels!r}")
    runs = [subsurface_heat(lambda1, lambda2, depth, refine=k, **kwargs) for k in levels]
    out = {"levels": levels, "cells": [r.cells for r in runs], "dofs": [r.dofs for r in runs],
           "seconds": [r.seconds for r in runs], "results": runs}
    ratio = math.sqrt(2.0)
    for key in CONVERGENCE_KEYS:
        v = np.array([getattr(r, key) for r in runs], dtype=float)
        diffs = np.diff(v)
        scale = np.abs(v[-1]) if v[-1] != 0 else 1.0
        rel = list(np.abs(diffs) / scale)
        p = math.nan
        if v.size >= 3 and diffs[-1] != 0 and diffs[-2] != 0:
            p = math.log(abs(diffs[-2] / diffs[-1])) / math.log(ratio)
        p_used = float(np.clip(p, 1.0, 4.0)) if (math.isfinite(p) and diffs[-1] * diffs[-2] > 0) else 2.0
        ext = float(v[-1] + diffs[-1] / (ratio**p_used - 1.0)) if v.size >= 2 else float(v[-1])
        out[key] = {"values": [float(x) for x in v], "relative_change": [float(x) for x in rel],
                    "observed_order": float(p), "order_used": p_used, "extrapolated": ext,
                    "relative_error": [float(abs(x - ext) / (abs(ext) if ext != 0 else 1.0)) for x in v]}
    return out
