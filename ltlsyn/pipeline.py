"""The whole pipeline (docs/architecture.md), stage by stage, with results as objects.

:func:`solve` runs, for a :class:`~ltlsyn.problem.Problem`:

1. :func:`abstract` — the robust regions (contracted/expanded by the margin), the
   partition of the contracted workspace and the FTS with certified laws;
2. :func:`robust_automaton` — the Büchi automaton of φ^ε (Spot);
3. :func:`~ltlsyn.planning.plan_problem` — the product and an accepting lasso,
   projected on cells;
4. :func:`route_laws` — the plan cut into segments, one certified continuous route
   law each (``[planner] laws = "route"``, the default; docs/route_laws.md);
5. :func:`execute` — the event-triggered execution of the segments (or of the
   plan's per-cell laws, or of the given global feedback) beside its
   continuous-feedback reference;
6. :func:`~ltlsyn.verification.verify` — the independent final check: the
   event-triggered trajectory's labels on the ORIGINAL regions, every crossing
   located on the dense output, the word checked against the ORIGINAL formula by
   Spot; and the tube.

A problem with a given global feedback (the paper's Example 1) skips 1, 3 and 4:
its reference trajectory is checked against φ^ε on the robust regions instead
(the feedback is verified, not synthesized).

``status`` (a :class:`~ltlsyn.status.Status`) comes from the monitor, not from the
plan: ``SATISFIED`` when the monitored prefix and what is proven about the time
after the run satisfy φ and the tube held, ``VIOLATED`` when they provably do not,
the tube broke or the execution failed (:attr:`Solution.failure`),
``INCONCLUSIVE`` when neither can be proven (docs/verdicts.md), ``UNREALIZABLE``
when no plan exists on this abstraction.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from abstraction.certify.fts import FTS
from abstraction.certify.routes import RouteOptions
from abstraction.certify.transitions import build_fts
from abstraction.exceptions import PartitionLimitError
from abstraction.geometry.polytopes import Polytope
from abstraction.partition.construction import build_partition
from ltlsyn.exceptions import (
    ExecutionFailure,
    ResourceLimitError,
    SimulationError,
    TriggerError,
)
from ltlsyn.execution.apriori import a_priori_period, segment_sampling
from ltlsyn.execution.baseline import SCREEN_CONFIDENCE, periodic_baseline, tube_limit
from ltlsyn.execution.routes import simulate_route
from ltlsyn.execution.runs import Run
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.simulation import simulate, simulate_plan
from ltlsyn.execution.trigger_design import TriggerDesign
from ltlsyn.execution.triggers import PeriodicTrigger, Trigger
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.logic.continuation import Continuation
from ltlsyn.logic.spot.translation import translate
from ltlsyn.options import LawKind, TriggerKind, TriggerSpec
from ltlsyn.planning.cutting import cut_plan
from ltlsyn.planning.plans import Plan
from ltlsyn.planning.segments import SegmentedPlan
from ltlsyn.problem import Problem
from ltlsyn.run_setup import delay_model as _delays
from ltlsyn.run_setup import delay_tolerant, trigger_design
from ltlsyn.run_setup import solver_options as _options
from ltlsyn.solution import Abstraction, Failure, Solution
from ltlsyn.status import Status
from ltlsyn.verification import plan_continuation, verify

__all__ = [
    "Abstraction",
    "Solution",
    "Failure",
    "abstract",
    "robust_automaton",
    "route_laws",
    "execute",
    "solve",
    "default_cell_size",
]

Progress = Callable[[str], None]

#: Relative tolerance of the periodic baseline's search runs (its answer is rerun at the
#: problem's own tolerance); measured on Example 2, the tube error moves by 1e-4 of itself.
SCREEN_RTOL = 1e-5


def _quiet(_: str) -> None:
    return None


def default_cell_size(workspace: Polytope) -> float:
    """Default ``max_cell_size``: a twentieth of the workspace's largest extent."""
    lo, hi = workspace.bbox.T
    return float(np.max(hi - lo) / 20.0)


