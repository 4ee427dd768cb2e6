import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from scipy.integrate import solve_ivp

from abstraction.certify.fts import FTS
from abstraction.dynamics.function_law import FunctionLaw
from abstraction.dynamics.laws import AffineLaw
from abstraction.dynamics.systems import InputAffine, single_integrator
from ltlsyn.exceptions import ExecutionFailure, SimulationError, TriggerError, ZenoError
from ltlsyn.execution.baseline import SCREEN_CONFIDENCE, periodic_baseline
from ltlsyn.execution.delays import ConstantDelay, UniformDelay
from ltlsyn.execution.linearization import estimate_constants
from ltlsyn.execution.lyapunov import lyapunov_constants
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.simulation import simulate, simulate_plan
from ltlsyn.execution.trigger_design import (
    TriggerDesign,
    delta_trigger,
    kappa_trigger,
    state_difference_trigger,
)
from ltlsyn.execution.triggers import DeltaTrigger, EventFunction, PeriodicTrigger
from tests.ltlsyn.execution.event_systems import (
    EPS,
    STRIP_PATH,
    certified_route,
    example1,
    example1_delta_norm,
    stable_linear,
    strip_fts,
    strip_partition,
    strip_single_integrator,
    strip_start,
    strip_unicycle,
)

HORIZON = 15.0  # models/paper_example1.toml
TIGHT = SimulationOptions(rtol=1e-11, atol=1e-13, method="DOP853")  # another integrator


def _held_trajectory(dyn, law, run, *, rtol=1e-11):
    """x_e rebuilt independently: plain solve_ivp per interval with the held input."""
    times = np.minimum(np.append(run.arrival_times, run.times[-1]), run.times[-1])
    x = run.sample_states[0].copy()
    pieces = []
    for k in range(run.n_samples):
        u = law(run.sample_states[k])
        a, b = times[k], times[k + 1]
        if b > a:
            sol = solve_ivp(
                lambda t, y, u=u: dyn.rhs(t, y, u),
                (a, b),
                x,
                rtol=rtol,
                atol=1e-13,
                dense_output=True,
            )
            pieces.append(sol)
            x = sol.y[:, -1]
    return pieces, x


# ------------------------------------------------------------------ Example 1


@pytest.fixture(scope="module")
def example1_unit_run():
    dyn, law, x0 = example1()
    return simulate(dyn, law, x0, trigger=delta_trigger(EPS, constants="unit"), horizon=HORIZON)


def test_example1_with_unit_constants_needs_the_papers_nine_samples(example1_unit_run):
    run = example1_unit_run
    # the paper reports 9 samples; they are the 9 events after the initial sample
    assert run.n_events == 9 and run.n_samples == 10
    assert run.sample_kinds == ("initial",) + ("trigger",) * 9
    assert run.tube_error < EPS
    assert np.linalg.norm(run.final_state) < 0.1  # inside the ball B_0(0.1)
    assert run.min_interval > 0


def test_example1_events_are_exact_by_an_independent_reconstruction(example1_unit_run):
    dyn, law, x0 = example1()
    run = example1_unit_run
    # every sample state is where the held-input trajectory arrives …
    x = x0.copy()
    for k in range(run.n_events):
        u = law(run.sample_states[k])
        sol = solve_ivp(
            lambda t, y, u=u: dyn.rhs(t, y, u),
            (run.sample_times[k], run.sample_times[k + 1]),
            x,
            rtol=1e-11,
            atol=1e-13,
            dense_output=True,
        )
        x = sol.y[:, -1]
        assert x == pytest.approx(run.sample_states[k + 1], abs=1e-7)
        # … the hand formula for ‖δ‖ stays below ε1 inside the interval and reaches it at the end
        grid = np.linspace(run.sample_times[k], run.sample_times[k + 1], 400)
        norms = [example1_delta_norm(y, run.sample_states[k]) for y in sol.sol(grid).T]
        assert max(norms[:-1]) <= EPS + 1e-8
        assert norms[-1] == pytest.approx(EPS, abs=1e-7)
    # the reference is the continuous loop
    ref = solve_ivp(
        lambda t, y: dyn.rhs(t, y, law(y)),
        (0, HORIZON),
        x0,
        rtol=1e-11,
        atol=1e-13,
        dense_output=True,
    )
    assert ref.sol(run.times).T == pytest.approx(run.reference, abs=1e-6)


