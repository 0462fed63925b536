"""Sweeps over realisations × parameters, batched through any executor, checkpointed to disk.

A sweep is the Cartesian product of parameter axes (``hurst × vbar × Fbar`` and optionally
``Lambda``, ``activation``, ``power``, ``n``, ``dx``, ``rms_height``) times ``realisations``
rough profiles per point. Every solve is the thermal (or isothermal) steady state of
:func:`mdrflash.slide` with ``strict=False``: a solve that fails is recorded with
``converged = False`` and NaN observables, never dropped.

Conventions
-----------
* **Seeds.** Realisation ``r`` of every point is drawn from
  :func:`mdrflash.surface.realisation_rng` ``(seed, r)``. The phases of realisation ``r`` are
  therefore the same at every ``hurst``, ``vbar``, ``Fbar``, ... (common random numbers): the
  curves of one realisation over an axis are smooth, and differences between points are not
  blurred by profile-to-profile noise. Any single solve can be re-run alone
  (:func:`run_point`) and gives the same numbers bit for bit.
* **Task.** One point × a contiguous block ``[r0, r1)`` of realisations (a *chunk*; by
  default all realisations of the point). A task generates its profiles itself (cheap) and
  solves them in one batched call of the compiled solver, so per-task overhead is paid once
  per chunk, not once per solve.
* **Checkpoints.** With ``out`` given, each finished chunk is written atomically (temporary
  file, fsync, ``os.replace``) to ``out + ".chunks/<sweep name>/"`` by the submitting process
  (workers need no shared file system). An interrupted sweep (Ctrl-C, kill, crash) resumes
  from there without recomputing finished chunks. The directory holds a ``manifest.json``
  with a hash of the configuration and the chunk layout: resuming with a *different*
  configuration or ``chunk_realisations`` raises
  :class:`~mdrflash.errors.ParameterError` (it never silently reuses or deletes old chunks;
  pass ``resume=False`` to discard them). The final NetCDF file is written atomically too,
  then the chunk directory is removed (unless ``keep_chunks=True``).
* **Dimensionless thermal coupling** (PHYSICS.md §5): ``Λ = G h²/(λ* τ0 T0)``; a sweep that
  gives ``Lambda`` sets ``λ* = G h²/(Λ τ0 T0)`` per point.
* Temperatures are stored in kelvin (``dT_mean``, ``dT_flash``); divide by the dataset
  attribute ``T0`` for ``ΔT/T0``.

TOML layout
-----------
Tables ``[surface]`` (``n, dx, rms_height, hurst, realisations, seed``), ``[material]``
(``shear_modulus, viscosity, poisson, lambda_star | lambda_elastomer, lambda_rigid | Lambda,
T0, activation, power, isothermal``), optional ``[solver]`` (``elastic_term, rtol``) and
``[axes]`` (any axis-capable key; ``hurst``, ``vbar``, ``Fbar`` may also stand in
``[surface]``). A value is a number, a list (an axis), or ``{logspace = [a, b, num]}``,
``{linspace = [a, b, num]}``, ``{values = [...]}``. Several sweeps: top-level tables are
defaults and each ``[[sweep]]`` entry (``name`` plus its own tables) replaces the keys it
gives (:func:`load_sweeps`, ``examples/paper_full.toml``).

Nomenclature: ``hurst`` H, ``vbar`` v̄ = v0 τ0/dx (Eq. 14), ``Fbar`` F̄ = F_N/(k h) (Eq. 51),
``rms_height`` h [m], ``dx`` site spacing [m], ``n`` number of sites, ``Lambda`` Λ,
``activation`` Ũ = U0/(k_B T0), ``power`` the site power model (PHYSICS.md §3).
"""

import concurrent.futures as cf
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import sys
import time
import tomllib
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_finite_positive
from .material import DEFAULT_ACTIVATION, DEFAULT_T0

log = logging.getLogger("mdrflash.sweep")

SCHEMA_VERSION = 1
#: Axes every sweep has (in this order), before the optional ones and ``realisation``.
MAIN_AXES = ("hurst", "vbar", "Fbar")
#: Parameters that become a dimension when given as a list (in this order).
EXTRA_AXES = ("Lambda", "activation", "power", "n", "dx", "rms_height")
#: Dataset attributes that describe one run (timings, host, reuse counters), not the numbers.
RUN_ATTRS = ("provenance", "chunks_computed", "chunks_reused", "chunk_realisations")

# table -> keys accepted there (``[axes]`` accepts every parameter that can be an axis)
_TABLES = {
    "surface": ("n", "dx", "rms_height", "hurst", "realisations", "seed", "vbar", "Fbar"),
    "material": ("shear_modulus", "viscosity", "poisson", "lambda_star", "lambda_elastomer",
                 "lambda_rigid", "Lambda", "T0", "activation", "power", "isothermal"),
    "solver": ("elastic_term", "rtol"),
    "axes": MAIN_AXES + EXTRA_AXES,
}
_ALIASES = {"h": "rms_height"}
_TOP_KEYS = ("name", "description", "sweep")
_HURST_RANGE = (-1.0, 3.0)

# name -> (dtype, units, long_name); the order is the dataset's variable order
VARIABLES = {
    "mu": ("f8", "1", "friction coefficient F_x/F_N (Eq. 21)"),
    "contact_fraction": ("f8", "1", "relative number of contacts N_c/N (Eq. 22)"),
    "contact_slope": ("f8", "1", "RMS slope over contact sites (Eq. 23)"),
    "indentation": ("f8", "m", "rigid shift z0 of the profile (Eq. 19)"),
    "dT_mean": ("f8", "K", "mean temperature shift mean_i(T_i - T0) (Eq. 55)"),
    "dT_flash": ("f8", "K", "flash temperature shift max_i(T_i - T0)"),
    "iterations": ("i4", "1", "exact ring passes used by the solve"),
    "converged": ("?", "1", "every tolerance met (False: see status; observables may be NaN)"),
    "status": ("i1", "1", "solver status code (see flag_values, flag_meanings)"),
    "n_contact": ("i4", "1", "number of contact sites N_c"),
    "normal_force": ("f8", "N", "achieved normal force sum_i f_i"),
    "tangential_force": ("f8", "N", "tangential force F_x (Eq. 20)"),
    "force_residual": ("f8", "1", "(sum_i f_i - F_N)/F_N"),
    "energy_residual": ("f8", "1", "(F_x v0 - sum_i p_i)/(F_x v0) for the power model"),
    "residual": ("f8", "1", "thermal self-consistency max_i |T_i - T0 - p_i/(2 lambda* dx)|/T0"),
    "rms_slope": ("f8", "1", "discrete RMS slope of the profile"),
}
_FILL = {"f8": np.nan, "i4": -1, "i1": -1, "?": False}
# status codes stored in ``status``: the solver's codes 0..5, and two of this module's
STATUS_MEANINGS = ("converged", "force_jump", "iteration_limit", "inconsistent_contact",
                   "no_temperature", "thermal_force_jump")
