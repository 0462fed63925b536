"""Analytic results of Heise (2015) as library code: spectral moments (Eqs. 4-6), the
full-contact state (Eqs. 46-52), the full-contact temperature estimates (Eqs. 55-56) and the
dimensionless groups (:doc:`/model/groups`). Tests and validation import these; nothing is re-typed.

Conventions: as in :mod:`mdrflash.solver` (``d_i = z_i + z0``, material moves ``i+1 -> i``,
``e = exp(-dt/τ)``, trapezoidal elastic force term). ``g`` is the discrete RMS slope
``sqrt(mean((z_{i+1} - z_i)/dx)²)``.
"""

import math

import numpy as np
from scipy.optimize import brentq

from .conduction import disk_conductance_ratio  # noqa: F401  (re-exported: the moving disk, §9)
from .errors import ParameterError, check_finite_positive
from .surface import _check_hurst, spectral_amplitudes


def _expm1_over(a, log_x):
    """``(x**a - 1)/a`` written with expm1, with the limit ``log(x)`` at ``a = 0``."""
    if abs(a * log_x) < 1e-12:
        return log_x * (1.0 + 0.5 * a * log_x)
    return np.expm1(a * log_x) / a


def continuum_moments(rms_height, hurst, q_i, q_f):
    """Continuum spectral moments of Eqs. 4-5: mean-square slope for a given RMS height.

    ``<∇h²> = h² q_f² · H/(1-H) · (1 - r^(2-2H)) / (r^(-2H) - 1)``, ``r = q_i/q_f``, with the
    removable singularities at H = 0 and H = 1 taken as their log limits.

    Parameters
    ----------
    rms_height : float
        RMS height h [m].
    hurst : float
        Hurst exponent H in [-1, 3].
    q_i, q_f : float
        Lower and upper cut-off wave numbers [1/m], ``0 < q_i < q_f``.

    Returns
    -------
    dict
        ``rms_slope`` (dimensionless), ``mean_square_slope``, and the two spectral integrals
        ``I0 = ∫ q^-(2H+1) dq`` and ``I2 = ∫ q^(1-2H) dq`` over [q_i, q_f] in units of
        ``q_f^-2H`` and ``q_f^(2-2H)``.
    """
    h = check_finite_positive("rms_height", rms_height)
    H = _check_hurst(hurst)
    q_i = check_finite_positive("q_i", q_i)
    q_f = check_finite_positive("q_f", q_f)
    if not q_i < q_f:
        raise ParameterError(f"need q_i < q_f, got q_i={q_i}, q_f={q_f}")
    log_inv_r = np.log(q_f / q_i)
    i0 = _expm1_over(2.0 * H, log_inv_r)            # ((1/r)^(2H) - 1)/(2H)
    i2 = -_expm1_over(2.0 - 2.0 * H, -log_inv_r)    # (1 - r^(2-2H))/(2-2H)
    ms = h * h * q_f * q_f * i2 / i0
    return {"rms_slope": float(np.sqrt(ms)), "mean_square_slope": float(ms), "I0": i0, "I2": i2}


def continuum_rms_slope(rms_height, hurst, n, dx):
    """Eq. 5 for a discrete profile's cut-offs ``q_i = 2π/(n dx)``, ``q_f = π/dx``."""
    return continuum_moments(rms_height, hurst, 2 * np.pi / (n * dx), np.pi / dx)["rms_slope"]


def discrete_rms_slope_expected(n, dx, rms_height, hurst):
    """RMS finite-difference slope of any realisation, from the discrete Parseval sum.

    Each mode's ``q²`` becomes ``(2 sin(q dx/2)/dx)²``; the Nyquist mode counts once, the others
    twice. Because amplitudes are deterministic this is exact for every realisation of
    :func:`self_affine_profile` (phases drop out).
    """
    h = check_finite_positive("rms_height", rms_height)
    q, amp = spectral_amplitudes(n, dx, hurst)
    w = np.full(len(q), 2.0)
    w[0] = 0.0
    if n % 2 == 0:
        w[-1] = 1.0
    power = w * amp ** 2
    qd2 = (2.0 * np.sin(q * dx / 2.0) / dx) ** 2
    return float(h * np.sqrt(np.sum(power * qd2) / np.sum(power)))


# --------------------------------------------------------------------------------------
# dimensionless groups (§5)
# --------------------------------------------------------------------------------------

def vbar(velocity, relaxation_time, dx):
    """``v̄ = v0 τ0/dx`` (Eq. 14): velocity [m/s], relaxation time τ0 [s], spacing [m]."""
    return velocity * relaxation_time / dx


def Fbar(normal_force, stiffness, rms_height):
    """``F̄ = F_N/(k h)`` (Eq. 51): force [N], site stiffness k [N/m], RMS height [m]."""
    return normal_force / (stiffness * rms_height)


def thermal_group(shear_modulus, rms_height, lambda_star, relaxation_time, T0):
    """``Λ = G h²/(λ* τ0 T0)`` (dimensionless); G [Pa], h [m], λ* [W/(m K)], τ0 [s], T0 [K]."""
    return shear_modulus * rms_height ** 2 / (lambda_star * relaxation_time * T0)


# --------------------------------------------------------------------------------------
# full contact (Eqs. 46-52), exact for the trapezoidal force term
# --------------------------------------------------------------------------------------

