"""The FEM on the contacts a chain state actually has (:doc:`/model/heat-3d`).

For each chosen contact of a state (``mdrflash.conduction.chain_contacts``: centre, half-width
``a``, symmetrised heat line density ``q1`` from its sites' powers) the disk of radius ``a`` is
heated by the MDR image ``q3(r)`` of ``q1`` and solved at ``Pe = v0 a/(2κ)`` (axisymmetric at
Pe = 0, 3D otherwise; ``bc="radial-flux"`` of :func:`fem_reference.solve.disk`, exact load).
Per contact, each ``{"mean_dT", "max_dT"}`` [K] of the disk:

``fem``
    The field solution for the state's heat: the true temperature of the half-space for that
    heat.
``winkler``
    The Winkler chain's temperatures ``T1 = T - T0`` mapped to the disk by ``T3`` (exact at
    Pe = 0).
``peclet_aware``
    The same for the Péclet-aware chain, ``slide(..., conductance="peclet")`` solved from the
    state's own inputs with ``Material.diffusivity = κ`` (a real re-solve, self-consistent with
    its contact extents); its ``max_dT`` is the chain's *peak*, the moving disk's maximum of the
    re-solved contact's own heat (``Contact.moving_peak``: the peak factor in place of the mean
    factor), with ``max_dT_mean_factor`` (the ``T3`` maximum of its site temperatures, one mean
    factor per contact) and ``peak_factor`` beside it; plus ``factor``, the re-solved ``peclet_factor`` of the contact
    (the mean over its sites, each of which carries it, see :func:`_factor`),
    ``signed_factor``, the shape-aware factor of the contact's signed heat with every segment
    at that factor, and ``factor_rule``, ``"signed"`` or ``"abs(q1)"`` (where the paper power
    makes the heat change sign so much that the chain takes the factor of ``|q1|``;
    ``heat_net_over_abs`` is ``∫q1/∫|q1|`` of the symmetrised heat).
``peclet_fixed_heat``
    A second, clearly labelled estimate: the state's ``T3`` divided by the shape-aware factor
    of the state's own heat (no re-solve: the heat is kept fixed).

Which chain is re-solved: a Winkler state (``conductance="winkler"``, the usual case) is the
``winkler`` chain itself and is re-solved with ``conductance="peclet"``; a Péclet-aware state
saved with the same κ is the ``peclet_aware`` chain and is re-solved with
``conductance="winkler"``; otherwise both are re-solved. A re-solve uses ``strict=False``: its
status is recorded (``chains``); a re-solve that failed (or did not converge, except for a
flagged force-jump state within 5 % of its target force, :func:`mdrflash.usable`, reported
with ``converged: false`` and its ``status``) reports ``converged: false`` and no
temperatures (``mean_dT = max_dT = None``). The state's own numbers are always reported.

Matching the re-solved contacts to the state's: a contact of the re-solved chain belongs to a
contact of the state when their extents ``[c - a, c + a]`` overlap on the ring (overlap longer
than 1e-9 dx). ``match`` says how: ``"self"`` (the chain is the state), ``"same"`` (one
contact with the same extents), ``"changed"`` (one contact, other extents), ``"split"``
(several re-solved contacts overlap the state's contact), ``"merged"`` (the re-solved contact
also overlaps another contact of the state), ``"vanished"`` (none). The reported numbers are
those of the overlapping contact with the largest overlap (``parts`` lists all of them, each
with its centre, half-width, Pe, heat, factor and disk temperatures); with ``"merged"`` they
belong to the merged contact's larger disk.

The FEM maximum at Pe > 0 (``fem_corrected["max_dT"]``) comes from a 3D mesh made for the
moving peak (:func:`peak_fem`): graded towards its circle for a peak inside the disk, finer and
ungraded for a peak at the rim (``max_mesh`` says which); the rest-corrected maximum of the
default mesh is kept as ``max_dT_rest_corrected``.

Like with like: each chain entry also holds the FEM of that chain's *own* contact heat
(``fem``; the numbers of the state's FEM when the heat is the same to 1e-9, as in an
isothermal state, where the conductance does not change the powers), and
``fem_over_chain = {"mean", "max"}``, the FEM over the chain's disk temperatures, from the
corrected FEM where there is one.

The FEM body: a single half-space of the state's conductivity ``λ*`` (with
``partition="series"`` and a finite ``lambda_rigid`` this is the single body of the harmonic
mean: the series law has no 3D analogue for heat generated at the interface); with
``partition="parallel"`` the two-body :func:`fem_reference.solve.interface_heat` (elastomer
``lambda_elastomer`` streaming at Pe, counter body ``lambda_rigid`` at rest, heat generated at
their common disk). ``fem_model`` names the one used.

Conventions: the contact frame of the FEM has the material streaming along +x; the heat is
symmetrised, so the chain's own direction (material moving towards -x) does not enter. The
heat of free sites (the material just behind a contact, ``trailing_heat``) is not put on any
disk: it is released by the relaxing elastomer on its free surface; each state reports the
fraction of its heat that is outside contacts.

Saved states: :func:`load_state` is :func:`mdrflash.load_state` (files of
``mdrflash slide ... --save`` / ``SlideResult.save``); a :func:`mdrflash.slide` result can be
passed directly as well.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from fem_reference import solve
from fem_reference.provenance import provenance

__all__ = [
    "load_state",
    "parse_contacts",
    "contact_fem",
    "peak_fem",
    "peak_mesh_options",
    "PEAK_FEM",
    "RIM_PEAK_FEM",
    "match_contacts",
    "state_crosscheck",
    "peclet_factor_study",
]

#: contacts with a smaller Pe are solved at rest (axisymmetric): the conductance changes by
#: ``2 Pe/π``, far below the mesh error
PECLET_AT_REST = 1e-9
#: two contacts' extents overlap when they share more than this fraction of dx
OVERLAP_TOL = 1e-9
#: two heat profiles are the same when their edges and values agree to this relative tolerance
SAME_HEAT_RTOL = 1e-9
#: the options of :func:`fem_reference.solve.interface_heat` among those of :func:`solve.disk`
_INTERFACE_OPTIONS = ("refine", "base_cells", "outer_radius", "solver")


def load_state(path):
    """Read a saved chain state: :func:`mdrflash.load_state` (a :class:`mdrflash.SlideResult`).

    Raises
    ------
    mdrflash.ParameterError
        (a ``ValueError``) for a missing or unreadable file, another format or a file written
        by another mdrflash version; ``fem-reference state`` turns it into exit 2 and one line.
    """
    from mdrflash import load_state as _load

    return _load(path)


def parse_contacts(spec: str) -> tuple[str, int | None]:
    """``"all"`` or ``"hottest:N"`` (``N >= 1``) -> ``("all", None)`` / ``("hottest", N)``.

    Raises :class:`mdrflash.ParameterError` (a ``ValueError``) otherwise."""
    from mdrflash import ParameterError

    if spec == "all":
        return "all", None
    if isinstance(spec, str) and spec.startswith("hottest:"):
        try:
            n = int(spec.split(":", 1)[1])
        except ValueError:
            n = 0
        if n >= 1:
            return "hottest", n
    raise ParameterError(f"contacts must be 'all' or 'hottest:N' with N >= 1, got {spec!r}")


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


#: the 3D mesh of the disk maximum at Pe > 0 (:func:`peak_fem`) for a peak *inside* the disk (on a
#: cusp at a step edge): graded towards the circle of the moving peak
#: (``fem_reference.mesh.peak_offsets`` in both mesh directions), SuperLU. Measured on the hottest
#: contact of the paper-scheme H = 0.7 state at Pe = 10 (its peak on a strong cusp of the moving
#: field): FEM max / semi-analytic peak 0.946, 0.961, 0.972 at base cells 12, 16, 20 (n_phi 15, 20,
#: 25; order 1.2-1.5; Richardson from 16 and 20 with order 1.35: 1.004); the default ungraded mesh
#: gives 0.77.
PEAK_FEM = {"base_cells": 16, "n_phi": 20, "solver": "direct"}
#: the 3D mesh of the disk maximum at Pe > 0 for a peak *at the rim* (heat concentrated in the
#: contact's outer annulus, e.g. a continuum state's partly touching edge segment, whose heat sits
#: on its short contact part): no peak grading, twice the cells per quarter turn, the default
#: ``n_phi = 2 n_nu`` and solver (AMG on these meshes). The rim is the focal circle of the oblate
#: spheroidal grid, so the grid is already graded towards it (distances to the rim go like the
#: square of the grid coordinates, the field's ``sqrt`` cusp there is linear in them); the peak
#: grading on top of that makes the cells at the rim flat against the azimuthal step, and at
#: Pe > 0 the rim temperature varies along the rim (the peak is off the streaming axis at large
#: Pe). Measured on the worst contact of the quick report (continuum H = 0, Pe = 9.16, the peak
#: at the rim at 45°): FEM max / peak 0.851 (graded, base 10, n_phi 13), 0.926 (graded 16/20),
#: 0.931, 0.947, 0.958, 0.970, 0.977, 0.983 (this mesh at base 16, 20, 24, 32, 40, 48; order
#: 1.2-1.5, Richardson with order 1.3: 1.002). Over the 26 rim peaks of the full report's states at
#: Pe 0.42-10.6: 0.970-0.990 at 32 cells (graded 16/20: 0.937-0.978; Richardson from 40 and 48
#: cells with order 1.3: 0.997-1.002); at Pe 0.001-0.3 (17 checked): 0.989-1.001 (graded
#: 0.975-1.002). About 3 s a solve at 32 cells (AMG), 0.6 s at the quick report's 20.
RIM_PEAK_FEM = {"base_cells": 32, "peak": None}
#: a moving peak at this radius (units of ``a``) or beyond is at the rim (:data:`RIM_PEAK_FEM`)
RIM_PEAK_RADIUS = 1.0 - 1e-6


def _peak_radius(contact, peclet, conductivity) -> float:
    """Radius [units of ``a``] of the moving peak of the contact's heat (:func:`mdrflash.conduction.moving_disk_peak`)."""
    from mdrflash import conduction

    _, pos = conduction.moving_disk_peak(contact.heat, peclet, conductivity, return_position=True)
    return float(min(1.0, math.hypot(*pos)))


