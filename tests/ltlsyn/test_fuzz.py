"""Hostile and random input (issue 7): nothing runs, nothing hangs, nothing else escapes.

- Hostile expressions through the model loader are rejected before anything is
  evaluated; a guard reads the package sources for eval/exec/compile/pickle.
- Property-based fuzzing (hypothesis) of the formula parser (random and mutated
  formula texts end in a Formula or a FormulaError, and translation of the
  valid ones in an automaton or a FormulaTooLargeError), the expression parser
  (an Expr that evaluates, or an ExpressionError) and the model loader (mutated
  TOML text of the shipped models ends in a Model or a ModelError, and the
  Model in a Problem or a ModelError).  Every case runs under
  :func:`time_bound`, a SIGALRM guard that turns a hang into a failure.
"""

from __future__ import annotations

import ast
import json
import signal

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltlsyn.cli.deadline import deadline
from ltlsyn.exceptions import ExpressionError, FormulaError, FormulaTooLargeError, ModelError
from ltlsyn.expressions.evaluation import compile_vector, derivative
from ltlsyn.expressions.parsing import parse_expression, variables
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import Model, load_model
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.logic.budget import TranslationBudget
from ltlsyn.logic.formula import Formula, parse
from ltlsyn.logic.spot.translation import translate
from ltlsyn.problem import Problem
from tests.ltlsyn.expressions.test_parsing import CASES, HOSTILE
from tests.ltlsyn.test_errors import changed, model_error
from tests.paths import REPO

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGALRM"), reason="needs SIGALRM")

MODELS = sorted((REPO / "models").glob("*.toml"))
#: Far above what any case needs: a guard against hangs, not a speed check.
CASE_SECONDS = 30.0


class Hang(BaseException):
    """A fuzz case ran longer than :data:`CASE_SECONDS`.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` on
    the way (the Spot adapter converts every Exception) can swallow it.
    """


def time_bound(seconds: float = CASE_SECONDS):
    """Turn a case that runs longer than ``seconds`` into a failure (SIGALRM)."""
    return deadline(seconds, lambda: Hang(f"a fuzz case ran longer than {seconds:g} s"))


def test_the_time_bound_stops_a_hang():
    with pytest.raises(Hang), time_bound(0.05):
        while True:
            pass


# --------------------------------------------------------- hostile model expressions


def _expression_model(field: str, text: str) -> dict:
    dynamics = {"kind": "input_affine", "f0": ["-x1", "-x2"], "f": [["1", "0"]]}
    dynamics["feedback"] = ["-x1"]
    if field == "f":
        dynamics["f"] = [[text, "0"]]
    else:
        dynamics[field] = [text] + dynamics[field][1:]
    return changed(("dynamics",), dynamics)


def _toml_model(data: dict) -> str:
    """A model dict as TOML text (tables of scalars and lists; json quotes are TOML's)."""
    lines = [f"name = {json.dumps(data['name'])}"]

    def table(prefix: str, node: dict) -> None:
        scalars = {k: v for k, v in node.items() if not isinstance(v, dict)}
        lines.append(f"[{prefix}]")
        lines.extend(f"{k} = {json.dumps(v)}" for k, v in scalars.items())
        for k, v in node.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}", v)

    for key, value in data.items():
        if isinstance(value, dict):
            table(key, value)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("field", ["f0", "f", "feedback"])
@pytest.mark.parametrize("template", HOSTILE)
def test_hostile_expressions_in_model_files_are_rejected_unevaluated(
    template, field, tmp_path, monkeypatch
):
    import ltlsyn.expressions.evaluation as expr

    def forbidden(*args, **kwargs):
        raise AssertionError("an expression was evaluated while loading a model")

    monkeypatch.setattr(expr, "_eval", forbidden)
    monkeypatch.setattr(expr, "compile_vector", forbidden)
    sentinel = tmp_path / "pwned"
    text = template.format(sentinel=sentinel)
    path = tmp_path / "hostile.toml"
    path.write_text(_toml_model(_expression_model(field, text)), encoding="utf-8")
    with pytest.raises(ExpressionError) as info:
        load_model(path)
    key = "dynamics.f[0][0]" if field == "f" else f"dynamics.{field}[0]"
    assert str(path) in str(info.value) and f"key '{key}'" in str(info.value)
    assert not sentinel.exists()


def test_the_expression_model_itself_loads(tmp_path):
    path = tmp_path / "fine.toml"
    path.write_text(_toml_model(_expression_model("f0", "-x1 + sin(t)")), encoding="utf-8")
    assert load_model(path).dynamics.f0 is not None


