"""Lasso search: existence against Spot, every lasso checked edge by edge and by the
reference LTL evaluator, optimal costs against Floyd–Warshall, and the reasons for failure."""

from __future__ import annotations

import math
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ltlsyn.planning.lasso as lasso_module
from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError
from ltlsyn.io.export import fts_to_hoa
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from ltlsyn.logic.spot.decisions import accepts_word, hoa_intersects
from ltlsyn.logic.spot.translation import translate
from ltlsyn.options import SEARCH_MODES
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.costs import transition_costs
from ltlsyn.planning.lasso import Lasso, _LayerBounds, find_lasso
from ltlsyn.planning.unrealizable import Unrealizable, UnrealizableReason
from tests.ltlsyn.planning.random_fts import (
    BruteProduct,
    brute_product,
    buchi_automata,
    fts_systems,
    grid_fts,
)
from tests.reference.ltl import evaluate, formulas, to_spot

TRUE = Guard(cubes=(Cube(),))
A = Guard(cubes=(Cube(pos=frozenset({"a"})),))
NOT_A = Guard(cubes=(Cube(neg=frozenset({"a"})),))


def independent_costs(fts: FTS, cost: object) -> list[float]:
    """Transition costs computed here, not by transition_costs."""
    if cost == "distance":
        return [
            math.dist(fts.centres[s], fts.centres[t])
            for s, t in zip(fts.sources.tolist(), fts.targets.tolist(), strict=True)
        ]
    if cost == "steps":
        return [1.0] * fts.n_transitions
    return [float(c) for c in cost]


def lasso_word(lasso: Lasso, fts: FTS, brute: BruteProduct) -> tuple[list, list, float]:
    """Check a lasso against the brute-force product; return its cell word and its price."""
    prod = lasso.prod
    states = [(int(prod.cells[s]), int(prod.aut_states[s])) for s in lasso.states()]
    p = len(lasso.prefix_edges)
    assert states[0] in brute.initial
    assert all((u, v) in brute.edges for u, v in zip(states[:-1], states[1:], strict=True))
    assert len(lasso.cycle_edges) >= 1 and states[-1] == states[p]
    assert states[p] in brute.accepting  # the prefix ends at the accepting state of the cycle
    price = math.fsum(brute.cost[(u, v)] for u, v in zip(states[:-1], states[1:], strict=True))
    cells = [c for c, _ in states[:-1]]
    return [fts.labels[c] for c in cells[:p]], [fts.labels[c] for c in cells[p:]], price


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


@given(fts_systems(), formulas(), st.data())
def test_search_agrees_with_spot_and_each_lasso_satisfies_the_formula(fts, formula, data):
    """Spot decides on its own (FTS as a Kripke-like automaton ∩ formula automaton)."""
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    aut = translate(to_spot(formula))
    spot_says = hoa_intersects(fts_to_hoa(fts, cell0, aut.atoms), aut.hoa).nonempty
    brute = brute_product(fts, aut, cell0, independent_costs(fts, "distance"))
    assert brute.has_lasso() == spot_says
    for mode in SEARCH_MODES:
        prod = build_product(fts, aut, cell0, stop_at_lasso=(mode == "fast"))
        found = find_lasso(prod, mode=mode)
        assert isinstance(found, Lasso) == spot_says, mode
        if isinstance(found, Lasso):
            prefix, cycle, price = lasso_word(found, fts, brute)
            assert close(found.cost, price)
            assert accepts_word(aut, prefix, cycle)
            assert evaluate(formula, prefix, cycle), (to_spot(formula), prefix, cycle)
        else:
            assert isinstance(found, Unrealizable)


def draw_cost(data: st.DataObject, fts: FTS) -> object:
    kind = data.draw(st.sampled_from(["distance", "steps", "array"]))
    if kind != "array":
        return kind
    # integer and fractional costs, zeros included (free moves)
    return data.draw(
        st.lists(
            st.one_of(st.integers(0, 5).map(float), st.floats(0, 5, allow_nan=False)),
            min_size=fts.n_transitions,
            max_size=fts.n_transitions,
        )
    )


AUTOMATA = st.one_of(buchi_automata(), formulas().map(lambda f: translate(to_spot(f))))


