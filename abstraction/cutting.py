"""Conforming simplicial meshes cut by hyperplanes: the engine of the partition.

Used by :func:`abstraction.partition.partition`.

The mesh starts as the Kuhn (Freudenthal) triangulation of a grid: every cube
is split into ``n!`` simplices ``conv(k, k + e_σ(1), k + e_σ(1) + e_σ(2), …)``,
one per permutation ``σ``; the same rule in every cube makes the triangulation
conforming.

:func:`cut` then makes every selected simplex lie on one side of a hyperplane
``a·x = β`` by splitting mesh *edges* that cross it.  Splitting an edge bisects
every simplex containing it, so the mesh stays conforming in any dimension.  A
simplex with several split edges is bisected along them one after the other in
a *global* order (the index of the new point), so the induced triangulation of a
face shared by two simplices is the same from both sides.  After all crossing
edges of a simplex are split, each of its pieces lies on one side: a piece's
crossing edges are original crossing edges whose two end points it still has,
and the new points lie on the hyperplane.

Points within ``tol`` of the hyperplane count as on it (no split), which avoids
slivers thinner than ``tol``; "one side" is then meant up to ``tol``.
Everything is vectorized over the simplices; the output is deterministic.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from abstraction.partition import Partition
    from abstraction.polytope import Polytope

__all__ = [
    "Mesh",
    "kuhn_grid",
    "cubes_meeting",
    "cells_near",
    "cut",
    "keep_cells",
    "compact",
    "BucketIndex",
    "bucket_index",
    "ConformityReport",
    "check_conforming",
]


@dataclass(frozen=True, kw_only=True, eq=False)
class Mesh:
    """A simplicial mesh: ``points`` (P, n) and ``simplices`` (C, n+1) indices into them.

    ``origin[c]`` is the (C-order raveled) index of the grid cube cell ``c`` descends
    from.  The grid has
    ``counts`` cubes per axis of side ``step`` from ``lo``.
    """

    points: np.ndarray
    simplices: np.ndarray
    origin: np.ndarray
    lo: np.ndarray
    step: np.ndarray
    counts: np.ndarray

    @property
    def n_cells(self) -> int:
        """Number of simplices."""
        return int(self.simplices.shape[0])


def _kuhn_offsets(n: int) -> np.ndarray:
    """Corner offsets of the ``n!`` Kuhn simplices of the unit cube, shape (n!, n+1, n)."""
    out = []
    for perm in itertools.permutations(range(n)):
        corner = np.zeros(n, dtype=np.int64)
        verts = [corner.copy()]
        for axis in perm:
            corner[axis] = 1
            verts.append(corner.copy())
        out.append(verts)
    return np.array(out, dtype=np.int64)


def kuhn_grid(lo: np.ndarray, hi: np.ndarray, counts: np.ndarray, cubes: np.ndarray) -> Mesh:
    """Kuhn triangulation of the selected cubes of a grid over the box ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : ndarray, shape (n,)
        The box.
    counts : ndarray of int, shape (n,)
        Cubes per axis.
    cubes : ndarray of int, shape (K, n)
        Integer corner indices of the cubes to triangulate, in C order of their
        raveled index.

    Returns
    -------
    Mesh
        ``K · n!`` simplices; only the grid points they use, in first-use order.

    Examples
    --------
    >>> mesh = kuhn_grid(np.zeros(2), np.ones(2), np.array([1, 1]), np.zeros((1, 2), int))
    >>> mesh.simplices.tolist()
    [[0, 1, 2], [0, 3, 2]]
    """
    n = lo.size
    offsets = _kuhn_offsets(n)
    grid_idx = cubes[:, None, None, :] + offsets[None]  # (K, n!, n+1, n)
    flat = np.ravel_multi_index(tuple(np.moveaxis(grid_idx, -1, 0)), tuple(counts + 1))
    flat = flat.reshape(-1, n + 1)
    used, first = np.unique(flat, return_index=True)
    order = np.argsort(first, kind="stable")
    renumber = np.empty(len(used), dtype=np.int64)
    renumber[order] = np.arange(len(used))
    simplices = renumber[np.searchsorted(used, flat)]
    ijk = np.stack(np.unravel_index(used[order], tuple(counts + 1)), axis=1)
    points = lo + (hi - lo) * ijk / counts
    points = np.where(ijk == counts, hi, points)
    cube_id = np.ravel_multi_index(tuple(cubes.T), tuple(counts))
    origin = np.repeat(cube_id, len(offsets))
    return Mesh(points=points, simplices=simplices, origin=origin, lo=lo,
                step=(hi - lo) / counts, counts=counts)


def cubes_meeting(lo: np.ndarray, hi: np.ndarray, counts: np.ndarray, A: np.ndarray,
                  b: np.ndarray, tol: float) -> np.ndarray:
    """Corner indices (C order) of the grid cubes not cut off by a single facet of ``A x <= b``.

    A superset of the cubes meeting the polytope: a cube is dropped only when all
    its corners are beyond one facet hyperplane by more than ``tol``.
    """
    n = lo.size
    step = (hi - lo) / counts
    ijk = np.stack(np.unravel_index(np.arange(int(np.prod(counts))), tuple(counts)), axis=1)
    corner_offsets = np.array(np.meshgrid(*[[0, 1]] * n, indexing="ij")).reshape(n, -1).T
    corners = lo + step * (ijk[:, None, :] + corner_offsets[None])  # (K, 2^n, n)
    keep = np.ones(len(ijk), dtype=bool)
    for a, beta in zip(A, b, strict=True):
        keep &= (corners @ a - beta).min(axis=1) <= tol
    return ijk[keep]


def cells_near(mesh: Mesh, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Indices (sorted) of the cells of every cube within one cube of the box ``[lo, hi]``.

    A superset of the cells meeting the box and of every cell sharing an edge with one.
    """
    first = np.clip(np.floor((lo - mesh.lo) / mesh.step).astype(np.int64) - 1, 0,
                    mesh.counts - 1)
    last = np.clip(np.floor((hi - mesh.lo) / mesh.step).astype(np.int64) + 1, 0,
                   mesh.counts - 1)
    if (first > last).any():
        return np.zeros(0, dtype=np.int64)
    wanted = np.zeros(tuple(mesh.counts), dtype=bool)
    wanted[tuple(slice(a, b + 1) for a, b in zip(first, last, strict=True))] = True
    return np.flatnonzero(wanted.ravel()[mesh.origin])


