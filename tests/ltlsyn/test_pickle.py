"""Problems and solutions pickle (for sweeps across processes) and come back the same."""

import pickle

import numpy as np
import pytest

import ltlsyn

MODELS = [
    "paper_example1",
    "paper_example2",
    "patrol_rooms",
    "reach_avoid_affine",
    "single_integrator_3d",
]


@pytest.mark.parametrize("name", MODELS)
def test_a_problem_pickles_and_its_dynamics_and_regions_come_back(name):
    problem = ltlsyn.load_problem(f"models/{name}.toml")
    back = pickle.loads(pickle.dumps(problem))
    assert back.robust.text == problem.robust.text and list(back.regions) == list(problem.regions)
    with pytest.raises(TypeError):  # still read-only
        back.regions["x"] = None  # type: ignore[index]
    rng = np.random.default_rng(0)
    lo, hi = problem.workspace.bbox.T
    for _ in range(5):
        x = np.array(problem.x0, dtype=float)
        x[: lo.size] = rng.uniform(lo, hi)
        u = rng.uniform(-1, 1, problem.dyn.m)
        assert np.array_equal(back.dyn.rhs(0.0, x, u), problem.dyn.rhs(0.0, x, u))
        if problem.feedback is not None:
            assert np.array_equal(back.feedback(x), problem.feedback(x))


@pytest.mark.parametrize("name", ["paper_example1", "reach_avoid_affine"])
def test_a_solution_pickles(name):
    sol = ltlsyn.solve(ltlsyn.load_problem(f"models/{name}.toml"), baseline=False)
    back = pickle.loads(pickle.dumps(sol))
    assert back.status is sol.status and back.run.n_events == sol.run.n_events
    assert np.array_equal(back.run.states, sol.run.states)