STATUS_UNKNOWN = -1     # a status text the sweep does not recognise
STATUS_EXCEPTION = -2   # the solver raised an arithmetic error for this realisation
MAX_EXCEPTIONS_LISTED = 100

_COORD_ATTRS = {
    "hurst": ("1", "Hurst exponent H"),
    "vbar": ("1", "dimensionless velocity v0 tau0/dx (Eq. 14)"),
    "Fbar": ("1", "dimensionless normal force F_N/(k h) (Eq. 51)"),
    "Lambda": ("1", "thermal coupling G h^2/(lambda* tau0 T0)"),
    "activation": ("1", "activation energy U0/(k_B T0)"),
    "power": ("", "site power model"),
    "n": ("1", "number of sites"),
    "dx": ("m", "site spacing"),
    "rms_height": ("m", "RMS height h"),
    "realisation": ("1", "realisation index r (profile from SeedSequence(seed, spawn_key=(r,)))"),
}


# ---------------------------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------------------------

def _round12(v):
    """Round to 12 significant digits so that generated grids hit decades exactly."""
    return float(f"{v:.12g}")


def _number(key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{key} must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ParameterError(f"{key} must be finite, got {v!r}")
    return v


def _integer(key, v, minimum):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) < minimum:
        raise ParameterError(f"{key} must be an integer >= {minimum}, got {v!r}")
    return int(v)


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
        vals = np.logspace(math.log10(a), math.log10(b), num) if num > 1 else np.array([a])
    else:
        vals = np.linspace(a, b, num) if num > 1 else np.array([a])
    out = [_round12(v) for v in vals]
    out[0] = a
    if num > 1:
        out[-1] = b
    return out


def _values(key, v, kind="number"):
    """A scalar stays a scalar; a list, tuple or grid table becomes a tuple (an axis)."""
    if isinstance(v, dict):
        v = _grid(key, v)
    conv = {"number": _number, "int": lambda k, x: _integer(k, x, 2), "str": _string}[kind]
    if isinstance(v, (list, tuple, np.ndarray)):
        vals = tuple(conv(f"{key}[{i}]", x) for i, x in enumerate(v))
        if not vals:
            raise ParameterError(f"{key}: an axis needs at least one value")
        if len(set(vals)) != len(vals):
            raise ParameterError(f"{key}: axis values must be distinct, got {list(vals)}")
        return vals
    return conv(key, v)


def _string(key, v):
    if not isinstance(v, str):
        raise ParameterError(f"{key} must be a string, got {v!r}")
    return v


def _axis(key, v, kind="number"):
    vals = _values(key, v, kind)
    return vals if isinstance(vals, tuple) else (vals,)


