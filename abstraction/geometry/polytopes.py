"""Convex polytopes in H-representation: the data type behind every region.

:class:`Polytope` normalizes ``{x : A x <= b}`` to unit rows, removes redundant
rows, rejects unbounded or empty (interior-less) input, and computes exact
vertices, volume and the Chebyshev ball.  :func:`box` builds axis-aligned boxes.
Both are re-exported by :mod:`abstraction.geometry`, where the ε-contraction and
ε-expansion live.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from abstraction.exceptions import (
    DimensionError,
    EmptyRegionError,
    GeometryError,
    UnboundedRegionError,
)

__all__ = ["Polytope", "box", "simplex_distance", "RELATIVE_TOLERANCE"]

#: Geometric tolerance relative to a polytope's scale (see :attr:`Polytope.tol`).
RELATIVE_TOLERANCE = 1e-9


def _finite_array(values: Any, what: str, where: str) -> np.ndarray:
    try:
        arr = np.array(values, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{where}: {what} is not numeric ({exc}); give numbers") from None
    if not np.isfinite(arr).all():
        if arr.ndim == 0:
            raise GeometryError(f"{where}: {what} is {arr.item()!r}; give a finite number")
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise GeometryError(
            f"{where}: {what} holds a non-finite value (NaN or inf) at index {bad}; "
            "give finite numbers"
        )
    return arr


def _affine_rank(pts: np.ndarray, tol: float) -> int:
    if len(pts) <= 1:
        return 0
    return int(np.linalg.matrix_rank(pts[1:] - pts[0], tol=tol))


def _merge_close(pts: np.ndarray, tol: float) -> np.ndarray:
    """Drop points within ``tol`` (max-norm) of an earlier point."""
    keep: list[int] = []
    for i in range(len(pts)):
        if not keep or np.abs(pts[keep] - pts[i]).max(axis=1).min() > tol:
            keep.append(i)
    return pts[keep]


def _polish_vertices(A: np.ndarray, b: np.ndarray, verts: np.ndarray, on: np.ndarray) -> np.ndarray:
    """Re-solve each vertex from its active facets (least squares) to full precision."""
    out = verts.copy()
    for v in range(len(verts)):
        rows = on[:, v]
        if rows.sum() >= verts.shape[1]:
            sol = np.linalg.lstsq(A[rows], b[rows], rcond=None)[0]
            if np.abs(sol - verts[v]).max() <= 1e3 * RELATIVE_TOLERANCE * (1 + np.abs(sol).max()):
                out[v] = sol
    return out + 0.0  # no negative zeros


def _order_vertices(pts: np.ndarray) -> np.ndarray:
    """Deterministic vertex order: counter-clockwise in 2-D, lexicographic otherwise."""
    if pts.shape[1] == 2:
        centre = pts.mean(axis=0)
        angle = np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0])
        return pts[np.lexsort((pts[:, 1], pts[:, 0], angle))]
    return pts[np.lexsort(pts.T[::-1])]


@dataclass(frozen=True, kw_only=True, eq=False)
class Polytope:
    """A bounded convex polytope ``{x : A x <= b}`` with non-empty interior.

    On construction the rows are scaled to unit norm (so ``b_i`` is the signed
    distance of facet ``i`` from the origin), zero rows are dropped (or, when
    ``0 <= b_i`` fails, reported as an empty region), redundant and duplicate rows
    are removed (the first of duplicates is kept, the order of the others is
    preserved), and the exact vertices, Chebyshev centre and radius are computed.

    Parameters
    ----------
    A : array_like, shape (k, n)
        Facet normals (any non-zero length), ``n >= 2``.
    b : array_like, shape (k,)
        Offsets.

    Attributes
    ----------
    vertices : ndarray, shape (V, n)
        Exact vertices (half-space intersection from the Chebyshev centre),
        counter-clockwise in 2-D, lexicographically sorted in higher dimension.
    chebyshev_centre : ndarray, shape (n,)
        Centre of a largest inscribed ball (an LP solution).
    chebyshev_radius : float
        Radius ``r(X)`` of a largest inscribed ball (the paper's radius of a set).
    incidence : ndarray of bool, shape (k, V)
        ``incidence[i, v]``: vertex ``v`` lies on facet ``i`` (within :attr:`tol`).

    Raises
    ------
    GeometryError
        Wrong shapes or non-finite entries.
    DimensionError
        ``n < 2``.
    UnboundedRegionError
        The inequalities do not bound a region.
    EmptyRegionError
        No point satisfies them, or they only bound a flat set (no interior).

    Examples
    --------
    >>> tri = Polytope(A=[[-1, 0], [0, -1], [1, 1]], b=[0, 0, 1])
    >>> (tri.vertices.round(12) + 0.0).tolist()
    [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    >>> round(tri.volume, 12), tri.contains([0.2, 0.2])
    (0.5, True)
    """

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray = field(init=False, repr=False)
    chebyshev_centre: np.ndarray = field(init=False, repr=False)
    chebyshev_radius: float = field(init=False, repr=False)
    incidence: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        A = _finite_array(self.A, "A", "Polytope")
        b = _finite_array(self.b, "b", "Polytope")
        if A.ndim != 2 or A.shape[0] == 0:
            raise GeometryError(
                f"Polytope: A has shape {A.shape}; it must be a (k, n) matrix with k >= 1 rows"
            )
        if b.shape != (A.shape[0],):
            raise DimensionError(
                f"Polytope: b has shape {b.shape} but A has {A.shape[0]} rows; "
                f"give b of shape ({A.shape[0]},)"
            )
        n = A.shape[1]
        if n < 2:
            raise DimensionError(
                f"Polytope: dimension {n} is not supported; regions live in n >= 2 dimensions"
            )
        norms = np.linalg.norm(A, axis=1)
        zero = norms == 0.0
        if (zero & (b < 0)).any():
            i = int(np.argmax(zero & (b < 0)))
            raise EmptyRegionError(
                f"Polytope: row {i} reads 0·x <= {b[i]:g}, which no point satisfies; "
                "remove it or fix its coefficients"
            )
        A, b, norms = A[~zero], b[~zero], norms[~zero]
        A = A / norms[:, None]
        b = b / norms
        _check_bounded(A)
        centre, radius = _chebyshev(A, b)
        try:
            hs = HalfspaceIntersection(np.hstack([A, -b[:, None]]), centre)
        except QhullError as exc:  # pragma: no cover - guarded by the radius test
            raise GeometryError(
                f"Polytope: vertex enumeration failed ({str(exc).splitlines()[0]}); "
                "the region is too thin or badly scaled"
            ) from None
        raw = hs.intersections
        scale = max(float(np.abs(raw).max()), float(np.ptp(raw, axis=0).max()), 1e-300)
        tol = RELATIVE_TOLERANCE * scale
        verts = _merge_close(raw, tol)
        on = np.abs(A @ verts.T - b[:, None]) <= tol
        verts = _order_vertices(_polish_vertices(A, b, verts, on))
        on = np.abs(A @ verts.T - b[:, None]) <= tol
        keep: list[int] = []
        seen: set[bytes] = set()
        for i in range(len(A)):
            key = on[i].tobytes()
            if key in seen or _affine_rank(verts[on[i]], tol) != n - 1:
                continue
            seen.add(key)
            keep.append(i)
        for name, value in (
            ("A", A[keep]),
            ("b", b[keep]),
            ("vertices", verts),
            ("chebyshev_centre", centre),
            ("incidence", on[keep]),
        ):
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        object.__setattr__(self, "chebyshev_radius", radius)

    @classmethod
    def from_vertices(cls, points: Any) -> Polytope:
        """The convex hull of ``points`` (shape ``(N, n)``) as a polytope.

        Examples
        --------
        >>> hull = Polytope.from_vertices([[0, 0], [2, 0], [0, 2], [0.5, 0.5]])
        >>> (hull.vertices.round(12) + 0.0).tolist()
        [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]
        """
        pts = _finite_array(points, "points", "Polytope.from_vertices")
        if pts.ndim != 2 or pts.shape[1] < 2 or pts.shape[0] <= pts.shape[1]:
            raise GeometryError(
                f"Polytope.from_vertices: points has shape {pts.shape}; give (N, n) with "
                "n >= 2 and N > n points in general position"
            )
        try:
            hull = ConvexHull(pts)
        except QhullError:
            raise EmptyRegionError(
                "Polytope.from_vertices: the points are affinely dependent (the hull is "
                "flat); give points spanning all dimensions"
            ) from None
        return cls(A=hull.equations[:, :-1], b=-hull.equations[:, -1])

    @property
    def n(self) -> int:
        """Dimension of the ambient space."""
        return int(self.A.shape[1])

    @property
    def n_facets(self) -> int:
        """Number of (irredundant) facets."""
        return int(self.A.shape[0])

    @property
    def bbox(self) -> np.ndarray:
        """Bounding box, shape ``(n, 2)``: ``bbox[i] = [min x_i, max x_i]``."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)], axis=1)

    @property
    def scale(self) -> float:
        """Largest absolute vertex coordinate or extent: the length scale of :attr:`tol`."""
        return max(float(np.abs(self.vertices).max()), float(np.ptp(self.vertices, axis=0).max()))

    @property
    def tol(self) -> float:
        """Default geometric tolerance ``RELATIVE_TOLERANCE · scale``."""
        return RELATIVE_TOLERANCE * self.scale

    @property
    def volume(self) -> float:
        """Exact volume (area in 2-D): the volume of the convex hull of the vertices."""
        return float(ConvexHull(self.vertices).volume)

    def facet_vertices(self, i: int) -> np.ndarray:
        """Vertices of facet ``i``, shape ``(m, n)``."""
        return self.vertices[self.incidence[i]]

    def contains(self, x: Any, tol: float | None = None) -> bool | np.ndarray:
        """Whether ``x`` lies in the closed polytope, up to ``tol`` (default :attr:`tol`).

        ``x`` of shape ``(n,)`` gives a bool, ``(N, n)`` a bool array.

        Examples
        --------
        >>> box([[0, 1], [0, 1]]).contains([[0.5, 0.5], [1.5, 0.5]]).tolist()
        [True, False]
        """
        pts = _points(x, self.n, "Polytope.contains")
        inside = (pts @ self.A.T <= self.b + (self.tol if tol is None else tol)).all(axis=-1)
        return bool(inside) if inside.ndim == 0 else inside

    def support(self, d: Any) -> float | np.ndarray:
        """Support function ``h_X(d) = max_{x ∈ X} d·x`` for ``d`` of shape ``(n,)`` or ``(M, n)``.

        Examples
        --------
        >>> box([[0, 1], [0, 2]]).support([1.0, 1.0])
        3.0
        """
        dirs = _points(d, self.n, "Polytope.support")
        h = (dirs @ self.vertices.T).max(axis=-1)
        return float(h) if h.ndim == 0 else h


def _points(x: Any, n: int, where: str) -> np.ndarray:
    pts = _finite_array(x, "x", where)
    if pts.ndim not in (1, 2) or pts.shape[-1] != n:
        raise DimensionError(
            f"{where}: x has shape {pts.shape}; expected ({n},) or (N, {n}) for this "
            f"{n}-dimensional region"
        )
    return pts


def _check_bounded(A: np.ndarray) -> None:
    """Raise unless ``{d : A d <= 0} = {0}``.

    That holds iff ``rank A = n`` and some ``λ > 0`` has ``Aᵀλ = 0`` (then
    ``A d <= 0`` forces ``λᵀ A d = 0``, so ``A d = 0`` and ``d = 0``; conversely a
    bounded polytope's rows positively span ``R^n``).  One LP with ``λ >= 1``.
    """
    k, n = A.shape
    hint = (
        "the inequalities leave a direction unbounded; add constraints that close the "
        "region (e.g. intersect it with the workspace box)"
    )
    if k <= n or np.linalg.matrix_rank(A) < n:
        raise UnboundedRegionError(f"Polytope: {hint}")
    res = linprog(np.zeros(k), A_eq=A.T, b_eq=np.zeros(n), bounds=[(1.0, None)] * k, method="highs")
    if res.status != 0:
        raise UnboundedRegionError(f"Polytope: {hint}")


def _chebyshev(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Chebyshev centre and radius of ``{A x <= b}`` (unit rows): max r s.t. A x + r <= b."""
    k, n = A.shape
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    res = linprog(
        cost,
        A_ub=np.hstack([A, np.ones((k, 1))]),
        b_ub=b,
        bounds=[(None, None)] * n + [(0.0, None)],
        method="highs",
    )
    if res.status == 2:
        raise EmptyRegionError(
            "Polytope: no point satisfies all inequalities A x <= b; check the signs and offsets"
        )
    if res.status != 0:  # pragma: no cover - bounded, so only numerical trouble
        raise GeometryError(f"Polytope: Chebyshev LP failed ({res.message})")
    radius = float(res.x[-1])
    scale = max(1.0, float(np.abs(b).max()))
    if radius <= 1e-12 * scale:
        raise EmptyRegionError(
            f"Polytope: the region has no interior (Chebyshev radius {radius:.3g}); regions "
            "need a non-empty interior (paper, remark after the ε-contraction definition)"
        )
    return np.array(res.x[:-1]), radius


def box(bounds: Sequence[Sequence[float]]) -> Polytope:
    """The box ``∏ [lo_i, hi_i]`` as a :class:`Polytope`.

    Parameters
    ----------
    bounds : sequence of (lo, hi)
        One pair per dimension, ``lo < hi``.

    Examples
    --------
    >>> round(box([[0, 10], [0, 5]]).volume, 9)
    50.0
    """
    bnd = _finite_array(bounds, "bounds", "box")
    if bnd.ndim != 2 or bnd.shape[1] != 2:
        raise GeometryError(f"box: bounds has shape {bnd.shape}; give [[lo, hi], ...]")
    bad = np.flatnonzero(bnd[:, 0] >= bnd[:, 1])
    if bad.size:
        i = int(bad[0])
        raise EmptyRegionError(
            f"box: bounds[{i}] = [{bnd[i, 0]:g}, {bnd[i, 1]:g}] has lo >= hi; give lo < hi"
        )
    n = bnd.shape[0]
    eye = np.eye(n)
    return Polytope(A=np.vstack([-eye, eye]), b=np.concatenate([-bnd[:, 0], bnd[:, 1]]))


def simplex_distance(vertices: Any, x: Any) -> float:
    """Euclidean distance from ``x`` to the simplex with the given vertices (any dimension).

    The nearest point is the projection onto the simplex's affine hull when its
    barycentric coordinates are all ≥ 0; otherwise it lies on a face opposite a
    vertex with a negative coordinate, and the search recurses there.

    Examples
    --------
    >>> tri = [[0, 0], [1, 0], [0, 1]]
    >>> simplex_distance(tri, [0.2, 0.2]), simplex_distance(tri, [2.0, 0.0])
    (0.0, 1.0)
    >>> round(simplex_distance(tri, [1.0, 1.0]), 12)
    0.707106781187
    """
    V = np.asarray(vertices, dtype=float)
    y = np.asarray(x, dtype=float)
    if len(V) == 1:
        return float(np.linalg.norm(y - V[0]))
    if len(V) == 2:  # a segment: clamp the projection
        d, r = V[1] - V[0], y - V[0]
        dd = float(d @ d)
        t = min(max(float(r @ d) / dd, 0.0), 1.0) if dd > 0 else 0.0
        return float(np.linalg.norm(r - t * d))
    E = (V[1:] - V[0]).T  # (n, k)
    coef, *_ = np.linalg.lstsq(E, y - V[0], rcond=None)
    lam = np.r_[1.0 - coef.sum(), coef]
    if (lam >= -1e-12).all():
        return float(np.linalg.norm(y - V[0] - E @ coef))
    return min(simplex_distance(np.delete(V, i, axis=0), y) for i in np.flatnonzero(lam < 0))