def peak_mesh_options(radius: float, base_cells=None, refine=None) -> dict:
    """Options of :func:`peak_fem`'s solve for a peak at ``radius``, scaled like a cross-check's meshes.

    :data:`PEAK_FEM` for a peak inside the disk, :data:`RIM_PEAK_FEM` for one at the rim
    (``radius >= RIM_PEAK_RADIUS``). ``base_cells`` (the cross-check's cells per quarter turn
    at ``refine = 0``; None: the default meshes) scales the cell counts by
    ``base_cells / PEAK_FEM["base_cells"]``; ``refine`` (None or an integer) is passed on for a
    graded mesh and folded into the cell count of a rim mesh (at most ``mesh.MAX_N_NU_3D``).
    """
    from fem_reference import mesh as fmesh

    scale = 1.0 if base_cells is None else float(base_cells) / PEAK_FEM["base_cells"]
    if radius >= RIM_PEAK_RADIUS:
        level = 0 if refine is None else int(refine)
        cells = RIM_PEAK_FEM["base_cells"] * scale * 2.0 ** (level / 2.0)
        opts = dict(RIM_PEAK_FEM)
        opts["base_cells"] = int(min(fmesh.MAX_N_NU_3D, max(4, round(cells))))
        return opts
    opts = dict(PEAK_FEM)
    if base_cells is not None:
        opts["base_cells"] = int(base_cells)
        opts["n_phi"] = max(4, int(math.ceil(PEAK_FEM["n_phi"] * scale)))
    if refine is not None:
        opts["refine"] = refine
    return opts


