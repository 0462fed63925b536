"""Meshes of the half-space below a circular contact, built in code.

Conventions (shared by the whole package)
-----------------------------------------
* Lengths are scaled by the contact radius ``a``: the meshes here live in
  units of ``a`` and :mod:`fem_reference.solve` multiplies by ``a`` on output.
* The contact disk is ``r < 1`` on the plane ``z = 0``; the body is ``z < 0``
  (body 1). In the two-body mesh the second body is ``z > 0``.
* Cylindrical coordinates ``(r, phi, z)`` with ``x = r cos(phi)``,
  ``y = r sin(phi)``. The 3D mesh covers the half domain ``y >= 0``
  (``0 <= phi <= pi``); ``y = 0`` is a mirror plane.

Geometry
--------
All meshes are mapped tensor grids in oblate spheroidal coordinates
``(mu, nu)`` around the disk edge,

    r = cosh(mu) sin(nu),    z = -sinh(mu) cos(nu),
    mu in [0, mu_max],       nu in [0, pi/2],

in which ``mu = 0`` is the disk, ``nu = pi/2`` the free surface ``r > 1``,
``nu = 0`` the axis and ``mu = mu_max`` the outer boundary, an oblate
spheroid of equatorial radius ``R = cosh(mu_max)`` (polar radius
``sinh(mu_max)``, a sphere to relative order ``R**-2``). The map
``r + i z = cosh(mu + i (nu - pi/2))`` is conformal, so square cells in
``(mu, nu)`` are shape-regular, and it squares distances at the focus
``(mu, nu) = (0, pi/2)``, the disk edge: a uniform cell size ``h`` in
``(mu, nu)`` becomes ``~h**2`` at the edge. That is the grading a
``rho**(1/2)`` edge singularity needs (the isothermal-disk temperature at
Pe = 0 is ``(2/pi) arctan(1/sinh(mu))``, smooth in ``mu``).

The ``nu`` spacing ``h = (pi/2)/n_nu`` is uniform. The ``mu`` spacing starts
equal to it (square cells at the disk) and grows like ``h (1 + mu/mu_c)``, so
the cell size grows in proportion to the distance in the far field; the last
``mu`` step is stretched to end on the outer boundary, so meshes with
different outer radii share their near field exactly.

Thermal boundary layer (large Pe): with ``mu_first < 1`` the first ``mu`` cell
is subdivided geometrically (ratio at most ``BL_GROWTH``), starting with a step
``mu_first h``. The cells under the disk become flat (thin across the layer,
``h`` along it), the shape a convection boundary layer of thickness
``~a/sqrt(Pe)`` needs; the rest of the mesh is unchanged.

Every cell of the ``(mu, nu)`` grid is cut into two triangles along the
diagonal through its ``(i+1, j)`` and ``(i, j+1)`` corners; that diagonal
passes through the focus in the edge cell, where the other diagonal would
give a triangle with three collinear vertices.

The 3D half domain is the meridian triangulation revolved about the axis in
``n_phi`` steps over ``[0, pi]``: each triangle-times-interval prism is cut
into three tetrahedra by the smallest-global-index rule (consistent across
shared faces), the copies of the axis nodes are merged, and tetrahedra that
collapse on the axis are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import skfem

__all__ = [
    "MeridianGrid",
    "Mesh2D",
    "Mesh3D",
    "meridian_grid",
    "meridian_mesh",
    "two_body_meridian_mesh",
    "half_space_mesh_3d",
    "two_body_mesh_3d",
    "disk_aligned_nu",
    "peak_offsets",
    "resolution",
]

#: cells in ``nu`` (a quarter turn) of the axisymmetric mesh at ``refine=0``
N_NU_2D = 40
#: cells in ``nu`` of the 3D mesh at ``refine=0``
N_NU_3D = 24
#: largest ``n_nu`` accepted (memory and time bounds on 2 cores)
MAX_N_NU_2D = 640
MAX_N_NU_3D = 48
#: grading length of the ``mu`` spacing, ``d(mu) = h (1 + mu/MU_C)``
MU_C = 2.0
#: largest ratio of successive ``mu`` steps inside a boundary-layer subdivision
BL_GROWTH = 1.3
#: ratio of successive distances of the graded lines around a disk-aligned line
ALIGN_RATIO = 2.0
#: algebraic grading towards the point of the disk where its maximum is sought
#: (:func:`peak_offsets`): exponent and extent [rad of ``nu``, and of ``mu``]. A cusp of the
#: surface temperature is a singularity of type ``rho^(1/2)`` (rho: distance from the point):
#: with the geometric grading of a few cells around it (``ALIGN_RATIO``) the nodal value there
#: converges with order 0.3-0.8 (measured, base cells 16-128); with a mesh size growing like
#: ``rho^(1 - 1/PEAK_EXPONENT)`` out to ``PEAK_WIDTH`` with order ~1.3. At the rim the grid's
#: own corner cells are flat and the nodal value converges with order 1; graded, with order 2.
PEAK_EXPONENT = 4.0
PEAK_WIDTH = 0.3
#: 3D meshes graded towards a peak circle: smallest ``mu`` step in units of ``h``
PEAK_MIN_STEP_3D = 5e-3


def resolution(base: int, refine: int) -> int:
    """Number of cells after ``refine`` refinement steps.

    Each step multiplies the cell count per direction by ``sqrt(2)``
    (rounded), so the number of nodes grows by ``2`` per step in 2D and by
    ``2**1.5`` in 3D.

    Parameters
    ----------
    base : int
        Cell count at ``refine = 0``.
    refine : int
        Refinement level, ``>= 0``.

    Returns
    -------
    int
        ``round(base * 2**(refine/2))``.
    """
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or refine < 0:
        raise ValueError(f"refine must be an integer >= 0, got {refine!r}")
    return int(round(base * 2.0 ** (refine / 2.0)))


@dataclass(frozen=True)
class MeridianGrid:
    """Tensor grid in oblate spheroidal coordinates (dimensionless, units of ``a``).

    Attributes
    ----------
    mu : ndarray, shape (n_mu + 1,)
        Nodes in ``mu`` (``mu[0] = 0`` is the disk).
    nu : ndarray, shape (n_nu + 1,)
        Nodes in ``nu`` (``nu[0] = 0`` is the axis, ``nu[-1] = pi/2`` the surface).
    """

    mu: np.ndarray
    nu: np.ndarray

    @property
    def outer_radius(self) -> float:
        """Equatorial radius ``cosh(mu_max)`` of the outer spheroid [units of a]."""
        return float(np.cosh(self.mu[-1]))

    def rz(self) -> tuple[np.ndarray, np.ndarray]:
        """Cylindrical coordinates of the nodes, arrays of shape (n_mu+1, n_nu+1).

        Returns
        -------
        r, z : ndarray
            Radius and height [units of a] of node ``(i, j)``; ``z <= 0``.
        """
        mu, nu = np.meshgrid(self.mu, self.nu, indexing="ij")
        r = np.cosh(mu) * np.sin(nu)
        z = -np.sinh(mu) * np.cos(nu)
        # exact zeros on the axis and on the surface plane
        r[:, 0] = 0.0
        z[:, -1] = 0.0
        z[0, :] = 0.0
        return r, z


def _boundary_layer_nodes(first: float, h: float, growth: float = BL_GROWTH) -> np.ndarray:
    """``mu`` nodes ``0 < ... `` of geometric steps ``first, first q, ...`` that end with a step ``h``.

    ``q <= growth`` is chosen so that the last step is exactly ``h``; returns
    the nodes after ``0`` up to and including the end of the last step.
    """
    n = max(1, int(np.ceil(np.log(h / first) / np.log(growth))))
    q = (h / first) ** (1.0 / n)
    return np.cumsum(first * q ** np.arange(n + 1))


def peak_offsets(h: float, width: float = PEAK_WIDTH, exponent: float = PEAK_EXPONENT) -> np.ndarray:
    """Distances ``width (k/K)^exponent`` for k from 0 to K from a point: an algebraic grading.

    ``K = ceil(width exponent / h)``, so that the last step (``~ width exponent / K``) is
    at most the uniform step ``h`` it joins; the first step is ``width/K^exponent``.
    """
    if not (h > 0 and width > 0 and exponent >= 1):
        raise ValueError(f"peak_offsets needs h > 0, width > 0, exponent >= 1, got {h}, {width}, {exponent}")
    k_max = max(2, int(np.ceil(width * exponent / h)))
    return width * (np.arange(k_max + 1) / k_max) ** exponent


def _merge_peak(nodes: np.ndarray, centre: float, offsets: np.ndarray, lo: float, hi: float, h: float) -> np.ndarray:
    """``nodes`` (increasing, ``lo`` .. ``hi``) with the graded nodes ``centre ± offsets``
    added; existing nodes closer to a graded one than a third of its spacing are dropped (no
    slivers), and so are graded nodes within a thousandth of ``h`` of an end."""
    graded = np.unique(np.concatenate([centre - offsets, centre + offsets]))
    graded = graded[(graded > lo + 1e-3 * h) & (graded < hi - 1e-3 * h)]
    if graded.size == 0:
        return nodes
    spacing = np.diff(np.concatenate([[lo], graded, [hi]]))
    local = np.minimum(spacing[:-1], spacing[1:])  # per graded node: its smaller neighbour step
    j = np.clip(np.searchsorted(graded, nodes), 1, graded.size) - 1
    jn = np.clip(j + 1, 0, graded.size - 1)
    near = np.minimum(np.abs(nodes - graded[j]), np.abs(nodes - graded[jn]))
    tol = np.minimum(local[j], local[jn]) / 3.0
    keep = (near >= tol) | (nodes == lo) | (nodes == hi)
    return np.unique(np.concatenate([nodes[keep], graded]))


def disk_aligned_nu(n_nu: int, radii, grading: int = 0, peak: float | None = None,
                    peak_min_step: float = 0.0) -> np.ndarray:
    """``nu`` nodes over ``[0, pi/2]``: the uniform ones plus lines through given disk radii.

    A line ``nu = arcsin(rho)`` puts disk nodes at ``r = rho a``: a step edge of a
    piecewise-constant heat line density, where the disk temperature has a cusp
    (:doc:`/model/heat-3d`), becomes a node. Uniform nodes closer than ``h/3`` to an added one
    are dropped (no slivers). ``grading`` adds that many lines on either side of each
    added one, at distances ``h/r, h/r^2, ...`` with ``r = ALIGN_RATIO`` (a local
    geometric grading towards the cusp). ``peak`` (a radius in units of ``a``, where the
    disk maximum is sought) adds lines at ``arcsin(peak) ± peak_offsets(h)``: the
    algebraic grading that makes the nodal value at a cusp converge (:data:`PEAK_EXPONENT`).

    Parameters
    ----------
    n_nu : int
        Uniform cells over the quarter turn (``h = (pi/2)/n_nu``).
    radii : array_like
        Disk radii in units of ``a``, in ``(0, 1)``.
    grading : int
        Extra lines on each side of each added line, ``>= 0``.
    peak : float, optional
        Radius in units of ``a`` in ``[0, 1]`` to grade towards (``None``: none).
    peak_min_step : float
        Drop the peak's graded offsets below this many ``h`` (3D meshes:
        :data:`PEAK_MIN_STEP_3D`; their cells at the rim would otherwise be flat against the
        azimuthal step).

    Returns
    -------
    ndarray
        Increasing ``nu`` nodes, ``0`` and ``pi/2`` included.
    """
    h = 0.5 * np.pi / n_nu
    uniform = np.linspace(0.0, 0.5 * np.pi, n_nu + 1)
    rho = np.asarray(radii, dtype=float).ravel()
    rho = rho[(rho > 0.0) & (rho < 1.0)]
    nu = uniform
    if rho.size:
        extra = np.arcsin(rho)
        offsets = [h * ALIGN_RATIO ** -(k + 1) for k in range(int(grading))]
        added = np.concatenate([extra] + [extra + o for o in offsets] + [extra - o for o in offsets])
        added = np.unique(added[(added > 0.0) & (added < 0.5 * np.pi)])
        # merge added lines that coincide to rounding (mirror copies of the same edge)
        added = added[np.concatenate([[True], np.diff(added) > 1e-9 * h])]
        dist = np.min(np.abs(uniform[:, None] - added[None, :]), axis=1)
        keep = (dist >= h / 3.0) | (uniform == 0.0) | (uniform == 0.5 * np.pi)
        nu = np.unique(np.concatenate([uniform[keep], added]))
    if peak is not None:
        if not (np.isfinite(peak) and 0.0 <= peak <= 1.0):
            raise ValueError(f"peak must be a radius in units of a in [0, 1], got {peak!r}")
        offsets = peak_offsets(h)
        offsets = offsets[(offsets == 0.0) | (offsets >= peak_min_step * h)]
        nu = _merge_peak(nu, float(np.arcsin(peak)), offsets, 0.0, 0.5 * np.pi, h)
    return nu


def meridian_grid(n_nu: int, outer_radius: float, mu_c: float = MU_C, mu_first: float = 1.0,
                  nu: np.ndarray | None = None, peak_width: float | None = None,
                  peak_min_step: float = 2e-4) -> MeridianGrid:
    """Graded oblate-spheroidal grid with ``n_nu`` cells over a quarter turn.

    Parameters
    ----------
    n_nu : int
        Cells in ``nu`` over ``[0, pi/2]``, ``>= 2``.
    outer_radius : float
        Equatorial radius of the outer boundary [units of a], ``> 1``.
    mu_c : float
        Grading length: the ``mu`` spacing is ``h (1 + mu/mu_c)`` with
        ``h = (pi/2)/n_nu``.
    mu_first : float
        First ``mu`` step in units of ``h``, in ``(0, 1]``; below 1 the first
        cell is subdivided geometrically (boundary layer, see module docstring).
    nu : ndarray, optional
        Explicit ``nu`` nodes (increasing, from 0 to pi/2), e.g. from
        :func:`disk_aligned_nu`; default ``n_nu`` uniform cells.
    peak_width : float, optional
        Grade the ``mu`` nodes algebraically from the surface (:func:`peak_offsets` with
        this width, in place of the nodes below it and of ``mu_first``): with a
        ``disk_aligned_nu(..., peak=...)`` grading this refines towards that point in
        both directions. Steps below ``peak_min_step h`` are merged into the first one.
    peak_min_step : float
        See ``peak_width`` (default ``2e-4``; the 3D mesh needs a larger one,
        :data:`PEAK_MIN_STEP_3D`: its cells at the rim, where the map squares distances,
        would otherwise be flat against their azimuthal step).

    Returns
    -------
    MeridianGrid
    """
    if n_nu < 2:
        raise ValueError(f"n_nu must be >= 2, got {n_nu}")
    if not outer_radius > 1.0:
        raise ValueError(f"outer_radius must be > 1 (in units of the contact radius), got {outer_radius}")
    if not mu_c > 0:
        raise ValueError(f"mu_c must be > 0, got {mu_c}")
    if not (np.isfinite(mu_first) and 0.0 < mu_first <= 1.0):
        raise ValueError(f"mu_first must be in (0, 1], got {mu_first}")
    h = 0.5 * np.pi / n_nu
    mu_max = float(np.arccosh(outer_radius))
    # d mu / ds = 1 + mu/mu_c with ds = h  ->  mu(s) = mu_c (exp(s/mu_c) - 1)
    s_max = mu_c * np.log1p(mu_max / mu_c)
    # steps of exactly h, the last one stretched or shrunk to end at mu_max, so that
    # meshes of different outer radius share their near field (domain-size studies)
    inner = np.zeros(1)
    if mu_first < 1.0:  # geometric steps from mu_first h up to h, then the graded spacing
        inner = np.concatenate([[0.0], _boundary_layer_nodes(mu_first * h, h)])
    s0 = mu_c * np.log1p(inner[-1] / mu_c)
    n_mu = max(2, int(np.round((s_max - s0) / h)))
    s = np.minimum(s0 + h * np.arange(n_mu + 1), s_max)
    s[-1] = s_max
    mu = mu_c * np.expm1(s / mu_c)
    mu[-1] = mu_max
    mu = np.concatenate([inner[:-1], mu])
    if peak_width is not None:
        if not (np.isfinite(peak_width) and 0.0 < peak_width < 0.5 * mu_max):
            raise ValueError(f"peak_width must be in (0, {0.5 * mu_max:.3g}), got {peak_width!r}")
        graded = peak_offsets(h, peak_width)
        graded = np.concatenate([[0.0], graded[graded > peak_min_step * h]])
        mu = np.concatenate([graded, mu[mu > peak_width + 0.5 * h]])
    if nu is None:
        nu = np.linspace(0.0, 0.5 * np.pi, n_nu + 1)
    else:
        nu = np.asarray(nu, dtype=float)
        if nu.ndim != 1 or nu[0] != 0.0 or nu[-1] != 0.5 * np.pi or np.any(np.diff(nu) <= 0):
            raise ValueError("nu must increase from 0 to pi/2")
    return MeridianGrid(mu=mu, nu=nu)


def _grid_triangles(n_mu: int, n_nu: int) -> np.ndarray:
    """Triangles of the (mu, nu) grid as 2D node indices ``i (n_nu+1) + j``, shape (3, 2 n_mu n_nu)."""
    i, j = np.meshgrid(np.arange(n_mu), np.arange(n_nu), indexing="ij")
    i, j = i.ravel(), j.ravel()
    m = n_nu + 1
    a = i * m + j  # (i, j)
    b = (i + 1) * m + j  # (i+1, j)
    c = (i + 1) * m + j + 1  # (i+1, j+1)
    d = i * m + j + 1  # (i, j+1)
    # diagonal b-d, through the focus (0, n_nu) in the edge cell
    return np.hstack([np.vstack([a, b, d]), np.vstack([b, c, d])])


def _orient(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Reorder simplices to positive orientation; raise on degenerate ones."""
    x = p[:, t]  # (dim, dim+1, nt)
    jac = x[:, 1:, :] - x[:, :1, :]  # (dim, dim, nt)
    det = np.linalg.det(np.moveaxis(jac, -1, 0))
    scale = np.max(np.abs(jac), axis=(0, 1)) ** p.shape[0]
    if np.any(np.abs(det) <= 1e-12 * scale):
        raise RuntimeError("mesh construction produced degenerate elements")
    t = t.copy()
    neg = det < 0
    t[[0, 1]] = np.where(neg, t[[1, 0]], t[[0, 1]])
    return t


