"""Questions Spot decides: word acceptance, verdicts after a prefix, equivalence, emptiness.

:func:`accepts_word` checks an ultimately periodic word against a formula or an
automaton (an automaton is rebuilt in Spot from our own data, so this checks our
conversion too); :func:`verdict_after` decides whether every, no, or only some
continuation of a finite prefix satisfies a formula (the three-valued verdict of
:mod:`ltlsyn.verification`); :func:`are_equivalent`, :func:`hoa_intersects` and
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
from ltlsyn.logic.continuation import Continuation, LetterConstraint
from ltlsyn.logic.spot._common import BDD_DICT, spot_errors
from ltlsyn.logic.spot.conversion import parse_hoa, to_spot
from ltlsyn.logic.spot.parsing import parse_spot
from ltlsyn.logic.spot.translation import FormulaLike, formula_text, spot_translation

__all__ = [
    "SpotCheck",
    "accepts_word",
    "verdict_after",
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


def _constraint_bdd(c: LetterConstraint, atoms: dict[str, int]) -> Any:
    cond = buddy.bddtrue
    for name in c.true:
        cond &= buddy.bdd_ithvar(atoms[name]) if name in atoms else buddy.bddtrue
    for name in c.false:
        cond &= buddy.bdd_nithvar(atoms[name]) if name in atoms else buddy.bddtrue
    return cond


def _words_automaton(
    atoms: dict[str, int], prefix: Sequence[frozenset[str]], cont: Continuation
) -> Any:
    """A Büchi automaton of ``prefix · (the continuation's words)``."""
    aut = spot.make_twa_graph(BDD_DICT)
    for name in atoms:
        aut.register_ap(name)
    aut.set_buchi()
    n_pre = len(prefix)
    aut.new_states(n_pre + 1)
    aut.set_init_state(0)
    for i, letter in enumerate(prefix):
        aut.new_edge(i, i + 1, _letter_bdd(letter, list(atoms.items())))
    positions = (*cont.lead, *cont.cycle)
    base = aut.new_states(len(positions))
    conds = [_constraint_bdd(c, atoms) for c in positions]
    first_cycle = len(cont.lead)
    last = len(positions) - 1
    for j in cont.starts:
        aut.new_edge(n_pre, base + j, conds[j])
    for j, cond in enumerate(conds):
        one_cycle = first_cycle == last and j == last
        aut.new_edge(base + j, base + j, cond, [0] if one_cycle else [])
        if j < last:
            aut.new_edge(base + j, base + j + 1, conds[j + 1])
        elif not one_cycle:  # the wrap-around: every lap passes here
            aut.new_edge(base + j, base + first_cycle, conds[first_cycle], [0])
    return aut


def verdict_after(
    formula: FormulaLike, prefix: Sequence[Iterable[str]], continuation: Continuation
) -> bool | None:
    """Whether all words ``prefix · continuation`` satisfy the formula, none, or some.

    True: every such word satisfies it; False: none does; None: some do, some not.

    With :meth:`Continuation.anything` this is the LTL₃ verdict of a finite prefix:
    True for a good prefix, False for a bad one.

    Examples
    --------
    >>> from ltlsyn.logic.continuation import Continuation, LetterConstraint
    >>> anything = Continuation.anything()
    >>> verdict_after("F a", [set(), {"a"}], anything), verdict_after("G !a", [{"a"}], anything)
    (True, False)
    >>> print(verdict_after("F G !a", [{"a"}, set()], anything))
    None
    >>> stay = Continuation.settled(LetterConstraint(false=frozenset({"a"})), reason="proof")
    >>> verdict_after("F G !a", [{"a"}, set()], stay)
    True
    """
    text = formula_text(formula)
    letters = [label_of(w, where=f"letter {i} of the prefix") for i, w in enumerate(prefix)]
    with spot_errors("deciding the verdict after a prefix"):
        f = spot.formula(text)
        pos = spot.translate(f, dict=BDD_DICT)
        neg = spot.translate(spot.formula.Not(f), dict=BDD_DICT)
        names = sorted({p.ap_name() for p in (*pos.ap(), *neg.ap())})
        atoms = {}
        for name in names:
            atoms[name] = BDD_DICT.varnum(spot.formula.ap(name))
        words = _words_automaton(atoms, letters, continuation)
        if not words.intersects(neg):
            return True
        if not words.intersects(pos):
            return False
        return None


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