def peak_fem(contact, peclet: float, conductivity: float, **options):
    """FEM of one contact's disk at ``Pe > 0`` on a 3D mesh made for its moving peak.

    The radius of the peak is that of :func:`mdrflash.conduction.moving_disk_peak` of the
    contact's heat (the semi-analytic surface field). A peak inside the disk (on a cusp at a
    step edge) gets the mesh :data:`PEAK_FEM`, with the graded lines of
    :func:`fem_reference.mesh.peak_offsets` around that circle and below the surface, so that
    the nodal maximum on a cusp converges with order ~1.3 instead of ~0.5; a peak at the rim
    gets the finer ungraded mesh :data:`RIM_PEAK_FEM` (the grid is graded towards its rim by
    construction). ``options`` override those of :func:`peak_mesh_options` (passed to
    :func:`fem_reference.solve.disk`; ``peak=None`` switches the grading off). Returns
    ``(DiskResult, radius)``, the radius in units of ``a``.
    """
    radius = _peak_radius(contact, peclet, conductivity)
    return _peak_solve(contact, peclet, conductivity, radius, {**peak_mesh_options(radius), **options}), radius


def _peak_solve(contact, peclet, conductivity, radius, opts):
    """The 3D solve of :func:`peak_fem` with the mesh ``opts`` (graded towards ``radius`` unless ``opts`` say ``peak``)."""
    opts = {"peak": radius if radius < RIM_PEAK_RADIUS else None, **opts}
    return solve.disk("radial-flux", peclet=peclet, radial_flux=contact.heat, radius=contact.half_width,
                      conductivity=conductivity, method="3d", **opts)


def _fem_model(material) -> str:
    if material.partition == "parallel":
        return (f"two bodies, heat generated at the interface (interface_heat): elastomer "
                f"lambda = {material.lambda_elastomer:g} W/(m K) streaming at Pe, counter body "
                f"lambda = {material.lambda_rigid:g} W/(m K) at rest")
    if material.lambda_elastomer is not None and math.isfinite(material.lambda_rigid):
        return (f"single half-space of lambda* = {material.lambda_star:g} W/(m K) streaming at Pe "
                "(series law: the harmonic mean of the two bodies; no 3D analogue for heat "
                "generated at the interface)")
    return f"single half-space of lambda* = {material.lambda_star:g} W/(m K) streaming at Pe"