def full_contact_threshold(z, vbar_, scheme="paper"):
    """Smallest indentation ``z0`` [m] with full contact at uniform τ.

    ``scheme="paper"`` (§2): full contact iff ``d_i >= e d_{i+1}`` for all ``i``
    (``e = exp(-1/v̄)``), i.e. ``z0 >= max_i (e z_{i+1} - z_i)/(1 - e)``.
    ``scheme="continuum"`` (§8): every falling segment keeps a non-negative force density to
    its end, ``d_i + v̄ (d_i - d_{i+1}) >= 0``, i.e.
    ``z0 >= max_i (v̄ max(z_{i+1} - z_i, 0) - z_i)`` — stricter than §2's, because
    ``1/(1 + 1/v̄) >= exp(-1/v̄)``.
    """
    z = np.asarray(z, dtype=float)
    up = np.roll(z, -1) - z
    if scheme == "continuum":
        return float(np.max(vbar_ * np.maximum(up, 0.0) - z))
    if scheme != "paper":
        raise ParameterError(f"scheme must be 'paper' or 'continuum', got {scheme!r}")
    e = math.exp(-1.0 / vbar_)
    return float(np.max(e * np.roll(z, -1) - z) / (1.0 - e))


def full_contact_min_force(z, stiffness, vbar_, scheme="paper"):
    """Minimum normal force [N] for full contact: ``k n (z0_threshold + mean z)``."""
    z = np.asarray(z, dtype=float)
    return float(stiffness * z.size * (full_contact_threshold(z, vbar_, scheme) + z.mean()))


def full_contact_indentation(normal_force, stiffness, n, mean_height=0.0):
    """Eq. 49: ``z0 = F_N/(k n) - mean(z)`` [m] (Eq. 50: ``z0/h = F̄/n`` for zero mean)."""
    return normal_force / (stiffness * n) - mean_height


def full_contact_tangential_force(stiffness, n, relaxation_time, velocity, rms_slope):
    """Eq. 52: ``F_x = k n τ v0 g²`` [N] (exact: the elastic part telescopes to zero)."""
    return stiffness * n * relaxation_time * velocity * rms_slope ** 2


def full_contact_mu(relaxation_time, velocity, rms_slope, indentation):
    """Eq. 52: ``μ = τ v0 g²/z0`` for a zero-mean profile."""
    return relaxation_time * velocity * rms_slope ** 2 / indentation


# --------------------------------------------------------------------------------------
# full-contact temperatures (Eqs. 53-56)
# --------------------------------------------------------------------------------------

def full_contact_mean_temperature(stiffness, relaxation_time, velocity, rms_slope, lambda_star,
                                  dx):
    """Eq. 55 at fixed viscosity: ``ΔT_mean = k τ v0² g²/(2 λ* dx)`` [K].

    With ν = 1/2 (``k = 4 G dx``) this is ``2 η0 v0² g²/λ*``. Exact for both power models in
    full contact (the reversible elastic power sums to zero over the ring).
    """
    return stiffness * relaxation_time * velocity ** 2 * rms_slope ** 2 / (2.0 * lambda_star * dx)


def full_contact_B(stiffness, relaxation_time, velocity, rms_slope, lambda_star, dx, T0):
    """``B = ΔT_mean/T0`` of Eq. 55 at the reference viscosity η0 (dimensionless)."""
    return full_contact_mean_temperature(stiffness, relaxation_time, velocity, rms_slope,
                                         lambda_star, dx) / T0


def full_contact_B_dimensionless(Lambda, vbar_, rms_slope, dx, rms_height):
    """``B = 2 Λ v̄² (g dx/h)²`` (:doc:`/model/groups`; ν = 1/2)."""
    return 2.0 * Lambda * vbar_ ** 2 * (rms_slope * dx / rms_height) ** 2


def _viscosity_factor(law):
    """``(φ, φ'(1))`` of a viscosity law: a number is the activation law's Ũ, a
    :class:`~mdrflash.Material` brings its own law. ``φ(θ) = η(θ T0)/η0``."""
    from .material import Material
    if isinstance(law, Material):
        T0 = law.T0

        def phi(theta):
            return float(law.viscosity_at(theta * T0)) / law.viscosity

        return phi, law.law_slope()
    U = float(law)

    def phi(theta):
        return theta * math.exp(U * (1.0 / theta - 1.0))

    return phi, 1.0 - U


def theta_linearised(B, activation):
    """Eq. 56 linearised: ``ΔT/T0 = 1/(1/B - φ'(1))`` (small θ, uniform temperature), which
    for the activation law (``activation`` = Ũ, a number) is ``1/(1/B + Ũ - 1)``; a
    :class:`~mdrflash.Material` as ``activation`` uses its viscosity law (e.g. WLF:
    ``φ'(1) = -C1 ln10 C2/(C2 + T0 - T_ref)²`` per kelvin, times T0)."""
    if B <= 0:
        return 0.0
    _, slope = _viscosity_factor(activation)
    denom = 1.0 / B - slope
    if denom <= 0:
        raise ParameterError(f"linearised estimate undefined: 1/B - phi'(1) = {denom} <= 0")
    return 1.0 / denom


def theta_exact(B, activation):
    """Root ``θ > 0`` of ``θ = B φ(1 + θ)`` (uniform temperature, Eq. 56): the mean
    temperature of full contact is proportional to the viscosity at that temperature. For
    the activation law (``activation`` = Ũ) ``θ = B (1+θ) exp[Ũ (1/(1+θ) - 1)]``; a
    :class:`~mdrflash.Material` uses its own law (WLF: ``φ = a_T(T)/a_T(T0)``).

    Raises ParameterError when no positive root exists below θ = 100.
    """
    if B < 0:
        raise ParameterError(f"B must be >= 0, got {B}")
    if B == 0:
        return 0.0
    phi, _ = _viscosity_factor(activation)

    def g(t):
        return t - B * phi(1.0 + t)

    hi = 1.0
    while g(hi) < 0.0:
        hi *= 2.0
        if hi > 100.0:
            raise ParameterError(f"no self-consistent full-contact temperature for B={B}, "
                                 f"activation={activation}")
    return brentq(g, 0.0, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