@dataclass(frozen=True)
class SweepConfig:
    """One rectangular sweep: axes × realisations, with the fixed surface and material.

    Axis-capable parameters (``hurst``, ``vbar``, ``Fbar`` always; ``Lambda``, ``activation``,
    ``power``, ``n``, ``dx``, ``rms_height`` optionally) hold a tuple of values (a dimension
    of the results) or, for the optional ones, a scalar.

    Parameters
    ----------
    hurst : tuple of float
        Hurst exponents H in [-1, 3].
    vbar : tuple of float
        Dimensionless velocities v̄ = v0 τ0/dx (Eq. 14), > 0.
    Fbar : tuple of float
        Dimensionless normal forces F̄ = F_N/(k h) (Eq. 51), > 0.
    n : int or tuple of int
        Number of sites per profile (>= 2).
    dx : float or tuple of float
        Site spacing [m].
    rms_height : float or tuple of float
        RMS height h [m] of every profile.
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
    elastic_term : {"trapezoid", "paper"}
        Elastic force term of the solver.
    rtol : float
        Relative normal-force tolerance of the solver.
    name : str
        Label of the sweep (group name in multi-sweep files); not part of the hash.
    """

    hurst: tuple
    vbar: tuple
    Fbar: tuple
    n: int | tuple
    dx: float | tuple
    rms_height: float | tuple
    realisations: int
    seed: int
    shear_modulus: float
    viscosity: float
    poisson: float = 0.5
    lambda_star: float | None = None
    lambda_elastomer: float | None = None
    lambda_rigid: float | None = None
    Lambda: float | tuple | None = None
    T0: float = DEFAULT_T0
    activation: float | tuple = DEFAULT_ACTIVATION
    power: str | tuple = "paper"
    isothermal: bool | None = None
    elastic_term: str = "trapezoid"
    rtol: float = 1e-10
    name: str = "sweep"

    def __post_init__(self):
        set_ = object.__setattr__
        for key in MAIN_AXES:
            set_(self, key, _axis(key, getattr(self, key)))
        for H in self.hurst:
            if not _HURST_RANGE[0] <= H <= _HURST_RANGE[1]:
                raise ParameterError(f"hurst must be in [-1, 3], got {H!r}")
        for key in ("vbar", "Fbar"):
            for v in getattr(self, key):
                check_finite_positive(key, v)
        set_(self, "n", _values("n", self.n, "int"))
        for key in ("dx", "rms_height", "activation"):
            set_(self, key, _values(key, getattr(self, key)))
        set_(self, "power", _values("power", self.power, "str"))
        if self.Lambda is not None:
            set_(self, "Lambda", _values("Lambda", self.Lambda))
        for key in ("dx", "rms_height", "Lambda"):
            for v in _as_tuple(getattr(self, key)):
                check_finite_positive(key, v)
        set_(self, "realisations", _integer("realisations", self.realisations, 1))
        set_(self, "seed", _integer("seed", self.seed, 0))
        for key in ("shear_modulus", "viscosity", "poisson", "T0", "rtol"):
            set_(self, key, _number(key, getattr(self, key)))
        for key in ("lambda_star", "lambda_elastomer", "lambda_rigid"):
            v = getattr(self, key)
            if v is not None:
                if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                    raise ParameterError(f"{key} must be a number, got {v!r}")
                set_(self, key, float(v))
        if self.Lambda is not None and any(getattr(self, k) is not None for k in
                                           ("lambda_star", "lambda_elastomer", "lambda_rigid")):
            raise ParameterError("give Lambda or a conductivity (lambda_star, lambda_elastomer, "
                                 "lambda_rigid), not both")
        has_conductivity = self.Lambda is not None or any(
            getattr(self, k) is not None for k in ("lambda_star", "lambda_elastomer"))
        if self.isothermal is None:
            set_(self, "isothermal", not has_conductivity)
        elif not isinstance(self.isothermal, bool):
            raise ParameterError(f"isothermal must be true or false, got {self.isothermal!r}")
        if not self.isothermal and not has_conductivity:
            raise ParameterError("isothermal = false needs lambda_star, lambda_elastomer or Lambda")
        if not isinstance(self.name, str) or not self.name or "/" in self.name:
            raise ParameterError(f"name must be a non-empty string without '/', got {self.name!r}")
        from .solver import ELASTIC_TERMS, POWER_MODELS
        for p in _as_tuple(self.power):
            if p not in POWER_MODELS:
                raise ParameterError(f"power must be one of {POWER_MODELS}, got {p!r}")
        if self.elastic_term not in ELASTIC_TERMS:
            raise ParameterError(f"elastic_term must be one of {ELASTIC_TERMS}, "
                                 f"got {self.elastic_term!r}")
        # build every distinct material once: validates G, η0, ν, T0, Ũ and conductivities
        for params in self._material_points():
            material_for(params)

    def _material_points(self):
        """One parameter dict per distinct material (the axes that change λ* or Ũ)."""
        base = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for act, lam, h in itertools.product(_as_tuple(self.activation),
                                             _as_tuple(self.Lambda) or (None,),
                                             _as_tuple(self.rms_height)):
            yield dict(base, activation=act, Lambda=lam, rms_height=h)

    # -- shape -------------------------------------------------------------------------------
    @property
    def axes(self):
        """Dimensions of one solve's parameters, in order: ``{name: tuple of values}``."""
        out = {k: getattr(self, k) for k in MAIN_AXES}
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

    def points(self):
        """Iterate over ``(index, parameters)`` of every point, in C order of :attr:`axes`.

        ``parameters`` is a flat dict of every scalar needed to solve the point (what a task
        receives).
        """
        axes = self.axes
        base = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key in ("realisations", "name"):
            base.pop(key)
        names = list(axes)
        for idx in itertools.product(*(range(len(v)) for v in axes.values())):
            p = dict(base)
            for name, i in zip(names, idx):
                p[name] = axes[name][i]
            yield idx, p

    def point(self, **values):
        """Parameters of one point: every axis must be given a value (any value, on or off
        the grid); fixed parameters come from the configuration."""
        p = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key in ("realisations", "name"):
            p.pop(key)
        for name in self.axes:
            if name not in values:
                raise ParameterError(f"give a value for the axis {name!r}")
        for name, v in values.items():
            if name not in MAIN_AXES + EXTRA_AXES:
                raise ParameterError(f"unknown parameter {name!r}; axes are "
                                     f"{', '.join(MAIN_AXES + EXTRA_AXES)}")
            v = _values(name, v, {"power": "str", "n": "int"}.get(name, "number"))
            if isinstance(v, tuple):
                raise ParameterError(f"{name} must be one value, got {list(v)}")
            p[name] = v
        return p

    # -- (de)serialisation -------------------------------------------------------------------
    def to_dict(self):
        """Nested dict in the TOML layout (``surface``, ``material``, ``solver``, ``axes``);
        every axis is written explicitly as a list under ``axes``. ``from_dict`` inverts it."""
        surface = {"realisations": self.realisations, "seed": self.seed}
        material = {"shear_modulus": self.shear_modulus, "viscosity": self.viscosity,
                    "poisson": self.poisson, "T0": self.T0, "isothermal": self.isothermal}
        axes = {k: list(v) for k, v in self.axes.items()}
        for key in ("n", "dx", "rms_height"):
            if not isinstance(getattr(self, key), tuple):
                surface[key] = getattr(self, key)
        for key in ("lambda_star", "lambda_elastomer", "lambda_rigid", "Lambda", "activation",
                    "power"):
            v = getattr(self, key)
            if v is not None and not isinstance(v, tuple):
                material[key] = v
        return {"name": self.name, "surface": surface, "material": material,
                "solver": {"elastic_term": self.elastic_term, "rtol": self.rtol}, "axes": axes}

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
        return cls.from_dict(_read_toml(path))

    def config_hash(self):
        """SHA-256 of everything that determines the numbers (``name`` excluded).

        The package version is included; the solver's code is not (checkpoints record
        :func:`mdrflash._provenance.solver_fingerprint` and are refused under another one).
        """
        from ._provenance import package_version
        d = self.to_dict()
        d.pop("name")
        blob = json.dumps({"schema": SCHEMA_VERSION, "version": package_version(), "config": d},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()


def _as_tuple(v):
    if v is None:
        return ()
    return v if isinstance(v, tuple) else (v,)


def _read_toml(path):
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"sweep configuration not found: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: invalid TOML: {exc}") from None