class _FEM:
    """The FEM solves of one cross-check, cached by (heat, radius, Pe)."""

    def __init__(self, material, options):
        self.material = material
        self.options = dict(options)
        self.parallel = material.partition == "parallel"
        self.lam = float(material.lambda_star)
        self._cache = {}

    def solve(self, contact, pe, rest_mesh_of=None):
        """The FEM at ``pe``; with ``rest_mesh_of = Pe'``: at rest on the 3D mesh of the solve at ``Pe'``."""
        h = contact.heat
        key = (h.edges.tobytes(), h.values.tobytes(), float(contact.half_width), float(pe), rest_mesh_of)
        if key not in self._cache:
            if self.parallel:
                opts = {k: v for k, v in self.options.items() if k in _INTERFACE_OPTIONS}
                self._cache[key] = solve.interface_heat(self.material.lambda_elastomer, self.material.lambda_rigid,
                                                        contact.heat, peclet=pe, radius=contact.half_width, **opts)
            elif rest_mesh_of is not None:
                self._cache[key] = contact_fem(contact, 0.0, self.lam, method="3d",
                                               mu_first=solve.boundary_layer_first_step(rest_mesh_of),
                                               **self.options)
            else:
                self._cache[key] = contact_fem(contact, pe, self.lam, **self.options)
        return self._cache[key]

    def entry(self, contact, pe):
        """``(fem, fem_corrected, result)`` dicts of one contact's heat at ``pe`` (None beyond the FEM's range)."""
        from mdrflash import conduction

        if pe > solve.PECLET_MAX:
            return None, None, None
        pe_eff = pe if pe >= PECLET_AT_REST else 0.0
        r = self.solve(contact, pe_eff)
        fem = {"mean_dT": float(r.mean_temperature), "max_dT": float(r.max_temperature), "method": r.method,
               "dofs": int(r.dofs), "seconds": float(r.seconds), "heat_flow": float(r.heat_flow)}
        if self.parallel:
            fem["heat_flow_elastomer"] = float(r.heat_flow_1)
        corrected = None
        if r.method == "3d" and not self.parallel:
            # the same mesh at rest: its error against the exact rest temperatures T3 is shared by every Pe
            r0 = self.solve(contact, 0.0, rest_mesh_of=pe_eff)
            rest = contact.heat.scaled(1.0 / (2.0 * self.lam))
            t3_mean, t3_max = rest.disk_mean(), rest.disk_max()
            corrected = {"mean_dT": float(r.mean_temperature * t3_mean / r0.mean_temperature),
                         "max_dT": float(r.max_temperature * t3_max / r0.max_temperature),
                         "rest_mean_error": float(r0.mean_temperature / t3_mean - 1),
                         "rest_max_error": float(r0.max_temperature / t3_max - 1)}
            corrected["max_mesh"] = "same mesh, corrected at rest"
            if pe_eff <= conduction.PEAK_PECLET_MAX and not contact.full_ring:
                # the maximum at Pe > 0 sits on a cusp of the moving field (or at the rim), where the
                # nodal value converges like h^(1/2) on the ungraded mesh; its error there is about
                # the same in K at rest and in motion (the cusp belongs to the static part), not in
                # proportion, so the rest correction of the maximum fails (measured: 0.70 of the
                # peak at Pe = 10, paper H = 0.7): the maximum comes from a 3D mesh graded towards
                # the circle of the moving peak instead (or, for a peak at the rim, from a finer
                # ungraded mesh: the grid is graded towards its rim by construction, RIM_PEAK_FEM)
                rp, radius = self.solve_peak(contact, pe_eff)
                mesh = ("finer, ungraded (peak at the rim)" if radius >= RIM_PEAK_RADIUS
                        else "graded towards the moving peak")
                corrected.update(max_dT_rest_corrected=corrected["max_dT"], max_dT=float(rp.max_temperature),
                                 max_mesh=mesh, peak_radius=radius,
                                 peak_mesh_dofs=int(rp.dofs), peak_mesh_seconds=float(rp.seconds))
        return fem, corrected, r

    def peak_options(self, radius: float) -> dict:
        """Options of the 3D solve of the moving peak at ``radius``: :func:`peak_mesh_options` with the
        cross-check's ``base_cells`` and ``refine`` (options given as None are the defaults)."""
        return peak_mesh_options(radius, self.options.get("base_cells"), self.options.get("refine"))

    def solve_peak(self, contact, pe):
        """The FEM at ``pe`` on the 3D mesh of the moving peak (:func:`peak_fem`): ``(DiskResult, radius)``."""
        h = contact.heat
        key = ("peak", h.edges.tobytes(), h.values.tobytes(), float(contact.half_width), float(pe))
        if key not in self._cache:
            radius = _peak_radius(contact, pe, self.lam)
            self._cache[key] = (_peak_solve(contact, pe, self.lam, radius, self.peak_options(radius)), radius)
        return self._cache[key]


def _overlap(a, b, length):
    """Length [m] shared by the extents of contacts ``a`` and ``b`` on a ring of ``length``."""
    best = 0.0
    for shift in (-length, 0.0, length):
        best = max(best, min(a.stop, b.stop + shift) - max(a.start, b.start + shift))
    return best


