"""Material of the elastomer: Kelvin element, viscosity law and thermal conductance.

Nomenclature (Heise 2015)
-------------------------
``shear_modulus`` G [Pa]; ``viscosity`` η0 [Pa s] at the reference temperature ``T0`` [K];
``poisson`` ν; ``activation`` Ũ = U0/(k_B T0) (dimensionless); ``lambda_star`` λ* [W/(m K)],
``1/λ* = 1/λ_elastomer + 1/λ_rigid`` (Eqs. 37-41).

* Kelvin element of a site (Fig. 1): spring ``k = 2 G dx/(1 - ν)`` in parallel with a damper
  ``k τ``, ``τ = η/G`` (ν = 1/2 gives ``k = 4 G dx``).
* Viscosity law, ``viscosity_law="activation"`` (Eqs. 27-28, the paper's):
  ``η(T) = η0 (T/T0) exp[Ũ (T0/T - 1)]``; or ``viscosity_law="wlf"``: the Williams-Landel-Ferry
  shift of the master curve, ``log10 a_T = -C1 (T - T_ref)/(C2 + T - T_ref)``, with
  ``η(T) = η0 a_T(T)/a_T(T0)`` (η0 stays the viscosity at ``T0``). WLF diverges at
  ``T_ref - C2``; no temperature at or below it is accepted.
* Winkler thermal conductance of a site (Eqs. 38-41): ``2 λ* dx``, so that
  ``T_i - T0 = p_i/(2 λ* dx)`` (Eq. 42).
"""

import math
from dataclasses import dataclass

from . import paper
from .errors import ParameterError, check_finite_positive

