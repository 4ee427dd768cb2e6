"""Büchi automata with state-based acceptance, as plain data of ours.

A :class:`BuchiAutomaton` is produced from a formula by
:func:`ltlsyn.logic.translate` (Spot does the translation); this module
holds the data and the fast evaluation of edge guards on cell labels.

A *label* is a ``frozenset`` of atom names: the atoms true in a cell.  A guard
is a disjunction of cubes; a :class:`Cube` holds the atoms that must be true
and those that must be false.  Thousands of cells share a handful of labels, so
:meth:`BuchiAutomaton.edge_mask` caches its answer per label.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ltlsyn.exceptions import AutomatonError

__all__ = ["Cube", "Guard", "BuchiAutomaton", "label_of", "automaton_to_dot"]


def label_of(letter: Iterable[str], *, where: str = "a letter") -> frozenset[str]:
    """A letter (the atoms true at one step) as a ``frozenset`` of atom names.

    Parameters
    ----------
    letter : iterable of str
        The true atoms, e.g. ``{"r1_in"}``; an empty iterable means all false.
    where : str
        Names the letter in error messages, e.g. ``"letter 2 of the cycle"``.

    Raises
    ------
    AutomatonError
        ``letter`` is a single string (ambiguous: ``"ab"`` would be read as
        ``{"a", "b"}``) or holds something other than strings.

    Examples
    --------
    >>> sorted(label_of(["r1_in", "r2_near"]))
    ['r1_in', 'r2_near']
    """
    if isinstance(letter, str):
        raise AutomatonError(
            f"{where} is the string {letter!r}; give a set of atom names such as {{{letter!r}}}"
        )
    try:
        label = frozenset(letter)
    except TypeError:
        raise AutomatonError(
            f"{where} is {type(letter).__name__}, not a set of atom names such as {{'r1_in'}}"
        ) from None
    bad = [a for a in label if not isinstance(a, str)]
    if bad:
        raise AutomatonError(f"{where} holds {bad[0]!r}, which is not an atom name (a string)")
    return label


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
    _cache: dict[frozenset[str], np.ndarray] = field(init=False, repr=False, default_factory=dict)

    def __repr__(self) -> str:
        acc = len(self.accepting)
        return (
            f"BuchiAutomaton({self.formula!r}: {self.n_states} states, {self.n_edges} edges, "
            f"{acc} accepting)"
        )

    def to_networkx(self) -> Any:
        """The automaton as a ``networkx.MultiDiGraph`` of states and guarded edges.

        Nodes are states (``initial``, ``accepting``), edges automaton edges (key:
        the edge id; ``guard``: its text; ``cubes``: the guard as a disjunction of
        ``[positive atoms, negated atoms]``).

        Examples
        --------
        >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
        ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos=frozenset({"a"})),)),))
        >>> g = aut.to_networkx()
        >>> g.nodes[0], g.edges[0, 0, 0]["cubes"]
        ({'initial': True, 'accepting': True}, [[['a'], []]])
        """
        import networkx as nx  # type: ignore[import-untyped]

        g = nx.MultiDiGraph(name="automaton", atoms=list(self.atoms), formula=self.formula)
        for q in range(self.n_states):
            g.add_node(q, initial=q == self.initial, accepting=q in self.accepting)
        pairs = zip(self.sources.tolist(), self.targets.tolist(), strict=True)
        for k, (s, t) in enumerate(pairs):
            cubes = [[sorted(c.pos), sorted(c.neg)] for c in self.guards[k].cubes]
            g.add_edge(s, t, key=k, guard=str(self.guards[k]), cubes=cubes)
        return g

    def _repr_html_(self) -> str:
        """Jupyter: the states and guarded edges as a table.

        Spot's drawing: :func:`ltlsyn.logic.spot.automaton_svg`.
        """
        import html

        rows = "".join(
            f"<tr><td>{s}{' (initial)' if s == self.initial else ''}"
            f"{' accepting' if s in self.accepting else ''}</td><td>{t}</td>"
            f"<td><code>{html.escape(str(g))}</code></td></tr>"
            for s, t, g in zip(
                self.sources.tolist(), self.targets.tolist(), self.guards, strict=True
            )
        )
        head = f"<p>Büchi automaton of <code>{html.escape(self.formula)}</code></p>"
        return head + "<table><tr><th>from</th><th>to</th><th>guard</th></tr>" + rows + "</table>"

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
        stray = set().union(*(g.atoms for g in guards)) - set(self.atoms)
        if stray:
            raise AutomatonError(
                f"automaton: guards mention {sorted(stray)}, which are not in atoms "
                f"{list(self.atoms)}; add them to atoms"
            )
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
            holds = (g.holds(key) for g in self.guards)
            hit = np.fromiter(holds, dtype=bool, count=len(self.guards))
            hit.flags.writeable = False
            self._cache[key] = hit
        return hit

    def successors(self, state: int, label: Iterable[str]) -> np.ndarray:
        """States reachable from ``state`` in one step reading ``label``.

        Examples
        --------
        >>> aut = BuchiAutomaton(atoms=("a",), n_states=2, initial=0, accepting=frozenset({1}),
        ...     sources=[0, 0], targets=[0, 1], guards=(Guard(), Guard(cubes=(Cube(pos={"a"}),))))
        >>> aut.successors(0, {"a"}).tolist(), aut.successors(1, {"a"}).tolist()
        ([1], [])
        """
        mask = self.edge_mask(label) & (self.sources == state)
        return np.unique(self.targets[mask])

    def language_is_empty(self) -> bool:
        """Whether the automaton accepts no word at all.

        True when no accepting state on a cycle is reachable from the initial state
        along edges whose guard is not ``false``.

        Examples
        --------
        >>> a = Guard(cubes=(Cube(pos={"a"}),))
        >>> BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
        ...     sources=[0], targets=[0], guards=(a,)).language_is_empty()
        False
        >>> BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset(),
        ...     sources=[0], targets=[0], guards=(a,)).language_is_empty()
        True
        """
        succ: dict[int, list[int]] = {q: [] for q in range(self.n_states)}
        for s, t, g in zip(self.sources.tolist(), self.targets.tolist(), self.guards, strict=True):
            if g.cubes:
                succ[s].append(t)

        def reach(roots: list[int]) -> set[int]:
            seen, stack = set(roots), list(roots)
            while stack:
                for r in succ[stack.pop()]:
                    if r not in seen:
                        seen.add(r)
                        stack.append(r)
            return seen

        reachable = reach([self.initial])
        return not any(q in reach(succ[q]) for q in self.accepting if q in reachable)

    def accepts_lasso(
        self, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]
    ) -> bool:
        """Whether the ultimately periodic word ``prefix · cycle^ω`` is accepted.

        Each letter is a label (an iterable of true atoms).  Decided on the
        product of the automaton with the lasso's positions: a reachable
        accepting product state lying on a cycle.  Used to cross-check Spot's
        own word acceptance, not as the primary check.

        Examples
        --------
        >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
        ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos={"a"}),)),))
        >>> aut.accepts_lasso([{"a"}], [{"a"}]), aut.accepts_lasso([], [{"a"}, set()])
        (True, False)
        """
        if not cycle:
            raise AutomatonError("accepts_lasso: the cycle of a lasso word must not be empty")
        word = [label_of(w, where=f"letter {i} of the prefix") for i, w in enumerate(prefix)]
        word += [label_of(w, where=f"letter {i} of the cycle") for i, w in enumerate(cycle)]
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


def _dot_text(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def automaton_to_dot(aut: BuchiAutomaton) -> str:
    """DOT text of an automaton: accepting states double-circled, guards on edges.

    Render it with Graphviz, e.g. ``dot -Tsvg buchi.dot -o buchi.svg``.

    Examples
    --------
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos={"a"}),)),))
    >>> print(automaton_to_dot(aut))  # doctest: +NORMALIZE_WHITESPACE
    digraph buchi {
      rankdir=LR;
      node [shape=circle];
      init [shape=point, label=""];
      init -> 0;
      0 [shape=doublecircle];
      0 -> 0 [label="a"];
    }
    """
    if not isinstance(aut, BuchiAutomaton):
        raise AutomatonError(f"automaton_to_dot needs a BuchiAutomaton, not {type(aut).__name__}")
    lines = ["digraph buchi {", "  rankdir=LR;"]
    if aut.formula:
        lines.append(f"  label={_dot_text(aut.formula)}; labelloc=t;")
    lines += ["  node [shape=circle];", '  init [shape=point, label=""];']
    lines.append(f"  init -> {aut.initial};")
    lines += [f"  {q} [shape=doublecircle];" for q in sorted(aut.accepting)]
    for src, dst, guard in zip(aut.sources, aut.targets, aut.guards, strict=True):
        lines.append(f"  {src} -> {dst} [label={_dot_text(str(guard))}];")
    lines.append("}")
    return "\n".join(lines)
