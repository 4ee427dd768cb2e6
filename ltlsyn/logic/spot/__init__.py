"""Every call into Spot (``import spot``) lives in this package; nothing else imports it.

The package speaks Spot on one side and plain ltlsyn data on the other, one job
per module:

* :mod:`~ltlsyn.logic.spot.parsing` — formula text → :class:`ParsedLtl` (canonical
  text, negation normal form, atoms by polarity) with the paper's checks, and the
  renaming of NNF literals behind the ε-robust formula;
* :mod:`~ltlsyn.logic.spot.translation` — formula → state-based Büchi automaton
  (:func:`translate`), bounded in time and memory;
* :mod:`~ltlsyn.logic.spot.conversion` — Spot automata ↔
  :class:`~ltlsyn.logic.automaton.BuchiAutomaton`, HOA text (:func:`load_hoa`);
* :mod:`~ltlsyn.logic.spot.decisions` — word acceptance, equivalence, emptiness of
  an intersection, stutter invariance, decided by Spot.

Spot's exceptions never escape: they are re-raised as :mod:`ltlsyn.exceptions`
classes.  All Spot objects share one BDD dictionary.

Examples
--------
>>> from ltlsyn.logic import spot
>>> aut = spot.translate("F a & G !b")
>>> spot.accepts_word(aut, [set()], [{"a"}]), spot.accepts_word(aut, [{"b"}], [{"a"}])
(True, False)
"""

from ltlsyn.logic.budget import DEFAULT_BUDGET, Effort, Translation, TranslationBudget
from ltlsyn.logic.spot.conversion import (
    MAX_AUTOMATON_EDGES,
    MAX_GUARD_CUBES,
    automaton_svg,
    load_hoa,
)
from ltlsyn.logic.spot.decisions import (
    SpotCheck,
    accepts_word,
    are_equivalent,
    hoa_intersects,
    is_stutter_invariant,
)
from ltlsyn.logic.spot.parsing import (
    MAX_FORMULA_ATOMS,
    MAX_FORMULA_CHARS,
    MAX_FORMULA_NODES,
    ParsedLtl,
    initially_false_atoms,
    parse_ltl,
    substitute_literals,
)
from ltlsyn.logic.spot.translation import (
    FALLBACK_OPTIONS,
    INLINE_NODES,
    TRANSLATION_OPTIONS,
    translate,
    translate_bounded,
)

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
    "automaton_svg",
    "accepts_word",
    "are_equivalent",
    "hoa_intersects",
    "is_stutter_invariant",
]