def abstract(problem: Problem) -> Abstraction:
    """Partition and FTS of a problem (stage 1).

    Examples
    --------
    >>> from ltlsyn.io import load_model
    >>> from ltlsyn.io import problem_from_model
    >>> a = abstract(problem_from_model(load_model("models/patrol_rooms.toml")))
    >>> a.fts.n_cells == a.partition.n_cells > 0
    True
    """
    start = time.perf_counter()
    workspace = problem.contracted_workspace()
    regions = problem.robust_regions()
    size = problem.abstraction.max_cell_size or default_cell_size(problem.workspace)
    try:
        part = build_partition(
            workspace, regions, max_cell_size=size, max_cells=problem.abstraction.max_cells
        )
    except PartitionLimitError as exc:
        raise problem.error(
            "abstraction.max_cells",
            f"{exc} (in the model: raise abstraction.max_cells or abstraction.max_cell_size)",
        ) from None
    fts = build_fts(part, problem.dyn)
    return Abstraction(
        workspace=workspace,
        robust_regions=regions,
        partition=part,
        fts=fts,
        cell_size=size,
        seconds=time.perf_counter() - start,
    )


def robust_automaton(problem: Problem) -> BuchiAutomaton:
    """The state-based Büchi automaton of φ^ε (stage 2)."""
    return translate(problem.robust)


def route_laws(problem: Problem, abstraction: Abstraction, plan: Plan) -> SegmentedPlan:
    """The plan cut into segments, each with its certified route law (stage 4).

    Each law must contract the tube error at ``[planner] route_contraction``
    (``RouteOptions.expansion_cap = −route_contraction``); its halo is ε.

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    >>> a = ltlsyn.abstract(problem)
    >>> plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    >>> segments = route_laws(problem, a, plan)
    >>> sum(len(s.cells) for s in segments.segments) >= len(segments.segments) > 0
    True
    """
    ws = abstraction.workspace
    options = RouteOptions(
        halo_radius=float(problem.eps), expansion_cap=-float(problem.planner.route_contraction)
    )
    return cut_plan(plan, abstraction.partition, problem.dyn, options=options, domain=(ws.A, ws.b))


def _as_design(problem: Problem, trigger: Trigger) -> TriggerDesign:
    """A periodic trigger as the design of a route run (the only fixed trigger one takes)."""
    if not isinstance(trigger, PeriodicTrigger):
        raise SimulationError(
            f"execute: a route run takes a TriggerDesign (or a PeriodicTrigger), not {trigger!r}"
        )
    return dataclasses.replace(
        trigger_design(problem), kind=TriggerKind.PERIODIC, period=trigger.period
    )


def _screening_options(opts: SimulationOptions) -> SimulationOptions:
    """Looser solver settings for the baseline's search runs (its answer is rerun at ``opts``)."""
    return dataclasses.replace(
        opts, rtol=max(opts.rtol, SCREEN_RTOL), atol=max(opts.atol, SCREEN_RTOL * 1e-2)
    )


