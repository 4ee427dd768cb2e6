"""BuchiAutomaton: guard evaluation (cached per label), lasso acceptance, validation, DOT."""

from __future__ import annotations

import itertools
import re
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given

from ltlsyn.exceptions import AutomatonError
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard, automaton_to_dot, label_of
from ltlsyn.logic.spot.decisions import accepts_word
from ltlsyn.logic.spot.translation import translate
from tests.reference.ltl import all_lassos, ap, binary, formulas, holds, to_spot, unary

A = Guard(cubes=(Cube(pos=frozenset({"a"})),))
NOT_A = Guard(cubes=(Cube(neg=frozenset({"a"})),))
TRUE = Guard(cubes=(Cube(),))


def gf_a() -> BuchiAutomaton:
    """G F a, by hand: state 1 (accepting) is entered on every a."""
    return BuchiAutomaton(
        atoms=("a",),
        n_states=2,
        initial=0,
        accepting=frozenset({1}),
        sources=[0, 0, 1, 1],
        targets=[0, 1, 0, 1],
        guards=(NOT_A, A, NOT_A, A),
    )


def a_until_b() -> BuchiAutomaton:
    """a U b, by hand."""
    b = Guard(cubes=(Cube(pos=frozenset({"b"})),))
    a_not_b = Guard(cubes=(Cube(pos=frozenset({"a"}), neg=frozenset({"b"})),))
    return BuchiAutomaton(
        atoms=("a", "b"),
        n_states=2,
        initial=0,
        accepting=frozenset({1}),
        sources=[0, 0, 1],
        targets=[0, 1, 1],
        guards=(a_not_b, b, TRUE),
    )


SMALL_WORDS = list(all_lassos(("a", "b"), max_prefix=2, max_cycle=2))


@pytest.mark.parametrize(
    ("make", "formula"),
    [(gf_a, unary("G", unary("F", ap("a")))), (a_until_b, binary("U", ap("a"), ap("b")))],
)
def test_accepts_lasso_matches_the_reference_on_all_small_words(make, formula):
    aut = make()
    verdicts = [aut.accepts_lasso(w.prefix, w.cycle) for w in SMALL_WORDS]
    assert verdicts == [holds(formula, w) for w in SMALL_WORDS]


def labels(atoms):
    return [frozenset(c) for r in range(len(atoms) + 1) for c in itertools.combinations(atoms, r)]


@given(formulas(max_depth=3))
def test_edge_mask_agrees_with_spot_on_every_label(formula):
    """Each guard, read as a propositional formula, is evaluated by Spot on each label."""
    aut = translate(to_spot(formula))
    for label in labels(aut.atoms):
        mask = aut.edge_mask(label)
        assert mask.shape == (aut.n_edges,)
        for k, guard in enumerate(aut.guards):
            assert bool(mask[k]) is accepts_word(str(guard), [label], [set()]), (guard, label)


def test_edge_mask_is_cached_per_label_and_read_only():
    aut = a_until_b()
    first = aut.edge_mask({"a"})
    assert aut.edge_mask(frozenset({"a"})) is first
    assert aut.edge_mask(["a", "zzz"]) is first  # unknown atoms are ignored
    assert first.tolist() == [True, False, True]
    with pytest.raises(ValueError):
        first[0] = False


def test_successors_by_brute_force():
    aut = a_until_b()
    for state, label in itertools.product(range(aut.n_states), labels(aut.atoms)):
        expected = sorted(
            int(t)
            for s, t, g in zip(aut.sources, aut.targets, aut.guards, strict=True)
            if s == state and g.holds(label)
        )
        assert aut.successors(state, label).tolist() == expected


