"""The discrete objects as networkx graphs: the FTS, the automaton, the product, the plan.

Each function returns a :class:`networkx.MultiDiGraph` (parallel edges are
distinct transitions) whose node and edge attributes carry what the object
knows, so that a user can run networkx's own algorithms on them:

* :func:`fts_to_networkx` — nodes are cells (``labels``: the robust atoms, sorted;
  ``centre``), edges FTS transitions (key: the transition id; ``time_bound``,
  ``self_loop``);
* :func:`automaton_to_networkx` — nodes are states (``initial``, ``accepting``),
  edges automaton edges (key: the edge id; ``guard``: its text; ``cubes``: the
  guard as a disjunction of ``[positive atoms, negated atoms]``);
* :func:`product_to_networkx` — nodes are ``(cell, aut_state)`` (``initial``,
  ``accepting``), edges product edges (``transition``, ``aut_edge``);
* :func:`plan_to_networkx` — the lasso: nodes ``(cell, aut_state)`` with ``part``
  (``"prefix"`` or ``"cycle"``), edges the plan's steps (``step``, ``transition``,
  ``cost``).

Examples
--------
>>> import ltlsyn, networkx as nx
>>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
>>> a = ltlsyn.abstract(problem)
>>> g = fts_to_networkx(a.fts)
>>> g.number_of_nodes() == a.fts.n_cells, g.number_of_edges() == a.fts.n_transitions
(True, True)
>>> aut = automaton_to_networkx(ltlsyn.robust_automaton(problem))
>>> sorted(n for n, acc in aut.nodes(data="accepting") if acc)
[1]
"""

from __future__ import annotations

import networkx as nx  # type: ignore[import-untyped]

from abstraction.certify.fts import FTS
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.planning.plans import Plan
from ltlsyn.planning.product import Product

__all__ = [
    "fts_to_networkx",
    "automaton_to_networkx",
    "product_to_networkx",
    "plan_to_networkx",
]


def fts_to_networkx(fts: FTS) -> nx.MultiDiGraph:
    """The FTS as a multigraph of cells and certified transitions (see the module docstring)."""
    g = nx.MultiDiGraph(name="fts")
    centres = fts.centres
    for c in range(fts.n_cells):
        attrs: dict[str, object] = {"labels": sorted(fts.labels[c])}
        if centres is not None:
            attrs["centre"] = tuple(float(v) for v in centres[c])
        g.add_node(c, **attrs)
    bounds = fts.time_bounds
    for k, (s, t) in enumerate(zip(fts.sources.tolist(), fts.targets.tolist(), strict=True)):
        edge: dict[str, object] = {"self_loop": s == t}
        if bounds is not None:
            edge["time_bound"] = float(bounds[k])
        g.add_edge(s, t, key=k, **edge)
    return g


def automaton_to_networkx(aut: BuchiAutomaton) -> nx.MultiDiGraph:
    """The Büchi automaton as a multigraph of states and guarded edges."""
    g = nx.MultiDiGraph(name="automaton", atoms=list(aut.atoms), formula=aut.formula)
    for q in range(aut.n_states):
        g.add_node(q, initial=q == aut.initial, accepting=q in aut.accepting)
    for k, (s, t) in enumerate(zip(aut.sources.tolist(), aut.targets.tolist(), strict=True)):
        cubes = [[sorted(c.pos), sorted(c.neg)] for c in aut.guards[k].cubes]
        g.add_edge(s, t, key=k, guard=str(aut.guards[k]), cubes=cubes)
    return g


def product_to_networkx(product: Product) -> nx.MultiDiGraph:
    """The product (its reachable part, as built) with ``(cell, aut_state)`` nodes."""
    g = nx.MultiDiGraph(name="product")
    cells, states = product.cells.tolist(), product.aut_states.tolist()
    accepting = product.accepting.tolist()
    initial = set(product.initial.tolist())
    for s, (c, q) in enumerate(zip(cells, states, strict=True)):
        g.add_node((c, q), index=s, initial=s in initial, accepting=bool(accepting[s]))
    sources = product.sources.tolist()
    for k, (s, t) in enumerate(zip(sources, product.targets.tolist(), strict=True)):
        g.add_edge(
            (cells[s], states[s]),
            (cells[t], states[t]),
            key=k,
            transition=int(product.transitions[k]),
            aut_edge=int(product.aut_edges[k]),
        )
    return g


def plan_to_networkx(plan: Plan) -> nx.MultiDiGraph:
    """The plan's lasso: its prefix leads into its cycle."""
    g = nx.MultiDiGraph(name="plan", formula=plan.formula, mode=plan.mode)
    g.add_node((plan.start_cell, plan.start_aut_state), part="prefix", start=True)
    for part, steps in (("prefix", plan.prefix), ("cycle", plan.cycle)):
        for i, s in enumerate(steps):
            src, dst = (s.cell, s.aut_state), (s.next_cell, s.next_aut_state)
            for node in (src, dst):
                if node not in g:
                    g.add_node(node, part=part, start=False)
            if part == "cycle":
                g.nodes[src]["part"] = "cycle"
            g.add_edge(src, dst, key=(part, i), step=i, transition=s.transition, cost=s.cost)
    return g
