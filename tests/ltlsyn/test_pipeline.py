"""End to end on the paper's Example 1 (given feedback): values checked independently."""

import csv
import json
from dataclasses import replace

import numpy as np
import pytest

from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model
from ltlsyn.logic.formula import parse
from ltlsyn.pipeline import solve
from tests.reference.ltl import ap, evaluate, unary

EXAMPLE1 = "models/paper_example1.toml"


@pytest.fixture(scope="module")
def example1():
    problem = problem_from_model(load_model(EXAMPLE1))
    return problem, solve(problem, baseline=False)


def test_example1_matches_the_paper(example1):
    problem, sol = example1
    assert sol.status == "satisfied"
    assert sol.run.n_events == 9  # the paper: "only 9 samples are needed"
    assert sol.run.tube_error <= problem.eps
    # the final state lies in the ball B_0(0.1), computed directly
    assert np.linalg.norm(sol.run.final_state) <= 0.1


def test_example1_monitored_word_satisfies_formula_by_reference_evaluator(example1):
    _, sol = example1
    ver = sol.verification
    f_g_r1 = unary("F", unary("G", ap("r1")))
    assert evaluate(f_g_r1, ver.prefix, ver.cycle)
    # the crossing into B_0(0.1) is located on the trajectory: re-integrate the
    # event-triggered loop independently (held input u = -x2(t_k) from the last sample)
    from scipy.integrate import solve_ivp

    (tc,) = ver.timeline.times
    k = np.searchsorted(sol.run.sample_times, tc) - 1
    tk, xk = sol.run.sample_times[k], sol.run.sample_states[k]
    u = -xk[1]

    def held(t, x):
        return [-np.sin(x[0]) - x[1] * u, -x[1] + x[0] * u]

    x_tc = solve_ivp(held, (tk, tc), xk, rtol=1e-12, atol=1e-14).y[:, -1]
    assert np.linalg.norm(x_tc) == pytest.approx(0.1, abs=1e-8)


def test_example1_violated_formula_is_reported(example1):
    problem, _ = example1
    avoid = replace(problem, formula=parse("G !r1", regions=problem.regions))
    sol = solve(avoid, baseline=False)
    assert sol.status == "violated"
    assert not sol.verification.satisfied
    g_not_r1 = unary("G", ~ap("r1"))
    assert not evaluate(g_not_r1, sol.verification.prefix, sol.verification.cycle)


def test_example1_tighter_tolerance_agrees(example1):
    problem, sol = example1
    tight = replace(problem, simulation=replace(problem.simulation, rtol=1e-11, atol=1e-13))
    again = solve(tight, baseline=False)
    assert again.status == sol.status
    assert again.run.n_events == sol.run.n_events
    np.testing.assert_allclose(again.run.sample_times, sol.run.sample_times, atol=1e-6)


def test_cli_solve_writes_outputs(tmp_path):
    from ltlsyn.cli.main import main

    out = tmp_path / "ex1"
    assert main(["solve", EXAMPLE1, "--out", str(out), "--quiet"]) == 0
    report = json.loads((out / "report.json").read_text())
    for key in (
        "model",
        "formula",
        "robust_formula",
        "epsilon",
        "status",
        "automaton",
        "simulation",
        "timings",
    ):
        assert key in report
    sim = report["simulation"]
    assert report["status"] == "satisfied" and sim["events"] == 9
    assert sim["tube_error"] <= sim["tube_radius"] == 0.05
    assert sim["periodic_equivalent_events"] > sim["events"]
    rows = list(csv.DictReader((out / "trajectory.csv").open()))
    assert list(rows[0]) == ["t", "xe1", "xe2", "xr1", "xr2", "event"]
    assert sum(int(r["event"]) for r in rows) == sim["samples"]
    for name in ("buchi.hoa", "workspace.png", "events.png", "errors.png"):
        assert (out / name).stat().st_size > 0
    # a second run into the same directory overwrites its own files
    assert main(["solve", EXAMPLE1, "--out", str(out), "--quiet", "--no-baseline"]) == 0


def test_cli_refuses_foreign_directory(tmp_path, capsys):
    from ltlsyn.cli.main import main

    (tmp_path / "notes.txt").write_text("mine")
    assert main(["solve", EXAMPLE1, "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "notes.txt" in err and len(err.splitlines()) == 1
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_cli_time_limit(tmp_path, capsys):
    from ltlsyn.cli.main import main

    status = main(["solve", EXAMPLE1, "--out", str(tmp_path / "o"), "--time-limit", "0.001"])
    assert status == 2
    assert "time limit" in capsys.readouterr().err


def test_execute_takes_a_trigger_kind_or_spec_and_says_what_a_periodic_one_needs():
    import ltlsyn
    from ltlsyn.exceptions import TriggerError
    from ltlsyn.options import TriggerSpec
    from ltlsyn.pipeline import execute, trigger_design

    problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    sol = solve(problem, baseline=False)
    by_name = execute(problem, segments=sol.segments, trigger="delta")
    design = trigger_design(replace(problem, trigger=TriggerSpec(kind="delta")))
    by_design = execute(problem, segments=sol.segments, trigger=design)
    assert by_name.n_events == by_design.n_events and by_name.trigger.startswith("delta")
    periodic = execute(
        problem, segments=sol.segments, trigger=TriggerSpec(kind="periodic", period=0.2)
    )
    assert periodic.trigger.startswith("periodic")
    with pytest.raises(TriggerError, match="needs its period"):
        execute(problem, segments=sol.segments, trigger="periodic")
    with pytest.raises(TriggerError, match="is not one of"):
        execute(problem, segments=sol.segments, trigger="sometimes")
