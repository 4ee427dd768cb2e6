"""The a priori period (docs/route_laws.md §8): the rate bound, the period, a run at it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ltlsyn
from abstraction.dynamics import PiecewiseAffineLaw, single_integrator
from abstraction.geometry import box
from abstraction.partition import build_partition
from ltlsyn.execution import PeriodicTrigger
from ltlsyn.execution.apriori import a_priori_period, held_input_rate
from ltlsyn.execution.route_triggers import SAFETY, SegmentBounds, delta_norm
from ltlsyn.execution.routes import _route_law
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


def _bounds(**kw):
    base = dict(eps=1.0, restart_offset=0.0, time_bound=3.0, amplification=1.0, log_norm=0.5)
    base.update(kw)
    return SegmentBounds(start=0.0, **base)


@pytest.mark.parametrize("rate,budget_kw", [(2.0, {}), (0.3, {"restart_offset": 0.4}), (50.0, {})])
def test_period_meets_its_equality(rate, budget_kw):
    b = _bounds(**budget_kw)
    h = a_priori_period(rate, b)
    assert rate * h * (b.time_bound + h) / 2 == pytest.approx(b.budget, rel=1e-12)


def test_contraction_gives_the_larger_period():
    b = _bounds(log_norm=-2.0, time_bound=100.0)
    top = (1 - SAFETY) * b.eps
    assert a_priori_period(4.0, b) == pytest.approx(2.0 * top / 4.0)
    # an offset above ε' voids the invariance argument: only the budget remains
    late = _bounds(log_norm=-2.0, time_bound=100.0, restart_offset=1.5)
    assert a_priori_period(4.0, late) == 0.0


def test_rate_zero_and_no_budget():
    assert a_priori_period(0.0, _bounds()) == math.inf
    assert a_priori_period(1.0, _bounds(restart_offset=2.0)) == 0.0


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
        law = _route_law(cert, dyn)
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


def test_periodic_run_at_the_a_priori_period_keeps_the_tube(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    problem = ltlsyn.load_problem(path)
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    segments = ltlsyn.route_laws(problem, a, plan)
    run = ltlsyn.execute(problem, fts=a.fts, plan=plan, segments=segments)
    h = run.a_priori_period
    assert h is not None and 0 < h < math.inf
    periodic = ltlsyn.execute(
        problem,
        fts=a.fts,
        plan=plan,
        segments=segments,
        trigger=PeriodicTrigger(period=h, eps=problem.eps),
    )
    # every segment the periodic run executed proves a period at least h (Claim 8b
    # applies to that run), and the tube held
    assert all(leg.a_priori_period >= h * (1 - 1e-12) for leg in periodic.legs)
    assert periodic.tube_error <= problem.eps
    # each leg restarts sampling at its switch: the count the run reports
    per_leg = [math.ceil((leg.end - leg.start) / h - 1e-12) for leg in run.legs]
    expected = sum(max(1 if i == 0 else 0, k) for i, k in enumerate(per_leg)) - 1
    assert run.a_priori_events == expected