@dataclass
class Mesh2D:
    """Axisymmetric meridian mesh, coordinates ``(r, z)`` in units of ``a``.

    Attributes
    ----------
    mesh : skfem.MeshTri
        Triangulation of the meridian half plane ``r >= 0``.
    grid : MeridianGrid
        The underlying (mu, nu) grid.
    disk_nodes : ndarray of int
        Nodes on the contact disk ``z = 0, r <= 1`` (body-1 side).
    outer_facets : ndarray of int
        Facets on the outer spheroid (all bodies).
    disk_facets : ndarray of int
        Facets on the contact disk.
    body : ndarray of int
        Body index (1 or 2) of every element.
    surface_nodes : ndarray of int
        Nodes on the body-1 surface ``z = 0`` (disk and free surface), sorted by ``r``.
    """

    mesh: skfem.MeshTri
    grid: MeridianGrid
    disk_nodes: np.ndarray
    outer_facets: np.ndarray
    disk_facets: np.ndarray
    body: np.ndarray
    surface_nodes: np.ndarray
    outer_nodes_by_body: dict = field(default_factory=dict)


def _facets_with_nodes(mesh: skfem.Mesh, nodes: np.ndarray) -> np.ndarray:
    """Boundary facets all of whose vertices lie in ``nodes``."""
    mask = np.zeros(mesh.nvertices, dtype=bool)
    mask[nodes] = True
    bf = mesh.boundary_facets()
    return bf[np.all(mask[mesh.facets[:, bf]], axis=0)]


