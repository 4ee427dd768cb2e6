"""Every call into Spot (``import spot``) lives here; nothing else in ltlsyn imports it.

The adapter speaks Spot on one side and plain ltlsyn data on the other:

* formula text → :class:`ParsedLtl` (Spot's canonical text, its negation normal
  form, its atoms by polarity), with the checks the paper's logic needs (no ``X``:
  the logic is over continuous time; no PSL/SERE; a size limit);
* renaming of NNF literals by polarity (:func:`substitute_literals`), the
  mechanical step of the ε-robust formula;
* formula → :class:`~ltlsyn.automaton.BuchiAutomaton` with state-based Büchi
  acceptance (:func:`translate`), HOA text → automaton (:func:`load_hoa`);
* word acceptance, equivalence, emptiness of an intersection and stutter
  invariance, decided by Spot (:func:`accepts_word`, :func:`are_equivalent`,
  :func:`hoa_intersects`, :func:`is_stutter_invariant`).

Spot's exceptions never escape: they are re-raised as :mod:`ltlsyn.exceptions`
classes.  All Spot objects share one BDD dictionary (:data:`_DICT`).

Limits on the input: a formula may have at most :data:`MAX_FORMULA_CHARS`
characters, :data:`MAX_FORMULA_ATOMS` atoms, and a syntax tree, counted after
rewriting into negation normal form (one node per operator or atom occurrence),
of at most :data:`MAX_FORMULA_NODES` nodes; above them
:class:`~ltlsyn.exceptions.FormulaTooLargeError` is raised before Spot's
translator runs.

Bounded translation.  Those limits bound the input, not the translator, whose
worst case is exponential: on a conjunction of four fairness implications
``GF p -> GF q`` (33 nodes) Spot's high-effort translation runs for minutes
(its simulation-based reductions), while the low-effort one answers in 20 ms.
So :func:`translate` works within a :class:`TranslationBudget`: a formula of at
most :data:`INLINE_NODES` nodes is translated in this process at high effort
(at most tens of milliseconds over about 1,300 random formulas of that size,
``python -m benchmarks.translation``); a larger one is
translated at high effort in a child process (:mod:`ltlsyn.isolation`) for at
most ``high_effort_seconds``, then, if that did not finish, at low effort
(:data:`FALLBACK_OPTIONS`: same language, possibly more states) for at most
``fallback_seconds``; if neither finishes, :class:`FormulaTooLargeError` says so.
Both attempts give state-based Büchi automata of the formula's language.  The
conversion to our data is bounded too: at most :data:`MAX_AUTOMATON_EDGES` edges
and :data:`MAX_GUARD_CUBES` cubes per guard.  ``python -m benchmarks.translation``
measures the choices.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import spot
from spot import buddy

from ltlsyn.automaton import BuchiAutomaton, Cube, Guard, automaton_to_dot, label_of
from ltlsyn.budget import DEFAULT_BUDGET, Effort, Translation, TranslationBudget
from ltlsyn.exceptions import (
    AutomatonError,
    FormulaError,
    FormulaSyntaxError,
    FormulaTooLargeError,
    FormulaTypeError,
    LtlsynError,
    UnsupportedOperatorError,
)
from ltlsyn.isolation import Status, can_isolate, run_isolated

if TYPE_CHECKING:
    from ltlsyn.formula import Formula
    from ltlsyn.robust import RobustFormula

__all__ = [
    "MAX_FORMULA_CHARS",
    "MAX_FORMULA_NODES",
    "MAX_FORMULA_ATOMS",
    "MAX_GUARD_CUBES",
    "MAX_AUTOMATON_EDGES",
    "INLINE_NODES",
    "TRANSLATION_OPTIONS",
    "FALLBACK_OPTIONS",
    "ParsedLtl",
    "SpotCheck",
    "TranslationBudget",
    "DEFAULT_BUDGET",
    "Effort",
    "Translation",
    "parse_ltl",
    "initially_false_atoms",
    "substitute_literals",
    "translate",
    "translate_bounded",
    "load_hoa",
    "automaton_to_dot",
    "accepts_word",
    "are_equivalent",
    "hoa_intersects",
    "is_stutter_invariant",
]

#: Longest formula text accepted (characters).
MAX_FORMULA_CHARS = 10_000
#: Largest formula accepted: nodes of its syntax tree in negation normal form.
MAX_FORMULA_NODES = 500
#: Most atomic propositions a formula may use.
MAX_FORMULA_ATOMS = 64
#: Formulas of at most this many nodes are translated in process (no time bound).
INLINE_NODES = 20
#: Most edges of an automaton converted to a :class:`BuchiAutomaton`.
MAX_AUTOMATON_EDGES = 1_000_000
#: Most cubes of one edge guard in sum-of-products form.
MAX_GUARD_CUBES = 4096
#: Options of Spot's translator: Büchi, state-based acceptance, small, high effort.
TRANSLATION_OPTIONS = ("Buchi", "sbacc", "small", "high")
#: The cheap translation used when the high-effort one runs out of time.
FALLBACK_OPTIONS = ("Buchi", "sbacc", "any", "low")

_DICT = spot.make_bdd_dict()

# Spot's operator names (formula.kindstr()) of the LTL we accept.
_LTL_KINDS = frozenset(
    {"tt", "ff", "ap", "Not", "And", "Or", "Implies", "Equiv", "Xor", "U", "R", "W", "M", "F", "G"}
)
_NEXT_KINDS = frozenset({"X", "strong_X"})
_ACCEPTED_SYNTAX = "F G U R W M ! & | -> <-> xor true false"


@contextmanager
def _spot_errors(what: str, error: type[LtlsynError] = AutomatonError) -> Iterator[None]:
    """Re-raise anything Spot throws while doing ``what`` as ``error``."""
    try:
        yield
    except LtlsynError:
        raise
    except Exception as exc:  # Spot raises RuntimeError, SyntaxError, ValueError, ...
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise error(f"Spot failed while {what}: {detail}") from exc


# --------------------------------------------------------------------------- formulas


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


def _tree_size(f: Any) -> int:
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


def _parse_spot(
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
    with _spot_errors(f"parsing {text!r}", FormulaSyntaxError):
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
    f = _parse_spot(text)
    with _spot_errors(f"rewriting {text!r} into negation normal form", FormulaError):
        nnf = spot.negative_normal_form(f)
        n_nodes = max(_tree_size(f), _tree_size(nnf))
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
    f = _parse_spot(text, max_chars=None)
    with _spot_errors(f"reading {text!r}", FormulaError):
        return _fold(spot.negative_normal_form(f), _required_false)


def substitute_literals(
    nnf: str, positive: Mapping[str, str], negative: Mapping[str, str]
) -> str:
    """Rename the atoms of an NNF formula by polarity; Spot's canonical text of the result.

    Each occurrence of an atom ``p`` not under ``!`` becomes ``positive[p]``, each
    ``!p`` becomes ``!negative[p]``.  This is the mechanical step of the paper's
    construction of φ^ε (:func:`ltlsyn.robust.robustify` chooses the names).

    Examples
    --------
    >>> substitute_literals("!b U a", {"a": "a_in"}, {"b": "b_near"})
    '!b_near U a_in'
    """
    f = _parse_spot(nnf, max_chars=None)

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


# --------------------------------------------------------------------------- automata


@dataclass(frozen=True, kw_only=True)
class SpotCheck:
    """Result of :func:`hoa_intersects`.

    Parameters
    ----------
    nonempty : bool
        Whether the two languages intersect.
    seconds : float
        Wall time of Spot's on-the-fly product and emptiness check only (parsing
        the HOA texts excluded).
    """

    nonempty: bool
    seconds: float

    def __post_init__(self) -> None:
        if not isinstance(self.nonempty, bool) or not self.seconds >= 0.0:
            raise AutomatonError(
                f"SpotCheck needs a bool and a time >= 0, got {self.nonempty!r}, {self.seconds!r}"
            )


def _formula_text(formula: Any) -> str:
    """The Spot text of a ``str``, :class:`Formula` or :class:`RobustFormula`."""
    if isinstance(formula, str):
        return parse_ltl(formula).text
    text = getattr(formula, "text", None)
    if not isinstance(text, str) or isinstance(formula, BuchiAutomaton):
        raise FormulaTypeError(
            "expected formula text, a Formula (ltlsyn.formula.parse) or a RobustFormula "
            f"(ltlsyn.robust.robustify), not {type(formula).__name__}"
        )
    return text


@dataclass(frozen=True)
class _Translated:
    """A cached Spot translation: the Spot automaton and how it was made."""

    aut: Any
    effort: Effort
    isolated: bool
    seconds: float


def _nnf_size(f: Any) -> int:
    return max(_tree_size(f), _tree_size(spot.negative_normal_form(f)))


def _hoa_work(f: Any, options: tuple[str, ...]) -> Callable[[], bytes]:
    """What the child process computes: the HOA text of Spot's translation of ``f``."""

    def work() -> bytes:
        return spot.translate(f, *options, dict=_DICT).to_str("hoa").encode()

    return work


