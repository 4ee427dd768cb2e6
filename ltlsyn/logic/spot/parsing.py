"""LTL text through Spot: parsing, the paper's checks, negation normal form, renaming.

* formula text → :class:`ParsedLtl` (Spot's canonical text, its negation normal
  form, its atoms by polarity), with the checks the paper's logic needs (no ``X``:
  the logic is over continuous time; no PSL/SERE; a size limit);
* atoms a formula forces false at time 0 (:func:`initially_false_atoms`);
* renaming of NNF literals by polarity (:func:`substitute_literals`), the
  mechanical step of the ε-robust formula.

Limits on the input: a formula may have at most :data:`MAX_FORMULA_CHARS`
characters, :data:`MAX_FORMULA_ATOMS` atoms, and a syntax tree, counted after
rewriting into negation normal form (one node per operator or atom occurrence),
of at most :data:`MAX_FORMULA_NODES` nodes; above them
:class:`~ltlsyn.exceptions.FormulaTooLargeError` is raised before Spot's
translator runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import spot

from ltlsyn.exceptions import (
    FormulaError,
    FormulaSyntaxError,
    FormulaTooLargeError,
    FormulaTypeError,
    UnsupportedOperatorError,
)
from ltlsyn.logic.isolation import Status, can_isolate, run_isolated
from ltlsyn.logic.spot._common import spot_errors

__all__ = [
    "MAX_FORMULA_CHARS",
    "MAX_FORMULA_NODES",
    "MAX_FORMULA_ATOMS",
    "ParsedLtl",
    "parse_ltl",
    "parse_spot",
    "tree_size",
    "initially_false_atoms",
    "substitute_literals",
]


#: Longest formula text accepted (characters).
MAX_FORMULA_CHARS = 10_000
#: Largest formula accepted: nodes of its syntax tree in negation normal form.
MAX_FORMULA_NODES = 500
#: Most atomic propositions a formula may use.
MAX_FORMULA_ATOMS = 64


# Spot's operator names (formula.kindstr()) of the LTL we accept.
_LTL_KINDS = frozenset(
    {"tt", "ff", "ap", "Not", "And", "Or", "Implies", "Equiv", "Xor", "U", "R", "W", "M", "F", "G"}
)
_NEXT_KINDS = frozenset({"X", "strong_X"})
_ACCEPTED_SYNTAX = "F G U R W M ! & | -> <-> xor true false"


@dataclass(frozen=True, kw_only=True)
class ParsedLtl:
    """A formula parsed and checked by Spot (the result of :func:`parse_ltl`).

    Parameters
    ----------
    text : str
        Spot's canonical text of the formula.
    nnf : str
        Spot's text of its negation normal form: ``!`` on atoms only, and
        ``& | U R W M F G true false`` (``-> <-> xor`` are expanded).
    atoms : frozenset of str
        The atomic propositions of the NNF.
    positive, negative : frozenset of str
        Atoms with an occurrence outside / directly under a ``!`` in the NNF.
    n_nodes : int
        Syntax-tree nodes (the larger of the formula's and its NNF's).
    """

    text: str
    nnf: str
    atoms: frozenset[str]
    positive: frozenset[str]
    negative: frozenset[str]
    n_nodes: int

    def __post_init__(self) -> None:
        if self.positive | self.negative != self.atoms or self.n_nodes < 1:
            raise FormulaError(
                f"ParsedLtl {self.text!r}: positive and negative atoms must make up the atoms "
                "and the tree must have a node; build it with parse_ltl()"
            )


def _fold(f: Any, combine: Callable[[Any, list[Any]], Any]) -> Any:
    """Bottom-up fold over a Spot formula's DAG: iterative, shared subformulas once."""
    memo: dict[int, Any] = {}
    stack = [(f, False)]
    while stack:
        g, expanded = stack.pop()
        if g.id() in memo:
            continue
        if expanded:
            memo[g.id()] = combine(g, [memo[c.id()] for c in g])
        else:
            stack.append((g, True))
            stack.extend((c, False) for c in g)
    return memo[f.id()]


def tree_size(f: Any) -> int:
    """Nodes of a Spot formula's syntax tree, shared subformulas counted at each use."""
    return _fold(f, lambda g, sizes: 1 + sum(sizes))


def _check_operator(g: Any, _: list[Any]) -> None:
    """Reject ``X`` and anything that is not LTL, naming the subformula."""
    kind = g.kindstr()
    if kind in _NEXT_KINDS:
        raise UnsupportedOperatorError(
            f"the next operator X (in subformula '{g}') is not supported: the paper's "
            "logic is over continuous time, where 'the next instant' does not exist, so "
            "formulas must be stutter-invariant. Rephrase with U, F or G, e.g. 'F a' or "
            "'b U a' instead of 'X a' (bounded operators such as F[1..3] are rewritten "
            "with X and are rejected too)"
        )
    if kind not in _LTL_KINDS:
        raise UnsupportedOperatorError(
            f"the PSL/SERE construct '{g}' ({kind}) is not supported: write plain LTL "
            f"with {_ACCEPTED_SYNTAX}"
        )


