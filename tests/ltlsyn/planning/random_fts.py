"""Small random FTSs and Büchi automata, and brute-force references for the discrete layer.

The references here use nothing of ``ltlsyn.planning.product`` / ``ltlsyn.planning.lasso``: plain
Python loops over the FTS transitions and automaton edges (guards evaluated by
their cubes), a naive reachability search, and Floyd–Warshall on a dense
matrix over all pairs ``(cell, q)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

from abstraction.certify.fts import FTS
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from tests.reference.ltl import ATOMS

State = tuple[int, int]


def guard_holds(guard: Guard, label: frozenset[str]) -> bool:
    """A guard on a label, from its cubes (atoms outside the label are false)."""
    return any(c.pos <= label and not (c.neg & label) for c in guard.cubes)


@st.composite
def fts_systems(
    draw: st.DrawFn,
    atoms: Sequence[str] = ATOMS,
    *,
    max_cells: int = 6,
    parallel: bool = True,
) -> FTS:
    """A random labelled graph with integer centres; sometimes parallel transitions."""
    n = draw(st.integers(1, max_cells))
    labels = [draw(st.frozensets(st.sampled_from(list(atoms)))) for _ in range(n)]
    pairs = st.tuples(st.integers(0, n - 1), st.integers(0, n - 1))
    edges = draw(st.lists(pairs, max_size=3 * n, unique=not parallel))
    centres = draw(
        st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=n, max_size=n)
    )
    return FTS.from_edges(labels, edges, centres=np.array(centres, dtype=float))


def grid_fts(n_rows: int, n_cols: int, label_of: Callable[[int, int], frozenset[str]]) -> FTS:
    """A 4-connected grid with a self-loop on every cell; cell ``r * n_cols + c`` at (c, r)."""
    index = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    sources, targets = [index.ravel()], [index.ravel()]
    for a, b in ((index[:, :-1], index[:, 1:]), (index[:-1, :], index[1:, :])):
        sources += [a.ravel(), b.ravel()]
        targets += [b.ravel(), a.ravel()]
    rows, cols = np.divmod(np.arange(n_rows * n_cols), n_cols)
    return FTS(
        labels=tuple(label_of(r, c) for r, c in zip(rows.tolist(), cols.tolist(), strict=True)),
        sources=np.concatenate(sources),
        targets=np.concatenate(targets),
        centres=np.stack([cols, rows], axis=1).astype(float),
    )


@st.composite
def cubes(draw: st.DrawFn, atoms: Sequence[str] = ATOMS) -> Cube:
    pos = draw(st.frozensets(st.sampled_from(list(atoms)), max_size=2))
    rest = [a for a in atoms if a not in pos]
    neg = draw(st.frozensets(st.sampled_from(rest), max_size=2)) if rest else frozenset()
    return Cube(pos=pos, neg=neg)


@st.composite
def buchi_automata(
    draw: st.DrawFn, atoms: Sequence[str] = ATOMS, *, max_states: int = 4
) -> BuchiAutomaton:
    """A random nondeterministic automaton: repeated pairs, false guards, dead states."""
    n = draw(st.integers(1, max_states))
    n_edges = draw(st.integers(0, 3 * n))
    sources = [draw(st.integers(0, n - 1)) for _ in range(n_edges)]
    targets = [draw(st.integers(0, n - 1)) for _ in range(n_edges)]
    guards = tuple(
        Guard(cubes=tuple(draw(st.lists(cubes(atoms), max_size=2)))) for _ in range(n_edges)
    )
    accepting = draw(st.frozensets(st.integers(0, n - 1)))
    return BuchiAutomaton(
        atoms=tuple(atoms),
        n_states=n,
        initial=draw(st.integers(0, n - 1)),
        accepting=accepting,
        sources=sources,
        targets=targets,
        guards=guards,
    )


@dataclass(frozen=True, kw_only=True)
class BruteProduct:
    """The product enumerated by loops: initial states, edges (with a cost), accepting."""

    initial: frozenset[State]
    edges: frozenset[tuple[State, State]]
    cost: dict[tuple[State, State], float]
    accepting: frozenset[State]
    states: tuple[State, ...]

    def reachable(self) -> set[State]:
        seen, stack = set(self.initial), list(self.initial)
        succ: dict[State, list[State]] = {}
        for u, v in self.edges:
            succ.setdefault(u, []).append(v)
        while stack:
            for v in succ.get(stack.pop(), []):
                if v not in seen:
                    seen.add(v)
                    stack.append(v)
        return seen

    def on_cycle(self, s: State) -> bool:
        succ: dict[State, list[State]] = {}
        for u, v in self.edges:
            succ.setdefault(u, []).append(v)
        seen, stack = set(), list(succ.get(s, []))
        while stack:
            u = stack.pop()
            if u == s:
                return True
            if u not in seen:
                seen.add(u)
                stack.extend(succ.get(u, []))
        return False

    def has_lasso(self) -> bool:
        return any(s in self.accepting and self.on_cycle(s) for s in self.reachable())

    def optimal_cost(self) -> float:
        """min over accepting s of D(s) + C(s), by Floyd–Warshall on all (cell, q)."""
        index = {s: i for i, s in enumerate(self.states)}
        n = len(self.states)
        dist = np.full((n, n), np.inf)
        np.fill_diagonal(dist, 0.0)
        weight = np.full((n, n), np.inf)
        for (u, v), w in self.cost.items():
            weight[index[u], index[v]] = min(weight[index[u], index[v]], w)
            dist[index[u], index[v]] = min(dist[index[u], index[v]], w)
        for k in range(n):
            dist = np.minimum(dist, dist[:, k : k + 1] + dist[k : k + 1, :])
        best = np.inf
        for s in self.accepting:
            i = index[s]
            prefix = min((dist[index[q], i] for q in self.initial), default=np.inf)
            cycle = np.min(weight[i, :] + dist[:, i])
            best = min(best, prefix + cycle)
        return float(best)


def brute_product(
    fts: FTS, aut: BuchiAutomaton, cell0: int, transition_cost: Sequence[float]
) -> BruteProduct:
    """Every ``(c,q) → (c',q')``: an FTS transition and an edge whose guard holds on label(c')."""
    initial = {
        (cell0, int(q2))
        for q, q2, g in zip(aut.sources, aut.targets, aut.guards, strict=True)
        if q == aut.initial and guard_holds(g, fts.labels[cell0])
    }
    cost: dict[tuple[State, State], float] = {}
    for e, (c, c2) in enumerate(zip(fts.sources.tolist(), fts.targets.tolist(), strict=True)):
        for q, q2, g in zip(aut.sources.tolist(), aut.targets.tolist(), aut.guards, strict=True):
            if guard_holds(g, fts.labels[c2]):
                key = ((c, q), (c2, q2))
                cost[key] = min(cost.get(key, np.inf), float(transition_cost[e]))
    states = tuple(itertools.product(range(fts.n_cells), range(aut.n_states)))
    return BruteProduct(
        initial=frozenset(initial),
        edges=frozenset(cost),
        cost=cost,
        accepting=frozenset(s for s in states if s[1] in aut.accepting),
        states=states,
    )