def _flatten(d, where):
    """``{table: {key: value}}`` -> ``{key: value}``, checking tables, keys and duplicates."""
    flat = {}
    for table, body in d.items():
        if table in ("name", "description", "sweep"):
            continue
        if table not in _TABLES:
            raise ParameterError(f"{where}unknown table [{table}]; expected one of "
                                 f"{', '.join('[' + t + ']' for t in _TABLES)}")
        if not isinstance(body, dict):
            raise ParameterError(f"{where}[{table}] must be a table")
        for key, value in body.items():
            canon = _ALIASES.get(key, key)
            if canon not in _TABLES[table]:
                raise ParameterError(f"{where}unknown key {table}.{key}; [{table}] accepts "
                                     f"{', '.join(_TABLES[table])}")
            if canon in flat:
                raise ParameterError(f"{where}{canon} is given twice ([{flat[canon][0]}] and "
                                     f"[{table}])")
            flat[canon] = (table, value)
    return flat


def sweeps_from_dict(d):
    """All sweeps of a configuration dict: one, or one per ``[[sweep]]`` entry.

    Top-level tables are defaults; each ``[[sweep]]`` entry has a ``name`` and may replace any
    key with its own ``surface``/``material``/``solver``/``axes`` tables (a key given in an
    entry replaces the default wherever the default was written).
    """
    if not isinstance(d, dict):
        raise ParameterError("a sweep configuration must be a table (dict)")
    for key, value in d.items():
        if key not in _TABLES and key not in _TOP_KEYS:
            raise ParameterError(f"unknown top-level key {key!r}")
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
        extra = set(entry) - set(_TABLES) - {"name", "description"}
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
    missing = [k for k in ("hurst", "vbar", "Fbar", "n", "dx", "rms_height", "realisations",
                           "seed", "shear_modulus", "viscosity") if k not in kw]
    if missing:
        raise ParameterError(f"{where}missing key(s): {', '.join(missing)}")
    try:
        return SweepConfig(name=name, **kw)
    except ParameterError as exc:
        raise ParameterError(f"{where}{exc}") from None


def load_sweeps(path):
    """Every sweep of a TOML file (one, or one per ``[[sweep]]`` entry), as a list."""
    return sweeps_from_dict(_read_toml(path))


def paper_sweeps(realisations=200, n=5000, *, seed=1, lambda_star=1e-6, n_grid=16,
                 n_hurst=9):
    """The paper's full set (Heise 2015, Figs. 4-8) as three sweeps.

    * ``map``: H = 0.7, ``n_grid`` v̄ in [0.01, 10] × ``n_grid`` F̄ in [0.5, 50] (log-spaced);
    * ``vbar_cut``: ``n_hurst`` H in [-1, 3] × ``n_grid`` v̄ at F̄ = 0.5 (Fig. 7 right);
    * ``Fbar_cut``: ``n_hurst`` H in [-1, 3] × ``n_grid`` F̄ at v̄ = 0.1 (Fig. 7 left).

    The material is the paper's (G = 1 MPa, η0 = 1e4 Pa s, λ* = 1e-6 W/(m K) unless given,
    T0 = 300 K, Ũ = 8.67), dx = 2 µm, h = 1 µm, thermal. The v̄ and F̄ ranges are this
    project's reading (the paper's printed ranges are garbled); the cuts' fixed values are the
    paper's. With the defaults: 544 points × 200 realisations.

    Parameters
    ----------
    realisations : int
        Profiles per point.
    n : int
        Sites per profile.
    seed : int
        Master seed.
    lambda_star : float
        λ* [W/(m K)].
    n_grid, n_hurst : int
        Grid sizes (16 and 9 in the paper set).

    Returns
    -------
    list of SweepConfig
    """
    common = dict(n=n, dx=2e-6, rms_height=1e-6, realisations=realisations, seed=seed,
                  shear_modulus=1e6, viscosity=1e4, lambda_star=lambda_star, T0=300.0,
                  activation=8.67, power="paper")
    vbar = tuple(_grid("vbar", {"logspace": [0.01, 10.0, n_grid]}))
    Fbar = tuple(_grid("Fbar", {"logspace": [0.5, 50.0, n_grid]}))
    hurst = tuple(_grid("hurst", {"linspace": [-1.0, 3.0, n_hurst]}))
    return [SweepConfig(name="map", hurst=(0.7,), vbar=vbar, Fbar=Fbar, **common),
            SweepConfig(name="vbar_cut", hurst=hurst, vbar=vbar, Fbar=(0.5,), **common),
            SweepConfig(name="Fbar_cut", hurst=hurst, vbar=(0.1,), Fbar=Fbar, **common)]


# ---------------------------------------------------------------------------------------------
# one task
# ---------------------------------------------------------------------------------------------

def material_for(params):
    """The :class:`~mdrflash.Material` of one point's parameters (Λ turned into λ*)."""
    from .material import Material
    kw = dict(poisson=params["poisson"], T0=params["T0"], activation=params["activation"])
    if params.get("Lambda") is not None:
        tau0 = params["viscosity"] / params["shear_modulus"]
        kw["lambda_star"] = (params["shear_modulus"] * params["rms_height"] ** 2
                             / (params["Lambda"] * tau0 * params["T0"]))
    for key in ("lambda_star", "lambda_elastomer", "lambda_rigid"):
        if params.get(key) is not None:
            kw[key] = params[key]
    return Material(params["shear_modulus"], params["viscosity"], **kw)


def _status_code(text):
    from . import solver
    for code, msg in getattr(solver, "_STATUS_TEXT", {}).items():
        if text.startswith(msg):
            return int(code)
    return STATUS_UNKNOWN