def test_example1_computed_constants_and_state_difference_need_more_events(example1_unit_run):
    dyn, law, x0 = example1()
    constants = estimate_constants(dyn, law, x0, horizon=HORIZON)
    computed = simulate(
        dyn, law, x0, trigger=delta_trigger(EPS, constants=constants), horizon=HORIZON
    )
    assert computed.n_events > example1_unit_run.n_events
    assert computed.tube_error < EPS
    box = {"lo": [-2, -2], "hi": [2, 2]}
    sd = simulate(
        dyn,
        law,
        x0,
        trigger=state_difference_trigger(dyn, law, EPS, constants="unit", **box),
        horizon=HORIZON,
    )
    assert sd.n_events > example1_unit_run.n_events and sd.tube_error < EPS
    assert np.linalg.norm(sd.final_state) < 0.1 and sd.min_interval > 0


def test_zeno_guard_names_time_and_state():
    # a δ-threshold of 1e-12 forces samples far more often than a floor of 1e-3 allows
    dyn, law, _ = example1()
    trig = DeltaTrigger(threshold=1e-12)
    with pytest.raises(
        ExecutionFailure, match=r"inter-event time .* < zeno_floor 0\.001 at t = .*x_e = \["
    ) as info:
        simulate(
            dyn,
            law,
            [0.0, 1.0],
            trigger=trig,
            horizon=1.0,
            options=SimulationOptions(zeno_floor=1e-3),
        )
    # a failed execution: the cause is named and the run up to it is kept
    assert info.value.cause == "zeno" and isinstance(info.value.__cause__, ZenoError)
    assert info.value.run is not None and info.value.run.times[-1] > 0


def test_state_difference_trigger_at_an_equilibrium_is_not_zeno():
    # at the origin f_i(x) = 0, so β = 0; the exact root of α r² = ε1 keeps it finite
    dyn, law, _ = example1()
    trig = state_difference_trigger(dyn, law, EPS, constants="unit", lo=[-1, -1], hi=[1, 1])
    run = simulate(dyn, law, [0.0, 0.0], trigger=trig, horizon=1.0)
    assert run.n_events == 0 and run.tube_error == 0.0


# ------------------------------------------------------------ random systems


def _triggers(case):
    dyn, law, c = case.dyn, case.law, case.constants
    box = {"lo": -4 * np.ones(dyn.n), "hi": 4 * np.ones(dyn.n)}
    return [
        delta_trigger(EPS, constants=c),
        state_difference_trigger(dyn, law, EPS, constants=c, **box),
        kappa_trigger(dyn, law, EPS, constants=c, grid=3, **box),
    ]


@settings(max_examples=8)
@given(stable_linear())
def test_every_trigger_keeps_the_tube_on_random_stable_linear_systems(case):
    for trig in _triggers(case):
        run = simulate(case.dyn, case.law, case.x0, trigger=trig, horizon=5.0)
        tight = simulate(case.dyn, case.law, case.x0, trigger=trig, horizon=5.0, options=TIGHT)
        assert run.tube_error <= EPS and tight.tube_error <= EPS
        assert abs(run.n_events - tight.n_events) <= 1
        assert run.min_interval > 0


@settings(max_examples=8)
@given(stable_linear(nonlinear=True))
def test_tube_on_random_nonlinear_systems(case):
    for trig in _triggers(case):
        run = simulate(case.dyn, case.law, case.x0, trigger=trig, horizon=5.0)
        tight = simulate(case.dyn, case.law, case.x0, trigger=trig, horizon=5.0, options=TIGHT)
        assert run.tube_error <= EPS and tight.tube_error <= EPS
        assert abs(run.n_events - tight.n_events) <= 1


