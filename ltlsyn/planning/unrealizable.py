"""Why there is no plan: :class:`Unrealizable` and its reasons.

The lasso search (:mod:`ltlsyn.planning.lasso`) returns an :class:`Unrealizable`
result (not an exception) when the product has no accepting lasso; it says why
and what to try.  Its own module, so that the search and the plans both use it
without importing each other.

Examples
--------
>>> u = Unrealizable(reason=UnrealizableReason.NO_INITIAL_STATE, message="no start",
...                  hint="move x0")
>>> str(u)
'unrealizable on this abstraction: no start; move x0'
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from ltlsyn.exceptions import PlanError

__all__ = ["Unrealizable", "UnrealizableReason"]


class UnrealizableReason(enum.Enum):
    """Why a product has no accepting lasso."""

    UNSATISFIABLE = "unsatisfiable_formula"
    NO_INITIAL_STATE = "no_initial_state"
    NO_REACHABLE_ACCEPTING = "no_reachable_accepting_state"
    ACCEPTING_NOT_ON_CYCLE = "accepting_states_on_no_cycle"


@dataclass(frozen=True, kw_only=True)
class Unrealizable:
    """No accepting lasso: the problem is unrealizable on this abstraction.

    Parameters
    ----------
    reason : UnrealizableReason
        No initial state (the automaton's first step rejects the initial cell's
        label), no reachable accepting state, or reachable accepting states that
        lie on no cycle.
    message : str
        What was found, with numbers.
    hint : str
        What to try.
    """

    reason: UnrealizableReason
    message: str
    hint: str

    def __post_init__(self) -> None:
        if not isinstance(self.reason, UnrealizableReason):
            raise PlanError(
                f"Unrealizable.reason must be an UnrealizableReason, not {self.reason!r}"
            )

    def __str__(self) -> str:
        return f"unrealizable on this abstraction: {self.message}; {self.hint}"
