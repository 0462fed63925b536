"""The unit of work of a sweep: one point × a block of realisations (:func:`solve_chunk`).

A task generates its profiles itself from ``realisation_rng(seed, r)`` (cheap) and solves
them in one batched call of :func:`mdrflash.slide` with ``strict=False``, so per-task
overhead is paid once per chunk, not once per solve. A solve that fails is recorded with
``converged = False``, its :class:`~mdrflash.status.Status` and NaN observables, never
dropped. Any single solve can be re-run alone (:func:`run_point`) and gives the same numbers
bit for bit.

This whole file is part of :func:`mdrflash.provenance.solver_fingerprint`: what is here
decides the stored numbers (variables, dtypes, fill values, materials, solver calls).
"""

import collections
import threading
import time

import numpy as np

from .. import solver, surface
from ..material import Material
from ..status import Status
from .config import _integer

# name -> (dtype, units, long_name); the order is the dataset's variable order. Every name
# is the attribute of :class:`mdrflash.SlideResult` (an entry of
# :func:`mdrflash.solver.slide_observables`) it is read from.
VARIABLES = {
    "mu": ("f8", "1", "friction coefficient F_x/F_N (Eq. 21)"),
    "contact_fraction": ("f8", "1", "relative number of contacts N_c/N (Eq. 22)"),
    "contact_slope": ("f8", "1", "RMS slope over contact sites (Eq. 23)"),
    "indentation": ("f8", "m", "rigid shift z0 of the profile (Eq. 19)"),
    "dT_mean": ("f8", "K", "mean temperature shift (1/L) integral (T - T0) ds (paper scheme: "
                           "mean_i(T_i - T0))"),
    "dT_flash": ("f8", "K", "flash temperature shift max (T - T0) (continuum: pointwise; paper "
                            "scheme: max_i(T_i - T0))"),
    "iterations": ("i4", "1", "exact ring passes used by the solve"),
    "converged": ("?", "1", "every tolerance met (False: see status; observables may be NaN)"),
    "status": ("i1", "1", "solver status code (see flag_values, flag_meanings)"),
    "n_contact": ("i4", "1", "number of contact sites N_c"),
    "normal_force": ("f8", "N", "achieved normal force sum_i f_i"),
    "tangential_force": ("f8", "N", "tangential force F_x (Eq. 20)"),
    "force_residual": ("f8", "1", "(sum_i f_i - F_N)/F_N"),
    "energy_residual": ("f8", "1", "(F_x v0 - sum_i p_i)/(F_x v0) for the power model"),
    "residual": ("f8", "1", "thermal self-consistency: paper scheme max_i |T_i - T0 - p_i/C_i|/T0; "
                            "continuum, dissipated power: the contact parts' temperature "
                            "equations, max |theta_c - 1 - K_c Delta^2 t0 phi(theta_c)|"),
    "rms_slope": ("f8", "1", "discrete RMS slope of the profile"),
    "contact_length": ("f8", "m", "measure of the contact set (paper scheme: N_c dx)"),
    "released_power": ("f8", "W", "elastic power released at free parts (E_free)"),
    "free_jumps": ("i4", "1", "free parts that start on the lower root from a contact at the "
                              "middle root of the free equation (continuum thermal states)"),
}
#: value of a solve that raised (and of entries not computed yet), per dtype
FILL = {"f8": np.nan, "i4": -1, "i1": -1, "?": False}
_RAISED = {"status": int(Status.EXCEPTION), "converged": False}


def material_for(params):
    """The :class:`~mdrflash.Material` of one point's parameters (Λ turned into λ*)."""
    kw = dict(poisson=params["poisson"], T0=params["T0"], activation=params["activation"],
              viscosity_law=params.get("viscosity_law", "activation"),
              partition=params.get("partition", "series"), diffusivity=params.get("diffusivity"))
    for name in ("wlf_c1", "wlf_c2", "T_ref"):
        if params.get(name) is not None:
            kw[name] = params[name]
    if params.get("Lambda") is not None:
        tau0 = params["viscosity"] / params["shear_modulus"]
        kw["lambda_star"] = (params["shear_modulus"] * params["rms_height"] ** 2
                             / (params["Lambda"] * tau0 * params["T0"]))
    for name in ("lambda_star", "lambda_elastomer", "lambda_rigid"):
        if params.get(name) is not None:
            kw[name] = params[name]
    return Material(params["shear_modulus"], params["viscosity"], **kw)


