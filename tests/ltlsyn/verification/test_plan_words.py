"""What a plan cell's robust label decides, checked by direct geometry (docs/verdicts.md §3).

Every point within the margin of a plan cell must have the original atoms its
constraint decides: sampled points of the cell, pushed by up to the margin in random
directions, are tested against the original regions.
"""

from __future__ import annotations

import numpy as np
import pytest

import ltlsyn
from ltlsyn.monitor import membership
from ltlsyn.verification import plan_continuation
from ltlsyn.verification.plan_words import cell_constraint


@pytest.mark.parametrize("model", ["reach_avoid_affine", "patrol_rooms", "paper_example2"])
def test_every_point_near_a_plan_cell_has_the_decided_atoms(model):
    problem = ltlsyn.load_problem(f"models/{model}.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    part = a.partition
    mems = {n: membership(n, problem.regions[n]) for n in problem.formula.atoms}
    rng = np.random.default_rng(7)
    margin = problem.margin
    decided = 0
    for cell in {*plan.cells_prefix, *plan.cells_cycle}:
        constraint = cell_constraint(problem, a.fts.labels[cell])
        vertices = part.points[part.simplices[cell]]
        weights = rng.dirichlet(np.ones(len(vertices)), size=40)
        points = np.vstack([weights @ vertices, vertices])
        push = rng.normal(size=points.shape)
        push *= (margin * rng.random((len(points), 1)) ** 0.5) / np.linalg.norm(
            push, axis=1, keepdims=True
        )
        near = points + push
        for name in constraint.true:
            assert np.all(mems[name](near) <= 0), (cell, name)
        for name in constraint.false:
            assert np.all(mems[name](near) > 0), (cell, name)
        decided += len(constraint.true) + len(constraint.false)
    assert decided > 0


def test_the_continuation_follows_the_plan_order():
    problem = ltlsyn.load_problem("models/patrol_rooms.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    cont = plan_continuation(problem, a.fts, plan, in_cycle=True)
    expected = [cell_constraint(problem, a.fts.labels[c]) for c in plan.cells_cycle]
    merged = [c for k, c in enumerate(expected) if k == 0 or c != expected[k - 1]]
    if len(merged) > 1 and merged[0] == merged[-1]:
        merged.pop()
    assert list(cont.cycle) == merged
    assert cont.starts == tuple(range(len(cont.lead), len(cont.lead) + len(cont.cycle)))
