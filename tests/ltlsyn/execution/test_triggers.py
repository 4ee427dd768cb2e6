import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from abstraction.dynamics.laws import AffineLaw, UnicycleLaw
from ltlsyn.exceptions import StabilityError, TriggerError
from ltlsyn.execution.lyapunov import LyapunovConstants, lyapunov_constants, unit_constants
from ltlsyn.execution.trigger_design import (
    TriggerDesign,
    delta_trigger,
    kappa_bound,
    kappa_trigger,
    state_difference_trigger,
)
from ltlsyn.execution.triggers import (
    DeltaTrigger,
    KappaTrigger,
    PeriodicTrigger,
    StateDifferenceTrigger,
    state_difference_radius,
)
from ltlsyn.execution.tube import LookaheadCoordinates, StateCoordinates, coordinates_for
from tests.ltlsyn.execution.event_systems import (
    EPS,
    example1,
    example1_delta_norm,
    stable_linear,
    strip_unicycle,
)

coords = st.floats(-1.5, 1.5, allow_nan=False)
points = st.tuples(coords, coords).map(np.array)


@given(points, points)
def test_delta_trigger_is_eps1_minus_the_hand_formula(x, x_k):
    dyn, law, _ = example1()
    g = DeltaTrigger(threshold=EPS).event_function(dyn, law, 0.0, x_k)
    assert g(0.0, x) == pytest.approx(EPS - example1_delta_norm(x, x_k), abs=1e-12)
    assert g(0.0, x_k) == EPS  # δ vanishes at the sample
    batch = g.values(np.zeros(2), np.stack([x, x_k]))
    assert batch == pytest.approx([g(0.0, x), EPS], abs=1e-12)


def test_delta_trigger_from_constants_follows_the_bound_not_the_inverted_ratio():
    c = LyapunovConstants(c1=1.0, c2=2.0, c3=3.0, c4=4.0)
    trig = delta_trigger(0.1, constants=c)
    assert trig.threshold == pytest.approx(0.1 * (1.0 * 3.0) / (2.0 * 4.0))
    assert trig.eps == 0.1 and trig.constants is c
    assert delta_trigger(0.1, constants="unit").threshold == 0.1


gains = st.one_of(st.just(0.0), st.floats(1e-6, 5.0))


@given(gains, gains, st.floats(1e-4, 1.0))
def test_state_difference_radius_keeps_the_lemma_bound(beta, alpha, eps1):
    r = state_difference_radius(beta, alpha, eps1)
    assert r >= 0.0
    if alpha == beta == 0.0:  # δ ≡ 0 whatever the state difference: no bound needed
        assert r == np.inf
        return
    # the quadratic bound of Lemma "l:del" at radius r stays within ε1 …
    assert alpha * r * r + beta * r <= eps1 * (1 + 1e-12)
    # … and r is below the exact root (the paper's relaxation)
    if alpha > 0:
        # (√(β² + 4αε1) − β)/(2α), written without cancellation
        denominator = np.sqrt(beta * beta + 4 * alpha * eps1) + beta
        if denominator > 0:
            assert r <= 2 * eps1 / denominator * (1 + 1e-12)


@given(points, st.floats(0.0, 1.0), st.floats(0.0, 2 * np.pi))
def test_state_difference_condition_implies_delta_bound_on_example1(x_k, frac, angle):
    # Proposition "sufficiency" on Example 1 (L_γ = L_f = 1): any x within the radius
    # of x_k has ‖δ‖ ≤ ε1, by the hand formula for ‖δ‖.
    dyn, law, _ = example1()
    trig = state_difference_trigger(dyn, law, EPS, constants="unit", lo=[-2, -2], hi=[2, 2])
    assert trig.alpha == 1.0 and trig.law_lipschitz == (1.0,)
    radius = trig.radius_function(dyn, law, 0.0, x_k)(0.0)
    assert radius == pytest.approx(
        state_difference_radius(float(np.linalg.norm(x_k)), 1.0, EPS)
    )  # β = L_γ ‖f(x_k)‖ = ‖x_k‖
    x = x_k + frac * radius * np.array([np.cos(angle), np.sin(angle)])
    assert example1_delta_norm(x, x_k) <= EPS * (1 + 1e-9)
    g = trig.event_function(dyn, law, 0.0, x_k)
    assert g(0.0, x) == pytest.approx(radius - np.linalg.norm(x - x_k), abs=1e-12)


