"""Solvers for the disk on a half-space and for two bodies in series.

Conventions
-----------
* Body ``z < 0``, disk ``r < a`` on ``z = 0``, insulated elsewhere on ``z = 0``,
  far-field temperature 0 (single body).
* Contact frame, material streaming along +x at ``v0``; Eq. 32
  ``kappa Laplace(T) = v0 dT/dx``; ``Pe = v0 a / (2 kappa)``.
* ``Q`` is the heat flow into the body through the disk [W], over the whole
  disk (the 3D solver works on the half domain ``y >= 0`` and doubles it).
* ``conductance_ratio = Q / (4 a lambda T_mean)``, ``T_mean`` the mean disk
  temperature: the 3D heat flow over the Winkler chain's ``sum 2 lambda dx T``
  (Eqs. 38-41). For the isothermal disk ``T_mean = Delta T`` and it is
  ``Q/(4 a lambda Delta T)``.

Formulations
------------
* ``Pe = 0``: axisymmetric, P1 triangles on the meridian plane with weight ``r``
  (:func:`fem_reference.mesh.meridian_mesh`).
* ``Pe > 0``: 3D half domain (mirror plane ``y = 0``), P1 tetrahedra, SUPG
  (:mod:`fem_reference.forms` gives the justification).
* Far field: Robin condition exact for the (moving) point source on an outer
  spheroid of equatorial radius ``outer_radius``; its truncation error is
  measured by :func:`fem_reference.crosscheck.domain_size_study`.
* Linear systems: SuperLU (``scipy.sparse.linalg.splu``) for the axisymmetric
  and small 3D problems, GMRES preconditioned by algebraic multigrid (pyamg)
  above ``DIRECT_MAX_DOFS`` unknowns (:class:`LinearSolver`); the relative
  residual is checked and a :class:`SolverError` raised above ``RESIDUAL_TOL``
  (no numbers are returned).

The heat flow of a Dirichlet disk is the variationally consistent reaction
``Q = sum_{i in disk} (K T)_i`` (the weak form tested with the disk's nodal
indicator), which converges at the rate of the energy error squared.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import skfem
from scipy.sparse.linalg import LinearOperator, gmres, spilu, splu
from skfem import Basis, ElementTetP1, ElementTriP1, FacetBasis, Functional, asm

from fem_reference import analytic, forms
from fem_reference._threads import single_threaded_blas
from fem_reference import mesh as fmesh

__all__ = [
    "SolverError",
    "LinearSolver",
    "DiskResult",
    "TwoBodyResult",
    "InterfaceHeatResult",
    "disk",
    "two_body",
    "interface_heat",
    "boundary_layer_first_step",
    "clear_cache",
    "p1_gradients",
    "BOUNDARY_CONDITIONS",
    "PECLET_MAX",
    "REFINE_MAX",
    "OUTER_RADIUS_2D",
    "OUTER_RADIUS_3D",
]

BOUNDARY_CONDITIONS = ("isothermal", "flux", "profile", "radial-flux")
#: largest Peclet number accepted (boundary layers of thickness ~ a sqrt(2/Pe) must stay resolved;
#: above BOUNDARY_LAYER_PECLET the 3D mesh subdivides its first cell, see boundary_layer_first_step)
PECLET_MAX = 100.0
#: Peclet number above which the default 3D mesh gets a boundary-layer subdivision
BOUNDARY_LAYER_PECLET = 10.0
#: default extra mesh lines on either side of a line through a step edge of a radial flux
#: (axisymmetric), and the first radial step (units of the angular step) that goes with them
ALIGN_GRADING = 6
ALIGN_MU_FIRST = 1.0 / 64.0
#: cells per quarter turn of the default axisymmetric mesh when it is graded towards the peak of
#: the disk temperature (``peak``): the Pe = 0 check of real contacts meets 0.5 % on the maximum
PEAK_BASE_CELLS = 64
#: largest refinement level; the resulting cell count is also bounded (``mesh.MAX_N_NU_2D/3D``)
REFINE_MAX = 8
#: default outer radius of the axisymmetric mesh [units of a]
OUTER_RADIUS_2D = 40.0
#: default outer radius of the 3D mesh [units of a]
OUTER_RADIUS_3D = 12.0
#: relative residual above which a linear solve counts as failed
RESIDUAL_TOL = 1e-9
#: largest system solved by SuperLU when ``solver="auto"``
DIRECT_MAX_DOFS = 15000
SOLVERS = ("auto", "direct", "amg", "gmres")


class SolverError(RuntimeError):
    """A linear solve failed or did not reach ``RESIDUAL_TOL``; no numbers are returned."""


# --------------------------------------------------------------------------- validation


def _check_peclet(peclet: float) -> float:
    try:
        pe = float(peclet)
    except (TypeError, ValueError):
        raise ValueError(f"peclet must be a number in [0, {PECLET_MAX:g}], got {peclet!r}") from None
    if not (np.isfinite(pe) and 0.0 <= pe <= PECLET_MAX):
        raise ValueError(f"peclet must be in [0, {PECLET_MAX:g}], got {peclet!r}")
    return pe


def _cells(refine, base_cells, three_d: bool) -> tuple[int, int]:
    """Validate ``refine`` and ``base_cells``; return ``(refine, n_nu)``."""
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or not 0 <= refine <= REFINE_MAX:
        raise ValueError(f"refine must be an integer in [0, {REFINE_MAX}], got {refine!r}")
    default = fmesh.N_NU_3D if three_d else fmesh.N_NU_2D
    largest = fmesh.MAX_N_NU_3D if three_d else fmesh.MAX_N_NU_2D
    if base_cells is None:
        base_cells = default
    if isinstance(base_cells, bool) or not isinstance(base_cells, (int, np.integer)) or not 4 <= base_cells <= largest:
        raise ValueError(f"base_cells must be an integer in [4, {largest}], got {base_cells!r}")
    n_nu = fmesh.resolution(int(base_cells), int(refine))
    if n_nu > largest:
        top = int(np.floor(2.0 * np.log2(largest / base_cells) + 1e-9))
        raise ValueError(
            f"refine must be in [0, {top}] with base_cells={base_cells} "
            f"({'3D' if three_d else 'axisymmetric'} meshes allow at most {largest} cells per quarter turn), got {refine!r}"
        )
    return int(refine), n_nu


def _check_positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _check_nonzero(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite nonzero number, got {value!r}") from None
    if not (np.isfinite(v) and v != 0.0):
        raise ValueError(f"{name} must be a finite nonzero number, got {value!r}")
    return v


def _check_outer_radius(value) -> float:
    v = _check_positive("outer_radius", value)
    if not 3.0 <= v <= 1e4:
        raise ValueError(f"outer_radius must be in [3, 1e4] (units of the contact radius), got {value!r}")
    return v


# --------------------------------------------------------------------------- linear algebra


def _solve_linear(A, b: np.ndarray, solver: str = "auto") -> tuple[np.ndarray, float]:
    """Sparse solve under single-threaded BLAS (see :mod:`fem_reference._threads`)."""
    with single_threaded_blas():
        return LinearSolver(A, solver).solve(b)


class LinearSolver:
    """A factorised (direct) or preconditioned (iterative) sparse solver, reusable for many loads.

    ``solver="direct"`` is SuperLU; ``"amg"`` is GMRES preconditioned by a
    classical (Ruge-Stueben) algebraic multigrid hierarchy (``pyamg``, flexible
    GMRES, stopping on the true residual), the
    fastest option for the 3D convection-diffusion systems (measured on the
    default 3D mesh at Pe = 1: 0.3 s set-up + 1.4 s solve against 10 s + 4 s for
    ILU-GMRES and 33 s for SuperLU); ``"gmres"`` is restarted GMRES with an
    incomplete-LU preconditioner (``spilu``, drop tolerance 1e-3); ``"auto"``
    picks direct up to ``DIRECT_MAX_DOFS`` unknowns and AMG above. Every
    :meth:`solve` checks the normwise backward error of the solution
    (:meth:`_residual`) and raises :class:`SolverError` above ``RESIDUAL_TOL``.
    """

    def __init__(self, A, solver: str = "auto"):
        self.A = A.tocsr()
        if solver == "auto":
            solver = "direct" if self.A.shape[0] <= DIRECT_MAX_DOFS else "amg"
        self.kind = solver
        self._lu = self._ilu = self._amg = None
        self._norm_a = None
        if solver == "direct":
            try:
                self._lu = splu(self.A.tocsc(), permc_spec="COLAMD")
            except RuntimeError as exc:  # singular factor
                raise SolverError(f"sparse LU factorisation failed: {exc}") from exc
        elif solver == "gmres":
            try:
                self._ilu = spilu(self.A.tocsc(), drop_tol=1e-3, fill_factor=5)
            except RuntimeError as exc:
                raise SolverError(f"incomplete LU factorisation failed: {exc}") from exc
        elif solver == "amg":
            import pyamg

            self._amg = pyamg.ruge_stuben_solver(self.A, max_coarse=500)
        else:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")

    def _residual(self, x, b) -> float:
        """Normwise backward error ``|A x - b| / (|A| |x| + |b|)`` (infinity norms).

        Independent of the scaling of the rows (graded meshes have matrix entries
        spread over many decades, where ``|A x - b|/|b|`` has a rounding floor
        ``~ eps |A| |x| / |b|`` above any fixed tolerance).
        """
        if self._norm_a is None:
            self._norm_a = float(abs(self.A).sum(axis=1).max())
        den = self._norm_a * np.max(np.abs(x)) + np.max(np.abs(b))
        return float(np.max(np.abs(self.A @ x - b)) / (den if den > 0 else 1.0))

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, float]:
        """Solve ``A x = b``; returns ``(x, relative residual)``."""
        b = np.asarray(b, dtype=float)
        if self.kind == "direct":
            x = self._lu.solve(b)
            for _ in range(3):  # iterative refinement: graded meshes are ill-conditioned
                if not np.all(np.isfinite(x)) or self._residual(x, b) <= 0.1 * RESIDUAL_TOL:
                    break
                x = x + self._lu.solve(b - self.A @ x)
        elif self.kind == "gmres":
            prec = LinearOperator(self.A.shape, self._ilu.solve)
            x, info = gmres(self.A, b, M=prec, rtol=0.1 * RESIDUAL_TOL, atol=0.0, restart=60, maxiter=40)
            if info != 0:
                raise SolverError(f"GMRES did not converge (info={info}); try solver='direct'")
        else:
            # flexible GMRES: its stopping test is on the true (unpreconditioned) residual
            x = self._amg.solve(b, tol=0.1 * RESIDUAL_TOL, accel="fgmres", maxiter=400)
        if not np.all(np.isfinite(x)):
            raise SolverError("linear solve produced non-finite values")
        res = self._residual(x, b)
        if not res <= RESIDUAL_TOL:
            raise SolverError(f"linear solve did not converge: relative residual {res:.2e} > {RESIDUAL_TOL:.0e}")
        return x, res


def _dirichlet_solve(K, f: np.ndarray, D: np.ndarray, TD: np.ndarray, solver: str = "auto") -> tuple[np.ndarray, float]:
    """Solve ``K T = f`` with ``T[D] = TD``."""
    n = K.shape[0]
    T = np.zeros(n)
    T[D] = TD
    I = np.setdiff1d(np.arange(n), D)
    K = K.tocsr()
    rhs = f[I] - K[I][:, D] @ TD
    T[I], res = _solve_linear(K[I][:, I], rhs, solver)
    return T, res


@Functional
def _integral_t_r(w):
    return w["t"] * w.x[0]


@Functional
def _integral_r(w):
    return w.x[0]


@Functional
def _integral_t(w):
    return w["t"]


@Functional
def _integral_one(w):
    return 1.0 + 0.0 * w.x[0]


# --------------------------------------------------------------------------- results


@dataclass
class DiskResult:
    """Solution of the disk problem.

    Scalars are physical (SI) unless the name ends in ``_scaled``.

    Attributes
    ----------
    bc : str
        ``"isothermal"``, ``"flux"`` or ``"profile"``.
    peclet : float
        ``Pe = v0 a / (2 kappa)``.
    method : str
        ``"axisymmetric"`` or ``"3d"``.
    refine : int
        Refinement level.
    cells : int
        Cells per quarter turn of the mesh (``base_cells * 2**(refine/2)``).
    outer_radius : float
        Equatorial radius of the outer boundary [units of a].
    radius, conductivity : float
        ``a`` [m], ``lambda`` [W m^-1 K^-1].
    temperature_scale : float
        ``Delta T`` [K] (isothermal, profile) or ``q a / lambda`` [K] (flux).
    heat_flow : float
        ``Q`` into the body through the whole disk [W].
    mean_temperature, max_temperature : float
        Mean and maximum temperature rise on the disk [K].
    conductance_ratio : float
        ``Q / (4 a lambda T_mean)`` [-].
    dofs : int
        Degrees of freedom (P1 nodes, half domain in 3D).
    seconds : float
        Wall time of the whole solve [s].
    timings : dict
        Wall time per stage [s].
    residual : float
        Relative residual of the linear solve.
    mesh : skfem.Mesh
        Mesh in units of ``a`` (meridian ``(r, z)`` plane if axisymmetric).
    temperature_field : ndarray
        Nodal temperature rise [K].
    heat_flux_field : ndarray, shape (3, nelements)
        Heat flux ``-lambda grad T`` per element [W m^-2]; axisymmetric:
        ``(q_r, 0, q_z)``.
    disk_nodes, surface_nodes : ndarray of int
        Nodes on the disk and on the plane ``z = 0``.
    """

    bc: str
    peclet: float
    method: str
    refine: int
    cells: int
    outer_radius: float
    radius: float
    conductivity: float
    temperature_scale: float
    heat_flow: float
    mean_temperature: float
    max_temperature: float
    conductance_ratio: float
    dofs: int
    seconds: float
    timings: dict
    residual: float
    mesh: skfem.Mesh = field(repr=False)
    temperature_field: np.ndarray = field(repr=False)
    heat_flux_field: np.ndarray = field(repr=False)
    disk_nodes: np.ndarray = field(repr=False)
    surface_nodes: np.ndarray = field(repr=False)

    @property
    def mean_temperature_scaled(self) -> float:
        """Mean disk temperature in units of ``temperature_scale``."""
        return self.mean_temperature / self.temperature_scale

    @property
    def max_temperature_scaled(self) -> float:
        """Maximum disk temperature in units of ``temperature_scale``."""
        return self.max_temperature / self.temperature_scale

    @property
    def heat_flow_scaled(self) -> float:
        """``Q / (a lambda temperature_scale)``."""
        return self.heat_flow / (self.radius * self.conductivity * self.temperature_scale)

    @property
    def points(self) -> np.ndarray:
        """Node coordinates in 3D [m], shape (3, n); the meridian plane is ``y = 0``."""
        p = self.mesh.p * self.radius
        if p.shape[0] == 2:
            return np.vstack([p[0], np.zeros_like(p[0]), p[1]])
        return p

    def as_dict(self) -> dict:
        """Scalar results as a JSON-serialisable dict."""
        return {
            "bc": self.bc,
            "peclet": self.peclet,
            "method": self.method,
            "refine": self.refine,
            "cells": self.cells,
            "outer_radius": self.outer_radius,
            "radius": self.radius,
            "conductivity": self.conductivity,
            "temperature_scale": self.temperature_scale,
            "heat_flow": self.heat_flow,
            "conductance_ratio": self.conductance_ratio,
            "mean_temperature": self.mean_temperature,
            "max_temperature": self.max_temperature,
            "mean_temperature_scaled": self.mean_temperature_scaled,
            "max_temperature_scaled": self.max_temperature_scaled,
            "dofs": self.dofs,
            "seconds": self.seconds,
            "timings": dict(self.timings),
            "residual": self.residual,
        }


@dataclass
class TwoBodyResult:
    """Solution of two half-spaces joined through the disk (Pe = 0).

    Attributes
    ----------
    lambda1, lambda2, lambda_star : float
        Conductivities of body 1 (``z < 0``), body 2 (``z > 0``) and in series [W m^-1 K^-1].
    radius : float
        ``a`` [m].
    temperature_difference : float
        ``Delta T = T1_inf - T2_inf`` [K].
    heat_flow : float
        ``Q`` from body 1 into body 2 [W].
    conductance_ratio : float
        ``Q / (4 a lambda* Delta T)``.
    interface_temperature : float
        Mean disk temperature [K] (far fields at ``+Delta T/2`` and ``-Delta T/2``).
    interface_spread : float
        ``max - min`` of the disk temperature [K] (0 for an isothermal interface).
    refine, cells, outer_radius, dofs, seconds, timings, residual
        As in :class:`DiskResult`.
    mesh, temperature_field, heat_flux_field, disk_nodes, surface_nodes, body
        Mesh (meridian plane, units of a), nodal temperature [K], element heat
        flux [W m^-2], disk and body-1 surface nodes, body index per element.
    """

    lambda1: float
    lambda2: float
    lambda_star: float
    radius: float
    temperature_difference: float
    heat_flow: float
    conductance_ratio: float
    interface_temperature: float
    interface_spread: float
    refine: int
    cells: int
    outer_radius: float
    dofs: int
    seconds: float
    timings: dict
    residual: float
    mesh: skfem.Mesh = field(repr=False)
    temperature_field: np.ndarray = field(repr=False)
    heat_flux_field: np.ndarray = field(repr=False)
    disk_nodes: np.ndarray = field(repr=False)
    surface_nodes: np.ndarray = field(repr=False)
    body: np.ndarray = field(repr=False)

    bc = "two-body"
    method = "axisymmetric"
    peclet = 0.0

    @property
    def points(self) -> np.ndarray:
        """Node coordinates in 3D [m] (meridian plane ``y = 0``)."""
        p = self.mesh.p * self.radius
        return np.vstack([p[0], np.zeros_like(p[0]), p[1]])

    def as_dict(self) -> dict:
        """Scalar results as a JSON-serialisable dict."""
        return {
            "bc": "two-body",
            "peclet": 0.0,
            "method": "axisymmetric",
            "lambda1": self.lambda1,
            "lambda2": self.lambda2,
            "lambda_star": self.lambda_star,
            "radius": self.radius,
            "temperature_difference": self.temperature_difference,
            "heat_flow": self.heat_flow,
            "conductance_ratio": self.conductance_ratio,
            "interface_temperature": self.interface_temperature,
            "interface_spread": self.interface_spread,
            "refine": self.refine,
            "cells": self.cells,
            "outer_radius": self.outer_radius,
            "dofs": self.dofs,
            "seconds": self.seconds,
            "timings": dict(self.timings),
            "residual": self.residual,
        }


# --------------------------------------------------------------------------- disk


def _profile_values(profile: Callable | None, rho: np.ndarray) -> np.ndarray:
    f = (lambda s: analytic.parabolic_profile(s)) if profile is None else profile
    vals = np.asarray(f(rho), dtype=float)
    if vals.shape != rho.shape or not np.all(np.isfinite(vals)):
        raise ValueError("profile must map an array of r/a in [0, 1] to finite values of the same shape")
    return vals


def _check_radial_flux(radial_flux):
    """Validate the radial-flux protocol (``flux_moments(rho0, rho1) -> (m1, m2)``)."""
    if radial_flux is None or not callable(getattr(radial_flux, "flux_moments", None)):
        raise ValueError("radial_flux must provide flux_moments(rho0, rho1) -> (m1, m2) for bc='radial-flux'")
    rho = np.array([0.0, 0.5, 1.0])
    m1, m2 = (np.asarray(m, dtype=float) for m in radial_flux.flux_moments(rho[:-1], rho[1:]))
    if m1.shape != (2,) or m2.shape != (2,) or not (np.all(np.isfinite(m1)) and np.all(np.isfinite(m2))):
        raise ValueError("radial_flux.flux_moments must return two finite arrays shaped like its arguments")


def _radial_weights(rho, radial_flux=None):
    """Radial loads ``A_j = int q(rho) h_j(rho) rho d rho`` (hat functions on the disk nodes ``rho``).

    Exact for any flux whose moments are exact (:func:`fem_reference.forms.radial_hat_loads`);
    ``radial_flux=None`` is ``q = 1`` (area weights).
    """
    flux = forms.PolynomialRadialFlux([1.0]) if radial_flux is None else radial_flux
    return forms.radial_hat_loads(rho, flux)


def _peak_radius(peak, method, aligned, radial_flux):
    """The validated ``peak`` of :func:`disk` (a radius in units of ``a``, or None)."""
    if peak is None:
        return None
    if isinstance(peak, str):
        if peak != "auto":
            raise ValueError(f"peak must be 'auto', None or a radius in units of a in [0, 1], got {peak!r}")
        if method != "axisymmetric" or not aligned or not callable(getattr(radial_flux, "peak_radius", None)):
            return None
        peak = radial_flux.peak_radius()
    if isinstance(peak, bool) or not isinstance(peak, (int, float, np.floating)) or not 0.0 <= float(peak) <= 1.0:
        raise ValueError(f"peak must be a radius in units of a in [0, 1], got {peak!r}")
    return float(peak)


def _axisymmetric_disk(bc, n_nu, outer_radius, profile, solver, mu_c, radial_flux=None, nu=None, mu_first=1.0,
                       peak_width=None):
    """Scaled axisymmetric solve (a = lambda = 1, Delta T = 1 or q = 1)."""
    timings = {}
    t0 = time.perf_counter()
    m = fmesh.meridian_mesh(n_nu, outer_radius, mu_c, mu_first=mu_first, nu=nu, peak_width=peak_width)
    mesh = m.mesh
    timings["mesh"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    e = ElementTriP1()
    basis = Basis(mesh, e, intorder=2)
    fb_out = FacetBasis(mesh, e, facets=m.outer_facets, intorder=3)
    fb_disk = FacetBasis(mesh, e, facets=m.disk_facets, intorder=3)
    K = asm(forms.diffusion_axisymmetric, basis, k=1.0) + asm(forms.robin_monopole_axisymmetric, fb_out, k=1.0)
    f = np.zeros(mesh.nvertices)
    D = m.disk_nodes  # ordered from the axis (nu = 0) to the rim
    rho = mesh.p[0, D]
    if bc == "radial-flux":
        f[D] = _radial_weights(rho, radial_flux)
    timings["assemble"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    solver = "direct" if solver == "auto" else solver  # 2D fill-in is small
    if bc in ("flux", "radial-flux"):
        if bc == "flux":
            f = asm(forms.flux_load_axisymmetric, fb_disk, q=1.0)
        T, res = _solve_linear(K, f, solver)
        heat_flow = 2.0 * np.pi * f.sum()  # flux: pi (q pi a^2); radial-flux: the exact total
    else:
        TD = np.ones(D.size) if bc == "isothermal" else _profile_values(profile, mesh.p[0, D])
        T, res = _dirichlet_solve(K, f, D, TD, solver)
        heat_flow = 2.0 * np.pi * float(np.sum((K @ T)[D]))
    timings["solve"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if bc == "radial-flux":  # the P1 mean, sum T_j int h_j r dr / int r dr (same as the facet integral)
        w = _radial_weights(rho)
        mean_t = float(np.dot(T[D], w) / w.sum())
    else:
        tf = fb_disk.interpolate(T)
        mean_t = asm(_integral_t_r, fb_disk, t=tf) / asm(_integral_r, fb_disk)
    max_t = float(np.max(T[D]))
    grad = basis.interpolate(T).grad[:, :, 0]
    flux = np.vstack([-grad[0], np.zeros_like(grad[0]), -grad[1]])
    timings["post"] = time.perf_counter() - t0
    return _scaled_result(m, T, flux, heat_flow, mean_t, max_t, res, timings)


def _scaled_result(m, T, flux, heat_flow, mean_t, max_t, res, timings):
    """The fields and integrals of a scaled disk solve (a = λ = 1), as a dict."""
    return dict(mesh=m.mesh, T=T, flux=flux, heat_flow=float(heat_flow), mean_t=float(mean_t),
                max_t=max_t, residual=res, disk_nodes=m.disk_nodes,
                surface_nodes=m.surface_nodes, timings=timings,
                outer_radius=m.grid.outer_radius)


def p1_gradients(mesh: skfem.Mesh, T: np.ndarray) -> np.ndarray:
    """Element gradients of a P1 field (constant per simplex), shape (dim, nelements)."""
    x = mesh.p[:, mesh.t]  # (dim, dim+1, nel)
    jac = np.moveaxis(x[:, 1:, :] - x[:, :1, :], -1, 0)  # (nel, dim, dim): rows = edges
    dT = (T[mesh.t[1:]] - T[mesh.t[:1]]).T  # (nel, dim)
    return np.linalg.solve(jac, dT[..., None])[..., 0].T


class _Operator3D:
    """Mesh, assembled matrix and reusable solvers of one 3D disk problem (cached)."""

    def __init__(self, n_nu, outer_radius, n_phi, mu_c, mu_first, peclet, stabilization, nu=None, peak_width=None):
        timings = {}
        t0 = time.perf_counter()
        self.m = _mesh_3d(n_nu, outer_radius, n_phi, mu_c, mu_first, nu, peak_width)
        mesh = self.m.mesh
        timings["mesh"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        e = ElementTetP1()
        basis = Basis(mesh, e, intorder=1)  # P1: the integrands of both forms are constant per element
        fb_out = FacetBasis(mesh, e, facets=self.m.outer_facets, intorder=3)
        K = asm(forms.convection_diffusion, basis, pe=peclet) + asm(forms.robin_moving_source, fb_out, pe=peclet)
        if stabilization == "supg" and peclet > 0:
            K = K + asm(forms.supg, basis, pe=peclet, tau=forms.supg_tau(basis, peclet))
        self.K = K.tocsr()
        timings["assemble"] = time.perf_counter() - t0
        self.build_timings = timings
        self._solvers = {}
        gi = self.m.grid_index
        D = self.m.disk_nodes
        self.disk_j = gi[1, D]
        self.disk_k = gi[2, D]
        self.rho = np.sin(self.m.grid.nu)  # disk nodes' radii, axis to rim
        dphi = np.pi / self.m.n_phi
        self.phi_weight = np.full(self.m.n_phi + 1, dphi)
        self.phi_weight[[0, -1]] = 0.5 * dphi

    def solver(self, solver):
        """Reusable :class:`LinearSolver` of the Neumann problem (``solver`` as in :func:`disk`)."""
        if solver not in self._solvers:
            self._solvers[solver] = LinearSolver(self.K, solver)
        return self._solvers[solver]

    def disk_load(self, radial_flux=None) -> np.ndarray:
        """Nodal load of an axisymmetric flux on the half disk: ``A_j B_k`` (separable, exact total).

        The test functions are the tensor-product hats ``h_j(rho) g_k(phi)`` on the
        polar grid of the disk nodes: a partition of unity that interpolates at the
        nodes, so the load is consistent to the order of P1 and its sum is exactly
        the heat input over the true (round) half disk, whatever the flux's
        singularities (``rho = 1`` edge, ``1/sqrt(b^2 - rho^2)`` kernels).
        """
        A = _radial_weights(self.rho, radial_flux)
        B = np.where(self.disk_j == 0, np.pi, self.phi_weight[self.disk_k])
        f = np.zeros(self.m.mesh.nvertices)
        f[self.m.disk_nodes] = A[self.disk_j] * B
        return f


@functools.lru_cache(maxsize=2)
def _mesh_3d(n_nu, outer_radius, n_phi, mu_c, mu_first, nu, peak_width=None):
    """Cached 3D mesh (``nu`` a tuple or None); the operators of several Pe share it."""
    return fmesh.half_space_mesh_3d(n_nu, outer_radius, n_phi=n_phi, mu_c=mu_c, mu_first=mu_first,
                                    nu=None if nu is None else np.asarray(nu), peak_width=peak_width)


_OPERATORS: dict = {}
#: 3D operators kept in memory (mesh + matrix + solvers, ~100 MB each at the default mesh)
OPERATOR_CACHE_SIZE = 3


def _operator_3d(*key) -> _Operator3D:
    """Cached :class:`_Operator3D` for ``(n_nu, outer_radius, n_phi, mu_c, mu_first, peclet, stabilization, nu,
    peak_width)``."""
    if key in _OPERATORS:
        op = _OPERATORS.pop(key)
    else:
        op = _Operator3D(*key)
        while len(_OPERATORS) >= OPERATOR_CACHE_SIZE:
            _OPERATORS.pop(next(iter(_OPERATORS)))
    _OPERATORS[key] = op  # most recently used last
    return op


def clear_cache() -> None:
    """Forget the cached 3D operators (meshes, matrices, solvers)."""
    _OPERATORS.clear()
    _mesh_3d.cache_clear()


def _three_d_disk(bc, peclet, n_nu, outer_radius, profile, stabilization, n_phi, solver, mu_c, mu_first=1.0,
                  radial_flux=None, nu=None, peak_width=None):
    """Scaled 3D half-domain solve (a = lambda = 1, Delta T = 1 or q = 1)."""
    timings = {}
    t0 = time.perf_counter()
    key = (n_nu, outer_radius, n_phi, mu_c, mu_first, peclet, stabilization, None if nu is None else tuple(nu),
           peak_width)
    cached = key in _OPERATORS
    op = _operator_3d(*key)
    m, K, mesh = op.m, op.K, op.m.mesh
    if cached:
        timings["mesh"] = 0.0
        timings["assemble"] = time.perf_counter() - t0
    else:
        timings.update(op.build_timings)
    t0 = time.perf_counter()
    D = m.disk_nodes
    if bc in ("flux", "radial-flux"):
        if bc == "flux":
            fb_disk = FacetBasis(mesh, ElementTetP1(), facets=m.disk_facets, intorder=2)
            f = asm(forms.flux_load, fb_disk, q=1.0)
        else:
            f = op.disk_load(radial_flux)
        T, res = op.solver(solver).solve(f)
        heat_flow = 2.0 * f.sum()
    else:
        r = np.hypot(mesh.p[0, D], mesh.p[1, D])
        TD = np.ones(D.size) if bc == "isothermal" else _profile_values(profile, r)
        T, res = _dirichlet_solve(K, np.zeros(mesh.nvertices), D, TD, solver)
        heat_flow = 2.0 * float(np.sum((K @ T)[D]))
    timings["solve"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if bc == "radial-flux":  # weights of the same tensor-product hats (exact disk area)
        w = op.disk_load()[D]
        mean_t = float(np.dot(T[D], w) / w.sum())
    else:
        fb_disk = FacetBasis(mesh, ElementTetP1(), facets=m.disk_facets, intorder=2)
        tf = fb_disk.interpolate(T)
        mean_t = asm(_integral_t, fb_disk, t=tf) / asm(_integral_one, fb_disk)
    max_t = float(np.max(T[D]))
    flux = -p1_gradients(mesh, T)
    timings["post"] = time.perf_counter() - t0
    return _scaled_result(m, T, flux, heat_flow, mean_t, max_t, res, timings)


def boundary_layer_first_step(peclet: float) -> float:
    """Default first radial step of the 3D mesh in units of the angular step (1: no subdivision).

    The thermal boundary layer under a moving disk is ``~ a sqrt(2/Pe)`` thick
    (1D conduction during the transit time ``2a/v0``). Up to
    ``BOUNDARY_LAYER_PECLET`` the default cells resolve it; above, the first
    cell is subdivided, the first step shrinking like ``(BOUNDARY_LAYER_PECLET/Pe)^(3/4)``
    (slightly faster than the layer, so that the layer gets more cells as it thins:
    at Pe = 100 the isothermal-disk conductance changes by 0.4 % between the
    base-24 meshes with first steps 1 and 0.1 and converges at order 1.6-1.7
    with either, to 10.03).
    """
    pe = float(peclet)
    return 1.0 if pe <= BOUNDARY_LAYER_PECLET else float((BOUNDARY_LAYER_PECLET / pe) ** 0.75)


def disk(
    bc: str = "isothermal",
    peclet: float = 0.0,
    refine: int = 0,
    radius: float = 1.0,
    conductivity: float = 1.0,
    temperature: float = 1.0,
    flux: float = 1.0,
    profile: Callable | None = None,
    outer_radius: float | None = None,
    method: str = "auto",
    stabilization: str = "supg",
    n_phi: int | None = None,
    solver: str = "auto",
    base_cells: int | None = None,
    mu_c: float | None = None,
    radial_flux=None,
    mu_first: float | None = None,
    align: bool | None = None,
    align_grading: int | None = None,
    peak: float | str | None = "auto",
) -> DiskResult:
    """Steady temperature of the half-space ``z < 0`` heated through a disk of radius ``a``.

    Solves ``kappa Laplace(T) = v0 dT/dx`` (Eq. 32) in the contact's frame, surface
    insulated outside the disk, ``T -> 0`` far away.

    Parameters
    ----------
    bc : {"isothermal", "flux", "profile", "radial-flux"}
        Disk condition: ``T = temperature`` (isothermal), uniform heat flux
        ``flux`` into the body, ``T = temperature * profile(r/a)``, or an
        arbitrary axisymmetric flux ``q(r)`` given by ``radial_flux``.
    peclet : float
        ``Pe = v0 a / (2 kappa)`` in ``[0, PECLET_MAX]``.
    refine : int
        Refinement level in ``[0, REFINE_MAX]``: the cells per direction are
        ``base_cells * 2**(refine/2)`` (rounded), at most
        ``mesh.MAX_N_NU_2D`` (axisymmetric) or ``mesh.MAX_N_NU_3D`` (3D) per
        quarter turn. Default meshes: 40 cells per quarter turn axisymmetric
        (~2.5k nodes), 24 in 3D (~35k nodes).
    radius : float
        Contact radius ``a`` [m], ``> 0``.
    conductivity : float
        ``lambda`` [W m^-1 K^-1], ``> 0``.
    temperature : float
        ``Delta T`` [K] for ``bc="isothermal"`` and ``"profile"``; finite, nonzero.
    flux : float
        ``q`` [W m^-2] for ``bc="flux"``; finite, nonzero.
    profile : callable, optional
        Dimensionless disk temperature ``T(r)/Delta T`` as a function of
        ``r/a`` (vectorised) for ``bc="profile"``; default the MDR test
        profile ``1 - (r/a)^2``, whose exact heat flow is ``(4/3) a lambda Delta T``.
    outer_radius : float, optional
        Equatorial radius of the outer boundary [units of a], in ``[3, 1e4]``;
        default ``OUTER_RADIUS_2D`` (axisymmetric) or ``OUTER_RADIUS_3D``.
    method : {"auto", "axisymmetric", "3d"}
        ``"auto"`` is axisymmetric at Pe = 0 and 3D otherwise.
    stabilization : {"supg", "none"}
        Streamline-upwind stabilisation of the 3D solver (no effect at Pe = 0).
    n_phi : int, optional
        Azimuthal cells of the 3D mesh over ``[0, pi]`` (default ``2 n_nu``).
    solver : {"auto", "direct", "amg", "gmres"}
        Linear solver: SuperLU, GMRES with an algebraic-multigrid
        preconditioner, or GMRES with an ILU preconditioner; ``"auto"`` uses
        SuperLU for axisymmetric problems and for 3D ones up to
        ``DIRECT_MAX_DOFS`` unknowns, AMG above (SuperLU for a 3D mesh graded towards a
        ``peak``, whose cells AMG does not solve to its tolerance).
    base_cells : int, optional
        Cells over the quarter turn ``nu in [0, pi/2]`` at ``refine = 0``
        (default ``mesh.N_NU_2D`` or ``mesh.N_NU_3D``); coarse bases serve
        convergence studies.
    mu_c : float, optional
        Grading length of the radial (``mu``) spacing, ``h (1 + mu/mu_c)``
        (default ``mesh.MU_C``); a large value gives uniform log-polar cells in
        the far field (used by the domain-size study).
    radial_flux : object, optional
        For ``bc="radial-flux"``: the flux into the body ``q(r)`` [W m^-2], an
        object with ``flux_moments(rho0, rho1) -> (m1, m2)``,
        ``m_n = int_{rho0}^{rho1} q(a rho) rho^n d rho`` (``rho = r/a``, arrays),
        exact (e.g. :class:`mdrflash.conduction.StepProfile` of a contact, or
        :class:`fem_reference.forms.PolynomialRadialFlux`). The load is the
        consistent one of tensor-product hats on the disk nodes, exact in total
        (see :meth:`_Operator3D.disk_load`); temperatures come out in K.
    mu_first : float, optional
        First radial step of the 3D mesh in units of the angular step, in
        ``(0, 1]``; default :func:`boundary_layer_first_step` (1 up to
        ``Pe = BOUNDARY_LAYER_PECLET``, a boundary-layer subdivision above).
    align : bool, optional
        Default True axisymmetric, False in 3D (where each line is a surface of
        revolution; the cusp error is then shared with a same-mesh Pe = 0 solve).
        For ``bc="radial-flux"`` with a flux that reports ``singular_radii()``
        (the step edges of a contact's heat, where the flux has an inverse-sqrt
        singularity and the surface temperature a cusp): add mesh lines through
        those radii (:func:`fem_reference.mesh.disk_aligned_nu`), so that the cusps
        are nodes. Without it the disk maximum converges like ``h^(1/2)``.
    align_grading : int, optional
        Extra lines on either side of each aligned one (``h/2, h/4, ...``,
        :data:`fem_reference.mesh.ALIGN_RATIO`); default ``ALIGN_GRADING``
        axisymmetric (with a first radial step ``ALIGN_MU_FIRST``, so that
        the mesh is graded towards each cusp in both directions) and 0 in 3D
        (every extra line is a surface of revolution there).
    peak : float, "auto" or None
        The disk radius in units of ``a`` (in ``[0, 1]``) where the surface temperature peaks,
        to grade the mesh towards it in both directions (3D: towards that circle, every graded
        line a surface of revolution; ``"auto"`` is axisymmetric only)
        (:func:`fem_reference.mesh.peak_offsets`: the peak of a contact's ``T3`` sits on a
        cusp, where the aligned mesh alone gives the maximum to ~2 %); ``"auto"`` (default)
        takes ``radial_flux.peak_radius()`` for an aligned ``"radial-flux"`` solve whose flux
        has one (a contact's heat: :meth:`mdrflash.conduction.StepProfile.peak_radius`), and
        none otherwise; ``None``: no peak grading. At the rim (``peak = 1``) it matters as
        much: the conformal grid's corner cells there are flat, and the nodal value at the rim
        of a Neumann load converges only like ``h`` without it. With a peak grading the
        default axisymmetric ``base_cells`` is ``PEAK_BASE_CELLS``. In 3D a moving contact's
        maximum sits on a cusp of the moving field (:func:`fem_reference.chain.peak_fem` grades
        towards the circle of the semi-analytic peak).

    Returns
    -------
    DiskResult

    Raises
    ------
    ValueError
        Bad input; the message names the parameter and its allowed range.
    SolverError
        The linear solve failed or missed its residual tolerance.

    Examples
    --------
    >>> r = disk("isothermal", peclet=0.0)          # doctest: +SKIP
    >>> abs(r.conductance_ratio - 1) < 5e-3           # doctest: +SKIP
    True
    """
    start = time.perf_counter()
    if bc not in BOUNDARY_CONDITIONS:
        raise ValueError(f"bc must be one of {BOUNDARY_CONDITIONS}, got {bc!r}")
    pe = _check_peclet(peclet)
    if method not in ("auto", "axisymmetric", "3d"):
        raise ValueError(f"method must be 'auto', 'axisymmetric' or '3d', got {method!r}")
    if stabilization not in ("supg", "none"):
        raise ValueError(f"stabilization must be 'supg' or 'none', got {stabilization!r}")
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if method == "auto":
        method = "axisymmetric" if pe == 0.0 else "3d"
    if method == "axisymmetric" and pe != 0.0:
        raise ValueError(f"method='axisymmetric' needs peclet = 0, got {peclet!r}")
    if align is None:
        align = method == "axisymmetric"
    aligned = bc == "radial-flux" and bool(align) and callable(getattr(radial_flux, "singular_radii", None))
    peak = _peak_radius(peak, method, aligned, radial_flux)
    if base_cells is None and peak is not None and method == "axisymmetric":
        base_cells = PEAK_BASE_CELLS
    refine, n_nu = _cells(refine, base_cells, three_d=method == "3d")
    a = _check_positive("radius", radius)
    lam = _check_positive("conductivity", conductivity)
    if bc == "flux":
        scale = _check_nonzero("flux", flux) * a / lam
    elif bc == "radial-flux":
        _check_radial_flux(radial_flux)
        scale = a / lam  # the load carries q [W m^-2]: T [K] = (a/lambda) T_scaled
    else:
        scale = _check_nonzero("temperature", temperature)
    if radial_flux is not None and bc != "radial-flux":
        raise ValueError(f"radial_flux is only used with bc='radial-flux', got bc={bc!r}")
    if profile is not None and not callable(profile):
        raise ValueError("profile must be a callable of r/a or None")
    if profile is not None and bc != "profile":
        raise ValueError(f"profile is only used with bc='profile', got bc={bc!r}")
    if outer_radius is None:
        outer_radius = OUTER_RADIUS_2D if method == "axisymmetric" else OUTER_RADIUS_3D
    outer_radius = _check_outer_radius(outer_radius)
    mu_c = fmesh.MU_C if mu_c is None else _check_positive("mu_c", mu_c)
    if align_grading is None:
        align_grading = ALIGN_GRADING if method == "axisymmetric" else 0
    if mu_first is None:
        mu_first = ALIGN_MU_FIRST if (aligned and method == "axisymmetric") else boundary_layer_first_step(pe)
    elif not (isinstance(mu_first, (int, float, np.floating)) and 0.0 < float(mu_first) <= 1.0):
        raise ValueError(f"mu_first must be in (0, 1], got {mu_first!r}")
    mu_first = float(mu_first)
    if n_phi is not None and (isinstance(n_phi, bool) or not isinstance(n_phi, (int, np.integer)) or n_phi < 4):
        raise ValueError(f"n_phi must be an integer >= 4 or None, got {n_phi!r}")

    nu = None
    if aligned:
        if isinstance(align_grading, bool) or not isinstance(align_grading, (int, np.integer)) or not 0 <= align_grading <= 16:
            raise ValueError(f"align_grading must be an integer in [0, 16], got {align_grading!r}")
    if aligned or peak is not None:
        nu = fmesh.disk_aligned_nu(n_nu, radial_flux.singular_radii() if aligned else [],
                                   int(align_grading) if aligned else 0, peak=peak,
                                   peak_min_step=fmesh.PEAK_MIN_STEP_3D if method == "3d" else 0.0)
    if nu is not None and nu.size == n_nu + 1 and np.allclose(nu, np.linspace(0.0, 0.5 * np.pi, n_nu + 1)):
        nu = None
    if n_phi is None and method == "3d":
        n_phi = 2 * n_nu
    if solver == "auto" and method == "3d" and peak is not None:
        solver = "direct"  # the graded cells defeat AMG's tolerance (measured); SuperLU, up to ~40k nodes

    with single_threaded_blas():  # predictable run times on a shared 2-core machine
        if method == "axisymmetric":
            out = _axisymmetric_disk(bc, n_nu, outer_radius, profile, solver, mu_c, radial_flux, nu, mu_first,
                                     None if peak is None else fmesh.PEAK_WIDTH)
        else:
            out = _three_d_disk(bc, pe, n_nu, outer_radius, profile, stabilization, n_phi, solver, mu_c,
                                mu_first, radial_flux, nu, None if peak is None else fmesh.PEAK_WIDTH)

    heat_flow = out["heat_flow"] * a * lam * scale
    mean_t = out["mean_t"] * scale
    return DiskResult(
        bc=bc,
        peclet=pe,
        method=method,
        refine=refine,
        cells=n_nu,
        outer_radius=out["outer_radius"],
        radius=a,
        conductivity=lam,
        temperature_scale=scale,
        heat_flow=heat_flow,
        mean_temperature=mean_t,
        max_temperature=out["max_t"] * scale,
        conductance_ratio=heat_flow / (4.0 * a * lam * mean_t),
        dofs=int(out["mesh"].nvertices),
        seconds=time.perf_counter() - start,
        timings=out["timings"],
        residual=out["residual"],
        mesh=out["mesh"],
        temperature_field=out["T"] * scale,
        heat_flux_field=out["flux"] * lam * scale / a,
        disk_nodes=out["disk_nodes"],
        surface_nodes=out["surface_nodes"],
    )


# --------------------------------------------------------------------------- two bodies


def two_body(
    lambda1: float,
    lambda2: float,
    refine: int = 0,
    radius: float = 1.0,
    temperature_difference: float = 1.0,
    outer_radius: float | None = None,
    base_cells: int | None = None,
    mu_c: float | None = None,
) -> TwoBodyResult:
    """Two half-spaces in series through the disk, Pe = 0 (axisymmetric).

    Body 1 (``z < 0``, ``lambda1``) is held at ``+Delta T/2`` far away, body 2
    (``z > 0``, ``lambda2``) at ``-Delta T/2``; outside the disk the plane
    ``z = 0`` is an insulating slit. Exact: ``Q = 4 a lambda* Delta T``.

    Why a full-space mesh with a slit and not two coupled half-space problems:
    the decomposition into two isothermal-disk problems *assumes* that the
    interface is isothermal (true by the symmetry of the potential problem).
    Solving both bodies at once on one mesh, sharing only the disk nodes,
    lets the finite-element solution find the interface temperature itself;
    its uniformity (``interface_spread``) and its value
    ``(lambda1 - lambda2)/(lambda1 + lambda2) Delta T/2`` are then checks,
    not inputs.

    Parameters
    ----------
    lambda1, lambda2 : float
        Conductivities [W m^-1 K^-1], finite and ``> 0``.
    refine : int
        Refinement level, as in :func:`disk` (axisymmetric).
    radius : float
        ``a`` [m].
    temperature_difference : float
        ``Delta T = T1_inf - T2_inf`` [K], finite, nonzero.
    outer_radius : float, optional
        Outer radius of both bodies [units of a]; default ``OUTER_RADIUS_2D``.
    base_cells : int, optional
        Cells per quarter turn at ``refine = 0`` (default ``mesh.N_NU_2D``).
    mu_c : float, optional
        Grading length of the radial spacing (default ``mesh.MU_C``).

    Returns
    -------
    TwoBodyResult

    Raises
    ------
    ValueError
        Bad input.
    SolverError
        The linear solve failed.
    """
    start = time.perf_counter()
    l1 = _check_positive("lambda1", lambda1)
    l2 = _check_positive("lambda2", lambda2)
    refine, n_nu = _cells(refine, base_cells, three_d=False)
    a = _check_positive("radius", radius)
    dT = _check_nonzero("temperature_difference", temperature_difference)
    outer_radius = _check_outer_radius(OUTER_RADIUS_2D if outer_radius is None else outer_radius)
    timings = {}

    t0 = time.perf_counter()
    mu_c = fmesh.MU_C if mu_c is None else _check_positive("mu_c", mu_c)
    m = fmesh.two_body_meridian_mesh(n_nu, outer_radius, mu_c)
    mesh = m.mesh
    timings["mesh"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    e = ElementTriP1()
    basis = Basis(mesh, e, intorder=2)
    kcell = np.where(m.body == 1, l1, l2)[:, None] * np.ones((1, basis.X.shape[1]))
    K = asm(forms.diffusion_axisymmetric, basis, k=kcell)
    f = np.zeros(mesh.nvertices)
    for body, lam_b, t_inf in ((1, l1, 0.5 * dT), (2, l2, -0.5 * dT)):
        nodes = m.outer_nodes_by_body[body]
        mask = np.zeros(mesh.nvertices, bool)
        mask[nodes] = True
        facets = m.outer_facets[np.all(mask[mesh.facets[:, m.outer_facets]], axis=0)]
        fb = FacetBasis(mesh, e, facets=facets, intorder=3)
        K = K + asm(forms.robin_monopole_axisymmetric, fb, k=lam_b)
        f = f + asm(forms.robin_monopole_load_axisymmetric, fb, k=lam_b, t_inf=t_inf)
    # stiffness of body 1 alone, for the flux through the disk
    basis1 = Basis(mesh, e, intorder=2, elements=np.nonzero(m.body == 1)[0])
    K1 = asm(forms.diffusion_axisymmetric, basis1, k=l1)
    timings["assemble"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    T, res = _solve_linear(K, f, "direct")
    timings["solve"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    D = m.disk_nodes
    heat_flow = -2.0 * np.pi * float(np.sum((K1 @ T)[D])) * a
    fb_disk = FacetBasis(mesh, e, facets=m.disk_facets, intorder=3)
    t_i = asm(_integral_t_r, fb_disk, t=fb_disk.interpolate(T)) / asm(_integral_r, fb_disk)
    grad = basis.interpolate(T).grad[:, :, 0]
    kel = np.where(m.body == 1, l1, l2)
    flux = np.vstack([-kel * grad[0], np.zeros_like(grad[0]), -kel * grad[1]]) / a
    timings["post"] = time.perf_counter() - t0
    lam_star = analytic.series_conductivity(l1, l2)
    return TwoBodyResult(
        lambda1=l1,
        lambda2=l2,
        lambda_star=lam_star,
        radius=a,
        temperature_difference=dT,
        heat_flow=heat_flow,
        conductance_ratio=heat_flow / (4.0 * a * lam_star * dT),
        interface_temperature=float(t_i),
        interface_spread=float(np.ptp(T[D])),
        refine=refine,
        cells=n_nu,
        outer_radius=m.grid.outer_radius,
        dofs=int(mesh.nvertices),
        seconds=time.perf_counter() - start,
        timings=timings,
        residual=res,
        mesh=mesh,
        temperature_field=T,
        heat_flux_field=flux,
        disk_nodes=D,
        surface_nodes=m.surface_nodes,
        body=m.body,
    )


# --------------------------------------------------------------------------- heat generated at the interface


@dataclass
class InterfaceHeatResult:
    """Two bodies heated by a flux generated at their common disk (frictional heat).

    Attributes
    ----------
    lambda1, lambda2 : float
        Conductivities of body 1 (``z < 0``, the elastomer, streaming at ``Pe``) and body 2
        (``z > 0``, the counter body, at rest) [W m^-1 K^-1].
    peclet : float
        ``Pe`` of body 1.
    method : str
        ``"axisymmetric"`` (Pe = 0) or ``"3d"``.
    radius : float
        ``a`` [m].
    heat_flow, heat_flow_1, heat_flow_2 : float
        Generated heat and the parts entering body 1 and body 2 [W].
    mean_temperature, max_temperature : float
        Mean and maximum interface (disk) temperature [K]; far fields at 0.
    cells, dofs, seconds, residual
        Mesh cells per quarter turn, nodes, wall time [s], backward error.
    mesh, temperature_field, disk_nodes, body
        The field, for export.
    """

    lambda1: float
    lambda2: float
    peclet: float
    method: str
    radius: float
    heat_flow: float
    heat_flow_1: float
    heat_flow_2: float
    mean_temperature: float
    max_temperature: float
    cells: int
    dofs: int
    seconds: float
    residual: float
    mesh: skfem.Mesh = field(repr=False)
    temperature_field: np.ndarray = field(repr=False)
    disk_nodes: np.ndarray = field(repr=False)
    body: np.ndarray = field(repr=False)

    bc = "interface-heat"

    @property
    def conductance_ratio(self) -> float:
        """``Q / (4 a (lambda1 + lambda2) T_mean)`` (1 at Pe = 0 for an isothermal interface)."""
        return self.heat_flow / (4.0 * self.radius * (self.lambda1 + self.lambda2) * self.mean_temperature)

    @property
    def points(self) -> np.ndarray:
        """Node coordinates in 3D [m] (axisymmetric: the meridian plane ``y = 0``)."""
        p = self.mesh.p * self.radius
        if p.shape[0] == 2:
            return np.vstack([p[0], np.zeros_like(p[0]), p[1]])
        return p

    @property
    def heat_flux_field(self) -> np.ndarray:
        """Element heat flux ``-lambda grad T`` [W m^-2], shape (3, nelements)."""
        lam = np.where(self.body == 1, self.lambda1, self.lambda2)
        g = p1_gradients(self.mesh, self.temperature_field) / self.radius
        if g.shape[0] == 2:
            g = np.vstack([g[0], np.zeros_like(g[0]), g[1]])
        return -lam * g

    def as_dict(self) -> dict:
        """Scalar results as a JSON-serialisable dict."""
        return {"bc": self.bc, "lambda1": self.lambda1, "lambda2": self.lambda2, "peclet": self.peclet,
                "method": self.method, "radius": self.radius, "heat_flow": self.heat_flow,
                "heat_flow_1": self.heat_flow_1, "heat_flow_2": self.heat_flow_2,
                "mean_temperature": self.mean_temperature, "max_temperature": self.max_temperature,
                "conductance_ratio": self.conductance_ratio, "cells": self.cells, "dofs": self.dofs,
                "seconds": self.seconds, "residual": self.residual}


def interface_heat(
    lambda1: float,
    lambda2: float,
    radial_flux,
    peclet: float = 0.0,
    radius: float = 1.0,
    refine: int = 0,
    base_cells: int | None = None,
    outer_radius: float | None = None,
    solver: str = "auto",
) -> InterfaceHeatResult:
    """Heat generated at the disk between two half-spaces; the elastomer (body 1) may stream.

    The interface carries the generated flux ``q(r)`` (``radial_flux``, exact load as in
    :func:`disk`); it leaves into both bodies at their common interface temperature, which the
    solution finds (both bodies share the disk nodes, an insulating slit elsewhere). Body 1
    (``z < 0``, ``lambda1``) streams at ``Pe`` (3D, SUPG), body 2 (``z > 0``, ``lambda2``) is at
    rest (the counter body sees its contacts at rest, :doc:`/model/heat-3d`); both far fields at 0.
    At Pe = 0 it is the single body with ``lambda1 + lambda2`` exactly (each body takes the
    share ``lambda_b/(lambda1 + lambda2)`` of the flux, at the same temperature): the
    parallel law ``Q = 4 a Delta T (lambda1 g + lambda2)`` of §9 with ``g = 1``.

    Parameters
    ----------
    lambda1, lambda2 : float
        Conductivities [W m^-1 K^-1], finite and > 0.
    radial_flux : object
        The generated flux, ``flux_moments(rho0, rho1)`` as for ``bc="radial-flux"`` of :func:`disk`.
    peclet : float
        ``Pe`` of body 1 in ``[0, PECLET_MAX]`` (axisymmetric at 0, 3D otherwise).
    radius : float
        ``a`` [m].
    refine, base_cells, outer_radius, solver
        As in :func:`disk`.

    Returns
    -------
    InterfaceHeatResult
    """
    start = time.perf_counter()
    l1 = _check_positive("lambda1", lambda1)
    l2 = _check_positive("lambda2", lambda2)
    pe = _check_peclet(peclet)
    a = _check_positive("radius", radius)
    _check_radial_flux(radial_flux)
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    three_d = pe > 0.0
    refine, n_nu = _cells(refine, base_cells, three_d=three_d)
    if outer_radius is None:
        outer_radius = OUTER_RADIUS_3D if three_d else OUTER_RADIUS_2D
    outer_radius = _check_outer_radius(outer_radius)
    with single_threaded_blas():
        if three_d:
            m = fmesh.two_body_mesh_3d(n_nu, outer_radius, mu_first=boundary_layer_first_step(pe))
            e = ElementTetP1()
            mesh = m.mesh
            forms_by_body = {1: (l1, pe), 2: (l2, 0.0)}
            K = None
            K1 = None
            for b, (lam_b, pe_b) in forms_by_body.items():
                basis = Basis(mesh, e, intorder=1, elements=np.nonzero(m.body == b)[0])
                Kb = asm(forms.convection_diffusion, basis, pe=pe_b)
                if pe_b > 0:
                    Kb = Kb + asm(forms.supg, basis, pe=pe_b, tau=forms.supg_tau(basis, pe_b))
                Kb = lam_b * Kb
                if b == 1:
                    K1 = Kb
                nodes = m.outer_nodes_by_body[b]
                mask = np.zeros(mesh.nvertices, bool)
                mask[nodes] = True
                fac = m.outer_facets[np.all(mask[mesh.facets[:, m.outer_facets]], axis=0)]
                fb = FacetBasis(mesh, e, facets=fac, intorder=3)
                Kb = Kb + lam_b * asm(forms.robin_moving_source, fb, pe=pe_b)
                K = Kb if K is None else K + Kb
            D = m.disk_nodes
            gi = m.grid_index
            rho = np.sin(m.grid.nu)
            A = _radial_weights(rho, radial_flux)
            dphi = np.pi / m.n_phi
            wphi = np.full(m.n_phi + 1, dphi)
            wphi[[0, -1]] *= 0.5
            j, k = gi[1, D], gi[2, D]
            B = np.where(j == 0, np.pi, wphi[k])
            f = np.zeros(mesh.nvertices)
            f[D] = a * A[j] * B
            w = _radial_weights(rho)[j] * B
            sym = 2.0  # half domain
        else:
            m = fmesh.two_body_meridian_mesh(n_nu, outer_radius)
            e = ElementTriP1()
            mesh = m.mesh
            basis = Basis(mesh, e, intorder=2)
            kcell = np.where(m.body == 1, l1, l2)[:, None] * np.ones((1, basis.X.shape[1]))
            K = asm(forms.diffusion_axisymmetric, basis, k=kcell)
            for b, lam_b in ((1, l1), (2, l2)):
                nodes = m.outer_nodes_by_body[b]
                mask = np.zeros(mesh.nvertices, bool)
                mask[nodes] = True
                fac = m.outer_facets[np.all(mask[mesh.facets[:, m.outer_facets]], axis=0)]
                fb = FacetBasis(mesh, e, facets=fac, intorder=3)
                K = K + asm(forms.robin_monopole_axisymmetric, fb, k=lam_b)
            basis1 = Basis(mesh, e, intorder=2, elements=np.nonzero(m.body == 1)[0])
            K1 = asm(forms.diffusion_axisymmetric, basis1, k=l1)
            D = m.disk_nodes
            rho = mesh.p[0, D]
            f = np.zeros(mesh.nvertices)
            f[D] = a * _radial_weights(rho, radial_flux)
            w = _radial_weights(rho)
            sym = 2.0 * np.pi
        T, res = LinearSolver(K, solver if three_d or solver != "auto" else "direct").solve(f)
    q_total = sym * a * float(f.sum())
    q1 = sym * a * float(np.sum((K1 @ T)[D]))
    return InterfaceHeatResult(
        lambda1=l1, lambda2=l2, peclet=pe, method="3d" if three_d else "axisymmetric", radius=a,
        heat_flow=q_total, heat_flow_1=q1, heat_flow_2=q_total - q1,
        mean_temperature=float(np.dot(T[D], w) / w.sum()), max_temperature=float(np.max(T[D])),
        cells=n_nu, dofs=int(mesh.nvertices), seconds=time.perf_counter() - start, residual=res,
        mesh=mesh, temperature_field=T, disk_nodes=D, body=m.body)
