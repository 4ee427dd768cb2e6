"""Building the product of an FTS and a Büchi automaton (see :mod:`ltlsyn.planning.product`).

:func:`build_product` builds the whole product, or (default) its part reachable
from the initial states — one vectorized pass over the reachable cells and
automaton states, then SciPy's breadth-first search — or explores it on the
fly, level by level, stopping as soon as the explored part holds an accepting
lasso (``stop_at_lasso``).  Guards are evaluated once per distinct cell label,
and the edges of all cells that share a label are generated together by
vectorized gathers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.planning.product import Product, concatenated_ranges, on_cycle, scc_labels

__all__ = ["build_product"]


@dataclass(frozen=True, kw_only=True)
class _Steps:
    """Automaton moves per (cell-label group, state): entries of key ``g * n_q + q``.

    Each entry is a distinct pair ``q → next_state`` with the first automaton
    edge (``edge``) realizing it on the labels of group ``g``.
    """

    group_of_cell: np.ndarray
    indptr: np.ndarray
    next_state: np.ndarray
    edge: np.ndarray
    n_q: int

    def moves(self, cells: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, ...]:
        """Moves of automaton ``states`` reading the labels of ``cells``: (owner, next, edge)."""
        key = self.group_of_cell[cells] * self.n_q + states
        start = self.indptr[key]
        owner, pos = concatenated_ranges(start, self.indptr[key + 1] - start)
        return owner, self.next_state[pos], self.edge[pos]


def _steps(fts: FTS, aut: BuchiAutomaton) -> _Steps:
    """Evaluate the guards once per distinct cell label (restricted to the automaton's atoms)."""
    atoms = frozenset(aut.atoms)
    raw = {lab: i for i, lab in enumerate(dict.fromkeys(fts.labels))}
    raw_of_cell = np.fromiter(map(raw.__getitem__, fts.labels), dtype=np.int64, count=fts.n_cells)
    groups: dict[frozenset[str], int] = {}
    group_of_raw = np.array(
        [groups.setdefault(lab & atoms, len(groups)) for lab in raw], dtype=np.int64
    )
    q_count = aut.n_states
    keys, nexts, edges = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
    for label, g in groups.items():
        enabled = np.flatnonzero(aut.edge_mask(label))
        pairs, first = np.unique(
            aut.sources[enabled] * q_count + aut.targets[enabled], return_index=True
        )
        keys.append(g * q_count + pairs // q_count)
        nexts.append(pairs % q_count)
        edges.append(enabled[first])
    indptr = np.zeros(len(groups) * q_count + 1, dtype=np.int64)
    np.cumsum(np.bincount(np.concatenate(keys), minlength=indptr.size - 1), out=indptr[1:])
    return _Steps(
        group_of_cell=group_of_raw[raw_of_cell] if fts.n_cells else np.zeros(0, np.int64),
        indptr=indptr,
        next_state=np.concatenate(nexts),
        edge=np.concatenate(edges),
        n_q=q_count,
    )


def _has_parallel_transitions(fts: FTS) -> bool:
    n = fts.n_cells
    indptr, order = fts.csr
    graph = sp.csr_matrix((np.ones(order.size), fts.targets[order], indptr), shape=(n, n))
    graph.sum_duplicates()
    return bool(graph.nnz < order.size)


def _dense(
    fts: FTS,
    steps: _Steps,
    q0: int,
    cell0: int,
    *,
    cells: np.ndarray | None = None,
    states: np.ndarray | None = None,
) -> dict[str, Any]:
    """All states ``(c, q)``, numbered ``q * n_cells + c``; edges generated in CSR order.

    With ``cells`` / ``states`` (boolean mask over cells, array of automaton
    states) only the edges leaving those pairs are generated; the other states
    keep no edges.  Automaton-state-major numbering makes the (state, FTS
    transition) pairs come out sorted by source state with no sort.
    """
    q_count, n = steps.n_q, fts.n_cells
    f_indptr, f_order = fts.csr
    cell_of_pos = np.repeat(np.arange(n), np.diff(f_indptr))
    pos = np.arange(f_order.size) if cells is None else np.flatnonzero(cells[cell_of_pos])
    qs = np.arange(q_count) if states is None else np.sort(states)
    pair_pos = np.tile(pos, qs.size)
    pair_q = np.repeat(qs, pos.size)
    trans = f_order[pair_pos]
    owner, nxt, edge = steps.moves(fts.targets[trans], pair_q)
    sources = pair_q[owner] * n + cell_of_pos[pair_pos[owner]]
    indptr = np.zeros(n * q_count + 1, dtype=np.int64)
    np.cumsum(np.bincount(sources, minlength=n * q_count), out=indptr[1:])
    _, init_next, init_edge = steps.moves(np.array([cell0]), np.array([q0]))
    return {
        "cells": np.tile(np.arange(n), q_count),
        "aut_states": np.repeat(np.arange(q_count), n),
        "indptr": indptr,
        "targets": nxt * n + fts.targets[trans[owner]],
        "transitions": trans[owner],
        "aut_edges": edge,
        "initial": init_next * n + cell0,
        "initial_aut_edges": init_edge,
        "complete": True,
    }


def _reachable_dense(fts: FTS, steps: _Steps, q0: int, cell0: int) -> dict[str, Any]:
    """The reachable part, by a dense build over the reachable cells and automaton states.

    Cells reachable in the FTS from ``cell0`` and automaton states reachable
    from ``q0`` (by edges some cell label enables) bound the reachable product;
    the dense product over them is built in one vectorized pass (no per-level
    loop), searched breadth first by SciPy, and compacted.
    """
    n, q_count = fts.n_cells, steps.n_q
    indptr, order = fts.csr
    fts_graph = sp.csr_matrix((np.ones(order.size), fts.targets[order], indptr), shape=(n, n))
    cells = np.zeros(n, dtype=bool)
    cells[breadth_first_order(fts_graph, cell0, return_predecessors=False)] = True
    moves = np.zeros((q_count, q_count), dtype=bool)
    moves[
        np.repeat(np.arange(steps.indptr.size - 1) % q_count, np.diff(steps.indptr)),
        steps.next_state,
    ] = True
    states = np.zeros(q_count, dtype=bool)
    states[breadth_first_order(sp.csr_matrix(moves), q0, return_predecessors=False)] = True
    parts = _dense(fts, steps, q0, cell0, cells=cells, states=np.flatnonzero(states))
    graph = sp.csr_matrix(
        (np.ones(parts["targets"].size), parts["targets"], parts["indptr"]),
        shape=(n * q_count, n * q_count),
    )
    keep = np.zeros(n * q_count, dtype=bool)
    for root in parts["initial"].tolist():
        keep[breadth_first_order(graph, root, return_predecessors=False)] = True
    renumber = np.cumsum(keep) - 1
    degree = np.diff(parts["indptr"])
    edge_kept = np.repeat(keep, degree)
    new_indptr = np.zeros(int(keep.sum()) + 1, dtype=np.int64)
    np.cumsum(degree[keep], out=new_indptr[1:])
    return {
        **parts,
        "cells": parts["cells"][keep],
        "aut_states": parts["aut_states"][keep],
        "indptr": new_indptr,
        "targets": renumber[parts["targets"][edge_kept]],
        "transitions": parts["transitions"][edge_kept],
        "aut_edges": parts["aut_edges"][edge_kept],
        "initial": renumber[parts["initial"]],
    }


def _explore_until_lasso(
    fts: FTS, aut: BuchiAutomaton, steps: _Steps, cell0: int, *, parallel: bool
) -> dict[str, Any]:
    """Breadth-first, level by level from the initial states, vectorized per level.

    States are numbered in discovery order, so each level's edges come out in
    CSR order.  Whenever the edge count has doubled since the last check (so
    the checks cost at most as much as the exploration), the explored part —
    whose unexpanded states have no edges yet — is searched for an accepting
    state on a cycle; exploration stops when one is found.
    """
    q_count = steps.n_q
    f_indptr, f_order = fts.csr
    accepting = aut.accepting_mask
    _, init_next, init_edge = steps.moves(np.array([cell0]), np.array([aut.initial]))
    index = np.full(fts.n_cells * q_count, -1, dtype=np.int64)
    frontier = cell0 * q_count + init_next
    index[frontier] = np.arange(frontier.size)
    found, counts, targets, transitions, aut_edges = [frontier], [], [], [], []
    n_found, n_edges, checked_at = frontier.size, 0, 0
    seen_accepting, complete = bool(accepting[init_next].any()), True
    while frontier.size:
        start = f_indptr[frontier // q_count]
        owner, tpos = concatenated_ranges(start, f_indptr[frontier // q_count + 1] - start)
        trans = f_order[tpos]
        owner2, nxt, edge = steps.moves(fts.targets[trans], frontier[owner] % q_count)
        dense = fts.targets[trans[owner2]] * q_count + nxt
        fresh = np.unique(dense[index[dense] < 0])
        index[fresh] = np.arange(n_found, n_found + fresh.size)
        n_found += fresh.size
        counts.append(np.bincount(owner[owner2], minlength=frontier.size))
        targets.append(index[dense])
        transitions.append(trans[owner2])
        aut_edges.append(edge)
        found.append(fresh)
        frontier, n_edges = fresh, n_edges + dense.size
        seen_accepting = seen_accepting or bool(accepting[fresh % q_count].any())
        if seen_accepting and frontier.size and n_edges >= 2 * checked_at:
            checked_at = n_edges
            degree = np.concatenate(counts + [np.zeros(frontier.size, dtype=np.int64)])
            indptr = np.concatenate([[0], np.cumsum(degree)])
            succ = np.concatenate(targets)
            graph = sp.csr_matrix((np.ones(succ.size), succ, indptr), shape=(n_found, n_found))
            if parallel:
                graph.sum_duplicates()
            cyclic = on_cycle(scc_labels(graph), np.repeat(np.arange(n_found), degree), succ)
            if (cyclic & accepting[np.concatenate(found) % q_count]).any():
                complete = False
                break
    dense_ids = np.concatenate(found)
    degree = np.concatenate(counts + [np.zeros(n_found - sum(c.size for c in counts), np.int64)])
    empty = np.zeros(0, dtype=np.int64)
    return {
        "cells": dense_ids // q_count,
        "aut_states": dense_ids % q_count,
        "indptr": np.concatenate([[0], np.cumsum(degree)]),
        "targets": np.concatenate(targets + [empty]),
        "transitions": np.concatenate(transitions + [empty]),
        "aut_edges": np.concatenate(aut_edges + [empty]),
        "initial": np.arange(init_next.size),
        "initial_aut_edges": init_edge,
        "complete": complete,
    }


def build_product(
    fts: FTS,
    aut: BuchiAutomaton,
    cell0: int,
    *,
    reachable_only: bool = True,
    stop_at_lasso: bool = False,
) -> Product:
    """Build the product of an FTS and a Büchi automaton from the initial cell ``cell0``.

    Edge ``(c, q) → (c', q')``: an FTS transition ``c → c'`` and an automaton
    edge ``q → q'`` whose guard holds on the label of the TARGET cell ``c'``.
    Initial states ``(cell0, q')``: the automaton's initial edges ``q0 → q'``
    read on the label of ``cell0``.  Atoms of the cell labels that the automaton
    does not know are ignored; automaton atoms absent from a label are false.

    Parameters
    ----------
    fts : FTS
        The finite transition system (its labels hold the robust atom names).
    aut : BuchiAutomaton
        The automaton of φ^ε.
    cell0 : int
        The cell containing the initial state x0.
    reachable_only : bool
        Keep only the states reachable from the initial states (default).  With
        False, every pair ``(c, q)`` is a state, numbered ``q * fts.n_cells + c``.
    stop_at_lasso : bool
        Explore on the fly, breadth first, and stop once the explored part holds
        an accepting state on a cycle (needs ``reachable_only``).  If it stops,
        the result has ``complete = False``: enough for a fast lasso, not for an
        optimal one.  Worth it when a lasso lies close to the start of a large
        product; the level-by-level loop costs more than the one-pass build
        when the lasso spans most of it.

    Returns
    -------
    Product

    Raises
    ------
    ProductError
        Wrong argument types, ``cell0`` not a cell, or ``stop_at_lasso``
        without ``reachable_only``.

    Examples
    --------
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> fts = FTS.from_edges([set(), {"a"}, set()], [(0, 1), (1, 2), (2, 0)])
    >>> see_a = Guard(cubes=(Cube(pos=frozenset({"a"})),))
    >>> other = Guard(cubes=(Cube(neg=frozenset({"a"})),))
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=2, initial=0, accepting=frozenset({1}),
    ...     sources=[0, 0, 1, 1], targets=[0, 1, 0, 1], guards=(other, see_a, other, see_a))
    >>> prod = build_product(fts, aut, 0)
    >>> sorted((int(c), int(q)) for c, q in zip(prod.cells, prod.aut_states))
    [(0, 0), (1, 1), (2, 0)]
    >>> prod.n_edges, [int(c) for c in prod.cells[prod.accepting]]
    (3, [1])
    """
    if not isinstance(fts, FTS) or not isinstance(aut, BuchiAutomaton):
        raise ProductError(
            f"build_product(fts, aut, cell0): expected an FTS and a BuchiAutomaton, got "
            f"{type(fts).__name__} and {type(aut).__name__}"
        )
    if isinstance(cell0, bool) or not isinstance(cell0, int | np.integer):
        raise ProductError(f"build_product: cell0 must be a cell index (int), not {cell0!r}")
    if not 0 <= int(cell0) < fts.n_cells:
        raise ProductError(
            f"build_product: cell0 = {cell0} is not a cell of the FTS (0..{fts.n_cells - 1}); "
            "give the index of the cell containing x0 (fts.cell_of(x0))"
        )
    if stop_at_lasso and not reachable_only:
        raise ProductError(
            "build_product: stop_at_lasso needs reachable_only=True (the full product is "
            "built in one piece)"
        )
    steps = _steps(fts, aut)
    parallel = _has_parallel_transitions(fts)
    if stop_at_lasso:
        parts = _explore_until_lasso(fts, aut, steps, int(cell0), parallel=parallel)
    elif reachable_only:
        parts = _reachable_dense(fts, steps, aut.initial, int(cell0))
    else:
        parts = _dense(fts, steps, aut.initial, int(cell0))
    return Product(fts=fts, aut=aut, cell0=int(cell0), parallel_edges=parallel, **parts)
