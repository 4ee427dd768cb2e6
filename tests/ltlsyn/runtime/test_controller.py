"""The runtime's controller and bundle reader: the loop's interface, its faults, bad files."""

import copy
import json

import numpy as np
import pytest

import ltlsyn
from ltlsyn.exceptions import BundleError, SimulationError
from ltlsyn.io.controller_file import controller_bundle
from ltlsyn.runtime import Controller, closed_loop, load_controller, read_bundle


@pytest.fixture(scope="module")
def data():
    sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
    return json.loads(json.dumps(controller_bundle(sol))), sol


def test_the_plan_position_follows_the_reference(data):
    raw, sol = data
    ctrl = Controller(read_bundle(raw))
    run = closed_loop(ctrl, dt=5e-3)
    assert run.finished
    # the last segment is the cycle's stay: the controller ends in the cycle's automaton state
    assert ctrl.plan_step[0] == "cycle"
    assert ctrl.automaton_state == sol.planning.plan.cycle[ctrl.plan_step[1]].aut_state
    # every sample is a trigger or a law switch after the initial one
    kinds = [s.kind for s in run.samples]
    assert kinds[0] == "initial" and set(kinds[1:]) <= {"trigger", "switch"}
    # a law switch at every hand-over but those due at once (no input applied): the solver's
    assert abs(kinds.count("switch") - sol.run.sample_kinds.count("switch")) <= 1


def test_forever_keeps_cycling_within_the_tube(data, tmp_path):
    raw, sol = data
    path = tmp_path / "controller.json"
    path.write_text(json.dumps(raw))
    ctrl = load_controller(path, forever=True)
    horizon = float(sol.run.times[-1]) + 15.0
    run = closed_loop(ctrl, dt=5e-3, horizon=horizon)
    assert not run.finished and run.times[-1] == pytest.approx(horizon)
    assert run.tube_error <= raw["epsilon"]
    assert sum(s.time > sol.run.times[-1] for s in run.samples) >= 2  # the stay hands over again


def test_a_start_outside_the_first_cell_and_time_going_back_are_refused(data):
    raw, _ = data
    ctrl = Controller(read_bundle(raw))
    with pytest.raises(SimulationError, match="outside the plan's first cell"):
        ctrl.reset(np.array([9.0, 9.0]))
    ctrl.reset()
    ctrl.step(0.1, ctrl.bundle.x0)
    with pytest.raises(SimulationError, match="time went back"):
        ctrl.step(0.05, ctrl.bundle.x0)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("segments"), r"bundle\.segments is missing"),
        (lambda d: d.update(version=2), "schema version 2"),
        (lambda d: d["trigger"].update(kind="kappa"), "the runtime executes"),
        (lambda d: d["cells"][0].update(vertices=[0, 1]), r"cells\[0\] .* needs 3 vertex"),
        (lambda d: d["segments"][0].update(time_bounds=[1.0]), "one time bound"),
        (lambda d: d["segments"][0]["handover"].update(target=10**9), "not in cells"),
        (lambda d: d.update(x0=[0.0]), "x0 must have 2"),
    ],
)
def test_a_malformed_bundle_names_what_is_wrong(data, edit, message):
    raw = copy.deepcopy(data[0])
    edit(raw)
    with pytest.raises(BundleError, match=message):
        read_bundle(raw)
