"""``verdict_after`` against the direct LTL evaluator on every small extension of a prefix."""

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlsyn.logic.continuation import Continuation, LetterConstraint
from ltlsyn.logic.spot.decisions import verdict_after
from tests.reference.ltl import evaluate, formulas, letters, to_spot

ATOMS = ("a", "b")
ALPHABET = [frozenset(c) for r in range(3) for c in itertools.combinations(ATOMS, r)]


def extensions(allowed):
    """Every lasso ``p · c^ω`` over the allowed letters, |p| ≤ 2, 1 ≤ |c| ≤ 2."""
    for p in range(3):
        for c in range(1, 3):
            for prefix in itertools.product(allowed, repeat=p):
                for cycle in itertools.product(allowed, repeat=c):
                    yield list(prefix), list(cycle)


def check(formula, prefix, continuation, allowed):
    verdict = verdict_after(to_spot(formula), prefix, continuation)
    results = {evaluate(formula, prefix + p, c) for p, c in extensions(allowed)}
    if verdict is True:
        assert results == {True}
    elif verdict is False:
        assert results == {False}
    else:  # undecided: the small extensions may not show both, but never contradict
        assert verdict is None
    if results == {True, False}:
        assert verdict is None
    return verdict


@settings(max_examples=150, deadline=None)
@given(formulas(ATOMS, max_depth=3), st.lists(letters(ATOMS), min_size=1, max_size=3))
def test_the_prefix_verdict_agrees_with_every_small_extension(formula, prefix):
    check(formula, prefix, Continuation.anything(), ALPHABET)


@settings(max_examples=150, deadline=None)
@given(
    formulas(ATOMS, max_depth=3),
    st.lists(letters(ATOMS), min_size=1, max_size=3),
    st.sampled_from(
        [
            LetterConstraint(true=frozenset({"a"})),
            LetterConstraint(false=frozenset({"a"})),
            LetterConstraint(true=frozenset({"a"}), false=frozenset({"b"})),
        ]
    ),
)
def test_a_settled_continuation_agrees_with_its_small_extensions(formula, prefix, constraint):
    allowed = [w for w in ALPHABET if constraint.allows(w)]
    check(formula, prefix, Continuation.settled(constraint, reason="test"), allowed)


@pytest.mark.parametrize(
    ("formula", "expected"),
    [("G F a & G F b", True), ("F G a", None), ("G !(a & b)", None), ("a & G (a | b)", True)],
)
def test_a_cyclic_continuation_visits_every_position_forever(formula, expected):
    cont = Continuation.cyclic(
        [LetterConstraint(true=frozenset({"a"})), LetterConstraint(true=frozenset({"b"}))],
        reason="test",
    )
    assert verdict_after(formula, [{"a"}], cont) is expected


def test_a_lead_in_is_passed_through_before_the_cycle():
    lead = [LetterConstraint(true=frozenset({"b"}))]
    cycle = [LetterConstraint(true=frozenset({"a"}), false=frozenset({"b"}))]
    anywhere = Continuation.cyclic(cycle, lead=lead, in_cycle=False, reason="test")
    assert verdict_after("F G (a & !b)", [set()], anywhere) is True
    assert verdict_after("F b", [set()], anywhere) is None  # it may already be in the cycle
    started = Continuation.cyclic(cycle, lead=lead, in_cycle=True, reason="test")
    assert verdict_after("G !b", [set()], started) is True
