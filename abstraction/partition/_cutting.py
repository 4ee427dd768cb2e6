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
a *global* order (longest split edge first, ties by index), so the induced
triangulation of a face shared by two simplices is the same from both sides.  After all crossing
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

import numpy as np

__all__ = [
    "Mesh",
    "kuhn_grid",
    "cubes_meeting",
    "cells_near",
    "cut",
    "settle",
    "keep_cells",
    "compact",
]


@dataclass(frozen=True, kw_only=True, eq=False)
class Mesh:
    """A simplicial mesh: ``points`` (P, n) and ``simplices`` (C, n+1) indices into them.

    ``origin[c]`` is the (C-order raveled) index of the grid cube cell ``c`` descends
    from; the grid has ``counts`` cubes per axis of side ``step`` from ``lo``.
    ``mark``, when set, restricts :func:`cut` to the marked cells (pieces inherit
    their parent's mark).
    """

    points: np.ndarray
    simplices: np.ndarray
    origin: np.ndarray
    lo: np.ndarray
    step: np.ndarray
    counts: np.ndarray
    mark: np.ndarray | None = None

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
    return Mesh(
        points=points,
        simplices=simplices,
        origin=origin,
        lo=lo,
        step=(hi - lo) / counts,
        counts=counts,
    )


def cubes_meeting(
    lo: np.ndarray, hi: np.ndarray, counts: np.ndarray, A: np.ndarray, b: np.ndarray, tol: float
) -> np.ndarray:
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
    """Indices (sorted) of the cells of every cube within two cubes of the box ``[lo, hi]``.

    While every point lies within half a grid step of its grid position (as
    :func:`abstraction.partition._mesh.snap_points` keeps them), a cell meeting the box descends
    from a cube within one cube of it, and a cell sharing an edge with that one from
    a neighbouring cube: the result holds both.
    """
    first = np.clip(np.floor((lo - mesh.lo) / mesh.step).astype(np.int64) - 2, 0, mesh.counts - 1)
    last = np.clip(np.floor((hi - mesh.lo) / mesh.step).astype(np.int64) + 2, 0, mesh.counts - 1)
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
    beyond: tuple[np.ndarray, np.ndarray] | None = None,
) -> Mesh:
    """Split the mesh so that the selected simplices lie on one side of ``normal·x = offset``.

    A straddling simplex is selected unless ``window``, ``beyond`` or ``mesh.mark``
    rules it out.  Other simplices that share a split edge are bisected too
    (conformity) but may still straddle.

    Parameters
    ----------
    mesh : Mesh
        When ``mesh.mark`` is set, only marked simplices are selected; pieces
        inherit the mark.
    normal : ndarray, shape (n,)
        Unit normal.
    offset : float
    tol : float
        Points with ``|normal·x − offset| <= tol`` count as on the hyperplane.
    window : (lo, hi), optional
        Only simplices whose bounding box meets this box (inflated by ``tol``).
    beyond : (A, b), optional
        Only simplices whose cross-section with the hyperplane (the hull of the
        crossing points of its edges and of its vertices on the hyperplane) is not
        entirely on the far side ``a_i·x − b_i >= −tol`` of one of these
        hyperplanes.  For a facet ``F = H ∩ {A x <= b}`` of a polytope, with ``(A,
        b)`` its other facets, this keeps every simplex whose cross-section meets
        the relative interior of ``F``.

    Returns
    -------
    Mesh
        The refined mesh: old points first, then one new
        point per split edge; each split simplex replaced by its first piece, the
        other pieces appended.

    Examples
    --------
    >>> mesh = kuhn_grid(np.zeros(2), np.ones(2), np.array([1, 1]), np.zeros((1, 2), int))
    >>> cut(mesh, np.array([1.0, 0.0]), 0.5, tol=1e-12).n_cells
    6
    """
    if window is None:
        near = np.arange(mesh.n_cells)
    else:
        near = cells_near(mesh, window[0] - tol, window[1] + tol)
    d = mesh.points @ normal - offset
    straddle, selected = _select(
        mesh.points, mesh.simplices, near, d, tol, window, beyond, mesh.mark
    )
    if selected.size == 0:
        return mesh
    return _bisect(mesh, straddle, selected, d, tol)


