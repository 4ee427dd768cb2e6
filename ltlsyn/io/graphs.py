"""The discrete objects as networkx graphs: the FTS, the automaton, the product, the plan.

Each function returns a :class:`networkx.MultiDiGraph` (parallel edges are
distinct transitions; the objects' own ``to_networkx()`` methods give the same)
whose node and edge attributes carry what the object knows, so that a user can
run networkx's own algorithms on them:

* :func:`fts_to_networkx` — nodes are cells (``labels``: the robust atoms, sorted;
  ``center``), edges FTS transitions (key: the transition id; ``time_bound``,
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
    """The FTS as a multigraph of cells and certified transitions (:meth:`FTS.to_networkx`)."""
    return fts.to_networkx()


def automaton_to_networkx(aut: BuchiAutomaton) -> nx.MultiDiGraph:
    """The Büchi automaton as a multigraph of states and guarded edges."""
    return aut.to_networkx()


def product_to_networkx(product: Product) -> nx.MultiDiGraph:
    """The product (its reachable part, as built) with ``(cell, aut_state)`` nodes."""
    return product.to_networkx()


def plan_to_networkx(plan: Plan) -> nx.MultiDiGraph:
    """The plan's lasso: its prefix leads into its cycle."""
    return plan.to_networkx()
