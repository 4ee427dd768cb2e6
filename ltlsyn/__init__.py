"""ltlsyn: event-triggered controller synthesis under temporal-logic constraints.

The pipeline (see DESIGN.md): formula → ε-robust formula → Büchi automaton (Spot);
workspace and regions → ε-robust partition → finite transition system with
certified local feedback laws (:mod:`abstraction`); product and accepting
lasso → plan; event-triggered execution and monitoring of the result.
"""

__version__ = "0.1.0"
