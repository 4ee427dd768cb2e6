"""abstraction: the continuous half of ltlsyn.

Dynamics, polyhedral regions and their ε-contraction/expansion, the
proposition-preserving partition, local feedback laws and the finite transition
system.  This package knows nothing of formulas or automata and never imports
:mod:`ltlsyn`.
"""
