"""Weak forms of the scaled half-space heat problem.

Scaling and conventions
-----------------------
Lengths in units of the contact radius ``a``, conductivity in units of
``lambda`` (the body's own, or a reference one in the two-body problem).
In the contact's frame the material streams at ``v = (v0, 0, 0)`` (+x), and
Eq. 32, ``kappa Laplace(T) = v0 dT/dx``, becomes

    -Laplace(T) + 2 Pe dT/dx = 0,      Pe = v0 a / (2 kappa),

so the scaled convection velocity is ``b = (2 Pe, 0, 0)``. Weak form with
test function ``v`` (``n`` the outward normal):

    int grad T . grad v + (b . grad T) v dx  -  int_boundary (dT/dn) v ds = 0.

Far field
---------
On the outer spheroid the moving point source of Eq. 33,
``G = exp(Pe (x - rho)) / rho`` (``rho = |X|``, scaled), is imposed as a Robin
condition ``dT/dn = T n . grad(log G)``,

    n . grad(log G) = -(X . n)/rho**2 - Pe (X . n/rho - n_x),

exact for the monopole part of the far field at any Pe; at Pe = 0 it is the
monopole condition ``dT/dn = -T (X . n)/rho**2`` (``-T/R`` on a sphere).
The boundary terms of the bilinear form then add up to
``int ((X.n)/rho**2 + Pe (X.n)/rho) T**2 ds > 0`` (the convective part,
``Pe int n_x T**2``, cancels the ``-Pe n_x`` term), so the problem is coercive
for every Pe.

Stabilisation (Pe > 0)
----------------------
Streamline-upwind Petrov-Galerkin (Brooks & Hughes): the test function is
``v + tau (b . grad v)`` in the element interiors. For P1 elements the
diffusive part of the element residual vanishes, so the added term is
``int tau (b . grad T)(b . grad v) dx``; it vanishes for the exact solution
(consistent, so it does not bias the heat flow beyond the discretisation
order), it is zero at Pe = 0, and with

    tau = h_b / (2 |b|) (coth(Pe_h) - 1/Pe_h),   Pe_h = |b| h_b / 2,
    h_b = 2 |b| / sum_a |b . grad(phi_a)|        (element length along b),

it is nodally exact for 1D convection-diffusion. The graded meshes have
element Peclet numbers ``Pe_h << 1`` at the contact and ``>> 1`` in the far
wake; SUPG switches itself off in the first region and removes the
wiggles of plain Galerkin in the second.
"""

from __future__ import annotations

import numpy as np
import skfem
from skfem import BilinearForm, LinearForm
from skfem.helpers import dot, grad

__all__ = [
    "diffusion_axisymmetric",
    "robin_monopole_axisymmetric",
    "robin_monopole_load_axisymmetric",
    "flux_load_axisymmetric",
    "convection_diffusion",
    "supg",
    "robin_moving_source",
    "flux_load",
    "supg_tau",
    "PolynomialRadialFlux",
    "radial_hat_loads",
]


# --- axisymmetric (Pe = 0), coordinates (r, z); the measure carries the weight r ---


@BilinearForm
def diffusion_axisymmetric(u, v, w):
    """``int k grad u . grad v r dr dz`` with conductivity field ``w.k``."""
    return w.k * dot(grad(u), grad(v)) * w.x[0]


@BilinearForm
def robin_monopole_axisymmetric(u, v, w):
    """Monopole far-field term ``int k (X.n)/rho**2 u v r ds``."""
    rho2 = w.x[0] ** 2 + w.x[1] ** 2
    return w.k * (w.x[0] * w.n[0] + w.x[1] * w.n[1]) / rho2 * u * v * w.x[0]


@LinearForm
def robin_monopole_load_axisymmetric(v, w):
    """Load of the far-field condition with temperature ``w.t_inf`` at infinity."""
    rho2 = w.x[0] ** 2 + w.x[1] ** 2
    return w.k * w.t_inf * (w.x[0] * w.n[0] + w.x[1] * w.n[1]) / rho2 * v * w.x[0]


@LinearForm
def flux_load_axisymmetric(v, w):
    """Prescribed heat flux into the body ``int q v r ds`` (scaled ``q = w.q``)."""
    return w.q * v * w.x[0]


# --- 3D half domain ---


@BilinearForm
def convection_diffusion(u, v, w):
    """``int grad u . grad v + 2 Pe (du/dx) v dx`` (Galerkin part)."""
    return dot(grad(u), grad(v)) + 2.0 * w.pe * grad(u)[0] * v


@BilinearForm
def supg(u, v, w):
    """SUPG term ``int tau (b . grad u)(b . grad v) dx`` with ``b = (2 Pe, 0, 0)``."""
    b = 2.0 * w.pe
    return w.tau * (b * grad(u)[0]) * (b * grad(v)[0])


@BilinearForm
def robin_moving_source(u, v, w):
    """Far-field term ``-int n . grad(log G) u v ds`` of the moving point source."""
    x = w.x
    rho = np.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    xn = x[0] * w.n[0] + x[1] * w.n[1] + x[2] * w.n[2]
    coeff = xn / rho**2 + w.pe * (xn / rho - w.n[0])
    return coeff * u * v


