"""The conforming simplicial partition with exact region labels, as data.

A :class:`Partition` is a conforming simplicial mesh of the (already
ε-contracted) workspace: every cell is a simplex, cells have disjoint interiors
and cover the workspace, every interior facet of a cell is exactly a facet of
one neighbour (no hanging vertices, as the Habets–van Schuppen vertex
conditions on simplices require), and every cell lies inside or outside each
robust region, so its label (the set of names of the regions it lies in) is
exact.  That is the partition behind the FTS of the paper's Section 4 (the
discrete abstraction "T" whose product with the Büchi automaton is searched).

:func:`~abstraction.partition.construction.build_partition` builds one from a
workspace polytope and named region polytopes; :class:`Partition` can also be
built directly from arrays (``points``, ``simplices``, ``labels``,
``region_names``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from abstraction.exceptions import DimensionError, GeometryError
from abstraction.partition._mesh import BucketIndex, bucket_index, neighbours

__all__ = ["Partition", "FacetPlanes", "DEGENERACY_RATIO"]

#: A cell is degenerate when ``n! · volume <= DEGENERACY_RATIO · (longest edge)^n``.
DEGENERACY_RATIO = 1e-13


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

    def __repr__(self) -> str:
        return (
            f"Partition({self.n_cells} cells, {len(self.points)} points in R^{self.n}, "
            f"regions {list(self.region_names)})"
        )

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
    def centre_radii(self) -> np.ndarray:
        """Largest distance from each cell's centroid to its vertices, shape ``(C,)``."""
        corners = self.points[self.simplices]
        return _readonly(np.linalg.norm(corners - self.centres[:, None, :], axis=2).max(axis=1))

    @cached_property
    def centre_tree(self) -> cKDTree:
        """A k-d tree of the cells' centroids (for neighbourhood queries)."""
        return cKDTree(self.centres)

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