_PAIRS_CACHE: dict[int, np.ndarray] = {}


def _local_pairs(n: int) -> np.ndarray:
    if n not in _PAIRS_CACHE:
        _PAIRS_CACHE[n] = np.array(list(itertools.combinations(range(n + 1), 2)), dtype=np.int64)
    return _PAIRS_CACHE[n]


def cut(
    mesh: Mesh,
    normal: np.ndarray,
    offset: float,
    *,
    tol: float,
    window: tuple[np.ndarray, np.ndarray] | None = None,
) -> Mesh:
    """Split the mesh so that the selected simplices lie on one side of ``normal·x = offset``.

    Parameters
    ----------
    mesh : Mesh
    normal : ndarray, shape (n,)
        Unit normal.
    offset : float
    tol : float
        Points with ``|normal·x − offset| <= tol`` count as on the hyperplane.
    window : (lo, hi), optional
        Only simplices whose bounding box meets this box (inflated by ``tol``) are
        selected (all straddling simplices when omitted).  Other simplices that
        share a split edge are bisected too (conformity) but may still straddle.

    Returns
    -------
    Mesh
        The refined mesh: old points first, then one new point per split edge;
        each split simplex replaced by its first piece, the other pieces appended.

    Examples
    --------
    >>> mesh = kuhn_grid(np.zeros(2), np.ones(2), np.array([1, 1]), np.zeros((1, 2), int))
    >>> cut(mesh, np.array([1.0, 0.0]), 0.5, tol=1e-12).n_cells
    6
    """
    points, simplices = mesh.points, mesh.simplices
    n = points.shape[1]
    d = points @ normal - offset
    if window is None:
        cand = np.arange(len(simplices))
    else:
        cand = cells_near(mesh, window[0] - tol, window[1] + tol)
    cell_d = d[simplices[cand]]
    straddle = cand[(cell_d.max(axis=1) > tol) & (cell_d.min(axis=1) < -tol)]
    if straddle.size == 0:
        return mesh
    selected = straddle
    if window is not None:
        corners = points[simplices[straddle]]
        meets = ((corners.min(axis=1) <= window[1] + tol)
                 & (corners.max(axis=1) >= window[0] - tol)).all(axis=1)
        selected = straddle[meets]
        if selected.size == 0:
            return mesh
    pairs = _local_pairs(n)
    ends = simplices[selected][:, pairs]  # (S, n_pairs, 2)
    d0, d1 = d[ends[..., 0]], d[ends[..., 1]]
    crossing = ((d0 < -tol) & (d1 > tol)) | ((d0 > tol) & (d1 < -tol))
    lo_end = np.minimum(ends[..., 0], ends[..., 1])[crossing]
    hi_end = np.maximum(ends[..., 0], ends[..., 1])[crossing]
    n_points = len(points)
    keys = np.unique(lo_end * n_points + hi_end)
    u, v = keys // n_points, keys % n_points
    t = (d[u] / (d[u] - d[v]))[:, None]
    new_points = points[u] + t * (points[v] - points[u])
    new_index = n_points + np.arange(len(keys))

    # every straddling simplex that contains a split edge is bisected (conformity)
    ends = simplices[straddle][:, pairs]
    lo_end = np.minimum(ends[..., 0], ends[..., 1])
    hi_end = np.maximum(ends[..., 0], ends[..., 1])
    edge_keys = lo_end * n_points + hi_end
    pos = np.clip(np.searchsorted(keys, edge_keys), 0, len(keys) - 1)
    is_split = keys[pos] == edge_keys
    rows_hit = np.flatnonzero(is_split.any(axis=1))
    affected = straddle[rows_hit]
    big = np.iinfo(np.int64).max
    mid = np.where(is_split[rows_hit], new_index[pos[rows_hit]], big)
    order = np.argsort(mid, axis=1, kind="stable")
    rounds = int(is_split[rows_hit].sum(axis=1).max())
    order = order[:, :rounds]
    rows = np.arange(len(affected))[:, None]
    edge_mid = mid[rows, order]
    edge_u = lo_end[rows_hit][rows, order]
    edge_v = hi_end[rows_hit][rows, order]

    pieces = simplices[affected]
    parent = np.arange(len(affected))
    for r in range(rounds):
        m, eu, ev = edge_mid[parent, r], edge_u[parent, r], edge_v[parent, r]
        has = (m != big) & (pieces == eu[:, None]).any(axis=1) & (pieces == ev[:, None]).any(axis=1)
        if not has.any():
            continue
        split = pieces[has]
        first = np.where(split == ev[has, None], m[has, None], split)
        second = np.where(split == eu[has, None], m[has, None], split)
        pieces = np.concatenate([pieces[~has], first, second])
        parent = np.concatenate([parent[~has], parent[has], parent[has]])

    # the first piece of each affected cell takes its slot, the others are appended
    is_first = np.ones(len(parent), dtype=bool)
    by_parent = np.argsort(parent, kind="stable")
    is_first[by_parent[1:]] = parent[by_parent[1:]] != parent[by_parent[:-1]]
    out = np.concatenate([simplices, pieces[~is_first]])
    out[affected[parent[is_first]]] = pieces[is_first]
    return Mesh(
        points=np.concatenate([points, new_points]),
        simplices=out,
        origin=np.concatenate([mesh.origin, mesh.origin[affected[parent[~is_first]]]]),
        lo=mesh.lo,
        step=mesh.step,
        counts=mesh.counts,
    )