def solve_chunk(params, r0, r1):
    """Solve realisations ``r0 .. r1-1`` of one point (the unit of work of a sweep).

    Profiles are generated here from ``realisation_rng(seed, r)`` and solved in one batched
    call of :func:`mdrflash.slide` with ``strict=False``.

    Parameters
    ----------
    params : dict
        One point's parameters (from :meth:`SweepConfig.points` or :meth:`SweepConfig.point`).
    r0, r1 : int
        Realisation range ``[r0, r1)``.

    Returns
    -------
    dict
        One array of length ``r1 - r0`` per name in :data:`VARIABLES`; ``errors``, a list of
        ``[realisation, message]`` for solves that raised an arithmetic error (recorded as
        failed with status :data:`STATUS_EXCEPTION` and NaN/-1 values); ``seconds`` (wall
        time of the task [s]) and ``cpu_seconds`` (its CPU time [s]).
    """
    from .solver import slide
    from .surface import realisation_rng, self_affine_profile
    t, c = time.perf_counter(), time.process_time()
    mat = material_for(params)
    Z = np.stack([self_affine_profile(params["n"], params["dx"], params["rms_height"],
                                      params["hurst"], rng=realisation_rng(params["seed"], r))
                  for r in range(r0, r1)])
    kw = dict(vbar=params["vbar"], Fbar=params["Fbar"], isothermal=params["isothermal"],
              power=params["power"], elastic_term=params["elastic_term"], rtol=params["rtol"],
              strict=False)
    errors = []
    try:
        rows = slide(Z, params["dx"], mat, **kw)
    except ArithmeticError:
        # a solver error in one row must not lose the others: redo the chunk row by row
        # (rows are solved independently, so the numbers are the same) and record a row
        # that raises as failed, status STATUS_EXCEPTION
        rows = []
        for i in range(r1 - r0):
            try:
                rows.append(slide(Z[i], params["dx"], mat, **kw))
            except ArithmeticError as exc:
                rows.append(None)
                errors.append([r0 + i, f"{type(exc).__name__}: {exc}"])
    out = {}
    for name, (dtype, _, _) in VARIABLES.items():
        if name == "status":
            vals = [STATUS_EXCEPTION if r is None else _status_code(r.status) for r in rows]
        elif name == "converged":
            vals = [False if r is None else r.converged for r in rows]
        else:
            attr = "passes" if name == "iterations" else name
            vals = [_FILL[dtype] if r is None else getattr(r, attr) for r in rows]
        if dtype == "f8":
            vals = [np.nan if v is None else v for v in vals]
        out[name] = np.asarray(vals, dtype=dtype)
    out["errors"] = errors
    out["seconds"] = time.perf_counter() - t
    out["cpu_seconds"] = time.process_time() - c
    return out


def run_point(config, hurst, vbar, Fbar, realisation, **axes):
    """Re-run one solve of a sweep alone.

    Parameters
    ----------
    config : SweepConfig
        The sweep.
    hurst, vbar, Fbar : float
        Point (on or off the sweep's grid).
    realisation : int
        Realisation index (>= 0; may exceed the sweep's count).
    **axes
        Values of the sweep's extra axes (``Lambda=...``, ``activation=...``, ...).

    Returns
    -------
    dict
        ``{variable: value}`` for every name in :data:`VARIABLES`, bit-identical to the same
        entry of the sweep's dataset.
    """
    r = _integer("realisation", realisation, 0)
    params = config.point(hurst=hurst, vbar=vbar, Fbar=Fbar, **axes)
    res = solve_chunk(params, r, r + 1)
    return {name: res[name][0].item() for name in VARIABLES}


# ---------------------------------------------------------------------------------------------
# execution
# ---------------------------------------------------------------------------------------------

def _chunk_size(config, chunk_realisations):
    if chunk_realisations is None:
        return config.realisations
    c = _integer("chunk_realisations", chunk_realisations, 1)
    return min(c, config.realisations)


@dataclass
class _Job:
    config: object
    chunk: int
    hash: str
    chunk_dir: str | None
    arrays: dict
    tasks: list            # (task id, point index, params, r0, r1)
    done: set
    computed: int = 0
    reused: int = 0
    solves_computed: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    errors: list = dataclasses.field(default_factory=list)


