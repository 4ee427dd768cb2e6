"""Dynamics catalogue: formulas, Jacobians vs finite differences, Lipschitz bounds vs quotients."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from abstraction.dynamics.bounds import InputBounds, LipschitzBounds, central_difference_jacobian
from abstraction.dynamics.systems import (
    Affine,
    Dynamics,
    InputAffine,
    Unicycle,
    paper_example1,
    single_integrator,
)
from abstraction.exceptions import DynamicsError

seeds = st.integers(0, 2**32 - 1)


def richardson_jacobian(func, x, h=1e-3):
    """Independent reference: 4th-order Richardson-extrapolated central differences."""
    x = np.asarray(x, float)
    cols = []
    for a in range(x.size):
        e = np.zeros_like(x)
        e[a] = 1.0

        def d(step, e=e):
            return (np.asarray(func(x + step * e)) - np.asarray(func(x - step * e))) / (2 * step)

        cols.append((4 * d(h / 2) - d(h)) / 3)
    return np.stack(cols, axis=-1)


def random_affine(rng, n, m):
    return Affine(
        A=rng.normal(size=(n, n)),
        B=rng.normal(size=(n, m)),
        c=rng.normal(size=n),
        input_bounds=InputBounds.box(-np.ones(m), np.ones(m)),
    )


def catalogue(rng, *, numeric=True):
    """One of each kind, with random parameters (optionally without the numeric one)."""
    n = int(rng.integers(2, 4))
    kinds = [
        random_affine(rng, n, int(rng.integers(1, 4))),
        single_integrator(n, float(rng.uniform(0.5, 2))),
        Unicycle(lookahead=float(rng.uniform(0.1, 1)), v_max=1.0, omega_max=2.0),
        paper_example1(),
        InputAffine(
            n=2,
            m=2,
            drift=lambda t, x: np.array([x[0] ** 2 * x[1], np.sin(x[1])]),
            input_field=lambda t, x: np.array([[1.0, x[1]], [x[0], 0.0]]),
            name="numeric",
        ),
    ]
    return kinds if numeric else kinds[:-1]


@given(seed=seeds)
def test_every_kind_follows_the_protocol_and_rhs_is_f0_plus_f_u(seed):
    rng = np.random.default_rng(seed)
    for dyn in catalogue(rng):
        assert isinstance(dyn, Dynamics)
        x, u, t = rng.normal(size=dyn.n), rng.normal(size=dyn.m), float(rng.normal())
        assert dyn.f0(t, x).shape == (dyn.n,)
        assert dyn.f(t, x).shape == (dyn.n, dyn.m)
        expected = dyn.f0(t, x) + sum(dyn.f(t, x)[:, i] * u[i] for i in range(dyn.m))
        np.testing.assert_allclose(dyn.rhs(t, x, u), expected, rtol=1e-12, atol=1e-12)


@given(seed=seeds)
def test_formulas_match_their_definitions(seed):
    rng = np.random.default_rng(seed)
    x, u = rng.normal(size=3), rng.normal(size=2)
    uni = Unicycle(lookahead=0.3, v_max=1.0, omega_max=1.0)
    th = x[2]
    np.testing.assert_allclose(
        uni.rhs(0.0, x, u), [u[0] * np.cos(th), u[0] * np.sin(th), u[1]], atol=1e-14
    )
    np.testing.assert_allclose(
        uni.lookahead_point(x), [x[0] + 0.3 * np.cos(th), x[1] + 0.3 * np.sin(th)], atol=1e-14
    )
    y, w = rng.normal(size=2), float(rng.normal())
    ex1 = paper_example1()  # ẋ1 = −sin x1 − x2 u, ẋ2 = −x2 + x1 u
    np.testing.assert_allclose(
        ex1.rhs(0.0, y, [w]), [-np.sin(y[0]) - y[1] * w, -y[1] + y[0] * w], atol=1e-14
    )
    dyn = random_affine(rng, 3, 2)
    z, v = rng.normal(size=3), rng.normal(size=2)
    np.testing.assert_allclose(dyn.rhs(0.0, z, v), dyn.A @ z + dyn.B @ v + dyn.c, atol=1e-12)


@given(seed=seeds)
def test_jacobians_match_finite_differences(seed):
    rng = np.random.default_rng(seed)
    for dyn in catalogue(rng):
        x = rng.uniform(-2, 2, size=dyn.n)
        ref0 = richardson_jacobian(lambda y, dyn=dyn: dyn.f0(0.0, y), x)
        np.testing.assert_allclose(dyn.jacobian_f0(0.0, x), ref0, atol=1e-7)
        ref = np.transpose(richardson_jacobian(lambda y, dyn=dyn: dyn.f(0.0, y), x), (1, 0, 2))
        jac = dyn.jacobian_f(0.0, x)
        assert jac.shape == (dyn.m, dyn.n, dyn.n)
        np.testing.assert_allclose(jac, ref, atol=1e-7)


def test_numeric_jacobian_of_a_known_function():
    x = np.array([1.5, -0.7])
    dyn = catalogue(np.random.default_rng(0))[-1]
    exact = np.array([[2 * x[0] * x[1], x[0] ** 2], [0.0, np.cos(x[1])]])
    np.testing.assert_allclose(dyn.jacobian_f0(0.0, x), exact, rtol=1e-8)
    exact_f = np.zeros((2, 2, 2))
    exact_f[0, 1, 0] = 1.0  # f_1 = (1, x0)
    exact_f[1, 0, 1] = 1.0  # f_2 = (x1, 0)
    np.testing.assert_allclose(dyn.jacobian_f(0.0, x), exact_f, atol=1e-9)
    np.testing.assert_allclose(
        central_difference_jacobian(lambda y: np.array([y[0] * y[1]]), [2.0, 3.0]),
        [[3.0, 2.0]],
        rtol=1e-9,
    )


def max_quotient(func, lo, hi, rng, pairs=400):
    """Largest ‖g(x) − g(y)‖/‖x − y‖ over random pairs in the box, some of them close."""
    best = 0.0
    for _ in range(pairs):
        x = rng.uniform(lo, hi)
        scale = 10.0 ** rng.uniform(-4, 0)
        y = np.clip(x + scale * rng.normal(size=x.size) * (hi - lo), lo, hi)
        if np.linalg.norm(x - y) > 0:
            best = max(best, np.linalg.norm(func(x) - func(y)) / np.linalg.norm(x - y))
    return best


@given(seed=seeds)
def test_lipschitz_bounds_dominate_difference_quotients(seed):
    rng = np.random.default_rng(seed)
    for dyn in catalogue(rng, numeric=False):  # the estimated kind: see the next tests
        lo = rng.uniform(-2, 0, size=dyn.n)
        hi = lo + rng.uniform(0.1, 2, size=dyn.n)
        bounds = dyn.lipschitz(lo, hi)
        assert isinstance(bounds, LipschitzBounds) and len(bounds.f) == dyn.m
        q0 = max_quotient(lambda y, dyn=dyn: dyn.f0(0.0, y), lo, hi, rng, pairs=60)
        assert q0 <= bounds.f0 * (1 + 1e-9) + 1e-12
        for i in range(dyn.m):
            qi = max_quotient(lambda y, dyn=dyn, i=i: dyn.f(0.0, y)[:, i], lo, hi, rng, pairs=60)
            assert qi <= bounds.f[i] * (1 + 1e-9) + 1e-12


@given(seed=seeds)
def test_exact_lipschitz_constants_are_tight(seed):
    rng = np.random.default_rng(seed)
    dyn = random_affine(rng, 3, 2)
    bounds = dyn.lipschitz(-np.ones(3), np.ones(3))
    assert not bounds.estimated and bounds.f == (0.0, 0.0)
    top = np.linalg.svd(dyn.A)[2][0]  # the top right singular vector attains ‖A‖₂
    x = rng.uniform(-0.5, 0.5, size=3)
    quotient = np.linalg.norm(dyn.f0(0, x + 0.1 * top) - dyn.f0(0, x)) / 0.1
    assert quotient == pytest.approx(bounds.f0, rel=1e-12)
    uni = Unicycle(lookahead=0.5, v_max=1, omega_max=1)
    l_v = uni.lipschitz([0, 0, 0], [1, 1, 1]).f[0]
    th = float(rng.uniform(0, 1))
    step = 1e-6  # f_v = (cos θ, sin θ, 0): quotient → 1 for close angles
    q = np.linalg.norm(uni.f(0, [0, 0, th + step])[:, 0] - uni.f(0, [0, 0, th])[:, 0]) / step
    assert q == pytest.approx(l_v, rel=1e-6)
    assert paper_example1().lipschitz([-1, -1], [1, 1]) == LipschitzBounds(f0=1.0, f=(1.0,))


def test_estimated_lipschitz_on_a_function_whose_supremum_is_known():
    # f0 = (x0², 0): ‖J‖ = 2|x0|, largest at the box corner; f_1 = (x1, 0): L = 1.
    dyn = InputAffine(
        n=2,
        m=1,
        drift=lambda t, x: np.array([x[0] ** 2, 0.0]),
        input_field=lambda t, x: np.array([x[1], 0.0]),
    )
    bounds = dyn.lipschitz([-1.0, 0.0], [3.0, 1.0])
    assert bounds.estimated
    assert bounds.f0 == pytest.approx(6.0, rel=1e-6)
    assert bounds.f[0] == pytest.approx(1.0, rel=1e-6)


def test_time_varying_lipschitz_samples_times():
    dyn = InputAffine(
        n=1,
        m=1,
        drift=lambda t, x: np.array([t * x[0]]),
        input_field=lambda t, x: np.array([1.0]),
        time_invariant=False,
    )
    assert dyn.lipschitz([0.0], [1.0], t_range=(0.0, 2.0)).f0 == pytest.approx(2.0, rel=1e-6)


@given(seed=seeds)
def test_input_bounds_membership(seed):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2, 0, size=3)
    hi = lo + rng.uniform(0.1, 2, size=3)
    box = InputBounds.box(lo, hi)
    u = rng.uniform(-3, 3, size=(50, 3))
    expected = ((u >= lo - 1e-9) & (u <= hi + 1e-9)).all(axis=1)
    np.testing.assert_array_equal(box.contains(u), expected)
    radius, sides = float(rng.uniform(0.1, 2)), int(rng.integers(3, 20))
    poly = InputBounds.inner_polygon(radius, sides=sides)
    corners = radius * np.stack(
        [
            np.cos(2 * np.pi * np.arange(sides) / sides),
            np.sin(2 * np.pi * np.arange(sides) / sides),
        ],
        axis=1,
    )
    assert poly.contains(corners).all()  # inscribed: its corners are on the circle
    pts = rng.uniform(-radius, radius, size=(200, 2))
    inside = poly.contains(pts)
    assert (np.linalg.norm(pts[inside], axis=1) <= radius * (1 + 1e-9)).all()
    assert inside[np.linalg.norm(pts, axis=1) <= radius * np.cos(np.pi / sides) - 1e-9].all()


def test_single_integrator_and_unicycle_point_dynamics():
    dyn = single_integrator(3, [1.0, 2.0, 3.0])
    assert dyn.is_single_integrator and dyn.m == 3
    assert dyn.input_bounds.contains([1.0, -2.0, 3.0]) and not dyn.input_bounds.contains(
        [0, 0, 3.1]
    )
    assert not random_affine(np.random.default_rng(1), 2, 2).is_single_integrator
    uni = Unicycle(lookahead=0.25, v_max=1.0, omega_max=2.0)
    point = uni.point_dynamics(sides=8)
    assert point.is_single_integrator and uni.point_speed_bound == 0.5
    assert np.allclose(point.input_bounds.h, 0.5 * np.cos(np.pi / 8))


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: Affine(A=np.zeros((2, 3)), B=np.eye(2)), "A"),
        (lambda: Affine(A=np.eye(2), B=np.ones((3, 1))), "B"),
        (lambda: Affine(A=np.eye(2), B=np.eye(2), c=[np.nan, 0]), "NaN"),
        (lambda: Affine(A=np.eye(2), B=np.eye(2), input_bounds=InputBounds.box(-1, 1, m=3)), "3"),
        (lambda: Affine(A=[["a", 1], [0, 0]], B=np.eye(2)), "not numeric"),
        (lambda: InputBounds(H=[[0.0, 0.0]], h=[1.0]), "row 0 is zero"),
        (lambda: InputBounds.box([1.0], [0.0]), "swap"),
        (lambda: single_integrator(2, -1.0), "u_max"),
        (lambda: Unicycle(lookahead=0.0, v_max=1, omega_max=1), "lookahead"),
        (lambda: InputAffine(n=0, m=1, drift=abs, input_field=abs), "n=0"),
    ],
)
def test_malformed_dynamics_raise_dynamics_error(make, fragment):
    with pytest.raises(DynamicsError, match=fragment):
        make()


def test_bad_states_and_callable_outputs_are_named():
    dyn = single_integrator(2, 1.0)
    with pytest.raises(DynamicsError, match=r"expected \(2,\)"):
        dyn.f0(0.0, [1.0, 2.0, 3.0])
    with pytest.raises(DynamicsError, match="input u"):
        dyn.rhs(0.0, [1.0, 2.0], [1.0])
    bad = InputAffine(n=2, m=1, drift=lambda t, x: [0.0], input_field=lambda t, x: [[1.0], [0.0]])
    with pytest.raises(DynamicsError, match=r"drift\(t, x\) returned shape \(1,\)"):
        bad.f0(0.0, [0.0, 0.0])
    nan = InputAffine(n=1, m=1, drift=lambda t, x: [np.nan * x[0]], input_field=lambda t, x: [1.0])
    with pytest.raises(DynamicsError, match="not finite"):
        nan.f0(0.0, [-1.0])