def meridian_mesh(n_nu: int = N_NU_2D, outer_radius: float = 20.0, mu_c: float = MU_C, mu_first: float = 1.0,
                  nu: np.ndarray | None = None, peak_width: float | None = None) -> Mesh2D:
    """Axisymmetric mesh of the body ``z < 0`` inside the outer spheroid.

    Parameters
    ----------
    n_nu : int
        Cells over the quarter turn ``nu in [0, pi/2]``.
    outer_radius : float
        Equatorial radius ``R`` of the outer boundary [units of a].
    mu_c : float
        Grading length of the ``mu`` spacing (see module docstring).
    mu_first : float
        First ``mu`` step in units of the angular step (boundary-layer subdivision below 1).
    nu : ndarray, optional
        Explicit ``nu`` nodes (:func:`disk_aligned_nu`).
    peak_width : float, optional
        Algebraic ``mu`` grading from the surface (:func:`meridian_grid`).

    Returns
    -------
    Mesh2D
    """
    grid = meridian_grid(n_nu, outer_radius, mu_c, mu_first, nu, peak_width)
    n_mu, m = grid.mu.size - 1, grid.nu.size
    n_nu = m - 1
    r, z = grid.rz()
    p = np.vstack([r.ravel(), z.ravel()])
    t = _orient(p, _grid_triangles(n_mu, n_nu))
    mesh = skfem.MeshTri(np.ascontiguousarray(p), np.ascontiguousarray(t))
    ids = np.arange(p.shape[1]).reshape(n_mu + 1, m)
    disk_nodes = ids[0, :]
    outer_nodes = ids[-1, :]
    surface_nodes = np.concatenate([ids[0, :], ids[1:, -1]])
    return Mesh2D(
        mesh=mesh,
        grid=grid,
        disk_nodes=disk_nodes,
        outer_facets=_facets_with_nodes(mesh, outer_nodes),
        disk_facets=_facets_with_nodes(mesh, disk_nodes),
        body=np.ones(mesh.nelements, dtype=int),
        surface_nodes=surface_nodes,
        outer_nodes_by_body={1: outer_nodes},
    )


