"""The plan cost "samples": each transition's predicted samples, and the plans it gives."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import ltlsyn
from abstraction.dynamics.systems import single_integrator
from ltlsyn.exceptions import ProductError
from ltlsyn.options import PlanCost
from ltlsyn.planning.costs import transition_costs
from ltlsyn.planning.sample_cost import predicted_samples
from ltlsyn.planning.segments import SAFETY


@pytest.fixture(scope="module")
def affine():
    problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    return problem, ltlsyn.abstract(problem).fts


@pytest.mark.parametrize("contraction", [0.0, 0.1, 0.5])
def test_a_transitions_prediction_is_its_time_over_the_inter_event_bound(affine, contraction):
    """Recomputed by hand: T · g · F / ε₁ from the cell's vertices and the law."""
    problem, fts = affine
    dyn, part = problem.dyn, fts.partition
    moves = np.flatnonzero(fts.sources != fts.targets)[::97]
    got = predicted_samples(
        fts, dyn, eps=problem.eps, contraction=contraction, transitions=moves.tolist()
    )
    top = (1 - SAFETY) * problem.eps
    mu_A = max(np.linalg.eigvalsh((dyn.A + dyn.A.T) / 2))
    for e, value in zip(moves.tolist(), got.tolist(), strict=True):
        law, T = fts.laws[e], float(fts.time_bounds[e])
        V = part.points[part.simplices[fts.sources[e]]]
        speed = max(np.linalg.norm(dyn.A @ v + dyn.B @ (law.K @ v + law.k) + dyn.c) for v in V)
        radius = max(np.linalg.norm(v - V.mean(axis=0)) for v in V)
        gain = max(np.linalg.norm(dyn.B @ law.K, 2), contraction + mu_A, speed / radius)
        eps1 = contraction * top if contraction > 0 else top / T
        assert value == pytest.approx(T * gain * speed / eps1, rel=1e-9)


def test_a_stay_costs_its_one_switch_sample(affine):
    problem, fts = affine
    stays = np.flatnonzero(fts.sources == fts.targets).tolist()
    cost = predicted_samples(fts, problem.dyn, eps=problem.eps, contraction=0.1, transitions=stays)
    assert stays and np.all(cost == 1.0)


def test_the_fts_alone_cannot_price_samples(affine):
    with pytest.raises(ProductError, match="predicted_samples"):
        transition_costs(affine[1], "samples")


def test_a_discrete_fts_is_refused():
    fts = ltlsyn.abstract(ltlsyn.load_problem("models/reach_avoid_affine.toml")).fts
    bare = dataclasses.replace(fts, laws=None)
    with pytest.raises(ltlsyn.LtlsynError, match="laws"):
        predicted_samples(bare, single_integrator(2, 1.0), eps=0.1, contraction=0.1)


@pytest.mark.slow
def test_the_samples_plan_is_optimal_for_its_cost_and_reported(affine):
    """cost = "samples": the plan's cost is its steps' predicted samples, no plan is cheaper
    (the distance plan costs at least as much), and the report compares with the run."""
    from ltlsyn.io.report import build_report

    problem, fts = affine
    planner = dataclasses.replace(problem.planner, cost=PlanCost.SAMPLES)
    sol = ltlsyn.solve(dataclasses.replace(problem, planner=planner), baseline=False)

    def price(plan):
        steps = [*plan.prefix, *plan.cycle]
        return predicted_samples(
            fts,
            problem.dyn,
            eps=problem.eps,
            contraction=planner.route_contraction,
            transitions=[s.transition for s in steps],
        ).sum()

    plan = sol.planning.plan
    assert plan.cost == pytest.approx(float(price(plan)), rel=1e-9)
    distance = dataclasses.replace(problem.planner, cost=PlanCost.DISTANCE)
    shortest = ltlsyn.solve(dataclasses.replace(problem, planner=distance), baseline=False)
    assert shortest.planning.plan.prefix != plan.prefix  # the two costs choose differently
    assert plan.cost <= float(price(shortest.planning.plan)) + 1e-9
    predicted = build_report(sol)["simulation"]["predicted_samples"]
    assert predicted["simulated"] == sol.run.n_events
    assert predicted["switches"] == len(sol.run.legs) - 1
    assert predicted["total"] == pytest.approx(predicted["triggered"] + predicted["switches"])
