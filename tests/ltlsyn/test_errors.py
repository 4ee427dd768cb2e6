"""Bad input, clear errors (issue 7): every case of the issue's list, asserting on messages.

Formulas (syntax, ``X``, unknown atoms, atoms that differ only in case, empty,
``true``/``false``, size limits), model data (dimension mismatches, NaN/inf,
balls with negative radius, empty or unbounded polytopes), the exception
hierarchy, and the resource limits (partition, product).  The bounded Spot
translation is tested in ``test_budget.py`` and ``test_isolation.py``; the
CLI's view of the same errors in ``test_cli_errors.py``; hostile input, the
source guard and fuzzing in ``test_fuzz.py``.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest

import abstraction.exceptions as aexc
import ltlsyn.exceptions as lexc
from abstraction.dynamics.systems import single_integrator
from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import Ball, contract
from ltlsyn.exceptions import (
    FormulaError,
    FormulaSyntaxError,
    FormulaTooLargeError,
    ModelError,
    ResourceLimitError,
    UnknownAtomError,
    UnsupportedOperatorError,
)
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model, model_from_dict
from ltlsyn.logic.formula import parse
from ltlsyn.logic.spot.parsing import MAX_FORMULA_ATOMS, MAX_FORMULA_CHARS, MAX_FORMULA_NODES
from ltlsyn.problem import Problem
from tests.paths import REPO

REGIONS = ("goal", "pit")

#: A small valid model (single integrator, reach-avoid); tests change one thing each.
TINY = {
    "name": "tiny",
    "spec": {"formula": "F goal & G !pit", "epsilon": 0.1},
    "workspace": {"box": [[0, 4], [0, 4]]},
    "regions": {
        "goal": {"box": [[3, 4], [3, 4]]},
        "pit": {"box": [[1.5, 2.5], [0, 2.5]]},
    },
    "dynamics": {"kind": "single_integrator", "u_max": 1.0},
    "initial": {"state": [0.5, 0.5]},
    "abstraction": {"max_cell_size": 1.0},
    "simulation": {"horizon": 20.0, "laps": 1},
}


def changed(path: tuple[str, ...], value: object, base: dict = TINY) -> dict:
    """A deep copy of ``base`` with the entry at ``path`` set (or removed, for ``...``)."""
    data = copy.deepcopy(base)
    node = data
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if value is ...:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


def model_error(data: dict) -> str:
    """The message of the ModelError that loading ``data`` as ``m.toml`` gives."""
    with pytest.raises(ModelError) as info:
        problem_from_model(model_from_dict(data, file="m.toml"))
    message = str(info.value)
    assert message.startswith("m.toml: ") and "\n" not in message, message
    return message


def test_the_tiny_model_is_valid():
    problem = problem_from_model(model_from_dict(copy.deepcopy(TINY), file="m.toml"))
    assert problem.robust.text == "Fgoal_in & G!pit_near"


# ------------------------------------------------------------------------ hierarchy

BUILTIN_OF = {
    "FormulaError": ValueError,
    "FormulaTypeError": TypeError,
    "AutomatonError": ValueError,
    "ModelError": ValueError,
    "ExpressionError": ValueError,
    "SimulationError": RuntimeError,
    "TriggerError": ValueError,
    "ProductError": ValueError,
    "PlanError": ValueError,
    "ResourceLimitError": RuntimeError,
    "OutputError": OSError,
    "GeometryError": ValueError,
    "DynamicsError": ValueError,
    "LawError": ValueError,
    "PartitionLimitError": RuntimeError,
}


def _classes(module, base):
    names = [n for n in module.__all__ if isinstance(getattr(module, n), type)]
    return [(n, getattr(module, n), base) for n in names]


@pytest.mark.parametrize(
    ("name", "cls", "base"),
    _classes(lexc, lexc.LtlsynError) + _classes(aexc, aexc.AbstractionError),
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_each_package_has_one_hierarchy_with_builtin_bases(name, cls, base):
    assert issubclass(cls, base)
    other = aexc.AbstractionError if base is lexc.LtlsynError else lexc.LtlsynError
    assert not issubclass(cls, other)
    for ancestor, builtin in BUILTIN_OF.items():
        if ancestor in {c.__name__ for c in cls.__mro__}:
            assert issubclass(cls, builtin), (name, ancestor, builtin)


# ------------------------------------------------------------------------- formulas


@pytest.mark.parametrize(
    ("text", "error", "fragments"),
    [
        ("F goal &", FormulaSyntaxError, ["syntax error in formula 'F goal &'", "at the end"]),
        ("F (goal", FormulaSyntaxError, ["missing closing parenthesis", "position 2"]),
        ("F goal ) ", FormulaSyntaxError, ["position 7", "')'"]),
        ("G (goal -> X pit)", UnsupportedOperatorError, ["next operator X", "continuous time"]),
        ("F[1..3] goal", UnsupportedOperatorError, ["next operator X", "bounded operators"]),
        ("{goal;pit}[]-> goal", UnsupportedOperatorError, ["PSL/SERE", "plain LTL"]),
        ("F gaol", UnknownAtomError, ["'gaol'", "known regions: goal, pit", "did you mean"]),
        ("F Pit", UnknownAtomError, ["'Pit' differs only in case from region 'pit'"]),
        ("F Goal", UnknownAtomError, ["'Goal'", "differs only in case from region 'goal'"]),
        ("F GOAL & G !pit", UnknownAtomError, ["'GOAL'", "region 'goal'", "'G OAL'"]),
        ("", FormulaSyntaxError, ["the formula is empty"]),
        ("  \n ", FormulaSyntaxError, ["the formula is empty"]),
    ],
)
def test_formula_errors_name_the_problem(text, error, fragments):
    with pytest.raises(error) as info:
        parse(text, regions=REGIONS)
    for fragment in fragments:
        assert fragment in str(info.value), (fragment, str(info.value))


def test_a_syntax_error_carries_the_offending_position():
    text = "F goal & & G !pit"
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text, regions=REGIONS)
    assert info.value.position == text.index("& &") + 2  # the second '&'


def test_a_region_read_as_next_is_named_as_a_case_error():
    # Spot reads 'Xray' as 'X ray': the user meant region 'xray', not the next operator
    with pytest.raises(UnknownAtomError) as info:
        parse("F Xray", regions=["xray"])
    assert "'Xray' in formula 'F Xray' differs only in case from region 'xray'" in str(info.value)


@pytest.mark.parametrize("word", ["Goal", "GOAL", "PIT"])
def test_case_errors_reach_the_model_file_message(word):
    message = model_error(changed(("spec", "formula"), f"F {word} & G !pit"))
    assert "key 'spec.formula'" in message
    assert f"'{word}'" in message and "differs only in case from region" in message


def test_case_check_never_rejects_a_valid_formula():
    # 'GFa' is G F a (Spot's reading), valid even beside a region called 'gfa'
    assert parse("GFa", regions=["a", "gfa"]).atoms == frozenset({"a"})


@pytest.mark.parametrize(("text", "spot_text"), [("true", "1"), ("false", "0"), ("1", "1")])
def test_constant_formulas_are_valid_models(text, spot_text):
    # trivially satisfied or unrealizable: a result, not an error (the CLI's exit 0 / 3
    # is checked in test_cli_errors.py)
    problem = problem_from_model(model_from_dict(changed(("spec", "formula"), text)))
    assert problem.formula.atoms == frozenset()
    assert problem.robust.text == spot_text


def _nested_until(depth: int) -> str:
    return "goal U (" * depth + "pit" + ")" * depth


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("F goal | " * (MAX_FORMULA_CHARS // 9) + "pit", ["characters", str(MAX_FORMULA_CHARS)]),
        (_nested_until(MAX_FORMULA_NODES // 2), ["syntax-tree nodes", str(MAX_FORMULA_NODES)]),
        (
            " | ".join(f"F a{i}" for i in range(MAX_FORMULA_ATOMS + 1)),
            [f"uses {MAX_FORMULA_ATOMS + 1} atoms", f"limit of {MAX_FORMULA_ATOMS}"],
        ),
        (" & ".join(f"F a{i}" for i in range(240)), ["uses 240 atoms"]),
    ],
    ids=["characters", "nodes", "atoms", "hundreds-of-atoms"],
)
def test_size_limits_fail_before_the_translator_runs(text, fragments, monkeypatch):
    import ltlsyn.logic.spot.translation as adapter

    def no_translation(*args, **kwargs):
        raise AssertionError("the translator ran on a formula above the size limits")

    monkeypatch.setattr(adapter.spot, "translate", no_translation)
    with pytest.raises(FormulaTooLargeError) as info:
        adapter.translate(text)
    for fragment in fragments:
        assert fragment in str(info.value)


def test_just_below_the_limits_is_accepted():
    assert len(parse(" | ".join(f"a{i}" for i in range(MAX_FORMULA_ATOMS))).atoms) == 64
    assert parse(_nested_until(MAX_FORMULA_NODES // 2 - 1)).n_nodes <= MAX_FORMULA_NODES


def test_a_long_formula_in_a_model_names_the_key():
    message = model_error(changed(("spec", "formula"), _nested_until(300)))
    assert "key 'spec.formula'" in message and "syntax-tree nodes" in message


# --------------------------------------------------------------- model data: values


@pytest.mark.parametrize(
    ("path", "value", "fragments"),
    [
        # dimension mismatches: workspace 2-D against regions, dynamics, initial state
        (("regions", "goal"), {"box": [[3, 4], [3, 4], [0, 1]]}, ["dimension 3", "workspace 2"]),
        (("regions", "goal"), {"ball": {"center": [3, 3, 3], "radius": 0.5}}, ["dimension 3"]),
        (
            ("regions", "goal"),
            {"polytope": {"A": [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], "b": [4, 0, 4, 0]}},
            ["key 'regions.goal'", "region has dimension 3, the workspace 2"],
        ),
        (("initial", "state"), [0.5, 0.5, 0.5], ["key 'initial.state'", "has 3 components"]),
        (("initial", "state"), [0.5], ["key 'initial.state'", "has 1 components"]),
        (
            ("dynamics",),
            {
                "kind": "affine",
                "A": [[0, 0, 0], [0, 0, 0], [0, 0, 0]],
                "B": [[1], [1]],
                "u_box": [[-1, 1]],
            },
            ["key 'dynamics.A'", "expected 2 rows, got 3"],
        ),
        (
            ("dynamics",),
            {"kind": "affine", "A": [[0, 0, 0], [0, 0, 0]], "B": [[1], [1]], "u_box": [[-1, 1]]},
            ["key 'dynamics.A[0]'", "expected 2 numbers, got 3"],
        ),
        (
            ("dynamics",),
            {"kind": "affine", "A": [[0, 0], [0, 0]], "B": [[1], [1], [1]], "u_box": [[-1, 1]]},
            ["key 'dynamics.B'", "expected 2 rows, got 3"],
        ),
        (
            ("dynamics",),
            {
                "kind": "affine",
                "A": [[0, 0], [0, 0]],
                "B": [[1], [1]],
                "c": [0, 0, 0],
                "u_box": [[-1, 1]],
            },
            ["key 'dynamics.c'", "expected 2 numbers, got 3"],
        ),
        (
            ("dynamics",),
            {"kind": "affine", "A": [[0, 0], [0, 0]], "B": [[1, 0], [0, 1]], "u_box": [[-1, 1]]},
            ["key 'dynamics.u_box'", "expected 2 rows, got 1"],
        ),
        (
            ("dynamics",),
            {"kind": "input_affine", "f0": ["0", "0", "0"], "f": [["1", "0"]], "feedback": ["0"]},
            ["key 'dynamics.f0'", "expected 2 expressions"],
        ),
        (
            ("dynamics",),
            {"kind": "input_affine", "f0": ["0", "x3"], "f": [["1", "0"]], "feedback": ["0"]},
            ["key 'dynamics.f0[1]'", "state variable x3 does not exist", "x1…x2"],
        ),
        (
            ("dynamics",),
            {"kind": "input_affine", "f0": ["0", "0"], "f": [["1", "0"]], "feedback": ["0", "0"]},
            ["key 'dynamics.feedback'", "expected 1 expressions"],
        ),
        (("dynamics",), {"kind": "unicycle"}, ["key 'initial.state'", "dimension 3 (x, y, θ)"]),
        # NaN and infinity, wherever a number goes
        (("spec", "epsilon"), float("nan"), ["key 'spec.epsilon'", "finite number"]),
        (("spec", "epsilon"), float("inf"), ["key 'spec.epsilon'", "finite number"]),
        (("workspace", "box"), [[0, float("inf")], [0, 4]], ["key 'workspace.box[0][1]'"]),
        (("regions", "goal", "box"), [[3, 4], [float("nan"), 4]], ["'regions.goal.box[1][0]'"]),
        (("initial", "state"), [float("nan"), 0.5], ["key 'initial.state[0]'", "finite"]),
        (("dynamics", "u_max"), float("inf"), ["key 'dynamics.u_max'", "finite"]),
        (("simulation", "horizon"), float("nan"), ["key 'simulation.horizon'", "finite"]),
        (
            ("dynamics",),
            {"kind": "input_affine", "f0": ["1e999", "0"], "f": [["1", "0"]], "feedback": ["0"]},
            ["key 'dynamics.f0[0]'", "too large for a float"],
        ),
        # ε
        (("spec", "epsilon"), 0, ["key 'spec.epsilon'", "expected a positive number"]),
        (("spec", "epsilon"), -0.1, ["key 'spec.epsilon'", "expected a positive number"]),
        (("spec", "epsilon"), 0.6, ["key 'regions.goal'", "radius 0.5", "lower spec.epsilon"]),
        # balls and polytopes
        (("regions", "goal"), {"ball": {"center": [3, 3], "radius": -0.5}}, ["positive number"]),
        (("regions", "goal"), {"ball": {"center": [3, 3], "radius": 0}}, ["'regions.goal.ball"]),
        (
            ("regions", "goal"),
            {"polytope": {"A": [[1, 0], [-1, 0], [0, 1], [0, -1]], "b": [1, -2, 1, 1]}},
            ["key 'regions.goal.polytope'", "no point satisfies"],
        ),
        (
            ("regions", "goal"),
            {"polytope": {"A": [[1, 0], [0, 1]], "b": [4, 4]}},
            ["key 'regions.goal.polytope'", "unbounded"],
        ),
        (
            ("workspace",),
            {"polytope": {"A": [[1, 0], [-1, 0]], "b": [4, 0]}},
            ["key 'workspace.polytope'", "unbounded"],
        ),
        (
            ("regions", "goal"),
            {"polytope": {"A": [[1, 0], [-1, 0], [0, 1]], "b": [4, 0]}},
            ["key 'regions.goal.polytope.b'", "expected 3 numbers, got 2"],
        ),
        (("regions", "goal"), {"box": [[3, 4], [4, 3]]}, ["'regions.goal.box[1]'", "is empty"]),
        # names
        (("regions", "goal_in"), {"box": [[0, 1], [3, 4]]}, ["key 'regions'", "collides"]),
    ],
)
def test_bad_model_values_are_named_with_their_key(path, value, fragments):
    message = model_error(changed(path, value))
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_not_toml_names_the_line_and_column(tmp_path):
    lines = (REPO / "models/reach_avoid_affine.toml").read_text().splitlines()
    number = next(i for i, line in enumerate(lines) if line.startswith("epsilon"))
    lines[number] = "epsilon = = 0.1"
    path = tmp_path / "broken.toml"
    path.write_text("\n".join(lines))
    with pytest.raises(ModelError) as info:
        load_model(path)
    message = str(info.value)
    assert message.startswith(f"{path}: not valid TOML: ")
    assert f"(at line {number + 1}, column {len('epsilon = ') + 1})" in message


def test_nan_in_toml_text_is_rejected(tmp_path):
    text = (REPO / "models/reach_avoid_affine.toml").read_text()
    assert "A = [[-0.05, 0.1]" in text
    path = tmp_path / "nan.toml"
    path.write_text(text.replace("A = [[-0.05, 0.1]", "A = [[nan, 0.1]"))
    with pytest.raises(ModelError) as info:
        load_model(path)
    assert f"{path}: key 'dynamics.A[0][0]': expected a finite number, got nan" in str(info.value)


# ------------------------------------------------------- the same, through objects

WORKSPACE = box([[0, 4], [0, 4]])


def _problem(**changes):
    fields = {
        "name": "objects",
        "formula": parse("F goal & G !pit", regions=REGIONS),
        "eps": 0.1,
        "workspace": WORKSPACE,
        "regions": {"goal": box([[3, 4], [3, 4]]), "pit": box([[1.5, 2.5], [0, 2.5]])},
        "dyn": single_integrator(2, 1.0),
        "x0": [0.5, 0.5],
    }
    fields.update(changes)
    return Problem(**fields)


@pytest.mark.parametrize(
    ("changes", "fragments"),
    [
        ({"x0": [0.5, 0.5, 0.5]}, ["initial.state", "must be 2 finite numbers"]),
        ({"x0": [np.nan, 0.5]}, ["initial.state", "finite"]),
        ({"eps": float("inf")}, ["spec.epsilon", "must be a number > 0"]),
        ({"eps": -1.0}, ["spec.epsilon"]),
        (
            {"regions": {"goal": box([[3, 4], [3, 4], [0, 1]]), "pit": box([[1, 2], [1, 2]])}},
            ["regions.goal", "region has dimension 3, the workspace 2"],
        ),
        ({"regions": {"goal": box([[3, 4], [3, 4]])}}, ["spec.formula", "['pit'] name no region"]),
    ],
)
def test_problem_objects_check_dimensions_and_values(changes, fragments):
    with pytest.raises(ModelError) as info:
        _problem(**changes)
    for fragment in fragments:
        assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("build", "error", "fragments"),
    [
        (lambda: Ball(center=[0, 0], radius=-1), aexc.EmptyRegionError, ["radius -1", "> 0"]),
        (lambda: Ball(center=[0, np.nan], radius=1), aexc.GeometryError, ["center", "finite"]),
        (lambda: Ball(center=[0, 0], radius=np.inf), aexc.GeometryError, ["radius is inf"]),
        (
            lambda: Polytope(A=[[1, 0], [-1, 0], [0, 1], [0, -1]], b=[-1, -1, 1, 1]),
            aexc.EmptyRegionError,
            ["no point satisfies all inequalities"],
        ),
        (
            lambda: Polytope(A=[[1, 0], [-1, 0]], b=[1, 1]),
            aexc.UnboundedRegionError,
            ["unbounded", "add constraints"],
        ),
        (
            lambda: Polytope(A=[[1, 0], [-1, 0], [0, 1], [0, -1]], b=[1, 1, 1]),
            aexc.DimensionError,
            ["b has shape (3,) but A has 4 rows"],
        ),
        (
            lambda: Polytope(A=[[1, 0], [-1, 0], [0, 1], [0, -1]], b=[1, 1, 1, np.inf]),
            aexc.GeometryError,
            ["b holds a non-finite value", "index [3]"],
        ),
        (lambda: box([[0, 1], [1, 0]]), aexc.EmptyRegionError, ["bounds[1]", "lo < hi"]),
        (
            lambda: contract(box([[0, 1], [0, 1]]), 0.6),
            aexc.EmptyRegionError,
            ["empty after ε-contraction", "Chebyshev radius is 0.5"],
        ),
        (
            lambda: WORKSPACE.contains(np.zeros(3)),
            aexc.DimensionError,
            ["x has shape (3,)", "2-dimensional"],
        ),
        (lambda: single_integrator(2, -1.0), aexc.DynamicsError, ["u_max=-1.0"]),
    ],
)
def test_geometry_and_dynamics_objects_name_the_problem(build, error, fragments):
    with pytest.raises(error) as info:
        build()
    for fragment in fragments:
        assert fragment in str(info.value)


# ------------------------------------------------------------------------ resources


@pytest.fixture(scope="module")
def tiny_problem():
    return problem_from_model(model_from_dict(copy.deepcopy(TINY), file="m.toml"))


def test_partition_limit_names_the_parameters(tiny_problem):
    from ltlsyn.pipeline import abstract

    small = replace(tiny_problem, abstraction=replace(tiny_problem.abstraction, max_cells=5))
    with pytest.raises(ModelError) as info:
        abstract(small)
    assert "more than max_cells=5" in str(info.value)
    assert "raise max_cells or increase max_cell_size" in str(info.value)
    assert info.value.key == "abstraction.max_cells"


def test_product_limit_names_the_parameter(tiny_problem):
    from ltlsyn.pipeline import abstract, robust_automaton
    from ltlsyn.planning.stage import plan_problem

    fts = abstract(tiny_problem).fts
    aut = robust_automaton(tiny_problem)
    space = fts.n_cells * aut.n_states
    limited = replace(tiny_problem, limits=replace(tiny_problem.limits, max_product_states=10))
    with pytest.raises(ResourceLimitError) as info:
        plan_problem(limited, fts, aut)
    assert f"{fts.n_cells} cells × {aut.n_states} automaton states = {space}" in str(info.value)
    assert "limits.max_product_states = 10" in str(info.value)
    # at the limit itself it plans
    exact = replace(tiny_problem, limits=replace(tiny_problem.limits, max_product_states=space))
    assert plan_problem(exact, fts, aut).product.n_states <= space


def test_unknown_keys_suggest_the_closest_known_key():
    for path, suggestion in [
        (("abstraction", "max_cell"), "max_cells"),
        (("limits", "max_product_state"), "max_product_states"),
        (("spec", "epsillon"), "epsilon"),
    ]:
        message = model_error(changed(path, 1))
        assert f"did you mean '{suggestion}'" in message and ".".join(path) in message


def test_an_unprintable_key_stays_on_one_line():
    # TOML quoted keys may hold any character: "a\nb" = 1
    message = model_error(changed(("spec", "a\nb"), 1))
    assert "key 'spec.a\\nb': unknown key" in message


def test_all_errors_here_are_formula_or_model_errors():
    # the formula layer's errors surface in models as ModelError naming 'spec.formula'
    message = model_error(changed(("spec", "formula"), "G (goal -> X pit)"))
    assert "key 'spec.formula'" in message and "next operator X" in message
    assert issubclass(UnsupportedOperatorError, FormulaError)
