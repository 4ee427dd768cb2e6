"""Mesh topology, quality and look-up helpers for simplicial partitions.

* :func:`neighbours` — facet adjacency of a simplicial mesh (sorted facet tuples).
* :func:`snap_points` — before cutting, move interior grid points onto nearby
  faces (vertices, edges, facets) of the polytopes, so that the cuts of
  ``_cutting`` do not create slivers next to grid points.
* :class:`BucketIndex` — a uniform bucket grid for point location.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from abstraction.exceptions import GeometryError
from abstraction.geometry.polytopes import Polytope

__all__ = [
    "neighbours",
    "FaceTarget",
    "polytope_faces",
    "snap_points",
    "boundary_points",
    "BucketIndex",
    "bucket_index",
]


def _facet_keys(simplices: np.ndarray) -> np.ndarray:
    """Sorted vertex tuples of every facet, shape ``(C·(n+1), n)``.

    Row ``c·(n+1)+i`` is the facet of cell ``c`` opposite its local vertex ``i``.
    """
    c, k = simplices.shape
    cols = np.array([[j for j in range(k) if j != i] for i in range(k)])
    facets = simplices[:, cols]  # (C, n+1, n)
    return np.sort(facets, axis=2).reshape(c * k, k - 1)


def neighbours(simplices: np.ndarray) -> np.ndarray:
    """``neighbours[c, i]``: the cell sharing the facet opposite local vertex ``i`` (or -1).

    Examples
    --------
    >>> neighbours(np.array([[0, 1, 2], [1, 3, 2]])).tolist()  # two triangles of a square
    [[1, -1, -1], [-1, 0, -1]]
    """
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


@dataclass(frozen=True, kw_only=True, eq=False)
class FaceTarget:
    """An affine face ``{x : normals @ x = offsets}``; ``[lo, hi]`` bounds the face."""

    normals: np.ndarray
    offsets: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def polytope_faces(poly: Polytope) -> list[FaceTarget]:
    """The vertices, (in 3-D) edges, and facets of ``poly``, in that order."""
    n = poly.n
    faces = [FaceTarget(normals=np.eye(n), offsets=v, lo=v, hi=v) for v in poly.vertices]
    inc = poly.incidence
    if n == 3:
        common = inc.astype(np.int64) @ inc.T.astype(np.int64)
        for i, j in zip(*np.nonzero(np.triu(common >= 2, k=1)), strict=True):
            ends = poly.vertices[inc[i] & inc[j]]
            faces.append(
                FaceTarget(
                    normals=poly.A[[i, j]],
                    offsets=poly.b[[i, j]],
                    lo=ends.min(axis=0),
                    hi=ends.max(axis=0),
                )
            )
    for i in range(poly.n_facets):
        verts = poly.vertices[inc[i]]
        faces.append(
            FaceTarget(
                normals=poly.A[i : i + 1],
                offsets=poly.b[i : i + 1],
                lo=verts.min(axis=0),
                hi=verts.max(axis=0),
            )
        )
    return faces


def _signed_volumes(points: np.ndarray, simplices: np.ndarray) -> np.ndarray:
    edges = points[simplices[:, 1:]] - points[simplices[:, :1]]
    return np.linalg.det(edges)


def boundary_points(simplices: np.ndarray, n_points: int) -> np.ndarray:
    """Mask of the points on the boundary of the mesh (on a facet of one simplex only)."""
    k = simplices.shape[1]
    cells, local = np.nonzero(neighbours(simplices) < 0)
    cols = np.array([[j for j in range(k) if j != i] for i in range(k)])
    out = np.zeros(n_points, dtype=bool)
    out[simplices[cells[:, None], cols[local]].ravel()] = True
    return out


def snap_points(
    points: np.ndarray,
    simplices: np.ndarray,
    fixed: np.ndarray,
    targets: Sequence[FaceTarget],
    *,
    reach: float,
    min_volume_ratio: float = 0.1,
) -> np.ndarray:
    """Move interior mesh points onto nearby faces, keeping every cell well shaped.

    For each target in order, every point not ``fixed`` and not yet used, within
    ``reach`` of the target's affine hull and projecting into its bounding box,
    is projected onto it (and is then used).  With the mesh boundary ``fixed``, a
    move is undone (repeatedly, until none is left) for every point
    of a cell whose signed volume dropped below ``min_volume_ratio`` times its
    original, so the mesh stays a conforming triangulation of the same domain.
    This changes no connectivity; it only lets the later cuts find grid points
    already on the hyperplanes, so they split fewer edges close to a vertex.

    Returns
    -------
    ndarray
        The new point coordinates (same shape as ``points``).
    """
    out = points.copy()
    used = fixed.copy()
    for tgt in targets:
        near = ((out >= tgt.lo - reach) & (out <= tgt.hi + reach)).all(axis=1) & ~used
        cand = np.flatnonzero(near)
        if cand.size == 0:
            continue
        x = out[cand]
        resid = x @ tgt.normals.T - tgt.offsets
        gram = tgt.normals @ tgt.normals.T
        proj = x - np.linalg.solve(gram, resid.T).T @ tgt.normals
        dist = np.linalg.norm(proj - x, axis=1)
        slack = 1e-12 * (1.0 + np.abs(proj).max())
        hit = (dist <= reach) & ((proj >= tgt.lo - slack) & (proj <= tgt.hi + slack)).all(axis=1)
        out[cand[hit]] = proj[hit]
        used[cand[hit]] = True
    moved = np.flatnonzero((out != points).any(axis=1))
    if moved.size == 0:
        return out
    touched = np.flatnonzero(np.isin(simplices, moved).any(axis=1))
    before = _signed_volumes(points, simplices[touched])
    while True:
        after = _signed_volumes(out, simplices[touched])
        bad = after * np.sign(before) < min_volume_ratio * np.abs(before)
        if not bad.any():
            return out
        undo = np.unique(simplices[touched[bad]])
        out[undo] = points[undo]


@dataclass(frozen=True, kw_only=True, eq=False)
class BucketIndex:
    """Uniform bucket grid over a mesh: bucket → cells whose inflated bbox meets it.

    ``cells[indptr[k]:indptr[k+1]]`` are the cells of bucket ``k`` (C-order index
    of a grid of ``shape`` buckets of side ``side`` from ``origin``).
    """

    origin: np.ndarray
    side: float
    shape: np.ndarray
    indptr: np.ndarray
    cells: np.ndarray
    tol: float

    def candidates(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pairs ``(point_of, cell)``: every cell that may contain each finite point of ``pts``."""
        finite = np.isfinite(pts).all(axis=1)
        grid = np.floor((np.where(finite[:, None], pts, 0.0) - self.origin) / self.side)
        margin = np.ceil(self.tol / self.side)
        inside = finite & ((grid >= -margin) & (grid <= self.shape - 1 + margin)).all(axis=1)
        which = np.flatnonzero(inside)
        grid = np.clip(grid[which].astype(np.int64), 0, self.shape - 1)
        bucket = np.ravel_multi_index(tuple(grid.T), tuple(self.shape))
        start, stop = self.indptr[bucket], self.indptr[bucket + 1]
        counts = stop - start
        rank = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        return np.repeat(which, counts), self.cells[np.repeat(start, counts) + rank]


