"""Stage 3 of the pipeline: product, accepting lasso and plan, for a problem.

:func:`plan_problem` locates the initial cell (the cell of the tube point of
x0: the look-ahead point for the unicycle), builds the product of the FTS and
the automaton of φ^ε (:func:`ltlsyn.planning.build_product`), searches it
(:func:`ltlsyn.planning.find_lasso`, in the problem's planner mode) and projects
the lasso on cells (:func:`ltlsyn.planning.plan_from_lasso`).  The result keeps the
product so it can be exported and reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from abstraction.certify.fts import FTS
from abstraction.exceptions import GeometryError
from ltlsyn.exceptions import ResourceLimitError
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.options import PlanCost
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.lasso import Lasso, find_lasso
from ltlsyn.planning.plans import Plan, plan_from_lasso
from ltlsyn.planning.product import Product
from ltlsyn.planning.sample_cost import predicted_samples
from ltlsyn.planning.unrealizable import Unrealizable
from ltlsyn.problem import Problem

__all__ = ["Planning", "plan_problem"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Planning:
    """Product, lasso and plan of a problem — or why there is no plan.

    Attributes
    ----------
    cell0 : int
        The initial cell.
    product : Product
    lasso : Lasso or None
    plan : Plan or None
    unrealizable : Unrealizable or None
    mode : str
    """

    cell0: int
    product: Product
    lasso: Lasso | None
    plan: Plan | None
    unrealizable: Unrealizable | None
    mode: str

    def __repr__(self) -> str:
        found = repr(self.plan) if self.plan is not None else f"unrealizable: {self.unrealizable}"
        return f"Planning(mode={self.mode!r}, {self.product!r}, {found})"

    def reachable_cells(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """The cells the product search reaches from its initial states, and where it accepts.

        The cells of the reachable product states, and of the reachable accepting
        ones: where a plan could go, and where it could accept.

        Examples
        --------
        >>> import ltlsyn
        >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
        >>> fts = ltlsyn.abstract(problem).fts
        >>> planning = ltlsyn.plan_problem(problem, fts, ltlsyn.robust_automaton(problem))
        >>> reach, accepting = planning.reachable_cells()
        >>> set(planning.plan_cells()) <= set(reach), set(accepting) <= set(reach)
        (True, True)
        """
        import numpy as np
        from scipy.sparse.csgraph import breadth_first_order

        prod = self.product
        seen = np.zeros(prod.n_states, dtype=bool)
        graph = prod.graph()
        for root in prod.initial.tolist():
            if not seen[root]:
                seen[breadth_first_order(graph, root, return_predecessors=False)] = True
        cells = prod.cells
        reach = tuple(int(c) for c in np.unique(cells[seen]))
        accepting = tuple(int(c) for c in np.unique(cells[seen & prod.accepting]))
        return reach, accepting

    def plan_cells(self) -> tuple[int, ...]:
        """The cells the plan visits (empty without a plan)."""
        if self.plan is None:
            return ()
        return tuple(dict.fromkeys((*self.plan.cells_prefix, *self.plan.cells_cycle)))

    def summary(self) -> dict[str, Any]:
        """The ``product``, ``plan`` and ``unrealizable`` entries of ``report.json``."""
        prod = self.product
        out: dict[str, Any] = {
            "product": {
                "states": prod.n_states,
                "edges": prod.n_edges,
                "complete": prod.complete,
                "initial_cell": self.cell0,
            },
            "plan": None,
            "unrealizable": None,
        }
        if self.plan is not None:
            out["plan"] = {
                "mode": self.mode,
                "prefix": list(self.plan.cells_prefix),
                "cycle": list(self.plan.cells_cycle),
                "cost": self.plan.cost,
                "prefix_cost": self.plan.prefix_cost,
                "cycle_cost": self.plan.cycle_cost,
            }
        if self.unrealizable is not None:
            out["unrealizable"] = {
                "reason": self.unrealizable.reason.value,
                "message": self.unrealizable.message,
                "hint": self.unrealizable.hint,
            }
        return out


def initial_cell(problem: Problem, fts: FTS) -> int:
    """The cell containing the tube point of x0 (the look-ahead point for the unicycle)."""
    point = problem.tube_position(problem.x0)
    try:
        return fts.cell_of(point)
    except GeometryError as exc:
        raise problem.error("initial.state", str(exc)) from None


def plan_problem(problem: Problem, fts: FTS, aut: BuchiAutomaton, *, cost: Any = None) -> Planning:
    """Product, lasso and plan for ``problem`` on its FTS and automaton.

    ``cost`` (one number per FTS transition) overrides ``[planner] cost``; for
    ``cost = "samples"`` each transition's predicted samples are computed here
    (:func:`~ltlsyn.planning.sample_cost.predicted_samples`).

    Raises
    ------
    ResourceLimitError
        The product space (cells × automaton states, what the build allocates)
        exceeds ``limits.max_product_states``; checked before building.

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    >>> planning = plan_problem(problem, ltlsyn.abstract(problem).fts,
    ...                         ltlsyn.robust_automaton(problem))
    >>> planning.plan is not None, planning.unrealizable is None
    (True, True)
    """
    cell0 = initial_cell(problem, fts)
    mode = problem.planner.mode
    limit = problem.limits.max_product_states
    pairs = fts.n_cells * aut.n_states
    if pairs > limit:
        # the one-pass build generates the moves of every (cell, automaton state) pair
        raise ResourceLimitError(
            f"the product space has {fts.n_cells} cells × {aut.n_states} automaton states = "
            f"{pairs} states, above limits.max_product_states = {limit}; raise that limit or "
            "coarsen the abstraction (abstraction.max_cell_size)"
        )
    # the whole reachable product, also in fast mode: on these systems the vectorized
    # build is faster than the on-the-fly exploration that stops at the first lasso
    # (python -m benchmarks.product, rows fast_early_stop), and it is what DOT shows
    prod = build_product(fts, aut, cell0)
    if cost is None and problem.planner.cost is PlanCost.SAMPLES:
        cost = predicted_samples(
            fts, problem.dyn, eps=problem.eps, contraction=problem.planner.route_contraction
        )
    found = find_lasso(prod, mode=mode, cost=problem.planner.cost if cost is None else cost)
    if isinstance(found, Unrealizable):
        return Planning(
            cell0=cell0, product=prod, lasso=None, plan=None, unrealizable=found, mode=mode
        )
    return Planning(
        cell0=cell0,
        product=prod,
        lasso=found,
        plan=plan_from_lasso(found),
        unrealizable=None,
        mode=mode,
    )
