"""The Spot adapter: translation cross-checked against the reference evaluator, HOA
round trip, word acceptance, intersection, and Spot's errors turned into ours."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlsyn.exceptions import (
    AutomatonError,
    FormulaError,
    FormulaTypeError,
    UnsupportedOperatorError,
)
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from ltlsyn.logic.spot.conversion import load_hoa
from ltlsyn.logic.spot.decisions import (
    accepts_word,
    are_equivalent,
    hoa_intersects,
    is_stutter_invariant,
)
from ltlsyn.logic.spot.parsing import parse_ltl, substitute_literals
from ltlsyn.logic.spot.translation import translate
from tests.reference.ltl import all_lassos, formulas, holds, lassos, to_spot

SMALL_WORDS = list(all_lassos(("a", "b"), max_prefix=1, max_cycle=2))


# Several words per formula: a wrong guard often shows on few words only.
WORDS = st.lists(lassos(), min_size=1, max_size=8)


@given(formulas(), WORDS)
def test_translation_agrees_with_the_reference_evaluator(formula, words):
    """Spot's verdict on OUR automaton, our own lasso search and the direct
    evaluation from the semantics agree, word by word."""
    aut = translate(to_spot(formula))
    for word in words:
        expected = holds(formula, word)
        assert accepts_word(aut, word.prefix, word.cycle) is expected, word
        assert aut.accepts_lasso(word.prefix, word.cycle) is expected, word


@given(formulas(), WORDS)
def test_word_acceptance_of_formula_text_agrees_with_the_reference(formula, words):
    text = to_spot(formula)
    for word in words:
        assert accepts_word(text, word.prefix, word.cycle) is holds(formula, word), word


@given(formulas())
def test_random_x_free_formulas_are_stutter_invariant(formula):
    assert is_stutter_invariant(to_spot(formula))


@pytest.mark.parametrize(
    ("text", "expected"),
    [("X a", False), ("a U X b", False), ("F(a & X !a)", True), ("G(a -> F b)", True)],
)
def test_stutter_invariance_with_next(text, expected):
    assert is_stutter_invariant(text) is expected


@given(formulas(max_depth=3))
def test_automaton_is_state_based_buchi_with_guards_over_its_atoms(formula):
    text = to_spot(formula)
    aut = translate(text)
    assert "state-acc" in aut.hoa and "Acceptance: 1 Inf(0)" in aut.hoa
    assert aut.formula == parse_ltl(text).text
    assert set().union(*(g.atoms for g in aut.guards)) <= set(aut.atoms)
    # Our guards rebuilt in Spot have the language Spot gives the formula.
    assert are_equivalent(aut, text)


@given(formulas(max_depth=3))
def test_hoa_round_trip_keeps_the_language(formula):
    aut = translate(to_spot(formula))
    back = load_hoa(aut.hoa)
    assert (back.n_states, back.n_edges, back.accepting) == (
        aut.n_states,
        aut.n_edges,
        aut.accepting,
    )
    assert are_equivalent(back, aut)
    assert are_equivalent(back, to_spot(formula))


def test_equivalence_tells_different_languages_apart():
    assert not are_equivalent("a U b", "a W b")
    assert not are_equivalent(translate("G F a"), translate("F G a"))


GENERALIZED_HOA = """HOA: v1
States: 1
Start: 0
AP: 2 "a" "b"
Acceptance: 2 Inf(0) & Inf(1)
--BODY--
State: 0
[0&!1] 0 {0}
[!0&1] 0 {1}
[!0&!1] 0
--END--
"""

ALL_ACCEPTING_HOA = """HOA: v1
States: 2
Start: 0
AP: 1 "a"
Acceptance: 0 t
--BODY--
State: 0
[0] 0
[!0] 1
State: 1
[!0] 1
--END--
"""


def test_other_acceptance_conditions_are_converted_to_state_based_buchi():
    gen = load_hoa(GENERALIZED_HOA)  # infinitely often a, infinitely often b, never both
    assert are_equivalent(gen, "G !(a & b) & G F a & G F b")
    assert gen.accepts_lasso([], [{"a"}, {"b"}]) and not gen.accepts_lasso([], [{"a"}])
    everything = load_hoa(ALL_ACCEPTING_HOA)
    assert everything.accepting == frozenset(range(everything.n_states))
    assert are_equivalent(everything, "a W G !a")


ALTERNATING_HOA = """HOA: v1
States: 2
Start: 0&1
AP: 1 "a"
Acceptance: 1 Inf(0)
--BODY--
State: 0 {0}
[0] 0
State: 1 {0}
[t] 1
--END--
"""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "not HOA text"),
        ("echo pwned |", "not HOA text"),  # spot.automaton would run this as a command
        ("/etc/passwd", "not HOA text"),
        ("HOA: v1\nStates: x\n--BODY--\n", "Spot failed while parsing HOA text"),
        (ALTERNATING_HOA, "universal"),
        (GENERALIZED_HOA + ALL_ACCEPTING_HOA, "more than one automaton"),
    ],
)
def test_bad_hoa_text_gives_our_error(text, message):
    with pytest.raises(AutomatonError, match=message):
        load_hoa(text)


def test_non_string_hoa_is_rejected():
    with pytest.raises(AutomatonError, match="must be a string"):
        load_hoa(b"HOA: v1")


@given(st.text(alphabet='HOA:v1 \nStatesAP"ab[]!&|{}0123--BODYEND', max_size=60))
def test_random_hoa_text_never_lets_a_spot_exception_escape(text):
    try:
        load_hoa("HOA: v1\n" + text)
    except AutomatonError:
        pass


@given(st.text(alphabet='abFGUXRWM!&|()<->{};[]*"01 ', max_size=30))
def test_random_formula_text_never_lets_a_spot_exception_escape(text):
    try:
        parse_ltl(text)
    except FormulaError:
        pass


@given(formulas(("a", "b"), max_depth=3), formulas(("a", "b"), max_depth=3))
def test_hoa_intersects_agrees_with_brute_force_over_small_words(left, right):
    check = hoa_intersects(translate(to_spot(left)).hoa, translate(to_spot(right)).hoa)
    common = any(holds(left, w) and holds(right, w) for w in SMALL_WORDS)
    if common:  # a common small word proves the intersection non-empty
        assert check.nonempty
    if not check.nonempty:  # an empty intersection admits no common word at all
        assert not common
    assert check.seconds >= 0.0


def test_hoa_intersects_on_known_cases():
    assert not hoa_intersects(translate("F a").hoa, translate("G !a").hoa).nonempty
    assert hoa_intersects(translate("F a").hoa, translate("F b").hoa).nonempty


def test_accepts_word_on_a_known_case():
    assert accepts_word("F r2 & (!r2 U r1) & G !r3", [{"r1"}, set()], [{"r2"}])
    assert not accepts_word("F r2 & (!r2 U r1) & G !r3", [{"r1", "r3"}], [{"r2"}])
    # Atoms the automaton does not know are ignored.
    assert accepts_word("F a", [], [{"a", "zzz"}])


@pytest.mark.parametrize(
    ("prefix", "cycle", "message"),
    [
        ([], [], "cycle of a lasso word must hold at least one letter"),
        (["a"], [{"a"}], "letter 0 of the prefix is the string 'a'"),
        ([], [{"a"}, 3], "letter 1 of the cycle is int"),
        ([], [{1}], "not an atom name"),
    ],
)
def test_accepts_word_rejects_bad_words(prefix, cycle, message):
    with pytest.raises(AutomatonError, match=message):
        accepts_word("F a", prefix, cycle)


@pytest.mark.parametrize("bad", [5, None, b"F a", ["F a"]])
def test_translate_rejects_non_formulas(bad):
    with pytest.raises(FormulaTypeError, match="expected formula text"):
        translate(bad)


def test_translate_rejects_an_automaton_as_formula():
    aut = translate("F a")
    with pytest.raises(FormulaTypeError, match="not BuchiAutomaton"):
        translate(aut)


def test_translate_checks_text_like_parse():
    with pytest.raises(UnsupportedOperatorError, match="continuous time"):
        translate("G (a -> X b)")


@pytest.mark.parametrize(
    ("text", "n_states", "n_edges", "accepting"),
    [("true", 1, 1, {0}), ("false", 1, 0, set())],
)
def test_constant_formulas(text, n_states, n_edges, accepting):
    aut = translate(text)
    assert (aut.n_states, aut.n_edges, set(aut.accepting)) == (n_states, n_edges, accepting)
    assert aut.accepts_lasso([], [set()]) is (text == "true")


def test_our_automaton_built_by_hand_is_checked_by_spot():
    """An automaton of ours (not from Spot): G F a with two states."""
    a = Guard(cubes=(Cube(pos=frozenset({"a"})),))
    not_a = Guard(cubes=(Cube(neg=frozenset({"a"})),))
    aut = BuchiAutomaton(
        atoms=("a",),
        n_states=2,
        initial=0,
        accepting=frozenset({1}),
        sources=[0, 0, 1, 1],
        targets=[0, 1, 0, 1],
        guards=(not_a, a, not_a, a),
    )
    assert are_equivalent(aut, "G F a")
    assert accepts_word(aut, [], [{"a"}, set()]) and not accepts_word(aut, [{"a"}], [set()])


def test_substitute_literals_renames_by_polarity():
    renamed = substitute_literals(
        "G(!a | F b) & (a U !b)", {"a": "A1", "b": "B1"}, {"a": "A0", "b": "B0"}
    )
    assert renamed == parse_ltl("G(!A0 | F B1) & (A1 U !B0)").text


def test_substitute_literals_reports_a_missing_name():
    with pytest.raises(FormulaError, match="no new name for atom 'b'"):
        substitute_literals("a U b", {"a": "a_in"}, {})