def execute(
    problem: Problem,
    *,
    fts: FTS | None = None,
    plan: Plan | None = None,
    segments: SegmentedPlan | None = None,
    trigger: Trigger | TriggerDesign | TriggerSpec | TriggerKind | str | None = None,
    options: SimulationOptions | None = None,
) -> Run:
    """Event-triggered execution (stage 5).

    With ``segments`` (from :func:`route_laws`): one reference and one route law per
    segment (:func:`~ltlsyn.execution.simulate_route`).  With ``fts`` and ``plan``:
    each step by its transition's law (:func:`~ltlsyn.execution.simulate_plan`).
    For a problem with a given global feedback: that feedback.  ``trigger``
    overrides the problem's trigger design (used for the periodic baseline),
    ``options`` the solver settings of its ``[simulation]`` table.  ``trigger`` may
    also be a :class:`~ltlsyn.options.TriggerSpec` or a kind name (``"delta"``,
    ``"dynamic_delta"``, …; a periodic trigger needs a spec with its period): the
    problem's trigger is then replaced by it.
    """
    if isinstance(trigger, str | TriggerKind):
        try:
            kind = TriggerKind(trigger)
        except ValueError:
            raise TriggerError(
                f"execute: trigger={trigger!r} is not one of {[k.value for k in TriggerKind]}"
            ) from None
        if kind is TriggerKind.PERIODIC:
            raise TriggerError(
                "execute: a periodic trigger needs its period: pass "
                "TriggerSpec(kind='periodic', period=...)"
            )
        trigger = TriggerSpec(kind=kind, constants=problem.trigger.constants)
    if isinstance(trigger, TriggerSpec):
        trigger = trigger_design(dataclasses.replace(problem, trigger=trigger))
    design = trigger if trigger is not None else trigger_design(problem)
    opts = options if options is not None else _options(problem)
    if problem.feedback is not None:
        trig = design
        if isinstance(design, TriggerDesign):
            trig = design.for_law(
                problem.dyn, problem.feedback, 0.0, problem.x0, horizon=problem.simulation.horizon
            )
            if _delays(problem) is not None:
                trig = delay_tolerant(problem, trig)
        return simulate(
            problem.dyn,
            problem.feedback,
            problem.x0,
            trigger=trig,
            horizon=problem.simulation.horizon,
            delays=_delays(problem),
            options=opts,
        )
    if segments is not None:
        if not isinstance(design, TriggerDesign):
            design = _as_design(problem, design)
        return simulate_route(
            problem.dyn,
            segments,
            problem.x0,
            trigger=design,
            eps=float(problem.eps),
            laps=problem.simulation.laps,
            delays=_delays(problem),
            options=opts,
        )
    if fts is None or plan is None:
        raise SimulationError(
            "execute: a problem without a given feedback needs segments= (from route_laws()) "
            "or fts= and plan= (from abstract() and plan_problem())"
        )
    return simulate_plan(
        problem.dyn,
        fts,
        plan,
        problem.x0,
        trigger=design,
        laps=problem.simulation.laps,
        delays=_delays(problem),
        options=_options(problem),
    )


def _check_time(problem: Problem, start: float, stage: str) -> None:
    limit = problem.limits.time_limit
    if limit is not None and time.perf_counter() - start > limit:
        raise ResourceLimitError(
            f"time limit of {limit:g} s reached after the {stage} stage; raise limits.time_limit "
            "(or --time-limit), or coarsen the abstraction (abstraction.max_cell_size)"
        )


