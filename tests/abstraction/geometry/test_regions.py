"""Tests of abstraction.regions / abstraction.polytope against independent computations.

Independent references used here: brute-force vertex enumeration (every n-subset
of facet planes), closed-form areas and inradii, the divergence theorem for
volumes, exact point-to-polytope distances by enumerating faces (projections on
every intersection of at most n facet planes), and direct evaluation of the
ε-ball condition on the input rows normalized by the test itself.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from abstraction.exceptions import (
    DimensionError,
    EmptyRegionError,
    GeometryError,
    UnboundedRegionError,
)
from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import Ball, chebyshev_radius, contract, expand

# --------------------------------------------------------------------------- helpers


def random_hrep(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Raw (unnormalized) rows: a bounding box plus random cuts through a ball around 0."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 8))
    normals = rng.normal(size=(k, n))
    offsets = rng.uniform(0.3, 1.5, size=k)
    scale = rng.uniform(0.2, 5.0, size=k)
    box_rows = np.vstack([np.eye(n), -np.eye(n)])
    box_b = rng.uniform(0.8, 2.0, size=2 * n)
    A = np.vstack(
        [normals / np.linalg.norm(normals, axis=1, keepdims=True) * scale[:, None], box_rows]
    )
    b = np.concatenate([offsets * scale, box_b])
    return A, b


def random_hull(seed: int, n: int) -> Polytope:
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(int(rng.integers(n + 2, 14)), n)) * rng.uniform(0.5, 2.0)
    pts += rng.uniform(-3, 3, size=n)
    return Polytope.from_vertices(pts)


def brute_force_vertices(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = A.shape[1]
    found = []
    for rows in itertools.combinations(range(len(A)), n):
        M = A[list(rows)]
        if abs(np.linalg.det(M)) < 1e-10:
            continue
        v = np.linalg.solve(M, b[list(rows)])
        if (A @ v <= b + 1e-9).all() and not any(np.allclose(v, w, atol=1e-8) for w in found):
            found.append(v)
    return np.array(found)


def same_point_sets(a: np.ndarray, b: np.ndarray, atol: float = 1e-8) -> bool:
    if a.shape != b.shape:
        return False
    return all(np.abs(b - p).max(axis=1).min() <= atol for p in a)


def polygon_area(vertices: np.ndarray) -> float:
    centre = vertices.mean(axis=0)
    ordered = vertices[np.argsort(np.arctan2(*(vertices - centre).T[::-1]))]
    x, y = ordered.T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def volume_by_divergence(poly: Polytope) -> float:
    """V = (1/n) Σ_i b_i · area(facet i) for unit normals (2-D: edge lengths; 3-D: polygons)."""
    total = 0.0
    for i in range(poly.n_facets):
        on = poly.vertices[np.abs(poly.vertices @ poly.A[i] - poly.b[i]) <= 1e-9]
        if poly.n == 2:
            measure = float(np.ptp(on @ np.array([-poly.A[i, 1], poly.A[i, 0]])))
        else:
            basis = np.linalg.svd(np.eye(3) - np.outer(poly.A[i], poly.A[i]))[0][:, :2]
            measure = polygon_area(on @ basis)
        total += poly.b[i] * measure
    return total / poly.n


def distances_to(poly: Polytope, pts: np.ndarray) -> np.ndarray:
    """Exact Euclidean distances of ``pts`` (N, n) to ``poly``: the minimum over its faces.

    Vertices: point distances; (3-D) edges: distances to the segments; facets: the
    plane distance where the projection lands in the polytope.  Each is the
    distance to a point of the polytope, and the nearest point lies in the
    relative interior of one face, where that face's formula is exact.
    """
    pts = np.atleast_2d(pts)
    A, b, V = poly.A, poly.b, poly.vertices
    best = np.linalg.norm(pts[:, None, :] - V[None], axis=2).min(axis=1)
    on = np.abs(A @ V.T - b[:, None]) <= 1e-9
    for i in range(len(A)):
        signed = pts @ A[i] - b[i]
        proj = pts - signed[:, None] * A[i]
        feasible = (proj @ A.T <= b + 1e-9).all(axis=1)
        best = np.where(feasible, np.minimum(best, np.abs(signed)), best)
    if poly.n == 3:
        for i, j in itertools.combinations(range(len(A)), 2):
            common = V[on[i] & on[j]]
            if len(common) < 2:
                continue
            axis = common[np.argmax(np.linalg.norm(common - common[0], axis=1))] - common[0]
            t = np.clip((pts - common[0]) @ axis / (axis @ axis), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(pts - common[0] - t[:, None] * axis, axis=1))
    inside = (pts @ A.T <= b).all(axis=1)
    return np.where(inside, 0.0, best)


def sphere_directions(n: int, count: int, seed: int = 0) -> np.ndarray:
    if n == 2:
        angle = np.linspace(0, 2 * np.pi, count, endpoint=False)
        return np.stack([np.cos(angle), np.sin(angle)], axis=1)
    u = np.random.default_rng(seed).normal(size=(count, n))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


seeds = st.integers(min_value=0, max_value=2**32 - 1)
dims = st.sampled_from([2, 3])

# --------------------------------------------------------------------------- Polytope


@given(seed=seeds, n=dims)
def test_rows_are_unit_and_scaling_rows_changes_nothing(seed: int, n: int) -> None:
    A, b = random_hrep(seed, n)
    poly = Polytope(A=A, b=b)
    factors = np.random.default_rng(seed + 1).uniform(0.01, 100.0, size=len(A))
    scaled = Polytope(A=A * factors[:, None], b=b * factors)
    np.testing.assert_allclose(np.linalg.norm(poly.A, axis=1), 1.0, atol=1e-12)
    assert same_point_sets(poly.vertices, scaled.vertices, atol=1e-9)


@given(seed=seeds, n=dims)
def test_vertices_match_brute_force_enumeration(seed: int, n: int) -> None:
    A, b = random_hrep(seed, n)
    norms = np.linalg.norm(A, axis=1)
    expected = brute_force_vertices(A / norms[:, None], b / norms)
    assert same_point_sets(Polytope(A=A, b=b).vertices, expected, atol=1e-8)


@given(seed=seeds, n=dims)
def test_volume_matches_divergence_theorem(seed: int, n: int) -> None:
    poly = random_hull(seed, n)
    assert poly.volume == pytest.approx(volume_by_divergence(poly), rel=1e-9)


@pytest.mark.parametrize("bounds", [[[0, 10], [0, 5]], [[-1, 2], [3, 3.5], [0, 7]]])
def test_box_volume_bbox_and_radius(bounds: list[list[float]]) -> None:
    region = box(bounds)
    sides = np.diff(np.array(bounds, dtype=float), axis=1).ravel()
    assert region.volume == pytest.approx(float(np.prod(sides)), rel=1e-12)
    np.testing.assert_allclose(region.bbox, bounds)
    assert region.chebyshev_radius == pytest.approx(sides.min() / 2, rel=1e-9)


@given(seed=seeds)
def test_triangle_chebyshev_radius_is_the_inradius(seed: int) -> None:
    pts = np.random.default_rng(seed).uniform(-5, 5, size=(3, 2))
    area = polygon_area(pts)
    assume(area > 0.5)
    perimeter = sum(np.linalg.norm(pts[i] - pts[(i + 1) % 3]) for i in range(3))
    tri = Polytope.from_vertices(pts)
    assert tri.chebyshev_radius == pytest.approx(2 * area / perimeter, rel=1e-7)
    # the centre's distance to every side is at least the radius
    assert (tri.b - tri.A @ tri.chebyshev_centre >= tri.chebyshev_radius - 1e-9).all()
    assert chebyshev_radius(tri) == tri.chebyshev_radius


def test_redundant_and_duplicate_rows_are_removed() -> None:
    base = box([[0, 1], [0, 1]])
    A = np.vstack([base.A, [[1, 1], [2, 0], [0, -3]]])
    b = np.concatenate([base.b, [5.0, 2.0, 0.0]])  # x+y<=5 redundant, 2x<=2 and -3y<=0 duplicates
    poly = Polytope(A=A, b=b)
    assert poly.n_facets == 4
    assert same_point_sets(poly.vertices, base.vertices)


def test_zero_rows() -> None:
    base = box([[0, 1], [0, 1]])
    kept = Polytope(A=np.vstack([base.A, [[0, 0]]]), b=np.concatenate([base.b, [1.0]]))
    assert kept.n_facets == 4
    with pytest.raises(EmptyRegionError, match="row 4 reads 0·x <= -1"):
        Polytope(A=np.vstack([base.A, [[0, 0]]]), b=np.concatenate([base.b, [-1.0]]))


def test_contains_is_vectorized_and_agrees_with_the_inequalities() -> None:
    poly = random_hull(7, 2)
    pts = np.random.default_rng(0).uniform(-6, 6, size=(500, 2))
    direct = (pts @ poly.A.T <= poly.b).all(axis=1)
    np.testing.assert_array_equal(poly.contains(pts, tol=0.0), direct)
    assert poly.contains(pts[0], tol=0.0) is bool(direct[0])
    assert poly.contains(pts.reshape(500, 2)).shape == (500,)
    with pytest.raises(DimensionError, match=r"expected \(2,\) or \(N, 2\)"):
        poly.contains([1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("A", "b"),
    [
        ([[1, 0]], [1]),  # half-plane
        ([[1, 0], [-1, 0]], [1, 1]),  # strip
        ([[1, 1], [-1, 1], [0, 1]], [0, 0, 1]),  # wedge open downwards
        ([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]], [1, 1, 1, 1]),  # 3-D prism without caps
    ],
)
def test_unbounded_is_rejected(A: list[list[float]], b: list[float]) -> None:
    with pytest.raises(UnboundedRegionError, match="unbounded"):
        Polytope(A=A, b=b)


@given(seed=seeds, n=dims)
def test_rows_in_one_open_half_space_are_unbounded(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(6, n))
    A[:, 0] = np.abs(A[:, 0]) + 0.1  # d = -e_1 gives A d < 0
    with pytest.raises(UnboundedRegionError):
        Polytope(A=A, b=rng.uniform(0.5, 2, size=6))


def test_empty_and_flat_are_rejected() -> None:
    with pytest.raises(EmptyRegionError, match="no point satisfies"):
        Polytope(A=[[1, 0], [-1, 0], [0, 1], [0, -1]], b=[0, -1, 1, 1])
    with pytest.raises(EmptyRegionError, match="no interior"):
        Polytope(A=[[1, 0], [-1, 0], [0, 1], [0, -1]], b=[0, 0, 1, 1])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"A": [[1, np.nan], [-1, 0], [0, -1]], "b": [1, 1, 1]}, GeometryError, "non-finite"),
        ({"A": [[1, 0], [-1, 0], [0, -1]], "b": [1, np.inf, 1]}, GeometryError, "non-finite"),
        ({"A": [[1, 0], [-1, 0]], "b": [1, 1, 1]}, DimensionError, "b has shape"),
        ({"A": [[1], [-1]], "b": [1, 1]}, DimensionError, "dimension 1"),
        ({"A": [1, 2], "b": [1, 1]}, GeometryError, "must be a"),
    ],
)
def test_bad_polytope_input_messages(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        Polytope(**kwargs)


def test_box_errors_name_the_bad_axis() -> None:
    with pytest.raises(EmptyRegionError, match=r"bounds\[1\] = \[3, 2\]"):
        box([[0, 1], [3, 2]])
    with pytest.raises(GeometryError, match="non-finite"):
        box([[0, np.nan], [0, 1]])


# --------------------------------------------------------------------------- contraction


@given(seed=seeds, n=dims, fraction=st.floats(0.05, 0.9))
def test_contraction_is_exactly_the_set_of_centres_of_inner_balls(
    seed: int, n: int, fraction: float
) -> None:
    A, b = random_hrep(seed, n)
    region = Polytope(A=A, b=b)
    eps = fraction * region.chebyshev_radius
    inner = contract(region, eps, name="goal")
    norms = np.linalg.norm(A, axis=1)
    unit_a, unit_b = A / norms[:, None], b / norms  # the test's own normalization
    rng = np.random.default_rng(seed)
    pts = rng.uniform(region.bbox[:, 0], region.bbox[:, 1], size=(300, n))
    pts = np.vstack([pts, inner.vertices, inner.chebyshev_centre])
    sphere = sphere_directions(n, 256, seed)
    for x in pts:
        slack = unit_b - unit_a @ x - eps  # >= 0 iff the closed eps-ball lies in X
        if inner.contains(x, tol=0.0):
            assert slack.min() >= -1e-9
            assert region.contains(x + eps * sphere, tol=1e-9).all()
        elif not inner.contains(x, tol=1e-9):
            j = int(np.argmin(slack))
            assert slack[j] < 0
            assert not region.contains(x + eps * (1 + 1e-6) * unit_a[j], tol=0.0)


@given(seed=seeds, n=dims, fraction=st.floats(0.05, 0.9), sides=st.integers(3, 20))
def test_contracted_ball_lies_in_the_exact_contraction(
    seed: int, n: int, fraction: float, sides: int
) -> None:
    rng = np.random.default_rng(seed)
    ball = Ball(center=rng.uniform(-5, 5, size=n), radius=float(rng.uniform(0.5, 3)))
    eps = fraction * ball.radius
    inner = contract(ball, eps, sides=sides)
    # every point of the polytope is within r - eps of the centre (vertices suffice:
    # the distance is convex), so its eps-ball lies in the ball
    assert (np.linalg.norm(inner.vertices - ball.center, axis=1) <= ball.radius - eps + 1e-9).all()


@pytest.mark.parametrize(
    "region", [box([[0, 4], [0, 2]]), Ball(center=[1.0, 1.0, 1.0], radius=1.0)]
)
def test_empty_after_contraction_names_region_eps_and_radius(region: Polytope | Ball) -> None:
    radius = chebyshev_radius(region)
    with pytest.raises(EmptyRegionError) as info:
        contract(region, 1.5, name="kitchen")
    message = str(info.value)
    assert "'kitchen'" in message and "eps=1.5" in message and f"{radius:g}" in message
    assert "use eps <" in message


@pytest.mark.parametrize("eps", [-0.1, np.nan, np.inf, "a"])
def test_bad_eps_is_rejected(eps: object) -> None:
    with pytest.raises(GeometryError, match="eps"):
        contract(box([[0, 1], [0, 1]]), eps, name="r")
    with pytest.raises(GeometryError, match="eps"):
        expand(box([[0, 1], [0, 1]]), eps, name="r")


# --------------------------------------------------------------------------- expansion


@given(seed=seeds, n=dims, eps=st.floats(0.01, 1.0), sides=st.sampled_from([3, 4, 8, 16]))
def test_expansion_contains_every_point_within_eps(
    seed: int, n: int, eps: float, sides: int
) -> None:
    region = random_hull(seed, n)
    outer = expand(region, eps, sides=sides)
    rng = np.random.default_rng(seed)
    weights = rng.dirichlet(np.full(len(region.vertices), 0.3), size=200)
    bases = np.vstack([region.vertices, weights @ region.vertices])
    dirs = sphere_directions(n, len(bases), seed)
    # dist(y + eps·u, X) <= eps for y in X: no distance computation needed
    assert outer.contains(bases + eps * dirs, tol=1e-9).all()
    for v in region.vertices:  # the tightest places: around the corners
        assert outer.contains(v + eps * sphere_directions(n, 64, seed), tol=1e-9).all()


@given(seed=seeds, eps=st.floats(0.05, 1.0), sides=st.sampled_from([3, 5, 8, 16, 32]))
def test_expansion_in_2d_is_sound_and_tight(seed: int, eps: float, sides: int) -> None:
    region = random_hull(seed, 2)
    outer = expand(region, eps, sides=sides)
    bound = eps / math.cos(math.pi / sides)
    assert distances_to(region, outer.vertices).max() <= bound * (1 + 1e-9)
    pts = np.random.default_rng(seed).uniform(
        region.bbox[:, 0] - 2 * eps, region.bbox[:, 1] + 2 * eps, size=(400, 2)
    )
    dist = distances_to(region, pts)
    assert outer.contains(pts[dist <= eps * (1 - 1e-9)], tol=1e-9).all()
    assert (dist[outer.contains(pts, tol=0.0)] <= bound * (1 + 1e-9)).all()


@given(seed=seeds, eps=st.floats(0.05, 1.0))
def test_expansion_in_3d_is_sound_and_corners_are_not_overly_inflated(
    seed: int, eps: float
) -> None:
    region = random_hull(seed, 3)
    outer = expand(region, eps, sides=16)
    worst = distances_to(region, outer.vertices).max()
    assert eps * (1 - 1e-9) <= worst <= 1.5 * eps
    pts = np.random.default_rng(seed).uniform(
        region.bbox[:, 0] - 2 * eps, region.bbox[:, 1] + 2 * eps, size=(400, 3)
    )
    dist = distances_to(region, pts)
    assert outer.contains(pts[dist <= eps * (1 - 1e-9)], tol=1e-9).all()


# --------------------------------------------------------------------------- balls


@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("sides", [3, 4, 7, 16])
def test_ball_approximations_are_sound(n: int, sides: int) -> None:
    ball = Ball(center=np.arange(n, dtype=float), radius=1.7)
    inner, outer = ball.inscribed(sides), ball.circumscribed(sides)
    # inscribed: every vertex on the sphere, so the hull lies in the ball
    np.testing.assert_allclose(np.linalg.norm(inner.vertices - ball.center, axis=1), 1.7, rtol=1e-9)
    # circumscribed: every facet supports the ball, so the ball lies inside
    np.testing.assert_allclose(outer.b - outer.A @ ball.center, 1.7, rtol=1e-9)
    assert outer.contains(ball.center + 1.7 * sphere_directions(n, 500), tol=1e-9).all()
    assert inner.volume < ball.volume < outer.volume
    if n == 2:
        assert inner.chebyshev_radius == pytest.approx(1.7 * math.cos(math.pi / sides), rel=1e-9)
        assert inner.n_facets == sides and outer.n_facets == sides


@pytest.mark.parametrize("n", [2, 3])
def test_ball_expansion_is_the_circumscribed_polytope_of_the_larger_ball(n: int) -> None:
    ball = Ball(center=np.ones(n), radius=0.8)
    outer = expand(ball, 0.25, sides=12)
    np.testing.assert_allclose(outer.b - outer.A @ ball.center, 1.05, rtol=1e-9)
    # points at distance exactly 0.25 from the ball are inside
    assert outer.contains(ball.center + 1.05 * sphere_directions(n, 400), tol=1e-9).all()


def test_ball_errors() -> None:
    big = Ball(center=np.zeros(4), radius=1.0)
    for call in (lambda: big.inscribed(8), lambda: contract(big, 0.1), lambda: expand(big, 0.1)):
        with pytest.raises(DimensionError, match="2-D and 3-D only"):
            call()
    with pytest.raises(GeometryError, match="sides=2"):
        Ball(center=[0, 0], radius=1).inscribed(2)
    with pytest.raises(EmptyRegionError, match="radius -1"):
        Ball(center=[0, 0], radius=-1)
    with pytest.raises(DimensionError, match="n >= 2"):
        Ball(center=[0.0], radius=1)
    with pytest.raises(GeometryError, match="non-finite"):
        Ball(center=[0.0, np.nan], radius=1)
    with pytest.raises(GeometryError, match="give a Polytope or a Ball"):
        chebyshev_radius("disc")


@pytest.mark.parametrize("n", [2, 3])
def test_the_distance_helper_agrees_with_a_numerical_projection(n: int) -> None:
    from scipy.optimize import minimize

    region = random_hull(3, n)
    pts = np.random.default_rng(1).uniform(
        region.bbox[:, 0] - 1, region.bbox[:, 1] + 1, size=(15, n)
    )
    cons = {"type": "ineq", "fun": lambda y: region.b - region.A @ y}
    for x, dist in zip(pts, distances_to(region, pts), strict=True):
        res = minimize(
            lambda y, x=x: float(np.sum((y - x) ** 2)),
            region.chebyshev_centre,
            constraints=[cons],
            method="SLSQP",
            options={"ftol": 1e-14},
        )
        assert dist == pytest.approx(math.sqrt(res.fun), abs=1e-5)


def test_ball_takes_center_or_its_alias_centre_once():
    from abstraction.exceptions import GeometryError

    a, b = Ball(center=[1.0, 2.0], radius=1.0), Ball(centre=[1.0, 2.0], radius=1.0)
    assert a.center.tolist() == b.center.tolist() == b.centre.tolist() == [1.0, 2.0]
    with pytest.raises(GeometryError, match="center once"):
        Ball(center=[0.0, 0.0], centre=[0.0, 0.0], radius=1.0)
    with pytest.raises(GeometryError, match="center once"):
        Ball(radius=1.0)