@given(stable_linear(), st.floats(0.0, 1.0), st.integers(0, 10**6))
def test_kappa_and_state_difference_imply_delta_bound_on_linear_systems(case, frac, seed):
    rng = np.random.default_rng(seed)
    dyn, law = case.dyn, case.law
    lo, hi = -3 * np.ones(dyn.n), 3 * np.ones(dyn.n)
    for trig in (
        kappa_trigger(dyn, law, EPS, constants=case.constants, lo=lo, hi=hi, grid=3),
        state_difference_trigger(dyn, law, EPS, constants=case.constants, lo=lo, hi=hi),
    ):
        x_k = rng.uniform(-2, 2, dyn.n)
        radius = trig.radius_function(dyn, law, 0.0, x_k)(0.0)
        direction = rng.normal(size=dyn.n)
        x = x_k + frac * radius * direction / np.linalg.norm(direction)
        delta = dyn.B @ (law(x_k) - law(x))  # δ by hand for ẋ = Ax + Bu
        assert np.linalg.norm(delta) <= trig.threshold * (1 + 1e-9)


def test_kappa_bound_of_example1_is_the_corner_norm():
    # κ = L_γ · sup ‖f(x)‖ = sup ‖x‖ over the box: its corner
    dyn, law, _ = example1()
    assert kappa_bound(dyn, law, [-1.1, -1.1], [1.1, 1.1]) == pytest.approx(1.1 * np.sqrt(2))
    assert kappa_bound(dyn, law, [0.5, -1.0], [2.0, 0.5]) == pytest.approx(np.hypot(2.0, 1.0))


@given(stable_linear())
def test_kappa_bound_of_a_linear_system(case):
    # constant fields: κ = max_i L_γ^i · Σ_i ‖b_i‖, L_γ^i the row norms of K
    kappa = kappa_bound(case.dyn, case.law, -np.ones(case.dyn.n), np.ones(case.dyn.n), grid=3)
    expected = np.linalg.norm(case.law.K, axis=1).max() * np.linalg.norm(case.dyn.B, axis=0).sum()
    assert kappa == pytest.approx(expected)


def test_kappa_trigger_of_a_constant_law_never_fires():
    # a constant law: the held input equals the continuous one, δ ≡ 0, κ = 0
    from ltlsyn.execution.simulation import simulate

    dyn, _, _ = example1()
    constant = AffineLaw(K=np.zeros((1, 2)), k=[0.3])
    trig = kappa_trigger(dyn, constant, EPS, constants="unit", lo=[-1, -1], hi=[1, 1])
    assert trig.kappa == 0.0
    run = simulate(dyn, constant, [0.0, 1.0], trigger=trig, horizon=2.0)
    assert run.n_events == 0
    assert run.tube_error <= 1e-9


def test_state_difference_radius_degenerate_cases():
    from ltlsyn.execution.triggers import state_difference_radius

    # β = 0: the paper's relaxation is 0; the exact root of α r² = ε1 is used instead
    assert state_difference_radius(0.0, 4.0, 0.04) == pytest.approx(0.1)
    assert 4.0 * 0.1**2 == pytest.approx(0.04)
    # α = β = 0: δ ≡ 0, never sample
    assert state_difference_radius(0.0, 0.0, 0.04) == np.inf
    # otherwise the paper's formula, below the exact root
    r = state_difference_radius(1.0, 2.0, 0.05)
    assert r == pytest.approx(0.05 / (1 + 0.4))
    assert 2.0 * r**2 + r <= 0.05