def profile_of(params, r):
    """Realisation ``r`` of a point's surface [m]: a self-affine profile (``hurst``,
    ``rms_height``), or, with ``topography``, realisation ``r`` of the measured surface
    (:func:`mdrflash.topography.profile_for_realisation`: phase draws of a map's MDR
    substitute; a line scan is its own single realisation)."""
    if params.get("topography") is not None:
        from ..topography import profile_for_realisation
        return profile_for_realisation(params["topography"], n=params["n"], dx=params["dx"],
                                       seed=params["seed"], realisation=r,
                                       unit=params.get("topography_unit"),
                                       pixel_size=params.get("pixel_size"))
    return surface.self_affine_profile(params["n"], params["dx"], params["rms_height"],
                                       params["hurst"],
                                       rng=surface.realisation_rng(params["seed"], r))


#: how many realisation stacks :func:`profiles_of` keeps per process (8 MB each at the paper
#: set's 200 × 5000): every point of a sweep with the same surface solves the same
#: realisations, so a worker makes each stack once for all the points it gets
PROFILE_CACHE_SIZE = 4
# the surface parameters that decide a self-affine stack (profile_of)
_SURFACE_KEYS = ("n", "dx", "rms_height", "hurst", "seed")
_cache = collections.OrderedDict()
_cache_lock = threading.Lock()


def profiles_of(params, r0, r1):
    """The realisations r0 to r1 - 1 of a point's surface, stacked (shape ``(r1 - r0, n)``
    [m], read-only): :func:`profile_of` row by row, bit for bit.

    A self-affine stack depends only on ``n, dx, rms_height, hurst, seed`` and the range,
    not on the point's other parameters (v̄, F̄, materials, ...), so the last
    :data:`PROFILE_CACHE_SIZE` stacks are kept in this process and reused; measured
    surfaces (``topography``) are made anew each time (the file may change).
    """
    if params.get("topography") is not None:
        return np.stack([profile_of(params, r) for r in range(r0, r1)])
    key = tuple(params[k] for k in _SURFACE_KEYS) + (r0, r1)
    with _cache_lock:
        Z = _cache.get(key)
        if Z is not None:
            _cache.move_to_end(key)
            return Z
    Z = np.stack([profile_of(params, r) for r in range(r0, r1)])
    Z.setflags(write=False)
    with _cache_lock:
        _cache[key] = Z
        while len(_cache) > PROFILE_CACHE_SIZE:
            _cache.popitem(last=False)
    return Z


def solve_chunk(params, r0, r1):
    """Solve realisations ``r0 .. r1-1`` of one point (the unit of work of a sweep).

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
        failed with status ``Status.EXCEPTION`` and NaN/-1 values); ``seconds`` (wall time of
        the task [s]) and ``cpu_seconds`` (its CPU time [s]).
    """
    t, c = time.perf_counter(), time.process_time()
    mat = material_for(params)
    Z = profiles_of(params, r0, r1)
    kw = dict(vbar=params["vbar"], Fbar=params["Fbar"], isothermal=params["isothermal"],
              power=params["power"], elastic_term=params["elastic_term"], rtol=params["rtol"],
              scheme=params.get("scheme", "paper"),
              conductance=params.get("conductance", "winkler"), strict=False)
    errors = []
    try:
        table = solver.slide_observables(Z, params["dx"], mat, **kw)
        out = {name: np.asarray(table[name], dtype=dtype)
               for name, (dtype, _, _) in VARIABLES.items()}
    except ArithmeticError:
        # a solver error in one row must not lose the others: redo the chunk row by row
        # (rows are solved independently, so the numbers are the same) and record a row
        # that raises as failed, status Status.EXCEPTION
        out = {name: np.full(r1 - r0, _RAISED.get(name, FILL[dtype]), dtype=dtype)
               for name, (dtype, _, _) in VARIABLES.items()}
        for i in range(r1 - r0):
            try:
                row = solver.slide_observables(Z[i], params["dx"], mat, **kw)
            except ArithmeticError as exc:
                errors.append([r0 + i, f"{type(exc).__name__}: {exc}"])
                continue
            for name, (dtype, _, _) in VARIABLES.items():
                out[name][i] = row[name][0]
    out["errors"] = errors
    out["seconds"] = time.perf_counter() - t
    out["cpu_seconds"] = time.process_time() - c
    return out


def run_point(config, hurst=None, vbar=None, Fbar=None, realisation=0, **axes):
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
    values = dict(vbar=vbar, Fbar=Fbar, **axes)
    if hurst is not None:
        values["hurst"] = hurst
    params = config.point(**values)
    res = solve_chunk(params, r, r + 1)
    return {name: res[name][0].item() for name in VARIABLES}
