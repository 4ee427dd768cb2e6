"""Budgets and results of the bounded formula translation (data only).

:func:`ltlsyn.logic.translate_bounded` does the work; this module holds
what it is given (:class:`TranslationBudget`) and what it returns
(:class:`Translation`, with the :class:`Effort` that produced the automaton).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ltlsyn.exceptions import AutomatonError
from ltlsyn.logic.automaton import BuchiAutomaton

__all__ = ["TranslationBudget", "DEFAULT_BUDGET", "Effort", "Translation"]


@dataclass(frozen=True, kw_only=True)
class TranslationBudget:
    """Time and memory Spot's translator may spend on one formula.

    See the notes of :mod:`ltlsyn.logic.spot` for how the budget is spent.

    Parameters
    ----------
    high_effort_seconds : float
        Budget of the high-effort translation
        (:data:`~ltlsyn.logic.spot.TRANSLATION_OPTIONS`) of a formula above
        :data:`~ltlsyn.logic.spot.INLINE_NODES` nodes, in a child process.
    fallback_seconds : float
        Budget of the low-effort translation
        (:data:`~ltlsyn.logic.spot.FALLBACK_OPTIONS`) tried next.
    memory_bytes : int
        Memory each attempt may add to the size of this process.

    Examples
    --------
    >>> TranslationBudget(high_effort_seconds=0.5).fallback_seconds
    30.0
    """

    high_effort_seconds: float = 2.0
    fallback_seconds: float = 30.0
    memory_bytes: int = 2 << 30

    def __post_init__(self) -> None:
        for name in ("high_effort_seconds", "fallback_seconds"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise AutomatonError(
                    f"TranslationBudget.{name} = {value!r}; give a number of seconds > 0"
                )
            object.__setattr__(self, name, float(value))
        memory = self.memory_bytes
        if isinstance(memory, bool) or not isinstance(memory, int) or memory < 1 << 24:
            raise AutomatonError(
                f"TranslationBudget.memory_bytes = {memory!r}; give an int of at least 2**24"
            )


#: The budget translate() uses when given none.
DEFAULT_BUDGET = TranslationBudget()


class Effort(Enum):
    """Which of Spot's translations produced an automaton."""

    HIGH = "high"
    LOW = "low"


@dataclass(frozen=True, kw_only=True, eq=False)
class Translation:
    """The result of :func:`~ltlsyn.logic.translate_bounded`.

    Parameters
    ----------
    automaton : BuchiAutomaton
    effort : Effort
        ``HIGH`` (:data:`~ltlsyn.logic.spot.TRANSLATION_OPTIONS`) or ``LOW``
        (:data:`~ltlsyn.logic.spot.FALLBACK_OPTIONS`, when the high-effort
        translation ran out of its budget).
    isolated : bool
        Whether Spot ran in a child process under the budget.
    seconds : float
        Wall time of the translation when it was made (results are cached).
    """

    automaton: BuchiAutomaton
    effort: Effort
    isolated: bool
    seconds: float

    def __post_init__(self) -> None:
        if not isinstance(self.automaton, BuchiAutomaton) or not isinstance(self.effort, Effort):
            raise AutomatonError("Translation needs a BuchiAutomaton and an Effort")
