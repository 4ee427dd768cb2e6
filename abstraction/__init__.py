"""abstraction: the continuous half of ltlsyn.

Everything continuous, one subpackage per concern:

* :mod:`abstraction.geometry` — polytopes, boxes, balls, ε-contraction and
  ε-expansion;
* :mod:`abstraction.dynamics` — the dynamics catalogue, input and Lipschitz
  bounds, feedback laws;
* :mod:`abstraction.partition` — the conforming simplicial partition with exact
  region labels;
* :mod:`abstraction.certify` — Habets–van Schuppen vertex conditions, batched
  vertex LPs, the finite transition system (FTS) whose transitions they certify.

This package knows nothing of formulas or automata and never imports
:mod:`ltlsyn` (``docs/architecture.md``; ``tests/test_layers.py`` checks it).
"""
