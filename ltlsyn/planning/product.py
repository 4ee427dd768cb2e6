"""The product of a finite transition system and a Büchi automaton, as arrays.

The paper (Section "Propositional Temporal Logic", after Proposition "robust")
reduces Problem "P:1" to a search in the product of the FTS of the dynamics with
the Büchi automaton of φ^ε.  Here a product state is a pair ``(cell, q)`` and

* there is a product edge ``(c, q) → (c', q')`` for every FTS transition
  ``c → c'`` and every automaton edge ``q → q'`` whose guard holds on the label
  of ``c'`` — the label of the cell being ENTERED;
* the initial product states are ``(c0, q')`` for the automaton's initial edges
  ``q0 → q'`` whose guard holds on the label of ``c0``, the cell containing x0.

So a run ``(c0, q'0) (c1, q'1) …`` of the product reads the word
``label(c0) label(c1) …``: every letter is the label of a cell the trajectory is
in, the first one included.  A cell whose label the automaton's first step
rejects leaves the product without initial states.

Everything is stored as flat integer arrays (CSR over product states): no Python
object per state.  :func:`~ltlsyn.planning.construction.build_product` builds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError
from ltlsyn.logic.automaton import BuchiAutomaton

__all__ = ["Product", "readonly_indices", "scc_labels", "on_cycle", "concatenated_ranges"]


def readonly_indices(values: Any) -> np.ndarray:
    """A read-only contiguous int64 copy of ``values``, flattened."""
    arr = np.ascontiguousarray(values, dtype=np.int64).reshape(-1)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class Product:
    """The product ``fts ⊗ aut`` (or its part reachable from the initial states).

    Product states are numbered ``0 … n_states-1``; state ``s`` is the pair
    ``(cells[s], aut_states[s])``.  Edges are in CSR order: the edges leaving
    ``s`` are ``indptr[s] … indptr[s+1]-1``; edge ``k`` goes to ``targets[k]``,
    follows FTS transition ``transitions[k]`` (so ``fts.laws[transitions[k]]`` is
    its law) and automaton edge ``aut_edges[k]``, whose guard holds on the label
    of the target cell ``cells[targets[k]]``.

    Parameters
    ----------
    fts, aut : FTS, BuchiAutomaton
        The factors.
    cell0 : int
        The initial cell (the one containing x0).
    cells, aut_states : array_like of int
        The two components of each product state.
    indptr, targets, transitions, aut_edges : array_like of int
        The edges, in CSR order by source state.
    initial : array_like of int
        The initial product states ``(cell0, q')``.
    initial_aut_edges : array_like of int
        For each initial state, the automaton edge ``q0 → q'`` read on ``label(cell0)``.
    complete : bool
        False when :func:`build_product` stopped early on finding a lasso: some
        states then have no edges yet (they were discovered, not expanded).
    parallel_edges : bool
        Whether two edges may join the same pair of states (the FTS has parallel
        transitions).

    Examples
    --------
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> from ltlsyn.planning import build_product
    >>> fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 1)])
    >>> see_a = Guard(cubes=(Cube(pos=frozenset({"a"})),))
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(see_a,))
    >>> build_product(fts, aut, 1).n_states, build_product(fts, aut, 0).n_states
    (1, 0)
    """

    fts: FTS
    aut: BuchiAutomaton
    cell0: int
    cells: np.ndarray
    aut_states: np.ndarray
    indptr: np.ndarray
    targets: np.ndarray
    transitions: np.ndarray
    aut_edges: np.ndarray
    initial: np.ndarray
    initial_aut_edges: np.ndarray
    complete: bool = True
    parallel_edges: bool = False
    _index: np.ndarray = field(init=False, repr=False)
    _cache: dict[str, Any] = field(init=False, repr=False, default_factory=dict)

    def __repr__(self) -> str:
        return (
            f"Product({self.n_states} states, {self.n_edges} edges; FTS {self.fts.n_cells} cells "
            f"x automaton {self.aut.n_states} states)"
        )

    def to_networkx(self) -> Any:
        """The product as a ``networkx.MultiDiGraph`` with ``(cell, aut_state)`` nodes.

        Nodes carry ``index`` (the state's id), ``initial`` and ``accepting``; edges
        (key: the product edge id) ``transition`` (the FTS transition) and
        ``aut_edge`` (the automaton edge).
        """
        import networkx as nx  # type: ignore[import-untyped]

        g = nx.MultiDiGraph(name="product")
        cells, states = self.cells.tolist(), self.aut_states.tolist()
        accepting = self.accepting.tolist()
        initial = set(self.initial.tolist())
        for s, (c, q) in enumerate(zip(cells, states, strict=True)):
            g.add_node((c, q), index=s, initial=s in initial, accepting=bool(accepting[s]))
        sources = self.sources.tolist()
        for k, (s, t) in enumerate(zip(sources, self.targets.tolist(), strict=True)):
            g.add_edge(
                (cells[s], states[s]),
                (cells[t], states[t]),
                key=k,
                transition=int(self.transitions[k]),
                aut_edge=int(self.aut_edges[k]),
            )
        return g

    def __post_init__(self) -> None:
        arrays = (
            "cells",
            "aut_states",
            "indptr",
            "targets",
            "transitions",
            "aut_edges",
            "initial",
            "initial_aut_edges",
        )
        for name in arrays:
            object.__setattr__(self, name, readonly_indices(getattr(self, name)))
        n, m = self.cells.size, self.targets.size
        ok = [
            (
                self.aut_states.size == n and self.indptr.size == n + 1,
                "cells, aut_states and indptr (n_states + 1) must match",
            ),
            (
                self.indptr.size == n + 1
                and self.indptr[0] == 0
                and self.indptr[-1] == m
                and bool(np.all(np.diff(self.indptr) >= 0)),
                "indptr must rise from 0 to the number of edges",
            ),
            (
                self.transitions.size == m == self.aut_edges.size,
                "targets, transitions and aut_edges must have one entry per edge",
            ),
            (
                self.initial.size == self.initial_aut_edges.size,
                "give one initial automaton edge per initial state",
            ),
            (
                0 <= int(self.cell0) < self.fts.n_cells,
                f"cell0 must lie in 0..{self.fts.n_cells - 1}",
            ),
        ]
        bounds = (
            self.fts.n_cells,
            self.aut.n_states,
            None,
            n,
            self.fts.n_transitions,
            self.aut.n_edges,
            n,
            self.aut.n_edges,
        )
        for name, bound in zip(arrays, bounds, strict=True):
            arr = getattr(self, name)
            if bound is not None and arr.size:
                ok.append(
                    (0 <= arr.min() and arr.max() < bound, f"{name} must lie in 0..{bound - 1}")
                )
        problems = [text for good, text in ok if not good]
        if problems:
            raise ProductError("Product: " + "; ".join(problems) + " (use build_product)")
        object.__setattr__(self, "cell0", int(self.cell0))
        index = np.full(self.fts.n_cells * self.aut.n_states, -1, dtype=np.int64)
        index[self.cells * self.aut.n_states + self.aut_states] = np.arange(n)
        index.flags.writeable = False
        object.__setattr__(self, "_index", index)

    @property
    def n_states(self) -> int:
        """Number of product states."""
        return int(self.cells.size)

    @property
    def n_edges(self) -> int:
        """Number of product edges."""
        return int(self.targets.size)

    @property
    def sources(self) -> np.ndarray:
        """Source state of each edge (the CSR rows, expanded)."""
        hit = self._cache.get("sources")
        if hit is None:
            hit = np.repeat(np.arange(self.n_states), np.diff(self.indptr))
            hit.flags.writeable = False
            self._cache["sources"] = hit
        return hit

    @property
    def accepting(self) -> np.ndarray:
        """Boolean mask over states: the automaton component is accepting."""
        return self.aut.accepting_mask[self.aut_states]

    def state(self, cell: int, aut_state: int) -> int:
        """Index of the product state ``(cell, aut_state)``, or -1 if it is not in the product.

        Examples
        --------
        >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
        >>> from ltlsyn.planning import build_product
        >>> aut = BuchiAutomaton(atoms=(), n_states=1, initial=0, accepting=frozenset({0}),
        ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(),)),))
        >>> prod = build_product(FTS.from_edges([set(), set()], [(0, 0)]), aut, 0)
        >>> prod.state(0, 0), prod.state(1, 0)
        (0, -1)
        """
        if not (0 <= cell < self.fts.n_cells and 0 <= aut_state < self.aut.n_states):
            return -1
        return int(self._index[cell * self.aut.n_states + aut_state])

    def out_edges(self, state: int) -> range:
        """Indices of the edges leaving ``state``."""
        return range(int(self.indptr[state]), int(self.indptr[state + 1]))

    def cheapest_edges(self, path: Any, costs: np.ndarray) -> np.ndarray:
        """The cheapest edge from each state of ``path`` to the next (every step must have one)."""
        path = np.asarray(path, dtype=np.int64)
        start = self.indptr[path[:-1]]
        owner, edges = concatenated_ranges(start, self.indptr[path[:-1] + 1] - start)
        hit = self.targets[edges] == path[1:][owner]
        owner, edges = owner[hit], edges[hit]
        order = np.lexsort((costs[edges], owner))
        first = np.unique(owner[order], return_index=True)[1]
        if first.size != path.size - 1:
            raise ProductError("Product.cheapest_edges: two consecutive states are not joined")
        return edges[order][first]

    def graph(self, weights: np.ndarray | None = None) -> sp.csr_matrix:
        """The product as a SciPy sparse matrix for :mod:`scipy.sparse.csgraph`.

        Without ``weights`` every edge has weight 1 and parallel edges are merged
        (SciPy's strongly connected components need that); with ``weights`` (one
        per edge) parallel edges stay, which shortest-path routines treat as a
        choice of the cheapest.  Explicit zero weights are edges.
        """
        n = self.n_states
        if weights is None:
            hit = self._cache.get("graph")
            if hit is None:
                hit = sp.csr_matrix(
                    (np.ones(self.n_edges), self.targets, self.indptr), shape=(n, n)
                )
                if self.parallel_edges:
                    hit.sum_duplicates()
                    hit.data[:] = 1.0
                self._cache["graph"] = hit
            return hit
        return sp.csr_matrix((weights, self.targets, self.indptr), shape=(n, n))

    def scc_labels(self) -> np.ndarray:
        """Strongly connected component of each state (SciPy's iterative algorithm)."""
        hit = self._cache.get("scc")
        if hit is None:
            hit = scc_labels(self.graph())
            hit.flags.writeable = False
            self._cache["scc"] = hit
        return hit

    def on_cycle(self) -> np.ndarray:
        """Boolean mask over states: the state lies on a cycle of the product.

        A state is on a cycle when its strongly connected component has two or
        more states, or it has a self-loop.
        """
        hit = self._cache.get("on_cycle")
        if hit is None:
            hit = on_cycle(self.scc_labels(), self.sources, self.targets)
            hit.flags.writeable = False
            self._cache["on_cycle"] = hit
        return hit


def scc_labels(graph: sp.csr_matrix) -> np.ndarray:
    """The strongly connected component of every node of a directed graph."""
    if graph.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    return connected_components(graph, directed=True, connection="strong")[1].astype(np.int64)


def on_cycle(labels: np.ndarray, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """States in a non-trivial SCC (size ≥ 2, or a self-loop)."""
    mask = np.bincount(labels, minlength=1)[labels] > 1
    mask[sources[sources == targets]] = True
    return mask


def concatenated_ranges(starts: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate ``range(starts[i], starts[i] + counts[i])``; also return each entry's ``i``."""
    if counts.size and counts.min() == counts.max() == 1:  # e.g. a deterministic automaton
        return np.arange(counts.size), starts
    owner = np.repeat(np.arange(counts.size), counts)
    shift = np.repeat(starts - np.cumsum(counts) + counts, counts)
    return owner, np.arange(owner.size) + shift
