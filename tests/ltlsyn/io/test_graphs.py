"""networkx exports against the objects they come from and networkx's own algorithms."""

import itertools

import networkx as nx
import pytest

import ltlsyn
from ltlsyn.io.graphs import (
    automaton_to_networkx,
    fts_to_networkx,
    plan_to_networkx,
    product_to_networkx,
)


@pytest.fixture(scope="module", params=["reach_avoid_affine", "patrol_rooms"])
def solved(request):
    problem = ltlsyn.load_problem(f"models/{request.param}.toml")
    a = ltlsyn.abstract(problem)
    aut = ltlsyn.robust_automaton(problem)
    return a, aut, ltlsyn.plan_problem(problem, a.fts, aut)


def test_the_fts_graph_holds_every_transition_with_its_attributes(solved):
    a, _, _ = solved
    fts, g = a.fts, fts_to_networkx(a.fts)
    assert g.number_of_nodes() == fts.n_cells and g.number_of_edges() == fts.n_transitions
    for k in range(0, fts.n_transitions, 97):
        s, t = int(fts.sources[k]), int(fts.targets[k])
        assert g.edges[s, t, k]["time_bound"] == float(fts.time_bounds[k])
        assert g.edges[s, t, k]["self_loop"] == (s == t)
    for c in range(0, fts.n_cells, 53):
        assert g.nodes[c]["labels"] == sorted(fts.labels[c])


def test_the_automaton_graph_reads_every_letter_as_the_automaton_does(solved):
    _, aut, _ = solved
    g = automaton_to_networkx(aut)
    for bits in itertools.product([False, True], repeat=len(aut.atoms)):
        letter = frozenset(a for a, b in zip(aut.atoms, bits, strict=True) if b)
        for q in range(aut.n_states):
            by_graph = sorted(
                t
                for _, t, cubes in g.out_edges(q, data="cubes")
                if any(set(p) <= letter and not set(n) & letter for p, n in cubes)
            )
            assert by_graph == sorted(aut.successors(q, letter).tolist())


def test_the_product_graph_has_the_products_strongly_connected_components(solved):
    _, _, planning = solved
    product = planning.product
    g = product_to_networkx(product)
    assert g.number_of_nodes() == product.n_states and g.number_of_edges() == product.n_edges
    labels = product.scc_labels()
    ours = {}
    for s, lab in enumerate(labels.tolist()):
        ours.setdefault(lab, set()).add((int(product.cells[s]), int(product.aut_states[s])))
    theirs = {frozenset(c) for c in nx.strongly_connected_components(g)}
    assert {frozenset(c) for c in ours.values()} == theirs


def test_the_plan_graph_is_a_lasso_through_an_accepting_state(solved):
    _, aut, planning = solved
    plan = planning.plan
    g = plan_to_networkx(plan)
    start = (plan.start_cell, plan.start_aut_state)
    cycle = nx.find_cycle(g, source=start)
    on_cycle = {u for u, *_ in cycle}
    assert on_cycle == {(s.cell, s.aut_state) for s in plan.cycle}
    assert any(q in aut.accepting for _, q in on_cycle)
    assert nx.has_path(g, start, next(iter(on_cycle)))


def test_a_solutions_objects_convert_themselves():
    """``to_networkx()`` on the FTS, automaton, product and plan of ``ltlsyn.solve``."""
    import ltlsyn

    sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
    fts, aut = sol.abstraction.fts, sol.aut
    product, plan = sol.planning.product, sol.planning.plan
    graphs = {
        "fts": fts.to_networkx(),
        "automaton": aut.to_networkx(),
        "product": product.to_networkx(),
        "plan": plan.to_networkx(),
    }
    for name, graph in graphs.items():
        assert graph.graph["name"] == name
    assert graphs["automaton"].number_of_edges() == aut.n_edges
    assert graphs["product"].number_of_nodes() == product.n_states
    g = graphs["fts"]
    assert all(g.nodes[c]["center"] == tuple(fts.centres[c]) for c in range(fts.n_cells))
    # the plan's steps are FTS transitions: each plan edge lies on the FTS graph
    for u, v, data in graphs["plan"].edges(data=True):
        assert g.has_edge(u[0], v[0], key=data["transition"])
