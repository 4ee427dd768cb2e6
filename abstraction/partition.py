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
polytopes; the mesh algorithm lives in :mod:`abstraction.cutting`.
:func:`check_conforming` is an independent diagnostic used by the tests.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from abstraction.cutting import (
    BucketIndex,
    ConformityReport,
    Mesh,
    bucket_index,
    check_conforming,
    compact,
    cubes_meeting,
    cut,
    keep_cells,
    kuhn_grid,
)
from abstraction.exceptions import DimensionError, GeometryError, PartitionLimitError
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


def _facet_keys(simplices: np.ndarray) -> np.ndarray:
    """Sorted vertex tuples of every facet, shape ``(C·(n+1), n)``.

    Row ``c·(n+1)+i`` is the facet of cell ``c`` opposite its local vertex ``i``.
    """
    c, k = simplices.shape
    cols = np.array([[j for j in range(k) if j != i] for i in range(k)])
    facets = simplices[:, cols]  # (C, n+1, n)
    return np.sort(facets, axis=2).reshape(c * k, k - 1)


def _neighbours(simplices: np.ndarray) -> np.ndarray:
    """``neighbours[c, i]``: the cell sharing the facet opposite local vertex ``i`` (or -1)."""
    c, k = simplices.shape
    keys = _facet_keys(simplices)
    order = np.lexsort(keys.T[::-1])
    ordered = keys[order]
    same = (ordered[1:] == ordered[:-1]).all(axis=1)
    if (same[1:] & same[:-1]).any():
        j = int(np.flatnonzero(same[1:] & same[:-1])[0])
        cells = sorted({int(order[j]) // k, int(order[j + 1]) // k, int(order[j + 2]) // k})
        raise GeometryError(
            f"Partition: cells {cells} share the facet with vertices "
            f"{ordered[j].tolist()}; a facet bounds at most two cells of a partition "
            "(overlapping or duplicated cells?)"
        )
    first = order[:-1][same]
    second = order[1:][same]
    nb = np.full(c * k, -1, dtype=np.int64)
    nb[first] = second // k
    nb[second] = first // k
    return nb.reshape(c, k)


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
        scale = max(1.0, float(np.ptp(pts, axis=0).max()))
        flat = np.flatnonzero(vol <= 1e-14 * scale**n)
        if flat.size:
            c = int(flat[0])
            raise GeometryError(
                f"Partition: cell {c} (points {simp[c].tolist()}) is degenerate (volume "
                f"{vol[c]:.3g}); every cell must be a full-dimensional simplex"
            )
        object.__setattr__(self, "neighbours", _readonly(_neighbours(simp)))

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


def _grid_mesh(workspace: Polytope, size: float, max_cells: int, tol: float) -> Mesh:
    lo, hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    counts = np.maximum(1, np.ceil((hi - lo) / size - 1e-9)).astype(np.int64)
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
    interiors, form a conforming mesh, each fits in a grid cube of side
    ``max_cell_size`` and lies inside or outside each region, so
    ``labels[c] = {name : cell c ⊆ regions[name]}`` is exact.  Geometric decisions
    use the tolerance ``workspace.tol`` (``1e-9`` times the workspace's scale):
    "inside" means every vertex satisfies ``A x <= b + tol``.

    Algorithm (:mod:`abstraction.cutting`): Kuhn triangulation of the grid over
    the workspace's bounding box; cut by every facet hyperplane of the workspace;
    drop the cells outside it; cut by every facet hyperplane of every region,
    splitting only simplices near that facet (its bounding box).  A cell that meets
    the interior of a region ``X`` without lying in ``X`` would cross some facet
    hyperplane of ``X`` at a point of that facet, so it would have been split:
    hence every cell is inside or outside each region.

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
    >>> part.n_cells, round(float(part.volumes[part.cells_with("goal")].sum()), 12)
    (32, 2.0)
    """
    size = _check_inputs(workspace, regions, max_cell_size, max_cells)
    tol = workspace.tol
    mesh = _grid_mesh(workspace, size, max_cells, tol)
    for a, beta in zip(workspace.A, workspace.b, strict=True):
        mesh = cut(mesh, a, float(beta), tol=tol)
        if mesh.n_cells > max_cells:
            raise _limit_error(mesh.n_cells, max_cells, size, "cutting the workspace gave")
    mesh = keep_cells(mesh, _inside(mesh.points, mesh.simplices, workspace, tol))
    ws_lo, ws_hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    for name, region in regions.items():
        for i in range(region.n_facets):
            facet = region.facet_vertices(i)
            window = (np.maximum(facet.min(axis=0), ws_lo), np.minimum(facet.max(axis=0), ws_hi))
            if (window[0] > window[1] + tol).any():
                continue
            mesh = cut(mesh, region.A[i], float(region.b[i]), tol=tol, window=window)
            if mesh.n_cells > max_cells:
                raise _limit_error(
                    mesh.n_cells, max_cells, size, f"cutting by region {name!r} gave"
                )
    mesh = compact(keep_cells(mesh, np.argsort(mesh.origin, kind="stable")))  # cube order
    names = tuple(regions)
    bits = np.zeros(mesh.n_cells, dtype=np.int64)
    for k, region in enumerate(regions.values()):
        bits |= _inside(mesh.points, mesh.simplices, region, tol).astype(np.int64) << k
    distinct, which = np.unique(bits, return_inverse=True)
    sets = [frozenset(nm for k, nm in enumerate(names) if (int(m) >> k) & 1) for m in distinct]
    labels = tuple(sets[w] for w in which.ravel().tolist())
    return Partition(points=mesh.points, simplices=mesh.simplices, labels=labels,
                     region_names=names)
