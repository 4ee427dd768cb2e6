"""The ε-robust, proposition-preserving, conforming simplicial partition.

A :class:`Partition` is a conforming simplicial mesh of the (already
ε-contracted) workspace: every cell is a simplex, cells have disjoint interiors
and cover the workspace, every interior facet of a cell is exactly a facet of
one neighbour (no hanging vertices, as the Habets–van Schuppen vertex
conditions on simplices require), and every cell lies inside or outside each
robust region, so its label (the set of names of the regions it lies in) is
exact.  That is the partition behind the FTS of the paper's Section 4 (the
discrete abstraction "T" whose product with the Büchi automaton is searched).

:func:`partition` builds one from a workspace polytope and named region
polytopes; the mesh algorithm lives in :mod:`abstraction.cutting` and
:mod:`abstraction.mesh`.  :func:`check_conforming` (from :mod:`abstraction.mesh`)
is a conformity diagnostic.  :class:`Partition` can also be built directly from
arrays (``points``, ``simplices``, ``labels``, ``region_names``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from abstraction.cutting import (
    Mesh,
    compact,
    cubes_meeting,
    cut,
    keep_cells,
    kuhn_grid,
    settle,
)
from abstraction.exceptions import DimensionError, GeometryError, PartitionLimitError
from abstraction.mesh import (
    BucketIndex,
    ConformityReport,
    boundary_points,
    bucket_index,
    check_conforming,
    neighbours,
    polytope_faces,
    snap_points,
)
from abstraction.regions import Polytope

__all__ = [
    "Partition",
    "FacetPlanes",
    "ConformityReport",
    "check_conforming",
    "partition",
]


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, kw_only=True)
class FacetPlanes:
    """The supporting hyperplanes of all cell facets.

    Facet ``i`` of cell ``c`` (opposite local vertex ``i``) is
    ``{x : normals[c, i] · x = offsets[c, i]}``; ``normals`` are unit and point out
    of the cell, so the cell is ``{x : normals[c] @ x <= offsets[c]}``.
    """

    normals: np.ndarray  # (C, n+1, n)
    offsets: np.ndarray  # (C, n+1)


@dataclass(frozen=True, kw_only=True, eq=False)
class Partition:
    """A conforming simplicial partition with exact region labels.

    Parameters
    ----------
    points : array_like, shape (P, n)
        Mesh vertices (``n >= 2``).  Stored read-only.
    simplices : array_like of int, shape (C, n+1)
        Cell ``c`` is ``conv(points[simplices[c]])``; each cell a non-degenerate simplex.
    labels : sequence of frozenset of str, length C
        ``labels[c]``: names of the regions cell ``c`` lies in.
    region_names : sequence of str
        All region names (labels only use these).

    Attributes
    ----------
    neighbours : ndarray of int, shape (C, n+1)
        ``neighbours[c, i]``: the cell sharing the facet opposite local vertex ``i``
        of ``c``; ``-1`` on the boundary.  Computed; a facet shared by more than
        two cells is an error.

    Examples
    --------
    >>> square = Partition(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
    ...                    simplices=[[0, 1, 2], [1, 3, 2]],
    ...                    labels=[{"a"}, set()], region_names=["a"])
    >>> square.neighbours.tolist()
    [[1, -1, -1], [-1, 0, -1]]
    >>> square.locate([[0.2, 0.2], [0.9, 0.9], [2.0, 0.0]]).tolist()
    [0, 1, -1]
    >>> square.cells_with("a").tolist(), square.volumes.tolist()
    ([0], [0.5, 0.5])
    """

    points: np.ndarray
    simplices: np.ndarray
    labels: tuple[frozenset[str], ...]
    region_names: tuple[str, ...]
    neighbours: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float, copy=True)
        if pts.ndim != 2 or pts.shape[0] == 0:
            raise GeometryError(f"Partition: points has shape {pts.shape}; give (P, n)")
        if not np.isfinite(pts).all():
            raise GeometryError("Partition: points hold NaN or inf; give finite coordinates")
        n = pts.shape[1]
        if n < 2:
            raise DimensionError(f"Partition: dimension {n}; partitions need n >= 2")
        simp = np.asarray(self.simplices)
        if simp.ndim != 2 or simp.shape[1] != n + 1 or simp.shape[0] == 0:
            raise DimensionError(
                f"Partition: simplices has shape {simp.shape}; give (C, {n + 1}) vertex "
                f"indices for {n}-D points"
            )
        if simp.dtype.kind not in "iu":
            if not np.array_equal(simp, np.round(simp)):
                raise GeometryError("Partition: simplices must hold integer point indices")
        simp = simp.astype(np.int64)
        if simp.min() < 0 or simp.max() >= len(pts):
            raise GeometryError(
                f"Partition: simplices name points outside 0..{len(pts) - 1}; check indices"
            )
        names = tuple(self.region_names)
        if len(set(names)) != len(names) or not all(isinstance(s, str) for s in names):
            raise GeometryError(f"Partition: region_names {names!r} must be distinct strings")
        labels = tuple(frozenset(lab) for lab in self.labels)
        if len(labels) != len(simp):
            raise GeometryError(
                f"Partition: {len(labels)} labels for {len(simp)} cells; give one per cell"
            )
        known = frozenset(names)
        for c, lab in enumerate(labels):
            if not lab <= known:
                raise GeometryError(
                    f"Partition: label of cell {c} names {sorted(lab - known)}, which are "
                    f"not in region_names {list(names)}"
                )
        object.__setattr__(self, "points", _readonly(pts))
        object.__setattr__(self, "simplices", _readonly(simp))
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "region_names", names)
        vol = self.volumes
        corners = pts[simp]
        longest = np.zeros(len(simp))
        for i in range(n + 1):
            for j in range(i + 1, n + 1):
                longest = np.maximum(longest, np.linalg.norm(corners[:, i] - corners[:, j], axis=1))
        flat = np.flatnonzero(vol * math.factorial(n) <= DEGENERACY_RATIO * longest**n)
        if flat.size:
            c = int(flat[0])
            raise GeometryError(
                f"Partition: cell {c} (points {simp[c].tolist()}) is degenerate (volume "
                f"{vol[c]:.3g}, longest edge {longest[c]:.3g}); every cell must be a "
                "full-dimensional simplex"
            )
        object.__setattr__(self, "neighbours", _readonly(neighbours(simp)))

    @property
    def n(self) -> int:
        """Dimension of the state space."""
        return int(self.points.shape[1])

    @property
    def n_cells(self) -> int:
        """Number of cells."""
        return int(self.simplices.shape[0])

    @cached_property
    def centres(self) -> np.ndarray:
        """Centroids of the cells, shape ``(C, n)``."""
        return _readonly(self.points[self.simplices].mean(axis=1))

    @cached_property
    def volumes(self) -> np.ndarray:
        """Cell volumes (areas in 2-D), shape ``(C,)``."""
        edges = self.points[self.simplices[:, 1:]] - self.points[self.simplices[:, :1]]
        return _readonly(np.abs(np.linalg.det(edges)) / math.factorial(self.n))

    @cached_property
    def _barycentric(self) -> np.ndarray:
        """Inverse edge matrices: ``λ_{1..n}(x) = inv[c] @ (x − v0)``, shape ``(C, n, n)``."""
        edges = self.points[self.simplices[:, 1:]] - self.points[self.simplices[:, :1]]
        return _readonly(np.linalg.inv(np.transpose(edges, (0, 2, 1))))

    def barycentric(self, cell: int | np.ndarray, x: Any) -> np.ndarray:
        """Barycentric coordinates of ``x`` (shape ``(..., n)``) in ``cell``, shape ``(..., n+1)``.

        ``cell`` and ``x`` broadcast: one cell and many points, or one point per cell.
        """
        pts = np.asarray(x, dtype=float)
        cells = np.asarray(cell)
        rel = pts - self.points[self.simplices[cells, 0]]
        lam = np.einsum("...ij,...j->...i", self._barycentric[cells], rel)
        return np.concatenate([1.0 - lam.sum(axis=-1, keepdims=True), lam], axis=-1)

    def facet_vertices(self, cell: int, i: int) -> np.ndarray:
        """Vertices of the facet of ``cell`` opposite its local vertex ``i``, shape ``(n, n)``."""
        local = [j for j in range(self.n + 1) if j != i]
        return self.points[self.simplices[cell, local]]

    @cached_property
    def _facet_planes(self) -> FacetPlanes:
        inv = self._barycentric  # rows: gradients of λ_1..λ_n
        grads = np.concatenate([-inv.sum(axis=1, keepdims=True), inv], axis=1)
        normals = -grads / np.linalg.norm(grads, axis=2, keepdims=True)
        k = self.n + 1
        on_facet = self.points[self.simplices[:, (np.arange(k) + 1) % k]]  # (C, n+1, n)
        offsets = np.einsum("cij,cij->ci", normals, on_facet)
        return FacetPlanes(normals=_readonly(normals), offsets=_readonly(offsets))

    def facet_planes(self) -> FacetPlanes:
        """Unit outward normals and offsets of every facet of every cell (vectorized).

        Examples
        --------
        >>> tri = Partition(points=[[0, 0], [1, 0], [0, 1]], simplices=[[0, 1, 2]],
        ...                 labels=[set()], region_names=[])
        >>> planes = tri.facet_planes()
        >>> planes.normals[0, 0].round(6).tolist(), round(float(planes.offsets[0, 0]), 6)
        ([0.707107, 0.707107], 0.707107)
        """
        return self._facet_planes

    @cached_property
    def _locate_index(self) -> BucketIndex:
        return bucket_index(self.points, self.simplices)

    def locate(self, x: Any, *, tol: float = 1e-10) -> int | np.ndarray:
        """The cell containing ``x``, or ``-1`` when no cell does.

        A point is in cell ``c`` when all its barycentric coordinates in ``c`` are
        ``>= -tol``.  A point on a facet shared by several cells gets the lowest
        cell index.  ``x`` of shape ``(n,)`` gives an int, ``(N, n)`` an int array.

        Examples
        --------
        >>> square = Partition(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
        ...                    simplices=[[0, 1, 2], [1, 3, 2]], labels=[set(), set()],
        ...                    region_names=[])
        >>> square.locate([0.5, 0.5]), square.locate([0.9, 0.8])
        (0, 1)
        """
        pts = np.asarray(x, dtype=float)
        if pts.ndim not in (1, 2) or pts.shape[-1] != self.n:
            raise DimensionError(
                f"Partition.locate: x has shape {pts.shape}; expected ({self.n},) or (N, {self.n})"
            )
        single = pts.ndim == 1
        pts = np.atleast_2d(pts)
        out = np.full(len(pts), -1, dtype=np.int64)
        point_of, cand = self._locate_index.candidates(pts)
        lam = self.barycentric(cand, pts[point_of])
        hit = lam.min(axis=1) >= -tol
        found = np.full(len(pts), np.iinfo(np.int64).max, dtype=np.int64)
        np.minimum.at(found, point_of[hit], cand[hit])
        located = found != np.iinfo(np.int64).max
        out[located] = found[located]
        return int(out[0]) if single else out

    def cells_with(self, name: str) -> np.ndarray:
        """Indices of the cells whose label contains region ``name``.

        Raises
        ------
        GeometryError
            When ``name`` is not one of :attr:`region_names`.
        """
        if name not in self.region_names:
            raise GeometryError(
                f"Partition.cells_with: no region named {name!r}; the regions are "
                f"{list(self.region_names)}"
            )
        return np.array([c for c, lab in enumerate(self.labels) if name in lab], dtype=np.int64)


#: A cell is degenerate when ``n! · volume <= DEGENERACY_RATIO · (longest edge)^n``.
DEGENERACY_RATIO = 1e-13

#: Before cutting, grid points move at most this fraction of the grid step onto nearby
#: region faces (:func:`abstraction.mesh.snap_points`).
SNAP_FRACTION = 0.25

#: When the cuts leave a numerically flat cell (regions' facets meeting the grid in a
#: near-degenerate way), the partition is rebuilt with the grid step reduced by 3.7 %,
#: up to this many grids in all, before giving up with an error.
GRID_ATTEMPTS = 4

def _check_inputs(workspace: Any, regions: Any, max_cell_size: Any, max_cells: Any) -> float:
    if not isinstance(workspace, Polytope):
        raise GeometryError(
            f"partition: workspace is a {type(workspace).__name__}; give a Polytope "
            "(e.g. abstraction.regions.box(...), ε-contracted)"
        )
    if not isinstance(regions, Mapping):
        raise GeometryError("partition: regions must be a mapping from names to Polytopes")
    for name, region in regions.items():
        if not isinstance(name, str):
            raise GeometryError(f"partition: region name {name!r} is not a string")
        if not isinstance(region, Polytope):
            raise GeometryError(
                f"partition: region {name!r} is a {type(region).__name__}; give a Polytope "
                "(a Ball becomes one through contract/expand or Ball.inscribed/circumscribed)"
            )
        if region.n != workspace.n:
            raise DimensionError(
                f"partition: region {name!r} is {region.n}-D but the workspace is "
                f"{workspace.n}-D; give regions of the workspace's dimension"
            )
    try:
        size = float(max_cell_size)
    except (TypeError, ValueError):
        raise GeometryError(f"partition: max_cell_size={max_cell_size!r} is not a number") from None
    if not math.isfinite(size) or size <= 0:
        raise GeometryError(f"partition: max_cell_size={max_cell_size!r}; give a finite size > 0")
    if isinstance(max_cells, bool) or not isinstance(max_cells, int | np.integer) or max_cells < 1:
        raise GeometryError(f"partition: max_cells={max_cells!r}; give a positive integer")
    return size


def _limit_error(count: int, max_cells: int, size: float, stage: str) -> PartitionLimitError:
    return PartitionLimitError(
        f"partition: {stage} {count} cells, more than max_cells={max_cells}; raise max_cells "
        f"or increase max_cell_size (now {size:g})"
    )


def _check_count(mesh: Mesh, max_cells: int, size: float, what: str) -> None:
    if mesh.n_cells > max_cells:
        raise _limit_error(mesh.n_cells, max_cells, size, f"cutting by {what} gave")


def _inside(points: np.ndarray, simplices: np.ndarray, region: Polytope, tol: float) -> np.ndarray:
    """Cells with every vertex on the inner side (within ``tol``) of every facet of ``region``."""
    lo, hi = region.bbox[:, 0] - tol, region.bbox[:, 1] + tol
    near = ((points >= lo) & (points <= hi)).all(axis=1)
    near_idx = np.flatnonzero(near)
    point_in = np.zeros(len(points), dtype=bool)
    point_in[near_idx] = (points[near_idx] @ region.A.T <= region.b + tol).all(axis=1)
    cell_in = point_in[simplices[:, 0]]
    for i in range(1, simplices.shape[1]):
        cell_in &= point_in[simplices[:, i]]
    return cell_in


def _grid_mesh(workspace: Polytope, step: float, size: float, max_cells: int,
               tol: float) -> Mesh:
    lo, hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    counts = np.maximum(1, np.ceil((hi - lo) / step - 1e-9)).astype(np.int64)
    per_cube = math.factorial(workspace.n)
    estimate = int(workspace.volume / float(np.prod((hi - lo) / counts)) * per_cube)
    total = int(np.prod(counts.astype(object)))
    if estimate > max_cells or total > 64 * max_cells:
        raise _limit_error(max(estimate, 1), max_cells, size, "the grid alone would need about")
    cubes = cubes_meeting(lo, hi, counts, workspace.A, workspace.b, tol)
    if len(cubes) * per_cube > max_cells:
        raise _limit_error(len(cubes) * per_cube, max_cells, size, "the grid has")
    return kuhn_grid(lo, hi, counts, cubes)


def partition(
    workspace: Polytope,
    regions: Mapping[str, Polytope],
    *,
    max_cell_size: float,
    max_cells: int = 500_000,
) -> Partition:
    """Conforming simplicial partition of ``workspace`` with exact region labels.

    The cells cover ``workspace`` (pass the ε-contracted workspace), have disjoint
    interiors, form a conforming mesh (every interior facet of a cell is a whole
    facet of one neighbour), each fits in an axis-aligned cube of side
    ``max_cell_size``, and each lies inside or outside each region, so
    ``labels[c] = {name : cell c ⊆ regions[name]}`` is exact.  Decisions use the
    tolerance ``tol = workspace.tol`` (``1e-9`` times the workspace's scale): a
    cell is inside a region when every vertex satisfies ``A x <= b + tol``, and
    every other cell has its interior disjoint from the region (all its vertices
    beyond one facet by ``-tol``, or its bounding box away from the region's).

    Algorithm (:mod:`abstraction.cutting`, :mod:`abstraction.mesh`):

    1. Kuhn triangulation of a grid over the workspace's bounding box with step
       ``max_cell_size / (1 + 2·SNAP_FRACTION)``; grid points within
       ``SNAP_FRACTION`` of a step of a vertex, (3-D) edge or facet of a polytope
       are moved onto it first (fewer slivers; a cell stays within its cube
       inflated by that much, hence the step).
    2. Cut by each facet hyperplane of the workspace, then drop the cells outside.
    3. For each region, cut by each facet hyperplane ``H`` the simplices whose
       cross-section with ``H`` meets the facet (edge bisection keeps the mesh
       conforming); then cut every cell that is still neither inside the region
       nor beyond one of its facets by all its facets.  A cell meeting the
       interior of a region without lying in it would cross a facet hyperplane at
       a point of that facet's relative interior, so step 3 leaves none.

    Thin cells are possible where region facets nearly meet.  When a cell comes
    out numerically flat, the grid step is reduced slightly and the partition
    rebuilt (deterministically, at most ``GRID_ATTEMPTS`` grids); if every attempt
    leaves one, a ``GeometryError`` says where — flat cells are never returned.

    Parameters
    ----------
    workspace : Polytope
        The (ε-contracted) workspace.
    regions : mapping of str to Polytope
        Named robust regions (e.g. ``{"a_in": contract(...), "b_near": expand(...)}``).
    max_cell_size : float
        Grid cube side bound; smaller means more, smaller cells.
    max_cells : int
        Hard limit on the number of cells.

    Raises
    ------
    PartitionLimitError
        The partition would have more than ``max_cells`` cells.
    GeometryError, DimensionError
        Malformed input.

    Examples
    --------
    >>> from abstraction.regions import box
    >>> part = partition(box([[0, 4], [0, 4]]), {"goal": box([[1, 2], [1, 3]])},
    ...                  max_cell_size=1.0)
    >>> goal = part.cells_with("goal")
    >>> round(float(part.volumes.sum()), 12), round(float(part.volumes[goal].sum()), 12)
    (16.0, 2.0)
    """
    size = _check_inputs(workspace, regions, max_cell_size, max_cells)
    tol = workspace.tol
    # grid points move up to SNAP_FRACTION of a step; cut points are convex combinations
    step = size / (1.0 + 2.0 * SNAP_FRACTION)
    for attempt in range(GRID_ATTEMPTS):
        mesh = _cut_mesh(workspace, regions, step * (1.0 - 0.037 * attempt), size, max_cells)
        flat = _flat_cell(mesh)
        if flat is None:
            break
    else:
        raise GeometryError(
            f"partition: cutting by the region facets left a numerically flat cell near "
            f"{np.round(flat, 6).tolist()} with {GRID_ATTEMPTS} slightly different grid steps "
            "(facets of the regions nearly meet there at a tiny angle or distance, or a "
            "region has a feature far smaller than max_cell_size); merge nearly coincident "
            "regions or vertices, or use fewer sides for balls and expansions"
        )
    names = tuple(regions)
    member = np.zeros((mesh.n_cells, len(names)), dtype=bool)
    for k, region in enumerate(regions.values()):
        member[:, k] = _inside(mesh.points, mesh.simplices, region, tol)
    distinct, which = np.unique(np.packbits(member, axis=1), axis=0, return_inverse=True)
    sets = [frozenset(nm for nm, bit in zip(names, row, strict=True) if bit)
            for row in np.unpackbits(distinct, axis=1, count=len(names)).astype(bool)]
    labels = tuple(sets[w] for w in which.ravel().tolist())
    return Partition(points=mesh.points, simplices=mesh.simplices, labels=labels,
                     region_names=names)


def _cut_mesh(workspace: Polytope, regions: Mapping[str, Polytope], step: float, size: float,
              max_cells: int) -> Mesh:
    """Steps 1–3 of :func:`partition` with the given grid step."""
    tol = workspace.tol
    mesh = _grid_mesh(workspace, step, size, max_cells, tol)
    targets = polytope_faces(workspace)
    for region in regions.values():
        targets.extend(polytope_faces(region))
    fixed = boundary_points(mesh.simplices, len(mesh.points))
    reach = SNAP_FRACTION * float(mesh.step.min())
    mesh = replace(mesh, points=snap_points(mesh.points, mesh.simplices, fixed, targets,
                                            reach=reach))
    for i in range(workspace.n_facets):
        others = (np.delete(workspace.A, i, axis=0), np.delete(workspace.b, i))
        mesh = cut(mesh, workspace.A[i], float(workspace.b[i]), tol=tol, beyond=others)
        _check_count(mesh, max_cells, size, "the workspace")
    mesh = settle(mesh, workspace.A, workspace.b, workspace.bbox, tol=tol)
    _check_count(mesh, max_cells, size, "the workspace")
    mesh = keep_cells(mesh, _inside(mesh.points, mesh.simplices, workspace, tol))
    ws_lo, ws_hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    for name, region in regions.items():
        what = f"region {name!r}"
        for i in range(region.n_facets):
            facet = region.facet_vertices(i)
            window = (np.maximum(facet.min(axis=0), ws_lo), np.minimum(facet.max(axis=0), ws_hi))
            if (window[0] > window[1] + tol).any():
                continue
            others = (np.delete(region.A, i, axis=0), np.delete(region.b, i))
            mesh = cut(mesh, region.A[i], float(region.b[i]), tol=tol, window=window,
                       beyond=others)
            _check_count(mesh, max_cells, size, what)
        mesh = settle(mesh, region.A, region.b, region.bbox, tol=tol)
        _check_count(mesh, max_cells, size, what)
    return compact(keep_cells(mesh, np.argsort(mesh.origin, kind="stable")))  # cube order


def _flat_cell(mesh: Mesh) -> np.ndarray | None:
    """Centroid of a numerically flat cell (see ``DEGENERACY_RATIO``), or ``None``."""
    corners = mesh.points[mesh.simplices]
    n = mesh.points.shape[1]
    longest = np.zeros(mesh.n_cells)
    for i in range(n + 1):
        for j in range(i + 1, n + 1):
            longest = np.maximum(longest, np.linalg.norm(corners[:, i] - corners[:, j], axis=1))
    volume = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1]))
    flat = np.flatnonzero(volume <= DEGENERACY_RATIO * longest**n)
    return corners[flat[0]].mean(axis=0) if flat.size else None
