"""An independent LTL evaluator over ultimately periodic words, from the semantics.

Nothing here uses Spot or ltlsyn: it is the yardstick the formula layer is
measured against.  A lasso word ``prefix · cycle^ω`` has *states* ``0 … L-1``
(``L = len(prefix) + len(cycle)``); the state after ``L-1`` is ``len(prefix)``.
From any state, the next ``L`` states of the word visit every state the suffix
will ever visit, so each temporal operator is its textbook definition with the
quantifier over future instants bounded by ``L``:

* ``φ U ψ`` at i  ⇔  ∃k: ψ at i+k and φ at i+m for all m < k
* ``φ R ψ`` at i  ⇔  ∀k: ψ at i+k or φ at i+m for some m < k
* ``φ W ψ`` ⇔ ``(φ U ψ) | G φ``,  ``φ M ψ`` ⇔ ``∃k: φ∧ψ at i+k and ψ at i+m, m < k``
* ``F φ`` ⇔ ∃k: φ at i+k,  ``G φ`` ⇔ ∀k: φ at i+k,  ``X φ`` ⇔ φ at i+1.

Also: hypothesis strategies for random X-free (hence stutter-invariant) formulas
and random lasso words, and rendering of a formula to Spot's syntax.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

from hypothesis import strategies as st

UNARY = ("!", "F", "G", "X")
BINARY = ("&", "|", "->", "<->", "U", "R", "W", "M")
CONSTANTS = ("true", "false")


@dataclass(frozen=True)
class Ltl:
    """A formula node: ``op`` is ``"ap"``, a constant, a unary or a binary operator."""

    op: str
    args: tuple[Ltl, ...] = ()
    name: str = ""

    def __post_init__(self) -> None:
        arity = 0 if self.op in CONSTANTS or self.op == "ap" else 1 if self.op in UNARY else 2
        if self.op not in (*UNARY, *BINARY, *CONSTANTS, "ap") or len(self.args) != arity:
            raise ValueError(f"bad node {self.op!r} with {len(self.args)} operands")

    # Operators, to write formulas in tests: a & b, a | b, ~a.
    def __and__(self, other: Ltl) -> Ltl:
        return Ltl("&", (self, other))

    def __or__(self, other: Ltl) -> Ltl:
        return Ltl("|", (self, other))

    def __invert__(self) -> Ltl:
        return Ltl("!", (self,))


def ap(name: str) -> Ltl:
    return Ltl("ap", name=name)


TRUE, FALSE = Ltl("true"), Ltl("false")


def unary(op: str, a: Ltl) -> Ltl:
    return Ltl(op, (a,))


def binary(op: str, a: Ltl, b: Ltl) -> Ltl:
    return Ltl(op, (a, b))


def atoms_of(f: Ltl) -> frozenset[str]:
    if f.op == "ap":
        return frozenset({f.name})
    return frozenset().union(*(atoms_of(a) for a in f.args))


def has_negation(f: Ltl) -> bool:
    """Whether ``!``, ``->`` or ``<->`` occurs (all put a negation in the NNF)."""
    return f.op in ("!", "->", "<->") or any(has_negation(a) for a in f.args)


@dataclass(frozen=True)
class Lasso:
    """The ultimately periodic word ``prefix · cycle^ω``; a letter is the set of true atoms."""

    prefix: tuple[frozenset[str], ...]
    cycle: tuple[frozenset[str], ...]
    _memo: dict = field(default_factory=dict, compare=False, repr=False, hash=False)

    def __post_init__(self) -> None:
        if not self.cycle:
            raise ValueError("a lasso needs a non-empty cycle")

    @staticmethod
    def of(prefix: Iterable[Iterable[str]], cycle: Iterable[Iterable[str]]) -> Lasso:
        return Lasso(tuple(frozenset(w) for w in prefix), tuple(frozenset(w) for w in cycle))

    @property
    def length(self) -> int:
        return len(self.prefix) + len(self.cycle)

    def letter(self, i: int) -> frozenset[str]:
        p = len(self.prefix)
        return self.prefix[i] if i < p else self.cycle[i - p]

    def succ(self, i: int) -> int:
        return i + 1 if i + 1 < self.length else len(self.prefix)

    def window(self, i: int) -> list[int]:
        """The states at instants i, i+1, …, i+L-1 of the word (every future state)."""
        out = [i]
        while len(out) < self.length:
            out.append(self.succ(out[-1]))
        return out


def holds(f: Ltl, word: Lasso, i: int = 0) -> bool:
    """Whether ``f`` holds at state ``i`` of the lasso word (``i = 0``: the word)."""
    key = (f, i)
    if key in word._memo:
        return word._memo[key]

    def at(g: Ltl, j: int) -> bool:
        return holds(g, word, j)

    op, args = f.op, f.args
    if op == "true":
        value = True
    elif op == "false":
        value = False
    elif op == "ap":
        value = f.name in word.letter(i)
    elif op == "!":
        value = not at(args[0], i)
    elif op == "&":
        value = at(args[0], i) and at(args[1], i)
    elif op == "|":
        value = at(args[0], i) or at(args[1], i)
    elif op == "->":
        value = (not at(args[0], i)) or at(args[1], i)
    elif op == "<->":
        value = at(args[0], i) == at(args[1], i)
    elif op == "X":
        value = at(args[0], word.succ(i))
    else:
        s = word.window(i)
        if op == "F":
            value = any(at(args[0], j) for j in s)
        elif op == "G":
            value = all(at(args[0], j) for j in s)
        else:
            a, b = args
            ks = range(len(s))
            if op == "U":
                value = any(at(b, s[k]) and all(at(a, s[m]) for m in range(k)) for k in ks)
            elif op == "R":
                value = all(at(b, s[k]) or any(at(a, s[m]) for m in range(k)) for k in ks)
            elif op == "W":
                until = any(at(b, s[k]) and all(at(a, s[m]) for m in range(k)) for k in ks)
                value = until or all(at(a, j) for j in s)
            else:  # "M"
                value = any(
                    at(a, s[k]) and at(b, s[k]) and all(at(b, s[m]) for m in range(k)) for k in ks
                )
    word._memo[key] = value
    return value


def evaluate(f: Ltl, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]) -> bool:
    """Whether ``prefix · cycle^ω`` satisfies ``f``."""
    return holds(f, Lasso.of(prefix, cycle))


def to_spot(f: Ltl) -> str:
    """Spot syntax, fully parenthesized (atoms are double-quoted unless plain names)."""
    if f.op in CONSTANTS:
        return f.op
    if f.op == "ap":
        plain = f.name.isidentifier() and f.name.islower() and f.name not in ("xor",)
        return f.name if plain else '"' + f.name + '"'
    if f.op in UNARY:
        return f"{f.op}({to_spot(f.args[0])})"
    return f"(({to_spot(f.args[0])}) {f.op} ({to_spot(f.args[1])}))"


def all_lassos(atoms: Sequence[str], *, max_prefix: int, max_cycle: int) -> Iterator[Lasso]:
    """Every lasso over ``atoms`` with prefix length 0..max_prefix, cycle 1..max_cycle."""
    alphabet = [
        frozenset(c) for r in range(len(atoms) + 1) for c in itertools.combinations(atoms, r)
    ]
    for p, c in itertools.product(range(max_prefix + 1), range(1, max_cycle + 1)):
        for prefix in itertools.product(alphabet, repeat=p):
            for cycle in itertools.product(alphabet, repeat=c):
                yield Lasso(prefix, cycle)


# ---------------------------------------------------------------------------- strategies

ATOMS = ("a", "b", "c")


def formulas(
    atoms: Sequence[str] = ATOMS, *, negation: bool = True, max_depth: int = 4
) -> st.SearchStrategy[Ltl]:
    """Random X-free formulas over ``atoms``, nested up to ``max_depth`` operators deep.

    Without ``negation``, no ``!``, ``->`` or ``<->`` occurs.  Leaves are mostly atoms
    (constants are rare: Spot folds them away).
    """
    leaves = [ap(a) for a in atoms] * 4 + [TRUE, FALSE]
    unaries = ("!", "F", "G") if negation else ("F", "G")
    binaries = BINARY if negation else ("&", "|", "U", "R", "W", "M")

    @st.composite
    def tree(draw: st.DrawFn, depth: int) -> Ltl:
        if depth == 0 or draw(st.integers(0, 5)) == 0:
            return draw(st.sampled_from(leaves))
        if draw(st.integers(0, 2)) == 0:
            return unary(draw(st.sampled_from(unaries)), draw(tree(depth - 1)))
        op = draw(st.sampled_from(binaries))
        return binary(op, draw(tree(depth - 1)), draw(tree(depth - 1)))

    return st.integers(min(2, max_depth), max_depth).flatmap(tree)


def letters(atoms: Sequence[str] = ATOMS) -> st.SearchStrategy[frozenset[str]]:
    return st.frozensets(st.sampled_from(list(atoms)))


def lassos(
    atoms: Sequence[str] = ATOMS, *, max_prefix: int = 3, max_cycle: int = 3
) -> st.SearchStrategy[Lasso]:
    """Random lasso words over ``atoms``."""
    return st.builds(
        lambda p, c: Lasso(tuple(p), tuple(c)),
        st.lists(letters(atoms), max_size=max_prefix),
        st.lists(letters(atoms), min_size=1, max_size=max_cycle),
    )