def _select(
    points: np.ndarray,
    simplices: np.ndarray,
    near: np.ndarray,
    d: np.ndarray,
    tol: float,
    window: tuple[np.ndarray, np.ndarray] | None,
    beyond: tuple[np.ndarray, np.ndarray] | None,
    mark: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The straddling cells among ``near``, and those selected for cutting (see :func:`cut`)."""
    cell_d = d[simplices[near]]
    straddle = near[(cell_d.max(axis=1) > tol) & (cell_d.min(axis=1) < -tol)]
    selected = straddle if mark is None else straddle[mark[straddle]]
    if selected.size and window is not None:
        corners = points[simplices[selected]]
        meets = (
            (corners.min(axis=1) <= window[1] + tol) & (corners.max(axis=1) >= window[0] - tol)
        ).all(axis=1)
        selected = selected[meets]
    if selected.size and beyond is not None and len(beyond[0]):
        selected = selected[_section_meets(points, simplices[selected], d, tol, *beyond)]
    return straddle, selected


def _crossing_edges(simplices: np.ndarray, d: np.ndarray, tol: float) -> tuple[np.ndarray, ...]:
    """End points ``(u, v)`` (``u < v``) of the edges of ``simplices`` crossing ``{d = 0}``."""
    pairs = _local_pairs(simplices.shape[1] - 1)
    ends = simplices[:, pairs]
    d0, d1 = d[ends[..., 0]], d[ends[..., 1]]
    crossing = ((d0 < -tol) & (d1 > tol)) | ((d0 > tol) & (d1 < -tol))
    lo_end = np.minimum(ends[..., 0], ends[..., 1])[crossing]
    hi_end = np.maximum(ends[..., 0], ends[..., 1])[crossing]
    return lo_end, hi_end


def _bisect(
    mesh: Mesh, straddle: np.ndarray, selected: np.ndarray, d: np.ndarray, tol: float
) -> Mesh:
    """Split every crossing edge of the selected simplices; bisect all simplices on them."""
    points, simplices = mesh.points, mesh.simplices
    n = points.shape[1]
    pairs = _local_pairs(n)
    lo_end, hi_end = _crossing_edges(simplices[selected], d, tol)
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
    # global bisection order: longest split edge first (ties by index), the same for
    # every simplex sharing a face, so the induced subdivisions of the face agree
    length = np.linalg.norm(points[v] - points[u], axis=1)
    rank = np.empty(len(keys), dtype=np.int64)
    rank[np.lexsort((keys, -length))] = np.arange(len(keys))
    order = np.argsort(
        np.where(is_split[rows_hit], rank[pos[rows_hit]], big), axis=1, kind="stable"
    )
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
        mark=None
        if mesh.mark is None
        else np.concatenate([mesh.mark, mesh.mark[affected[parent[~is_first]]]]),
    )


def _section_meets(
    points: np.ndarray, cells: np.ndarray, d: np.ndarray, tol: float, A: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """For each cell, whether its cross-section with ``{d = 0}`` is beyond none of ``A x >= b``."""
    n = points.shape[1]
    pairs = _local_pairs(n)
    u, v = cells[:, pairs[:, 0]], cells[:, pairs[:, 1]]
    du, dv = d[u], d[v]
    crossing = ((du < -tol) & (dv > tol)) | ((du > tol) & (dv < -tol))
    t = np.where(crossing, du / np.where(crossing, du - dv, 1.0), 0.0)[..., None]
    section = np.concatenate([points[u] + t * (points[v] - points[u]), points[cells]], axis=1)
    member = np.concatenate([crossing, np.abs(d[cells]) <= tol], axis=1)
    far = section @ A.T - b  # (S, pairs + n + 1, k)
    far = np.where(member[..., None], far, np.inf)
    return ~(far.min(axis=1) >= -tol).any(axis=1)


def settle(mesh: Mesh, A: np.ndarray, b: np.ndarray, bbox: np.ndarray, *, tol: float) -> Mesh:
    """Cut the cells near ``poly = {A x <= b}`` that are neither inside nor beyond a facet.

    "Near" means meeting ``bbox`` (shape ``(n, 2)``, the box of ``poly``).  Such a
    cell is cut by every facet hyperplane (nothing else selected), after which each
    of its pieces is on one side of every facet: inside, or beyond a facet.
    Afterwards every cell is inside ``poly``, beyond one of its facets, or outside
    its bounding box — in all but the first case it does not meet the interior of
    ``poly``.  Subdividing a cell keeps that (pieces of a cell inside, or disjoint
    from, a convex set are too).
    """
    lo, hi = bbox[:, 0] - tol, bbox[:, 1] + tol
    near = cells_near(mesh, lo, hi)
    cells = mesh.points[mesh.simplices[near]]  # (m, n+1, n)
    meets = ((cells.min(axis=1) <= hi) & (cells.max(axis=1) >= lo)).all(axis=1)
    near, cells = near[meets], cells[meets]
    dist = cells @ A.T - b  # (m, n+1, k)
    inside = (dist.max(axis=1) <= tol).all(axis=1)
    beyond = (dist.min(axis=1) >= -tol).any(axis=1)
    unsettled = near[~inside & ~beyond]
    if unsettled.size == 0:
        return mesh
    mark = np.zeros(mesh.n_cells, dtype=bool)
    mark[unsettled] = True
    mesh = replace(mesh, mark=mark)
    for a, beta in zip(A, b, strict=True):
        mesh = cut(mesh, a, float(beta), tol=tol, window=(lo, hi))
    return replace(mesh, mark=None)


def keep_cells(mesh: Mesh, mask: np.ndarray) -> Mesh:
    """The cells selected by ``mask`` (a boolean mask or an index array), points unchanged."""
    mark = None if mesh.mark is None else mesh.mark[mask]
    return replace(mesh, simplices=mesh.simplices[mask], origin=mesh.origin[mask], mark=mark)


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
    return replace(
        mesh,
        points=coords[head_order],
        simplices=renumber[rep[inverse.ravel()]].reshape(mesh.simplices.shape),
    )