def test_periodic_trigger_counts_down_to_the_next_sample():
    g = PeriodicTrigger(period=0.3).event_function(None, None, 2.0, None)
    assert g(2.0, None) == pytest.approx(0.3)
    assert g(2.3, None) == pytest.approx(0.0)
    assert g.values(np.array([2.1, 2.5]), None) == pytest.approx([0.2, -0.2])


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: DeltaTrigger(threshold=0.0), "threshold"),
        (lambda: DeltaTrigger(threshold=np.nan), "threshold"),
        (lambda: KappaTrigger(threshold=0.1, kappa=-1.0), "kappa"),
        (lambda: PeriodicTrigger(period="soon"), "not a number"),
        (lambda: StateDifferenceTrigger(threshold=0.1, alpha=-1, law_lipschitz=(1,)), "alpha"),
        (lambda: StateDifferenceTrigger(threshold=0.1, alpha=1, law_lipschitz=(-1,)), "lipschitz"),
        (lambda: StateDifferenceTrigger(threshold=0.1, alpha=1, law_lipschitz=()), "lipschitz"),
        (lambda: TriggerDesign(kind="sometimes", eps=0.1), "kind"),
        (lambda: TriggerDesign(kind="delta"), "eps"),
        (lambda: TriggerDesign(kind="periodic"), "period"),
        (lambda: TriggerDesign(kind="kappa", eps=0.1), "domain box"),
        (lambda: TriggerDesign(kind="delta", eps=0.1, constants="guess"), "constants"),
        (lambda: delta_trigger(0.1, constants="lyapunov"), "constants must be"),
        (lambda: delta_trigger(-0.1, constants="unit"), "eps"),
    ],
)
def test_bad_trigger_parameters_raise(make, fragment):
    with pytest.raises(TriggerError, match=fragment):
        make()


def test_design_with_lyapunov_constants_on_affine_and_nonlinear_laws():
    case_A = np.array([[0.0, 1.0], [-2.0, -1.0]])
    from abstraction.dynamics.systems import Affine

    dyn = Affine(A=case_A, B=np.array([[0.0], [1.0]]))
    law = AffineLaw(K=[[-1.0, -1.0]], k=[0.0])
    design = TriggerDesign(kind="delta", eps=EPS)
    c = design.constants_for(dyn, law, 0.0, np.array([1.0, 0.0]))
    expected = lyapunov_constants(case_A + np.array([[0.0], [1.0]]) @ np.array([[-1.0, -1.0]]))
    assert not c.estimated and c.ratio == pytest.approx(expected.ratio)
    trig = design.for_law(dyn, law, 0.0, [1.0, 0.0])
    assert trig.threshold == pytest.approx(expected.ratio * EPS)
    dyn1, law1, x0 = example1()
    c1 = design.constants_for(dyn1, law1, 0.0, x0)
    assert c1.estimated and "not linear" in c1.note
    with pytest.raises(StabilityError, match="Hurwitz"):
        design.constants_for(dyn, AffineLaw(K=[[5.0, 0.0]], k=[0.0]), 0.0, np.zeros(2))
    assert (
        design.__class__(kind="delta", eps=EPS, constants="unit")
        .for_law(dyn, law, 0.0, [1.0, 0.0])
        .threshold
        == EPS
    )


# --------------------------------------------------------------------- tube coordinates


def test_coordinates_for_picks_the_lookahead_point_for_a_unicycle():
    assert isinstance(coordinates_for(strip_unicycle()), LookaheadCoordinates)
    assert coordinates_for(strip_unicycle(0.3)).margin == 0.3
    assert isinstance(coordinates_for(example1()[0]), StateCoordinates)
    with pytest.raises(TriggerError, match="lookahead"):
        LookaheadCoordinates(lookahead=0.0)


@given(st.tuples(coords, coords, st.floats(-4.0, 4.0)).map(np.array))
def test_lookahead_input_fields_are_derivatives_of_the_point(x):
    # g_i = J_p f_i, checked by differentiating p(x) along f_i numerically
    uni = strip_unicycle(0.2)
    cmap = LookaheadCoordinates(lookahead=0.2)
    fields = cmap.input_fields(uni, 0.0, x)
    h = 1e-6
    for i in range(2):
        f_i = uni.f(0.0, x)[:, i]
        numeric = (cmap.map(x + h * f_i) - cmap.map(x - h * f_i)) / (2 * h)
        assert fields[:, i] == pytest.approx(numeric, abs=1e-7)
    assert cmap.input_fields_batch(uni, np.zeros(1), x[None])[0] == pytest.approx(fields)
    assert cmap.map(x) == pytest.approx(uni.lookahead_point(x))


def test_lookahead_field_lipschitz_constants_bound_difference_quotients():
    uni = strip_unicycle(0.2)
    cmap = LookaheadCoordinates(lookahead=0.2)
    bounds = cmap.input_field_lipschitz(uni, [-1, -1, -4], [1, 1, 4])
    rng = np.random.default_rng(0)
    worst = np.zeros(2)
    for _ in range(500):
        a, b = rng.uniform([-1, -1, -4], [1, 1, 4], (2, 3))
        quotient = np.linalg.norm(
            cmap.input_fields(uni, 0, a) - cmap.input_fields(uni, 0, b), axis=0
        ) / np.linalg.norm(a - b)
        worst = np.maximum(worst, quotient)
    assert np.all(worst <= np.array(bounds) + 1e-12)
    assert worst == pytest.approx(bounds, rel=0.2)  # and they are nearly attained


