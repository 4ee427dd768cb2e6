"""A reader for the HOA automata in ``controller.json`` (Büchi, explicit labels).

Enough of the Hanoi Omega-Automata format for what Spot writes for a Büchi
automaton: ``States``, ``Start``, ``AP``, ``Acceptance: 1 Inf(0)``, state-based
(``State: q {0}``) or transition-based (``[…] q' {0}``) marks, and labels over
``t``, ``f``, AP indices, ``!``, ``&``, ``|`` and parentheses.  Written here so that
the certificate check needs no Spot.

Examples
--------
>>> text = '''HOA: v1
... States: 1
... Start: 0
... AP: 1 "a"
... Acceptance: 1 Inf(0)
... --BODY--
... State: 0 {0}
... [0] 0
... --END--'''
>>> aut = read_hoa(text)
>>> aut.successors(0, {"a"}), aut.successors(0, set()), aut.accepting_state(0)
([(0, False)], [], True)
"""

from __future__ import annotations

import re
from collections.abc import Callable, Collection
from dataclasses import dataclass

from ltlsyn.exceptions import BundleError

__all__ = ["HoaAutomaton", "read_hoa"]

Label = Callable[[Collection[str]], bool]


@dataclass(frozen=True, kw_only=True)
class HoaAutomaton:
    """States ``0 … n−1``, the initial one, the atoms and the labelled edges."""

    n_states: int
    initial: int
    atoms: tuple[str, ...]
    state_marks: frozenset[int]
    edges: tuple[tuple[int, Label, int, bool], ...]  # (source, label, target, marked)

    def accepting_state(self, state: int) -> bool:
        """Whether ``state`` carries the acceptance mark."""
        return state in self.state_marks

    def successors(self, state: int, letter: Collection[str]) -> list[tuple[int, bool]]:
        """``(target, marked)`` of the edges leaving ``state`` whose label holds on ``letter``."""
        return [(dst, acc) for src, lab, dst, acc in self.edges if src == state and lab(letter)]


_TOKEN = re.compile(r"\s*(\d+|t|f|!|&|\||\(|\))")


def _label(text: str, atoms: tuple[str, ...]) -> Label:
    tokens = _TOKEN.findall(text)
    if "".join(tokens) != re.sub(r"\s+", "", text):
        raise BundleError(f"controller.json: automaton label [{text}] is not a boolean formula")
    pos = 0

    def peek() -> str | None:
        return tokens[pos] if pos < len(tokens) else None

    def take() -> str:
        nonlocal pos
        pos += 1
        return tokens[pos - 1]

    def disj() -> Label:
        parts = [conj()]
        while peek() == "|":
            take()
            parts.append(conj())
        return parts[0] if len(parts) == 1 else (lambda w: any(p(w) for p in parts))

    def conj() -> Label:
        parts = [unary()]
        while peek() == "&":
            take()
            parts.append(unary())
        return parts[0] if len(parts) == 1 else (lambda w: all(p(w) for p in parts))

    def unary() -> Label:
        tok = take()
        if tok == "!":
            inner = unary()
            return lambda w: not inner(w)
        if tok == "(":
            inner = disj()
            if take() != ")":
                raise BundleError(f"controller.json: unbalanced label [{text}]")
            return inner
        if tok == "t":
            return lambda w: True
        if tok == "f":
            return lambda w: False
        index = int(tok)
        if index >= len(atoms):
            raise BundleError(f"controller.json: label [{text}] names AP {index} of {len(atoms)}")
        name = atoms[index]
        return lambda w: name in w

    result = disj()
    if pos != len(tokens):
        raise BundleError(f"controller.json: trailing text in label [{text}]")
    return result


def read_hoa(text: str) -> HoaAutomaton:
    """Parse ``text`` (see the module docstring); malformed: a :class:`BundleError`."""
    header, _, body = text.partition("--BODY--")
    fields: dict[str, str] = {}
    for line in header.splitlines():
        key, sep, value = line.partition(":")
        if sep:
            fields[key.strip()] = value.strip()
    try:
        n_states = int(fields["States"])
        initial = int(fields["Start"])
        ap = fields["AP"]
    except (KeyError, ValueError):
        raise BundleError(
            "controller.json: the automaton's HOA lacks States, Start or AP"
        ) from None
    if fields.get("Acceptance", "").replace(" ", "") != "1Inf(0)":
        raise BundleError("controller.json: the automaton must be Büchi (Acceptance: 1 Inf(0))")
    atoms = tuple(re.findall(r'"([^"]*)"', ap))
    if not ap.split() or int(ap.split()[0]) != len(atoms):
        raise BundleError("controller.json: the automaton's AP line is malformed")
    marks: set[int] = set()
    edges: list[tuple[int, Label, int, bool]] = []
    state = -1
    for raw in body.replace("--END--", "").splitlines():
        line = raw.strip()
        if not line:
            continue
        m = re.fullmatch(r'State:\s*(\d+)(?:\s+"[^"]*")?\s*(\{[\d\s]*\})?', line)
        if m:
            state = int(m.group(1))
            if m.group(2) and "0" in m.group(2)[1:-1].split():
                marks.add(state)
            continue
        e = re.fullmatch(r"\[([^\]]*)\]\s*(\d+)\s*(\{[\d\s]*\})?", line)
        if not e or state < 0:
            raise BundleError(f"controller.json: cannot read the automaton line {line!r}")
        marked = bool(e.group(3)) and "0" in e.group(3)[1:-1].split()
        edges.append((state, _label(e.group(1), atoms), int(e.group(2)), marked))
    if not 0 <= initial < n_states:
        raise BundleError("controller.json: the automaton's Start is not a state")
    if any(not (0 <= src < n_states and 0 <= dst < n_states) for src, _, dst, _ in edges):
        raise BundleError("controller.json: an automaton edge leaves or enters no state")
    return HoaAutomaton(
        n_states=n_states,
        initial=initial,
        atoms=atoms,
        state_marks=frozenset(marks),
        edges=tuple(edges),
    )
