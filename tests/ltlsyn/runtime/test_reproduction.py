"""The exported controller, run by ``ltlsyn.runtime`` alone, against the solver's own run.

For every shipped model with route laws: ``controller.json`` passes ``certify``; the
runtime driven by a plain fixed-step Runge–Kutta plant
(:func:`~ltlsyn.runtime.closed_loop`) sends the solver's samples (up to a few
hand-overs whose conditions graze, see docs/controller.md §4) and keeps the same
tube error; and the monitor, on the original regions, finds the formula satisfied.
"""

import json
import subprocess
import sys

import pytest

import ltlsyn
from ltlsyn.certificate import certify
from ltlsyn.io.controller_file import controller_json
from ltlsyn.io.simulate import simulate_bundle
from ltlsyn.status import Status

MODELS = [
    "reach_avoid_affine",
    pytest.param("paper_example2", marks=pytest.mark.slow),
    pytest.param("patrol_rooms", marks=pytest.mark.slow),
    pytest.param("single_integrator_3d", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("name", MODELS)
def test_the_runtime_reproduces_the_solver_and_satisfies_the_formula(name, tmp_path):
    model = f"models/{name}.toml"
    sol = ltlsyn.solve(ltlsyn.load_problem(model), baseline=False)
    assert sol.status is Status.SATISFIED
    text = controller_json(sol)
    assert text is not None
    path = tmp_path / "controller.json"
    path.write_text(text)

    report = certify(path)
    assert report.ok, report.summary()

    sim = simulate_bundle(path, model=model)
    solver, loop = sol.run, sim.loop
    assert loop.finished
    assert abs(loop.n_events - solver.n_events) <= max(1, round(0.02 * solver.n_events))
    assert abs(loop.tube_error - solver.tube_error) <= 5e-6  # measured: ≤ 2e-6 (docs §4)
    assert loop.tube_error <= sim.bundle.eps
    assert sim.verification is not None
    assert sim.verification.status is Status.SATISFIED, sim.verification.reason


def test_the_runtime_imports_no_solver():
    code = (
        "import sys, ltlsyn.runtime; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "{'spot', 'scipy', 'matplotlib', 'abstraction', 'networkx', 'shapely'} "
        "or m.startswith(('ltlsyn.execution', 'ltlsyn.planning', 'ltlsyn.io'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(json.loads(out.stdout.replace("'", '"')))
    # ltlsyn.exceptions derives from abstraction.exceptions: two modules without imports
    assert loaded <= {"abstraction", "abstraction.exceptions"}
