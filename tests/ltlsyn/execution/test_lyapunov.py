import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from abstraction.dynamics.function_law import FunctionLaw
from abstraction.dynamics.systems import InputAffine
from ltlsyn.exceptions import StabilityError, TriggerError
from ltlsyn.execution.linearization import closed_loop_jacobian, estimate_constants
from ltlsyn.execution.lyapunov import (
    LyapunovConstants,
    horizon_gain,
    lyapunov_constants,
    unit_constants,
)
from tests.ltlsyn.execution.event_systems import example1, example1_jacobian, stable_linear


@given(stable_linear())
def test_lyapunov_constants_solve_the_equation(case):
    A = case.closed_loop
    c = lyapunov_constants(A)
    # residual of AᵀP + PA = −Q, and the constants from P's spectrum
    assert np.allclose(A.T @ c.P + c.P @ A, -np.eye(A.shape[0]), atol=1e-8)
    eig = np.linalg.eigvalsh(c.P)
    assert (c.c1, c.c2, c.c3, c.c4) == pytest.approx((eig[0], eig[-1], 1.0, 2 * eig[-1]))
    assert c.source == "lyapunov" and not c.estimated
    assert c.ratio == pytest.approx(c.c1 * c.c3 / (c.c2 * c.c4))


@settings(max_examples=20)
@given(stable_linear())
def test_gain_bounds_the_error_of_a_forced_linear_system(case):
    # Proposition "pr:e" for ė = A e + δ(t): sup‖e‖ ≤ (c2 c4)/(c1 c3) sup‖δ‖,
    # checked against a simulation with a bounded disturbance.
    A = case.closed_loop
    n = A.shape[0]
    c = lyapunov_constants(A)
    freq = np.arange(1, n + 1)

    def delta(t):
        return np.sign(np.sin(freq * t + 0.3)) / np.sqrt(n)  # ‖δ‖ = 1

    sol = solve_ivp(lambda t, e: A @ e + delta(t), (0, 10), np.zeros(n), max_step=0.02, rtol=1e-9)
    assert np.linalg.norm(sol.y, axis=0).max() <= c.gain * 1.0 + 1e-9


def test_lyapunov_constants_with_a_given_Q():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    Q = np.diag([2.0, 5.0])
    c = lyapunov_constants(A, Q=Q)
    assert np.allclose(A.T @ c.P + c.P @ A, -Q)
    assert c.c3 == pytest.approx(2.0)


@pytest.mark.parametrize(
    "A, Q, fragment",
    [
        ([[0.1, 0.0], [0.0, -1.0]], None, "not Hurwitz"),
        ([[0.0, 1.0], [-1.0, 0.0]], None, "not Hurwitz"),
        ([[-1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, -1.0]], "not positive definite"),
        ([[-1.0, 0.0], [0.0, -1.0]], [[1.0, 1.0], [0.0, 1.0]], "not symmetric"),
        ([[-1.0, 0.0]], None, "square"),
        ([[np.nan, 0.0], [0.0, -1.0]], None, "NaN"),
    ],
)
def test_lyapunov_constants_reject_bad_input(A, Q, fragment):
    with pytest.raises(StabilityError, match=fragment):
        lyapunov_constants(A, Q=Q)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"c1": 0.0, "c2": 1.0, "c3": 1.0, "c4": 1.0}, "c1"),
        ({"c1": 1.0, "c2": 1.0, "c3": -1.0, "c4": 1.0}, "c3"),
        ({"c1": 2.0, "c2": 1.0, "c3": 1.0, "c4": 1.0}, "c1 ≤ c2"),
        ({"c1": 1.0, "c2": 1.0, "c3": 1.0, "c4": np.inf}, "c4"),
        ({"c1": 1.0, "c2": 1.0, "c3": 1.0, "c4": "x"}, "not a number"),
        ({"c1": 1.0, "c2": 1.0, "c3": 1.0, "c4": 1.0, "source": "magic"}, "source"),
    ],
)
def test_constants_validate(kwargs, fragment):
    with pytest.raises(TriggerError, match=fragment):
        LyapunovConstants(**kwargs)


def test_unit_constants_are_the_papers_choice():
    c = unit_constants()
    assert (c.c1, c.c2, c.c3, c.c4) == (1.0, 1.0, 1.0, 1.0)
    assert c.threshold(0.05) == 0.05 and c.source == "unit" and c.estimated
    with pytest.raises(TriggerError, match="eps"):
        c.threshold(0.0)


def _central_difference(F, x, h=1e-6):
    cols = [(F(x + h * e) - F(x - h * e)) / (2 * h) for e in np.eye(len(x))]
    return np.array(cols).T