@given(fts_systems(), AUTOMATA, st.data())
def test_optimal_cost_is_the_floyd_warshall_minimum(fts, aut, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    cost = draw_cost(data, fts)
    brute = brute_product(fts, aut, cell0, independent_costs(fts, cost))
    expected = brute.optimal_cost()
    for reachable_only in (True, False):
        prod = build_product(fts, aut, cell0, reachable_only=reachable_only)
        best = find_lasso(prod, mode="optimal", cost=cost)
        fast = find_lasso(prod, mode="fast", cost=cost)
        if math.isinf(expected):
            assert isinstance(best, Unrealizable) and isinstance(fast, Unrealizable)
            continue
        _, _, price = lasso_word(best, fts, brute)
        assert close(best.cost, expected) and close(price, expected)
        _, _, fast_price = lasso_word(fast, fts, brute)
        assert fast_price >= expected - 1e-9


def mid_size_instance(seed: int, n_cells: int) -> FTS:
    """A random graph or a grid with random blocks of a, b, c; self-loops; random centres."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        side = max(2, int(np.sqrt(n_cells)))
        blocks = {atom: rng.integers(0, side, size=4) for atom in "abc"}

        def label_of(r: int, c: int) -> frozenset[str]:
            return frozenset(
                atom
                for atom, (r0, r1, c0, c1) in blocks.items()
                if min(r0, r1) <= r <= max(r0, r1) and min(c0, c1) <= c <= max(c0, c1)
            )

        return grid_fts(side, side, label_of)
    edges = {(i, i) for i in range(n_cells)}
    edges |= {tuple(e) for e in rng.integers(0, n_cells, size=(3 * n_cells, 2)).tolist()}
    labels = [
        frozenset(a for a in "abc" if rng.random() < p)
        for p in rng.choice([0.0, 0.25, 0.5], size=n_cells)
    ]
    centres = rng.integers(0, 20, size=(n_cells, 2)).astype(float)
    return FTS.from_edges(labels, sorted(edges), centres=centres)


RECURRENCE = [
    "GF a & GF b & G !c",
    "GF a & GF b",
    "G F (a & F b)",
    "GF a & GF b & GF c",
    "F a & F b & F c",
    "(!b U a) & F b & G !c",
    "F G a | GF (b & c)",
]


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1), st.integers(8, 100), st.sampled_from(RECURRENCE), st.data())
def test_optimal_cost_on_mid_size_instances(seed, n_cells, text, data):
    """Larger instances, with the layer bounds of the branch and bound forced on (few = 0)
    and at their default threshold."""
    fts = mid_size_instance(seed, n_cells)
    aut = translate(text)
    cost = data.draw(st.sampled_from(["distance", "steps"]))
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    brute = brute_product(fts, aut, cell0, independent_costs(fts, cost))
    expected = brute.optimal_cost()
    prod = build_product(fts, aut, cell0)
    for few in (0, lasso_module._FEW_CANDIDATES):
        with mock.patch.object(lasso_module, "_FEW_CANDIDATES", few):
            found = find_lasso(prod, mode="optimal", cost=cost)
        if math.isinf(expected):
            assert isinstance(found, Unrealizable)
        else:
            assert close(found.cost, expected)
            assert close(lasso_word(found, fts, brute)[2], expected)


@settings(max_examples=60)
@given(st.integers(0, 2**32 - 1), st.integers(8, 30), st.sampled_from(RECURRENCE))
def test_layer_bounds_never_exceed_the_cheapest_cycle(seed, n_cells, text):
    """The lower bound behind the pruning, against the brute-force cheapest cycle C(s)."""
    fts = mid_size_instance(seed, n_cells)
    aut = translate(text)
    prod = build_product(fts, aut, 0, reachable_only=False)
    costs = transition_costs(fts, "distance")[prod.transitions]
    brute = brute_product(fts, aut, 0, independent_costs(fts, "distance"))
    index = {s: i for i, s in enumerate(brute.states)}
    n = len(brute.states)
    dist = np.full((n, n), np.inf)
    np.fill_diagonal(dist, 0.0)
    for (u, v), w in brute.cost.items():
        dist[index[u], index[v]] = min(dist[index[u], index[v]], w)
    weight = np.where(np.eye(n, dtype=bool), np.inf, dist)
    for (u, v), w in brute.cost.items():
        if u == v:
            weight[index[u], index[u]] = w
    for k in range(n):
        dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
    layers = _LayerBounds(prod, prod.graph(costs))
    states = np.arange(prod.n_states)
    for q in range(aut.n_states):
        for r in layers.mandatory(q):
            bound = layers.bound(r, states, np.inf)
            for s in states[prod.aut_states == q].tolist():
                i = index[(int(prod.cells[s]), q)]
                cheapest = np.min(weight[i, :] + dist[:, i])
                assert bound[s] <= cheapest + 1e-9


@given(fts_systems(), buchi_automata(), st.data())
def test_unrealizable_reason_matches_the_brute_force(fts, aut, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    brute = brute_product(fts, aut, cell0, [1.0] * fts.n_transitions)
    reach = brute.reachable()
    if automaton_language_empty(aut):
        expected = UnrealizableReason.UNSATISFIABLE
    elif not brute.initial:
        expected = UnrealizableReason.NO_INITIAL_STATE
    elif not reach & brute.accepting:
        expected = UnrealizableReason.NO_REACHABLE_ACCEPTING
    elif not brute.has_lasso():
        expected = UnrealizableReason.ACCEPTING_NOT_ON_CYCLE
    else:
        expected = None
    for mode in SEARCH_MODES:
        for reachable_only in (True, False):
            found = find_lasso(
                build_product(fts, aut, cell0, reachable_only=reachable_only), mode=mode
            )
            if expected is None:
                assert isinstance(found, Lasso)
            else:
                assert isinstance(found, Unrealizable) and found.reason is expected
                if expected is UnrealizableReason.UNSATISFIABLE:
                    assert "check the formula" in found.hint
                else:
                    assert "refine the partition" in found.hint and "ε" in found.hint


def automaton_language_empty(aut: BuchiAutomaton) -> bool:
    """No accepting state reachable and on a cycle, by boolean transitive closure."""
    n = aut.n_states
    adj = np.zeros((n, n), dtype=bool)
    for s, t, g in zip(aut.sources, aut.targets, aut.guards, strict=True):
        adj[s, t] |= bool(g.cubes)
    closure = adj.copy()  # paths of length >= 1
    for _ in range(n):
        closure |= (closure.astype(int) @ adj.astype(int)) > 0
    reachable = closure[aut.initial] | (np.arange(n) == aut.initial)
    return not any(reachable[q] and closure[q, q] for q in aut.accepting)


def one_state(guard: Guard, *, accepting: bool = True) -> BuchiAutomaton:
    return BuchiAutomaton(
        atoms=("a",),
        n_states=1,
        initial=0,
        accepting=frozenset({0} if accepting else ()),
        sources=[0],
        targets=[0],
        guards=(guard,),
    )


def eventually_always_a() -> BuchiAutomaton:
    """F G a: wait in 0, jump to 1 on a, stay in 1 (accepting) while a."""
    return BuchiAutomaton(
        atoms=("a",),
        n_states=2,
        initial=0,
        accepting=frozenset({1}),
        sources=[0, 0, 1],
        targets=[0, 1, 1],
        guards=(TRUE, A, A),
    )


def test_reasons_and_messages_on_hand_made_cases():
    fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 0)])
    none = find_lasso(build_product(fts, one_state(A), 0))
    assert none.reason is UnrealizableReason.NO_INITIAL_STATE
    assert "initial cell 0" in none.message and "start in another cell" in none.hint
    never = find_lasso(build_product(fts, one_state(TRUE, accepting=False), 0))
    assert never.reason is UnrealizableReason.UNSATISFIABLE  # the automaton accepts nothing
    assert "unsatisfiable" in never.message and "check the formula" in never.hint
    # F b: satisfiable, but no cell has b, so the accepting state is never reached
    eventually_b = BuchiAutomaton(
        atoms=("b",),
        n_states=2,
        initial=0,
        accepting=frozenset({1}),
        sources=[0, 0, 1],
        targets=[0, 1, 1],
        guards=(TRUE, Guard(cubes=(Cube(pos=frozenset({"b"})),)), TRUE),
    )
    unreached = find_lasso(build_product(fts, eventually_b, 0))
    assert unreached.reason is UnrealizableReason.NO_REACHABLE_ACCEPTING
    # a in cell 1 is reachable, but cell 1 can only be left: G a has no cycle
    dead_end = FTS.from_edges([{"a"}, {"a"}, set()], [(0, 1), (1, 2)])
    stuck = find_lasso(build_product(dead_end, one_state(A), 0))
    assert stuck.reason is UnrealizableReason.ACCEPTING_NOT_ON_CYCLE
    assert "2 accepting product states are reachable" in stuck.message
    missing = find_lasso(build_product(FTS.from_edges([set()], [(0, 0)]), one_state(A), 0))
    assert "atoms true in no cell: ['a']" in missing.message
    assert str(missing).startswith("unrealizable on this abstraction")


def test_a_free_stay_makes_the_cycle_cost_zero_and_a_priced_stay_costs():
    fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 1)], centres=[[0, 0], [3, 4]])
    prod = build_product(fts, eventually_always_a(), 0)
    free = find_lasso(prod, mode="optimal")
    assert (free.prefix_cost, free.cycle_cost) == (5.0, 0.0)
    priced = find_lasso(
        prod, mode="optimal", cost=transition_costs(fts, "distance", self_loop_cost=0.25)
    )
    assert (priced.prefix_cost, priced.cycle_cost) == (5.0, 0.25)


def test_optimal_prefers_the_cheaper_detour_that_fast_does_not_take():
    # 0 -> 3 directly is one expensive step (10); 0 -> 1 -> 2 -> 3 is three cheap ones (3)
    fts = FTS.from_edges(
        [set(), set(), set(), {"a"}],
        [(0, 3), (0, 1), (1, 2), (2, 3), (3, 3)],
        centres=[[0, 0], [1, 0], [2, 0], [3, 0]],
    )
    costs = [10.0, 1.0, 1.0, 1.0, 0.0]
    prod = build_product(fts, eventually_always_a(), 0)
    fast = find_lasso(prod, mode="fast", cost=costs)
    best = find_lasso(prod, mode="optimal", cost=costs)
    assert len(fast.prefix_edges) == 1 and fast.cost == 10.0
    assert best.cost == 3.0 and len(best.prefix_edges) == 3


@pytest.mark.parametrize(
    ("cost", "match"),
    [
        ("euclid", "not a cost model"),
        ([1.0], "1 entries for 2 FTS transitions"),
        ([1.0, -1.0], "must be finite and >= 0"),
        ([1.0, float("nan")], "must be finite"),
        ([1.0, float("inf")], "must be finite"),
        (object(), "not object"),
    ],
)
def test_bad_costs_are_named(cost, match):
    fts = FTS.from_edges([set(), set()], [(0, 1), (1, 1)], centres=[[0, 0], [1, 1]])
    with pytest.raises(ProductError, match=match):
        transition_costs(fts, cost)


def test_distance_needs_centres_and_the_default_falls_back_to_steps():
    fts = FTS.from_edges([{"a"}, {"a"}], [(0, 1), (1, 0)])
    with pytest.raises(ProductError, match="needs cell centres"):
        transition_costs(fts, "distance")
    found = find_lasso(build_product(fts, one_state(A), 0), mode="optimal")
    assert found.cost == 2.0


@given(fts_systems())
def test_distance_costs_are_euclidean_between_centres(fts):
    assert np.allclose(transition_costs(fts), independent_costs(fts, "distance"), rtol=1e-12)
    stays = fts.sources == fts.targets
    assert np.all(transition_costs(fts, self_loop_cost=2.0)[stays] == 2.0)


def test_bad_search_arguments_are_named():
    fts = FTS.from_edges([{"a"}] * 3, [(0, 1), (1, 2), (2, 2)])
    prod = build_product(fts, one_state(A), 0)
    with pytest.raises(ProductError, match="mode='best' is not one of"):
        find_lasso(prod, mode="best")
    with pytest.raises(ProductError, match="expected a Product"):
        find_lasso(fts)
    lasso = find_lasso(prod)
    with pytest.raises(ProductError, match="do not chain"):
        Lasso(
            prod=prod,
            start=lasso.start,
            prefix_edges=[1],
            cycle_edges=lasso.cycle_edges,
            edge_costs=lasso.edge_costs,
            mode="fast",
        )
    with pytest.raises(ProductError, match="cycle is empty"):
        Lasso(
            prod=prod,
            start=lasso.start,
            prefix_edges=lasso.prefix_edges,
            cycle_edges=[],
            edge_costs=lasso.edge_costs,
            mode="fast",
        )
    with pytest.raises(ProductError, match="not an initial state"):
        Lasso(
            prod=prod,
            start=2,
            prefix_edges=[],
            cycle_edges=[2],
            edge_costs=lasso.edge_costs,
            mode="fast",
        )
