import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlsyn.exceptions import ExpressionError, LtlsynError
from ltlsyn.expressions.evaluation import compile_vector, derivative
from ltlsyn.expressions.parsing import parse_expression, to_text

# (expression text, the same function written directly in Python with math)
CASES = [
    ("-sin(x1) - x2", lambda t, x1, x2: -math.sin(x1) - x2),
    ("x1*x2 + 3", lambda t, x1, x2: x1 * x2 + 3),
    ("2**x1**2", lambda t, x1, x2: 2 ** (x1**2)),
    ("-x1**2", lambda t, x1, x2: -(x1**2)),
    ("x1^3 - x2/4", lambda t, x1, x2: x1**3 - x2 / 4),
    ("exp(-t)*cos(x2)", lambda t, x1, x2: math.exp(-t) * math.cos(x2)),
    (
        "atan2(x2, x1) + sqrt(abs(x1)+1)",
        lambda t, x1, x2: math.atan2(x2, x1) + math.sqrt(abs(x1) + 1),
    ),
    ("max(x1, x2) - min(x1, 0.5)", lambda t, x1, x2: max(x1, x2) - min(x1, 0.5)),
    ("1.5e-1 * pi - e", lambda t, x1, x2: 0.15 * math.pi - math.e),
    (
        "tanh(x1) + cosh(x2) - sinh(t)",
        lambda t, x1, x2: math.tanh(x1) + math.cosh(x2) - math.sinh(t),
    ),
    ("((x1))", lambda t, x1, x2: x1),
    ("- - x2", lambda t, x1, x2: x2),
]


@pytest.mark.parametrize(("text", "ref"), CASES)
def test_evaluation_matches_python(text, ref):
    F = compile_vector([parse_expression(text, n_states=2)], n_states=2)
    rng = np.random.default_rng(0)
    for _ in range(20):
        t, x1, x2 = rng.uniform(-1.5, 1.5, 3)
        assert F(t, np.array([x1, x2]))[0] == pytest.approx(ref(t, x1, x2), rel=1e-12, abs=1e-12)


def test_batch_evaluation_equals_pointwise():
    F = compile_vector([parse_expression(s, n_states=2) for s, _ in CASES], n_states=2)
    X = np.random.default_rng(1).uniform(-1, 1, (7, 2))
    batch = F(0.3, X)
    assert batch.shape == (7, len(CASES))
    for i in range(7):
        np.testing.assert_allclose(batch[i], F(0.3, X[i]), rtol=0, atol=0)


def test_constant_expression_broadcasts_over_batch():
    F = compile_vector([parse_expression("2", n_states=2)], n_states=2)
    assert F(0.0, np.zeros((3, 2))).tolist() == [[2.0], [2.0], [2.0]]


@pytest.mark.parametrize(("text", "ref"), CASES)
def test_derivatives_match_central_differences(text, ref):
    tree = parse_expression(text, n_states=2)
    rng = np.random.default_rng(2)
    h = 1e-6
    for var, idx in (("x1", 1), ("x2", 2), ("t", 0)):
        dF = compile_vector([derivative(tree, var)], n_states=2)
        for _ in range(10):
            p = rng.uniform(-1.2, 1.2, 3)
            lo, hi = p.copy(), p.copy()
            lo[idx] -= h
            hi[idx] += h
            fd = (ref(*hi) - ref(*lo)) / (2 * h)
            if "max" in text or "min" in text or "abs" in text:
                # kinks: skip points within 10 h of a switch (finite differences are wrong there)
                if abs(p[1] - p[2]) < 1e-4 or abs(p[1] - 0.5) < 1e-4 or abs(p[1]) < 1e-4:
                    continue
            got = dF(p[0], p[1:])[0]
            assert got == pytest.approx(fd, rel=1e-5, abs=1e-6), (text, var, p)


HOSTILE = [
    "__import__('os').system('touch {sentinel}')",
    '__import__("os").system("touch {sentinel}")',
    "open('{sentinel}', 'w')",
    "x1.__class__",
    "(lambda: 1)()",
    "[x1 for x1 in range(3)]",
    "eval('1')",
    "exec('1')",
    "globals()",
    "x1; import os",
    "x1 if x1 else x2",
    "sin(x1, key=1)",
    "{{1: 2}}",
    "`x1`",
    "x1 @ x2",
    "x1 < x2",
    "x1 == x2",
    "not x1",
    "x1 and x2",
    "'x1'",
    "b'x1'",
    "x1[0]",
    "sin.__call__(x1)",
    "os",
    "x0",
    "x3",
    "X1",
    "sin",
    "",
    "   ",
    "1 +",
    "((x1)",
    "x1)",
    "sin()",
    "atan2(x1)",
    "2 ** ",
    "#x1",
    "x1 $ 2",
    "\\x1",
    "(" * 100 + "x1" + ")" * 100,
    "-" * 200 + "x1",
    "x1 + " * 600 + "x1",
]


@pytest.mark.parametrize("template", HOSTILE)
def test_hostile_expressions_are_rejected_before_anything_runs(template, tmp_path):
    sentinel = tmp_path / "pwned"
    text = template.format(sentinel=sentinel)
    with pytest.raises(ExpressionError) as info:
        tree = parse_expression(text, n_states=2, where="m.toml: key 'dynamics.f0[0]'")
        compile_vector([tree], n_states=2)(0.0, np.zeros(2))
    assert "m.toml: key 'dynamics.f0[0]'" in str(info.value)
    assert not Path(sentinel).exists()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x3", "x1…x2"),
        ("foo(x1)", "unknown function 'foo'"),
        ("sin", "must be called"),
        ("x1 +", "position 4"),
        ("", "empty"),
        ("atan2(x1)", "takes 2 argument"),
        ("y", "unknown name 'y'"),
        ("x1 . x2", "position 3"),
    ],
)
def test_error_messages_name_the_problem(text, fragment):
    with pytest.raises(ExpressionError, match=None) as info:
        parse_expression(text, n_states=2)
    assert fragment in str(info.value)


@pytest.mark.parametrize("value", [None, [1], {"a": 1}, True, float("nan"), float("inf")])
def test_non_string_values_are_rejected(value):
    with pytest.raises(ExpressionError):
        parse_expression(value, n_states=2)


def test_numbers_are_accepted_as_constants():
    assert compile_vector([parse_expression(3, n_states=1)], n_states=1)(
        0, np.zeros(1)
    ).tolist() == [3.0]


@given(st.text(alphabet="x12t+-*/^() .,sincoexpqrt0123456789e_", max_size=40))
def test_fuzz_random_text_gives_tree_or_our_error(text):
    try:
        tree = parse_expression(text, n_states=2)
    except ExpressionError:
        return
    # a parsed tree prints back to text that parses to the same tree
    assert parse_expression(to_text(tree), n_states=2) == tree


@given(st.text(max_size=60))
def test_fuzz_arbitrary_unicode_never_escapes_our_errors(text):
    try:
        parse_expression(text, n_states=3)
    except LtlsynError:
        pass
