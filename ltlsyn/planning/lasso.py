"""Accepting lassos in a product: any one fast, or one of minimum cost.

An accepting lasso is a path from an initial product state to an accepting
state ``s`` (the *prefix*) followed by a cycle through ``s`` (the *cycle*); its
cell word ``prefix · cycle^ω`` is accepted by the automaton, so the plan it
projects to satisfies φ^ε (the paper's reduction of Problem "P:1" to the
product, Section "Propositional Temporal Logic").  Two searches, both exact:

``mode="fast"``
    Any accepting lasso in linear time: SciPy's iterative strongly connected
    components give the accepting states on a cycle, breadth-first search the
    shortest (in steps) prefix to the nearest one and its shortest cycle.
``mode="optimal"``
    The minimum of prefix cost + cycle cost over all accepting lassos, where
    the prefix ends at the accepting state the cycle goes through:
    ``min_s D(s) + C(s)`` with ``D`` the Dijkstra distance from the initial
    states and ``C(s)`` the cheapest cycle through ``s``.  Branch and bound:
    candidates ``s`` (reachable, accepting, on a cycle) are taken in order of
    ``D(s) + LB(s)`` for a lower bound ``LB(s) ≤ C(s)``; ``C(s)`` is computed
    by a Dijkstra from ``s`` cut off at the best total so far, and the search
    stops when the next candidate's bound cannot beat it.  ``LB`` is the
    cheapest way out of ``s`` and back, raised, when many candidates remain, by
    *layer bounds*: the automaton states every cycle through ``s`` must visit,
    whose distances to and from ``s`` two multi-source Dijkstras give for all
    candidates at once (:class:`_LayerBounds`).  A per-candidate Dijkstra, as in
    the textbook method, is then needed for a handful of candidates only.  The
    result equals the exact minimum up to floating-point rounding (relative
    ``1e-9``).

Costs are per FTS transition (:func:`transition_costs`): by default the
Euclidean distance between cell centres, or 1 per step.  A self-loop has
distance 0: staying in a cell is free, so a cycle that stays in one cell forever
(a persistence goal) costs 0, and several lassos may share the optimal cost
(they differ by free stays); the one returned may then contain self-loop steps.
Give ``transition_costs(fts, "distance", self_loop_cost=...)`` a small positive
value to charge for staying instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from ltlsyn.exceptions import ProductError
from ltlsyn.options import SEARCH_MODES, SearchMode
from ltlsyn.planning.costs import transition_costs
from ltlsyn.planning.product import Product
from ltlsyn.planning.unrealizable import Unrealizable, UnrealizableReason

__all__ = ["Lasso", "find_lasso"]

_RELATIVE_TOLERANCE = 1e-9
_NO_PREDECESSOR = -9999
#: Below this many open candidates, exact cycles are cheaper than more layer bounds.
_FEW_CANDIDATES = 4


_HINT = (
    "refine the partition (smaller cells certify more transitions) or lower ε "
    "(the contracted regions X^ε grow and the expanded ones X^-ε shrink)"
)


@dataclass(frozen=True, kw_only=True, eq=False)
class Lasso:
    """An accepting lasso of a product, as product edge indices.

    Parameters
    ----------
    prod : Product
        The product it lives in.
    start : int
        The initial product state the prefix leaves from.
    prefix_edges, cycle_edges : array_like of int
        Product edges of the prefix (possibly none) and of the cycle (at least
        one); the cycle leaves from and returns to the end of the prefix, an
        accepting state.
    edge_costs : array_like of float
        The cost of every product edge used to price the lasso.
    mode : str
        The search mode that found it.
    """

    prod: Product
    start: int
    prefix_edges: np.ndarray
    cycle_edges: np.ndarray
    edge_costs: np.ndarray
    mode: str

    def __repr__(self) -> str:
        return (
            f"Lasso(mode={self.mode!r}, {len(self.prefix_edges)} prefix + "
            f"{len(self.cycle_edges)} cycle edges)"
        )

    def __post_init__(self) -> None:
        prod = self.prod
        prefix = np.array(self.prefix_edges, dtype=np.int64).reshape(-1)
        cycle = np.array(self.cycle_edges, dtype=np.int64).reshape(-1)
        object.__setattr__(self, "prefix_edges", prefix)
        object.__setattr__(self, "cycle_edges", cycle)
        path = np.concatenate([prefix, cycle])
        sources = prod.sources[path]
        at = np.concatenate([[int(self.start)], prod.targets[path]])
        problems = []
        if int(self.start) not in set(prod.initial.tolist()):
            problems.append(f"start {self.start} is not an initial state")
        if cycle.size == 0:
            problems.append("the cycle is empty")
        elif np.any(sources != at[:-1]):
            problems.append("consecutive edges do not chain")
        elif at[-1] != at[prefix.size] or not prod.accepting[at[prefix.size]]:
            problems.append("the cycle does not return to an accepting end of the prefix")
        if problems:
            raise ProductError("Lasso: " + "; ".join(problems))

    def states(self) -> np.ndarray:
        """Product states visited: start, then the target of every edge (the last = cycle start)."""
        path = np.concatenate([self.prefix_edges, self.cycle_edges])
        return np.concatenate([[self.start], self.prod.targets[path]])

    @property
    def prefix_cost(self) -> float:
        """Total cost of the prefix edges."""
        return float(self.edge_costs[self.prefix_edges].sum())

    @property
    def cycle_cost(self) -> float:
        """Total cost of one round of the cycle."""
        return float(self.edge_costs[self.cycle_edges].sum())

    @property
    def cost(self) -> float:
        """Prefix cost + cycle cost."""
        return self.prefix_cost + self.cycle_cost


def _walk_back(predecessors: np.ndarray, target: int) -> list[int]:
    """States from the root of a predecessor tree (SciPy's) down to ``target``."""
    path = [int(target)]
    while predecessors[path[-1]] != _NO_PREDECESSOR:
        path.append(int(predecessors[path[-1]]))
    return path[::-1]


def _unrealizable(prod: Product, reachable: np.ndarray) -> Unrealizable:
    label = sorted(prod.fts.labels[prod.cell0] & frozenset(prod.aut.atoms))
    atoms_seen = frozenset().union(*prod.fts.labels) if prod.fts.n_cells else frozenset()
    absent = sorted(set(prod.aut.atoms) - atoms_seen)
    absent_note = f"; atoms true in no cell: {absent}" if absent else ""
    if prod.aut.language_is_empty():
        return Unrealizable(
            reason=UnrealizableReason.UNSATISFIABLE,
            message=(
                "the automaton of the formula accepts no word at all: the formula is "
                "unsatisfiable, whatever the system does"
            ),
            hint="check the formula (e.g. 'false', or 'G a & F !a')",
        )
    if prod.initial.size == 0:
        return Unrealizable(
            reason=UnrealizableReason.NO_INITIAL_STATE,
            message=(
                f"the automaton's first step rejects the label {label} of the initial cell "
                f"{prod.cell0}, so the formula is false from the start{absent_note}"
            ),
            hint="start in another cell, or " + _HINT,
        )
    n_reach = int(reachable.sum())
    n_acc = int((reachable & prod.accepting).sum())
    if n_acc == 0:
        return Unrealizable(
            reason=UnrealizableReason.NO_REACHABLE_ACCEPTING,
            message=f"none of the {n_reach} reachable product states is accepting{absent_note}",
            hint=_HINT,
        )
    return Unrealizable(
        reason=UnrealizableReason.ACCEPTING_NOT_ON_CYCLE,
        message=(
            f"{n_acc} accepting product states are reachable (of {n_reach}), but none lies on "
            f"a cycle: the plan could not repeat them forever{absent_note}"
        ),
        hint=_HINT,
    )


def _fast(prod: Product, costs: np.ndarray) -> Lasso | Unrealizable:
    """Nearest (in steps) accepting state on a cycle, its BFS prefix and shortest cycle."""
    graph = prod.graph()
    good = prod.accepting & prod.on_cycle()
    reachable = np.zeros(prod.n_states, dtype=bool)
    prefix: list[int] | None = None
    for root in prod.initial.tolist():
        order, pred = breadth_first_order(graph, root, directed=True, return_predecessors=True)
        reachable[order] = True
        hits = order[good[order]]
        if hits.size:
            path = _walk_back(pred, int(hits[0]))
            if prefix is None or len(path) < len(prefix):
                prefix = path
    if prefix is None:
        return _unrealizable(prod, reachable)
    target = prefix[-1]
    order, pred = breadth_first_order(graph, target, directed=True, return_predecessors=True)
    rank = np.full(prod.n_states, prod.n_states, dtype=np.int64)
    rank[order] = np.arange(order.size)
    back = prod.sources[prod.targets == target]
    last = int(back[np.argmin(rank[back])])
    cycle = _walk_back(pred, last) + [target] if last != target else [target, target]
    return Lasso(
        prod=prod,
        start=prefix[0],
        prefix_edges=prod.cheapest_edges(prefix, costs),
        cycle_edges=prod.cheapest_edges(cycle, costs),
        edge_costs=costs,
        mode="fast",
    )


def _cycle_lower_bounds(
    prod: Product, costs: np.ndarray, candidates: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cheap ``LB(s) ≤ C(s)`` for candidate states, and their self-loop costs.

    A cycle through ``s`` is its self-loop, or leaves ``s`` by an edge to
    another state and comes back by one: ``C(s) ≥ min(loop(s), out(s) + in(s))``.
    """
    n = prod.n_states
    sources, targets = prod.sources, prod.targets
    wanted = np.zeros(n, dtype=bool)
    wanted[candidates] = True
    loop = np.full(n, np.inf)
    out = np.full(n, np.inf)
    into = np.full(n, np.inf)
    self_edge = sources == targets
    pick = wanted[sources] & self_edge
    np.minimum.at(loop, sources[pick], costs[pick])
    pick = wanted[sources] & ~self_edge
    np.minimum.at(out, sources[pick], costs[pick])
    pick = wanted[targets] & ~self_edge
    np.minimum.at(into, targets[pick], costs[pick])
    return np.minimum(loop, out + into)[candidates], loop[candidates]


def _avoidable(successors: list[list[int]], q: int, avoid: int) -> bool:
    """Whether ``q`` lies on a cycle of the small graph ``successors`` that skips ``avoid``."""
    seen: set[int] = set()
    stack = [r for r in successors[q] if r != avoid]
    while stack:
        r = stack.pop()
        if r == q:
            return True
        if r not in seen:
            seen.add(r)
            stack.extend(x for x in successors[r] if x != avoid)
    return False


class _LayerBounds:
    """Lower bounds on C(s) from the automaton states every cycle through s must visit.

    Project the edges inside strongly connected components onto automaton
    states.  If every projected cycle through ``q`` visits ``r ≠ q``, every
    product cycle through ``s = (c, q)`` enters layer ``r`` (the states with
    automaton state ``r``) through an *entry state* (one with an in-edge, inside
    its component, from another layer), so ``C(s) ≥ d(s, E_r) + d(E_r, s)``:
    two multi-source Dijkstras per layer give the bound for every ``s`` at once.
    """

    def __init__(self, prod: Product, graph: Any) -> None:
        self.prod, self.graph, self._reverse = prod, graph, None
        labels, states = prod.scc_labels(), prod.aut_states
        q_count = prod.aut.n_states
        self.inside = labels[prod.sources] == labels[prod.targets]
        projected = np.zeros(q_count * q_count, dtype=bool)
        projected[
            states[prod.sources[self.inside]] * q_count + states[prod.targets[self.inside]]
        ] = True
        self.successors = [
            np.flatnonzero(projected[q * q_count : (q + 1) * q_count]).tolist()
            for q in range(q_count)
        ]

    def mandatory(self, q: int) -> list[int]:
        """Automaton states every product cycle through a state of layer ``q`` visits."""
        return [
            r
            for r in range(self.prod.aut.n_states)
            if r != q and not _avoidable(self.successors, q, r)
        ]

    def bound(self, layer: int, states: np.ndarray, limit: float) -> np.ndarray:
        """``d(s, E_layer) + d(E_layer, s)`` for ``states`` (inf beyond ``limit``)."""
        prod, q = self.prod, self.prod.aut_states
        entering = self.inside & (q[prod.targets] == layer) & (q[prod.sources] != layer)
        entries = np.unique(prod.targets[entering])
        if entries.size == 0:
            return np.full(states.size, np.inf)
        if self._reverse is None:
            self._reverse = self.graph.T.tocsr()
        into = dijkstra(self._reverse, indices=entries, min_only=True, limit=limit)
        out_of = dijkstra(self.graph, indices=entries, min_only=True, limit=limit)
        return into[states] + out_of[states]


def _optimal(prod: Product, costs: np.ndarray) -> Lasso | Unrealizable:
    """Exact minimum of D(s) + C(s) by branch and bound over the candidate states."""
    graph = prod.graph(costs)
    dist, pred, _ = dijkstra(graph, indices=prod.initial, min_only=True, return_predecessors=True)
    reachable = np.isfinite(dist)
    candidates = np.flatnonzero(reachable & prod.accepting & prod.on_cycle())
    if candidates.size == 0:
        return _unrealizable(prod, reachable)
    start = dist[candidates]
    bound, loop = _cycle_lower_bounds(prod, costs, candidates)
    # in-edges (other than self-loops) of every candidate, grouped by candidate
    slot = np.full(prod.n_states, -1, dtype=np.int64)
    slot[candidates] = np.arange(candidates.size)
    into = np.flatnonzero((slot[prod.targets] >= 0) & (prod.sources != prod.targets))
    into = into[np.argsort(slot[prod.targets[into]], kind="stable")]
    into_ptr = np.searchsorted(slot[prod.targets[into]], np.arange(candidates.size + 1))

    def cheapest_cycle(i: int, limit: float) -> tuple[float, list[int]]:
        s = int(candidates[i])
        if loop[i] <= bound[i]:
            return float(loop[i]), [s, s]
        from_s, pred_s = dijkstra(graph, indices=s, limit=limit, return_predecessors=True)
        back = into[into_ptr[i] : into_ptr[i + 1]]
        total = from_s[prod.sources[back]] + costs[back]
        k = int(np.argmin(total)) if back.size else 0
        if not back.size or loop[i] <= total[k]:
            return float(loop[i]), [s, s]
        return float(total[k]), _walk_back(pred_s, int(prod.sources[back[k]])) + [s]

    best, best_state, best_cycle = np.inf, -1, [0]
    done = np.zeros(candidates.size, dtype=bool)
    layers: _LayerBounds | None = None
    while True:
        slack = _RELATIVE_TOLERANCE * max(1.0, abs(best)) if np.isfinite(best) else 0.0
        alive = np.flatnonzero(~done & (start + bound < best - slack))
        if alive.size == 0:
            break
        if layers is None and np.isfinite(best) and alive.size > _FEW_CANDIDATES:
            layers = _LayerBounds(prod, graph)
            _tighten(layers, candidates, start, bound, alive, best)
            continue
        i = int(alive[np.argmin(start[alive] + bound[alive])])
        done[i] = True
        cycle_cost, cycle = cheapest_cycle(i, best - start[i])
        if start[i] + cycle_cost < best:
            best, best_state, best_cycle = start[i] + cycle_cost, int(candidates[i]), cycle
    prefix = _walk_back(pred, best_state)
    return Lasso(
        prod=prod,
        start=prefix[0],
        prefix_edges=prod.cheapest_edges(prefix, costs),
        cycle_edges=prod.cheapest_edges(best_cycle, costs),
        edge_costs=costs,
        mode="optimal",
    )


def _tighten(
    layers: _LayerBounds,
    candidates: np.ndarray,
    start: np.ndarray,
    bound: np.ndarray,
    alive: np.ndarray,
    best: float,
) -> None:
    """Raise ``bound`` (in place) by layer bounds until few candidates can beat ``best``.

    The layers are tried in order of how many open candidates they constrain.
    """
    states = layers.prod.aut_states[candidates]
    mandatory = {q: layers.mandatory(q) for q in np.unique(states[alive]).tolist()}
    layer_count: dict[int, int] = {}
    for q, rs in mandatory.items():
        for r in rs:
            layer_count[r] = layer_count.get(r, 0) + int(np.count_nonzero(states[alive] == q))
    for r in sorted(layer_count, key=lambda r: -layer_count[r]):
        hit = alive[np.isin(states[alive], [q for q, rs in mandatory.items() if r in rs])]
        bound[hit] = np.maximum(bound[hit], layers.bound(r, candidates[hit], best))
        alive = alive[start[alive] + bound[alive] < best]
        if alive.size <= _FEW_CANDIDATES:
            return


def find_lasso(
    prod: Product, *, mode: str = "fast", cost: str | Any | None = None
) -> Lasso | Unrealizable:
    """Find an accepting lasso of a product, or say why there is none.

    Parameters
    ----------
    prod : Product
        From :func:`ltlsyn.planning.build_product`.  ``mode="optimal"`` needs a
        complete product (not one built with ``stop_at_lasso``).
    mode : {"fast", "optimal"}
        ``"fast"``: any accepting lasso, linear time (shortest prefix in steps to
        the nearest accepting state on a cycle, shortest cycle through it).
        ``"optimal"``: minimum prefix cost + cycle cost, exact.
    cost : {"distance", "steps"} or array_like, optional
        Cost per FTS transition (see :func:`transition_costs`); default
        ``"distance"`` when the FTS has cell centres, else ``"steps"``.

    Returns
    -------
    Lasso or Unrealizable
        A lasso (product edges and costs), or the reason there is none.

    Raises
    ------
    ProductError
        Unknown mode, bad costs, or ``"optimal"`` on an incomplete product.

    Examples
    --------
    >>> from abstraction.certify import FTS
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> from ltlsyn.planning import build_product
    >>> fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 0), (1, 1)],
    ...                      centres=[[0.0, 0.0], [1.0, 0.0]])
    >>> true = Guard(cubes=(Cube(),))
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=2, initial=0, accepting=frozenset({1}),
    ...     sources=[0, 0, 1], targets=[0, 1, 1],
    ...     guards=(true, Guard(cubes=(Cube(pos=frozenset({"a"})),)), true))  # F a
    >>> lasso = find_lasso(build_product(fts, aut, 0), mode="optimal")
    >>> lasso.cost, len(lasso.prefix_edges), len(lasso.cycle_edges)
    (1.0, 1, 1)
    """
    if not isinstance(prod, Product):
        raise ProductError(
            f"find_lasso: expected a Product (build_product), not {type(prod).__name__}"
        )
    if mode not in SEARCH_MODES:
        raise ProductError(f"find_lasso: mode={mode!r} is not one of {SEARCH_MODES}")
    if mode == SearchMode.OPTIMAL and not prod.complete:
        raise ProductError(
            "find_lasso: mode='optimal' needs the whole reachable product, and this one was "
            "built with stop_at_lasso=True; build it again without stop_at_lasso"
        )
    if cost is None:
        cost = "distance" if prod.fts.centres is not None else "steps"
    costs = transition_costs(prod.fts, cost)[prod.transitions]
    costs.flags.writeable = False
    if prod.initial.size == 0:
        return _unrealizable(prod, np.zeros(prod.n_states, dtype=bool))
    return _fast(prod, costs) if mode == SearchMode.FAST else _optimal(prod, costs)