@pytest.mark.parametrize(
    ("path", "value", "fragment"),
    [
        (("spec", "formula"), "__import__('os').system('true')", "syntax error in formula"),
        (("regions", "__class__"), {"box": [[0, 1], [0, 1]]}, "region names start with"),
        (("__proto__",), {"x": 1}, "unknown key"),
        (("dynamics", "kind"), "os.system", "is not one of"),
    ],
)
def test_hostile_text_elsewhere_in_a_model_is_plain_bad_data(path, value, fragment):
    assert fragment in model_error(changed(path, value))


# ------------------------------------------------------------------ a source guard

#: Calls that would run text as code or load objects from bytes, by name.
FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "breakpoint"}
#: Modules that unpickle or run commands.
FORBIDDEN_MODULES = {"pickle", "cPickle", "dill", "cloudpickle", "marshal", "shelve", "subprocess"}
#: Attribute calls that do the same: spot.automaton/automata run 'cmd |' file names.
FORBIDDEN_ATTRIBUTES = {
    ("os", "system"),
    ("os", "popen"),
    ("spot", "automaton"),
    ("spot", "automata"),
    ("importlib", "import_module"),
}


def forbidden_uses(source: str, filename: str) -> list[str]:
    """Every forbidden call or import in ``source``, as 'file:line: what'."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        where = f"{filename}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name) and func.id in FORBIDDEN_CALLS:
                found.append(f"{where}: {func.id}()")
            if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
                if (func.value.id, func.attr) in FORBIDDEN_ATTRIBUTES:
                    found.append(f"{where}: {func.value.id}.{func.attr}()")
            for kw in node.keywords:
                if kw.arg == "allow_pickle":
                    found.append(f"{where}: allow_pickle=")
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            names.append(getattr(node, "module", None) or "")
            for name in names:
                if name.split(".")[0] in FORBIDDEN_MODULES:
                    found.append(f"{where}: import {name}")
    return found


@pytest.mark.parametrize(
    "snippet",
    [
        "eval(text)",
        "x = exec('1')",
        "compile(s, 'f', 'exec')",
        "__import__('os')",
        "import pickle",
        "from marshal import loads",
        "import subprocess as sp",
        "os.system('ls')",
        "spot.automaton(name)",
        "np.load(path, allow_pickle=True)",
    ],
)
def test_the_source_guard_finds_each_forbidden_use(snippet):
    assert forbidden_uses(snippet, "snippet.py")


def test_no_package_source_runs_model_data_as_code():
    files = sorted((REPO / "ltlsyn").rglob("*.py")) + sorted((REPO / "abstraction").rglob("*.py"))
    assert len(files) > 20
    found = [hit for f in files for hit in forbidden_uses(f.read_text(), f.name)]
    assert found == []


# -------------------------------------------------------------------- mutations


@st.composite
def mutated(draw: st.DrawFn, seeds: list[str], alphabet: str, max_edits: int = 4) -> str:
    """A seed text with 1..max_edits random edits: insert, delete, replace, duplicate, swap."""
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, max_edits))):
        edit = draw(st.sampled_from(("insert", "delete", "replace", "duplicate", "swap", "case")))
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        if edit == "insert":
            text = text[:i] + draw(st.text(alphabet, min_size=1, max_size=4)) + text[i:]
        elif edit == "delete":
            text = text[:i] + text[j:]
        elif edit == "replace" and i < len(text):
            text = text[:i] + draw(st.sampled_from(alphabet)) + text[i + 1 :]
        elif edit == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        elif edit == "swap":
            text = text[j:] + text[:i] + text[i:j]
        elif edit == "case":
            text = text[:i] + text[i:j].swapcase() + text[j:]
    return text


# -------------------------------------------------------------------- formulas

REGIONS = ("goal", "pit", "r1", "r2", "shelf")
FORMULA_SEEDS = [
    "F goal & G !pit",
    "F r2 & (!r2 U r1) & G !pit",
    "GF r1 & GF r2 & G !(pit | shelf)",
    "F G goal & G !pit",
    "F (r1 & F shelf) & G !pit",
    "(GF r1 -> GF r2) & G (goal -> F pit)",
    "!(r1 W r2) <-> (shelf R goal)",
    "true",
    "false",
]
FORMULA_ALPHABET = 'FGXURWM!&|->()<{};[]*"01 abcdefgilnoprstx'
#: Small: the fuzz cases are small formulas, a formula of the fallback kind is an error.
FUZZ_BUDGET = TranslationBudget(high_effort_seconds=1.0, fallback_seconds=5.0)


def formula_ends_well(text: str) -> None:
    """``parse`` gives a Formula or a FormulaError; a Formula translates or is too large."""
    with time_bound():
        try:
            formula = parse(text, regions=REGIONS)
        except FormulaError as exc:
            assert str(exc)
            return
        assert isinstance(formula, Formula) and formula.atoms <= set(REGIONS)
        try:
            assert isinstance(translate(formula, budget=FUZZ_BUDGET), BuchiAutomaton)
        except FormulaTooLargeError:
            pass


@given(mutated(FORMULA_SEEDS, FORMULA_ALPHABET))
def test_fuzz_mutated_formulas(text):
    formula_ends_well(text)


@given(st.text(max_size=80))
def test_fuzz_arbitrary_formula_text(text):
    formula_ends_well(text)


TOKENS = [
    "F",
    "G",
    "X",
    "U",
    "R",
    "W",
    "M",
    "!",
    "&",
    "|",
    "->",
    "<->",
    "xor",
    "(",
    ")",
    "true",
    "false",
    "goal",
    "pit",
    "r1",
    "Goal",
    "G0",
    "[]->",
    "{",
    "}",
    ";",
    "*",
]


@given(st.lists(st.sampled_from(TOKENS), max_size=25), st.sampled_from([" ", ""]))
def test_fuzz_token_soup(tokens, separator):
    formula_ends_well(separator.join(tokens))


# ----------------------------------------------------------------- expressions


def _model_expressions() -> list[str]:
    texts = []
    for path in MODELS:
        spec = load_model(path).dynamics
        for key in ("f0", "feedback"):
            texts.extend(spec.text.get(key, ()))
        for column in spec.text.get("f", ()):
            texts.extend(column)
    return texts


EXPRESSION_SEEDS = [text for text, _ in CASES] + _model_expressions()
EXPRESSION_ALPHABET = "x123t+-*/^()., sincoexpqrtlambd_'[]=:;e9"


def test_the_shipped_models_give_expression_seeds():
    assert len(EXPRESSION_SEEDS) > len(CASES)


@given(mutated(EXPRESSION_SEEDS, EXPRESSION_ALPHABET), st.floats(-2, 2), st.floats(-2, 2))
def test_fuzz_mutated_expressions(text, x1, x2):
    """An Expr evaluates (maybe to NaN) and differentiates; anything else is refused."""
    with time_bound():
        try:
            tree = parse_expression(text, n_states=2, where="fuzz")
        except ExpressionError as exc:
            assert str(exc).startswith("fuzz: ")
            return
        assert variables(tree) <= {"t", "x1", "x2"}
        trees = [tree] + [derivative(tree, v) for v in ("x1", "x2", "t")]
        values = compile_vector(trees, n_states=2)(0.5, np.array([x1, x2]))
        assert values.shape == (4,) and values.dtype == float


# ----------------------------------------------------------------- model files

MODEL_TEXTS = [path.read_text(encoding="utf-8") for path in MODELS]
TOML_ALPHABET = '[]{}=,."#\n 0123456789-+.eEinfatrusl_abxyz'


@st.composite
def mutated_model_text(draw: st.DrawFn) -> bytes:
    """A shipped model with line edits (drop, repeat, swap, borrow from another model),
    character edits, or a flipped byte."""
    lines = draw(st.sampled_from(MODEL_TEXTS)).splitlines()
    for _ in range(draw(st.integers(1, 3))):
        edit = draw(st.sampled_from(("drop", "repeat", "swap", "borrow", "chars", "byte")))
        i = draw(st.integers(0, len(lines) - 1))
        if edit == "drop":
            del lines[i]
        elif edit == "repeat":
            lines.insert(i, lines[i])
        elif edit == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif edit == "borrow":
            lines[i] = draw(st.sampled_from(draw(st.sampled_from(MODEL_TEXTS)).splitlines()))
        elif edit == "chars":
            lines[i] = draw(mutated([lines[i] or " "], TOML_ALPHABET, max_edits=2))
        if not lines:
            lines = [""]
    data = bytearray("\n".join(lines).encode())
    if draw(st.booleans()) and data:
        k = draw(st.integers(0, len(data) - 1))
        data[k] ^= 1 << draw(st.integers(0, 7))
    return bytes(data)


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz") / "model.toml"


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(blob=mutated_model_text())
def test_fuzz_mutated_model_files(fuzz_file, blob):
    """load_model ends in a Model or a ModelError; a Model in a Problem (with its robust
    regions) or a ModelError."""
    fuzz_file.write_bytes(blob)
    with time_bound():
        try:
            model = load_model(fuzz_file)
        except ModelError as exc:
            assert str(fuzz_file) in str(exc) and "\n" not in str(exc)
            return
        assert isinstance(model, Model)
        try:
            problem = problem_from_model(model)
            # what 'ltlsyn check' does next: the robust regions and the contracted workspace
            problem.robust_regions()
            problem.contracted_workspace()
        except ModelError as exc:
            assert str(fuzz_file) in str(exc) and "\n" not in str(exc)
            return
        assert isinstance(problem, Problem)


def test_unchanged_models_load():
    for path in MODELS:
        assert isinstance(problem_from_model(load_model(path)), Problem)
