"""Planning on the abstraction: the product, an accepting lasso, and the plan.

* :func:`build_product` — the product of the FTS and the Büchi automaton of
  φ^ε, as CSR arrays (:class:`Product`);
* :func:`find_lasso` — an accepting lasso, any one fast or one of minimum cost
  (:func:`transition_costs`), or an :class:`Unrealizable` answer that says why;
* :class:`Plan` — the lasso projected on cells (a prefix and a cycle of
  :class:`Step`), JSON in and out;
* :func:`plan_problem` — the pipeline's planning stage for a problem
  (:class:`Planning`); :func:`find_plan` the same from an FTS, an automaton and
  an initial cell;
* :func:`cut_plan` — the plan cut into route segments, each with one continuous
  certified law over its cells (:class:`SegmentedPlan` of :class:`Segment`;
  docs/route_laws.md).

Examples
--------
>>> from abstraction.certify import FTS
>>> from ltlsyn.logic import translate
>>> from ltlsyn.planning import find_plan
>>> fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 1)], centres=[[0, 0], [1, 0]])
>>> plan = find_plan(fts, translate("F G a"), 0, mode="optimal")
>>> plan.cells_prefix, plan.cells_cycle
((0,), (1,))
"""

from ltlsyn.planning.construction import build_product
from ltlsyn.planning.costs import transition_costs
from ltlsyn.planning.cutting import cut_plan
from ltlsyn.planning.lasso import Lasso, find_lasso
from ltlsyn.planning.plans import Plan, Step, find_plan, plan_from_lasso
from ltlsyn.planning.product import Product
from ltlsyn.planning.segments import Handover, Segment, SegmentedPlan, SegmentEnd
from ltlsyn.planning.stage import Planning, plan_problem
from ltlsyn.planning.unrealizable import Unrealizable, UnrealizableReason

__all__ = [
    "Product",
    "build_product",
    "Lasso",
    "find_lasso",
    "transition_costs",
    "Unrealizable",
    "UnrealizableReason",
    "Step",
    "Plan",
    "plan_from_lasso",
    "find_plan",
    "Planning",
    "plan_problem",
    "cut_plan",
    "SegmentedPlan",
    "Segment",
    "SegmentEnd",
    "Handover",
]