def _syntax_error(text: str, report: str) -> FormulaSyntaxError:
    """Turn Spot's formatted parse errors into one error with a position."""
    position: int | None = None
    width = 1
    reasons: list[str] = []
    for block in report.split("\n\n"):
        lines = block.split("\n")
        if len(lines) < 3 or not lines[0].startswith(">>> "):
            continue
        caret = lines[1]
        if position is None and "^" in caret:
            position = caret.index("^") - 4
            width = caret.count("^")
        reasons.append(" ".join(" ".join(lines[2:]).split()).removeprefix("syntax error, "))
    where = ""
    if position is not None:
        position = min(max(position, 0), len(text))
        snippet = text[position : position + width]
        near = f"near {snippet!r}" if snippet.strip() else "at the end"
        where = f" at position {position} ({near})"
    reason = "; ".join(dict.fromkeys(r for r in reasons if r)) or "not a formula"
    return FormulaSyntaxError(
        f"syntax error in formula {text!r}{where}: {reason}. Use Spot's LTL syntax: "
        f"{_ACCEPTED_SYNTAX}, atoms are region names",
        text=text,
        position=position,
    )


#: Budget of Spot's error report (see :func:`_error_report`).
_REPORT_SECONDS = 5.0
_REPORT_BYTES = 1 << 26


def _format_errors(parsed: Any) -> bytes:
    report = spot.ostringstream()
    parsed.format_errors(report)
    return report.str().encode(errors="replace")


def _error_report(parsed: Any) -> str:
    """Spot's formatted parse errors, made in a child process under a small budget.

    On some inputs (``F[]->``) Spot's parser leaves an error location whose
    end precedes its start, and the report then underlines it with billions of
    carets (tens of seconds, gigabytes).  In a child process that costs at most
    :data:`_REPORT_SECONDS` and :data:`_REPORT_BYTES`; without a report the
    error message simply has no position.
    """
    if not can_isolate():
        return _format_errors(parsed).decode()
    outcome = run_isolated(
        lambda: _format_errors(parsed), seconds=_REPORT_SECONDS, memory_bytes=_REPORT_BYTES
    )
    if outcome.status is not Status.DONE or len(outcome.data) > _REPORT_BYTES // 4:
        return ""
    return outcome.data.decode(errors="replace")


def parse_spot(
    text: Any, *, check_operators: bool = True, max_chars: int | None = MAX_FORMULA_CHARS
) -> Any:
    """Parse ``text`` with Spot's infix parser (never the LBT prefix fallback)."""
    if not isinstance(text, str):
        raise FormulaTypeError(
            f"a formula must be a string such as 'F r1 & G !r2', not {type(text).__name__}"
        )
    if not text.strip():
        raise FormulaSyntaxError(
            "the formula is empty; write an LTL formula over region names, e.g. 'F r1'",
            text=text,
            position=0,
        )
    if max_chars is not None and len(text) > max_chars:
        raise FormulaTooLargeError(
            f"the formula has {len(text)} characters, more than the limit of "
            f"{MAX_FORMULA_CHARS}; split the specification or simplify it"
        )
    one_line = text.replace("\n", " ").replace("\r", " ")  # keeps offsets, one-line report
    with spot_errors(f"parsing {text!r}", FormulaSyntaxError):
        parsed = spot.parse_infix_psl(one_line)
        if parsed.errors:
            raise _syntax_error(text, _error_report(parsed))
        f = parsed.f
    if check_operators:
        _fold(f, _check_operator)
    return f


def _literal_atoms(g: Any, kids: list[tuple[set[str], set[str]]]) -> tuple[set[str], set[str]]:
    """(positive, negative) atoms of an NNF subformula."""
    if g.kindstr() == "ap":
        return {g.ap_name()}, set()
    if g.kindstr() == "Not":
        return set(), {g[0].ap_name()}
    return set().union(*(k[0] for k in kids)), set().union(*(k[1] for k in kids))