def solve(problem: Problem, *, progress: Progress = _quiet, baseline: bool = True) -> Solution:
    """Run the whole pipeline on ``problem``.

    Parameters
    ----------
    problem : Problem
    progress : callable, optional
        Called with a short message before each stage.
    baseline : bool
        Also find the periodic sampling that keeps the same tube error.

    Examples
    --------
    >>> from ltlsyn.io import load_model
    >>> from ltlsyn.io import problem_from_model
    >>> sol = solve(problem_from_model(load_model("models/paper_example1.toml")), baseline=False)
    >>> str(sol.status), sol.run.n_events
    ('satisfied', 9)
    """
    start = time.perf_counter()
    timings: dict[str, float] = {}

    def stage(name: str, fn: Callable[[], Any], *, optional: bool = False) -> Any:
        progress(name)
        t = time.perf_counter()
        out = fn()
        timings[name] = time.perf_counter() - t
        if not optional:  # an optional stage that ran over keeps its result
            _check_time(problem, start, name)
        return out

    aut = stage("automaton", lambda: robust_automaton(problem))
    abstraction = planning = segments = None
    a_priori: float | None = None
    lap_start = None
    if problem.feedback is None:
        from ltlsyn.planning.stage import plan_problem

        abstraction = stage("abstraction", lambda: abstract(problem))
        planning = stage("planning", lambda: plan_problem(problem, abstraction.fts, aut))
        if planning.plan is None:
            timings["total"] = time.perf_counter() - start
            return Solution(
                problem=problem,
                status=Status.UNREALIZABLE,
                aut=aut,
                abstraction=abstraction,
                planning=planning,
                timings=timings,
            )
        plan = planning.plan
        if problem.planner.laws is LawKind.ROUTE:
            segments = stage("laws", lambda: route_laws(problem, abstraction, plan))
            a_priori = _a_priori_period(problem, segments)

        def rerun(trig: Any = None, options: SimulationOptions | None = None) -> Run:
            return execute(
                problem,
                fts=abstraction.fts,
                plan=plan,
                segments=segments,
                trigger=trig,
                options=options,
            )

        run, failure = _simulated(stage, rerun)
        if failure is None:
            lap_start = _last_lap_start(run, plan, segments, problem.simulation.laps)
            continuation = Continuation.anything(
                reason=(
                    "the trigger proves no tube bound beyond the run (periodic sampling, the "
                    "oracle, or estimated constants), so the plan's certificates do not carry over"
                ),
            )
            if run.tube_proven:
                continuation = plan_continuation(
                    problem, abstraction.fts, plan, in_cycle=lap_start is not None
                )
            verification = stage(
                "monitoring",
                lambda: verify(problem, run, continuation=continuation, lap_start=lap_start),
            )
    else:

        def rerun(trig: Any = None, options: SimulationOptions | None = None) -> Run:
            return execute(problem, trigger=trig, options=options)

        run, failure = _simulated(stage, rerun)
        if failure is None:
            verification = stage("monitoring", lambda: verify(problem, run))
    if failure is not None:
        timings["total"] = time.perf_counter() - start
        return Solution(
            problem=problem,
            status=Status.VIOLATED,
            aut=aut,
            abstraction=abstraction,
            planning=planning,
            segments=segments,
            run=run,
            a_priori_period=a_priori,
            failure=failure,
            timings=timings,
        )
    base = None
    skipped: dict[str, str] = {}
    limit = problem.limits.time_limit
    if baseline and run.n_events > 0:
        # an optional stage: the time limit skips it, and never loses the solution
        if limit is not None and time.perf_counter() - start > limit:
            skipped["periodic_baseline"] = f"the time limit of {limit:g} s was reached before it"
        else:
            # a periodic run stops once it breaks the tube it must keep
            full = dataclasses.replace(_options(problem), tube_limit=tube_limit(run))
            loose = _screening_options(full)

            try:
                base = stage(
                    "periodic_baseline",
                    lambda: periodic_baseline(
                        run,
                        lambda trig: rerun(trig, full),
                        screen=lambda trig: rerun(trig, loose),
                        confidence=SCREEN_CONFIDENCE,
                    ),
                    optional=True,
                )
            except ResourceLimitError as exc:  # the time limit struck during the search
                skipped["periodic_baseline"] = str(exc)
    timings["total"] = time.perf_counter() - start
    status = verification.status
    return Solution(
        problem=problem,
        status=status,
        aut=aut,
        abstraction=abstraction,
        planning=planning,
        segments=segments,
        run=run,
        verification=verification,
        baseline=base,
        a_priori_period=a_priori,
        timings=timings,
        skipped=skipped,
    )


def _simulated(stage: Callable[[str, Callable[[], Any]], Any], rerun: Callable[[], Run]) -> Any:
    """The run, or the run up to its failure and the :class:`Failure`."""
    try:
        return stage("simulation", rerun), None
    except ExecutionFailure as exc:  # the run up to the failure (None if it failed at once)
        return exc.run, Failure(stage="simulation", cause=exc.cause, message=str(exc))


def _a_priori_period(problem: Problem, segments: SegmentedPlan) -> float | None:
    """The period the segments' bounds prove for periodic sampling (None with delays).

    With transmission delays the held input of the previous sample acts longer
    than the period, which docs/route_laws.md §8 does not cover.
    """
    if _delays(problem) is not None:
        return None
    design = trigger_design(problem)
    sampling = segment_sampling(
        segments,
        problem.dyn,
        eps=float(problem.eps),
        laps=problem.simulation.laps,
        lo=design.lo,
        hi=design.hi,
        stay_time=_options(problem).self_loop_time,
    )
    return None if sampling is None else a_priori_period(sampling, float(problem.eps))


def _last_lap_start(
    run: Run, plan: Plan, segments: SegmentedPlan | None, laps: int
) -> float | None:
    """Start time of the last lap: the leg that begins the last copy of the cycle."""
    if laps < 1 or not plan.cycle:
        return None
    if segments is not None:
        if not segments.cycle:
            return None
        index = len(segments.prefix) + (laps - 1) * len(segments.cycle)
    else:
        index = len(plan.prefix) + (laps - 1) * len(plan.cycle)
    legs = run.legs
    return float(legs[index].start) if index < len(legs) else None