def test_lookahead_delta_is_the_point_velocity_error():
    # δ_p = ṗ_e − (K p_e + k): the event-triggered point's velocity minus the point law
    uni = strip_unicycle(0.2)
    point = AffineLaw(K=[[-1.0, 0.2], [0.0, -2.0]], k=[0.5, 0.1])
    law = UnicycleLaw(point_law=point, lookahead=0.2, speed_bound=3.0)
    cmap = LookaheadCoordinates(lookahead=0.2)
    x_k = np.array([0.1, 0.2, 0.3])
    g = DeltaTrigger(threshold=1.0).event_function(uni, law, 0.0, x_k, coordinates=cmap)
    for x in itertools.product([-0.3, 0.4], [0.0, 0.5], [-1.0, 2.0]):
        x = np.array(x)
        p_dot = cmap.jacobian(x) @ uni.rhs(0.0, x, law(x_k))
        delta = p_dot - point(cmap.map(x))
        assert g(0.0, x) == pytest.approx(1.0 - np.linalg.norm(delta), abs=1e-12)
    assert cmap.closed_loop_matrix(uni, law, 0.0, x_k) == pytest.approx(point.K)
    with pytest.raises(TriggerError, match="point_law"):
        cmap.closed_loop_matrix(uni, point, 0.0, x_k)


def test_unit_constants_are_reused_by_designs():
    design = TriggerDesign(
        kind="kappa", eps=EPS, constants=unit_constants(), lo=[-1, -1], hi=[1, 1]
    )
    dyn, law, x0 = example1()
    trig = design.for_law(dyn, law, 0.0, x0)
    assert isinstance(trig, KappaTrigger) and trig.threshold == EPS
    assert trig.kappa == pytest.approx(np.sqrt(2))


def test_design_horizon_and_auto_constants():
    fts_law = AffineLaw(K=np.zeros((2, 2)), k=[1.0, 0.0])  # constant velocity: K = 0
    from abstraction.dynamics.systems import single_integrator

    dyn = single_integrator(2, 2.0)
    x = np.array([0.2, 0.3])
    with pytest.raises(StabilityError, match="Hurwitz"):
        TriggerDesign(kind="delta", eps=EPS).constants_for(dyn, fts_law, 0.0, x, horizon=2.0)
    with pytest.raises(TriggerError, match="finite horizon"):
        TriggerDesign(kind="delta", eps=EPS, constants="horizon").constants_for(
            dyn, fts_law, 0.0, x
        )
    g = TriggerDesign(kind="delta", eps=EPS, constants="horizon").constants_for(
        dyn, fts_law, 0.0, x, horizon=2.0
    )
    assert g.source == "horizon" and g.gain == pytest.approx(2.0)  # ∫_0^2 ‖e^{0s}‖ ds
    auto = TriggerDesign(kind="delta", eps=EPS, constants="auto")
    assert auto.constants_for(dyn, fts_law, 0.0, x, horizon=2.0).gain == pytest.approx(2.0)
    # for a stable law, auto picks the larger threshold: Lyapunov (gain 1) vs horizon
    stable = AffineLaw(K=-np.eye(2), k=[0.0, 0.0])
    long = auto.constants_for(dyn, stable, 0.0, x, horizon=100.0)
    short = auto.constants_for(dyn, stable, 0.0, x, horizon=0.1)
    assert long.ratio == pytest.approx(lyapunov_constants(-np.eye(2)).ratio)
    assert short.source == "horizon" and short.gain == pytest.approx(-np.expm1(-0.1))
    trig = auto.for_law(dyn, fts_law, 0.0, x, horizon=2.0)
    assert trig.threshold == pytest.approx(EPS / 2.0)


def test_periodic_trigger_carries_an_optional_eps():
    assert PeriodicTrigger(period=0.1, eps=0.2).eps == 0.2
    with pytest.raises(TriggerError, match="eps"):
        PeriodicTrigger(period=0.1, eps=-1.0)
    design = TriggerDesign(kind="periodic", period=0.1, eps=0.3)
    assert design.for_law(None, None, 0.0, None).eps == 0.3