def parse_ltl(text: str) -> ParsedLtl:
    """Parse LTL text with Spot and check it against the paper's logic.

    Parameters
    ----------
    text : str
        A formula in Spot's syntax (``F G U R W M ! & | -> <-> xor true false``).

    Returns
    -------
    ParsedLtl
        Canonical text, NNF text, atoms and their polarities in the NNF.

    Raises
    ------
    FormulaTypeError
        ``text`` is not a string.
    FormulaSyntaxError
        Empty text, or Spot cannot parse it (``.position`` is the offending offset).
    UnsupportedOperatorError
        The formula uses ``X`` or a PSL/SERE construct.
    FormulaTooLargeError
        Above :data:`MAX_FORMULA_CHARS` characters, :data:`MAX_FORMULA_NODES` nodes
        or :data:`MAX_FORMULA_ATOMS` atoms.

    Examples
    --------
    >>> p = parse_ltl("!(a U b) & F a")
    >>> p.nnf, sorted(p.positive), sorted(p.negative)
    ('Fa & (!a R !b)', ['a'], ['a', 'b'])
    """
    f = parse_spot(text)
    with spot_errors(f"rewriting {text!r} into negation normal form", FormulaError):
        nnf = spot.negative_normal_form(f)
        n_nodes = max(tree_size(f), tree_size(nnf))
        if n_nodes > MAX_FORMULA_NODES:
            raise FormulaTooLargeError(
                f"the formula has {n_nodes} syntax-tree nodes (in negation normal form), "
                f"more than the limit of {MAX_FORMULA_NODES} that keeps translation fast; "
                "split the specification or avoid nesting <-> and xor, which double in NNF"
            )
        positive, negative = _fold(nnf, _literal_atoms)
    n_atoms = len(positive | negative)
    if n_atoms > MAX_FORMULA_ATOMS:
        raise FormulaTooLargeError(
            f"the formula uses {n_atoms} atoms, more than the limit of {MAX_FORMULA_ATOMS} "
            "(the automaton's letters are sets of atoms); merge regions the formula treats "
            "alike into one region, or split the specification"
        )
    return ParsedLtl(
        text=str(f),
        nnf=str(nnf),
        atoms=frozenset(positive | negative),
        positive=frozenset(positive),
        negative=frozenset(negative),
        n_nodes=n_nodes,
    )


def _required_false(g: Any, kids: list[frozenset[str]]) -> frozenset[str]:
    """Atoms an NNF subformula forces false at the instant it is evaluated."""
    kind = g.kindstr()
    if kind == "Not":
        return frozenset({g[0].ap_name()})
    if kind == "And":
        return frozenset().union(*kids)
    if kind == "Or" or kind in ("U", "W"):  # U, W: the left or the right side holds now
        return frozenset.intersection(*kids)
    if kind == "G":
        return kids[0]
    if kind in ("R", "M"):  # the right side holds now
        return kids[1]
    return frozenset()  # atoms, constants, F (may hold later)


def initially_false_atoms(text: str) -> frozenset[str]:
    """Atoms every word satisfying the formula has false in its FIRST letter (syntactically).

    A sound under-approximation read off the negation normal form: ``!p`` forces
    ``p`` false now, ``&`` unites, ``|``, ``U`` and ``W`` intersect their sides,
    ``G`` keeps, ``R`` and ``M`` take their right side, ``F`` forces nothing.  An
    initial state inside such a region violates the formula at time 0.

    Examples
    --------
    >>> sorted(initially_false_atoms("F goal & G !wall & (!a U b)"))
    ['wall']
    >>> sorted(initially_false_atoms("F G !p & (GF q -> GF r)"))
    []
    """
    f = parse_spot(text, max_chars=None)
    with spot_errors(f"reading {text!r}", FormulaError):
        return _fold(spot.negative_normal_form(f), _required_false)


def substitute_literals(nnf: str, positive: Mapping[str, str], negative: Mapping[str, str]) -> str:
    """Rename the atoms of an NNF formula by polarity; Spot's canonical text of the result.

    Each occurrence of an atom ``p`` not under ``!`` becomes ``positive[p]``, each
    ``!p`` becomes ``!negative[p]``.  This is the mechanical step of the paper's
    construction of φ^ε (:func:`ltlsyn.logic.robustify` chooses the names).

    Examples
    --------
    >>> substitute_literals("!b U a", {"a": "a_in"}, {"b": "b_near"})
    '!b_near U a_in'
    """
    f = parse_spot(nnf, max_chars=None)

    def rename(g: Any) -> Any:
        kind = g.kindstr()
        if kind == "ap":
            return spot.formula.ap(positive[g.ap_name()])
        if kind == "Not":
            if g[0].kindstr() != "ap":
                raise FormulaError(f"substitute_literals: '{nnf}' is not in negation normal form")
            return spot.formula.Not(spot.formula.ap(negative[g[0].ap_name()]))
        return g.map(rename)

    try:
        return str(rename(f))
    except KeyError as exc:
        raise FormulaError(
            f"substitute_literals: no new name for atom {exc.args[0]!r} of '{nnf}'"
        ) from None
