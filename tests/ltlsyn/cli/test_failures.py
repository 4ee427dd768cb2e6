"""Every failure is a report: failed executions exit 1, internal errors 5, inconclusive 4.

docs/verdicts.md §1 and §6; the exit codes of :mod:`ltlsyn.cli.commands`.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import ltlsyn.execution.simulation as simulation
import ltlsyn.pipeline as pipeline
from ltlsyn.cli import main
from tests.paths import REPO

MODELS = REPO / "models"


def cell_law_model(tmp_path: Path, name: str, *, state: str | None = None) -> Path:
    """A shipped model with per-cell laws and the δ-trigger (optionally another start)."""
    text = (MODELS / f"{name}.toml").read_text()
    text = re.sub(r'kind = "dynamic_delta"', 'kind = "delta"', text)
    if state is not None:
        text = re.sub(r"(?m)^state = .*$", f"state = {state}", text)
    if "[planner]" in text:
        text = text.replace("[planner]", '[planner]\nlaws = "cell"', 1)
    else:
        text += '\n[planner]\nlaws = "cell"\n'
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def report(out: Path) -> dict:
    return json.loads((out / "report.json").read_text())


def test_a_step_that_misses_its_deadline_exits_1_with_the_report(tmp_path, monkeypatch, capsys):
    # every step gets a time bound far below the time it needs: the first one misses it
    monkeypatch.setattr(simulation, "_step_time_limit", lambda *args: 0.05)
    out = tmp_path / "out"
    code = main(
        [
            "solve",
            str(cell_law_model(tmp_path, "reach_avoid_affine")),
            "--out",
            str(out),
            "--no-figures",
            "--no-baseline",
        ]
    )
    captured = capsys.readouterr()
    assert code == 1 and captured.err == ""
    data = report(out)
    assert data["status"] == "violated" and data["failure"]["cause"] == "deadline"
    assert "did not cross its exit facet" in data["failure"]["message"]
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) > 2 and float(rows[-1].split(",")[0]) == pytest.approx(0.05, abs=1e-9)


def test_an_internal_error_exits_5_with_a_report_naming_the_stage(tmp_path, monkeypatch, capsys):
    def broken(problem, *, progress, baseline):
        progress("planning")
        raise RuntimeError("boom")

    monkeypatch.setattr(pipeline, "solve", broken)
    out = tmp_path / "out"
    code = main(["solve", str(MODELS / "paper_example1.toml"), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 5 and err.count("\n") == 1
    assert err.startswith("ltlsyn: internal error: RuntimeError: boom") and "--debug" in err
    data = report(out)
    assert data["status"] == "error" and data["error"]["stage"] == "planning"
    assert data["error"]["type"] == "RuntimeError" and not data["error"]["bad_input"]
    with pytest.raises(RuntimeError, match="boom"):
        main(["solve", str(MODELS / "paper_example1.toml"), "--out", str(out), "--debug"])


def test_the_limit_cycle_exits_4_inconclusive(tmp_path, capsys):
    from tests.ltlsyn.verification.models import LIMIT_CYCLE

    lines = [
        'name = "limit-cycle"',
        "[spec]",
        'formula = "F G !a"',
        "epsilon = 0.05",
        "[workspace]",
        "box = [[-2, 2], [-2, 2]]",
        "[regions.a]",
        "box = [[-0.3, 0.3], [0.7, 1.3]]",
        "[dynamics]",
        'kind = "input_affine"',
        f"f0 = {json.dumps(LIMIT_CYCLE['dynamics']['f0'])}",
        'f = [["1", "0"]]',
        'feedback = ["-0.1*x1"]',
        "[initial]",
        "state = [1, 0]",
        "[trigger]",
        'kind = "delta"',
        "constants = { c1 = 1.0, c2 = 1.0, c3 = 0.02, c4 = 1.0 }",
        "[simulation]",
        "horizon = 18.0",
    ]
    model = tmp_path / "limit_cycle.toml"
    model.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    code = main(["solve", str(model), "--out", str(out), "--no-figures", "--no-baseline"])
    stdout = capsys.readouterr().out
    assert code == 4 and "inconclusive" in stdout
    data = report(out)
    assert data["status"] == "inconclusive" and "equilibrium" in data["reason"]


@pytest.mark.slow
def test_the_sliver_start_of_the_3d_model_is_a_failed_run_not_a_traceback(tmp_path, capsys):
    # issue 14: this start's first cell law has a log-norm of 1.2e4 over a 104 s bound
    model = cell_law_model(tmp_path, "single_integrator_3d", state="[0.975, 3.111863, 2.100018]")
    out = tmp_path / "out"
    code = main(["solve", str(model), "--out", str(out), "--no-figures", "--no-baseline"])
    captured = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in captured.err
    data = report(out)
    if code == 1:
        assert data["failure"]["cause"] == "sliver_law" and "sliver" in data["failure"]["message"]


# ------------------------------------------------------- optional stages


def test_the_time_limit_in_the_baseline_keeps_the_solution(tmp_path, monkeypatch, capsys):
    """The deadline strikes in the optional baseline: the run is kept, the figures skipped."""
    import time

    from ltlsyn.cli.deadline import can_interrupt

    if not can_interrupt():
        pytest.skip("no SIGALRM on this platform: --time-limit cannot interrupt a stage")

    def slow(run, rerun, **kwargs):
        time.sleep(30)  # interrupted by the deadline
        raise AssertionError("the deadline did not strike")

    monkeypatch.setattr(pipeline, "periodic_baseline", slow)
    out = tmp_path / "out"
    code = main(
        ["solve", str(MODELS / "paper_example1.toml"), "--out", str(out), "--time-limit", "3"]
    )
    text = capsys.readouterr().out
    assert code == 0
    data = report(out)
    assert data["status"] == "satisfied" and data["simulation"]["events"] == 9
    assert set(data["skipped"]) == {"periodic_baseline", "figures"}
    assert "time limit of 3 s" in data["skipped"]["periodic_baseline"]
    assert data["simulation"]["periodic_equivalent_events"] is None
    assert (out / "trajectory.csv").exists() and not (out / "workspace.png").exists()
    assert "skipped         periodic_baseline" in text and "skipped         figures" in text


def test_figures_that_fail_to_draw_lose_nothing_else(tmp_path, monkeypatch, capsys):
    import ltlsyn.figures as plots

    def broken(*args, **kwargs):
        raise RuntimeError("no display")

    monkeypatch.setattr(plots, "save_figures", broken)
    out = tmp_path / "out"
    code = main(["solve", str(MODELS / "paper_example1.toml"), "--out", str(out), "--no-baseline"])
    assert code == 0
    data = report(out)
    assert data["status"] == "satisfied"
    assert data["skipped"] == {"figures": "drawing failed: RuntimeError: no display"}
    assert data["timings"]["figures"] >= 0.0
    assert (out / "trajectory.csv").exists() and (out / "buchi.hoa").exists()
    assert "skipped         figures: drawing failed" in capsys.readouterr().out


def test_report_times_the_figures_apart_from_the_solve(tmp_path):
    out = tmp_path / "out"
    assert main(["solve", str(MODELS / "paper_example1.toml"), "--out", str(out), "--quiet"]) == 0
    timings = report(out)["timings"]
    stages = sum(v for k, v in timings.items() if k not in ("total", "figures"))
    assert timings["figures"] > 0.0 and stages <= timings["total"]
    assert (out / "workspace.png").exists() and report(out)["skipped"] == {}


def walled_patrol(tmp_path: Path) -> Path:
    """patrol_rooms with its first wall closed: station b cannot be reached."""
    text = (MODELS / "patrol_rooms.toml").read_text()
    text = text.replace("box = [[2.9, 3.1], [1.5, 6]]", "box = [[2.9, 3.1], [0, 6]]")
    path = tmp_path / "walled.toml"
    path.write_text(text)
    return path


def test_an_unrealizable_solve_explains_itself_and_draws_where_the_search_went(tmp_path, capsys):
    import networkx as nx

    import ltlsyn
    from ltlsyn.io.graphs import product_to_networkx

    model = walled_patrol(tmp_path)
    out = tmp_path / "out"
    assert main(["solve", str(model), "--out", str(out)]) == 3
    text = capsys.readouterr().out
    data = report(out)
    why = data["unrealizable"]
    assert why["reason"] == "no_reachable_accepting_state"
    assert f"  why             {why['message']}" in text and "reachability.png" in text
    assert (out / "reachability.png").stat().st_size > 0 and data["skipped"] == {}
    # the figure's cells, against a search of the product's networkx graph
    problem = ltlsyn.load_problem(model)
    fts = ltlsyn.abstract(problem).fts
    planning = ltlsyn.plan_problem(problem, fts, ltlsyn.robust_automaton(problem))
    graph = product_to_networkx(planning.product)
    starts = [n for n, d in graph.nodes(data=True) if d["initial"]]
    seen = set(starts).union(*(nx.descendants(graph, s) for s in starts))
    reach, accepting = planning.reachable_cells()
    assert set(reach) == {c for c, _ in seen} and accepting == ()
    # the wall splits the floor: nothing right of it is reached
    centres = np.asarray(fts.centres)
    assert centres[list(reach), 0].max() < 3.0 < centres[:, 0].max()


def test_a_solve_without_figures_never_imports_matplotlib(tmp_path):
    import subprocess
    import sys

    code = (
        "import sys; from ltlsyn.cli import main; "
        f"rc = main(['solve', {str(MODELS / 'reach_avoid_affine.toml')!r}, '--out', "
        f"{str(tmp_path / 'out')!r}, '--no-figures', '--no-baseline', '--quiet']); "
        "print(rc, 'matplotlib' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert done.stdout.split() == ["0", "False"], done.stderr