def match_contacts(reference, other, length: float, dx: float) -> list:
    """Match the contacts of another chain to the reference contacts by overlap of their extents.

    Parameters
    ----------
    reference, other : sequence of mdrflash.conduction.Contact
        The state's contacts and those of the re-solved chain.
    length : float
        Ring length ``n dx`` [m].
    dx : float
        Site spacing [m] (overlaps shorter than ``OVERLAP_TOL dx`` do not count).

    Returns
    -------
    list of dict
        Per reference contact: ``kind`` (``"same"``, ``"changed"``, ``"split"``, ``"merged"`` or
        ``"vanished"``, module docstring), ``parts`` (indices into ``other`` with an overlap,
        largest overlap first) and ``overlaps`` [m].
    """
    tol = OVERLAP_TOL * dx
    M = np.array([[_overlap(r, o, length) for o in other] for r in reference]).reshape(len(reference), len(other))
    hits = M > tol
    out = []
    for i, ref in enumerate(reference):
        js = np.nonzero(hits[i])[0]
        js = js[np.argsort(-M[i, js], kind="stable")]
        if js.size == 0:
            kind = "vanished"
        elif js.size > 1:
            kind = "split"
        elif np.count_nonzero(hits[:, js[0]]) > 1:
            kind = "merged"
        else:
            o = other[js[0]]
            same = abs(o.start - ref.start) % length <= tol or abs(abs(o.start - ref.start) - length) <= tol
            kind = "same" if same and abs((o.stop - o.start) - (ref.stop - ref.start)) <= tol else "changed"
        out.append({"kind": kind, "parts": [int(j) for j in js], "overlaps": [float(M[i, j]) for j in js]})
    return out


def _same_heat(a, b) -> bool:
    ha, hb = a.heat, b.heat
    if ha.edges.size != hb.edges.size:
        return False
    scale = max(float(np.max(np.abs(ha.values))), 1e-300)
    return (np.allclose(ha.edges, hb.edges, rtol=SAME_HEAT_RTOL, atol=SAME_HEAT_RTOL * ha.radius)
            and np.allclose(ha.values, hb.values, rtol=SAME_HEAT_RTOL, atol=SAME_HEAT_RTOL * scale))


def _chain(state, conductance: str, kappa: float) -> dict:
    """The state's chain with ``conductance`` at diffusivity ``kappa``: the state itself or a re-solve."""
    from mdrflash import ConvergenceError, ParameterError, slide, usable

    own = getattr(state, "conductance", "winkler")
    if own == conductance and (conductance == "winkler" or state.material.diffusivity == kappa):
        # the state itself: its numbers are reported whatever its status (recorded in ``chains``)
        return {"result": state, "source": "state", "converged": bool(getattr(state, "converged", True)),
                "usable": True, "seconds": 0.0}
    if getattr(state, "profile", None) is None or not getattr(state, "inputs", None):
        return {"result": None, "source": "re-solve", "converged": False, "usable": False, "seconds": 0.0,
                "error": "the state carries no profile/inputs to re-solve it"}
    t0 = time.perf_counter()
    inputs = {**state.inputs, "conductance": conductance, "strict": False}
    try:
        res = slide(state.profile, state.dx, state.material.with_(diffusivity=kappa), **inputs)
    except (ParameterError, ConvergenceError) as exc:
        return {"result": None, "source": "re-solve", "converged": False, "usable": False,
                "seconds": time.perf_counter() - t0, "error": str(exc)}
    # a re-solve reports temperatures only when it converged or returned a (thermal) force-jump state
    # within USABLE_FORCE_RTOL of its target force (mdrflash.usable: a real steady state at a nearby
    # force, flagged with its status); a failed one reports none
    return {"result": res, "source": "re-solve", "converged": bool(res.converged),
            "usable": bool(usable(res.status, res.force_residual)), "seconds": time.perf_counter() - t0}


def _chain_record(ch: dict, heat) -> dict:
    res = ch["result"]
    rec = {"source": ch["source"], "converged": ch["converged"], "usable": ch["usable"], "seconds": ch["seconds"]}
    if res is not None:
        rec.update(status=res.status.label, status_message=res.status_message, iterations=int(res.iterations),
                   dT_flash=None if res.dT_flash is None or not math.isfinite(res.dT_flash) else float(res.dT_flash),
                   normal_force=float(res.normal_force), mu=float(res.mu) if math.isfinite(res.mu) else None,
                   force_residual=None if res.force_residual is None or not math.isfinite(res.force_residual)
                   else float(res.force_residual))
    if "error" in ch:
        rec["error"] = ch["error"]
        rec["status"] = "error"
    if heat is not None:
        rec.update(n_contacts=len(heat.contacts), heat_outside_contacts_fraction=heat.heat_outside_contacts_fraction,
                   total_heat=heat.total_heat)
    return rec


