"""``check``'s diagnoses against what ``solve`` then finds."""

import tomllib

import pytest

from ltlsyn.cli import main
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import model_from_dict
from ltlsyn.pipeline import robust_automaton, solve
from ltlsyn.planning.diagnosis import start_warnings, unused_regions
from ltlsyn.planning.unrealizable import UnrealizableReason
from ltlsyn.status import Status


def _problem(x0, *, spare=False):
    with open("models/reach_avoid_affine.toml", "rb") as f:
        data = tomllib.load(f)
    data["initial"]["state"] = x0
    if spare:
        data["regions"]["spare"] = {"box": [[0.2, 0.4], [5.0, 5.5]]}
    return problem_from_model(model_from_dict(data))


@pytest.mark.parametrize(
    ("x0", "doomed"),
    [([0.5, 0.5], False), ([2.45, 2.45], True), ([2.3, 2.3], False)],
)
def test_a_start_within_the_margin_of_an_obstacle_is_flagged_as_solve_then_finds(x0, doomed):
    problem = _problem(x0)
    warnings = start_warnings(problem, robust_automaton(problem))
    if doomed:
        assert warnings and "obstacle" in warnings[0]
        sol = solve(problem, baseline=False)
        assert sol.status is Status.UNREALIZABLE
        assert sol.planning.unrealizable.reason is UnrealizableReason.NO_INITIAL_STATE
    else:
        assert warnings == []


def test_an_unused_region_is_named(tmp_path, capsys):
    problem = _problem([0.5, 0.5], spare=True)
    assert unused_regions(problem) == ["spare"]
    with open("models/reach_avoid_affine.toml") as f:
        text = f.read()
    path = tmp_path / "m.toml"
    path.write_text(text + "\n[regions.spare]\nbox = [[0.2, 0.4], [5.0, 5.5]]\n")
    assert main(["check", str(path)]) == 0
    assert "warning         region spare is defined but the formula does not use it" in (
        capsys.readouterr().out
    )