@LinearForm
def flux_load(v, w):
    """Prescribed heat flux into the body ``int q v ds`` (scaled ``q = w.q``)."""
    return w.q * v


def supg_tau(basis: skfem.CellBasis, peclet: float) -> np.ndarray:
    """SUPG parameter per element for P1 tetrahedra, broadcast to quadrature points.

    Parameters
    ----------
    basis : skfem.CellBasis
        P1 basis on the mesh (gradients are constant per element).
    peclet : float
        Peclet number ``v0 a / (2 kappa)``; the scaled velocity is ``2 Pe``.

    Returns
    -------
    ndarray, shape (nelements, nqp)
        ``tau`` [scaled time, units of ``a**2/kappa``]; zero at Pe = 0.
    """
    nqp = basis.X.shape[1]
    if peclet == 0.0:
        return np.zeros((basis.nelems, nqp))
    b = 2.0 * peclet
    s1 = np.zeros(basis.nelems)  # sum_a |d phi_a/dx|, so that h_b = 2/s1 and Pe_h = b/s1
    for phi in basis.basis:
        s1 += np.abs(phi[0].grad[0][:, 0])
    pe_h = b / s1
    big = pe_h > 1e-3
    xi_over_pe = np.where(big, (1.0 / np.tanh(np.maximum(pe_h, 1e-3)) - 1.0 / np.maximum(pe_h, 1e-3)) / np.maximum(pe_h, 1e-3),
                          (1.0 - pe_h**2 / 15.0) / 3.0)
    # tau = h_b/(2b) xi = xi/(b s1) = (xi/Pe_h)/s1**2: finite for any b > 0 (no overflow at tiny Pe)
    tau = xi_over_pe / s1**2
    return np.repeat(tau[:, None], nqp, axis=1)


# --- axisymmetric fluxes on the disk, integrated exactly against hat functions in r ---


class PolynomialRadialFlux:
    """Axisymmetric flux ``q(rho) = sum_n c_n rho^n`` on the disk, ``rho = r/a`` (exact moments).

    Implements the radial-flux protocol of :func:`fem_reference.solve.disk`
    (``bc="radial-flux"``): ``flux_moments(rho0, rho1) -> (m1, m2)`` with
    ``m_n = int_{rho0}^{rho1} q(rho) rho^n d rho``.

    Parameters
    ----------
    coefficients : sequence of float
        ``c_0, c_1, ...`` [W m^-2]; ``[q]`` is the uniform flux ``q``.
    """

    def __init__(self, coefficients):
        self.coefficients = np.asarray(coefficients, dtype=float)
        if self.coefficients.ndim != 1 or self.coefficients.size == 0 or not np.all(np.isfinite(self.coefficients)):
            raise ValueError("coefficients must be a non-empty 1-D sequence of finite numbers")

    def __call__(self, rho):
        """``q(rho)`` [W m^-2]."""
        return np.polynomial.polynomial.polyval(np.asarray(rho, dtype=float), self.coefficients)

    def flux_moments(self, rho0, rho1):
        """``(int q rho d rho, int q rho^2 d rho)`` over ``[rho0, rho1]``."""
        rho0 = np.asarray(rho0, dtype=float)
        rho1 = np.asarray(rho1, dtype=float)
        out = []
        for p in (1, 2):
            m = np.zeros(np.broadcast(rho0, rho1).shape)
            for n, c in enumerate(self.coefficients):
                e = n + p + 1
                m = m + c * (rho1**e - rho0**e) / e
            out.append(m)
        return out[0], out[1]


def radial_hat_loads(rho: np.ndarray, radial_flux) -> np.ndarray:
    """Loads ``A_j = int_0^1 q(rho) h_j(rho) rho d rho`` of the hat functions on the nodes ``rho``.

    On ``[rho_j, rho_{j+1}]`` the hat of node ``j`` is ``(rho_{j+1} - rho)/d`` and that of
    node ``j+1`` is ``(rho - rho_j)/d``, so each interval contributes
    ``(rho_{j+1} m1 - m2)/d`` and ``(m2 - rho_j m1)/d`` with the flux's exact moments
    ``m1, m2``: the load is exact whatever the flux's (integrable) singularities,
    and ``sum_j A_j = int_0^1 q rho d rho``.

    Parameters
    ----------
    rho : ndarray
        Increasing radii of the disk nodes from the axis (``rho[0] = 0``) to the rim (``rho[-1] = 1``).
    radial_flux : object
        Provides ``flux_moments(rho0, rho1)`` (see :class:`PolynomialRadialFlux`).

    Returns
    -------
    ndarray
        ``A_j`` [units of q].
    """
    rho = np.asarray(rho, dtype=float)
    if rho.ndim != 1 or rho.size < 2 or np.any(np.diff(rho) <= 0):
        raise ValueError("rho must be an increasing 1-D array of at least two node radii")
    m1, m2 = (np.asarray(m, dtype=float) for m in radial_flux.flux_moments(rho[:-1], rho[1:]))
    d = np.diff(rho)
    loads = np.zeros(rho.size)
    loads[:-1] += (rho[1:] * m1 - m2) / d
    loads[1:] += (m2 - rho[:-1] * m1) / d
    return loads
