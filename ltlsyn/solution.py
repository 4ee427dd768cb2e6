"""The results of :func:`ltlsyn.solve`, stage by stage: :class:`Solution` and its parts.

:class:`Abstraction` (stage 1), :class:`Failure` (why an execution failed) and
:class:`Solution` (everything, with the status and its reason) are data only; the
algorithms that make them are in :mod:`ltlsyn.pipeline`.

Examples
--------
>>> import ltlsyn
>>> sol = ltlsyn.solve(ltlsyn.load_problem("models/paper_example1.toml"), baseline=False)
>>> isinstance(sol, Solution), sol.failure is None, sol.reason.startswith("the prefix")
(True, True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from abstraction.certify.fts import FTS
from abstraction.geometry.polytopes import Polytope
from abstraction.partition.simplicial import Partition
from ltlsyn.execution.baseline import PeriodicBaseline
from ltlsyn.execution.runs import Run
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.planning.segments import SegmentedPlan
from ltlsyn.problem import Problem
from ltlsyn.status import Status
from ltlsyn.verification import Verification

__all__ = ["Abstraction", "Failure", "Solution"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Abstraction:
    """The ε-robust abstraction of a problem.

    Attributes
    ----------
    workspace : Polytope
        The workspace contracted by the margin.
    robust_regions : dict
        Robust atom name → its polytope (contracted or expanded region).
    partition : Partition
    fts : FTS
        Cells, labels (robust atom names), certified transitions and laws.
    cell_size : float
        The partition's ``max_cell_size``.
    seconds : float
    """

    workspace: Polytope
    robust_regions: dict[str, Polytope]
    partition: Partition
    fts: FTS
    cell_size: float
    seconds: float

    def __repr__(self) -> str:
        return f"Abstraction({self.partition!r}, {self.fts!r}, cell_size={self.cell_size:g})"


@dataclass(frozen=True, kw_only=True)
class Failure:
    """Why an execution failed: the stage, what failed, and the message.

    Examples
    --------
    >>> Failure(stage="simulation", cause="deadline", message="step 3 ...").cause
    'deadline'
    """

    stage: str
    cause: str
    message: str


@dataclass(frozen=True, kw_only=True, eq=False)
class Solution:
    """Everything :func:`solve` produced, stage by stage.

    Attributes
    ----------
    problem : Problem
    status : Status
    abstraction : Abstraction or None
        None for a given global feedback.
    aut : BuchiAutomaton
    planning : Planning or None
        The product and the plan (or why there is none).
    segments : SegmentedPlan or None
        The plan's route segments and their laws (``[planner] laws = "route"``).
    run : Run or None
    verification : Verification or None
    baseline : PeriodicBaseline or None
        Periodic sampling with the same tube error, for comparison.
    a_priori_period : float or None
        The sampling period the route laws' bounds prove to keep the tube, before
        any run (:func:`~ltlsyn.execution.apriori.a_priori_period`); None without
        route laws, with delays, or for systems without a rate bound.
    failure : Failure or None
        Why the execution failed (the run is then the part up to the failure).
    timings : dict
        Seconds per stage.
    skipped : dict
        Optional stages that did not run (or did not finish), with the reason: the
        periodic baseline when the time limit struck first.
    """

    problem: Problem
    status: Status
    aut: BuchiAutomaton
    abstraction: Abstraction | None = None
    planning: Any = None
    segments: SegmentedPlan | None = None
    run: Run | None = None
    verification: Verification | None = None
    baseline: PeriodicBaseline | None = None
    a_priori_period: float | None = None
    failure: Failure | None = None
    timings: dict[str, float] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)

    def _repr_html_(self) -> str:
        """Jupyter: a summary table and the workspace figure.

        The figure is :func:`ltlsyn.figures.plot_workspace` of the run (with the
        partition and the plan's cells for a 2-D abstraction), or
        :func:`~ltlsyn.figures.plot_reachability` when there is no plan; inline PNG.
        """
        import html

        rows = [
            ("model", self.problem.name),
            ("formula", self.problem.formula.text),
            ("robust formula", self.problem.robust.text),
            ("ε", f"{self.problem.eps:g}"),
            ("status", self.status.value),
            ("reason", self.reason),
        ]
        if self.abstraction is not None:
            rows.append(("abstraction", repr(self.abstraction.fts)))
        if self.segments is not None:
            rows.append(("route segments", repr(self.segments)))
        if self.run is not None:
            run = self.run
            rows.append(("events", f"{run.n_events} ({run.trigger})"))
            rows.append(("tube error", f"{run.tube_error:.4g} (ε = {self.problem.eps:g})"))
        if "total" in self.timings:
            rows.append(("seconds", f"{self.timings['total']:.3g}"))
        cell = "<tr><th style='text-align:left'>{}</th><td>{}</td></tr>"
        body = "".join(cell.format(html.escape(k), html.escape(str(v))) for k, v in rows)
        return f"<table>{body}</table>{self._figure_html()}"

    def _figure_html(self) -> str:
        """The workspace figure as an inline PNG ``<img>`` (empty if it cannot be drawn)."""
        import base64
        import html
        import io

        from ltlsyn.figures import plot_reachability, plot_workspace

        part = self.abstraction.partition if self.abstraction is not None else None
        if self.planning is not None and self.planning.plan is None and part is not None:
            fig = plot_reachability(self.problem, part, self.planning)
        else:
            cells = self.planning.plan_cells() if self.planning is not None else ()
            fig = plot_workspace(self.problem, self.run, partition=part, cells=cells)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=80, bbox_inches="tight")
        data = base64.b64encode(buffer.getvalue()).decode("ascii")
        return f"<img alt='{html.escape(self.problem.name)}' src='data:image/png;base64,{data}'/>"

    def __repr__(self) -> str:
        run = f", {self.run!r}" if self.run is not None else ""
        return f"Solution({self.problem.name!r}: {self.status.value}{run})"

    @property
    def reason(self) -> str:
        """Why the status is what it is, in one sentence."""
        if self.failure is not None:
            return f"the execution failed ({self.failure.cause}): {self.failure.message}"
        if self.verification is not None:
            return self.verification.reason
        if self.planning is not None and self.planning.plan is None:
            return "no plan exists on this abstraction"
        return ""