def keep_cells(mesh: Mesh, mask: np.ndarray) -> Mesh:
    """The cells selected by ``mask`` (a boolean mask or an index array), points unchanged."""
    return replace(mesh, simplices=mesh.simplices[mask], origin=mesh.origin[mask])


def compact(mesh: Mesh) -> Mesh:
    """Drop unused points and merge exactly equal ones, keeping first-use order."""
    flat = mesh.simplices.ravel()
    used, first, inverse = np.unique(flat, return_index=True, return_inverse=True)
    coords = mesh.points[used]
    order = np.lexsort(coords.T[::-1])
    dup = np.zeros(len(used), dtype=bool)
    dup[order[1:]] = (coords[order[1:]] == coords[order[:-1]]).all(axis=1)
    rep = np.arange(len(used))
    if dup.any():  # map each duplicate to the head of its run of equal points
        head = np.maximum.accumulate(np.where(dup[order], 0, np.arange(len(used))))
        rep[order] = order[head]
    first_use = np.full(len(used), np.iinfo(np.int64).max)
    np.minimum.at(first_use, rep, first)
    heads = np.flatnonzero(rep == np.arange(len(used)))
    head_order = heads[np.argsort(first_use[heads], kind="stable")]
    renumber = np.empty(len(used), dtype=np.int64)
    renumber[head_order] = np.arange(len(head_order))
    return replace(mesh, points=coords[head_order],
                   simplices=renumber[rep[inverse.ravel()]].reshape(mesh.simplices.shape))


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
    return BucketIndex(origin=lo_all, side=side, shape=shape, indptr=indptr,
                       cells=cell_ids[order], tol=tol)


