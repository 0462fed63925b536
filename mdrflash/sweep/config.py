"""Sweep configuration: :class:`SweepConfig`, its TOML layout, and the grids.

A sweep is the Cartesian product of parameter axes (``hurst × vbar × Fbar`` and optionally
``Lambda``, ``activation``, ``power``, ``scheme``, ``n``, ``dx``, ``rms_height``) times
``realisations``
rough profiles per point.

TOML layout
-----------
Tables ``[surface]`` (``n, dx, rms_height, hurst, realisations, seed``), ``[material]``
(``shear_modulus, viscosity, poisson, lambda_star | lambda_elastomer, lambda_rigid | Lambda,
T0, activation, power, isothermal, viscosity_law, wlf_c1, wlf_c2, T_ref, partition,
diffusivity``), optional ``[solver]`` (``scheme, conductance, elastic_term, rtol``) and
``[axes]`` (any axis-capable key; ``hurst``, ``vbar``, ``Fbar`` may also stand in
``[surface]``). A value is a number, a list (an axis), or ``{logspace = [a, b, num]}``,
``{linspace = [a, b, num]}``, ``{values = [...]}``. Several sweeps: top-level tables are
defaults and each ``[[sweep]]`` entry (``name`` plus its own tables) replaces the keys it
gives (:func:`load_sweeps`, ``examples/paper_full.toml``).

The key table
-------------
Every key is one field of :class:`SweepConfig`, declared with :func:`key`: its TOML table,
its kind (number, integer, string, ...), whether it is always an axis, may be one or is
never one, its default, its range check, and (for an axis) the units and long name of the
NetCDF coordinate. Parsing, validation, ``to_dict`` (and so the configuration hash), the
dataset's coordinates and the TOML error messages all read that table. Adding a key is one
field here (e.g. ``scheme: str = key("solver", "str", default="paper", choices=SCHEMES)``,
or ``[surface] topography``), plus its use in the unit of work (:mod:`.task`: passing it to
:func:`mdrflash.slide` or :func:`.task.material_for`). Rules between keys (``Lambda`` or a
conductivity, the default of ``isothermal``) are in :meth:`SweepConfig.__post_init__`.

Nomenclature: ``hurst`` H, ``vbar`` v̄ = v0 τ0/dx (Eq. 14), ``Fbar`` F̄ = F_N/(k h) (Eq. 51),
``rms_height`` h [m], ``dx`` site spacing [m], ``n`` number of sites, ``Lambda`` Λ =
G h²/(λ* τ0 T0) (:doc:`/model/groups`), ``activation`` Ũ = U0/(k_B T0), ``power`` the site power
model (:doc:`/model/temperature`).
"""

import dataclasses
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_finite_positive
from ..material import DEFAULT_ACTIVATION, DEFAULT_T0, PARTITIONS, VISCOSITY_LAWS
from ..solver import CONDUCTANCES, ELASTIC_TERMS, POWER_MODELS, SCHEMES

SCHEMA_VERSION = 1
HURST_RANGE = (-1.0, 3.0)
_REQUIRED = dataclasses.MISSING
_TOP_KEYS = ("name", "description", "sweep")


# ---------------------------------------------------------------------------------------------
# values and grids
# ---------------------------------------------------------------------------------------------

def _round12(v):
    """Round to 12 significant digits so that generated grids hit decades exactly."""
    return float(f"{v:.12g}")


def log_grid(lo, hi, num):
    """``num`` log-spaced values from ``lo`` to ``hi`` > 0 (12 significant digits, exact
    ends), as a tuple."""
    if num == 1:
        return (float(lo),)
    vals = [_round12(v) for v in np.logspace(math.log10(lo), math.log10(hi), num)]
    vals[0], vals[-1] = float(lo), float(hi)
    return tuple(vals)


