"""The CLI on bad input: exit status 2 and exactly one line on stderr (issue 7).

Every model of the malformed corpus goes through ``ltlsyn solve`` and ``ltlsyn
check`` in process, a sample through ``python -m ltlsyn``; ``--debug`` shows the
exception instead.  Also: resource limits (partition, product, time during a
stalling Spot translation), usage errors, and ``true``/``false`` formulas,
which are results (exit 0 and 3), not errors.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from ltlsyn.cli.main import main
from ltlsyn.exceptions import LtlsynError, ModelError
from tests.paths import MALFORMED as CORPUS
from tests.paths import REPO

SAMPLE = [p for p in CORPUS if p.stem in ("not_toml", "formula_next", "expression_import")]

TINY = """name = "tiny"
[spec]
formula = "{formula}"
epsilon = 0.1
[workspace]
box = [[0, 4], [0, 4]]
[regions.goal]
box = [[3, 4], [3, 4]]
[regions.pit]
box = [[1.5, 2.5], [0, 2.5]]
[dynamics]
kind = "single_integrator"
u_max = 1.0
[initial]
state = [0.5, 0.5]
[abstraction]
max_cell_size = 1.0
[simulation]
horizon = 20.0
laps = 1
"""


def expected_fragment(path: Path) -> str:
    first = path.read_bytes().split(b"\n", 1)[0].decode()
    assert first.startswith("# expect: "), f"{path.name} must start with '# expect: '"
    return first[len("# expect: ") :]


def one_error_line(err: str) -> str:
    """The single line of an error report (and check there is exactly one)."""
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    assert err.startswith("ltlsyn: error: "), err
    return err.rstrip("\n")


def write_model(tmp_path: Path, name: str = "tiny.toml", extra: str = "", **fields) -> Path:
    path = tmp_path / name
    path.write_text(TINY.format(formula=fields.get("formula", "F goal & G !pit")) + extra)
    return path


def with_max_cells(path: Path, max_cells: int) -> Path:
    text = path.read_text()
    path.write_text(text.replace("[abstraction]\n", f"[abstraction]\nmax_cells = {max_cells}\n"))
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_corpus_covers_the_issue():
    assert len(CORPUS) >= 20
    stems = {p.stem for p in CORPUS}
    for needed in (
        "not_toml",
        "missing_spec",
        "misspelled_key",
        "epsilon_string",
        "epsilon_nan",
        "epsilon_zero",
        "epsilon_negative",
        "epsilon_above_radius",
        "initial_outside_workspace",
        "initial_in_obstacle",
        "region_dimension",
        "initial_dimension",
        "polytope_empty",
        "polytope_unbounded",
        "ball_negative_radius",
        "formula_too_long",
        "formula_case",
        "formula_next",
    ):
        assert needed in stems, needed


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_solve_on_a_malformed_model_exits_2_with_one_line(path, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "solve", path, "--out", out)
    assert code == 2 and stdout == ""
    line = one_error_line(err)
    assert str(path) in line and expected_fragment(path) in line
    # the failure still writes its report, and nothing else
    assert sorted(p.name for p in out.iterdir()) == [".ltlsyn-manifest.json", "report.json"]
    report = json.loads((out / "report.json").read_text())
    assert report["status"] == "error" and report["error"]["stage"] == "load"
    assert report["error"]["bad_input"] and expected_fragment(path) in report["error"]["message"]


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_check_on_a_malformed_model_exits_2_with_one_line(path, capsys):
    code, stdout, err = run(capsys, "check", path)
    assert code == 2 and stdout == ""
    assert expected_fragment(path) in one_error_line(err)


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_debug_raises_the_error_itself(path, tmp_path):
    with pytest.raises(ModelError) as info:
        main(["solve", str(path), "--out", str(tmp_path / "out"), "--debug"])
    assert expected_fragment(path) in " ".join(str(info.value).split())


def _python_m_ltlsyn(*argv):
    return subprocess.run(
        [sys.executable, "-m", "ltlsyn", *map(str, argv)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


@pytest.mark.parametrize("path", SAMPLE, ids=[p.stem for p in SAMPLE])
def test_python_dash_m_ltlsyn_solve_on_malformed_models(path, tmp_path):
    done = _python_m_ltlsyn("solve", path, "--out", tmp_path / "out")
    assert done.returncode == 2 and done.stdout == ""
    line = one_error_line(done.stderr)
    assert str(path) in line and expected_fragment(path) in line


def test_python_dash_m_ltlsyn_debug_shows_the_traceback(tmp_path):
    path = next(p for p in SAMPLE if p.stem == "not_toml")
    done = _python_m_ltlsyn("--debug", "solve", path, "--out", tmp_path / "out")
    assert done.returncode == 1  # an uncaught exception
    assert done.stderr.startswith("Traceback (most recent call last):")
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("ltlsyn.exceptions.ModelError: ") and expected_fragment(path) in last


# ------------------------------------------------------------------------ resources


def test_the_partition_limit_reaches_the_cli(tmp_path, capsys):
    model = with_max_cells(write_model(tmp_path), 5)
    code, _, err = run(capsys, "solve", model, "--out", tmp_path / "out", "--quiet")
    assert code == 2
    line = one_error_line(err)
    assert "more than max_cells=5" in line and "raise max_cells or increase max_cell_size" in line
    assert "key 'abstraction.max_cells'" in line and str(model) in line


def test_the_product_limit_reaches_the_cli(tmp_path, capsys):
    model = write_model(tmp_path, extra="[limits]\nmax_product_states = 10\n")
    code, _, err = run(capsys, "solve", model, "--out", tmp_path / "out", "--quiet")
    assert code == 2
    line = one_error_line(err)
    assert "above limits.max_product_states = 10" in line and "raise that limit" in line


def _fairness_model(tmp_path: Path, n: int) -> Path:
    formula = " & ".join(f"(GF p{i} -> GF q{i})" for i in range(n))
    lines = [
        'name = "fair"',
        "[spec]",
        f'formula = "{formula}"',
        "epsilon = 0.05",
        "[workspace]",
        f"box = [[0, {2 * n}], [0, 2]]",
    ]
    for i in range(n):
        lines += [
            f"[regions.p{i}]",
            f"box = [[{2 * i}, {2 * i + 1}], [0, 1]]",
            f"[regions.q{i}]",
            f"box = [[{2 * i}, {2 * i + 1}], [1, 2]]",
        ]
    lines += ["[dynamics]", 'kind = "single_integrator"', "[initial]", "state = [0.5, 0.5]"]
    path = tmp_path / "fair.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="the time limit needs SIGALRM")
def test_the_time_limit_stops_a_stalling_translation(tmp_path, capsys):
    """Spot needs minutes on eight fairness conditions; SIGALRM must still get through.

    The initial position lies in p0, which the formula does not force false at
    time 0 (``FG !p0`` may hold later), so the model is valid.
    """
    model = _fairness_model(tmp_path, 8)
    code, _, err = run(capsys, "solve", model, "--out", tmp_path / "out", "--time-limit", "1")
    assert code == 2
    assert "time limit of 1 s reached" in one_error_line(err)


def test_check_validates_a_model_with_a_large_formula(tmp_path, capsys):
    code, out, err = run(capsys, "check", _fairness_model(tmp_path, 3))
    assert (code, err) == (0, "")
    assert ": ok — fair" in out


# -------------------------------------------------------- results that are not errors


def test_true_is_trivially_satisfied(tmp_path, capsys):
    model = write_model(tmp_path, formula="true")
    code, out, err = run(
        capsys, "solve", model, "--out", tmp_path / "out", "--no-figures", "--no-baseline"
    )
    assert (code, err) == (0, "")
    assert "status          satisfied" in out


def test_false_is_unrealizable(tmp_path, capsys):
    model = write_model(tmp_path, formula="false")
    code, out, err = run(
        capsys, "solve", model, "--out", tmp_path / "out", "--no-figures", "--no-baseline"
    )
    assert (code, err) == (3, "")
    assert "UNREALIZABLE" in out and "unsatisfiable" in out
    assert (tmp_path / "out" / "report.json").exists()  # a result is still written


# -------------------------------------------------------------------- usage errors


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["solve"], "the following arguments are required: model"),
        (["solve", "MODEL", "--out", "OUT", "--time-limit", "-1"], "must be a finite number > 0"),
        (["solve", "MODEL", "--out", "OUT", "--time-limit", "nan"], "must be a finite number > 0"),
        (["solve", "MODEL", "--out", "OUT", "--frobnicate"], "unrecognized arguments"),
        (["solve", "NOWHERE", "--out", "OUT"], "cannot read the model file"),
        (["check", "NOWHERE"], "cannot read the model file"),
        (["solve", "MODEL", "--out", "AFILE"], "is a file, not a directory"),
    ],
)
def test_usage_and_output_errors_exit_2_with_one_line(argv, fragment, tmp_path, capsys):
    model = write_model(tmp_path)
    afile = tmp_path / "afile"
    afile.write_text("mine")
    names = {
        "MODEL": model,
        "OUT": tmp_path / "out",
        "AFILE": afile,
        "NOWHERE": tmp_path / "missing.toml",
    }
    code, stdout, err = run(capsys, *[names.get(a, a) for a in argv])
    assert code == 2 and stdout == ""
    assert fragment in one_error_line(err)
    assert afile.read_text() == "mine"


def test_a_directory_of_other_files_is_refused_then_written_beside_with_force(tmp_path, capsys):
    model = write_model(tmp_path)
    out = tmp_path / "results"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    code, _, err = run(capsys, "solve", model, "--out", out, "--quiet")
    assert code == 2 and "thesis.tex" in one_error_line(err) and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]
    code, _, err = run(
        capsys, "solve", model, "--out", out, "--quiet", "--force", "--no-figures", "--no-baseline"
    )
    assert (code, err) == (0, "")
    assert (out / "thesis.tex").read_text() == "precious"
    assert (out / "report.json").exists()


def test_errors_are_ltlsyn_or_abstraction_errors_under_debug(tmp_path):
    from ltlsyn.exceptions import ModelError

    model = with_max_cells(write_model(tmp_path), 5)
    with pytest.raises(ModelError, match="abstraction.max_cells"):
        main(["--debug", "solve", str(model), "--out", str(tmp_path / "out"), "--quiet"])
    with pytest.raises(LtlsynError):
        main(["solve", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o"), "--debug"])
