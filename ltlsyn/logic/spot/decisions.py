"""Questions Spot decides: word acceptance, equivalence, intersection, stutter invariance.

:func:`accepts_word` checks an ultimately periodic word against a formula or an
automaton (an automaton is rebuilt in Spot from our own data, so this checks our
conversion too); :func:`are_equivalent`, :func:`hoa_intersects` and
:func:`is_stutter_invariant` answer what the tests and benchmarks ask.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import spot
from spot import buddy

from ltlsyn.exceptions import AutomatonError, FormulaError, UnsupportedOperatorError
from ltlsyn.logic.automaton import BuchiAutomaton, label_of
from ltlsyn.logic.budget import DEFAULT_BUDGET
from ltlsyn.logic.spot._common import BDD_DICT, spot_errors
from ltlsyn.logic.spot.conversion import parse_hoa, to_spot
from ltlsyn.logic.spot.parsing import parse_spot
from ltlsyn.logic.spot.translation import FormulaLike, formula_text, spot_translation

__all__ = [
    "SpotCheck",
    "accepts_word",
    "are_equivalent",
    "hoa_intersects",
    "is_stutter_invariant",
]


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


def _spot_automaton(obj: Any) -> Any:
    """Spot automaton of a BuchiAutomaton (from our data) or of a formula."""
    if isinstance(obj, BuchiAutomaton):
        return to_spot(obj)
    return spot_translation(formula_text(obj), DEFAULT_BUDGET).aut


def _letter_bdd(letter: frozenset[str], atoms: Sequence[tuple[str, int]]) -> Any:
    cond = buddy.bddtrue
    for name, var in atoms:
        cond &= buddy.bdd_ithvar(var) if name in letter else buddy.bdd_nithvar(var)
    return cond


def accepts_word(
    formula_or_aut: FormulaLike | BuchiAutomaton,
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
    with spot_errors("checking a word against an automaton"):
        atoms = [(p.ap_name(), BDD_DICT.varnum(p)) for p in aut.ap()]
        word = spot.twa_word(BDD_DICT)
        for label in prefix_labels:
            word.prefix.push_back(_letter_bdd(label, atoms))
        for label in cycle_labels:
            word.cycle.push_back(_letter_bdd(label, atoms))
        return bool(word.intersects(aut))


def are_equivalent(
    left: FormulaLike | BuchiAutomaton,
    right: FormulaLike | BuchiAutomaton,
) -> bool:
    """Whether two formulas or automata have the same language (Spot decides).

    Examples
    --------
    >>> from ltlsyn.logic.spot import translate
    >>> are_equivalent("a W b", "(a U b) | G a"), are_equivalent(translate("F a"), "G a")
    (True, False)
    """
    a, b = _spot_automaton(left), _spot_automaton(right)
    with spot_errors("comparing two languages"):
        return bool(spot.are_equivalent(a, b))


def hoa_intersects(hoa_a: str, hoa_b: str) -> SpotCheck:
    """Whether two automata given as HOA text accept a common word.

    Only Spot's product and emptiness check are timed, not the parsing.

    Examples
    --------
    >>> from ltlsyn.logic.spot import translate
    >>> hoa_intersects(translate("F a").hoa, translate("G !a").hoa).nonempty
    False
    """
    a, b = parse_hoa(hoa_a), parse_hoa(hoa_b)
    with spot_errors("intersecting two automata"):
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
    f = parse_spot(formula, check_operators=False)
    if not f.is_ltl_formula():
        raise UnsupportedOperatorError(f"'{f}' is not LTL (PSL/SERE); write plain LTL")
    with spot_errors(f"checking stutter invariance of {formula!r}", FormulaError):
        return bool(spot.is_stutter_invariant(f))
