"""Material of the elastomer: Kelvin element, viscosity law and thermal conductance.

Nomenclature (Heise 2015)
-------------------------
``shear_modulus`` G [Pa]; ``viscosity`` η0 [Pa s] at the reference temperature ``T0`` [K];
``poisson`` ν; ``activation`` Ũ = U0/(k_B T0) (dimensionless); ``lambda_star`` λ* [W/(m K)],
``1/λ* = 1/λ_elastomer + 1/λ_rigid`` (Eqs. 37-41).

* Kelvin element of a site (Fig. 1): spring ``k = 2 G dx/(1 - ν)`` in parallel with a damper
  ``k τ``, ``τ = η/G`` (ν = 1/2 gives ``k = 4 G dx``).
* Viscosity law (Eqs. 27-28): ``η(T) = η0 (T/T0) exp[Ũ (T0/T - 1)]``.
* Winkler thermal conductance of a site (Eqs. 38-41): ``2 λ* dx``, so that
  ``T_i - T0 = p_i/(2 λ* dx)`` (Eq. 42).
"""

import math
from dataclasses import dataclass

from . import paper
from .errors import ParameterError, check_finite_positive

#: defaults: the paper's T0 [K] and Ũ (a 30 K rise halves η at 300 K; Popov, quoted there)
DEFAULT_T0 = paper.T0
DEFAULT_ACTIVATION = paper.ACTIVATION
PAPER_ALT_ACTIVATION = 141.0  # a 5 K rise shifts the spectrum one decade (Lyashenko et al.)


@dataclass(frozen=True)
class Material:
    """Kelvin-element elastomer.

    Parameters
    ----------
    shear_modulus : float
        G [Pa], > 0.
    viscosity : float
        η0 [Pa s] at ``T0``, > 0.
    poisson : float
        ν in [-1, 0.5] (default 0.5, incompressible, the paper's case).
    lambda_star : float, optional
        Effective thermal conductivity λ* [W/(m K)] of the pair, > 0; ``inf`` means no heating.
    lambda_elastomer, lambda_rigid : float, optional
        Conductivities [W/(m K)] of the two bodies, combined in series; ``lambda_rigid = inf``
        (a perfectly conducting counter body) is allowed. Exclusive with ``lambda_star``.
    T0 : float
        Reference (bulk) temperature [K], > 0.
    activation : float
        Ũ = U0/(k_B T0) >= 0 (default 8.67).
    """

    shear_modulus: float
    viscosity: float
    poisson: float = 0.5
    lambda_star: float | None = None
    lambda_elastomer: float | None = None
    lambda_rigid: float | None = None
    T0: float = DEFAULT_T0
    activation: float = DEFAULT_ACTIVATION

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "shear_modulus", check_finite_positive("shear_modulus", self.shear_modulus))
        set_(self, "viscosity", check_finite_positive("viscosity", self.viscosity))
        nu = float(self.poisson)
        if not (-1.0 <= nu <= 0.5):
            raise ParameterError(f"poisson must be in [-1, 0.5], got {self.poisson!r}")
        set_(self, "poisson", nu)
        set_(self, "T0", check_finite_positive("T0", self.T0))
        set_(self, "activation", check_finite_positive("activation", self.activation, allow_zero=True))
        if self.lambda_star is not None and (self.lambda_elastomer is not None
                                             or self.lambda_rigid is not None):
            raise ParameterError("give lambda_star or (lambda_elastomer, lambda_rigid), not both")
        if self.lambda_star is not None:
            set_(self, "lambda_star", _conductivity("lambda_star", self.lambda_star))
        elif self.lambda_elastomer is not None or self.lambda_rigid is not None:
            le = _conductivity("lambda_elastomer", self.lambda_elastomer)
            lr = _conductivity("lambda_rigid", math.inf if self.lambda_rigid is None else self.lambda_rigid)
            set_(self, "lambda_elastomer", le)
            set_(self, "lambda_rigid", lr)
            set_(self, "lambda_star", series_conductivity(le, lr))

    @property
    def relaxation_time(self):
        """τ0 = η0/G [s] at ``T0``."""
        return self.viscosity / self.shear_modulus

    @property
    def thermal(self):
        """True when a finite λ* is set (temperatures can be computed)."""
        return self.lambda_star is not None and math.isfinite(self.lambda_star)

    def stiffness(self, dx):
        """Spring constant of one site ``k = 2 G dx/(1 - ν)`` [N/m] for spacing ``dx`` [m]."""
        return 2.0 * self.shear_modulus * dx / (1.0 - self.poisson)

    def viscosity_at(self, T):
        """η(T) [Pa s] of Eqs. 27-28 at temperature ``T`` [K] (array or scalar)."""
        import numpy as np
        theta = np.asarray(T, dtype=float) / self.T0
        return self.viscosity * theta * np.exp(self.activation * (1.0 / theta - 1.0))

    def with_(self, **changes):
        """A copy with some fields changed (re-validated)."""
        from dataclasses import asdict
        d = asdict(self)
        if "lambda_star" in changes:
            d["lambda_elastomer"] = d["lambda_rigid"] = None
        elif "lambda_elastomer" in changes or "lambda_rigid" in changes:
            d["lambda_star"] = None
        elif d["lambda_elastomer"] is not None:
            d["lambda_star"] = None
        d.update(changes)
        return Material(**d)


def _conductivity(name, value):
    if value is None:
        raise ParameterError(f"{name} must be given, in (0, inf]")
    v = float(value)
    if v == math.inf:
        return v
    return check_finite_positive(name, v)


def series_conductivity(lambda1, lambda2):
    """λ* of two half-spaces in series: ``1/λ* = 1/λ1 + 1/λ2`` [W/(m K)] (inf allowed)."""
    return 1.0 / (1.0 / lambda1 + 1.0 / lambda2)