@settings(max_examples=15)
@given(stable_linear())
def test_inter_event_times_respect_a_lower_bound(case):
    # Zeno exclusion, quantitatively for ẋ = Ax + BKx_k: ‖δ(t)‖ = ‖BK(x_e − x_k)‖ grows at
    # most at ‖BK‖·sup‖ẋ_e‖, so every interval lasts at least ε1/(‖BK‖ sup‖ẋ_e‖).
    trig = delta_trigger(EPS, constants=case.constants)
    run = simulate(case.dyn, case.law, case.x0, trigger=trig, horizon=5.0)
    A, B, K = case.dyn.A, case.dyn.B, case.law.K
    speeds = [
        np.linalg.norm(A @ run.states[i] + B @ (K @ run.sample_states[k]))
        for k in range(run.n_samples)
        for i in np.nonzero(
            (run.times >= run.sample_times[k])
            & (run.times <= (run.sample_times[k + 1] if k + 1 < run.n_samples else np.inf))
        )[0]
    ]
    floor = trig.threshold / (np.linalg.norm(B @ K, 2) * max(speeds))
    if run.n_events:
        assert run.min_interval >= floor * (1 - 1e-6)


# ---------------------------------------------------------- event mechanics


@dataclass(frozen=True)
class DipTrigger:
    """g(t) = 1 − 2 exp(−((t − t_k − 3)/0.2)²): a narrow dip 3 time units after a sample."""

    name: str = "dip"

    def event_function(self, dyn, law, t, x, *, coordinates=None):
        centre = t + 3.0

        def g(s, y):
            return 1.0 - 2.0 * math.exp(-(((s - centre) / 0.2) ** 2))

        return EventFunction(g, lambda s, y: 1.0 - 2.0 * np.exp(-(((s - centre) / 0.2) ** 2)))

    def describe(self):
        return "dip"


def test_a_trigger_solve_ivp_misses_is_found_on_the_dense_output():
    dyn = single_integrator(2, 1.0)
    law = AffineLaw(K=np.zeros((2, 2)), k=[0.0, 0.0])
    # premise: solve_ivp's own event detection steps over the dip
    plain = solve_ivp(
        lambda t, y: np.zeros(4),
        (0, 5),
        np.ones(4),
        rtol=1e-8,
        atol=1e-10,
        events=DipTrigger().event_function(None, None, 0.0, None).scalar,
    )
    assert plain.t_events[0].size == 0
    run = simulate(
        dyn,
        law,
        [1.0, 1.0],
        trigger=DipTrigger(),
        horizon=5.0,
        options=SimulationOptions(check_per_step=40),
    )
    assert run.recovered_events == 1 and run.n_events == 1
    assert run.event_times[0] == pytest.approx(3.0 - 0.2 * math.sqrt(math.log(2.0)), abs=1e-9)


def test_a_restarted_trigger_does_not_fire_again_at_once():
    dyn, law, x0 = example1()
    run = simulate(dyn, law, x0, trigger=PeriodicTrigger(period=0.25), horizon=2.1)
    assert run.event_times == pytest.approx(0.25 * np.arange(1, 9), abs=1e-9)
    assert run.inter_event_times == pytest.approx(np.full(8, 0.25), abs=1e-9)


def test_delays_hold_the_old_input_until_arrival():
    dyn, law, x0 = example1()
    run = simulate(
        dyn,
        law,
        x0,
        trigger=PeriodicTrigger(period=0.1),
        horizon=3.0,
        delays=UniformDelay(high=0.25, low=0.05, seed=4),
    )
    assert run.delays[0] == 0.0 and np.all((run.delays[1:] >= 0.05) & (run.delays[1:] <= 0.25))
    assert run.sample_kinds.count("late") > 0  # the period is shorter than the delays
    # no sample is taken while one is in flight
    assert np.all(run.sample_times[1:] >= run.arrival_times[:-1] - 1e-12)
    # independent reconstruction with inputs switching at the arrival times
    _, x_end = _held_trajectory(dyn, law, run)
    assert x_end == pytest.approx(run.final_state, abs=1e-6)


def test_zero_delay_is_no_delay():
    dyn, law, x0 = example1()
    trig = delta_trigger(EPS, constants="unit")
    plain = simulate(dyn, law, x0, trigger=trig, horizon=5.0)
    zero = simulate(dyn, law, x0, trigger=trig, horizon=5.0, delays=ConstantDelay(delay=0.0))
    assert zero.sample_times == pytest.approx(plain.sample_times, abs=1e-12)


