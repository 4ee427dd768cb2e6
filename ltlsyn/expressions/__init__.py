"""The expression language of model files and bundles: parsed, never executed.

Dynamics and feedback laws are given as text such as ``"-sin(x1) - x2*u"``.
:func:`parse_expression` (:mod:`~ltlsyn.expressions.parsing`, its own tokenizer and
recursive-descent parser; nothing reaches ``eval``) gives a tree;
:func:`compile_vector`, :func:`evaluate_tree` and :func:`derivative`
(:mod:`~ltlsyn.expressions.evaluation`) evaluate and differentiate it with numpy.
numpy only: model files (:mod:`ltlsyn.io`) and the exported controller's runtime
(:mod:`ltlsyn.runtime`) both read it.

Examples
--------
>>> import numpy as np
>>> f = compile_vector([parse_expression("-x2", n_states=2)], n_states=2)
>>> f(0.0, np.array([0.0, 1.0])).tolist()
[-1.0]
"""

from ltlsyn.expressions.evaluation import compile_vector, derivative, evaluate_tree
from ltlsyn.expressions.parsing import Expr, parse_expression, to_text, variables

__all__ = [
    "parse_expression",
    "Expr",
    "to_text",
    "variables",
    "compile_vector",
    "evaluate_tree",
    "derivative",
]
