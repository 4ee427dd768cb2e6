"""The a priori period (docs/route_laws.md §8): the rate bound, the period, a run at it."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ltlsyn
from abstraction.dynamics import PiecewiseAffineLaw, single_integrator
from abstraction.geometry import box
from abstraction.partition import build_partition
from ltlsyn.execution import PeriodicTrigger
from ltlsyn.execution.apriori import (
    SegmentSampling,
    a_priori_events,
    a_priori_period,
    held_input_rate,
    segment_offsets,
    segment_sampling,
)
from ltlsyn.execution.route_triggers import SAFETY, delta_norm
from ltlsyn.execution.routes import route_law
from ltlsyn.execution.tube import coordinates_for
from ltlsyn.pipeline import trigger_design
from tests.ltlsyn.execution.route_runs import model_segments, run_segments

pytestmark = pytest.mark.slow

TINY = """
name = "tiny-reach"
[spec]
formula = "F G goal"
epsilon = 0.2
[workspace]
box = [[0, 2], [0, 1]]
[regions.goal]
box = [[1.4, 2.0], [0.0, 1.0]]
[dynamics]
kind = "single_integrator"
u_max = 1.0
[initial]
state = [0.3, 0.5]
[abstraction]
max_cell_size = 0.5
[trigger]
kind = "dynamic_delta"
"""


def _seg(rate=2.0, time_bound=3.0, amplification=1.0, contraction=0.0):
    return SegmentSampling(
        rate=rate, time_bound=time_bound, amplification=amplification, contraction=contraction
    )


@pytest.mark.parametrize("rate,time_bound", [(2.0, 3.0), (0.3, 10.0), (50.0, 0.5)])
def test_one_segment_period_meets_its_equality(rate, time_bound):
    h = a_priori_period([_seg(rate, time_bound)], 0.1)
    top = (1 - SAFETY) * 0.1
    assert rate * h * (time_bound + h) / 2 == pytest.approx(top, rel=1e-5)
    assert rate * h * (time_bound + h) / 2 <= top


def test_offsets_accumulate_over_neutral_segments_and_reset_under_contraction():
    neutral, contracting = _seg(), _seg(contraction=1.0)
    h = 0.001
    step = 2.0 * h * (3.0 + h) / 2
    offsets = segment_offsets([neutral, neutral, contracting, neutral], h, 1.0)
    assert offsets[:3] == pytest.approx([0.0, step, 2 * step])
    # ‖e‖ ≤ max(η₀, c h / λ) under contraction: the offset does not grow
    assert offsets[3] == pytest.approx(max(2 * step, 2.0 * h / 1.0))
    assert offsets[4] == pytest.approx(offsets[3] + step)
    # many neutral segments need a shorter period than one
    assert a_priori_period([neutral] * 10, 1.0) < a_priori_period([neutral], 1.0)


def test_contraction_allows_the_larger_period():
    top = (1 - SAFETY) * 0.1
    h = a_priori_period([_seg(rate=4.0, time_bound=100.0, contraction=2.0)], 0.1)
    assert h == pytest.approx(2.0 * top / 4.0, rel=1e-5)


def test_rate_zero_gives_no_limit():
    assert a_priori_period([_seg(rate=0.0)], 0.1) == math.inf


def test_a_priori_events_counts_a_sample_per_period_and_none_for_instant_legs():
    legs = [
        SimpleNamespace(start=0.0, end=1.0),
        SimpleNamespace(start=1.0, end=1.0),  # hands over at once: no sample
        SimpleNamespace(start=1.0, end=2.5),
    ]
    # samples at 0, 0.5 | — | 1.0, 1.5, 2.0: five, the first is not an event
    assert a_priori_events(legs, 0.5) == 4
    assert a_priori_events(legs, math.inf) == 1
    assert a_priori_events(legs, 0.0) is None


def test_rate_is_attained_by_a_linear_law():
    """``γ(x) = −λ x`` on the unit square: from the corner (1, 1), ‖δ(τ)‖ = c τ exactly."""
    lam = 0.7
    part = build_partition(box([[0, 1], [0, 1]]), {}, max_cell_size=0.5)
    law = PiecewiseAffineLaw(
        mesh=part,
        vertex_inputs=-lam * part.points,
        domain_A=[[1, 0], [-1, 0], [0, 1], [0, -1]],
        domain_b=[1, 0, 1, 0],
    )
    dyn = single_integrator(2, 1.0)
    c = held_input_rate(dyn, law, lo=[0, 0], hi=[1, 1])
    assert c == pytest.approx(lam * lam * math.sqrt(2), rel=1e-9)
    x_k = np.array([1.0, 1.0])
    u_k = law(x_k)
    for tau in (0.1, 0.3, 0.6):
        x = x_k + tau * u_k  # the held input moves x_e in a straight line
        d = np.linalg.norm(u_k - law(x))
        assert d == pytest.approx(c * tau, rel=1e-9)


@pytest.mark.parametrize("model", ["paper_example2", "reach_avoid_affine"])
def test_rate_bounds_held_input_trajectories(model):
    """Claim 8a: from samples on a run, ‖δ(t_k + τ)‖ ≤ c τ while x_e stays in the region."""
    problem, segments = model_segments(model)
    _, run = run_segments(problem, segments, "dynamic_delta")
    dyn, coords = problem.dyn, coordinates_for(problem.dyn)
    design = trigger_design(problem)
    checked = worst = 0
    for leg in run.legs[:4]:
        cert = segments.segments[leg.segment].certificate
        law = route_law(cert, dyn)
        c = held_input_rate(
            dyn,
            law,
            lo=np.asarray(design.lo) - problem.eps,
            hi=np.asarray(design.hi) + problem.eps,
            cells=cert.region,
        )
        assert c is not None and c > 0
        region = set(int(r) for r in cert.region)
        inside = (run.times >= leg.start) & (run.times < leg.end)
        for x_k in run.states[inside][:: max(1, inside.sum() // 5)]:
            u_k = np.asarray(law(x_k), dtype=float)
            sol = solve_ivp(
                lambda s, x, u_k=u_k: dyn.rhs(s, x, u_k),
                (0.0, 0.5),
                x_k,
                rtol=1e-10,
                atol=1e-12,
                dense_output=True,
            )
            for tau in np.linspace(0.01, 0.5, 25):
                x = sol.sol(tau)
                if int(cert.law.cell_of(coords.map(x))) not in region:
                    break
                d = delta_norm(dyn, law, coords, u_k, tau, x)
                assert d <= c * tau * (1 + 1e-9) + 1e-12
                worst = max(worst, d / (c * tau))
                checked += 1
    assert checked > 50
    assert 0 < worst <= 1


def _tiny(tmp_path, extra=""):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY + extra)
    return ltlsyn.load_problem(path)


def test_periodic_run_at_the_a_priori_period_keeps_the_tube(tmp_path):
    """Claim 8b on a run: every restart offset within its bound, and the tube held."""
    problem = _tiny(tmp_path)
    sol = ltlsyn.solve(problem, baseline=False)
    h = sol.a_priori_period
    assert h is not None and 0 < h < math.inf
    periodic = ltlsyn.execute(
        problem,
        fts=sol.abstraction.fts,
        plan=sol.planning.plan,
        segments=sol.segments,
        trigger=PeriodicTrigger(period=h, eps=problem.eps),
    )
    design = trigger_design(problem)
    sampling = segment_sampling(
        sol.segments,
        problem.dyn,
        eps=problem.eps,
        laps=problem.simulation.laps,
        lo=design.lo,
        hi=design.hi,
        stay_time=5.0,
    )
    bounds = segment_offsets(sampling, h, problem.eps)
    assert bounds is not None and len(periodic.legs) == len(sampling)
    for leg, bound in zip(periodic.legs, bounds, strict=False):
        assert leg.restart_offset <= bound + 1e-9
    assert periodic.tube_error <= max(bounds)
    assert periodic.tube_error <= problem.eps


def test_no_a_priori_period_with_delays(tmp_path):
    problem = _tiny(tmp_path, '[simulation]\ndelay = { kind = "constant", value = 0.01 }\n')
    sol = ltlsyn.solve(problem, baseline=False)
    assert sol.a_priori_period is None
