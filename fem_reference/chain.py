"""The FEM on the contacts a chain state actually has (PHYSICS.md §9).

For each chosen contact of a state (``mdrflash.conduction.chain_contacts``: centre, half-width
``a``, symmetrised heat line density ``q1`` from its sites' powers) the disk of radius ``a`` is
heated by the MDR image ``q3(r)`` of ``q1`` and solved at ``Pe = v0 a/(2κ)`` (axisymmetric at
Pe = 0, 3D otherwise; ``bc="radial-flux"`` of :func:`fem_reference.solve.disk`, exact load).
Three disk temperatures per contact, each ``{"mean_dT", "max_dT"}`` [K]:

``fem``
    The field solution: the true temperature of the half-space (conductivity ``λ*``) for that
    heat.
``winkler``
    The chain's Winkler temperatures ``T1`` mapped to the disk by ``T3`` (exact at Pe = 0).
``peclet_aware``
    The same for the Péclet-aware chain. Until ``slide(..., conductance="peclet")`` exists
    this is the *fixed-heat* estimate ``T3/g`` with the shipped factor
    :func:`mdrflash.conduction.peclet_conductance_factor` of the contact's own heat
    (``method`` says which; ``factors`` lists the candidates).

Conventions: the contact frame of the FEM has the material streaming along +x; the heat is
symmetrised, so the chain's own direction (material moving towards -x) does not enter. The
FEM body has the conductivity ``λ*`` of the state's material (``λ_elastomer`` when the counter
body is a perfect conductor, the paper's case).

Saved states: :func:`load_state` reads a state file with ``mdrflash.load_state`` when the
installed mdrflash has it; otherwise (provisional, until ``mdrflash slide --save`` exists) a
file written by :func:`save_provisional_state`.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from fem_reference import solve
from fem_reference.provenance import provenance

__all__ = [
    "PROVISIONAL_FORMAT",
    "load_state",
    "save_provisional_state",
    "parse_contacts",
    "contact_fem",
    "state_crosscheck",
]

#: contacts with a smaller Pe are solved at rest (axisymmetric): the conductance changes by
#: ``2 Pe/π``, far below the mesh error
PECLET_AT_REST = 1e-9
#: format tag of the provisional state files (checked on load)
PROVISIONAL_FORMAT = "mdrflash-state-provisional-1"
_ARRAYS = ("profile", "w", "f", "contact", "p", "T", "tau", "contact_part")


def _material_dict(material) -> dict:
    from dataclasses import asdict

    return {k: v for k, v in asdict(material).items()}


def save_provisional_state(state, path) -> Path:
    """Write a state (attributes as :class:`mdrflash.conduction.ProvisionalState`) to ``.npz``.

    Provisional stand-in for ``mdrflash slide --save``; read back by :func:`load_state`.

    Parameters
    ----------
    state : object
        The state.
    path : str or Path
        Output file (``.npz``).

    Returns
    -------
    Path
    """
    import mdrflash

    path = Path(path)
    arrays = {}
    for name in _ARRAYS:
        v = getattr(state, name, None)
        if v is not None:
            arrays[name] = np.asarray(v)
    meta = {"format": PROVISIONAL_FORMAT, "version": mdrflash.__version__,
            "dx": state.dx, "velocity": state.velocity, "scheme": state.scheme,
            "power": state.power, "isothermal": bool(state.isothermal),
            "material": _material_dict(state.material), "normal_force": state.normal_force,
            "indentation": state.indentation, "inputs": dict(state.inputs),
            "provenance": provenance({"kind": "provisional chain state"})}
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta, default=float)), **arrays)
    return path


def load_state(path):
    """Read a saved chain state.

    Uses ``mdrflash.load_state`` when the installed mdrflash provides it; otherwise reads a
    provisional file of :func:`save_provisional_state` (checked: format tag and the mdrflash
    version that wrote it).

    Raises
    ------
    ValueError
        Missing or unreadable file, another format or version.
    """
    import mdrflash

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"state file not found: {str(path)!r}")
    loader = getattr(mdrflash, "load_state", None)
    if loader is not None:
        return loader(path)
    from mdrflash.conduction import ProvisionalState

    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k: data[k] for k in data.files if k != "meta"}
    except (OSError, ValueError, KeyError) as exc:
        raise ValueError(f"not a mdrflash state file: {str(path)!r} ({exc})") from None
    if meta.get("format") != PROVISIONAL_FORMAT:
        raise ValueError(f"state file {str(path)!r} has format {meta.get('format')!r}, expected {PROVISIONAL_FORMAT!r}")
    if meta.get("version") != mdrflash.__version__:
        raise ValueError(f"state file {str(path)!r} was written by mdrflash {meta.get('version')!r}; "
                         f"this is {mdrflash.__version__!r}: re-create it")
    return ProvisionalState(
        profile=arrays["profile"], dx=float(meta["dx"]), velocity=float(meta["velocity"]),
        scheme=meta["scheme"], power=meta["power"], isothermal=bool(meta["isothermal"]),
        material=mdrflash.Material(**meta["material"]), w=arrays["w"], f=arrays["f"],
        contact=arrays["contact"].astype(bool), p=arrays["p"], T=arrays.get("T"), tau=arrays["tau"],
        contact_part=arrays.get("contact_part"), normal_force=float(meta["normal_force"]),
        indentation=float(meta["indentation"]), inputs=dict(meta["inputs"]))


def parse_contacts(spec: str) -> tuple[str, int | None]:
    """``"all"`` or ``"hottest:N"`` (``N >= 1``) -> ``("all", None)`` / ``("hottest", N)``."""
    if spec == "all":
        return "all", None
    if isinstance(spec, str) and spec.startswith("hottest:"):
        try:
            n = int(spec.split(":", 1)[1])
        except ValueError:
            n = 0
        if n >= 1:
            return "hottest", n
    raise ValueError(f"contacts must be 'all' or 'hottest:N' with N >= 1, got {spec!r}")


def contact_fem(contact, peclet: float, conductivity: float, **options):
    """FEM of one contact's disk heated by its MDR flux ``q3`` at ``Pe`` (a :class:`DiskResult`).

    Parameters
    ----------
    contact : mdrflash.conduction.Contact
        The contact (``heat`` is its symmetrised ``q1``, ``half_width`` its radius).
    peclet : float
        ``Pe`` in ``[0, solve.PECLET_MAX]``.
    conductivity : float
        ``λ`` of the body [W/(m K)].
    **options
        Passed to :func:`fem_reference.solve.disk` (``refine``, ``base_cells``, ``method``, ...).
    """
    return solve.disk("radial-flux", peclet=peclet, radial_flux=contact.heat, radius=contact.half_width,
                      conductivity=conductivity, **options)


def _disk_dict(mean, mx, **extra):
    return {"mean_dT": float(mean), "max_dT": float(mx), **extra}


def state_crosscheck(state, diffusivity: float, contacts: str = "hottest:3", vtu_dir=None, **fem_options) -> dict:
    """FEM, Winkler and Péclet-aware disk temperatures of a state's contacts (PHYSICS.md §9).

    Parameters
    ----------
    state : object
        A chain state (:func:`load_state` or :func:`mdrflash.conduction.provisional_state`).
    diffusivity : float
        Elastomer thermal diffusivity κ [m²/s], finite and > 0.
    contacts : str
        ``"hottest:N"`` (the N contacts with the largest chain temperature rise) or ``"all"``.
    vtu_dir : str or Path, optional
        Write each contact's FEM field to ``<vtu_dir>/contact_<k>.vtu``.
    **fem_options
        Passed to :func:`fem_reference.solve.disk`.

    Returns
    -------
    dict
        ``{"contacts": [...], "heat_outside_contacts_fraction", "total_heat", "contact_heat",
        "diffusivity", "conductivity", "velocity", ...provenance}``; per contact ``index,
        centre, half_width, peclet, heat_flow, trailing_heat, heat_asymmetry, fem, winkler,
        peclet_aware, factors`` (``fem`` is None with ``fem_skipped`` when Pe exceeds
        ``PECLET_MAX``); in 3D also ``fem_corrected``: the FEM times ``T3/FEM(0)`` of the same
        mesh at rest (removes the mesh error shared with Pe = 0, large for the maximum when it
        sits on a cusp of ``T3``), with that rest error.
    """
    from mdrflash import conduction

    start = time.perf_counter()
    try:
        kappa = float(diffusivity)
    except (TypeError, ValueError):
        raise ValueError(f"diffusivity must be a finite number > 0 [m^2/s], got {diffusivity!r}") from None
    if not (math.isfinite(kappa) and kappa > 0):
        raise ValueError(f"diffusivity must be a finite number > 0 [m^2/s], got {diffusivity!r}")
    mode, number = parse_contacts(contacts)
    heat = conduction.chain_contacts(state)  # raises when there is no contact
    chosen = heat.contacts if mode == "all" else heat.hottest(number)
    lam = float(state.material.lambda_star)
    v0 = float(state.velocity)
    rows = []
    files = []
    for k, ct in enumerate(chosen):
        pe = ct.peclet(v0, kappa)
        row = {"index": heat.contacts.index(ct), "centre": ct.centre, "half_width": ct.half_width,
               "peclet": pe, "heat_flow": ct.heat_flow, "trailing_heat": ct.trailing_heat,
               "heat_asymmetry": ct.heat_asymmetry, "temperature_asymmetry": ct.temperature_asymmetry,
               "sites": int(ct.sites.size), "chain_max_dT": ct.chain_max_dT, "full_ring": ct.full_ring}
        w = ct.winkler_disk()
        row["winkler"] = _disk_dict(w["mean_dT"], w["max_dT"])
        if pe <= conduction.PECLET_MAX:
            g = float(conduction.peclet_conductance_factor(pe, profile=ct.heat))
            row["peclet_aware"] = _disk_dict(w["mean_dT"] / g, w["max_dT"] / g, factor=g,
                                             method=conduction.PECLET_AWARE_METHOD)
            row["factors"] = {"shape_aware_mean": g,
                              "uniform_flux_mean": float(conduction.peclet_conductance_factor(pe)),
                              "g_iso": float(conduction.disk_conductance_ratio(pe))}
        else:
            row["peclet_aware"] = None
        if pe <= solve.PECLET_MAX:
            r = contact_fem(ct, pe if pe >= PECLET_AT_REST else 0.0, lam, **fem_options)
            row["fem"] = _disk_dict(r.mean_temperature, r.max_temperature, method=r.method, dofs=r.dofs,
                                    seconds=r.seconds, heat_flow=r.heat_flow)
            if r.method == "3d":  # the same mesh at rest: its error against T3 is shared by every Pe
                r0 = contact_fem(ct, 0.0, lam, method="3d", mu_first=solve.boundary_layer_first_step(pe),
                                 **fem_options)
                row["fem_corrected"] = _disk_dict(r.mean_temperature * w["mean_dT"] / r0.mean_temperature,
                                                  r.max_temperature * w["max_dT"] / r0.max_temperature,
                                                  rest_mean_error=r0.mean_temperature / w["mean_dT"] - 1,
                                                  rest_max_error=r0.max_temperature / w["max_dT"] - 1)
            if vtu_dir is not None:
                from fem_reference.export import write_vtu

                files.append(str(write_vtu(r, Path(vtu_dir) / f"contact_{k}.vtu", mirror=r.method == "3d")))
        else:
            row["fem"] = None
            row["fem_skipped"] = f"Pe = {pe:.4g} exceeds the FEM's PECLET_MAX = {solve.PECLET_MAX:g}"
        rows.append(row)
    params = {"diffusivity": kappa, "contacts": contacts, "fem_options": {k: v for k, v in fem_options.items()}}
    out = {"contacts": rows, "heat_outside_contacts_fraction": heat.heat_outside_contacts_fraction,
           "total_heat": heat.total_heat, "contact_heat": heat.contact_heat, "n_contacts": len(heat.contacts),
           "diffusivity": kappa, "conductivity": lam, "velocity": v0, "scheme": heat.scheme,
           "files": files, **provenance(params)}
    out["seconds"] = time.perf_counter() - start
    out["timings"] = {"total": out["seconds"]}
    return out


def peclet_factor_study(contacts, peclets, conductivity: float, **fem_options) -> list:
    """FEM disk temperatures of contacts over Pe, against which candidate factors ``g`` are measured.

    For each contact: the Winkler ``T3`` (mean, max), the 3D FEM at Pe = 0 on the same mesh
    as the moving solves (its deviation from ``T3`` is the mesh error shared by all Pe), and
    for each Pe the 3D FEM mean and max, raw and *corrected* (times ``T3/FEM(0)``; the meshes
    are the same for Pe <= ``solve.BOUNDARY_LAYER_PECLET``, above it the rest solve lacks the
    boundary-layer subdivision), plus the
    exact shape-aware mean ratio ``T̄(0)/T̄(Pe)`` of the contact's own flux
    (:meth:`mdrflash.conduction.StepProfile.moving_disk_mean`).

    Parameters
    ----------
    contacts : sequence of mdrflash.conduction.Contact
    peclets : sequence of float
        Pe values in ``(0, PECLET_MAX]``.
    conductivity : float
        ``λ`` [W/(m K)] (the ratios do not depend on it).
    **fem_options
        Passed to :func:`fem_reference.solve.disk` (3D).

    Returns
    -------
    list of dict
        One row per (contact, Pe).
    """
    rows = []
    for k, ct in enumerate(contacts):
        w = ct.winkler_disk()
        base = contact_fem(ct, 0.0, conductivity, method="3d", **fem_options)
        t3_mean = ct.heat.moving_disk_mean(0.0, conductivity)
        for pe in peclets:
            r = contact_fem(ct, float(pe), conductivity, **fem_options)
            shape = t3_mean / ct.heat.moving_disk_mean(float(pe), conductivity)
            rows.append({
                "contact": k, "sites": int(ct.sites.size), "half_width": ct.half_width, "peclet": float(pe),
                "heat_asymmetry": ct.heat_asymmetry, "t3_mean": w["mean_dT"], "t3_max": w["max_dT"],
                "fem0_mean": base.mean_temperature, "fem0_max": base.max_temperature,
                "fem_mean": r.mean_temperature, "fem_max": r.max_temperature,
                "fem_mean_corrected": r.mean_temperature * w["mean_dT"] / base.mean_temperature,
                "fem_max_corrected": r.max_temperature * w["max_dT"] / base.max_temperature,
                "shape_mean_ratio": shape, "dofs": r.dofs, "seconds": r.seconds})
        solve.clear_cache()
    return rows
