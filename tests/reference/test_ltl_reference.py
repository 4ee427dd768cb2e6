"""The reference evaluator itself, against hand-derived semantics and LTL identities."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.reference.ltl import (
    FALSE,
    TRUE,
    Lasso,
    Ltl,
    all_lassos,
    ap,
    binary,
    evaluate,
    formulas,
    holds,
    lassos,
    to_spot,
    unary,
)

a, b = ap("a"), ap("b")
A, B, AB, NONE = {"a"}, {"b"}, {"a", "b"}, set()


def F(x: Ltl) -> Ltl:
    return unary("F", x)


def G(x: Ltl) -> Ltl:
    return unary("G", x)


def X(x: Ltl) -> Ltl:
    return unary("X", x)


def U(x: Ltl, y: Ltl) -> Ltl:
    return binary("U", x, y)


# Each verdict worked out by hand from the definition on the unrolled word.
HAND_CASES = [
    (TRUE, [], [NONE], True),
    (FALSE, [], [AB], False),
    (a, [A], [NONE], True),
    (a, [NONE], [A], False),
    (F(a), [], [NONE], False),
    (F(a), [NONE, NONE], [A], True),
    (F(a), [NONE], [NONE, A], True),
    (G(a), [A], [A, NONE], False),
    (G(a), [NONE], [A], False),
    (G(a), [A, AB], [A], True),
    (G(F(a)), [NONE], [A, NONE], True),
    (G(F(a)), [A], [NONE], False),
    (F(G(a)), [], [A, NONE], False),
    (F(G(a)), [NONE, NONE], [A], True),
    (U(a, b), [A, A], [B], True),
    (U(a, b), [A, NONE], [B], False),
    (U(a, b), [], [A], False),
    (U(a, b), [B], [NONE], True),
    (binary("W", a, b), [], [A], True),
    (binary("W", a, b), [A], [NONE], False),
    (binary("R", a, b), [], [B], True),
    (binary("R", a, b), [B], [NONE], False),
    (binary("R", a, b), [B, AB], [NONE], True),
    (binary("R", a, b), [AB], [NONE], True),
    (binary("M", a, b), [], [B], False),
    (binary("M", a, b), [B], [AB], True),
    (binary("M", a, b), [A], [AB], False),
    (X(a), [NONE], [A], True),
    (X(a), [A], [NONE], False),
    (X(a), [], [NONE, A], True),
    (X(a), [], [A, NONE], False),
    (X(X(a)), [], [A, NONE], True),
    (binary("->", a, F(b)), [NONE], [NONE], True),
    (binary("->", a, F(b)), [A], [NONE], False),
    (binary("<->", a, b), [AB], [NONE], True),
    (binary("<->", a, b), [A], [NONE], False),
    (G(binary("->", a, F(b))), [A], [NONE, B], True),
    (G(binary("->", a, F(b))), [B], [A, NONE], False),
]


@pytest.mark.parametrize(("formula", "prefix", "cycle", "expected"), HAND_CASES)
def test_hand_derived_cases(formula, prefix, cycle, expected):
    assert evaluate(formula, prefix, cycle) is expected


SMALL_WORDS = list(all_lassos(("a", "b"), max_prefix=2, max_cycle=2))

IDENTITIES = {
    "F a == true U a": (F(a), U(TRUE, a)),
    "G a == !F !a": (G(a), ~F(~a)),
    "a W b == (a U b) | G a": (binary("W", a, b), U(a, b) | G(a)),
    "a R b == !(!a U !b)": (binary("R", a, b), ~U(~a, ~b)),
    "a M b == b U (a & b)": (binary("M", a, b), U(b, a & b)),
    "a U b == b | (a & X(a U b))": (U(a, b), b | (a & X(U(a, b)))),
    "a R b == b & (a | X(a R b))": (binary("R", a, b), b & (a | X(binary("R", a, b)))),
    "G F a == !F G !a": (G(F(a)), ~F(G(~a))),
    "a -> b == !a | b": (binary("->", a, b), ~a | b),
    "a <-> b == (a & b) | (!a & !b)": (binary("<->", a, b), (a & b) | (~a & ~b)),
}


def test_small_words_cover_the_shapes():
    assert len(SMALL_WORDS) == (1 + 4 + 16) * (4 + 16)


@pytest.mark.parametrize("name", sorted(IDENTITIES))
def test_identities_on_all_small_words(name):
    left, right = IDENTITIES[name]
    verdicts = [holds(left, w) for w in SMALL_WORDS]
    assert verdicts == [holds(right, w) for w in SMALL_WORDS]
    # An identity that is trivially constant would not test much.
    assert True in verdicts and False in verdicts


def test_non_identities_are_told_apart():
    """Formulas that differ in meaning must differ on some small word."""
    for left, right in [
        (U(a, b), binary("W", a, b)),
        (binary("R", a, b), binary("M", a, b)),
        (F(G(a)), G(F(a))),
        (X(a), a),
    ]:
        assert any(holds(left, w) != holds(right, w) for w in SMALL_WORDS)


def rotations(word: Lasso):
    """Other lasso representations of the same infinite word."""
    p, c = word.prefix, word.cycle
    yield Lasso(p + c, c)
    yield Lasso(p, c + c)
    yield Lasso(p + c[:1], c[1:] + c[:1])


@given(formulas(), lassos())
def test_verdict_does_not_depend_on_the_lasso_representation(formula, word):
    verdict = holds(formula, word)
    assert all(holds(formula, other) == verdict for other in rotations(word))


@given(formulas(), lassos())
def test_negation_flips_the_verdict(formula, word):
    assert holds(~formula, word) is not holds(formula, word)


@given(formulas(), lassos(), st.data())
def test_x_free_formulas_are_stutter_invariant(formula, word, data):
    """Repeating one letter never changes the verdict of an X-free formula."""
    letters = list(word.prefix) + list(word.cycle)
    k = data.draw(st.integers(0, len(letters) - 1), label="letter to repeat")
    p = len(word.prefix)
    if k < p:
        stuttered = Lasso(word.prefix[: k + 1] + word.prefix[k:], word.cycle)
    else:
        j = k - p
        stuttered = Lasso(word.prefix, word.cycle[: j + 1] + word.cycle[j:])
    assert holds(formula, stuttered) == holds(formula, word)


def test_next_is_not_stutter_invariant():
    assert evaluate(X(a), [NONE], [A]) and not evaluate(X(a), [NONE, NONE], [A])


@given(formulas(), formulas(), lassos())
def test_until_release_duality(left, right, word):
    assert holds(U(left, right), word) == holds(~binary("R", ~left, ~right), word)


def test_rendering_to_spot_syntax():
    assert to_spot(G(binary("->", a, F(b)))) == "G(((a) -> (F(b))))"
    assert to_spot(binary("M", ap("r1_in"), ~ap("Odd name"))) == '((r1_in) M (!("Odd name")))'
