"""Feedback laws: vectorization, interpolation, Lipschitz constants, the unicycle mapping."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from abstraction.dynamics.function_law import FunctionLaw, paper_example1_law
from abstraction.dynamics.laws import (
    AffineLaw,
    Law,
    UnicycleLaw,
    affine_laws,
    interpolation_coefficients,
    unicycle_laws,
)
from abstraction.dynamics.systems import Unicycle
from abstraction.exceptions import LawError

seeds = st.integers(0, 2**32 - 1)
dims = st.sampled_from([2, 3])


def richardson_jacobian(func, x, h=1e-3):
    x = np.asarray(x, float)
    cols = []
    for a in range(x.size):
        e = np.zeros_like(x)
        e[a] = h
        d1 = (func(x + e) - func(x - e)) / (2 * h)
        d2 = (func(x + e / 2) - func(x - e / 2)) / h
        cols.append((4 * d2 - d1) / 3)
    return np.stack(cols, axis=-1)


def random_simplex(rng, n):
    """A random, reasonably shaped simplex of size about 1–2 (edges ≥ 0.25)."""
    while True:
        V = rng.uniform(-2, 2, size=(n + 1, n))
        edges = V[1:] - V[0]
        pair = np.linalg.norm(V[:, None] - V[None], axis=2)[np.triu_indices(n + 1, 1)]
        good = abs(np.linalg.det(edges)) > 0.05 * np.prod(np.linalg.norm(edges, axis=1))
        if good and pair.min() >= 0.25:
            return V


def random_barycentric(rng, k, size, floor=0.0):
    w = rng.dirichlet(np.ones(k), size=size)
    return floor + (1 - k * floor) * w


@given(seed=seeds, n=dims, m=st.integers(1, 3))
def test_affine_law_is_vectorized_and_matches_the_formula(seed, n, m):
    rng = np.random.default_rng(seed)
    K, k = rng.normal(size=(m, n)), rng.normal(size=m)
    law = AffineLaw(K=K, k=k)
    assert isinstance(law, Law) and (law.n, law.m) == (n, m)
    X = rng.normal(size=(7, n))
    batch = law(X)
    assert batch.shape == (7, m)
    for row, x in zip(batch, X, strict=True):
        np.testing.assert_allclose(row, K @ x + k, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(law(x), K @ x + k, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(law.jacobian(X[0]), K)
    assert law.jacobian(X).shape == (7, m, n)


@given(seed=seeds, n=dims, m=st.integers(1, 3))
def test_interpolation_reproduces_vertex_inputs_and_convex_combinations(seed, n, m):
    rng = np.random.default_rng(seed)
    V = random_simplex(rng, n)
    U = rng.normal(size=(n + 1, m))
    law = AffineLaw.interpolating(V, U)
    np.testing.assert_allclose(law(V), U, atol=1e-10)
    w = random_barycentric(rng, n + 1, 20)
    np.testing.assert_allclose(law(w @ V), w @ U, atol=1e-10)
    np.testing.assert_array_equal(law.domain, V)
    stacked = interpolation_coefficients(np.stack([V, V + 1.0]), np.stack([U, 2 * U]))
    np.testing.assert_allclose(stacked.K[0], law.K, atol=1e-10)
    np.testing.assert_allclose(stacked.K[1] @ (V[0] + 1.0) + stacked.k[1], 2 * U[0], atol=1e-10)


@given(seed=seeds, n=dims, m=st.integers(1, 3))
def test_affine_lipschitz_constants_are_exact(seed, n, m):
    rng = np.random.default_rng(seed)
    law = AffineLaw(K=rng.normal(size=(m, n)), k=rng.normal(size=m))
    x, y = rng.normal(size=(2, 50, n))
    quotients = np.abs(law(x) - law(y)) / np.linalg.norm(x - y, axis=1)[:, None]
    assert (quotients <= np.array(law.lipschitz) * (1 + 1e-12)).all()
    for i in range(m):  # attained along K_i
        direction = law.K[i] / np.linalg.norm(law.K[i])
        gap = abs(law(x[0] + direction)[i] - law(x[0])[i])
        assert gap == pytest.approx(law.lipschitz[i], rel=1e-12)


def test_batch_constructor_matches_the_validated_one():
    rng = np.random.default_rng(3)
    K, k, dom = rng.normal(size=(4, 2, 3)), rng.normal(size=(4, 2)), rng.normal(size=(4, 4, 3))
    laws = affine_laws(K, k, dom)
    x = rng.normal(size=(5, 3))
    for e, law in enumerate(laws):
        ref = AffineLaw(K=K[e], k=k[e], domain=dom[e])
        np.testing.assert_array_equal(law(x), ref(x))
        assert law.lipschitz == ref.lipschitz
        assert not law.K.flags.writeable


def test_function_law_vectorized_numeric_jacobian_and_estimated_lipschitz():
    def gamma(x):
        return np.stack([x[..., 0] ** 2, np.sin(x[..., 1]) + x[..., 0]], axis=-1)

    lo, hi = np.array([-1.0, 0.0]), np.array([2.0, 1.0])
    plain = FunctionLaw(function=gamma, n=2, m=2, lo=lo, hi=hi)
    fast = FunctionLaw(function=gamma, n=2, m=2, lo=lo, hi=hi, vectorized=True)
    X = np.random.default_rng(0).uniform(lo, hi, size=(30, 2))
    np.testing.assert_allclose(plain(X), fast(X), rtol=1e-15)
    np.testing.assert_allclose(plain(X), gamma(X), rtol=1e-15)
    x = X[0]
    exact = np.array([[2 * x[0], 0.0], [1.0, np.cos(x[1])]])
    np.testing.assert_allclose(plain.jacobian(x), exact, atol=1e-8)
    assert plain.estimated
    # ‖∇γ_1‖ = 2|x0| ≤ 4 (at x0 = 2); ‖∇γ_2‖ = √(1 + cos² x1) ≤ √2 (at x1 = 0): grid corners
    assert plain.lipschitz == pytest.approx((4.0, np.sqrt(2.0)), rel=1e-6)
    rng = np.random.default_rng(1)
    a, b = rng.uniform(lo, hi, size=(2, 500, 2))
    quotient = np.abs(gamma(a) - gamma(b)) / np.linalg.norm(a - b, axis=1)[:, None]
    assert (quotient <= np.array(plain.lipschitz) * (1 + 1e-6)).all()


def test_paper_example1_law():
    law = paper_example1_law()
    assert law.lipschitz == (1.0,) and not law.estimated
    X = np.random.default_rng(0).normal(size=(6, 2))
    np.testing.assert_array_equal(law(X)[:, 0], -X[:, 1])
    np.testing.assert_array_equal(law.jacobian(X[0]), [[0.0, -1.0]])


def random_point_law(rng):
    V = random_simplex(rng, 2)
    return AffineLaw.interpolating(V, rng.uniform(-1, 1, size=(3, 2)))


def states_with_point_in_domain(rng, law, lookahead, count):
    p = random_barycentric(rng, 3, count, floor=0.05) @ law.domain
    theta = rng.uniform(-np.pi, np.pi, size=count)
    xy = p - lookahead * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return np.column_stack([xy, theta])


@given(seed=seeds)
def test_unicycle_law_makes_the_lookahead_point_follow_the_point_law(seed):
    rng = np.random.default_rng(seed)
    point_law = random_point_law(rng)
    lookahead = float(rng.uniform(0.1, 1.0))
    uni = Unicycle(lookahead=lookahead, v_max=10.0, omega_max=10.0)
    law = UnicycleLaw(point_law=point_law, lookahead=lookahead)
    x0 = states_with_point_in_domain(rng, point_law, lookahead, 1)[0]
    horizon = min(1.0, 1.0 / np.linalg.norm(point_law.K, 2))  # growth of w stays ≤ e
    sol = solve_ivp(
        lambda t, x: uni.rhs(t, x, law(x)),
        (0.0, horizon),
        x0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    h = 1e-4 * horizon
    for t in np.linspace(0.1, 0.9, 9) * horizon:
        p_dot = (
            -uni.lookahead_point(sol.sol(t + 2 * h))
            + 8 * uni.lookahead_point(sol.sol(t + h))
            - 8 * uni.lookahead_point(sol.sol(t - h))
            + uni.lookahead_point(sol.sol(t - 2 * h))
        ) / (12 * h)
        np.testing.assert_allclose(p_dot, point_law(uni.lookahead_point(sol.sol(t))), atol=1e-7)


@given(seed=seeds)
def test_unicycle_law_jacobian_lipschitz_and_bounds(seed):
    rng = np.random.default_rng(seed)
    point_law = random_point_law(rng)
    lookahead = float(rng.uniform(0.1, 1.0))
    law = UnicycleLaw(point_law=point_law, lookahead=lookahead)
    X = states_with_point_in_domain(rng, point_law, lookahead, 40)
    vw = law(X)
    for x, row in zip(X[:5], vw[:5], strict=True):
        np.testing.assert_allclose(law(x), row, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(law.jacobian(x), richardson_jacobian(law, x), atol=1e-7)
    speed = np.linalg.norm(point_law(law.domain), axis=1).max()
    assert law.speed_bound == pytest.approx(speed)
    assert (np.abs(vw[:, 0]) <= speed + 1e-12).all()
    assert (np.abs(vw[:, 1]) <= speed / lookahead + 1e-12).all()
    Y = X + 1e-3 * rng.normal(size=X.shape)
    quotient = np.abs(law(X) - law(Y)) / np.linalg.norm(X - Y, axis=1)[:, None]
    assert (quotient <= np.array(law.lipschitz) * (1 + 1e-6)).all()


def test_unicycle_batch_constructor_matches_the_validated_one():
    rng = np.random.default_rng(4)
    points = [random_point_law(rng) for _ in range(5)]
    batch = unicycle_laws(points, 0.3)
    X = rng.normal(size=(6, 3))
    for law, point in zip(batch, points, strict=True):
        ref = UnicycleLaw(point_law=point, lookahead=0.3)
        assert law.lipschitz == pytest.approx(ref.lipschitz, rel=1e-12)
        assert law.speed_bound == pytest.approx(ref.speed_bound, rel=1e-12)
        np.testing.assert_array_equal(law(X), ref(X))
    with pytest.raises(LawError, match="domain"):
        unicycle_laws([points[0], AffineLaw(K=np.eye(2), k=[0, 0])], 0.3)


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: AffineLaw(K=np.ones((2, 3)), k=np.ones(3)), r"expected \(2,\)"),
        (lambda: AffineLaw(K=[[np.inf, 0]], k=[0]), "NaN or infinity"),
        (lambda: AffineLaw(K=np.ones((1, 2)), k=[0.0])(np.ones(3)), r"expected \(2,\)"),
        (lambda: AffineLaw.interpolating([[0, 0], [1, 1], [2, 2]], np.ones((3, 1))), "degenerate"),
        (lambda: FunctionLaw(function=abs, n=1, m=1), "lipschitz"),
        (lambda: FunctionLaw(function=abs, n=1, m=1, lipschitz=(-1.0,)), "lipschitz"),
        (lambda: FunctionLaw(function=lambda x: [1, 2], n=1, m=1, lipschitz=(1,))([0.0]), "1"),
        (
            lambda: UnicycleLaw(point_law=AffineLaw(K=np.ones((2, 3)), k=np.ones(2)), lookahead=1),
            "n = m = 2",
        ),
        (lambda: UnicycleLaw(point_law=AffineLaw(K=np.eye(2), k=[0, 0]), lookahead=1), "speed"),
        (
            lambda: UnicycleLaw(point_law=AffineLaw(K=np.eye(2), k=[0, 0]), lookahead=-1.0),
            "lookahead",
        ),
    ],
)
def test_malformed_laws_raise_law_error(make, fragment):
    with pytest.raises(LawError, match=fragment):
        make()
