"""Formulas, the ε-robust formula, and Büchi automata.

* :func:`parse` gives a :class:`Formula` (LTL over region names, checked
  against the paper's logic: no ``X``, a size limit, known atoms);
* :func:`robustify` gives the ε-robust formula φ^ε (Section "Construction of
  ε-Robust Formula"): a positive ``p`` becomes ``p_in``, a negated ``!p``
  becomes ``!p_near``;
* :func:`translate` gives its state-based :class:`BuchiAutomaton` (Spot),
  within a :class:`TranslationBudget`.

Every call into Spot lives in :mod:`ltlsyn.logic.spot`.

Examples
--------
>>> from ltlsyn.logic import parse, robustify, translate
>>> phi = robustify(parse("F goal & G !wall", regions=["goal", "wall"]))
>>> phi.text, translate(phi).accepts_lasso([set()], [{"goal_in"}])
('Fgoal_in & G!wall_near', True)
"""

from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard, automaton_to_dot, label_of
from ltlsyn.logic.budget import DEFAULT_BUDGET, Effort, Translation, TranslationBudget
from ltlsyn.logic.formula import Formula, Polarity, parse
from ltlsyn.logic.robust import AtomKind, RobustAtom, RobustFormula, robust_atom_name, robustify
from ltlsyn.logic.spot.decisions import accepts_word
from ltlsyn.logic.spot.translation import translate, translate_bounded

__all__ = [
    "Formula",
    "Polarity",
    "parse",
    "RobustFormula",
    "RobustAtom",
    "AtomKind",
    "robustify",
    "robust_atom_name",
    "BuchiAutomaton",
    "Cube",
    "Guard",
    "label_of",
    "automaton_to_dot",
    "translate",
    "translate_bounded",
    "accepts_word",
    "TranslationBudget",
    "DEFAULT_BUDGET",
    "Effort",
    "Translation",
]