def _shown(text: str) -> str:
    return text if len(text) <= 80 else text[:77] + "..."


def _translate_isolated(f: Any, text: str, budget: TranslationBudget) -> _Translated:
    """High effort in a child process, then low effort; an error if neither finishes."""
    start = time.perf_counter()
    attempts = (
        (Effort.HIGH, TRANSLATION_OPTIONS, budget.high_effort_seconds),
        (Effort.LOW, FALLBACK_OPTIONS, budget.fallback_seconds),
    )
    ran_out = ""
    for effort, options, seconds in attempts:
        outcome = run_isolated(
            _hoa_work(f, options), seconds=seconds, memory_bytes=budget.memory_bytes
        )
        if outcome.status is Status.DONE:
            aut = _parse_hoa(outcome.data.decode())
            return _Translated(aut, effort, True, time.perf_counter() - start)
        if outcome.status is Status.TIMEOUT:
            ran_out = "time"
        elif outcome.detail == "out of memory":
            ran_out = "memory"
        elif "killed by signal" in outcome.detail:  # std::bad_alloc ends in abort()
            ran_out = f"memory ({outcome.detail})"
        else:
            raise AutomatonError(f"Spot failed while translating {text!r}: {outcome.detail}")
    raise FormulaTooLargeError(
        f"Spot could not translate the formula '{_shown(text)}' within its budget "
        f"({budget.high_effort_seconds:g} s at high effort, then {budget.fallback_seconds:g} s "
        f"at low effort, {budget.memory_bytes / 2**20:g} MiB each; it ran out of {ran_out}): "
        "its automaton is too large, and each conjunct such as 'GF a -> GF b' or 'F a' can "
        "double it. Simplify or split the specification, or pass translate() a larger "
        "TranslationBudget"
    )