def two_body_meridian_mesh(n_nu: int = N_NU_2D, outer_radius: float = 20.0, mu_c: float = MU_C, mu_first: float = 1.0,
                           nu: np.ndarray | None = None) -> Mesh2D:
    """Axisymmetric mesh of two bodies, ``z < 0`` and ``z > 0``, joined only through the disk.

    The upper body is the mirror image of the lower one. The two share the
    nodes of the disk ``r <= 1``; outside it each body keeps its own copy of
    the plane ``z = 0``, so the free surfaces form an insulating slit.

    Parameters
    ----------
    n_nu, outer_radius, mu_c, mu_first, nu
        As in :func:`meridian_mesh`.

    Returns
    -------
    Mesh2D
        ``body`` is 1 for ``z < 0`` and 2 for ``z > 0``; ``outer_nodes_by_body``
        holds the outer-boundary nodes of each body.
    """
    lower = meridian_mesh(n_nu, outer_radius, mu_c, mu_first, nu)
    grid = lower.grid
    n_mu, m = grid.mu.size - 1, grid.nu.size
    n_nu = m - 1
    n1 = lower.mesh.nvertices
    ids1 = np.arange(n1).reshape(n_mu + 1, m)
    # upper copy: new nodes for i >= 1, shared disk nodes for i = 0
    ids2 = ids1.copy()
    ids2[1:, :] = n1 + np.arange((n_mu) * m).reshape(n_mu, m)
    p1 = lower.mesh.p
    p_up = p1[:, ids1[1:, :].ravel()] * np.array([[1.0], [-1.0]])
    p = np.hstack([p1, p_up])
    t_lower = _grid_triangles(n_mu, n_nu)
    t_upper = ids2.ravel()[t_lower]
    t = np.hstack([t_lower, t_upper])
    t = _orient(p, t)
    body = np.concatenate([np.ones(t_lower.shape[1], int), 2 * np.ones(t_upper.shape[1], int)])
    mesh = skfem.MeshTri(np.ascontiguousarray(p), np.ascontiguousarray(t), sort_t=False)
    outer1, outer2 = ids1[-1, :], ids2[-1, :]
    # the disk is interior here: find its facets among all facets
    disk_mask = np.zeros(mesh.nvertices, dtype=bool)
    disk_mask[ids1[0, :]] = True
    disk_facets = np.nonzero(np.all(disk_mask[mesh.facets], axis=0))[0]
    return Mesh2D(
        mesh=mesh,
        grid=grid,
        disk_nodes=ids1[0, :],
        outer_facets=np.concatenate([_facets_with_nodes(mesh, outer1), _facets_with_nodes(mesh, outer2)]),
        disk_facets=disk_facets,
        body=body,
        surface_nodes=np.concatenate([ids1[0, :], ids1[1:, -1]]),
        outer_nodes_by_body={1: outer1, 2: outer2},
    )