def test_periodic_baseline_on_example1(example1_unit_run):
    dyn, law, x0 = example1()

    def rerun(trigger):
        return simulate(dyn, law, x0, trigger=trigger, horizon=HORIZON)

    base = periodic_baseline(example1_unit_run, rerun, rel_tol=1e-2)
    check = rerun(PeriodicTrigger(period=base.period))
    assert check.tube_error <= example1_unit_run.tube_error == base.target
    # periodic sampling over [0, 15]: one sample per period after the first
    assert base.events == check.n_events == math.ceil(HORIZON / base.period) - 1
    assert base.ratio == pytest.approx(9 / base.events) and base.ratio < 1


@pytest.mark.parametrize("screen_rtol", [1e-5, 1e-2])
def test_periodic_baseline_screened_boundary_holds_at_full_tolerance(
    example1_unit_run, screen_rtol
):
    """With a screen, the boundary it reports is the boundary at the full tolerance too.

    Either the reported run is a full-tolerance run (``confirmed``), or the screen's
    verdicts were clear of the target and full-tolerance runs give the same verdicts
    on both sides.
    """
    dyn, law, x0 = example1()
    target = example1_unit_run.tube_error

    def rerun(trigger, rtol=1e-8):
        opts = SimulationOptions(rtol=rtol, atol=rtol * 1e-2)
        return simulate(dyn, law, x0, trigger=trigger, horizon=HORIZON, options=opts)

    # the confidence margin was measured for 1e-5 screens; a 1e-2 screen gets none
    confidence = SCREEN_CONFIDENCE if screen_rtol == 1e-5 else None
    base = periodic_baseline(
        example1_unit_run,
        rerun,
        screen=lambda trig: rerun(trig, screen_rtol),
        confidence=confidence,
        rel_tol=1e-2,
    )
    if confidence is None:
        assert base.confirmed
    check = rerun(PeriodicTrigger(period=base.period))
    above = rerun(PeriodicTrigger(period=base.failing_period))
    assert check.tube_error <= target < above.tube_error
    assert base.failing_period / base.period - 1 <= 1e-2 + 1e-12
    if base.confirmed:
        assert check.tube_error == base.tube_error and check.n_events == base.events
        assert base.evaluations >= 1
    else:
        assert base.evaluations == 0
        screened = rerun(PeriodicTrigger(period=base.period), screen_rtol)
        assert screened.tube_error == base.tube_error and screened.n_events == base.events
        assert base.tube_error <= target * (1 - SCREEN_CONFIDENCE)
    assert base.screening >= 2
    plain = periodic_baseline(example1_unit_run, rerun, rel_tol=1e-2)
    assert plain.confirmed and plain.evaluations >= 2
    assert base.events == pytest.approx(plain.events, rel=0.03)


def test_periodic_baseline_recovers_from_a_misleading_screen(example1_unit_run):
    """A screen that passes everything: the full runs step down to a passing period."""
    dyn, law, x0 = example1()

    def rerun(trigger):
        return simulate(dyn, law, x0, trigger=trigger, horizon=HORIZON)

    def liar(trigger):
        return example1_unit_run  # "keeps the tube" at any period

    base = periodic_baseline(example1_unit_run, rerun, screen=liar, rel_tol=1e-2)
    check = rerun(PeriodicTrigger(period=base.period))
    assert check.tube_error <= example1_unit_run.tube_error
    assert base.events == check.n_events
    plain = periodic_baseline(example1_unit_run, rerun, rel_tol=1e-2)
    assert base.period == pytest.approx(plain.period, rel=0.05)


# ------------------------------------------------------------------- plans


def _on_line(point, a, b):
    d = np.asarray(b, float) - np.asarray(a, float)
    r = np.asarray(point, float) - np.asarray(a, float)
    return abs(d[0] * r[1] - d[1] * r[0]) / np.linalg.norm(d)