@lru_cache(maxsize=256)
def _translate_text(text: str, budget: TranslationBudget) -> _Translated:
    """Spot's state-based Büchi automaton of checked formula text (cached, never mutated)."""
    with _spot_errors(f"translating {text!r}"):
        f = _parse_spot(text, max_chars=None)
        if _nnf_size(f) <= INLINE_NODES or not can_isolate():
            start = time.perf_counter()
            aut = spot.translate(f, *TRANSLATION_OPTIONS, dict=_DICT)
            done = _Translated(aut, Effort.HIGH, False, time.perf_counter() - start)
        else:
            done = _translate_isolated(f, text, budget)
        done.aut.set_name(text)
    return done


def _cube_of_term(term: Any, guard: Any) -> Cube:
    """A conjunction of literals (one cube of Spot's ISOP) → :class:`Cube`."""
    lits = list(term) if term.kindstr() == "And" else [term]
    pos: set[str] = set()
    neg: set[str] = set()
    for lit in lits:
        if lit.kindstr() == "ap":
            pos.add(lit.ap_name())
        elif lit.kindstr() == "Not" and lit[0].kindstr() == "ap":
            neg.add(lit[0].ap_name())
        elif lit.kindstr() != "tt":
            raise AutomatonError(f"edge guard '{guard}' is not a sum of products of literals")
    return Cube(pos=frozenset(pos), neg=frozenset(neg))


def _guard_of_bdd(cond: Any, bdict: Any, too_large: type[LtlsynError]) -> Guard:
    """An edge condition → :class:`Guard`, cube by cube of its irredundant sum of products.

    The cubes are enumerated one at a time (Minato's ISOP), so a condition with
    exponentially many cubes (``(a0 | b0) & (a1 | b1) & …``) stops at
    :data:`MAX_GUARD_CUBES` with ``too_large`` instead of filling the memory.
    """
    isop = spot.minato_isop(cond)
    cubes: list[Cube] = []
    while (cube := isop.next()) != buddy.bddfalse:
        if len(cubes) == MAX_GUARD_CUBES:
            raise too_large(
                f"an edge guard of the automaton has more than {MAX_GUARD_CUBES} cubes in "
                "sum-of-products form (a Boolean combination of many independent choices, "
                "such as '(a0 | b0) & (a1 | b1) & …'); merge regions or split the specification"
            )
        cubes.append(_cube_of_term(spot.bdd_to_formula(cube, bdict), cond))
    return Guard(cubes=tuple(cubes))


