"""Shared set-up of the route tests: a shipped model's segments, and one run of them."""

from __future__ import annotations

import dataclasses

import ltlsyn
from ltlsyn.execution import SimulationOptions, simulate_route
from ltlsyn.pipeline import _options, route_laws, trigger_design
from tests.paths import REPO


def model_segments(name: str):
    """``(problem, segmented plan)`` of ``models/<name>.toml``, as the pipeline cuts it."""
    problem = ltlsyn.load_problem(REPO / "models" / f"{name}.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    return problem, route_laws(problem, a, plan)


def run_segments(problem, segments, kind, options: SimulationOptions | None = None):
    """One event-triggered run of ``segments`` with trigger ``kind``; its design too."""
    design = dataclasses.replace(trigger_design(problem), kind=kind)
    run = simulate_route(
        problem.dyn,
        segments,
        problem.x0,
        trigger=design,
        eps=problem.eps,
        laps=problem.simulation.laps,
        options=options or _options(problem),
    )
    return design, run
