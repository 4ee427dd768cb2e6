"""The bounded translation: budgets, the low-effort fallback, and the size limits of the
automaton conversion.

Every automaton produced under a budget is checked against the reference LTL
evaluator (tests/reference/ltl.py) on random lasso words, by our own lasso
acceptance and by Spot's word check on our rebuilt automaton.
"""

from __future__ import annotations

import functools
import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ltlsyn.logic.spot.conversion as adapter
from ltlsyn.exceptions import AutomatonError, FormulaTooLargeError
from ltlsyn.logic.budget import DEFAULT_BUDGET, Effort, TranslationBudget
from ltlsyn.logic.isolation import can_isolate
from ltlsyn.logic.spot.conversion import MAX_GUARD_CUBES, load_hoa
from ltlsyn.logic.spot.decisions import accepts_word
from ltlsyn.logic.spot.parsing import parse_ltl
from ltlsyn.logic.spot.translation import INLINE_NODES, translate, translate_bounded
from tests.reference.ltl import ap, binary, holds, lassos, to_spot, unary

needs_fork = pytest.mark.skipif(not can_isolate(), reason="needs os.fork")


def fairness(n: int):
    """The reference formula of ``(GF p0 -> GF q0) & … & (GF p{n-1} -> GF q{n-1})``."""
    parts = [
        binary("->", unary("G", unary("F", ap(f"p{i}"))), unary("G", unary("F", ap(f"q{i}"))))
        for i in range(n)
    ]
    return functools.reduce(lambda a, b: binary("&", a, b), parts)


def fair_atoms(n: int) -> tuple[str, ...]:
    return tuple(itertools.chain.from_iterable((f"p{i}", f"q{i}") for i in range(n)))


#: 0.5 s is far below the minutes Spot's high effort needs on four fairness conditions
#: and far above the 20 ms of the low-effort translation.
QUICK = TranslationBudget(high_effort_seconds=0.5, fallback_seconds=60)


@functools.cache
def bounded(n: int):
    return translate_bounded(to_spot(fairness(n)), budget=QUICK)


def test_small_formulas_are_translated_in_process_at_high_effort():
    text = "F goal & G !pit"
    assert parse_ltl(text).n_nodes <= INLINE_NODES
    done = translate_bounded(text)
    assert (done.effort, done.isolated) == (Effort.HIGH, False)


@needs_fork
def test_larger_formulas_are_isolated_and_keep_high_effort_when_it_is_quick():
    assert parse_ltl(to_spot(fairness(3))).n_nodes > INLINE_NODES
    done = bounded(3)
    assert (done.effort, done.isolated) == (Effort.HIGH, True)


@needs_fork
def test_a_stalling_translation_falls_back_to_low_effort():
    done = bounded(4)
    assert (done.effort, done.isolated) == (Effort.LOW, True)
    assert "state-acc" in done.automaton.hoa and "Acceptance: 1 Inf(0)" in done.automaton.hoa


@needs_fork
@pytest.mark.parametrize("n", [3, 4])
@settings(max_examples=150)
@given(data=st.data())
def test_budgeted_automata_agree_with_the_reference_evaluator(n, data):
    aut = bounded(n).automaton
    word = data.draw(lassos(fair_atoms(n), max_prefix=2, max_cycle=4))
    expected = holds(fairness(n), word)
    assert aut.accepts_lasso(word.prefix, word.cycle) is expected
    assert accepts_word(aut, word.prefix, word.cycle) is expected


@needs_fork
def test_an_exhausted_budget_is_a_clear_error():
    tight = TranslationBudget(high_effort_seconds=0.05, fallback_seconds=0.05)
    with pytest.raises(FormulaTooLargeError) as info:
        translate(to_spot(fairness(8)), budget=tight)
    message = str(info.value)
    for fragment in (
        "within its budget",
        "0.05 s at high effort",
        "ran out of time",
        "simplify or split",
        "TranslationBudget",
    ):
        assert fragment.lower() in message.lower(), fragment


@needs_fork
def test_an_exhausted_memory_budget_is_a_clear_error():
    small = TranslationBudget(high_effort_seconds=60, fallback_seconds=60, memory_bytes=1 << 24)
    with pytest.raises(FormulaTooLargeError) as info:
        translate(to_spot(fairness(8)), budget=small)
    assert "16 MiB each; it ran out of memory" in str(info.value)


def _pairs(n: int) -> str:
    return " & ".join(f"(a{i} | b{i})" for i in range(n))


def test_guards_with_many_cubes_are_converted_exactly():
    """12 independent pairs: 2**12 = 4096 cubes, the most allowed; semantics by brute force."""
    n = 12
    assert 2**n == MAX_GUARD_CUBES
    aut = translate(_pairs(n))
    (guard,) = {g for g in aut.guards if len(g.cubes) > 1}
    assert len(guard.cubes) == 2**n
    rng = random.Random(0)
    for trial in range(200):
        # bits[i]: which of a_i, b_i are true (1 a, 2 b, 3 both; 0 none, on odd trials)
        bits = [rng.choice((1, 2, 3)) for _ in range(n)]
        if trial % 2:
            bits[rng.randrange(n)] = 0
        label = frozenset(
            name
            for i, b in enumerate(bits)
            for name, on in ((f"a{i}", b & 1), (f"b{i}", b & 2))
            if on
        )
        assert guard.holds(label) is all(b != 0 for b in bits)


def test_a_guard_above_the_cube_limit_is_refused():
    with pytest.raises(FormulaTooLargeError, match=f"more than {MAX_GUARD_CUBES} cubes"):
        translate(_pairs(13))


def test_hoa_with_a_huge_guard_is_refused_as_an_automaton_error():
    n = 13
    names = " ".join(f'"a{i}" "b{i}"' for i in range(n))
    guard = " & ".join(f"({2 * i} | {2 * i + 1})" for i in range(n))
    hoa = (
        f"HOA: v1\nStates: 1\nStart: 0\nAP: {2 * n} {names}\nAcceptance: 1 Inf(0)\n"
        f"properties: state-acc\n--BODY--\nState: 0 {{0}}\n[{guard}] 0\n--END--\n"
    )
    with pytest.raises(AutomatonError, match="cubes in sum-of-products form") as info:
        load_hoa(hoa)
    assert not isinstance(info.value, FormulaTooLargeError)


def test_the_edge_limit(monkeypatch):
    aut = translate("GF a & GF b")
    monkeypatch.setattr(adapter, "MAX_AUTOMATON_EDGES", aut.n_edges - 1)
    with pytest.raises(FormulaTooLargeError) as info:
        translate("GF a & GF b")
    assert f"has {aut.n_edges} edges, more than the limit of {aut.n_edges - 1}" in str(info.value)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("high_effort_seconds", 0),
        ("high_effort_seconds", float("nan")),
        ("fallback_seconds", -1.0),
        ("fallback_seconds", "30"),
        ("memory_bytes", 1000),
        ("memory_bytes", 2.5e9),
        ("memory_bytes", True),
    ],
)
def test_bad_budgets_name_the_field(field, value):
    with pytest.raises(AutomatonError, match=f"TranslationBudget.{field} = "):
        TranslationBudget(**{field: value})


def test_translate_refuses_a_budget_of_another_type():
    with pytest.raises(AutomatonError, match="budget must be a TranslationBudget"):
        translate("F a", budget=2.0)


def test_the_default_budget():
    assert DEFAULT_BUDGET == TranslationBudget()
    assert DEFAULT_BUDGET.high_effort_seconds < DEFAULT_BUDGET.fallback_seconds