def _as_sba(aut: Any) -> Any:
    """The automaton itself if it is state-based Büchi, else Spot's conversion."""
    if not aut.is_existential():
        raise AutomatonError(
            "the automaton has universal (alternating) edges; give a nondeterministic one"
        )
    if aut.acc().is_buchi() and aut.prop_state_acc().is_true():
        return aut
    return spot.postprocess(aut, "Buchi", "sbacc", "any", "low")


def _from_spot(aut: Any, *, formula: str = "") -> BuchiAutomaton:
    """Spot automaton → our :class:`BuchiAutomaton` (state-based Büchi)."""
    too_large = FormulaTooLargeError if formula else AutomatonError
    with _spot_errors("reading the automaton Spot produced"):
        aut = _as_sba(aut)
        if aut.num_edges() > MAX_AUTOMATON_EDGES:
            what = f"of the formula '{_shown(formula)}' " if formula else ""
            raise too_large(
                f"the automaton {what}has {aut.num_edges()} edges, more than the limit of "
                f"{MAX_AUTOMATON_EDGES}; simplify or split the specification"
            )
        bdict = aut.get_dict()
        guards: dict[int, Guard] = {}
        sources, targets, edge_guards = [], [], []
        for s in range(aut.num_states()):
            for e in aut.out(s):
                if e.cond == buddy.bddfalse:
                    continue
                key = e.cond.id()
                if key not in guards:
                    guards[key] = _guard_of_bdd(e.cond, bdict, too_large)
                sources.append(s)
                targets.append(e.dst)
                edge_guards.append(guards[key])
        accepting = frozenset(s for s in range(aut.num_states()) if aut.state_is_accepting(s))
        return BuchiAutomaton(
            atoms=tuple(p.ap_name() for p in aut.ap()),
            n_states=aut.num_states(),
            initial=aut.get_init_state_number(),
            accepting=accepting,
            sources=sources,
            targets=targets,
            guards=tuple(edge_guards),
            hoa=aut.to_str("hoa"),
            formula=formula,
        )


def _budget(budget: Any) -> TranslationBudget:
    if budget is None:
        return DEFAULT_BUDGET
    if not isinstance(budget, TranslationBudget):
        raise AutomatonError(
            f"budget must be a TranslationBudget (or None for the default), not "
            f"{type(budget).__name__}"
        )
    return budget


def translate_bounded(
    formula: str | Formula | RobustFormula, *, budget: TranslationBudget | None = None
) -> Translation:
    """Büchi automaton of a formula within a time and memory budget, and how it was made.

    Formulas of at most :data:`INLINE_NODES` nodes are translated in process at
    high effort; larger ones in a child process, at high effort for
    ``budget.high_effort_seconds``, else at low effort for
    ``budget.fallback_seconds`` (same language, maybe more states).  Results
    are cached by formula text and budget.

    Parameters
    ----------
    formula : str, Formula or RobustFormula
        Formula text (checked by :func:`parse_ltl`), or a parsed or robust formula.
    budget : TranslationBudget, optional
        The default gives 2 s at high effort, then 30 s at low effort, 2 GiB each.

    Returns
    -------
    Translation

    Raises
    ------
    FormulaError
        Bad formula text or type (see :func:`parse_ltl`).
    FormulaTooLargeError
        Neither translation finished within the budget, or the automaton exceeds
        :data:`MAX_AUTOMATON_EDGES` edges or :data:`MAX_GUARD_CUBES` cubes in a guard.
    AutomatonError
        Spot failed to translate, or ``budget`` is not a :class:`TranslationBudget`.

    Examples
    --------
    >>> fair = " & ".join(f"(GF p{i} -> GF q{i})" for i in range(4))
    >>> done = translate_bounded(fair, budget=TranslationBudget(high_effort_seconds=0.5))
    >>> done.effort.value, done.isolated, done.automaton.accepts_lasso([], [{"p0"}])
    ('low', True, False)
    """
    text = _formula_text(formula)
    done = _translate_text(text, _budget(budget))
    return Translation(
        automaton=_from_spot(done.aut, formula=text),
        effort=done.effort,
        isolated=done.isolated,
        seconds=done.seconds,
    )


