"""Regions of the workspace and their ε-contraction / ε-expansion.

A region is a closed convex set given either as a :class:`Polytope` (an
H-representation ``{x : A x <= b}`` with unit-norm rows) or as a :class:`Ball`.
A ball is never used directly by the partition: it is replaced by a polytope,
*inscribed* where the region must be entered (so entering the polytope enters the
ball) and *circumscribed* where it must be avoided (so avoiding the polytope
avoids the ball).

The paper (Definition of ε-contraction/expansion, Section 3) uses the open ball
``B_y(ε) = {x : ‖x − y‖ < ε}``:

* ``X^ε  = {y ∈ X : B_y(ε) ⊆ X}``.  For a closed ``X`` this equals
  ``{y : the closed ball of radius ε around y lies in X}``, which for a polytope
  with unit rows is exactly ``{A x <= b − ε}`` (a closed set).  :func:`contract`
  returns that set.
* ``X^-ε = {x : ∃ y ∈ X, ‖x − y‖ < ε}``, an open set.  :func:`expand` returns a
  closed polytope containing the *closed* neighbourhood ``{x : dist(x, X) <= ε}``,
  hence also the open one: a sound outer approximation.

The remark after the definition (``X_i`` needs a non-empty interior) is enforced:
every :class:`Polytope` has a positive Chebyshev radius ``r(X)`` (the paper's
"radius of a set"), and contracting by ``ε >= r(X)`` raises
:class:`~abstraction.exceptions.EmptyRegionError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.exceptions import DimensionError, EmptyRegionError, GeometryError
from abstraction.geometry.polytopes import (
    Polytope,
    _affine_rank,
    _finite_array,
)

__all__ = [
    "Ball",
    "contract",
    "expand",
    "chebyshev_radius",
]


def _sphere_directions(n: int, sides: int) -> np.ndarray:
    """Unit directions for the polyhedral ball approximations (2-D and 3-D)."""
    if n == 2:
        angle = 2.0 * np.pi * np.arange(sides) / sides
        return np.stack([np.cos(angle), np.sin(angle)], axis=1)
    bands = max(2, sides // 2)
    rows = [np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])]
    for j in range(1, bands):
        polar = np.pi * j / bands
        azimuth = 2.0 * np.pi * (np.arange(sides) + 0.5 * (j % 2)) / sides
        rows.append(
            np.stack(
                [
                    np.sin(polar) * np.cos(azimuth),
                    np.sin(polar) * np.sin(azimuth),
                    np.full(sides, np.cos(polar)),
                ],
                axis=1,
            )
        )
    return np.vstack(rows)


@dataclass(frozen=True, kw_only=True, eq=False, init=False)
class Ball:
    """A closed Euclidean ball, approximated by polytopes where the partition needs one.

    Parameters
    ----------
    center : array_like, shape (n,)
        (``centre`` is accepted too, as in the model files.)
    radius : float, > 0

    Examples
    --------
    >>> disc = Ball(center=[0.0, 0.0], radius=1.0)
    >>> inner, outer = disc.inscribed(8), disc.circumscribed(8)
    >>> inner.volume < disc.volume < outer.volume
    True
    >>> Ball(centre=[1.0, 2.0], radius=0.5).center.tolist()
    [1.0, 2.0]
    """

    center: np.ndarray
    radius: float

    def __init__(self, *, radius: Any, center: Any = None, centre: Any = None) -> None:
        if (center is None) == (centre is None):
            raise GeometryError("Ball: give its center once (as center=…, or centre=…, an alias)")
        center = _finite_array(center if center is not None else centre, "center", "Ball")
        if center.ndim != 1 or center.size < 2:
            raise DimensionError(
                f"Ball: center has shape {center.shape}; give a point of dimension n >= 2"
            )
        radius = float(_finite_array(radius, "radius", "Ball"))
        if radius <= 0:
            raise EmptyRegionError(f"Ball: radius {radius:g} must be > 0")
        center.flags.writeable = False
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "radius", radius)

    @property
    def centre(self) -> np.ndarray:
        """The center (an alias)."""
        return self.center

    @property
    def n(self) -> int:
        """Dimension of the ambient space."""
        return int(self.center.size)

    @property
    def chebyshev_radius(self) -> float:
        """The radius itself."""
        return self.radius

    @property
    def volume(self) -> float:
        """Exact volume ``π^{n/2} r^n / Γ(n/2 + 1)``."""
        return math.pi ** (self.n / 2) * self.radius**self.n / math.gamma(self.n / 2 + 1)

    def _directions(self, sides: int, where: str) -> np.ndarray:
        if self.n > 3:
            raise DimensionError(
                f"Ball.{where}: balls are approximated in 2-D and 3-D only, this one is "
                f"{self.n}-D; give the region as a Polytope instead"
            )
        if int(sides) != sides or sides < 3:
            raise GeometryError(f"Ball.{where}: sides={sides!r}; give an integer >= 3")
        return _sphere_directions(self.n, int(sides))

    def inscribed(self, sides: int = 16) -> Polytope:
        """A polytope inside the ball with all its vertices on the sphere.

        2-D: the regular ``sides``-gon.  3-D: the hull of a latitude/longitude net
        (the poles, and ``max(2, sides // 2) - 1`` rings of ``sides`` points).
        Being the hull of points of the ball, it lies in the ball.

        Examples
        --------
        >>> (Ball(center=[0, 0], radius=1).inscribed(4).vertices.round(12) + 0.0).tolist()
        [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
        """
        pts = self.center + self.radius * self._directions(sides, "inscribed")
        return Polytope.from_vertices(pts)

    def circumscribed(self, sides: int = 16) -> Polytope:
        """A polytope containing the ball, every facet tangent to the sphere.

        Its facet normals are the directions of :meth:`inscribed`; each facet
        ``d·x <= d·c + r`` supports the ball (``max_{x ∈ ball} d·x = d·c + r``).

        Examples
        --------
        >>> round(Ball(center=[0, 0], radius=1).circumscribed(4).volume, 9)
        4.0
        """
        dirs = self._directions(sides, "circumscribed")
        return Polytope(A=dirs, b=dirs @ self.center + self.radius)


def chebyshev_radius(region: Polytope | Ball) -> float:
    """The paper's radius ``r(X) = sup{r : ∃x, B_x(r) ⊆ X}`` of a region.

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> chebyshev_radius(box([[0, 4], [0, 2]]))
    1.0
    """
    if isinstance(region, Polytope | Ball):
        return float(region.chebyshev_radius)
    raise GeometryError(
        f"chebyshev_radius: region is a {type(region).__name__}; give a Polytope or a Ball"
    )


def _check_eps(eps: Any, where: str, name: str) -> float:
    try:
        value = float(eps)
    except (TypeError, ValueError):
        raise GeometryError(f"{where}: eps={eps!r} for region {name!r} is not a number") from None
    if not math.isfinite(value) or value < 0:
        raise GeometryError(f"{where}: eps={eps!r} for region {name!r}; give a finite eps >= 0")
    return value


def _empty_after_contraction(name: str, eps: float, radius: float) -> EmptyRegionError:
    return EmptyRegionError(
        f"contract: region {name!r} is empty after ε-contraction with eps={eps:g}: its "
        f"Chebyshev radius is {radius:g} <= eps; use eps < {radius:g} or enlarge the region"
    )


def contract(
    region: Polytope | Ball, eps: float, *, sides: int = 16, name: str = "region"
) -> Polytope:
    """The ε-contraction ``X^ε`` (paper, Definition of ε-contraction), as a polytope.

    Polytope: exactly ``{A x <= b − ε}`` (unit rows), the closed set of points whose
    closed ε-ball lies in ``X`` — equal to the paper's open-ball definition for
    closed ``X``.  Ball of radius ``r``: the polytope inscribed (:meth:`Ball.inscribed`)
    in the ball of radius ``r − ε``, which lies inside the exact contraction (sound:
    reaching it reaches ``X^ε``).

    Parameters
    ----------
    region : Polytope or Ball
    eps : float, >= 0
    sides : int
        Resolution of the ball approximation (ignored for polytopes).
    name : str
        Region name used in error messages.

    Raises
    ------
    EmptyRegionError
        ``eps >= r(X)``: the contraction has no interior.  The message names the
        region, ε and ``r(X)``.

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> contract(box([[0, 4], [0, 2]]), 0.5).bbox.tolist()
    [[0.5, 3.5], [0.5, 1.5]]
    """
    eps = _check_eps(eps, "contract", name)
    radius = chebyshev_radius(region)
    if radius - eps <= 1e-12 * max(1.0, radius):
        raise _empty_after_contraction(name, eps, radius)
    if isinstance(region, Ball):
        return Ball(center=region.center, radius=region.radius - eps).inscribed(sides)
    try:
        return Polytope(A=region.A, b=region.b - eps)
    except EmptyRegionError:  # pragma: no cover - excluded by the radius test
        raise _empty_after_contraction(name, eps, radius) from None


def _slerp_directions(a: np.ndarray, c: np.ndarray, step: float) -> np.ndarray:
    """Unit directions strictly between unit vectors ``a`` and ``c``, at most ``step`` apart."""
    angle = math.acos(min(1.0, max(-1.0, float(a @ c))))
    count = math.ceil(angle / step) - 1
    if count <= 0 or angle >= math.pi - 1e-9:
        return np.zeros((0, a.size))
    t = np.arange(1, count + 1)[:, None] / (count + 1)
    s = math.sin(angle)
    return (np.sin((1 - t) * angle) * a + np.sin(t * angle) * c) / s


def _expansion_directions(region: Polytope, sides: int) -> np.ndarray:
    """Extra cut directions for :func:`expand`: ridge arcs and (n >= 3) vertex normals."""
    n = region.n
    tol = region.tol
    step = 2.0 * math.pi / sides
    extra: list[np.ndarray] = []
    inc = region.incidence
    common = inc.astype(np.int64) @ inc.T.astype(np.int64)
    for i, j in zip(*np.nonzero(np.triu(common >= n - 1, k=1)), strict=True):
        if _affine_rank(region.vertices[inc[i] & inc[j]], tol) == n - 2:
            extra.append(_slerp_directions(region.A[i], region.A[j], step))
    if n >= 3:
        sums = inc.T.astype(float) @ region.A
        extra.append(sums / np.linalg.norm(sums, axis=1, keepdims=True))
    if n == 3:
        extra.append(_sphere_directions(3, sides))
    if not extra:
        return np.zeros((0, n))
    return _spread_out(region.A, np.vstack(extra), min_angle=step / 4)


def _spread_out(kept: np.ndarray, candidates: np.ndarray, *, min_angle: float) -> np.ndarray:
    """The candidates (in order) at least ``min_angle`` from ``kept`` and from each other.

    Close directions would give the expanded polytope tiny facets (and the
    partition slivers) for no gain in tightness.
    """
    limit = math.cos(min_angle)
    chosen: list[np.ndarray] = []
    pool = kept
    for d in candidates:
        if (pool @ d).max() < limit:
            chosen.append(d)
            pool = np.vstack([pool, d])
    return np.array(chosen).reshape(-1, kept.shape[1])


def expand(
    region: Polytope | Ball, eps: float, *, sides: int = 16, name: str = "region"
) -> Polytope:
    """A sound outer polyhedral approximation of the ε-expansion ``X^-ε``.

    Returns a polytope containing ``{x : dist(x, X) <= ε}`` (which contains the
    paper's open ``X^-ε``).  For a polytope, every cut ``d·x <= h_X(d) + ε‖d‖`` is
    valid (``h`` the support function); the cuts used are the facet normals
    (``b + ε``), and, so corners are not inflated, directions along every ridge's
    arc of normals (between the two facet normals, at most ``2π/sides`` apart), in
    3-D also the normalized sum of the facet normals at each vertex and the
    latitude/longitude net of :meth:`Ball.inscribed`; an extra direction closer
    than ``π/(2·sides)`` to an earlier one is skipped (it would only add a tiny
    facet).  In 2-D every vertex of the result lies within ``ε / cos(π / sides)``
    of ``X``.  For a ball of radius
    ``r``: the circumscribed polytope of the ball of radius ``r + ε``.

    Parameters
    ----------
    region : Polytope or Ball
    eps : float, >= 0
    sides : int
        Angular resolution (``>= 3``).
    name : str
        Region name used in error messages.

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> big = expand(box([[0, 1], [0, 1]]), 0.5, sides=8)
    >>> big.bbox.round(12).tolist()
    [[-0.5, 1.5], [-0.5, 1.5]]
    >>> big.contains([1.3, 1.3]), big.contains([1.4, 1.4])
    (True, False)
    """
    eps = _check_eps(eps, "expand", name)
    if int(sides) != sides or sides < 3:
        raise GeometryError(f"expand: sides={sides!r} for region {name!r}; give an integer >= 3")
    if isinstance(region, Ball):
        return Ball(center=region.center, radius=region.radius + eps).circumscribed(sides)
    if not isinstance(region, Polytope):
        raise GeometryError(
            f"expand: region {name!r} is a {type(region).__name__}; give a Polytope or a Ball"
        )
    dirs = _expansion_directions(region, int(sides))
    A = np.vstack([region.A, dirs])
    b = np.concatenate([region.b, region.support(dirs) if len(dirs) else np.zeros(0)]) + eps
    return Polytope(A=A, b=b)