def lin_grid(lo, hi, num):
    """``num`` equally spaced values from ``lo`` to ``hi`` (12 significant digits, exact
    ends), as a tuple."""
    if num == 1:
        return (float(lo),)
    vals = [_round12(v) for v in np.linspace(lo, hi, num)]
    vals[0], vals[-1] = float(lo), float(hi)
    return tuple(vals)


def _number(key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{key} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ParameterError(f"{key} must be finite, got {v!r}")
    return v


def _number_or_inf(key, v):
    """A number that may be +inf (a perfectly conducting body)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{key} must be a number, got {v!r}")
    return float(v)


def _integer(key, v, minimum):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) < minimum:
        raise ParameterError(f"{key} must be an integer >= {minimum}, got {v!r}")
    return int(v)


def _string(key, v):
    if not isinstance(v, str):
        raise ParameterError(f"{key} must be a string, got {v!r}")
    return v


def _grid(key, spec):
    """``{logspace = [a, b, num]}``, ``{linspace = [a, b, num]}`` or ``{values = [...]}``."""
    if len(spec) != 1 or next(iter(spec)) not in ("logspace", "linspace", "values"):
        raise ParameterError(f"{key}: a table value must be {{logspace = [a, b, num]}}, "
                             f"{{linspace = [a, b, num]}} or {{values = [...]}}, got {spec!r}")
    kind, arg = next(iter(spec.items()))
    if kind == "values":
        return arg
    if not isinstance(arg, (list, tuple)) or len(arg) != 3:
        raise ParameterError(f"{key}: {kind} needs [start, stop, num], got {arg!r}")
    a, b = _number(f"{key}.{kind}[0]", arg[0]), _number(f"{key}.{kind}[1]", arg[1])
    num = _integer(f"{key}.{kind}[2]", arg[2], 1)
    if kind == "logspace":
        if a <= 0 or b <= 0:
            raise ParameterError(f"{key}: logspace bounds must be > 0, got {a!r}, {b!r}")
        return list(log_grid(a, b, num))
    return list(lin_grid(a, b, num))


def _convert(spec, key, v):
    """One value of the key described by ``spec`` (a :class:`KeySpec`), checked for its kind."""
    if spec.kind == "int":
        return _integer(key, v, spec.minimum)
    return {"number": _number, "str": _string, "number_or_inf": _number_or_inf}[spec.kind](key, v)


def _values(spec, key, v):
    """A scalar stays a scalar; a list, tuple or grid table becomes a tuple (an axis)."""
    if isinstance(v, dict):
        v = _grid(key, v)
    if isinstance(v, (list, tuple, np.ndarray)):
        vals = tuple(_convert(spec, f"{key}[{i}]", x) for i, x in enumerate(v))
        if not vals:
            raise ParameterError(f"{key}: an axis needs at least one value")
        if len(set(vals)) != len(vals):
            raise ParameterError(f"{key}: axis values must be distinct, got {list(vals)}")
        return vals
    return _convert(spec, key, v)


# ---------------------------------------------------------------------------------------------
# the key table
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class KeySpec:
    """How one configuration key is read, checked, written and shown.

    Attributes
    ----------
    table : str
        TOML table of the key (``surface``, ``material``, ``solver``).
    kind : str
        ``number`` (finite float), ``number_or_inf``, ``int``, ``str`` or ``bool``.
    axis : {"main", "extra", None}
        ``main``: always an axis (a scalar becomes a one-value axis); ``extra``: a list makes
        it an axis; None: one value only.
    nullable : bool
        None is allowed (key absent).
    minimum : int
        Smallest value of an ``int`` key.
    check : callable, optional
        ``check(name, value)`` for every value; raises :class:`ParameterError`.
    choices : tuple, optional
        Allowed values.
    units, long_name : str
        Of the NetCDF coordinate when the key is an axis.
    """

    table: str
    kind: str = "number"
    axis: str | None = None
    nullable: bool = False
    minimum: int = 0
    check: object = None
    choices: tuple | None = None
    units: str = "1"
    long_name: str = ""


def key(table, kind="number", *, default=_REQUIRED, **spec):
    """A :class:`SweepConfig` field declared by its :class:`KeySpec` (``spec``)."""
    nullable = default is None
    meta = {"key": KeySpec(table, kind, nullable=nullable, **spec)}
    if default is _REQUIRED:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _positive(name, v):
    check_finite_positive(name, v)


def _hurst(name, v):
    if not HURST_RANGE[0] <= v <= HURST_RANGE[1]:
        raise ParameterError(f"hurst must be in [-1, 3], got {v!r}")


@dataclass(frozen=True, kw_only=True)
class SweepConfig:
    """One rectangular sweep: axes × realisations, with the fixed surface and material.

    Axis-capable parameters (``hurst``, ``vbar``, ``Fbar`` always; ``Lambda``, ``activation``,
    ``power``, ``n``, ``dx``, ``rms_height`` optionally) hold a tuple of values (a dimension
    of the results) or, for the optional ones, a scalar. Every field is declared with
    :func:`key` (the module's key table).

    Parameters
    ----------
    hurst : tuple of float
        Hurst exponents H in [-1, 3] (synthetic surfaces; absent with ``topography``).
    vbar : tuple of float
        Dimensionless velocities v̄ = v0 τ0/dx (Eq. 14), > 0.
    Fbar : tuple of float
        Dimensionless normal forces F̄ = F_N/(k h) (Eq. 51), > 0.
    n : int or tuple of int
        Number of sites per profile (>= 2).
    dx : float or tuple of float
        Site spacing [m].
    rms_height : float or tuple of float
        RMS height h [m] of every profile (synthetic surfaces).
    topography : str, optional
        A measured surface instead of ``hurst``/``rms_height``: a file
        :func:`mdrflash.read_profile` reads (relative paths: to the TOML file's folder). A
        2-D map gives its MDR substitute profile (realisations are phase draws,
        :func:`mdrflash.topography.profile_for_realisation`); a line scan is its own single
        realisation (``realisations = 1``, ``n`` its length at ``dx``). The file's SHA-256
        is part of :meth:`config_hash`.
    topography_unit : str, optional
        Length unit of a file that states none (e.g. ``"um"``).
    pixel_size : float, optional
        Sample spacing of a file that states none, in its unit.
    realisations : int
        Profiles per point (>= 1), indices ``0..realisations-1``.
    seed : int
        Master seed (>= 0); realisation ``r`` uses ``realisation_rng(seed, r)``.
    shear_modulus : float
        G [Pa].
    viscosity : float
        η0 [Pa s] at ``T0``.
    poisson : float
        ν (default 0.5).
    lambda_star : float, optional
        Effective thermal conductivity λ* [W/(m K)]. Exclusive with ``Lambda`` and with
        ``lambda_elastomer``/``lambda_rigid``.
    lambda_elastomer, lambda_rigid : float, optional
        Conductivities [W/(m K)] in series (Material).
    Lambda : float or tuple of float, optional
        Thermal coupling Λ = G h²/(λ* τ0 T0) (dimensionless, > 0); sets λ* per point.
    T0 : float
        Reference temperature [K].
    activation : float or tuple of float
        Ũ = U0/(k_B T0) (default 8.67).
    power : str or tuple of str
        Site power model, ``"paper"`` or ``"dissipated"``.
    isothermal : bool, optional
        Viscosity fixed at η0. Default: True without a conductivity, False with one.
        ``isothermal=True`` with a conductivity still evaluates temperatures.
    viscosity_law : {"activation", "wlf"}
        Temperature dependence of η (:class:`mdrflash.Material`); ``"wlf"`` needs ``wlf_c1``,
        ``wlf_c2`` [K] and ``T_ref`` [K].
    partition : {"series", "parallel"}
        How the two bodies share the heat (:class:`mdrflash.Material`).
    diffusivity : float, optional
        Elastomer diffusivity κ [m²/s] (needed by ``conductance = "peclet"``).
    conductance : {"winkler", "peclet"}
        Heat removal of the sites (:func:`mdrflash.slide`).
    scheme : str or tuple of str
        Discretisation, ``"paper"`` or ``"continuum"`` (:func:`mdrflash.slide`); a list makes
        it an axis.
    elastic_term : {"trapezoid", "paper"}
        Elastic force term of the solver.
    rtol : float
        Relative normal-force tolerance of the solver.
    name : str
        Label of the sweep (group name in multi-sweep files); not part of the hash.
    """

    hurst: tuple | None = key("surface", axis="main", default=None, check=_hurst,
                              long_name="Hurst exponent H")
    vbar: tuple = key("surface", axis="main", check=_positive,
                      long_name="dimensionless velocity v0 tau0/dx (Eq. 14)")
    Fbar: tuple = key("surface", axis="main", check=_positive,
                      long_name="dimensionless normal force F_N/(k h) (Eq. 51)")
    n: int | tuple = key("surface", "int", axis="extra", minimum=2, long_name="number of sites")
    dx: float | tuple = key("surface", axis="extra", check=_positive, units="m",
                            long_name="site spacing")
    rms_height: float | tuple | None = key("surface", axis="extra", default=None,
                                           check=_positive, units="m",
                                           long_name="RMS height h")
    topography: str | None = key("surface", "str", default=None)
    topography_unit: str | None = key("surface", "str", default=None)
    pixel_size: float | None = key("surface", default=None, check=_positive)
    realisations: int = key("surface", "int", minimum=1)
    seed: int = key("surface", "int", minimum=0)
    shear_modulus: float = key("material")
    viscosity: float = key("material")
    poisson: float = key("material", default=0.5)
    lambda_star: float | None = key("material", "number_or_inf", default=None)
    lambda_elastomer: float | None = key("material", "number_or_inf", default=None)
    lambda_rigid: float | None = key("material", "number_or_inf", default=None)
    Lambda: float | tuple | None = key("material", axis="extra", default=None, check=_positive,
                                       long_name="thermal coupling G h^2/(lambda* tau0 T0)")
    T0: float = key("material", default=DEFAULT_T0)
    activation: float | tuple = key("material", axis="extra", default=DEFAULT_ACTIVATION,
                                    long_name="activation energy U0/(k_B T0)")
    power: str | tuple = key("material", "str", axis="extra", default="paper",
                             choices=POWER_MODELS, units="", long_name="site power model")
    isothermal: bool | None = key("material", "bool", default=None)
    viscosity_law: str = key("material", "str", default="activation", choices=VISCOSITY_LAWS)
    wlf_c1: float | None = key("material", default=None)
    wlf_c2: float | None = key("material", default=None)
    T_ref: float | None = key("material", default=None)
    partition: str = key("material", "str", default="series", choices=PARTITIONS)
    diffusivity: float | None = key("material", default=None, check=_positive)
    conductance: str = key("solver", "str", default="winkler", choices=CONDUCTANCES)
    scheme: str | tuple = key("solver", "str", axis="extra", default="paper", choices=SCHEMES,
                              units="", long_name="discretisation scheme (paper: sites decide "
                              "contact; continuum: exact between sites)")
    elastic_term: str = key("solver", "str", default="trapezoid", choices=ELASTIC_TERMS)
    rtol: float = key("solver", default=1e-10)
    name: str = "sweep"

    def __post_init__(self):
        set_ = object.__setattr__
        for f in KEYS:
            spec = f.metadata["key"]
            v = getattr(self, f.name)
            if v is None and spec.nullable:
                continue
            if spec.kind == "bool":
                if not isinstance(v, bool):
                    raise ParameterError(f"{f.name} must be true or false, got {v!r}")
                continue
            v = _values(spec, f.name, v) if spec.axis else _convert(spec, f.name, v)
            if spec.axis == "main" and not isinstance(v, tuple):
                v = (v,)
            for x in _as_tuple(v):
                if spec.check is not None:
                    spec.check(f.name, x)
                if spec.choices is not None and x not in spec.choices:
                    raise ParameterError(f"{f.name} must be one of {spec.choices}, got {x!r}")
            set_(self, f.name, v)
        if self.topography is None:
            if self.hurst is None or self.rms_height is None:
                raise ParameterError("give hurst and rms_height (a synthetic surface) or "
                                     "topography = \"FILE\" (a measured one)")
            if self.topography_unit is not None or self.pixel_size is not None:
                raise ParameterError("topography_unit and pixel_size go with topography")
        else:
            if self.hurst is not None or self.rms_height is not None:
                raise ParameterError("topography replaces hurst and rms_height (the measured "
                                     "surface sets its spectrum and RMS height): give one")
            if self.Lambda is not None:
                raise ParameterError("with topography give lambda_star (Lambda needs an RMS "
                                     "height set by the configuration)")
            import os
            if not os.path.isfile(self.topography):
                raise ParameterError(f"topography file not found: {self.topography}")
        if self.conductance == "peclet" and self.diffusivity is None:
            raise ParameterError("conductance = \"peclet\" needs the elastomer's diffusivity "
                                 "([material] diffusivity [m^2/s], > 0)")
        conductivities = ("lambda_star", "lambda_elastomer", "lambda_rigid")
        if self.Lambda is not None and any(getattr(self, k) is not None for k in conductivities):
            raise ParameterError("give Lambda or a conductivity (lambda_star, lambda_elastomer, "
                                 "lambda_rigid), not both")
        has_conductivity = self.Lambda is not None or any(
            getattr(self, k) is not None for k in ("lambda_star", "lambda_elastomer"))
        if self.isothermal is None:
            set_(self, "isothermal", not has_conductivity)
        if not self.isothermal and not has_conductivity:
            raise ParameterError("isothermal = false needs lambda_star, lambda_elastomer or Lambda")
        if not isinstance(self.name, str) or not self.name or "/" in self.name:
            raise ParameterError(f"name must be a non-empty string without '/', got {self.name!r}")
        # build every distinct material once: validates G, η0, ν, T0, Ũ and conductivities
        from .task import material_for
        for params in self._material_points():
            material_for(params)

    def _material_points(self):
        """One parameter dict per distinct material (the axes that change λ* or Ũ)."""
        base = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for act, lam, h in itertools.product(_as_tuple(self.activation),
                                             _as_tuple(self.Lambda) or (None,),
                                             _as_tuple(self.rms_height) or (None,)):
            yield dict(base, activation=act, Lambda=lam, rms_height=h)

    # -- shape -------------------------------------------------------------------------------
    @property
    def axes(self):
        """Dimensions of one solve's parameters, in order: ``{name: tuple of values}``."""
        out = {k: getattr(self, k) for k in MAIN_AXES if getattr(self, k) is not None}
        for k in EXTRA_AXES:
            v = getattr(self, k)
            if isinstance(v, tuple):
                out[k] = v
        return out

    @property
    def dims(self):
        """Dimension names of the result variables (the axes, then ``realisation``)."""
        return tuple(self.axes) + ("realisation",)

    @property
    def shape(self):
        """Shape of the result variables."""
        return tuple(len(v) for v in self.axes.values()) + (self.realisations,)

    @property
    def n_points(self):
        """Number of parameter points (product of the axis lengths)."""
        return int(np.prod([len(v) for v in self.axes.values()]))

    @property
    def n_solves(self):
        """Number of solves, ``n_points × realisations``."""
        return self.n_points * self.realisations

    @property
    def thermal(self):
        """True when temperatures are computed (a conductivity or Λ is given)."""
        return self.Lambda is not None or self.lambda_star is not None or \
            self.lambda_elastomer is not None

    def _fixed(self):
        p = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for k in ("realisations", "name"):
            p.pop(k)
        return p

    def points(self):
        """Iterate over ``(index, parameters)`` of every point, in C order of :attr:`axes`.

        ``parameters`` is a flat dict of every scalar needed to solve the point (what a task
        receives).
        """
        axes = self.axes
        base = self._fixed()
        names = list(axes)
        for idx in itertools.product(*(range(len(v)) for v in axes.values())):
            p = dict(base)
            for name, i in zip(names, idx):
                p[name] = axes[name][i]
            yield idx, p

    def point(self, **values):
        """Parameters of one point: every axis must be given a value (any value, on or off
        the grid); fixed parameters come from the configuration."""
        p = self._fixed()
        for name in self.axes:
            if name not in values:
                raise ParameterError(f"give a value for the axis {name!r}")
        for name, v in values.items():
            if name not in MAIN_AXES + EXTRA_AXES:
                raise ParameterError(f"unknown parameter {name!r}; axes are "
                                     f"{', '.join(MAIN_AXES + EXTRA_AXES)}")
            v = _values(SPECS[name], name, v)
            if isinstance(v, tuple):
                raise ParameterError(f"{name} must be one value, got {list(v)}")
            p[name] = v
        return p

    # -- (de)serialisation -------------------------------------------------------------------
    def to_dict(self):
        """Nested dict in the TOML layout (``surface``, ``material``, ``solver``, ``axes``);
        every axis is written explicitly as a list under ``axes``, absent keys are left out.
        ``from_dict`` inverts it."""
        out = {"name": self.name, "surface": {}, "material": {}, "solver": {}, "axes": {}}
        for name, v in self.axes.items():
            out["axes"][name] = list(v)
        for f in KEYS:
            v = getattr(self, f.name)
            if v is not None and not isinstance(v, tuple):
                out[f.metadata["key"].table][f.name] = v
        return out

    @classmethod
    def from_dict(cls, d):
        """Build from a nested dict in the TOML layout (module docstring, "TOML layout").

        Raises :class:`ParameterError` for unknown tables or keys, a key given twice, or a
        dict holding several ``[[sweep]]`` entries (use :func:`sweeps_from_dict`).
        """
        sweeps = sweeps_from_dict(d)
        if len(sweeps) != 1:
            raise ParameterError(f"the configuration holds {len(sweeps)} sweeps "
                                 f"({', '.join(s.name for s in sweeps)}); use load_sweeps")
        return sweeps[0]

    @classmethod
    def from_toml(cls, path):
        """Read a TOML sweep file holding one sweep (see :func:`load_sweeps` for several)."""
        return cls.from_dict(read_toml(path))

    def config_hash(self):
        """SHA-256 of everything that determines the numbers (``name`` excluded).

        The package version is included; the solver's code is not (checkpoints record
        :func:`mdrflash.provenance.solver_fingerprint` and are refused under another one).
        """
        from ..provenance import package_version
        d = self.to_dict()
        d.pop("name")
        if self.topography is not None:  # the measured surface itself, not only its path
            from ..topography import file_sha256
            d["surface"]["topography_sha256"] = file_sha256(self.topography)
        blob = json.dumps({"schema": SCHEMA_VERSION, "version": package_version(), "config": d},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()


#: the declared keys (fields of :class:`SweepConfig` with a :class:`KeySpec`), in order
KEYS = tuple(f for f in dataclasses.fields(SweepConfig) if "key" in f.metadata)
#: ``{key: KeySpec}``
SPECS = {f.name: f.metadata["key"] for f in KEYS}
#: axes every sweep has (in this order), before the optional ones and ``realisation``
MAIN_AXES = tuple(k for k, s in SPECS.items() if s.axis == "main")
#: parameters that become a dimension when given as a list (in this order)
EXTRA_AXES = tuple(k for k, s in SPECS.items() if s.axis == "extra")
#: TOML table -> keys accepted there (``[axes]`` accepts every axis-capable key)
TABLES = {t: tuple(k for k, s in SPECS.items() if s.table == t)
          for t in ("surface", "material", "solver")}
TABLES["axes"] = MAIN_AXES + EXTRA_AXES
_REQUIRED_KEYS = tuple(f.name for f in KEYS if f.default is _REQUIRED)


def _as_tuple(v):
    if v is None:
        return ()
    return v if isinstance(v, tuple) else (v,)


# ---------------------------------------------------------------------------------------------
# TOML
# ---------------------------------------------------------------------------------------------

def read_toml(path):
    """The dict of a TOML file; :class:`ParameterError` if missing or invalid. A relative
    ``topography`` path is taken relative to the TOML file's folder."""
    import os
    try:
        with open(path, "rb") as fh:
            d = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"sweep configuration not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: invalid TOML: {exc}") from None
    base = os.path.dirname(os.path.abspath(path))
    for table in [d] + [e for e in d.get("sweep", []) if isinstance(e, dict)]:
        surf = table.get("surface")
        if isinstance(surf, dict) and isinstance(surf.get("topography"), str) \
                and not os.path.isabs(surf["topography"]):
            surf["topography"] = os.path.join(base, surf["topography"])
    return d


def is_multi(d):
    """True when a configuration dict holds ``[[sweep]]`` entries."""
    return "sweep" in d


def _flatten(d, where):
    """``{table: {key: value}}`` -> ``{key: value}``, checking tables, keys and duplicates."""
    flat = {}
    for table, body in d.items():
        if table in _TOP_KEYS:
            continue
        if table not in TABLES:
            raise ParameterError(f"{where}unknown table [{table}]; expected one of "
                                 f"{', '.join('[' + t + ']' for t in TABLES)}")
        if not isinstance(body, dict):
            raise ParameterError(f"{where}[{table}] must be a table")
        for name, value in body.items():
            if name not in TABLES[table]:
                raise ParameterError(f"{where}unknown key {table}.{name}; [{table}] accepts "
                                     f"{', '.join(TABLES[table])}")
            if name in flat:
                raise ParameterError(f"{where}{name} is given twice ([{flat[name][0]}] and "
                                     f"[{table}])")
            flat[name] = (table, value)
    return flat


def sweeps_from_dict(d):
    """All sweeps of a configuration dict: one, or one per ``[[sweep]]`` entry.

    Top-level tables are defaults; each ``[[sweep]]`` entry has a ``name`` and may replace any
    key with its own ``surface``/``material``/``solver``/``axes`` tables (a key given in an
    entry replaces the default wherever the default was written).
    """
    if not isinstance(d, dict):
        raise ParameterError("a sweep configuration must be a table (dict)")
    for name in d:
        if name not in TABLES and name not in _TOP_KEYS:
            raise ParameterError(f"unknown top-level key {name!r}")
    base = _flatten(d, "")
    entries = d.get("sweep")
    if entries is None:
        return [_build(base, d.get("name", "sweep"), "")]
    if not isinstance(entries, list) or not entries:
        raise ParameterError("[[sweep]] must be a non-empty array of tables")
    out = []
    for i, entry in enumerate(entries):
        where = f"sweep[{i}]: "
        if not isinstance(entry, dict) or "name" not in entry:
            raise ParameterError(f"{where}every [[sweep]] entry needs a name")
        extra = set(entry) - set(TABLES) - {"name", "description"}
        if extra:
            raise ParameterError(f"{where}unknown key(s) {sorted(extra)}")
        flat = dict(base)
        flat.update(_flatten(entry, where))
        out.append(_build(flat, entry["name"], where))
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        raise ParameterError(f"[[sweep]] names must be distinct, got {names}")
    return out


def _build(flat, name, where):
    kw = {k: v for k, (_, v) in flat.items()}
    missing = [k for k in _REQUIRED_KEYS if k not in kw]
    if missing:
        raise ParameterError(f"{where}missing key(s): {', '.join(missing)}")
    try:
        return SweepConfig(name=name, **kw)
    except ParameterError as exc:
        raise ParameterError(f"{where}{exc}") from None


def load_sweeps(path):
    """Every sweep of a TOML file (one, or one per ``[[sweep]]`` entry), as a list."""
    return sweeps_from_dict(read_toml(path))
