"""Simplices for the runtime: barycentric coordinates, nearest points, point location.

numpy only (the runtime must not load scipy.optimize, Spot or matplotlib).  The
solver's own executor uses :func:`nearest_in_simplex` and :func:`remaining_table`
too, so the exported controller computes exactly what the solver computed.

Examples
--------
>>> import numpy as np
>>> tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
>>> nearest_in_simplex(tri, np.array([1.0, 1.0])).round(12).tolist()
[0.5, 0.5]
>>> simplex_distance(tri, [0.2, 0.2])
0.0
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "barycentric_inverse",
    "nearest_in_simplex",
    "simplex_distance",
    "CellLocator",
    "remaining_table",
]


def barycentric_inverse(corners: np.ndarray) -> np.ndarray:
    """Per simplex, ``T`` with ``λ(y) = T @ (y, 1)``: the inverse of ``[Vᵀ; 1ᵀ]``.

    ``corners`` has shape ``(C, n+1, n)``; the result ``(C, n+1, n+1)``.
    """
    V = np.asarray(corners, dtype=float)
    system = np.concatenate([V, np.ones(V.shape[:2] + (1,))], axis=2)
    return np.linalg.inv(np.transpose(system, (0, 2, 1)))


def nearest_in_simplex(V: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The point of the simplex with vertices ``V`` (rows) nearest to ``y`` (Euclidean).

    The projection onto the affine hull when its barycentric coordinates are all
    ≥ 0; otherwise the nearest point lies on a face opposite a vertex with a
    negative coordinate, and the search recurses there (exact up to round-off).
    """
    V = np.asarray(V, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(V) == 1:
        return V[0].copy()
    E = (V[1:] - V[0]).T  # (n, k)
    coef, *_ = np.linalg.lstsq(E, y - V[0], rcond=None)
    lam = np.r_[1.0 - coef.sum(), coef]
    if (lam >= -1e-12).all():
        return V[0] + E @ coef
    best, best_d = V[0], np.inf
    for i in np.flatnonzero(lam < 0):
        p = nearest_in_simplex(np.delete(V, i, axis=0), y)
        d = float((p - y) @ (p - y))
        if d < best_d:
            best, best_d = p, d
    return best


def simplex_distance(V: Any, y: Any) -> float:
    """Euclidean distance from ``y`` to the simplex with vertices ``V``."""
    p = nearest_in_simplex(np.asarray(V, dtype=float), np.asarray(y, dtype=float))
    d = p - np.asarray(y, dtype=float)
    return float(np.sqrt(d @ d))


class CellLocator:
    """Which of a set of simplices holds a point.

    Parameters
    ----------
    corners : ndarray, shape (C, n+1, n)
        The simplices' vertices.

    Examples
    --------
    >>> import numpy as np
    >>> loc = CellLocator(np.array([[[0, 0], [1, 0], [0, 1]], [[1, 0], [1, 1], [0, 1]]], float))
    >>> loc.find(np.array([0.9, 0.9])), loc.find(np.array([5.0, 5.0]))
    (1, -1)
    """

    def __init__(self, corners: np.ndarray) -> None:
        self.corners = np.asarray(corners, dtype=float)
        self.T = barycentric_inverse(self.corners)
        self._last = 0

    def coordinates(self, y: np.ndarray) -> np.ndarray:
        """Barycentric coordinates of ``y`` in every simplex, ``(C, n+1)``."""
        return self.T @ np.r_[np.asarray(y, dtype=float), 1.0]

    def find(self, y: np.ndarray, tol: float = 1e-12) -> int:
        """Index of a simplex holding ``y`` (the last one found first), or -1."""
        y1 = np.r_[np.asarray(y, dtype=float), 1.0]
        if len(self.T) == 0:
            return -1
        if (self.T[self._last] @ y1).min() >= -tol:
            return self._last
        lam = (self.T @ y1).min(axis=1)
        best = int(lam.argmax())
        if lam[best] < -tol:
            return -1
        self._last = best
        return best

    def nearest(self, y: np.ndarray) -> int:
        """Index of the simplex holding ``y``, or else the one with the largest least coordinate."""
        found = self.find(y)
        if found >= 0:
            return found
        return int((self.T @ np.r_[np.asarray(y, dtype=float), 1.0]).min(axis=1).argmax())


def remaining_table(
    corners: Callable[[np.ndarray], np.ndarray],
    path: Sequence[int],
    times: np.ndarray,
    region: Any,
    radius: float,
) -> dict[int, float]:
    """Per region cell: the largest time left over the path cells that may be within ``radius``.

    ``path`` is the reference's route from its start, ``times`` the cells' time
    bounds.  A path cell ``r`` counts for ``c`` when the centroids are within
    ``radius + ρ_c + ρ_r`` (``ρ`` the circumradius about the centroid), which every
    ``r`` with ``dist(r, c) ≤ radius`` meets; its time left is the sum of the time
    bounds from ``r`` on.  Cells no path cell reaches are left out.
    ``corners(ids)`` gives the vertices ``(k, n+1, n)`` of the cells ``ids``
    (docs/route_laws.md §7).
    """
    left = np.cumsum(np.asarray(times, dtype=float)[::-1])[::-1]
    cells = np.asarray(region, dtype=np.int64)
    route = np.asarray(path, dtype=np.int64)

    def centre_radius(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        V = corners(ids)
        centres = V.mean(axis=1)
        return centres, np.linalg.norm(V - centres[:, None, :], axis=2).max(axis=1)

    m_c, rho_c = centre_radius(cells)
    m_r, rho_r = centre_radius(route)
    dist = np.linalg.norm(m_c[:, None, :] - m_r[None, :, :], axis=2)
    near = dist <= radius + rho_c[:, None] + rho_r[None, :] + 1e-12
    near |= cells[:, None] == route[None, :]
    worst = np.where(near, left[None, :], -np.inf).max(axis=1)
    return {int(c): float(w) for c, w in zip(cells, worst, strict=True) if np.isfinite(w)}
