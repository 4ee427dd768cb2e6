"""Every shipped model, end to end, checked against independent computations.

For each model: ``solve`` must report ``satisfied``; the monitored word (labels of
the event-triggered trajectory on the ORIGINAL regions) must satisfy the
formula according to the independent reference evaluator (the formula written
here as a tree, not parsed by Spot); the tube must hold; the plan's cell word
must satisfy the robust formula (reference evaluator again, on the robust
labels); and the labels of the trajectory are re-checked at sampled times by
direct geometry (point in ball / polytope), independently of the monitor.
"""

from pathlib import Path

import numpy as np
import pytest

from abstraction.geometry.regions import Ball
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model
from ltlsyn.pipeline import solve
from tests.reference.ltl import ap, binary, evaluate, unary

#: end-to-end runs of shipped models (seconds each); they run in CI too
pytestmark = pytest.mark.slow

F = lambda a: unary("F", a)  # noqa: E731
G = lambda a: unary("G", a)  # noqa: E731
U = lambda a, b: binary("U", a, b)  # noqa: E731

# the formulas of models/*.toml, written by hand as trees; and their robust versions
FORMULAS = {
    "paper_example1": (F(G(ap("r1"))), None),
    "paper_example2": (
        F(ap("r2")) & U(~ap("r2"), ap("r1")) & G(~ap("r3")),
        F(ap("r2_in")) & U(~ap("r2_near"), ap("r1_in")) & G(~ap("r3_near")),
    ),
    "patrol_rooms": (
        G(F(ap("a"))) & G(F(ap("b"))) & G(~(ap("w1") | ap("w2"))),
        G(F(ap("a_in"))) & G(F(ap("b_in"))) & G(~ap("w1_near") & ~ap("w2_near")),
    ),
    "reach_avoid_affine": (
        F(G(ap("goal"))) & G(~ap("obstacle")),
        F(G(ap("goal_in"))) & G(~ap("obstacle_near")),
    ),
    "single_integrator_3d": (
        F(ap("pad") & F(ap("shelf"))) & G(~ap("pillar")),
        F(ap("pad_in") & F(ap("shelf_in"))) & G(~ap("pillar_near")),
    ),
}
MODELS = sorted(Path("models").glob("*.toml"))


def test_every_model_has_a_hand_written_formula():
    assert {p.stem for p in MODELS} == set(FORMULAS)


def inside(region, x):
    if isinstance(region, Ball):
        return np.linalg.norm(x - np.asarray(region.center)) <= region.radius
    return bool(np.all(region.A @ x <= region.b + 1e-12))


@pytest.fixture(scope="module", params=MODELS, ids=[p.stem for p in MODELS])
def solved(request):
    problem = problem_from_model(load_model(request.param))
    return request.param.stem, problem, solve(problem, baseline=False)


def test_model_is_satisfied_and_tube_held(solved):
    name, problem, sol = solved
    assert sol.status == "satisfied", name
    assert sol.run.tube_error <= problem.eps
    assert sol.verification.tube_held and sol.verification.satisfied


def test_monitored_word_satisfies_formula_by_reference_evaluator(solved):
    name, _, sol = solved
    formula, _ = FORMULAS[name]
    assert evaluate(formula, sol.verification.prefix, sol.verification.cycle)


def test_monitor_labels_agree_with_direct_geometry(solved):
    _, problem, sol = solved
    tl = sol.verification.timeline
    run = sol.run
    # away from crossings, the label at a recorded time is what point-in-region says
    for i in np.linspace(0, run.times.size - 1, 300).astype(int):
        t = run.times[i]
        if tl.times.size and np.min(np.abs(tl.times - t)) < 1e-6:
            continue
        x = problem.position(run.states[i])
        direct = {n for n in problem.formula.atoms if inside(problem.regions[n], x)}
        assert tl.label_at(t) == frozenset(direct), (t, x)


def test_plan_word_satisfies_robust_formula(solved):
    name, _, sol = solved
    _, robust = FORMULAS[name]
    if robust is None:  # a given feedback: no plan
        assert sol.planning is None and sol.verification.reference_status == "satisfied"
        return
    plan, fts = sol.planning.plan, sol.abstraction.fts
    labels = fts.labels
    prefix = [labels[plan.start_cell]] + [labels[s.next_cell] for s in plan.prefix]
    cycle = [labels[s.next_cell] for s in plan.cycle]
    assert evaluate(robust, prefix, cycle)


def test_outputs_of_every_model(solved, tmp_path):
    import csv
    import json

    from ltlsyn.io.output import OutputDir
    from ltlsyn.io.report import write_outputs

    name, problem, sol = solved
    written = set(write_outputs(sol, OutputDir(tmp_path)))
    expected = {
        "report.json",
        "buchi.hoa",
        "trajectory.csv",
        "workspace.png",
        "events.png",
        "errors.png",
    }
    if problem.feedback is None:
        expected |= {"fts.dot", "product.dot", "plan.json"}
    assert expected <= written
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["status"] == "satisfied"
    assert report["simulation"]["events"] == sol.run.n_events
    if problem.feedback is None:
        assert report["abstraction"]["cells"] == sol.abstraction.fts.n_cells
        assert report["product"]["states"] == sol.planning.product.n_states
        assert report["plan"]["cycle"] == list(sol.planning.plan.cells_cycle)
    rows = list(csv.DictReader((tmp_path / "trajectory.csv").open()))
    assert len(rows) == sol.run.times.size
    assert sum(int(r["event"]) for r in rows) == sol.run.n_samples
