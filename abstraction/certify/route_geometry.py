"""What a route's cells imply geometrically: the halo around them, and exit times.

:func:`halo_cells` finds the cells that may meet a neighbourhood of a route (the
cells whose vertex inputs a route law chooses besides the route's own), and
:func:`exit_time_bounds` bounds how long an affine closed-loop field takes to
leave a cell through its exit facet (docs/route_laws.md §3, Claim 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from abstraction.geometry.polytopes import simplex_distance
from abstraction.partition.simplicial import Partition

__all__ = ["halo_cells", "exit_time_bounds"]


def halo_cells(partition: Partition, cells: Any, radius: float) -> np.ndarray:
    """Cells not in ``cells`` that may meet the ``radius``-neighbourhood of their union.

    A superset, tight up to the cells' size: a cell ``c`` with centroid ``m_c`` and
    circumradius about it ``ρ_c = max_v ‖v − m_c‖`` is kept when ``dist(m_c, R) ≤
    radius + ρ_c`` (``R`` the union of the route's cells), which every cell that
    meets the neighbourhood satisfies (``dist(c, R) ≥ dist(m_c, R) − ρ_c``).
    Candidates come from cheaper supersets: centroids within ``radius + max_c ρ_c +
    ρ_r`` of a route cell's centroid ``m_r``, then within ``radius + ρ_c + max_r ρ_r``
    (both bound ``dist(m_c, m_r) ≤ dist(m_c, r) + ρ_r``).

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> from abstraction.partition import build_partition
    >>> part = build_partition(box([[0, 4], [0, 1]]), {}, max_cell_size=1.0)
    >>> near = halo_cells(part, [0], 0.0)
    >>> bool(set(near.tolist()) >= {int(c) for c in part.neighbours[0] if c >= 0})
    True
    """
    cells = np.asarray(cells, dtype=np.int64)
    pts = partition.points
    simp = partition.simplices
    centres, rho = partition.centres, partition.centre_radii
    if cells.size == 0:
        return np.zeros(0, dtype=np.int64)
    # candidates: centroids within radius + max ρ + the route cell's ρ of a route centroid
    tree = partition.centre_tree
    reach_all = radius + float(rho.max())
    found = tree.query_ball_point(centres[cells], reach_all + rho[cells])
    candidates = np.unique(np.fromiter((c for near in found for c in near), dtype=np.int64))
    others = np.setdiff1d(candidates, cells)
    route_tree = cKDTree(centres[cells])
    reach = radius + rho[others]  # keep c when dist(m_c, R) ≤ reach_c
    pairs = route_tree.query_ball_point(centres[others], reach + float(rho[cells].max()))
    keep = []
    for i, near in enumerate(pairs):
        if not near:
            continue
        c, m = int(others[i]), centres[others[i]]
        route = cells[near]
        lower = np.linalg.norm(centres[route] - m, axis=1) - rho[route]  # ≤ dist(m, r)
        upper = np.linalg.norm(pts[simp[route]] - m, axis=2).min(axis=1)  # ≥ dist(m, r)
        if (upper <= reach[i]).any():
            keep.append(c)
            continue
        unsure = route[lower <= reach[i]]
        if any(simplex_distance(pts[simp[r]], m) <= reach[i] for r in unsure):
            keep.append(c)
    return np.asarray(keep, dtype=np.int64)


def exit_time_bounds(
    normals: np.ndarray, velocity: np.ndarray, facets: np.ndarray, heights: np.ndarray
) -> np.ndarray:
    """Exit-time bounds of cells whose closed-loop field is affine: ``h / L(a, b)``.

    For cell ``c`` with exit facet ``j`` (opposite vertex ``j``) and height ``h``
    over it, ``a = n_j·ẋ(v_j)`` is the outward speed at the opposite vertex and
    ``b = min_{i≠j} n_j·ẋ(v_i)`` at the facet's vertices (both > 0 for a certified
    exit).  With ``d = λ_j h`` the distance to the exit plane, the field's
    barycentric form gives ``ḋ = −Σ_i λ_i n_j·ẋ(v_i) ≤ −((d/h) a + (1 − d/h) b)``,
    so the exit comes within ``∫_0^h dd / ((d/h) a + (1 − d/h) b) = h / L(a, b)``,
    ``L(a, b) = (a − b) / ln(a/b)`` the logarithmic mean (``L(a, a) = a``).  As
    ``L(a, b) ≥ min(a, b)``, this is never above Habets–van Schuppen's ``h /
    min_i n_j·ẋ(v_i)``, and much below it when only the opposite vertex is slow.
    ``inf`` for a staying cell (``facets = −1``).

    Examples
    --------
    >>> normals = np.array([[[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]]])  # facet 0: x = 1
    >>> velocity = np.array([[[0.01, 0.0], [1.0, 0.0], [1.0, 0.0]]])  # vertex 0 nearly still
    >>> float(exit_time_bounds(normals, velocity, np.array([0]), np.array([1.0]))[0].round(3))
    4.652
    """
    facets = np.asarray(facets, dtype=np.int64)
    exits = np.maximum(facets, 0)
    n_j = np.take_along_axis(normals, exits[:, None, None], axis=1)[:, 0, :]  # (C, n)
    s = np.einsum("cd,cid->ci", n_j, velocity)  # outward speed at each vertex
    k = s.shape[1]
    a = np.take_along_axis(s, exits[:, None], axis=1)[:, 0]
    b = np.where(np.arange(k)[None, :] == exits[:, None], np.inf, s).min(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = a / b - 1.0
        # L(a, b) = b r / log1p(r): no cancellation when a is close to b
        mean = np.where(np.abs(r) < 1e-12, 0.5 * (a + b), b * r / np.log1p(r))
        out = np.asarray(heights, dtype=float) / mean
    return np.where((facets >= 0) & (a > 0) & (b > 0), out, np.inf)
