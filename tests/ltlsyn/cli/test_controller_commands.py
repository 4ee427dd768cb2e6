"""``ltlsyn solve`` writes controller.json; ``ltlsyn simulate`` runs it and writes the outputs."""

import json

from ltlsyn.cli import main


def _solved(model, out):
    quiet = ["--no-baseline", "--no-figures", "--quiet"]
    assert main(["solve", f"models/{model}.toml", "--out", str(out), *quiet]) == 0
    return out


def test_solve_exports_and_simulate_runs_the_controller(tmp_path, capsys):
    out = _solved("reach_avoid_affine", tmp_path / "ra")
    report = json.loads((out / "report.json").read_text())
    assert report["controller"] == {"file": "controller.json", "why_not": None}
    sim = tmp_path / "sim"
    code = main(
        [
            "simulate",
            str(out / "controller.json"),
            "--out",
            str(sim),
            "--no-figures",
            "--model",
            "models/reach_avoid_affine.toml",
        ]
    )
    assert code == 0
    result = json.loads((sim / "simulation.json").read_text())
    solved = report["simulation"]
    assert result["status"] == "satisfied" and result["finished"]
    assert abs(result["events"] - solved["events"]) <= 1
    assert result["tube_error"] <= result["epsilon"]
    rows = (sim / "trajectory.csv").read_text().splitlines()
    assert rows[0] == "t,xe1,xe2,xr1,xr2,event"
    assert sum(int(r.rsplit(",", 1)[1]) for r in rows[1:]) == result["samples"]


def test_a_given_feedback_has_no_controller_file_and_says_why(tmp_path):
    out = _solved("paper_example1", tmp_path / "ex1")
    assert not (out / "controller.json").exists()
    why = json.loads((out / "report.json").read_text())["controller"]["why_not"]
    assert "given global feedback" in why
