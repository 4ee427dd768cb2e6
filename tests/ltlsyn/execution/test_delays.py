import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from abstraction.dynamics.laws import AffineLaw
from abstraction.dynamics.systems import Affine
from ltlsyn.exceptions import TriggerError
from ltlsyn.execution.delays import (
    ConstantDelay,
    DelayTolerantTrigger,
    GrowthBounds,
    UniformDelay,
    absorbable_delay,
    delay_bound,
    delay_tolerant_radius,
    growth_bounds,
    lambert_time,
)
from ltlsyn.execution.lyapunov import lyapunov_constants
from ltlsyn.execution.simulation import simulate
from ltlsyn.execution.trigger_design import state_difference_trigger
from ltlsyn.execution.triggers import DeltaTrigger, KappaTrigger
from tests.ltlsyn.execution.event_systems import EPS

positive = st.floats(1e-3, 10.0)


@given(positive, st.floats(0.0, 10.0), positive)
def test_lambert_time_solves_the_growth_equation(eps_bar, rate, p):
    tau = lambert_time(eps_bar, rate, p)
    # p τ e^{lτ} = ε̄, solved independently by bracketing in u = log τ
    hi = math.log(eps_bar / p) + 1e-9
    lo = hi - rate * eps_bar / p - 1.0
    root = math.exp(
        brentq(lambda u: math.log(p) + u + rate * math.exp(u) - math.log(eps_bar), lo, hi)
    )
    assert tau == pytest.approx(root, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("eps_bar, rate, p", [(0.02, 2.0, 7.6), (0.5, 0.5, 1.0), (0.1, 0.0, 2.0)])
def test_lambert_time_solves_the_papers_differential_equation(eps_bar, rate, p):
    # eq. (E:w) with constant p: dw̃/dr = 1/(r rate + e^{rate w̃} p), w̃(0) = 0
    sol = solve_ivp(
        lambda r, w: [1.0 / (r * rate + math.exp(rate * w[0]) * p)],
        (0, eps_bar),
        [0.0],
        rtol=1e-11,
        atol=1e-14,
    )
    assert sol.y[0, -1] == pytest.approx(lambert_time(eps_bar, rate, p), rel=1e-7)


@given(positive, st.floats(0.0, 10.0), positive, st.floats(1.0, 100.0))
def test_delay_bound_is_linear_in_h_below_w_tilde(h, rate, p, factor):
    tight = delay_bound(h, rate, p)
    assert tight.bound == pytest.approx(tight.w_tilde)
    loose = delay_bound(h, rate, p, eps_bar_m=factor * h)
    # concavity of W: the linear minorant lies below w̃ …
    assert loose.bound <= tight.w_tilde * (1 + 1e-12)
    # … and is linear in h for fixed ε̄_m
    assert delay_bound(h / 2, rate, p, eps_bar_m=factor * h).bound == pytest.approx(loose.bound / 2)
    # the paper's bound is within what the delay-tolerant trigger absorbs: 2Δ̄ ≤ ln(1 + lh/p)/rate
    limit = absorbable_delay(h, rate, p)
    if rate * h / p > 1e-6:  # where the closed form is accurate, compare with it
        assert limit == pytest.approx(math.log1p(rate * h / p) / rate)
    assert tight.bound <= limit * (1 + 1e-12)
    assert delay_tolerant_radius(h, rate, p, tight.per_sample) > 0.0


@given(positive, st.floats(0.0, 5.0), positive, st.floats(0.0, 1.0))
def test_delay_tolerant_radius_grows_back_to_h(h, rate, p, frac):
    # worst case ż = rate z + p from h_Δ reaches exactly h after Δ̄ (solved independently)
    delay = frac * absorbable_delay(h, rate, p)
    start = delay_tolerant_radius(h, rate, p, delay)
    sol = solve_ivp(lambda t, z: rate * z + p, (0, delay), [start], rtol=1e-11, atol=1e-14)
    assert sol.y[0, -1] == pytest.approx(h, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda: delay_bound(0.0, 1.0, 1.0), "h"),
        (lambda: delay_bound(0.1, -1.0, 1.0), "l"),
        (lambda: delay_bound(0.1, 1.0, 0.0), "p_m"),
        (lambda: delay_bound(0.1, 1.0, 1.0, eps_bar_m=0.05), "eps_bar_m"),
        (lambda: lambert_time(0.1, 1.0, 0.0), "p"),
        (lambda: ConstantDelay(delay=-1.0), "delay"),
        (lambda: UniformDelay(high=0.1, low=0.2), "low"),
        (lambda: UniformDelay(high=0.1, seed=1.5), "seed"),
        (lambda: GrowthBounds(l=1.0, p=0.0), "p"),
        (
            lambda: DelayTolerantTrigger(
                trigger=DeltaTrigger(threshold=0.1),
                max_delay=0.1,
                growth=GrowthBounds(l=1.0, p=1.0),
            ),
            "radius",
        ),
    ],
)
def test_bad_delay_parameters_raise(make, fragment):
    with pytest.raises(TriggerError, match=fragment):
        make()