def test_strip_plan_switches_at_exit_facets():
    fts, plan = strip_fts()
    dyn = strip_single_integrator()
    part = strip_partition()
    run = simulate_plan(dyn, fts, plan, strip_start(), trigger=TriggerDesign(kind="delta", eps=EPS))
    assert [leg.cell for leg in run.legs] == list(STRIP_PATH)
    assert all(leg.exited for leg in run.legs[:-1]) and not run.legs[-1].exited
    kinds = np.array(run.sample_kinds)
    assert (kinds == "switch").sum() == len(STRIP_PATH) - 1
    for leg, nxt in zip(run.legs[:-1], run.legs[1:], strict=True):
        # the switch sample lies on the edge shared by the two cells (computed from vertices)
        shared = sorted(set(part.simplices[leg.cell]) & set(part.simplices[leg.next_cell]))
        k = int(np.argmin(np.abs(run.sample_times - nxt.start)))
        assert run.sample_kinds[k] == "switch"
        assert _on_line(run.sample_states[k], *part.points[shared]) < 1e-8
        # the reference restarts from x_e at the switch
        at = np.nonzero(run.times == nxt.start)[0]
        assert run.reference[at[-1]] == pytest.approx(run.states[at[-1]], abs=0)
    assert run.legs[-1].end - run.legs[-1].start == pytest.approx(
        SimulationOptions().self_loop_time
    )
    assert run.tube_error <= EPS and run.min_interval > 0


def test_strip_plan_runs_laps_of_the_cycle():
    fts, plan = strip_fts()
    run = simulate_plan(
        strip_single_integrator(),
        fts,
        plan,
        strip_start(),
        laps=3,
        trigger=TriggerDesign(kind="delta", eps=EPS),
    )
    assert len(run.legs) == len(STRIP_PATH) - 1 + 3


def test_unicycle_plan_keeps_the_tube_on_the_lookahead_point():
    fts, plan = strip_fts(unicycle_lookahead=0.2)
    uni = strip_unicycle(0.2)
    start = strip_start()
    x0 = np.array([start[0] - 0.2, start[1], 0.0])  # look-ahead point at the start cell's centroid
    run = simulate_plan(uni, fts, plan, x0, trigger=TriggerDesign(kind="delta", eps=EPS))
    assert run.tube_coordinates == "look-ahead point"
    # recompute the tube error on p = (x + l cos θ, y + l sin θ) independently
    p_ref, p_e = uni.lookahead_point(run.reference), uni.lookahead_point(run.states)
    assert np.linalg.norm(p_ref - p_e, axis=1) == pytest.approx(run.tube_errors, abs=1e-12)
    assert run.tube_error <= EPS  # provable: ė_p = K e_p − δ_p with K = −I
    assert all(leg.exited for leg in run.legs[:-1])
    # the robot's centre stays within l of its look-ahead point
    assert np.allclose(np.linalg.norm(run.states[:, :2] - p_e, axis=1), 0.2)


def test_unicycle_tube_is_not_claimed_for_the_heading():
    # the heading of the reference and of the event-triggered robot drift apart, which is
    # why the guarantee is on the look-ahead point
    fts, plan = strip_fts(unicycle_lookahead=0.2)
    uni = strip_unicycle(0.2)
    start = strip_start()
    x0 = np.array([start[0] - 0.2, start[1], 0.0])
    run = simulate_plan(uni, fts, plan, x0, trigger=TriggerDesign(kind="delta", eps=EPS))
    full = np.linalg.norm(run.reference - run.states, axis=1).max()
    assert full > run.tube_error


def test_plan_step_that_never_exits_is_an_error():
    fts, plan = strip_fts()
    law = AffineLaw(K=-np.eye(2), k=strip_start())  # stays at the first cell's centroid

    stuck = FTS(
        labels=fts.labels,
        sources=fts.sources,
        targets=fts.targets,
        laws=(law,) * fts.n_transitions,
        time_bounds=fts.time_bounds,
        partition=fts.partition,
    )
    with pytest.raises(SimulationError, match="did not cross its exit facet"):
        simulate_plan(
            strip_single_integrator(),
            stuck,
            plan,
            strip_start(),
            trigger=TriggerDesign(kind="delta", eps=EPS),
        )