def translate(
    formula: str | Formula | RobustFormula, *, budget: TranslationBudget | None = None
) -> BuchiAutomaton:
    """Büchi automaton with state-based acceptance of a formula, by Spot's translator.

    For synthesis pass the ε-robust formula φ^ε (:func:`ltlsyn.robust.robustify`):
    a run of the product that satisfies it is what the paper's Problem "P:1" asks.
    The translation is bounded in time and memory (:func:`translate_bounded`).

    Parameters
    ----------
    formula : str, Formula or RobustFormula
        Formula text (checked by :func:`parse_ltl`), or a parsed or robust formula.
    budget : TranslationBudget, optional
        Time and memory for Spot (see :func:`translate_bounded`).

    Returns
    -------
    BuchiAutomaton
        States, initial state, accepting states and edges with DNF guards over the
        automaton's atoms; ``hoa`` holds Spot's HOA text, ``formula`` the formula.

    Raises
    ------
    FormulaError
        Bad formula text or type (see :func:`parse_ltl`); ``FormulaTooLargeError``
        when the translation does not fit the budget.
    AutomatonError
        Spot failed to translate.

    Examples
    --------
    >>> aut = translate("F r2 & (!r2 U r1) & G !r3")
    >>> aut.n_states, sorted(aut.atoms), len(aut.accepting)
    (3, ['r1', 'r2', 'r3'], 1)
    >>> aut.accepts_lasso([{"r1"}], [{"r2"}])
    True
    """
    return translate_bounded(formula, budget=budget).automaton


def _parse_hoa(text: Any) -> Any:
    """Parse HOA text (never a file name or a shell command, unlike ``spot.automaton``)."""
    if not isinstance(text, str):
        raise AutomatonError(f"HOA text must be a string, not {type(text).__name__}")
    if not text.lstrip().startswith("HOA:"):
        raise AutomatonError(
            f"not HOA text (it should start with 'HOA: v1'): {text.strip()[:40]!r}"
        )
    options = spot.automaton_parser_options()
    options.raise_errors = True
    with _spot_errors("parsing HOA text"):
        parser = spot.automaton_stream_parser(text, "<hoa>", options)
        first = parser.parse(_DICT).aut
        if first is None:
            raise AutomatonError("the HOA text holds no automaton")
        if parser.parse(_DICT).aut is not None:
            raise AutomatonError("the HOA text holds more than one automaton; give one")
    return first


def load_hoa(text: str) -> BuchiAutomaton:
    """Read an automaton back from HOA text.

    An automaton with another acceptance condition is converted by Spot to state-based
    Büchi (same language); alternating automata are rejected.  ``formula`` is empty.

    Examples
    --------
    >>> aut = load_hoa(translate("G F a").hoa)
    >>> aut.atoms, aut.accepts_lasso([], [{"a"}, set()]), aut.accepts_lasso([{"a"}], [set()])
    (('a',), True, False)
    """
    return _from_spot(_parse_hoa(text))


_SPOT_OF_OURS: weakref.WeakKeyDictionary[BuchiAutomaton, Any] = weakref.WeakKeyDictionary()


def _bdd_of_guard(guard: Guard, aut: Any) -> Any:
    cond = buddy.bddfalse
    for cube in guard.cubes:
        term = buddy.bddtrue
        for a in cube.pos:
            term &= buddy.bdd_ithvar(aut.register_ap(a))
        for a in cube.neg:
            term &= buddy.bdd_nithvar(aut.register_ap(a))
        cond |= term
    return cond


def _to_spot(aut: BuchiAutomaton) -> Any:
    """Our automaton → a Spot automaton built from OUR data (states, edges, guards)."""
    hit = _SPOT_OF_OURS.get(aut)
    if hit is not None:
        return hit
    with _spot_errors("building a Spot automaton from a BuchiAutomaton"):
        out = spot.make_twa_graph(_DICT)
        for a in aut.atoms:
            out.register_ap(a)
        out.new_states(aut.n_states)
        out.set_init_state(aut.initial)
        out.set_buchi()
        out.prop_state_acc(True)
        for src, dst, guard in zip(aut.sources, aut.targets, aut.guards, strict=True):
            mark = [0] if int(src) in aut.accepting else []
            out.new_edge(int(src), int(dst), _bdd_of_guard(guard, out), mark)
    _SPOT_OF_OURS[aut] = out
    return out