def test_delay_models_are_bounded_and_reproducible():
    assert [ConstantDelay(delay=0.2).sampler()() for _ in range(3)] == [0.2] * 3
    model = UniformDelay(high=0.1, low=0.02, seed=7)
    a = [model.sampler()() for _ in range(1)]
    draw = model.sampler()
    values = [draw() for _ in range(2000)]
    assert a[0] == values[0]
    assert min(values) >= 0.02 and max(values) <= 0.1 and model.max_delay == 0.1
    assert np.mean(values) == pytest.approx(0.06, abs=0.003)
    other = UniformDelay(high=0.1, low=0.02, seed=8).sampler()
    assert [other() for _ in range(5)] != values[:5]


def test_delay_tolerant_trigger_refuses_a_delay_it_cannot_absorb():
    trig = DelayTolerantTrigger(
        trigger=KappaTrigger(threshold=0.1, kappa=1.0), max_delay=1.0, growth=GrowthBounds(l=0, p=1)
    )
    with pytest.raises(TriggerError, match="cannot be absorbed"):
        trig.event_function(None, None, 0.0, np.zeros(2))


# ------------------------------------------------------------- delayed simulations

# ẋ = Ax + u with u = −x/2: A + BK = −I + skew, so P = I/2 and (c1 c3)/(c2 c4) = 1;
# l = ‖A‖ > 0 makes the Lambert-W bound non-trivial.
A = np.array([[-0.5, 0.5], [-0.5, -0.5]])
B = np.eye(2)
K = -0.5 * np.eye(2)
LO, HI = [-1.5, -1.5], [1.5, 1.5]
X0 = np.array([1.0, 0.5])


def _setup():
    dyn, law = Affine(A=A, B=B), AffineLaw(K=K, k=[0.0, 0.0])
    constants = lyapunov_constants(A + B @ K)
    trig = state_difference_trigger(dyn, law, EPS, constants=constants, lo=LO, hi=HI)
    growth = growth_bounds(dyn, law, LO, HI)
    h = trig.radius_function(dyn, law, 0.0, X0)(0.0)
    return dyn, law, trig, growth, delay_bound(h, growth.l, growth.p)


def test_growth_bounds_of_an_affine_system_are_vertex_maxima():
    dyn, law, _, growth, _ = _setup()
    corners = np.array(list(itertools.product(*zip(LO, HI, strict=True))))
    speeds = [np.linalg.norm(A @ x + B @ law(y)) for x in corners for y in corners]
    assert growth.p == pytest.approx(max(speeds))
    assert growth.l == pytest.approx(np.linalg.norm(A, 2))  # L_f^i = 0 for constant B
    rng = np.random.default_rng(1)
    inside = rng.uniform(LO, HI, (400, 2))
    pairs = zip(inside, inside[::-1], strict=True)
    assert max(np.linalg.norm(A @ x + B @ law(y)) for x, y in pairs) <= growth.p


@settings(max_examples=25)
@given(
    st.integers(0, 2**31 - 1),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1))
    .map(np.array)
    .filter(lambda x: np.linalg.norm(x) > 0.3),
)
def test_delays_within_the_bound_keep_the_tube(seed, x0):
    dyn, law, trig, growth, bound = _setup()
    assert 0 < bound.bound < bound.h / bound.p_m  # W makes it strictly tighter than h/p
    tolerant = DelayTolerantTrigger(trigger=trig, max_delay=bound.per_sample, growth=growth)
    run = simulate(
        dyn,
        law,
        x0,
        trigger=tolerant,
        horizon=4.0,
        delays=UniformDelay(high=bound.per_sample, seed=seed),
    )
    delays = run.delays[1:]
    assert delays.size >= 10 and delays.max() <= bound.per_sample
    assert np.all(delays[1:] + delays[:-1] <= bound.bound)  # the paper's condition (E:bd)
    assert run.sample_kinds.count("late") == 0  # every sample arrived before the next was due
    assert run.tube_error <= EPS
    assert np.all(np.abs(run.states) <= np.array(HI))  # stayed in the box of the constants


def test_a_delay_far_above_the_bound_breaks_the_tube():
    dyn, law, trig, growth, bound = _setup()
    tolerant = DelayTolerantTrigger(trigger=trig, max_delay=bound.per_sample, growth=growth)

    def tube(delay):
        delays = ConstantDelay(delay=delay)
        return simulate(dyn, law, X0, trigger=tolerant, horizon=4.0, delays=delays).tube_error

    assert tube(bound.per_sample) <= EPS < tube(30 * bound.per_sample)