@pytest.mark.parametrize(
    "call, error, fragment",
    [
        (
            lambda d, g, x: simulate(d, g, [0.0], trigger=PeriodicTrigger(period=1), horizon=1),
            SimulationError,
            "2 finite numbers",
        ),
        (
            lambda d, g, x: simulate(d, g, x, trigger=PeriodicTrigger(period=1), horizon=0),
            SimulationError,
            "horizon",
        ),
        (lambda d, g, x: SimulationOptions(rtol=-1), TriggerError, "rtol"),
        (lambda d, g, x: SimulationOptions(check_per_step=0), TriggerError, "check_per_step"),
    ],
)
def test_bad_simulation_input_raises(call, error, fragment):
    dyn, law, x0 = example1()
    with pytest.raises(error, match=fragment):
        call(dyn, law, x0)


def test_plan_start_outside_the_first_cell_raises():
    fts, plan = strip_fts()
    with pytest.raises(SimulationError, match="outside the plan's first cell"):
        simulate_plan(
            strip_single_integrator(),
            fts,
            plan,
            [3.5, 0.5],
            trigger=TriggerDesign(kind="delta", eps=EPS),
        )


def test_integrator_failure_is_reported():
    blow_up = InputAffine(n=1, m=1, drift=lambda t, x: x**2, input_field=lambda t, x: [0.0])
    law = FunctionLaw(function=lambda x: np.zeros(1), n=1, m=1, lipschitz=(0.0,))
    with pytest.raises(SimulationError, match="integrator failed|non-finite"):
        simulate(blow_up, law, [1.0], trigger=PeriodicTrigger(period=10.0), horizon=2.0)


def test_lyapunov_design_on_the_strip_is_exact():
    fts, _ = strip_fts()
    design = TriggerDesign(kind="delta", eps=EPS)
    dyn = strip_single_integrator()
    c = design.constants_for(dyn, fts.laws[0], 0.0, strip_start())
    assert not c.estimated
    assert c.ratio == pytest.approx(lyapunov_constants(-np.eye(2)).ratio)


@pytest.mark.parametrize("kind", ["delta", "state_difference"])
def test_unicycle_plan_on_a_certified_fts_keeps_the_lookahead_tube(kind):
    # build_fts's exit laws for the look-ahead point have constant velocity (K = 0), so
    # Assumption "AS:exp" fails; the finite-horizon gain over each step's time limit
    # still makes the tube a theorem (ė_p = −δ_p on a bounded step).
    uni = strip_unicycle(0.2)
    fts, plan = certified_route(uni)
    start = np.array([0.3 - 0.2, 0.3, 0.0])  # look-ahead point at (0.3, 0.3)
    design = TriggerDesign(kind=kind, eps=EPS, constants="horizon", lo=[-1, -1, -20], hi=[5, 3, 20])
    run = simulate_plan(uni, fts, plan, start, trigger=design)
    assert all(leg.exited for leg in run.legs[:-1]) and len(run.legs) == len(plan.unroll(1))
    assert run.tube_error <= EPS and run.min_interval > 0
    assert run.sample_kinds.count("trigger") > 0  # the heading turns, so δ_p ≠ 0
    p_end = uni.lookahead_point(run.final_state)
    assert fts.partition.locate(p_end) == plan.cycle[0].cell


def test_periodic_baseline_on_a_plan_treats_stalled_runs_as_failing():
    # with a period as long as the run, the state-difference of a unicycle step is never
    # corrected and the step stalls (SimulationError): that period must count as failing
    uni = strip_unicycle(0.2)
    fts, plan = strip_fts(unicycle_lookahead=0.2)
    start = strip_start()
    x0 = np.array([start[0] - 0.2, start[1], 0.0])

    def rerun(trigger):
        return simulate_plan(uni, fts, plan, x0, trigger=trigger)

    run = rerun(TriggerDesign(kind="delta", eps=EPS, constants="auto"))
    with pytest.raises(SimulationError, match="did not cross"):
        rerun(PeriodicTrigger(period=run.duration, eps=EPS))
    base = periodic_baseline(run, rerun, rel_tol=0.1)
    check = rerun(PeriodicTrigger(period=base.period, eps=EPS))
    assert check.tube_error <= run.tube_error
    assert base.events == check.n_events and base.period < run.duration
