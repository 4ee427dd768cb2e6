"""The exported controller, run by ``ltlsyn.runtime`` alone, against the solver's own run.

For every shipped model with route laws: ``controller.json`` passes ``certify``; the
runtime driven by a plain fixed-step Runge–Kutta plant
(:func:`~ltlsyn.runtime.closed_loop`, step ``DT``) sends the samples of the
solver's own run at the same monitoring step (``max_step = DT``) up to one, with
the same tube error up to 1e-6; against the default solve (coarser monitoring of
the short fallback windows, docs/controller.md §4) up to 2 %; and the monitor, on
the original regions, finds the runtime's run satisfied.
"""

import dataclasses
import json
import subprocess
import sys

import pytest

import ltlsyn
from ltlsyn.certificate import certify
from ltlsyn.io.controller_file import controller_json
from ltlsyn.io.simulate import simulate_bundle
from ltlsyn.pipeline import execute
from ltlsyn.run_setup import solver_options
from ltlsyn.status import Status

DT = 2e-3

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

    sim = simulate_bundle(path, model=model, dt=DT)
    loop = sim.loop
    assert loop.finished
    options = dataclasses.replace(solver_options(sol.problem), max_step=DT)
    same_step = execute(sol.problem, segments=sol.segments, options=options)
    assert abs(loop.n_events - same_step.n_events) <= 1
    assert abs(loop.tube_error - same_step.tube_error) <= 1e-6
    assert abs(loop.n_events - sol.run.n_events) <= max(1, round(0.02 * sol.run.n_events))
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