VISCOSITY_LAWS = ("activation", "wlf")
PARTITIONS = ("series", "parallel")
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
        Conductivities [W/(m K)] of the two bodies, combined by ``partition``;
        ``lambda_rigid = inf`` (a perfectly conducting counter body) is allowed. Exclusive
        with ``lambda_star``.
    partition : {"series", "parallel"}
        How the bodies share the heat (docs: model/heat-3d). ``"series"`` (default, Eq. 37,
        the reproduction): ``1/λ* = 1/λ_elastomer + 1/λ_rigid``, the conductance of a
        passage through the contact; with only ``lambda_star`` given it is the elastomer's.
        ``"parallel"``: frictional heat is generated at the interface and leaves into both
        bodies at the interface temperature, ``λ* = λ_elastomer + λ_rigid`` (needs
        ``lambda_elastomer``; ``lambda_rigid = inf`` then means no temperature rise).
    diffusivity : float, optional
        Thermal diffusivity κ = λ/(ρ c) [m²/s] of the elastomer, > 0: the Péclet number
        ``Pe = v0 a/(2κ)`` of a contact of half-width ``a``, used by
        ``slide(..., conductance="peclet")``.
    T0 : float
        Reference (bulk) temperature [K], > 0.
    activation : float
        Ũ = U0/(k_B T0) >= 0 (default 8.67), used by the activation law.
    viscosity_law : {"activation", "wlf"}
        Temperature dependence of η (module docstring); default the paper's activation law.
    wlf_c1 : float, optional
        WLF constant C1 >= 0 (dimensionless; C1 = 0: no temperature dependence). Needed
        with ``viscosity_law="wlf"``.
    wlf_c2 : float, optional
        WLF constant C2 [K], > 0.
    T_ref : float, optional
        WLF reference temperature [K], > 0, with ``T0 > T_ref - C2`` (above the singularity).
    """

    shear_modulus: float
    viscosity: float
    poisson: float = 0.5
    lambda_star: float | None = None
    lambda_elastomer: float | None = None
    lambda_rigid: float | None = None
    T0: float = DEFAULT_T0
    activation: float = DEFAULT_ACTIVATION
    viscosity_law: str = "activation"
    wlf_c1: float | None = None
    wlf_c2: float | None = None
    T_ref: float | None = None
    partition: str = "series"
    diffusivity: float | None = None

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
            if self.partition == "parallel":
                set_(self, "lambda_star", le + lr)
            else:
                set_(self, "lambda_star", series_conductivity(le, lr))
        if self.partition not in PARTITIONS:
            raise ParameterError(f"partition must be one of {PARTITIONS}, got {self.partition!r}")
        if self.partition == "parallel" and self.lambda_elastomer is None:
            raise ParameterError("partition='parallel' needs lambda_elastomer and lambda_rigid "
                                 "(the two bodies' conductivities, in (0, inf]), not lambda_star")
        if self.diffusivity is not None:
            set_(self, "diffusivity", check_finite_positive("diffusivity", self.diffusivity))
        if self.viscosity_law not in VISCOSITY_LAWS:
            raise ParameterError(f"viscosity_law must be one of {VISCOSITY_LAWS}, "
                                 f"got {self.viscosity_law!r}")
        wlf = (self.wlf_c1, self.wlf_c2, self.T_ref)
        if self.viscosity_law == "wlf":
            if any(v is None for v in wlf):
                raise ParameterError("viscosity_law='wlf' needs wlf_c1 (>= 0), wlf_c2 [K] (> 0) "
                                     "and T_ref [K] (> 0)")
            set_(self, "wlf_c1", check_finite_positive("wlf_c1", self.wlf_c1, allow_zero=True))
            set_(self, "wlf_c2", check_finite_positive("wlf_c2", self.wlf_c2))
            set_(self, "T_ref", check_finite_positive("T_ref", self.T_ref))
            if not self.T0 > self.wlf_singularity:
                raise ParameterError(f"T0 must be above the WLF singularity T_ref - wlf_c2 = "
                                     f"{self.wlf_singularity:g} K, got T0 = {self.T0:g} K")
        elif any(v is not None for v in wlf):
            raise ParameterError("wlf_c1, wlf_c2 and T_ref need viscosity_law='wlf'")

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

    @property
    def wlf_singularity(self):
        """``T_ref - C2`` [K], where the WLF shift diverges (None for the activation law)."""
        if self.viscosity_law != "wlf":
            return None
        return self.T_ref - self.wlf_c2

    def viscosity_at(self, T):
        """η(T) [Pa s] of the viscosity law at temperature ``T`` [K] (array or scalar).

        Activation law (Eqs. 27-28): ``η0 (T/T0) exp[Ũ (T0/T - 1)]``, ``T > 0``.
        WLF: ``η0 a_T(T)/a_T(T0)`` with ``log10 a_T = -C1 (T - T_ref)/(C2 + T - T_ref)``,
        ``T > T_ref - C2``. Temperatures outside the law's range raise ParameterError.
        """
        import numpy as np
        T = np.asarray(T, dtype=float)
        if self.viscosity_law == "wlf":
            if np.any(~(T > self.wlf_singularity)):
                raise ParameterError(f"T must be above the WLF singularity T_ref - wlf_c2 = "
                                     f"{self.wlf_singularity:g} K")

            def log10_aT(temp):
                return -self.wlf_c1 * (temp - self.T_ref) / (self.wlf_c2 + temp - self.T_ref)

            return self.viscosity * 10.0 ** (log10_aT(T) - log10_aT(self.T0))
        if np.any(~(T > 0.0)):
            raise ParameterError("T must be > 0 K")
        theta = T / self.T0
        return self.viscosity * theta * np.exp(self.activation * (1.0 / theta - 1.0))

    def viscosity_law_tuple(self):
        """The law as the kernels take it (:data:`mdrflash.kernels.VL_FIELDS`):
        ``ln φ(θ) = α ln θ - p1 (θ - 1)/(θ + p2)`` with ``φ = η(θ T0)/η0``, the admissible
        ``(θ_lo, θ_hi)``, the series coefficients ``L1..L3`` of ``ln φ`` at θ = 1 and their
        scale. Activation: ``α = 1, p1 = Ũ, p2 = 0``. WLF, with ``c = C2/T0``,
        ``r = T_ref/T0``: ``α = 0, p1 = C1 ln10 c/(c + 1 - r), p2 = c - r`` (singular at
        ``θ = -p2``)."""
        from .kernels import THETA_MAX, THETA_MIN
        if self.viscosity_law == "activation":
            return activation_law_tuple(self.activation)
        c = self.wlf_c2 / self.T0
        r = self.T_ref / self.T0
        p1 = self.wlf_c1 * math.log(10.0) * c / (c + 1.0 - r)
        p2 = c - r
        q = 1.0 + p2
        L1, L2, L3 = -p1 / q, p1 / q ** 2, -p1 / q ** 3
        # temperatures within 1e-6 T0 of the singularity are not accepted
        th_lo = max(THETA_MIN, -p2 + 1e-6)
        return (0.0, p1, p2, th_lo, THETA_MAX, L1, L2, L3, max(abs(L1), abs(L2), abs(L3)))

    def law_slope(self):
        """``dφ/dθ`` at θ = 1 (``1 - Ũ`` for the activation law): the linear response of
        the viscosity factor, which the linearised full-contact estimate (Eq. 56) uses."""
        return self.viscosity_law_tuple()[5]

    def to_dict(self):
        """The constructor's arguments (``Material(**m.to_dict()) == m``): ``lambda_star`` is
        left out when it was derived from ``lambda_elastomer``/``lambda_rigid``."""
        from dataclasses import asdict
        d = asdict(self)
        if d["lambda_elastomer"] is not None:
            d["lambda_star"] = None
        return d

    def with_(self, **changes):
        """A copy with some fields changed (re-validated)."""
        d = self.to_dict()
        if "lambda_star" in changes:
            d["lambda_elastomer"] = d["lambda_rigid"] = None
        elif "lambda_elastomer" in changes or "lambda_rigid" in changes:
            d["lambda_star"] = None
        d.update(changes)
        return Material(**d)

    def contact_conductivity(self, factor=1.0):
        """Effective conductivity λ_eff [W/(m K)] of a site whose elastomer side conducts
        ``factor`` times its conductance at rest (the Péclet factor ``g >= 1`` of its contact):
        series ``1/(1/(g λ_elastomer) + 1/λ_rigid)`` (``g λ*`` when only ``lambda_star`` is
        given), parallel ``g λ_elastomer + λ_rigid``. ``factor = 1`` gives ``lambda_star``.
        Array in, array out."""
        import numpy as np
        if self.lambda_star is None:
            raise ParameterError("contact_conductivity needs a conductivity (lambda_star or "
                                 "lambda_elastomer)")
        g = np.asarray(factor, dtype=float)
        if self.lambda_elastomer is None:
            out = g * self.lambda_star
        elif self.partition == "parallel":
            out = g * self.lambda_elastomer + self.lambda_rigid
        else:
            out = 1.0 / (1.0 / (g * self.lambda_elastomer) + 1.0 / self.lambda_rigid)
        return float(out) if out.ndim == 0 else out

    def conductivity_law_tuple(self):
        """Kernel tuple ``(mode, λ*, λ_elastomer, λ_rigid)`` of :meth:`contact_conductivity`
        (mode 0: ``g λ*``, 1: parallel, 2: series; NaN for an absent conductivity), for
        :func:`mdrflash.kernels_peclet.site_couplings`."""
        nan = float("nan")
        if self.lambda_star is None:
            raise ParameterError("contact_conductivity needs a conductivity (lambda_star or "
                                 "lambda_elastomer)")
        if self.lambda_elastomer is None:
            return (0.0, float(self.lambda_star), nan, nan)
        mode = 1.0 if self.partition == "parallel" else 2.0
        return (mode, float(self.lambda_star), float(self.lambda_elastomer),
                float(self.lambda_rigid))


def activation_law_tuple(activation):
    """Kernel tuple (:meth:`Material.viscosity_law_tuple`) of the activation law with
    ``Ũ = activation``."""
    from .kernels import THETA_MAX, THETA_MIN
    U = float(activation)
    return (1.0, U, 0.0, THETA_MIN, THETA_MAX, 1.0 - U, U - 0.5, 1.0 / 3.0 - U, U)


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
