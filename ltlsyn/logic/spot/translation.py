"""Formula → state-based Büchi automaton by Spot's translator, within a budget.

The translator's worst case is exponential: on a conjunction of four fairness
implications ``GF p -> GF q`` (33 nodes) Spot's high-effort translation runs for
minutes (its simulation-based reductions), while the low-effort one answers in
20 ms.  So :func:`translate` works within a
:class:`~ltlsyn.logic.budget.TranslationBudget`: a formula of at most
:data:`INLINE_NODES` nodes is translated in this process at high effort (at most
tens of milliseconds over about 1,300 random formulas of that size,
``python -m benchmarks.translation``); a larger one is translated at high effort
in a child process (:mod:`ltlsyn.logic.isolation`) for at most
``high_effort_seconds``, then, if that did not finish, at low effort
(:data:`FALLBACK_OPTIONS`: same language, possibly more states) for at most
``fallback_seconds``; if neither finishes,
:class:`~ltlsyn.exceptions.FormulaTooLargeError` says so.  Both attempts give
state-based Büchi automata of the formula's language.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol

import spot

from ltlsyn.exceptions import AutomatonError, FormulaTooLargeError, FormulaTypeError
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.logic.budget import DEFAULT_BUDGET, Effort, Translation, TranslationBudget
from ltlsyn.logic.isolation import Status, can_isolate, run_isolated
from ltlsyn.logic.spot._common import BDD_DICT, shown, spot_errors
from ltlsyn.logic.spot.conversion import from_spot, parse_hoa
from ltlsyn.logic.spot.parsing import parse_ltl, parse_spot, tree_size

__all__ = [
    "INLINE_NODES",
    "TRANSLATION_OPTIONS",
    "FALLBACK_OPTIONS",
    "FormulaLike",
    "formula_text",
    "spot_translation",
    "translate",
    "translate_bounded",
]


class HasText(Protocol):
    """A parsed or robust formula: anything with Spot's text of it."""

    @property
    def text(self) -> str: ...  # noqa: D102


#: What the translator accepts: formula text, a Formula or a RobustFormula.
FormulaLike = str | HasText


#: Formulas of at most this many nodes are translated in process (no time bound).
INLINE_NODES = 20


#: Options of Spot's translator: Büchi, state-based acceptance, small, high effort.
TRANSLATION_OPTIONS = ("Buchi", "sbacc", "small", "high")
#: The cheap translation used when the high-effort one runs out of time.
FALLBACK_OPTIONS = ("Buchi", "sbacc", "any", "low")


def formula_text(formula: Any) -> str:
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
    return max(tree_size(f), tree_size(spot.negative_normal_form(f)))


def _hoa_work(f: Any, options: tuple[str, ...]) -> Callable[[], bytes]:
    """What the child process computes: the HOA text of Spot's translation of ``f``."""

    def work() -> bytes:
        return spot.translate(f, *options, dict=BDD_DICT).to_str("hoa").encode()

    return work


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
            aut = parse_hoa(outcome.data.decode())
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
        f"Spot could not translate the formula '{shown(text)}' within its budget "
        f"({budget.high_effort_seconds:g} s at high effort, then {budget.fallback_seconds:g} s "
        f"at low effort, {budget.memory_bytes / 2**20:g} MiB each; it ran out of {ran_out}): "
        "its automaton is too large, and each conjunct such as 'GF a -> GF b' or 'F a' can "
        "double it. Simplify or split the specification, or pass translate() a larger "
        "TranslationBudget"
    )


@lru_cache(maxsize=256)
def spot_translation(text: str, budget: TranslationBudget) -> _Translated:
    """Spot's state-based Büchi automaton of checked formula text (cached, never mutated)."""
    with spot_errors(f"translating {text!r}"):
        f = parse_spot(text, max_chars=None)
        if _nnf_size(f) <= INLINE_NODES or not can_isolate():
            start = time.perf_counter()
            aut = spot.translate(f, *TRANSLATION_OPTIONS, dict=BDD_DICT)
            done = _Translated(aut, Effort.HIGH, False, time.perf_counter() - start)
        else:
            done = _translate_isolated(f, text, budget)
        done.aut.set_name(text)
    return done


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
    formula: FormulaLike, *, budget: TranslationBudget | None = None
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
    text = formula_text(formula)
    done = spot_translation(text, _budget(budget))
    return Translation(
        automaton=from_spot(done.aut, formula=text),
        effort=done.effort,
        isolated=done.isolated,
        seconds=done.seconds,
    )


def translate(formula: FormulaLike, *, budget: TranslationBudget | None = None) -> BuchiAutomaton:
    """Büchi automaton with state-based acceptance of a formula, by Spot's translator.

    For synthesis pass the ε-robust formula φ^ε (:func:`ltlsyn.logic.robustify`):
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