@dataclass
class Mesh3D:
    """3D half-domain mesh ``z < 0, y >= 0`` in units of ``a``.

    Attributes
    ----------
    mesh : skfem.MeshTet
    grid : MeridianGrid
    n_phi : int
        Azimuthal cells over ``[0, pi]``.
    disk_nodes : ndarray of int
        Nodes on the contact disk (``z = 0, r <= 1``).
    disk_facets, outer_facets, surface_facets : ndarray of int
        Boundary facets on the disk, the outer spheroid and the plane ``z = 0`` (disk included).
    surface_nodes : ndarray of int
        Nodes on the plane ``z = 0``.
    grid_index : ndarray of int, shape (3, nnodes)
        ``(i, j, k)`` of every node: its ``mu`` index, ``nu`` index and azimuthal
        index (``phi = pi k/n_phi``; 0 for the merged axis nodes).
    body : ndarray of int
        Body index (1 or 2) of every element (all 1 for the half space).
    outer_nodes_by_body : dict
        Outer-boundary nodes of each body.
    """

    mesh: skfem.MeshTet
    grid: MeridianGrid
    n_phi: int
    disk_nodes: np.ndarray
    disk_facets: np.ndarray
    outer_facets: np.ndarray
    surface_facets: np.ndarray
    surface_nodes: np.ndarray
    grid_index: np.ndarray = field(default=None, repr=False)
    body: np.ndarray = field(default=None, repr=False)
    outer_nodes_by_body: dict = field(default_factory=dict)