def _spot_automaton(obj: Any) -> Any:
    """Spot automaton of a BuchiAutomaton (from our data) or of a formula."""
    if isinstance(obj, BuchiAutomaton):
        return _to_spot(obj)
    return _translate_text(_formula_text(obj), DEFAULT_BUDGET).aut


def _letter_bdd(letter: frozenset[str], atoms: Sequence[tuple[str, int]]) -> Any:
    cond = buddy.bddtrue
    for name, var in atoms:
        cond &= buddy.bdd_ithvar(var) if name in letter else buddy.bdd_nithvar(var)
    return cond


def accepts_word(
    formula_or_aut: str | Formula | RobustFormula | BuchiAutomaton,
    prefix: Sequence[Iterable[str]],
    cycle: Sequence[Iterable[str]],
) -> bool:
    """Whether Spot accepts the ultimately periodic word ``prefix · cycle^ω``.

    Each letter is the set of atoms true at that step (atoms left out are false;
    atoms the automaton does not know are ignored).  Spot builds the word's
    automaton and checks that its product with the automaton is non-empty.  A
    :class:`BuchiAutomaton` is rebuilt in Spot from its own states, edges and
    guards, so this checks our conversion too.

    Examples
    --------
    >>> accepts_word("a U b", [{"a"}, {"a"}], [{"b"}]), accepts_word("a U b", [], [{"a"}])
    (True, False)
    """
    prefix_labels = [label_of(w, where=f"letter {i} of the prefix") for i, w in enumerate(prefix)]
    cycle_labels = [label_of(w, where=f"letter {i} of the cycle") for i, w in enumerate(cycle)]
    if not cycle_labels:
        raise AutomatonError("the cycle of a lasso word must hold at least one letter")
    aut = _spot_automaton(formula_or_aut)
    with _spot_errors("checking a word against an automaton"):
        atoms = [(p.ap_name(), _DICT.varnum(p)) for p in aut.ap()]
        word = spot.twa_word(_DICT)
        for label in prefix_labels:
            word.prefix.push_back(_letter_bdd(label, atoms))
        for label in cycle_labels:
            word.cycle.push_back(_letter_bdd(label, atoms))
        return bool(word.intersects(aut))


def are_equivalent(
    left: str | Formula | RobustFormula | BuchiAutomaton,
    right: str | Formula | RobustFormula | BuchiAutomaton,
) -> bool:
    """Whether two formulas or automata have the same language (Spot decides).

    Examples
    --------
    >>> are_equivalent("a W b", "(a U b) | G a"), are_equivalent(translate("F a"), "G a")
    (True, False)
    """
    a, b = _spot_automaton(left), _spot_automaton(right)
    with _spot_errors("comparing two languages"):
        return bool(spot.are_equivalent(a, b))


def hoa_intersects(hoa_a: str, hoa_b: str) -> SpotCheck:
    """Whether two automata given as HOA text accept a common word.

    Only Spot's product and emptiness check are timed, not the parsing.

    Examples
    --------
    >>> hoa_intersects(translate("F a").hoa, translate("G !a").hoa).nonempty
    False
    """
    a, b = _parse_hoa(hoa_a), _parse_hoa(hoa_b)
    with _spot_errors("intersecting two automata"):
        start = time.perf_counter()
        nonempty = bool(a.intersects(b))
        seconds = time.perf_counter() - start
    return SpotCheck(nonempty=nonempty, seconds=seconds)


def is_stutter_invariant(formula: str) -> bool:
    """Whether the language of an LTL formula is stutter-invariant (Spot's check).

    ``X`` is allowed here: this is how one asks whether a formula with ``X`` could
    be rephrased without it.

    Examples
    --------
    >>> is_stutter_invariant("X a"), is_stutter_invariant("F(a & X !a)")
    (False, True)
    """
    f = _parse_spot(formula, check_operators=False)
    if not f.is_ltl_formula():
        raise UnsupportedOperatorError(f"'{f}' is not LTL (PSL/SERE); write plain LTL")
    with _spot_errors(f"checking stutter invariance of {formula!r}", FormulaError):
        return bool(spot.is_stutter_invariant(f))
