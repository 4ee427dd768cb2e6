"""Büchi automata with state-based acceptance, as plain data of ours.

A :class:`BuchiAutomaton` is produced from a formula by
:func:`ltlsyn.spot_adapter.translate` (Spot does the translation); this module
holds the data and the fast evaluation of edge guards on cell labels.

A *label* is a ``frozenset`` of atom names: the atoms true in a cell.  A guard
is a disjunction of cubes; a :class:`Cube` holds the atoms that must be true
and those that must be false.  Thousands of cells share a handful of labels, so
:meth:`BuchiAutomaton.edge_mask` caches its answer per label.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlsyn.exceptions import AutomatonError

__all__ = ["Cube", "Guard", "BuchiAutomaton"]


@dataclass(frozen=True, kw_only=True)
class Cube:
    """A conjunction of literals: every atom of ``pos`` true, every atom of ``neg`` false."""

    pos: frozenset[str] = frozenset()
    neg: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", frozenset(self.pos))
        object.__setattr__(self, "neg", frozenset(self.neg))
        if self.pos & self.neg:
            raise AutomatonError(
                f"cube requires {sorted(self.pos & self.neg)} both true and false; drop it instead"
            )

    def holds(self, label: frozenset[str]) -> bool:
        """Whether the cube is true when exactly the atoms of ``label`` are true."""
        return self.pos <= label and not (self.neg & label)

    def __str__(self) -> str:
        lits = sorted(self.pos) + [f"!{a}" for a in sorted(self.neg)]
        return " & ".join(lits) if lits else "true"


@dataclass(frozen=True, kw_only=True)
class Guard:
    """A disjunction of :class:`Cube`; no cubes means ``false``."""

    cubes: tuple[Cube, ...] = ()

    def holds(self, label: frozenset[str]) -> bool:
        """Whether the guard is true on ``label``."""
        return any(c.holds(label) for c in self.cubes)

    @property
    def atoms(self) -> frozenset[str]:
        """Atoms the guard mentions."""
        out: set[str] = set()
        for c in self.cubes:
            out |= c.pos | c.neg
        return frozenset(out)

    def __str__(self) -> str:
        if not self.cubes:
            return "false"
        if len(self.cubes) == 1:
            return str(self.cubes[0])
        return " | ".join(f"({c})" if (c.pos or c.neg) else "true" for c in self.cubes)


@dataclass(frozen=True, kw_only=True, eq=False)
class BuchiAutomaton:
    """A Büchi automaton with state-based acceptance.

    Parameters
    ----------
    atoms : tuple of str
        The atomic propositions, in Spot's order.
    n_states : int
        States are ``0 … n_states-1``.
    initial : int
        The initial state.
    accepting : frozenset of int
        Accepting states (visited infinitely often on an accepted word).
    sources, targets : array_like of int
        Edge ``k`` goes from ``sources[k]`` to ``targets[k]``.
    guards : tuple of Guard
        ``guards[k]`` is the letter condition of edge ``k``.
    hoa : str
        The automaton in HOA format, as Spot printed it.
    formula : str
        The formula it was translated from (Spot syntax).

    Notes
    -----
    A word ``w0 w1 …`` is accepted when there is a run ``q0 q1 …`` with
    ``q0 = initial``, an edge ``q_i → q_{i+1}`` whose guard holds on ``w_i`` for
    each ``i``, and infinitely many ``q_i`` accepting.

    Examples
    --------
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos={"a"}),)),))
    >>> aut.edge_mask(frozenset({"a"})).tolist(), aut.edge_mask(frozenset()).tolist()
    ([True], [False])
    """

    atoms: tuple[str, ...]
    n_states: int
    initial: int
    accepting: frozenset[int]
    sources: np.ndarray
    targets: np.ndarray
    guards: tuple[Guard, ...]
    hoa: str = ""
    formula: str = ""
    _cache: dict[frozenset[str], np.ndarray] = field(
        init=False, repr=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        src = np.array(self.sources, dtype=np.int64).reshape(-1)
        dst = np.array(self.targets, dtype=np.int64).reshape(-1)
        guards = tuple(self.guards)
        if not (src.size == dst.size == len(guards)):
            raise AutomatonError(
                f"automaton: {src.size} sources, {dst.size} targets, {len(guards)} guards; "
                "give one of each per edge"
            )
        n = int(self.n_states)
        if n < 1 or not 0 <= int(self.initial) < n:
            raise AutomatonError(f"automaton: initial state {self.initial} not in 0..{n - 1}")
        if src.size and (min(src.min(), dst.min()) < 0 or max(src.max(), dst.max()) >= n):
            raise AutomatonError(f"automaton: an edge names a state outside 0..{n - 1}")
        acc = frozenset(int(q) for q in self.accepting)
        if any(not 0 <= q < n for q in acc):
            raise AutomatonError(f"automaton: an accepting state is outside 0..{n - 1}")
        src.flags.writeable = False
        dst.flags.writeable = False
        object.__setattr__(self, "sources", src)
        object.__setattr__(self, "targets", dst)
        object.__setattr__(self, "guards", guards)
        object.__setattr__(self, "accepting", acc)
        object.__setattr__(self, "atoms", tuple(self.atoms))
        object.__setattr__(self, "n_states", n)
        object.__setattr__(self, "initial", int(self.initial))

    @property
    def n_edges(self) -> int:
        """Number of edges."""
        return int(self.sources.size)

    @property
    def accepting_mask(self) -> np.ndarray:
        """Boolean array over states, true on accepting states."""
        mask = np.zeros(self.n_states, dtype=bool)
        mask[list(self.accepting)] = True
        return mask

    def edge_mask(self, label: Iterable[str]) -> np.ndarray:
        """Boolean array over edges: which guards hold on ``label``.

        Atoms of ``label`` the automaton does not know are ignored.  The result
        is cached per distinct label (read-only array).
        """
        key = frozenset(label) & frozenset(self.atoms)
        hit = self._cache.get(key)
        if hit is None:
            hit = np.fromiter((g.holds(key) for g in self.guards), dtype=bool, count=len(self.guards))
            hit.flags.writeable = False
            self._cache[key] = hit
        return hit

    def successors(self, state: int, label: Iterable[str]) -> np.ndarray:
        """States reachable from ``state`` in one step reading ``label``."""
        mask = self.edge_mask(label) & (self.sources == state)
        return np.unique(self.targets[mask])

    def accepts_lasso(self, prefix: list[Any], cycle: list[Any]) -> bool:
        """Whether the ultimately periodic word ``prefix · cycle^ω`` is accepted.

        Each letter is a label (an iterable of true atoms).  Decided on the
        product of the automaton with the lasso's positions: a reachable
        accepting product state lying on a cycle.  Used to cross-check Spot's
        own word acceptance, not as the primary check.
        """
        if not cycle:
            raise AutomatonError("accepts_lasso: the cycle of a lasso word must not be empty")
        word = [frozenset(w) for w in prefix] + [frozenset(w) for w in cycle]
        p, L = len(prefix), len(word)

        def nxt(i: int) -> int:
            return i + 1 if i + 1 < L else p

        succ: dict[tuple[int, int], list[tuple[int, int]]] = {}
        start = (self.initial, 0)
        stack, seen = [start], {start}
        while stack:
            q, i = stack.pop()
            out = [(int(r), nxt(i)) for r in self.successors(q, word[i])]
            succ[(q, i)] = out
            for s in out:
                if s not in seen:
                    seen.add(s)
                    stack.append(s)
        for acc in (s for s in seen if s[0] in self.accepting):
            stack, back = list(succ[acc]), set()
            while stack:
                s = stack.pop()
                if s == acc:
                    return True
                if s not in back:
                    back.add(s)
                    stack.extend(succ[s])
        return False