def bucket_index(points: np.ndarray, simplices: np.ndarray) -> BucketIndex:
    """A :class:`BucketIndex` with buckets about the size of a typical cell."""
    n = points.shape[1]
    corners = points[simplices]
    lo_all, hi_all = points.min(axis=0), points.max(axis=0)
    tol = 1e-9 * max(1.0, float(np.abs(points).max()))
    side = float(np.median((corners.max(axis=1) - corners.min(axis=1)).max(axis=1)))
    side = max(side, float((hi_all - lo_all).max()) / 2048.0, tol)
    shape = np.maximum(1, np.ceil((hi_all - lo_all) / side).astype(np.int64))
    lo = np.clip(((corners.min(axis=1) - tol - lo_all) // side).astype(np.int64), 0, shape - 1)
    hi = np.clip(((corners.max(axis=1) + tol - lo_all) // side).astype(np.int64), 0, shape - 1)
    span = hi - lo + 1
    counts = span.prod(axis=1)
    cell_ids = np.repeat(np.arange(len(simplices)), counts)
    rank = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    offset = np.zeros((len(rank), n), dtype=np.int64)
    sp = span[cell_ids]
    for d in range(n - 1, -1, -1):
        offset[:, d] = rank % sp[:, d]
        rank = rank // sp[:, d]
    bucket = np.ravel_multi_index(tuple((lo[cell_ids] + offset).T), tuple(shape))
    order = np.lexsort((cell_ids, bucket))
    indptr = np.zeros(int(shape.prod()) + 1, dtype=np.int64)
    np.cumsum(np.bincount(bucket, minlength=int(shape.prod())), out=indptr[1:])
    return BucketIndex(
        origin=lo_all, side=side, shape=shape, indptr=indptr, cells=cell_ids[order], tol=tol
    )