def _factor(res, contact):
    """The contact's Péclet factor in the re-solved chain and its spread over the contact's sites
    (1 and 0 for Winkler): the mean of the sites' ``peclet_factor`` and their range.

    Both schemes give every site of a contact its contact's factor: the paper scheme's contact
    sites, and the continuum scheme's segments with a contact part (pointwise temperatures,
    :doc:`/model/continuum-thermal`: a part's own heat over its own length, whatever its length,
    so there is no ramp of partial segments, ``site_peclet_factors(..., ramp=0)``); the spread is
    0 up to the fixed point's tolerance unless the chain's contact runs differ from the state's."""
    g = getattr(res, "peclet_factor", None)
    if g is None:
        return 1.0, 0.0
    vals = np.asarray(g, dtype=float)[contact.sites]
    return float(np.mean(vals)), float(np.max(vals) - np.min(vals))


def _part(contact, res, v0, kappa):
    from mdrflash import conduction
    from mdrflash.conduction import StepProfile

    w = contact.winkler_disk()
    g, spread = _factor(res, contact)
    pe = contact.peclet(v0, kappa)
    h = contact.heat
    absolute = float(2.0 * np.sum(np.abs(h.values) * np.diff(h.edges)))
    out = {"centre": contact.centre, "half_width": contact.half_width, "peclet": pe, "heat_flow": contact.heat_flow,
           "sites": int(contact.sites.size), "factor": g, "factor_spread": spread,
           "heat_net_over_abs": h.line_integral() / absolute if absolute > 0 else float("nan"),
           "mean_dT": float(w["mean_dT"]), "max_dT": float(w["max_dT"])}
    if getattr(res, "conductance", "winkler") == "peclet" and pe <= conduction.PECLET_MAX and not contact.full_ring:
        # the shape-aware factor of the contact's signed heat: the chain's own factor differs from it
        # where the kernel falls back to the distribution of |q1| (signed heat that nearly cancels)
        out["signed_factor"] = float(conduction.peclet_conductance_factor(pe, profile=h))
        # the chain's rule (conduction.site_peclet_factors): the signed heat unless its mean
        # response nearly cancels, then |q1|
        t0, t1 = h.moving_disk_mean(0.0, 1.0), h.moving_disk_mean(pe, 1.0)
        a0 = StepProfile(h.edges, np.abs(h.values)).moving_disk_mean(0.0, 1.0)
        signed = t0 * t1 > 0.0 and abs(t0) >= conduction.SIGNED_HEAT_MIN * a0
        out["factor_rule"] = "signed" if signed else "abs(q1)"
    if getattr(res, "conductance", "winkler") == "peclet" and not contact.full_ring \
            and pe <= conduction.PEAK_PECLET_MAX:
        # the peak of the chain's own contact heat with its peak factor (docs/model/heat-3d.md
        # "The peak of a contact"); the T3 maximum of the chain's site temperatures (one mean
        # factor per contact) is kept beside it
        out["max_dT_mean_factor"] = out["max_dT"]
        peak, g_peak = contact.moving_peak(v0, kappa, res.material, return_factor=True)
        out["max_dT"], out["peak_factor"] = float(peak), float(g_peak)
    return out


def _ratios(fem, corrected, mean, mx):
    if fem is None:
        return None
    ref = corrected if corrected is not None else fem
    return {"mean": ref["mean_dT"] / mean if mean else None, "max": ref["max_dT"] / mx if mx else None,
            "corrected": corrected is not None}


def _chain_entry(ct, ch, heat, match, fem_solver, state_fem, v0, kappa, own_heat_fem):
    """The disk temperatures of one chain at one of the state's contacts (module docstring)."""
    if not ch["usable"]:
        why = ch.get("error") or ch["result"].status_message
        return {"converged": False, "status": "error" if "error" in ch else ch["result"].status.label,
                "status_message": why, "mean_dT": None, "max_dT": None}
    res = ch["result"]
    if ch["source"] == "state":
        other, kind, parts = ct, "self", []
    else:
        kind = match["kind"]
        if kind == "vanished":
            return {"converged": ch["converged"], "match": "vanished", "mean_dT": None, "max_dT": None,
                    "note": "no contact of this chain overlaps the state's contact"}
        other = heat.contacts[match["parts"][0]]
        parts = [dict(_part(heat.contacts[j], res, v0, kappa), overlap=ov)
                 for j, ov in zip(match["parts"], match["overlaps"])] if kind in ("split", "merged") else []
    p = _part(other, res, v0, kappa)
    entry = {"converged": ch["converged"], "match": kind, "mean_dT": p["mean_dT"], "max_dT": p["max_dT"]}
    if not ch["converged"]:
        entry["status"] = res.status.label  # a usable jump state (or the state's own status)
    if getattr(res, "conductance", "winkler") == "peclet":
        entry.update(factor=p["factor"], factor_spread=p["factor_spread"], signed_factor=p.get("signed_factor"),
                     factor_rule=p.get("factor_rule"), peak_factor=p.get("peak_factor"),
                     max_dT_mean_factor=p.get("max_dT_mean_factor"))
    entry["heat_net_over_abs"] = p["heat_net_over_abs"]
    entry.update(centre=p["centre"], half_width=p["half_width"], peclet=p["peclet"], heat_flow=p["heat_flow"],
                 sites=p["sites"])
    if parts:
        entry["parts"] = parts
    same = other is ct or _same_heat(other, ct)
    entry["same_heat"] = bool(same)
    if same:
        fem, corrected = state_fem
    elif own_heat_fem:
        fem, corrected, _ = fem_solver.entry(other, p["peclet"])
        if fem is not None:
            fem["heat"] = "own contact"
    else:
        fem = corrected = None
    entry["fem"] = fem
    entry["fem_corrected"] = corrected
    if fem is None and p["peclet"] > solve.PECLET_MAX:
        entry["fem_skipped"] = f"Pe = {p['peclet']:.4g} exceeds the FEM's PECLET_MAX = {solve.PECLET_MAX:g}"
    entry["fem_over_chain"] = _ratios(fem, corrected, p["mean_dT"], p["max_dT"])
    if entry["fem_over_chain"] is not None and p.get("max_dT_mean_factor"):
        ref = corrected if corrected is not None else fem
        entry["fem_over_chain"]["max_mean_factor"] = ref["max_dT"] / p["max_dT_mean_factor"]
    return entry


