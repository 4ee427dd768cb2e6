"""The three-valued verdict (docs/verdicts.md): never satisfied without a proof.

Regressions of issue 14 — the limit cycle through ``a`` under ``F G !a`` and
``F G a``, a trajectory that leaves the workspace, a proven speed bound that is
checked against the model's own vector field — and the property: whenever a
random given-feedback model is reported satisfied, a ten times longer
re-simulation at a tighter tolerance confirms it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import ltlsyn
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.logic.spot import accepts_word
from ltlsyn.monitor import membership
from ltlsyn.status import Status
from ltlsyn.verification import SpeedKind, states_speed, verify
from tests.ltlsyn.verification.models import (
    LIMIT_CYCLE,
    given_feedback_models,
    problem_of,
    with_changes,
)
from tests.paths import REPO


@pytest.fixture(scope="module")
def limit_cycle_entries():
    """How often the limit-cycle trajectory enters ``a`` over t ≤ 60: the truth, independently."""
    problem = problem_of(LIMIT_CYCLE)
    sim = dataclasses.replace(problem.simulation, horizon=60.0)
    long = ltlsyn.execute(dataclasses.replace(problem, simulation=sim))
    inside = membership("a", problem.regions["a"])(long.states) <= 0
    return int(np.sum(inside[1:] & ~inside[:-1]))


@pytest.mark.parametrize("formula", ["F G !a", "F G a"])
def test_the_limit_cycle_through_a_is_never_satisfied(formula, limit_cycle_entries):
    # the trajectory is on the unit circle (period 2π), which passes through a forever
    assert limit_cycle_entries >= 8
    problem = problem_of(with_changes(LIMIT_CYCLE, spec__formula=formula))
    sol = ltlsyn.solve(problem, baseline=False)
    assert sol.status is Status.INCONCLUSIVE
    assert "equilibrium" in sol.verification.trajectory.reason


def test_a_given_feedback_that_settles_is_satisfied_and_stays_settled():
    problem = ltlsyn.load_problem("models/paper_example1.toml")
    sol = ltlsyn.solve(problem, baseline=False)
    found = sol.verification.trajectory.settlement
    assert sol.status is Status.SATISFIED and found is not None
    assert found.constraint.true == {"r1"}
    # the invariance claim, checked: ten times longer, at a tighter tolerance
    sim = dataclasses.replace(problem.simulation, horizon=150.0, rtol=1e-10, atol=1e-12)
    long = ltlsyn.execute(dataclasses.replace(problem, simulation=sim))
    after = long.states[long.times >= problem.simulation.horizon]
    e = after - found.equilibrium
    assert np.all(np.einsum("ij,jk,ik->i", e, found.P, e) <= found.level * (1 + 1e-6))


def test_leaving_the_workspace_is_a_violation():
    data = with_changes(
        LIMIT_CYCLE,
        dynamics__f0=["1.0", "0.0"],
        dynamics__feedback=["0.0"],
        spec__formula="F G !a",
        simulation__horizon=4.0,
    )
    sol = ltlsyn.solve(problem_of(data), baseline=False)
    traj = sol.verification.trajectory
    assert sol.status is Status.VIOLATED
    assert traj.left_workspace == pytest.approx(1.0, abs=1e-6)  # x1 = 1 + t reaches 2 at t = 1


@pytest.mark.parametrize("model", ["paper_example1", "reach_avoid_affine", "patrol_rooms"])
def test_the_proven_speed_bound_is_above_the_vector_field_along_the_run(model):
    problem = ltlsyn.load_problem(f"models/{model}.toml")
    sol = ltlsyn.solve(problem, baseline=False)
    run = sol.run
    bound = states_speed(problem, run, problem.workspace.bbox)
    assert bound.kind is SpeedKind.PROVEN
    # the speed the dynamics give at the run's states with the inputs actually held
    dense = run.dense
    t = np.linspace(run.times[0], run.times[-1], 20_000)
    x = dense.states(t)
    speeds = []
    for u in np.unique(run.held_inputs, axis=0):
        v = np.array([problem.dyn.rhs(0.0, xi, u) for xi in x[::50]])
        speeds.append(np.linalg.norm(problem.position(v), axis=1).max())
    assert max(speeds) <= bound.value
    assert sol.verification.trajectory.speed.kind is SpeedKind.PROVEN


def test_an_estimated_speed_bound_never_gives_satisfied(monkeypatch):
    import ltlsyn.verification.checks as checks
    from ltlsyn.verification.speed import SpeedBound

    def estimated(problem, run, box):
        return SpeedBound(value=10.0, kind=SpeedKind.ESTIMATED, source="test")

    monkeypatch.setattr(checks, "states_speed", estimated)
    problem = ltlsyn.load_problem("models/paper_example1.toml")
    check = verify(problem, ltlsyn.execute(problem))
    assert check.trajectory.status is Status.INCONCLUSIVE
    assert "estimate" in check.trajectory.reason


def _labels(problem, run, t_from):
    """Labels of the long run on a fine grid: an independent reading (no crossing search)."""
    t = np.linspace(run.times[0], run.times[-1], 60_000)
    pos = problem.position(run.dense.states(t))
    mems = [membership(n, problem.regions[n]) for n in sorted(problem.formula.atoms)]
    inside = np.stack([m(pos) <= 0 for m in mems], axis=1)
    letters = [
        frozenset(m.name for m, flag in zip(mems, row, strict=True) if flag) for row in inside
    ]
    word = [w for k, w in enumerate(letters) if k == 0 or w != letters[k - 1]]
    late = [w for tk, w in zip(t, letters, strict=True) if tk >= t_from]
    return word, late


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(given_feedback_models())
def test_a_satisfied_given_feedback_holds_over_ten_times_the_horizon(data):
    try:
        problem = problem_of(data)
        sol = ltlsyn.solve(problem, baseline=False)
    except ltlsyn.exceptions.LtlsynError:  # a start on a region's boundary, a blow-up: no verdict
        return
    if sol.status is not Status.SATISFIED:
        return
    horizon = problem.simulation.horizon
    sim = dataclasses.replace(problem.simulation, horizon=10 * horizon, rtol=1e-10, atol=1e-12)
    long = ltlsyn.execute(
        dataclasses.replace(problem, simulation=sim),
        options=SimulationOptions(rtol=1e-10, atol=1e-12, zeno_floor=1e-4),
    )
    word, late = _labels(problem, long, horizon)
    assert accepts_word(problem.formula.text, word, [word[-1]])
    found = sol.verification.trajectory.settlement
    if found is not None:
        assert all(found.constraint.allows(w) for w in late)


def test_a_visit_that_vanishes_at_every_grid_point_is_found():
    # issue 14: x2 = 0.3 sin(w t) enters the obstacle (x2 ≥ 0.1) and is back at 0 at every
    # point of a 50-point grid, so a speed read off that grid is 0 and nothing would be
    # refined; the proven bound |ẋ2| ≤ 0.3 w refines down to every visit
    horizon, n = 0.2, 50
    w = 2 * np.pi * (n - 1) / horizon
    data = {
        "name": "hidden-visit",
        "spec": {"formula": "G !obstacle", "epsilon": 0.05},
        "workspace": {"box": [[-2, 2], [-2, 2]]},
        "regions": {"obstacle": {"box": [[-1, 1], [0.1, 0.5]]}},
        "dynamics": {
            "kind": "input_affine",
            "f0": ["0", f"{0.3 * w}*cos({w}*t)"],
            "f": [["0", "0"]],
            "feedback": ["0"],
        },
        "initial": {"state": [0, 0]},
        "trigger": {"kind": "delta", "constants": "unit"},
        "simulation": {"horizon": horizon},
    }
    sol = ltlsyn.solve(problem_of(data), baseline=False)
    run = sol.run
    from ltlsyn.monitor import speed_bound

    grid = np.linspace(0.0, horizon, n)
    assert speed_bound(run.dense.states, grid) < 1e-3  # the grid sees no motion at all
    assert sol.status is Status.VIOLATED
    crossings = sol.verification.trajectory.timeline.times
    assert crossings.size >= 2 * (n - 1)  # every one of the 49 visits, in and out
    inside = run.dense.states(np.array([0.5 * (crossings[0] + crossings[1])]))[0]
    assert inside[1] >= 0.1  # the first visit is real: the dense output is in the obstacle


# --- found by review: each of these was reported satisfied -------------------------


def _base(**changes):
    data = {
        "name": "review",
        "spec": {"formula": "G !far", "epsilon": 0.05},
        "workspace": {"box": [[-12, 12], [-12, 12]]},
        "regions": {"far": {"box": [[8, 11], [0, 2]]}},
        "dynamics": {
            "kind": "input_affine",
            "f0": ["-0.1*x1 + x2", "-x1 - 0.1*x2"],
            "f": [["0", "1"]],
            "feedback": ["0*x1"],
        },
        "initial": {"state": [0, -2]},
        "trigger": {"kind": "delta"},
        "simulation": {"horizon": 2.0},
    }
    return with_changes(data, **changes)


def test_a_discontinuous_feedback_is_not_settled_by_its_derivative():
    # u = 5 (1 + sign(x1 − 1)) pushes the state into `far` once x1 > 1 (at t ≈ 22);
    # the symbolic derivative of sign is 0, which bounds nothing across the jump
    problem = problem_of(_base(dynamics__feedback=["5*(1 + sign(x1 - 1))"]))
    sol = ltlsyn.solve(problem, baseline=False)
    assert sol.status is not Status.SATISFIED
    assert "sign or atan2" in sol.verification.trajectory.reason


def test_a_settled_set_must_lie_in_the_workspace():
    # a stable spiral from (0, 1.5) leaves the workspace [-1, 5]² at t ≈ 2.6
    data = _base(
        workspace__box=[[-1, 5], [-1, 5]],
        regions={"far": {"box": [[3, 4], [3, 4]]}},
        dynamics__f=[["1", "0"]],
        dynamics__feedback=["-0.01*x1"],
        initial__state=[0, 1.5],
        simulation__horizon=1.0,
    )
    short = ltlsyn.solve(problem_of(data), baseline=False)
    assert short.status is not Status.SATISFIED
    data["simulation"]["horizon"] = 10.0
    long = ltlsyn.solve(problem_of(data), baseline=False)
    assert long.status is Status.VIOLATED and long.verification.trajectory.left_workspace


def test_delays_on_a_plan_void_the_certificates_beyond_the_run(tmp_path):
    text = (REPO / "models" / "reach_avoid_affine.toml").read_text()
    text = text.replace("[simulation]", '[simulation]\ndelay = { kind = "constant", value = 0.02 }')
    path = tmp_path / "delayed.toml"
    path.write_text(text)
    sol = ltlsyn.solve(ltlsyn.load_problem(path), baseline=False)
    assert not sol.run.tube_proven
    assert sol.status is not Status.SATISFIED or "continuation of the monitored prefix" in (
        sol.verification.trajectory.reason
    )