def _fsync_dir(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _atomic_replace(path, write_to):
    """Write ``path`` atomically: ``write_to(tmp_path)``, fsync, ``os.replace``, fsync the
    directory; the temporary file is removed if anything fails or is interrupted."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        write_to(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise
    _fsync_dir(os.path.dirname(os.path.abspath(path)))


def _atomic_write(path, writer, binary=True):
    """Write via ``writer(fileobj)`` with :func:`_atomic_replace`."""
    def write_to(tmp):
        with open(tmp, "wb" if binary else "w") as fh:
            writer(fh)
    _atomic_replace(path, write_to)


def _chunk_path(job, tid):
    _, p, _, r0, _ = job.tasks[tid]
    return os.path.join(job.chunk_dir, f"p{p:06d}-r{r0:06d}.npz")


def _prepare_chunks(job, resume):
    """Create or check the manifest; load finished chunks into the job's arrays."""
    from ._provenance import git_commit, package_version, solver_fingerprint
    d = job.chunk_dir
    manifest = os.path.join(d, "manifest.json")
    if not resume and os.path.isdir(d):
        shutil.rmtree(d)
    os.makedirs(d, exist_ok=True)
    for f in os.listdir(d):
        if ".tmp" in f:  # left by an interrupted write; never a finished chunk
            os.remove(os.path.join(d, f))
    if os.path.exists(manifest):
        with open(manifest) as fh:
            old = json.load(fh)
        if old.get("config_hash") != job.hash:
            raise ParameterError(
                f"checkpoint directory {d} was written for a different sweep configuration or "
                f"chunk layout (hash {str(old.get('config_hash'))[:12]} != {job.hash[:12]}); "
                "remove it or restart with resume=False (--restart) to discard it")
        if old.get("solver_fingerprint") != solver_fingerprint():
            raise ParameterError(
                f"checkpoint directory {d} was computed by other solver code (commit "
                f"{old.get('git_commit')}, solver fingerprint "
                f"{str(old.get('solver_fingerprint'))[:12]}; now {git_commit()}, "
                f"{solver_fingerprint()[:12]}): resuming would mix numbers of two solvers; "
                "restart with resume=False (--restart) to discard it")
        if old.get("git_commit") != git_commit():
            log.info("%s: resuming checkpoints written by commit %s with commit %s (same "
                     "solver code)", job.config.name, old.get("git_commit"), git_commit())
    else:
        body = {"config_hash": job.hash, "config": job.config.to_dict(),
                "chunk_realisations": job.chunk, "n_tasks": len(job.tasks),
                "version": package_version(), "git_commit": git_commit(),
                "solver_fingerprint": solver_fingerprint()}
        _atomic_write(manifest, lambda fh: json.dump(body, fh, indent=1), binary=False)
    for tid in range(len(job.tasks)):
        path = _chunk_path(job, tid)
        if not os.path.exists(path):
            continue
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if meta.get("config_hash") != job.hash or meta.get("task") != tid:
                raise ParameterError(f"checkpoint {path} does not belong to this sweep "
                                     "(config hash or task differs); remove the directory")
            _store(job, tid, dict({name: z[name] for name in VARIABLES},
                                  errors=meta.get("errors", [])))
        job.done.add(tid)
        job.reused += 1


def _store(job, tid, res):
    _, p, params, r0, r1 = job.tasks[tid]
    idx = np.unravel_index(p, job.config.shape[:-1])
    for name in VARIABLES:
        job.arrays[name][idx + (slice(r0, r1),)] = res[name]
    for r, message in res.get("errors", ()):
        job.errors.append({"point": {k: params[k] for k in job.config.axes},
                           "realisation": int(r), "error": message})


def _save_chunk(job, tid, res):
    meta = json.dumps({"config_hash": job.hash, "task": tid, "point": job.tasks[tid][1],
                       "r0": job.tasks[tid][3], "r1": job.tasks[tid][4],
                       "seconds": res["seconds"], "errors": res.get("errors", [])})
    arrays = {name: res[name] for name in VARIABLES}
    _atomic_write(_chunk_path(job, tid), lambda fh: np.savez(fh, meta=np.array(meta), **arrays))


def _make_job(config, chunk_realisations, out_chunks):
    chunk = _chunk_size(config, chunk_realisations)
    # checkpoints are keyed by the configuration *and* the chunk layout
    h = hashlib.sha256(f"{config.config_hash()}/chunk={chunk}".encode()).hexdigest()
    arrays = {name: np.full(config.shape, _FILL[dt], dtype=dt)
              for name, (dt, _, _) in VARIABLES.items()}
    tasks = []
    flat = 0
    for p, (_, params) in enumerate(config.points()):
        for r0 in range(0, config.realisations, chunk):
            tasks.append((flat, p, params, r0, min(r0 + chunk, config.realisations)))
            flat += 1
    d = None if out_chunks is None else os.path.join(out_chunks, config.name)
    return _Job(config, chunk, h, d, arrays, tasks, set())


class _Executor:
    """The executor to submit to, and what to shut down afterwards."""

    def __init__(self, executor, workers, scheduler, n_tasks):
        self.owned = []
        self.label = "serial"
        self.executor = None
        if executor is not None and scheduler is not None:
            raise ParameterError("give executor or scheduler, not both")
        if executor is not None:
            if hasattr(executor, "get_executor") and not isinstance(executor, cf.Executor):
                executor = executor.get_executor(pure=False)  # a distributed.Client
            if not isinstance(executor, cf.Executor):
                raise ParameterError("executor must be a concurrent.futures.Executor "
                                     "(or a dask.distributed Client)")
            self.executor = executor
            self.label = type(executor).__name__
        elif scheduler is not None:
            self._dask(scheduler, workers)
        elif workers is not None and _integer("workers", workers, 1) > 1:
            import multiprocessing as mp
            # "forkserver": workers are forked from a clean single-threaded server process.
            # Plain fork would copy the parent's threads' locks (tqdm's monitor thread, a
            # dask client, numba's threading layer once initialised) and can deadlock;
            # "spawn" works too but starts slower. The numba kernels use cache=True, so every
            # worker loads them from __pycache__ (~0.5 s) instead of recompiling.
            nw = min(workers, max(n_tasks, 1))
            pool = cf.ProcessPoolExecutor(nw, mp_context=mp.get_context("forkserver"),
                                          initializer=_watch_parent,
                                          initargs=(os.getpid(),))
            self.executor = pool
            self.owned.append(lambda interrupted: _shutdown_pool(pool, interrupted))
            self.label = f"process pool ({nw} workers, forkserver)"

    def _dask(self, scheduler, workers):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ParameterError("--scheduler needs dask.distributed; install it with "
                                 "pip install 'mdrflash[dask]'") from None
        if scheduler == "local":
            nw = os.cpu_count() if workers is None else _integer("workers", workers, 1)
            cluster = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            self.owned.append(lambda interrupted: cluster.close())
            client = Client(cluster)
            self.label = f"dask LocalCluster ({nw} workers)"
        else:
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise ParameterError(f"cannot connect to the dask scheduler {scheduler}: "
                                     f"{exc}") from None
            self.label = f"dask scheduler {scheduler}"
        self.owned.insert(0, lambda interrupted: client.close())
        self.executor = client.get_executor(pure=False)

    def close(self, interrupted=False):
        for fn in self.owned:
            try:
                fn(interrupted)
            except Exception as exc:  # closing must not hide the sweep's own outcome
                log.warning("closing the executor: %s", exc)


def _watch_parent(parent_pid, interval=0.5):
    """Pool-worker initializer: exit when the submitting process ``parent_pid`` is gone.

    A pool worker blocks on its task queue and would outlive a submitting process killed
    with SIGKILL: the queue's pipe never reports EOF, and the forkserver (the worker's actual
    parent) stays alive as long as its children do. A daemon thread polls ``parent_pid``.
    """
    import threading

    def gone():
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        try:  # a killed parent may linger as a zombie until its own parent reaps it
            with open(f"/proc/{parent_pid}/stat") as fh:
                return fh.read().rsplit(")", 1)[1].split()[0] in "ZX"
        except (OSError, IndexError):
            return False

    def watch():
        while not gone():
            time.sleep(interval)
        os._exit(1)

    threading.Thread(target=watch, name="mdrflash-parent-watch", daemon=True).start()


def _shutdown_pool(pool, interrupted):
    """Shut down a process pool this module started; on an interrupt, do not wait for the
    running tasks: terminate the pool's worker processes (their results are not needed)."""
    if not interrupted:
        pool.shutdown(wait=True, cancel_futures=True)
        return
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(5)


def _progress_bar(progress, total, initial, desc):
    from tqdm.auto import tqdm
    disable = {True: None, False: True, "always": False}.get(progress)
    if disable is None and progress is not True:
        raise ParameterError(f"progress must be True, False or 'always', got {progress!r}")
    return tqdm(total=total, initial=initial, unit="solve", desc=desc, file=sys.stderr,
                disable=disable, smoothing=0.05, dynamic_ncols=True)


def _execute(jobs, ex, bar):
    """Run every pending task of every job, storing (and checkpointing) each result."""
    pending = [(job, tid) for job in jobs for tid in range(len(job.tasks)) if tid not in job.done]

    def finish(job, tid, res):
        _store(job, tid, res)
        if job.chunk_dir is not None:
            _save_chunk(job, tid, res)
        job.done.add(tid)
        job.computed += 1
        job.seconds += res["seconds"]
        job.cpu_seconds += res.get("cpu_seconds", 0.0)
        _, _, _, r0, r1 = job.tasks[tid]
        job.solves_computed += r1 - r0
        bar.update(r1 - r0)

    if ex.executor is None:
        for job, tid in pending:
            _, _, params, r0, r1 = job.tasks[tid]
            finish(job, tid, solve_chunk(params, r0, r1))
        return
    futures = {}
    try:
        for job, tid in pending:
            _, _, params, r0, r1 = job.tasks[tid]
            futures[ex.executor.submit(solve_chunk, params, r0, r1)] = (job, tid)
        for fut in cf.as_completed(futures):
            job, tid = futures.pop(fut)
            finish(job, tid, fut.result())
    finally:
        for fut in futures:
            fut.cancel()


def _dataset(job, wall, executor_label, run_solves):
    import xarray as xr
    from ._provenance import provenance, solver_fingerprint
    config = job.config
    coords = {}
    for name, vals in config.axes.items():
        units, long_name = _COORD_ATTRS[name]
        arr = np.array(vals, dtype=str if name == "power" else
                       (np.int64 if name == "n" else np.float64))
        coords[name] = (name, arr, {"units": units, "long_name": long_name})
    units, long_name = _COORD_ATTRS["realisation"]
    coords["realisation"] = ("realisation", np.arange(config.realisations, dtype=np.int32),
                             {"units": units, "long_name": long_name})
    data = {}
    for name, (_, units, long_name) in VARIABLES.items():
        attrs = {"units": units, "long_name": long_name}
        if name == "status":
            attrs["flag_values"] = np.arange(STATUS_EXCEPTION, len(STATUS_MEANINGS),
                                             dtype=np.int8)
            attrs["flag_meanings"] = " ".join(("exception", "unrecognised") + STATUS_MEANINGS)
        data[name] = (config.dims, job.arrays[name], attrs)
    ds = xr.Dataset(data, coords=coords)
    n_bad = int((~job.arrays["converged"]).sum())
    lam, Lam = set(), set()
    for p in config._material_points():
        mat = material_for(p)
        if mat.thermal:
            lam.add(mat.lambda_star)
            Lam.add(mat.shear_modulus * p["rms_height"] ** 2
                    / (mat.lambda_star * mat.relaxation_time * mat.T0))
    cfg = config.to_dict()
    ds.attrs = {
        "title": f"mdrflash sweep {config.name!r}",
        "sweep_name": config.name,
        "config": json.dumps(cfg, sort_keys=True),
        "config_hash": config.config_hash(),
        "solver_fingerprint": solver_fingerprint(),
        "T0": config.T0,
        "seed": config.seed,
        "seed_scheme": "realisation r: numpy default_rng(SeedSequence(seed, spawn_key=(r,))); "
                       "the same r gives the same phases at every point (common random numbers)",
        "thermal": int(config.thermal),
        "isothermal": int(config.isothermal),
        "lambda_star": json.dumps(sorted(lam)),
        "Lambda": json.dumps(sorted(Lam)),
        "n_solves": config.n_solves,
        "n_nonconverged": n_bad,
        "n_exceptions": len(job.errors),
        "exceptions": json.dumps(sorted(job.errors, key=lambda e: json.dumps(e))
                                 [:MAX_EXCEPTIONS_LISTED]),
        "chunk_realisations": job.chunk,
        "chunks_computed": job.computed,
        "chunks_reused": job.reused,
        "provenance": json.dumps(provenance(
            {"config": cfg, "executor": executor_label},
            # wall_s and solves_per_s are of the whole run (every sweep of a multi-sweep run);
            # compute_s / compute_cpu_s: summed wall / CPU time of this sweep's tasks
            {"wall_s": wall, "compute_s": job.seconds, "compute_cpu_s": job.cpu_seconds,
             "solves_computed": job.solves_computed, "run_solves_computed": run_solves,
             "solves_per_s": run_solves / wall if wall > 0 else None})),
    }
    return ds


def _write_netcdf(datasets, out, grouped):
    """Write ``{name: Dataset}`` to ``out`` atomically (groups when ``grouped``)."""
    import xarray as xr

    def write_to(tmp):
        if grouped:
            from ._provenance import provenance
            root = xr.Dataset(attrs={"title": "mdrflash sweeps", "groups": json.dumps(list(datasets)),
                                     "provenance": json.dumps(provenance({"groups": list(datasets)}))})
            root.to_netcdf(tmp, engine="h5netcdf", mode="w")
            for name, ds in datasets.items():
                ds.to_netcdf(tmp, engine="h5netcdf", mode="a", group=name)
        else:
            (ds,) = datasets.values()
            ds.to_netcdf(tmp, engine="h5netcdf", mode="w")

    _atomic_replace(out, write_to)


def run_sweeps(configs, out=None, *, executor=None, workers=None, scheduler=None,
               chunk_realisations=None, progress=True, resume=True, keep_chunks=False):
    """Run several sweeps through one executor; with ``out``, one NetCDF file, one group each.

    Parameters are those of :func:`run_sweep`; every sweep's tasks are submitted together, so
    the workers stay busy across sweeps. Returns ``{name: Dataset}``.
    """
    configs = list(configs)
    if not configs or not all(isinstance(c, SweepConfig) for c in configs):
        raise ParameterError("configs must be a non-empty list of SweepConfig")
    names = [c.name for c in configs]
    if len(set(names)) != len(names):
        raise ParameterError(f"sweep names must be distinct, got {names}")
    return _run(configs, out, executor, workers, scheduler, chunk_realisations, progress,
                resume, keep_chunks, grouped=True)


def run_sweep(config, out=None, *, executor=None, workers=None, scheduler=None,
              chunk_realisations=None, progress=True, resume=True, keep_chunks=False):
    """Run a sweep: every point × realisation, batched, checkpointed, as an xarray Dataset.

    Parameters
    ----------
    config : SweepConfig
        The sweep.
    out : str or path, optional
        NetCDF file to write (atomically). Chunks are checkpointed in ``out + ".chunks/"``.
        None: in memory, no checkpoints.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Where to run the tasks; not shut down here.
    workers : int, optional
        Local process pool size (``None`` or 1: serial, in this process); with
        ``scheduler="local"`` the number of Dask workers (default ``os.cpu_count()``).
    scheduler : str, optional
        ``"local"`` (start a Dask LocalCluster) or the address of a Dask scheduler.
    chunk_realisations : int, optional
        Realisations per task (default: all realisations of a point in one task).
    progress : bool or "always"
        Progress bar (solves/s and ETA) on stderr: True shows it when stderr is a terminal,
        "always" forces it, False hides it.
    resume : bool
        Reuse finished chunks of an interrupted run of the same configuration (default).
        False discards existing checkpoints first.
    keep_chunks : bool
        Keep the chunk directory after the final file is written.

    Returns
    -------
    xarray.Dataset
        Dims ``hurst, vbar, Fbar, [extra axes,] realisation``; variables of
        :data:`VARIABLES` with ``units`` and ``long_name``; attrs with the configuration
        (JSON), its hash, provenance (JSON), ``T0``, ``chunks_computed``, ``chunks_reused``.

    Raises
    ------
    ParameterError
        Bad arguments, or checkpoints of a different configuration in ``out + ".chunks"``.
    """
    if not isinstance(config, SweepConfig):
        raise ParameterError("config must be a SweepConfig")
    return _run([config], out, executor, workers, scheduler, chunk_realisations, progress,
                resume, keep_chunks, grouped=False)[config.name]


def _run(configs, out, executor, workers, scheduler, chunk_realisations, progress, resume,
         keep_chunks, grouped):
    t0 = time.perf_counter()
    out = None if out is None else os.fspath(out)
    chunks_root = None if out is None else out + ".chunks"
    if out is not None:
        parent = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(parent):
            raise ParameterError(f"output directory does not exist: {parent}")
    jobs = [_make_job(c, chunk_realisations, chunks_root) for c in configs]
    if chunks_root is not None:
        for job in jobs:
            _prepare_chunks(job, resume)
    n_tasks = sum(len(j.tasks) - len(j.done) for j in jobs)
    total = sum(j.config.n_solves for j in jobs)
    reused = sum(j.tasks[t][4] - j.tasks[t][3] for j in jobs for t in j.done)
    for job in jobs:
        log.info("%s: %d points x %d realisations = %d solves in %d chunks; %d reused from "
                 "checkpoints", job.config.name, job.config.n_points, job.config.realisations,
                 job.config.n_solves, len(job.tasks), job.reused)
    bar = _progress_bar(progress, total, reused, "sweep" if len(jobs) > 1 else jobs[0].config.name)
    try:
        ex = _Executor(executor, workers, scheduler, n_tasks)
    except BaseException:
        bar.close()
        raise
    interrupted = True
    try:
        _execute(jobs, ex, bar)
        interrupted = False
    finally:
        bar.close()
        ex.close(interrupted)
    wall = time.perf_counter() - t0
    run_solves = sum(job.solves_computed for job in jobs)
    datasets = {job.config.name: _dataset(job, wall, ex.label, run_solves) for job in jobs}
    if out is not None:
        _write_netcdf(datasets, out, grouped)
        if not keep_chunks:
            for job in jobs:
                shutil.rmtree(job.chunk_dir, ignore_errors=True)
            try:
                os.rmdir(chunks_root)
            except OSError:
                pass
    for job in jobs:
        if job.errors:
            log.warning("%s: %d solves raised an arithmetic error and are recorded as failed "
                        "(status %d; dataset attribute 'exceptions')", job.config.name,
                        len(job.errors), STATUS_EXCEPTION)
        n_bad = int((~job.arrays["converged"]).sum())
        log.info("%s: %d chunks computed, %d reused; %d of %d solves not converged; %.1f s",
                 job.config.name, job.computed, job.reused, n_bad, job.config.n_solves, wall)
    return datasets


# ---------------------------------------------------------------------------------------------
# reading back
# ---------------------------------------------------------------------------------------------

def result_groups(path):
    """Names of the sweep groups of a results file (empty for a single-sweep file)."""
    import h5netcdf
    try:
        with h5netcdf.File(os.fspath(path), "r") as f:
            return list(f.groups)
    except FileNotFoundError:
        raise ParameterError(f"results file not found: {path}") from None
    except OSError as exc:
        raise ParameterError(f"cannot read {path}: {exc}") from None


def open_results(path, group=None):
    """Load a results file (or one group of a multi-sweep file) fully into memory."""
    import xarray as xr
    if not os.path.exists(path):
        raise ParameterError(f"results file not found: {path}")
    try:
        return xr.load_dataset(os.fspath(path), engine="h5netcdf", group=group)
    except OSError as exc:
        raise ParameterError(f"cannot read {path} (group {group}): {exc}") from None


def strip_run_attrs(ds):
    """A copy of ``ds`` without the attributes that describe one run (:data:`RUN_ATTRS`):
    what is left is identical for any two runs of the same configuration."""
    out = ds.copy()
    out.attrs = {k: v for k, v in ds.attrs.items() if k not in RUN_ATTRS}
    return out