def state_crosscheck(state, diffusivity: float, contacts: str = "hottest:3", vtu_dir=None, *,
                     own_heat_fem: bool = True, **fem_options) -> dict:
    """FEM, Winkler and Péclet-aware disk temperatures of a state's contacts (:doc:`/model/heat-3d`).

    Parameters
    ----------
    state : mdrflash.SlideResult
        A chain state: :func:`load_state` of a saved file or a :func:`mdrflash.slide` result
        (one realisation, with temperatures: a finite ``lambda_star``).
    diffusivity : float
        Elastomer thermal diffusivity κ [m²/s], finite and > 0.
    contacts : str
        ``"hottest:N"`` (the N contacts with the largest chain temperature rise) or ``"all"``.
    vtu_dir : str or Path, optional
        Write each chosen contact's FEM field (the state's heat) to ``<vtu_dir>/contact_<k>.vtu``.
    own_heat_fem : bool
        Also solve the FEM of a re-solved chain's own contact heat where it differs from the
        state's (default True; False leaves ``fem`` of that chain's entry None).
    **fem_options
        Passed to :func:`fem_reference.solve.disk` (``refine``, ``base_cells``, ...).

    Returns
    -------
    dict
        ``{"contacts": [...], "chains", "heat_outside_contacts_fraction", "total_heat",
        "contact_heat", "n_contacts", "diffusivity", "conductivity", "velocity", "scheme",
        "fem_model", "matching", "files", ...provenance}``; per contact ``index, centre,
        half_width, peclet, heat_flow, trailing_heat, heat_asymmetry, temperature_asymmetry,
        sites, chain_max_dT, full_ring, fem, fem_corrected, winkler, peclet_aware,
        peclet_fixed_heat, factors`` (module docstring). ``fem`` is None with ``fem_skipped``
        when Pe exceeds ``solve.PECLET_MAX``; ``fem_corrected`` (3D single body) is the FEM
        times ``T3/FEM(0)`` of the same mesh at rest, which removes the mesh error shared with
        Pe = 0 (large for the maximum on a cusp of ``T3``).

    Raises
    ------
    mdrflash.ParameterError
        (a ``ValueError``) Bad ``diffusivity`` or ``contacts``, a state without contact or
        without temperatures.
    """
    from mdrflash import ParameterError, conduction

    start = time.perf_counter()
    try:
        kappa = float(diffusivity)
    except (TypeError, ValueError):
        raise ParameterError(f"diffusivity must be a finite number > 0 [m^2/s], got {diffusivity!r}") from None
    if not (math.isfinite(kappa) and kappa > 0):
        raise ParameterError(f"diffusivity must be a finite number > 0 [m^2/s], got {diffusivity!r}")
    mode, number = parse_contacts(contacts)
    mat = state.material
    if mat is None or mat.lambda_star is None or not math.isfinite(mat.lambda_star):
        raise ParameterError("the state has no finite conductivity (lambda_star): no temperatures to compare")
    if state.T is None:
        raise ParameterError("the state has no temperatures (solved without a conductivity)")
    heat = conduction.chain_contacts(state)  # raises when there is no contact
    chosen = heat.contacts if mode == "all" else heat.hottest(number)
    v0 = float(state.velocity)
    length = float(np.asarray(state.p).size * state.dx)
    fem_solver = _FEM(mat, fem_options)
    chains, chain_heat, matches, records = {}, {}, {}, {}
    for name in ("winkler", "peclet"):
        ch = _chain(state, name, kappa)
        chains[name] = ch
        h = None
        if ch["usable"]:
            try:
                h = heat if ch["source"] == "state" else conduction.chain_contacts(ch["result"])
            except ParameterError as exc:
                ch.update(usable=False, error=f"the re-solved chain: {exc}")
        chain_heat[name] = h
        if h is not None and ch["source"] != "state":
            matches[name] = match_contacts(heat.contacts, h.contacts, length, float(state.dx))
        records[name] = _chain_record(ch, h)
    rows, files = [], []
    for k, ct in enumerate(chosen):
        idx = heat.contacts.index(ct)
        pe = ct.peclet(v0, kappa)
        row = {"index": idx, "centre": ct.centre, "half_width": ct.half_width, "peclet": pe,
               "heat_flow": ct.heat_flow, "trailing_heat": ct.trailing_heat, "heat_asymmetry": ct.heat_asymmetry,
               "temperature_asymmetry": ct.temperature_asymmetry, "sites": int(ct.sites.size),
               "chain_max_dT": ct.chain_max_dT, "full_ring": ct.full_ring}
        fem, corrected, result = fem_solver.entry(ct, pe)
        if fem is not None:
            fem["heat"] = "state's contact"
        else:
            row["fem_skipped"] = f"Pe = {pe:.4g} exceeds the FEM's PECLET_MAX = {solve.PECLET_MAX:g}"
        row["fem"] = fem
        row["fem_corrected"] = corrected
        for name, key in (("winkler", "winkler"), ("peclet", "peclet_aware")):
            m = matches.get(name, [None] * len(heat.contacts))[idx]
            row[key] = _chain_entry(ct, chains[name], chain_heat[name], m, fem_solver, (fem, corrected), v0,
                                    kappa, own_heat_fem)
        w = ct.winkler_disk()
        if pe <= conduction.PECLET_MAX:
            g = float(conduction.peclet_conductance_factor(pe, profile=ct.heat))
            row["peclet_fixed_heat"] = {
                "mean_dT": float(w["mean_dT"] / g), "max_dT": float(w["max_dT"] / g), "factor": g,
                "method": "estimate, no re-solve: the state's T3 over the shape-aware factor of the state's own "
                          "heat, g = peclet_conductance_factor(Pe, profile=contact.heat)"}
            if pe <= conduction.PEAK_PECLET_MAX and not ct.full_ring and w["max_dT"] > 0:
                gp = float(conduction.peclet_peak_factor(pe, ct.heat)) if pe > 0 else 1.0
                row["peclet_fixed_heat"].update(max_dT_peak=float(w["max_dT"] / gp), peak_factor=gp)
            row["factors"] = {"shape_aware_mean": g,
                              "uniform_flux_mean": float(conduction.peclet_conductance_factor(pe)),
                              "g_iso": float(conduction.disk_conductance_ratio(pe))}
        else:
            row["peclet_fixed_heat"] = None
        if vtu_dir is not None and result is not None:
            from fem_reference.export import write_vtu

            files.append(str(write_vtu(result, Path(vtu_dir) / f"contact_{k}.vtu", mirror=result.method == "3d")))
        rows.append(row)
    state_prov = getattr(state, "provenance", None) or {}
    params = {"diffusivity": kappa, "contacts": contacts, "own_heat_fem": own_heat_fem,
              "fem_options": dict(fem_options),
              "state": {"n": int(np.asarray(state.p).size), "dx": float(state.dx), "velocity": v0,
                        "scheme": heat.scheme, "power": getattr(state, "power", None),
                        "conductance": getattr(state, "conductance", "winkler"),
                        "isothermal": bool(getattr(state, "isothermal", False)),
                        "material": mat.to_dict(), "inputs": dict(getattr(state, "inputs", {}) or {}),
                        "written_by": {k: state_prov.get(k) for k in ("version", "git_commit", "created")
                                       if k in state_prov}}}
    out = {"contacts": rows, "chains": {"winkler": records["winkler"], "peclet_aware": records["peclet"]},
           "heat_outside_contacts_fraction": heat.heat_outside_contacts_fraction,
           "total_heat": heat.total_heat, "contact_heat": heat.contact_heat, "n_contacts": len(heat.contacts),
           "diffusivity": kappa, "conductivity": float(mat.lambda_star), "velocity": v0, "scheme": heat.scheme,
           "fem_model": _fem_model(mat),
           "matching": "a re-solved contact matches a state's contact when their extents overlap on the ring; "
                       "numbers from the largest overlap (match: self/same/changed/split/merged/vanished)",
           "outside_contacts": "heat of free sites (trailing_heat) is released on the free surface behind a "
                               "contact and is not put on any disk",
           "files": files, **provenance(params)}
    out["seconds"] = time.perf_counter() - start
    out["timings"] = {"total": out["seconds"], "winkler_chain": records["winkler"]["seconds"],
                      "peclet_chain": records["peclet"]["seconds"]}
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