def _split_prisms(v: np.ndarray) -> np.ndarray:
    """Cut prisms into three tetrahedra by the smallest-index rule.

    Parameters
    ----------
    v : ndarray of int, shape (6, n)
        Prism vertices: bottom triangle 0, 1, 2 and top 3, 4, 5 (3 above 0, ...).

    Returns
    -------
    ndarray of int, shape (4, 3 n)
    """
    n = v.shape[1]
    first = np.argmin(v, axis=0)  # which vertex is smallest
    c = first % 3
    top = first >= 3
    cols = np.arange(n)
    bot_idx = np.vstack([c, (c + 1) % 3, (c + 2) % 3])
    v_bot = v[bot_idx, cols]
    v_top = v[bot_idx + 3, cols]
    # V1..V3 on the side of the smallest vertex, V4..V6 opposite
    V1, V2, V3 = np.where(top, v_top, v_bot)
    V4, V5, V6 = np.where(top, v_bot, v_top)
    diag26 = np.minimum(V2, V6) < np.minimum(V3, V5)
    t1 = np.where(diag26, [V1, V2, V3, V6], [V1, V2, V3, V5])
    t2 = np.where(diag26, [V1, V2, V6, V5], [V1, V5, V3, V6])
    t3 = np.array([V1, V5, V6, V4])
    return np.hstack([t1, t2, t3])