def test_guard_and_cube_text_and_atoms():
    g = Guard(cubes=(Cube(pos=frozenset({"a"}), neg=frozenset({"b"})), Cube(pos=frozenset({"c"}))))
    assert str(g) == "(a & !b) | (c)" and g.atoms == frozenset("abc")
    assert str(Guard(cubes=())) == "false" and str(TRUE) == "true"
    assert accepts_word(str(g), [{"c", "b"}], [set()])
    assert not accepts_word(str(g), [{"b"}], [set()])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"sources": [0], "targets": [0, 1]}, "give one of each per edge"),
        ({"initial": 2}, "initial state 2 not in 0..1"),
        ({"targets": [0, 5, 0, 1]}, "edge names a state outside"),
        ({"accepting": frozenset({3})}, "accepting state is outside"),
        ({"atoms": ()}, "guards mention \\['a'\\]"),
        ({"n_states": 0}, "not in 0..-1"),
    ],
)
def test_malformed_automata_are_rejected(kwargs, message):
    fields = {
        "atoms": ("a",),
        "n_states": 2,
        "initial": 0,
        "accepting": frozenset({1}),
        "sources": [0, 0, 1, 1],
        "targets": [0, 1, 0, 1],
        "guards": (NOT_A, A, NOT_A, A),
    }
    fields.update(kwargs)
    with pytest.raises(AutomatonError, match=message):
        BuchiAutomaton(**fields)


def test_contradictory_cube_is_rejected():
    with pytest.raises(AutomatonError, match="both true and false"):
        Cube(pos=frozenset({"a"}), neg=frozenset({"a"}))


def test_edges_are_read_only_arrays():
    aut = gf_a()
    assert aut.sources.dtype == np.int64 and not aut.sources.flags.writeable
    assert aut.accepting_mask.tolist() == [False, True]


@pytest.mark.parametrize(
    ("prefix", "cycle", "message"),
    [([], [], "must not be empty"), (["a"], [{"a"}], "is the string 'a'"), ([], [5], "is int")],
)
def test_accepts_lasso_rejects_bad_words(prefix, cycle, message):
    with pytest.raises(AutomatonError, match=message):
        gf_a().accepts_lasso(prefix, cycle)


def test_label_of():
    assert label_of(("a", "b", "a")) == frozenset({"a", "b"})
    assert label_of(set()) == frozenset()


def dot_edges(dot: str) -> list[str]:
    return [line for line in dot.splitlines() if re.match(r"\s*\d+ -> \d+", line)]


def test_dot_text_shows_states_edges_and_acceptance():
    aut = translate("F r2 & (!r2 U r1) & G !r3")
    dot = automaton_to_dot(aut)
    assert len(dot_edges(dot)) == aut.n_edges
    assert dot.count("doublecircle") == len(aut.accepting)
    assert f"init -> {aut.initial};" in dot
    for src, dst, guard in zip(aut.sources, aut.targets, aut.guards, strict=True):
        assert f'{src} -> {dst} [label="{guard}"];' in dot


needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' not installed")


@needs_dot
@pytest.mark.parametrize(
    "aut",
    [
        translate("F r2 & (!r2 U r1) & G !r3"),
        translate("false"),
        BuchiAutomaton(
            atoms=('say "hi"',),
            n_states=1,
            initial=0,
            accepting=frozenset({0}),
            sources=[0],
            targets=[0],
            guards=(Guard(cubes=(Cube(pos=frozenset({'say "hi"'})),)),),
            formula='G "say \\"hi\\"" \\ odd',
        ),
    ],
    ids=["paper-like", "false", "quotes-and-backslash"],
)
def test_dot_renders_with_graphviz(aut):
    run = subprocess.run(
        ["dot", "-Tsvg"],
        input=automaton_to_dot(aut),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.count('class="edge"') == aut.n_edges + 1  # + the initial arrow
    assert run.stdout.count('class="node"') == aut.n_states + 1  # + the initial point


@given(formulas())
def test_language_is_empty_exactly_when_spot_says_the_formula_is_false(f):
    from ltlsyn.logic.spot.decisions import are_equivalent

    text = to_spot(f)
    assert translate(text).language_is_empty() == are_equivalent(text, "false")


@pytest.mark.parametrize("text", ["false", "G a & F !a", "a & !a", "F G a & G F !a"])
def test_unsatisfiable_formulas_have_empty_language(text):
    assert translate(text).language_is_empty()