@pytest.mark.parametrize("x", [[0.0, 1.0], [0.3, -0.7], [-1.2, 0.4]])
def test_closed_loop_jacobian_matches_finite_differences(x):
    dyn, law, _ = example1()
    x = np.array(x)

    def F(y):
        return dyn.rhs(0.0, y, law(y))

    got = closed_loop_jacobian(dyn, law, 0.0, x)
    assert np.allclose(got, _central_difference(F, x), atol=1e-7)
    assert np.allclose(got, example1_jacobian(x), atol=1e-12)


def test_estimate_on_example1_is_marked_and_consistent():
    dyn, law, x0 = example1()
    c = estimate_constants(dyn, law, x0, horizon=15.0, samples=120)
    assert c.source == "estimate" and c.estimated and "estimate" in c.note
    # recompute c3 for the returned P on the same sample times with the hand Jacobian
    ref = solve_ivp(
        lambda t, y: dyn.rhs(t, y, law(y)),
        (0, 15),
        x0,
        t_eval=np.linspace(0, 15, 120),
        rtol=1e-8,
        atol=1e-10,
    )
    decay = [
        np.linalg.eigvalsh(-(example1_jacobian(y).T @ c.P + c.P @ example1_jacobian(y)))[0]
        for y in ref.y.T
    ]
    assert c.c3 == pytest.approx(min(decay), rel=1e-6)
    eig = np.linalg.eigvalsh(c.P)
    assert (c.c1, c.c2, c.c4) == pytest.approx((eig[0], eig[-1], 2 * eig[-1]))
    # P = I gives ratio 1/2 at x(0) = (0, 1) (−(A + Aᵀ) has eigenvalues 1 and 3 there)
    assert c.ratio >= 0.5 - 1e-9


@settings(max_examples=30)
@given(stable_linear())
def test_estimate_on_a_linear_system_is_at_least_the_lyapunov_ratio(case):
    c = estimate_constants(case.dyn, case.law, case.x0, horizon=2.0, samples=10)
    assert c.ratio >= lyapunov_constants(case.closed_loop).ratio * (1 - 1e-9)


def test_estimate_rejects_an_unstable_closed_loop():
    dyn = InputAffine(
        n=2, m=1, drift=lambda t, x: 0.5 * x, input_field=lambda t, x: np.array([1.0, 0.0])
    )
    law = FunctionLaw(function=lambda x: np.array([0.0]), n=2, m=1, lipschitz=(0.0,))
    with pytest.raises(StabilityError, match="AS:exp"):
        estimate_constants(dyn, law, [1.0, 1.0], horizon=1.0, samples=5)


def test_estimate_rejects_a_bad_horizon():
    dyn, law, x0 = example1()
    with pytest.raises(TriggerError, match="horizon"):
        estimate_constants(dyn, law, x0, horizon=-1.0)


@settings(max_examples=50)
@given(stable_linear(), st.floats(0.1, 5.0), st.floats(-1.0, 1.0))
def test_horizon_gain_bounds_the_integral_of_the_matrix_exponential(case, horizon, shift):
    # G(T) ≥ ∫_0^T ‖e^{As}‖₂ ds (trapezoid on a fine grid), for stable and unstable A
    A = case.closed_loop + shift * np.eye(case.closed_loop.shape[0])
    g = horizon_gain(A, horizon)
    s = np.linspace(0.0, horizon, 101)
    norms = np.array([np.linalg.norm(expm(A * v), 2) for v in s])
    assert g.gain >= np.trapezoid(norms, s) * (1 - 1e-3)
    assert g.ratio == pytest.approx(1 / g.gain) and g.threshold(0.1) == pytest.approx(0.1 / g.gain)
    assert g.log_norm == pytest.approx(np.linalg.eigvalsh(0.5 * (A + A.T))[-1])


@pytest.mark.parametrize("mu", [-2.0, 0.0, 0.7])
def test_horizon_gain_is_exact_for_a_multiple_of_the_identity(mu):
    # e^{μ s} I: the integral (e^{μT} − 1)/μ is attained, and the forced error reaches it
    T = 1.5
    g = horizon_gain(mu * np.eye(2), T)
    exact = T if mu == 0 else np.expm1(mu * T) / mu
    assert g.gain == pytest.approx(exact, rel=1e-12)
    sol = solve_ivp(
        lambda t, e: mu * e + np.array([1.0, 0.0]), (0, T), np.zeros(2), rtol=1e-11, atol=1e-13
    )
    assert np.linalg.norm(sol.y[:, -1]) == pytest.approx(g.gain, rel=1e-8)


def test_horizon_gain_rejects_bad_input():
    with pytest.raises(TriggerError, match="horizon"):
        horizon_gain(np.eye(2), 0.0)
    with pytest.raises(StabilityError, match="square"):
        horizon_gain(np.ones((2, 3)), 1.0)
