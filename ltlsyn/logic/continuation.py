"""What an infinite word may do after a finite prefix: :class:`Continuation`.

A simulation is finite; a formula speaks of the infinite future.  The verdict of a
run (:mod:`ltlsyn.verification`) reads the monitored prefix, then asks what the
word can do afterwards, as far as it is *proven*:

* nothing known: :meth:`Continuation.anything` (every letter, forever);
* the state settled in a proven invariant set on which some atoms are decided:
  :meth:`Continuation.settled` (one :class:`LetterConstraint`, forever);
* the run follows a certified plan: a cycle of constraints visited in order,
  each for a while, each infinitely often (:meth:`Continuation.cyclic`).

:func:`ltlsyn.logic.spot.verdict_after` then decides with Spot whether every such
continuation satisfies the formula (satisfied), none does (violated), or some do
and some do not (inconclusive) — the three-valued reading of LTL on finite
prefixes (Bauer, Leucker and Schallhart's LTL₃), refined by what is proven about
the future.

Examples
--------
>>> c = Continuation.settled(LetterConstraint(true=frozenset({"a"})), reason="stays in a")
>>> c.cycle[0].allows({"a", "b"}), c.cycle[0].allows(set())
(True, False)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ltlsyn.exceptions import AutomatonError

__all__ = ["LetterConstraint", "Continuation"]


@dataclass(frozen=True, kw_only=True)
class LetterConstraint:
    """Atoms known true and atoms known false in a letter; the others are free.

    Examples
    --------
    >>> LetterConstraint(true=frozenset({"a"}), false=frozenset({"b"})).allows({"a"})
    True
    """

    true: frozenset[str] = frozenset()
    false: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "true", frozenset(self.true))
        object.__setattr__(self, "false", frozenset(self.false))
        both = self.true & self.false
        if both:
            raise AutomatonError(
                f"LetterConstraint: atoms {sorted(both)} are required both true and false"
            )

    def allows(self, letter: Iterable[str]) -> bool:
        """Whether ``letter`` (the set of true atoms) meets the constraint."""
        s = set(letter)
        return self.true <= s and not (self.false & s)

    def describe(self) -> str:
        """``"a & !b"``, or ``"any letter"``."""
        parts = sorted(self.true) + [f"!{a}" for a in sorted(self.false)]
        return " & ".join(parts) if parts else "any letter"


@dataclass(frozen=True, kw_only=True)
class Continuation:
    """The proven possibilities of a word after its monitored prefix.

    Positions ``0 … len(lead) − 1`` are a lead-in (a plan's prefix), then the
    ``cycle`` positions repeat forever.  At each position the letters meet its
    constraint; the word stays at a position for a while (any number of letters)
    and moves to the next; every cycle position is visited infinitely often.
    ``starts`` are the positions the word may be at when the prefix ends.

    Attributes
    ----------
    lead, cycle : tuple of LetterConstraint
    starts : tuple of int
        Indices into ``lead + cycle``.
    reason : str
        Why this is all the future can do (what proves it).
    """

    cycle: tuple[LetterConstraint, ...]
    lead: tuple[LetterConstraint, ...] = ()
    starts: tuple[int, ...] = (0,)
    reason: str = ""

    def __post_init__(self) -> None:
        if not self.cycle:
            raise AutomatonError("Continuation: the cycle needs at least one constraint")
        n = len(self.lead) + len(self.cycle)
        if not self.starts or any(not 0 <= s < n for s in self.starts):
            raise AutomatonError(f"Continuation: starts {self.starts} must index 0 … {n - 1}")

    @classmethod
    def anything(cls, *, reason: str = "nothing is proven after the prefix") -> Continuation:
        """No knowledge: any letter, forever (``reason``: why nothing is known)."""
        return cls(cycle=(LetterConstraint(),), reason=reason)

    @classmethod
    def settled(cls, constraint: LetterConstraint, *, reason: str) -> Continuation:
        """One constraint forever (a proven invariant set)."""
        return cls(cycle=(constraint,), reason=reason)

    @classmethod
    def cyclic(
        cls,
        cycle: Iterable[LetterConstraint],
        *,
        lead: Iterable[LetterConstraint] = (),
        in_cycle: bool = True,
        reason: str,
    ) -> Continuation:
        """A plan's word: ``lead`` then ``cycle`` forever.

        ``in_cycle``: the word is known to be in the cycle already (it may be at any
        cycle position); otherwise it may be anywhere.
        """
        lead_t, cycle_t = tuple(lead), tuple(cycle)
        first = len(lead_t) if in_cycle else 0
        starts = tuple(range(first, len(lead_t) + len(cycle_t)))
        return cls(cycle=cycle_t, lead=lead_t, starts=starts, reason=reason)

    @property
    def is_anything(self) -> bool:
        """Whether nothing is known (one free constraint, anywhere)."""
        return all(c == LetterConstraint() for c in (*self.lead, *self.cycle))