def half_space_mesh_3d(
    n_nu: int = N_NU_3D,
    outer_radius: float = 12.0,
    n_phi: int | None = None,
    mu_c: float = MU_C,
    mu_first: float = 1.0,
    nu: np.ndarray | None = None,
    peak_width: float | None = None,
) -> Mesh3D:
    """3D mesh of the half domain ``z < 0, y >= 0`` (mirror plane ``y = 0``).

    Parameters
    ----------
    n_nu : int
        Cells over the quarter turn ``nu in [0, pi/2]``.
    outer_radius : float
        Equatorial radius ``R`` of the outer spheroid [units of a].
    n_phi : int, optional
        Azimuthal cells over ``phi in [0, pi]``; default ``2 n_nu`` (same
        angular step as in ``nu``).
    mu_c : float
        Grading length of the ``mu`` spacing.
    mu_first : float
        First ``mu`` step in units of the angular step (boundary-layer subdivision below 1).
    nu : ndarray, optional
        Explicit ``nu`` nodes (:func:`disk_aligned_nu`); ``n_phi`` still defaults to ``2 n_nu``.
    peak_width : float, optional
        Grade the ``mu`` nodes towards the surface (:func:`meridian_grid`): with
        ``disk_aligned_nu(..., peak=...)`` this refines towards the circle of that radius on
        the disk, where a moving contact's maximum sits on a cusp.

    Returns
    -------
    Mesh3D
    """
    grid = meridian_grid(n_nu, outer_radius, mu_c, mu_first, nu, peak_width, PEAK_MIN_STEP_3D)
    if n_phi is None:
        n_phi = 2 * n_nu
    if n_phi < 2:
        raise ValueError(f"n_phi must be >= 2, got {n_phi}")
    n_mu, m = grid.mu.size - 1, grid.nu.size
    n_nu = m - 1
    r, z = grid.rz()
    phi = np.linspace(0.0, np.pi, n_phi + 1)
    nk = n_phi + 1
    # unmerged 3D index of node (i, j, k)
    full = (np.arange((n_mu + 1) * m)[:, None] * nk + np.arange(nk)[None, :])  # (n2d, nk)
    tri = _grid_triangles(n_mu, n_nu)  # 2D node indices
    k = np.arange(n_phi)
    bottom = full[tri][:, :, k]  # (3, ntri, n_phi)
    topv = full[tri][:, :, k + 1]
    prisms = np.concatenate([bottom, topv], axis=0).reshape(6, -1)
    tets_full = _split_prisms(prisms)
    # merge the axis copies (j = 0): map every (i, 0, k) onto (i, 0, 0)
    i2d = np.arange((n_mu + 1) * m)
    on_axis = (i2d % m) == 0
    target = full.copy()
    target[on_axis, :] = full[on_axis, :1]
    target = target.ravel()
    keep_node = np.zeros(target.size, dtype=bool)
    keep_node[np.unique(target)] = True
    new_index = -np.ones(target.size, dtype=int)
    new_index[keep_node] = np.arange(keep_node.sum())
    tets = new_index[target[tets_full]]
    # drop tetrahedra collapsed on the axis (repeated vertices)
    srt = np.sort(tets, axis=0)
    ok = np.all(np.diff(srt, axis=0) > 0, axis=0)
    tets = tets[:, ok]
    # coordinates of the kept nodes
    rr = np.repeat(r.ravel(), nk)
    zz = np.repeat(z.ravel(), nk)
    pp = np.tile(phi, (n_mu + 1) * m)
    xyz = np.vstack([rr * np.cos(pp), rr * np.sin(pp), zz])
    xyz[1, np.tile(np.arange(nk), (n_mu + 1) * m) == 0] = 0.0
    xyz[1, np.tile(np.arange(nk), (n_mu + 1) * m) == n_phi] = 0.0
    p = xyz[:, keep_node]
    tets = _orient(p, tets)
    mesh = skfem.MeshTet(np.ascontiguousarray(p), np.ascontiguousarray(tets))

    ij_i = np.repeat(i2d // m, nk)[keep_node]
    ij_j = np.repeat(i2d % m, nk)[keep_node]
    ij_k = np.tile(np.arange(nk), (n_mu + 1) * m)[keep_node]
    nodes = np.arange(p.shape[1])
    disk_nodes = nodes[ij_i == 0]
    surface_nodes = nodes[(ij_i == 0) | (ij_j == m - 1)]
    outer_nodes = nodes[ij_i == n_mu]
    return Mesh3D(
        mesh=mesh,
        grid=grid,
        n_phi=n_phi,
        disk_nodes=disk_nodes,
        disk_facets=_facets_with_nodes(mesh, disk_nodes),
        outer_facets=_facets_with_nodes(mesh, outer_nodes),
        surface_facets=_facets_with_nodes(mesh, surface_nodes),
        surface_nodes=surface_nodes,
        grid_index=np.vstack([ij_i, ij_j, ij_k]),
        body=np.ones(mesh.nelements, dtype=int),
        outer_nodes_by_body={1: outer_nodes},
    )


def two_body_mesh_3d(
    n_nu: int = N_NU_3D,
    outer_radius: float = 12.0,
    n_phi: int | None = None,
    mu_c: float = MU_C,
    mu_first: float = 1.0,
    nu: np.ndarray | None = None,
) -> Mesh3D:
    """3D half-domain mesh (``y >= 0``) of two bodies joined only through the disk.

    Body 1 is :func:`half_space_mesh_3d` (``z < 0``), body 2 its mirror image in
    ``z`` (``z > 0``). They share the disk nodes; outside the disk each keeps its own
    copy of the plane ``z = 0`` (an insulating slit), as in :func:`two_body_meridian_mesh`.

    Returns
    -------
    Mesh3D
        ``body`` is 1 or 2 per element; ``outer_nodes_by_body`` and ``outer_facets``
        cover both bodies; ``disk_facets`` are the (interior) disk facets;
        ``grid_index`` of body-2 nodes is that of their mirror images.
    """
    lower = half_space_mesh_3d(n_nu, outer_radius, n_phi=n_phi, mu_c=mu_c, mu_first=mu_first, nu=nu)
    p1 = lower.mesh.p
    n1 = p1.shape[1]
    gi = lower.grid_index
    shared = gi[0] == 0  # the disk (mu = 0)
    copy = np.nonzero(~shared)[0]
    new = np.arange(n1)
    new[copy] = n1 + np.arange(copy.size)
    p2 = p1[:, copy] * np.array([[1.0], [1.0], [-1.0]])
    p = np.hstack([p1, p2])
    t1 = lower.mesh.t
    t2 = new[t1]
    t = _orient(p, np.hstack([t1, t2]))
    mesh = skfem.MeshTet(np.ascontiguousarray(p), np.ascontiguousarray(t), sort_t=False)
    body = np.concatenate([np.ones(t1.shape[1], int), 2 * np.ones(t2.shape[1], int)])
    outer1 = lower.outer_nodes_by_body[1]
    outer2 = new[outer1]
    disk_mask = np.zeros(mesh.nvertices, dtype=bool)
    disk_mask[lower.disk_nodes] = True
    disk_facets = np.nonzero(np.all(disk_mask[mesh.facets], axis=0))[0]
    grid_index = np.hstack([gi, gi[:, copy]])
    return Mesh3D(
        mesh=mesh,
        grid=lower.grid,
        n_phi=lower.n_phi,
        disk_nodes=lower.disk_nodes,
        disk_facets=disk_facets,
        outer_facets=np.concatenate([_facets_with_nodes(mesh, outer1), _facets_with_nodes(mesh, outer2)]),
        surface_facets=lower.surface_facets,
        surface_nodes=lower.surface_nodes,
        grid_index=grid_index,
        body=body,
        outer_nodes_by_body={1: outer1, 2: outer2},
    )
