"""The product automaton against a brute-force enumeration by loops (tests/ltlsyn/random_fts)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.lasso import find_lasso
from ltlsyn.planning.product import Product
from ltlsyn.planning.unrealizable import Unrealizable
from tests.ltlsyn.planning.random_fts import brute_product, buchi_automata, fts_systems

A = Guard(cubes=(Cube(pos=frozenset({"a"})),))
NOT_A = Guard(cubes=(Cube(neg=frozenset({"a"})),))
TRUE = Guard(cubes=(Cube(),))


def stay_in_a() -> BuchiAutomaton:
    """G a: one accepting state, one edge guarded by a."""
    return BuchiAutomaton(
        atoms=("a",),
        n_states=1,
        initial=0,
        accepting=frozenset({0}),
        sources=[0],
        targets=[0],
        guards=(A,),
    )


def edges_of(prod: Product) -> set[tuple[tuple[int, int], tuple[int, int]]]:
    pair = list(zip(prod.cells.tolist(), prod.aut_states.tolist(), strict=True))
    return {
        (pair[u], pair[v])
        for u, v in zip(prod.sources.tolist(), prod.targets.tolist(), strict=True)
    }


def initial_of(prod: Product) -> set[tuple[int, int]]:
    return {(int(prod.cells[s]), int(prod.aut_states[s])) for s in prod.initial}


def test_an_edge_reads_the_label_of_the_target_cell():
    # cell 0 is labelled a, cell 1 is not; G a may stay in 0 but never enter 1,
    # even though the step 0 -> 1 LEAVES a cell labelled a.
    fts = FTS.from_edges([{"a"}, set()], [(0, 1), (0, 0), (1, 0)])
    prod = build_product(fts, stay_in_a(), 0, reachable_only=False)
    assert edges_of(prod) == {((0, 0), (0, 0)), ((1, 0), (0, 0))}
    assert initial_of(prod) == {(0, 0)}


def test_initial_states_read_the_label_of_the_initial_cell():
    fts = FTS.from_edges([{"a"}, set()], [(0, 1), (1, 0)])
    assert initial_of(build_product(fts, stay_in_a(), 0)) == {(0, 0)}
    empty = build_product(fts, stay_in_a(), 1)
    assert empty.n_states == 0 and empty.initial.size == 0


def test_automaton_edges_with_the_same_ends_give_one_product_edge():
    aut = BuchiAutomaton(
        atoms=("a",),
        n_states=1,
        initial=0,
        accepting=frozenset({0}),
        sources=[0, 0],
        targets=[0, 0],
        guards=(TRUE, A),
    )
    prod = build_product(FTS.from_edges([{"a"}], [(0, 0)]), aut, 0)
    assert prod.n_edges == 1 and prod.aut_edges.tolist() == [0]


@given(fts_systems(), buchi_automata(), st.data())
def test_full_product_equals_the_brute_force_enumeration(fts, aut, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    brute = brute_product(fts, aut, cell0, np.zeros(fts.n_transitions))
    prod = build_product(fts, aut, cell0, reachable_only=False)
    assert prod.n_states == fts.n_cells * aut.n_states
    assert edges_of(prod) == set(brute.edges)
    assert initial_of(prod) == set(brute.initial)
    # no edge is listed twice unless the FTS itself has parallel transitions
    pairs = set(zip(fts.sources.tolist(), fts.targets.tolist(), strict=True))
    if len(pairs) == fts.n_transitions:
        assert prod.n_edges == len(brute.edges)


@given(fts_systems(), buchi_automata(), st.data())
def test_reachable_product_is_the_brute_force_reachable_part(fts, aut, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    brute = brute_product(fts, aut, cell0, np.zeros(fts.n_transitions))
    reach = brute.reachable()
    prod = build_product(fts, aut, cell0)
    states = set(zip(prod.cells.tolist(), prod.aut_states.tolist(), strict=True))
    assert states == reach and prod.n_states == len(reach)
    assert edges_of(prod) == {(u, v) for u, v in brute.edges if u in reach}
    assert initial_of(prod) == set(brute.initial)
    assert prod.complete
    # every edge is labelled with the FTS transition and automaton edge that make it
    for k, (u, v) in enumerate(zip(prod.sources.tolist(), prod.targets.tolist(), strict=True)):
        e, g = int(prod.transitions[k]), int(prod.aut_edges[k])
        assert (fts.sources[e], fts.targets[e]) == (prod.cells[u], prod.cells[v])
        assert (aut.sources[g], aut.targets[g]) == (prod.aut_states[u], prod.aut_states[v])
    for s in range(prod.n_states):
        assert prod.state(int(prod.cells[s]), int(prod.aut_states[s])) == s
    # the accepting mask and cycle mask against the brute force
    for s in range(prod.n_states):
        pair = (int(prod.cells[s]), int(prod.aut_states[s]))
        assert bool(prod.accepting[s]) == (pair in brute.accepting)
        assert bool(prod.on_cycle()[s]) == brute.on_cycle(pair)


@given(fts_systems(), buchi_automata(), st.data())
def test_early_stop_keeps_a_sound_part_that_still_holds_a_lasso(fts, aut, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    brute = brute_product(fts, aut, cell0, np.zeros(fts.n_transitions))
    part = build_product(fts, aut, cell0, stop_at_lasso=True)
    states = set(zip(part.cells.tolist(), part.aut_states.tolist(), strict=True))
    assert states <= brute.reachable()
    assert edges_of(part) <= set(brute.edges)
    if not part.complete:
        assert brute.has_lasso()
        assert not isinstance(find_lasso(part, mode="fast"), Unrealizable)
        with pytest.raises(ProductError, match="stop_at_lasso"):
            find_lasso(part, mode="optimal")
    else:
        assert edges_of(part) == {(u, v) for u, v in brute.edges if u in brute.reachable()}


def test_early_stop_stops_before_exploring_everything():
    # a long corridor 0 -> 1 -> ... -> 199, each cell with a self-loop, all labelled a
    n = 200
    edges = [(i, i + 1) for i in range(n - 1)] + [(i, i) for i in range(n)]
    fts = FTS.from_edges([{"a"}] * n, edges)
    part = build_product(fts, stay_in_a(), 0, stop_at_lasso=True)
    assert not part.complete and part.n_states < n
    assert build_product(fts, stay_in_a(), 0).n_states == n


def test_graph_merges_parallel_edges_for_strong_components():
    fts = FTS.from_edges([set(), set(), set()], [(0, 1), (0, 1), (1, 0), (1, 2), (1, 2)])
    aut = BuchiAutomaton(
        atoms=(),
        n_states=1,
        initial=0,
        accepting=frozenset({0}),
        sources=[0],
        targets=[0],
        guards=(TRUE,),
    )
    prod = build_product(fts, aut, 0)
    assert prod.parallel_edges and prod.n_edges == 5
    assert prod.graph().nnz == 3
    assert prod.on_cycle().tolist() == [True, True, False]


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("fts", "aut", 0), {}, "expected an FTS and a BuchiAutomaton"),
        ((None, None, 5), {}, "expected an FTS"),
        ((True,), {}, "cell0 must be a cell index"),
        (("x",), {}, "cell0 must be a cell index"),
        ((7,), {}, r"not a cell of the FTS \(0\.\.1\)"),
        ((-1,), {}, "not a cell"),
        ((0,), {"reachable_only": False, "stop_at_lasso": True}, "needs reachable_only"),
    ],
)
def test_bad_arguments_are_named(args, kwargs, match):
    fts = FTS.from_edges([{"a"}, set()], [(0, 1)])
    if len(args) == 1:
        args = (fts, stay_in_a(), args[0])
    with pytest.raises(ProductError, match=match):
        build_product(*args, **kwargs)


def test_malformed_product_arrays_are_rejected():
    fts = FTS.from_edges([{"a"}], [(0, 0)])
    good = build_product(fts, stay_in_a(), 0)
    fields = {
        name: getattr(good, name)
        for name in (
            "cells",
            "aut_states",
            "indptr",
            "targets",
            "transitions",
            "aut_edges",
            "initial",
            "initial_aut_edges",
        )
    }
    with pytest.raises(ProductError, match="targets must lie in"):
        Product(fts=fts, aut=stay_in_a(), cell0=0, **{**fields, "targets": [3]})
    with pytest.raises(ProductError, match="indptr"):
        Product(fts=fts, aut=stay_in_a(), cell0=0, **{**fields, "indptr": [0, 2]})
