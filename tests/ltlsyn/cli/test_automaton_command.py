"""``ltlsyn automaton``: summary, --hoa, --dot, and bad input (exit 2, one line)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from ltlsyn.cli.main import main
from ltlsyn.exceptions import FormulaSyntaxError, UnsupportedOperatorError
from ltlsyn.logic.formula import parse
from ltlsyn.logic.robust import robustify
from ltlsyn.logic.spot.conversion import load_hoa
from ltlsyn.logic.spot.decisions import are_equivalent
from ltlsyn.logic.spot.translation import translate
from tests.paths import REPO

PAPER_LIKE = "F r2 & (!r2 U r1) & G !r3"


def rows(text: str) -> dict[str, list[str]]:
    """The summary as {row name: [values]} (a blank name continues the row above)."""
    out: dict[str, list[str]] = {}
    name = ""
    for line in text.splitlines():
        name = line[:10].strip() or name
        out.setdefault(name, []).append(line[11:])
    return out


def run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_summary_prints_nnf_robust_formula_atoms_and_size(capsys):
    code, out, err = run(capsys, "automaton", PAPER_LIKE, "--regions", "r1,r2,r3", "--eps", "0.1")
    assert (code, err) == (0, "")
    table = rows(out)
    f = parse(PAPER_LIKE)
    r = robustify(f)
    aut = translate(r)
    assert table["nnf"] == [f.nnf]
    assert table["robust"] == [r.text]
    assert table["polarity"] == ["r1 positive, r2 both, r3 negative"]
    assert [line.split()[0] for line in table["atoms"]] == ["r1_in", "r2_in", "r2_near", "r3_near"]
    assert "contraction of region r1" in table["atoms"][0] and "eps = 0.1" in table["atoms"][0]
    assert "expansion of region r3" in table["atoms"][3]
    size = table["automaton"][0]
    assert size.startswith(f"{aut.n_states} states, {aut.n_edges} edges, {len(aut.accepting)}")


def test_hoa_output_loads_back_with_the_robust_language(capsys):
    code, out, _ = run(capsys, "automaton", PAPER_LIKE, "--hoa")
    assert code == 0 and out.startswith("HOA: v1")
    back = load_hoa(out)
    assert are_equivalent(back, robustify(parse(PAPER_LIKE)))
    summary = rows(run(capsys, "automaton", PAPER_LIKE)[1])["automaton"][0]
    assert summary.startswith(f"{back.n_states} states, {back.n_edges} edges")


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")
def test_dot_output_renders(capsys):
    code, out, _ = run(capsys, "automaton", PAPER_LIKE, "--dot")
    assert code == 0 and out.startswith("digraph")
    svg = subprocess.run(
        ["dot", "-Tsvg"], input=out, capture_output=True, text=True, timeout=60, check=False
    )
    assert svg.returncode == 0, svg.stderr
    assert svg.stdout.count('class="edge"') == translate(robustify(parse(PAPER_LIKE))).n_edges + 1


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["automaton", "F r2 & (!r2 U "], "syntax error in formula"),
        (["automaton", "X r1"], "next operator X"),
        (["automaton", "F R2", "--regions", "r1,r2"], "differs only in case from region 'r2'"),
        (["automaton", "F r4", "--regions", "r1,r2"], "known regions: r1, r2"),
        (["automaton", ""], "formula is empty"),
        (["automaton", "F a", "--regions", "a,a_in"], "collides"),
        (["automaton", "F a", "--eps", "-1"], "--eps: must be a finite number > 0"),
        (["automaton", "F a", "--eps", "nan"], "--eps: must be a finite number > 0"),
        (["automaton", "F a", "--eps", "x"], "'x' is not a number"),
        (["automaton", "F a", "--hoa", "--dot"], "not allowed with argument"),
        (["automaton"], "required: formula"),
        ([], "required: COMMAND"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("ltlsyn: error: ")
    assert fragment in err


@pytest.mark.parametrize(
    ("argv", "error"),
    [
        (["automaton", "a U", "--debug"], FormulaSyntaxError),
        (["--debug", "automaton", "X a"], UnsupportedOperatorError),
    ],
)
def test_debug_shows_the_exception(argv, error):
    with pytest.raises(error):
        main(argv)


def test_help_exits_0(capsys):
    assert main(["automaton", "--help"]) == 0
    assert "--regions" in capsys.readouterr().out


def test_python_dash_m_ltlsyn():
    ok = subprocess.run(
        [sys.executable, "-m", "ltlsyn", "automaton", "G F a"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert ok.returncode == 0, ok.stderr
    assert rows(ok.stdout)["robust"] == [robustify(parse("G F a")).text]
    bad = subprocess.run(
        [sys.executable, "-m", "ltlsyn", "automaton", "G (a &"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and "syntax error" in bad.stderr