@dataclass(frozen=True, kw_only=True)
class ConformityReport:
    """Result of :func:`check_conforming`.

    Attributes
    ----------
    n_interior_facets, n_boundary_facets : int
        Facets shared by two cells (counted once) and facets of one cell.
    folded_facets : ndarray of int, shape (k, 2)
        ``(cell, i)`` whose neighbour across facet ``i`` lies on the same side.
    stray_boundary_facets : ndarray of int, shape (k, 2)
        ``(cell, i)`` with no neighbour but not on the workspace boundary (a
        hanging vertex or a hole); empty when no workspace was given.
    volume_gap : float or None
        ``(Σ cell volumes − workspace volume) / workspace volume``.
    """

    n_interior_facets: int
    n_boundary_facets: int
    folded_facets: np.ndarray
    stray_boundary_facets: np.ndarray
    volume_gap: float | None

    @property
    def ok(self) -> bool:
        """No folded or stray facet, and (when checked) the volumes add up to 1e-9."""
        return (
            self.folded_facets.size == 0
            and self.stray_boundary_facets.size == 0
            and (self.volume_gap is None or abs(self.volume_gap) <= 1e-9)
        )


def check_conforming(part: Partition, workspace: Polytope | None = None,
                     *, tol: float | None = None) -> ConformityReport:
    """Diagnose a partition: folded neighbours, stray boundary facets, volume coverage.

    A partition built by :func:`partition` is conforming iff every facet either
    has a neighbour on its other side or lies on a facet of the workspace.  (Each
    facet bounds at most two cells: :class:`Partition` rejects more.)

    Parameters
    ----------
    part : Partition
    workspace : Polytope, optional
        When given, boundary facets must lie on its boundary and the cell volumes
        must add up to its volume.
    tol : float, optional
        Distance tolerance (default ``workspace.tol`` or ``1e-9`` times the scale).

    Examples
    --------
    >>> from abstraction.partition import partition
    >>> from abstraction.regions import box
    >>> report = check_conforming(partition(box([[0, 1], [0, 1]]), {}, max_cell_size=0.5),
    ...                           box([[0, 1], [0, 1]]))
    >>> report.ok, report.n_boundary_facets
    (True, 8)
    """
    if tol is None:
        scale = max(1.0, float(np.abs(part.points).max()))
        tol = workspace.tol if workspace is not None else 1e-9 * scale
    planes = part.facet_planes()
    nb = part.neighbours
    cells, local = np.nonzero(nb >= 0)
    others = nb[cells, local]
    facet_sum = part.simplices[cells].sum(axis=1) - part.simplices[cells, local]
    apex = part.simplices[others].sum(axis=1) - facet_sum
    height = (np.einsum("ij,ij->i", planes.normals[cells, local], part.points[apex])
              - planes.offsets[cells, local])
    folded = np.stack([cells, local], axis=1)[height <= tol]
    bcells, blocal = np.nonzero(nb < 0)
    stray = np.zeros((0, 2), dtype=np.int64)
    gap = None
    if workspace is not None:
        k = part.n + 1
        cols = np.array([[j for j in range(k) if j != i] for i in range(k)])
        verts = part.points[part.simplices[bcells][np.arange(len(bcells))[:, None],
                                                   cols[blocal]]]  # (B, n, n)
        dist = np.abs(np.einsum("bvn,fn->bvf", verts, workspace.A) - workspace.b)
        on_some = (dist <= tol).all(axis=1).any(axis=1)
        stray = np.stack([bcells, blocal], axis=1)[~on_some]
        gap = float((part.volumes.sum() - workspace.volume) / workspace.volume)
    return ConformityReport(
        n_interior_facets=int(len(cells) // 2),
        n_boundary_facets=int(len(bcells)),
        folded_facets=folded,
        stray_boundary_facets=stray,
        volume_gap=gap,
    )
