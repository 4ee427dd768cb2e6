r"""What ``ltlsyn solve`` writes: ``report.json``, exports, the trajectory and figures.

:func:`report` turns a :class:`~ltlsyn.pipeline.Solution` into the JSON-ready
report; :func:`write_outputs` writes every file through an
:class:`~ltlsyn.io.OutputDir` (atomically, deleting nothing):

============== ===========================================================
file            content
============== ===========================================================
report.json     the report (see :func:`report` for its keys)
buchi.hoa       the Büchi automaton of φ^ε, HOA format
fts.dot         the FTS (plan cells highlighted), for a synthesized problem
product.dot     the reachable product with the lasso highlighted (size-capped)
plan.json       the plan: prefix and cycle steps
controller.json the controller and its certificate (route laws; docs/controller.md)
trajectory.csv  ``t, xe1…xen, xr1…xrn, event`` per output time (event: samples sent)
\\*.png          the figures of :mod:`ltlsyn.figures`
============== ===========================================================
"""

from __future__ import annotations

import functools
import io
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from abstraction.certify.fts import fts_to_dot
from ltlsyn.exceptions import LtlsynError
from ltlsyn.execution.apriori import a_priori_events
from ltlsyn.execution.runs import Run
from ltlsyn.io.controller_file import controller_json, why_no_bundle
from ltlsyn.io.export import planning_files
from ltlsyn.io.output import OutputDir
from ltlsyn.pipeline import Solution
from ltlsyn.status import Status
from ltlsyn.verification import TrajectoryVerdict, Verification

__all__ = [
    "build_report",
    "build_error_report",
    "trajectory_csv",
    "run_csv",
    "write_outputs",
    "write_error_report",
]


def _num(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _letters(word: list[frozenset[str]]) -> list[list[str]]:
    return [sorted(w) for w in word]


def build_report(solution: Solution) -> dict[str, Any]:
    """The report of a solution, as a JSON-ready dict.

    Keys: ``model``, ``formula``, ``robust_formula``, ``epsilon``, ``status``,
    ``abstraction`` {``cells``, ``transitions``, ``seconds``, ``cell_size``},
    ``automaton`` {``states``, ``edges``}, ``product`` {``states``, ``edges``},
    ``plan`` {``prefix``, ``cycle``, ``cost``} or null, ``unrealizable`` (the reason)
    or null, ``simulation`` {``trigger``, ``horizon``, ``events``,
    ``min_inter_event``, ``mean_inter_event``, ``tube_error``, ``tube_radius``,
    ``tube_coordinates``, ``satisfied``, ``periodic_equivalent_events``,
    ``a_priori_period`` (the period the route laws' bounds prove, docs/route_laws.md;
    null when none is derived or any period works, 0 when none is proven),
    ``a_priori_events``, …},
    ``monitor`` {``prefix``, ``cycle``, ``periodic_part``, ``crossings``},
    ``laws`` {``kind``, ``segments`` (each with its cells, why it ended, its time
    bound, log-norm and Lipschitz bounds), ``splits``, ``executed`` (per executed
    segment: start, end, samples, how it handed over, the restart offset)} or null,
    ``timings`` {stage: seconds}.  ``simulation.more_than_periodic`` says plainly
    whether the triggered run sent more samples than periodic sampling needs for
    the same tube.

    Examples
    --------
    >>> import ltlsyn
    >>> solution = ltlsyn.solve(ltlsyn.load_problem("models/paper_example1.toml"), baseline=False)
    >>> report = build_report(solution)
    >>> report["status"], report["simulation"]["events"], report["plan"]
    ('satisfied', 9, None)
    """
    p = solution.problem
    out: dict[str, Any] = {
        "model": p.name,
        "source": p.source,
        "formula": p.formula.text,
        "robust_formula": p.robust.text,
        "robust_atoms": {
            name: {"region": a.region, "kind": a.kind.value} for name, a in p.robust.atoms.items()
        },
        "epsilon": p.eps,
        "margin": p.margin,
        "dynamics": getattr(p.dyn, "name", type(p.dyn).__name__),
        "status": solution.status.value,
        "reason": solution.reason,
        "failure": None
        if solution.failure is None
        else {
            "stage": solution.failure.stage,
            "cause": solution.failure.cause,
            "message": solution.failure.message,
        },
        "automaton": {
            "states": solution.aut.n_states,
            "edges": solution.aut.n_edges,
            "accepting": len(solution.aut.accepting),
        },
        "abstraction": None,
        "product": None,
        "plan": None,
        "unrealizable": None,
        "simulation": None,
        "monitor": None,
        "laws": None,
        "controller": _controller(solution),
        "timings": {k: round(v, 6) for k, v in solution.timings.items()},
        "skipped": dict(solution.skipped),
    }
    if solution.abstraction is not None:
        a = solution.abstraction
        out["abstraction"] = {
            "cells": a.fts.n_cells,
            "transitions": a.fts.n_transitions,
            "self_loops": int(np.sum(a.fts.sources == a.fts.targets)),
            "cell_size": a.cell_size,
            "seconds": round(a.seconds, 6),
        }
    if solution.planning is not None:
        out.update(solution.planning.summary())
    run = solution.run
    if run is not None:
        ver = solution.verification
        base = solution.baseline
        h = solution.a_priori_period
        out["simulation"] = {
            "trigger": run.trigger,
            "horizon": _num(run.duration),
            "laps": p.simulation.laps if p.feedback is None else None,
            "events": run.n_events,
            "samples": run.n_samples,
            "trigger_events": run.sample_kinds.count("trigger"),
            "switch_events": run.sample_kinds.count("switch"),
            "min_inter_event": _num(run.min_interval),
            "mean_inter_event": _num(run.mean_interval),
            "tube_error": _num(run.tube_error),
            "tube_radius": p.eps,
            "tube_coordinates": run.tube_coordinates,
            "tube_held": ver.tube_held if ver else None,
            "satisfied": ver.satisfied if ver else None,
            "reference_satisfies_robust_formula": (
                None if ver is None or ver.reference is None else ver.reference.status.value
            ),
            "periodic_equivalent_events": base.events if base else None,
            "periodic_equivalent_period": _num(base.period) if base else None,
            "events_over_periodic": _num(base.ratio) if base else None,
            "more_than_periodic": (run.n_events > base.events) if base else None,
            "periodic_equivalent_tube_error": _num(base.tube_error) if base else None,
            "periodic_failing_period": _num(base.failing_period) if base else None,
            "periodic_runs": (
                {
                    "full_tolerance": base.evaluations,
                    "screening": base.screening,
                    "reported_at_full_tolerance": base.confirmed,
                }
                if base
                else None
            ),
            "a_priori_period": _num(h) if h is not None else None,
            "a_priori_events": a_priori_events(run.legs, h) if h is not None else None,
            "predicted_samples": _predicted(solution),
        }
        if solution.segments is not None:
            out["laws"] = _laws(solution)
        if ver is not None:
            out["monitor"] = _monitor(ver)
    return out


def _trajectory(v: TrajectoryVerdict) -> dict[str, Any]:
    """One monitored trajectory's verdict, its word, what is proven after it, the speed bound."""
    cont = v.continuation
    return {
        "status": v.status.value,
        "reason": v.reason,
        "prefix": _letters(v.prefix),
        "after_the_run": {
            "reason": cont.reason,
            "lead": [c.describe() for c in cont.lead],
            "cycle": [c.describe() for c in cont.cycle],
        },
        "speed_bound": {
            "value": _num(v.speed.value),
            "kind": v.speed.kind.value,
            "source": v.speed.source,
        },
        "left_workspace": _num(v.left_workspace) if v.left_workspace is not None else None,
        "crossings": [round(float(t), 9) for t in v.timeline.times],
    }


def _monitor(ver: Verification) -> dict[str, Any]:
    out = {"regions": "original", **_trajectory(ver.trajectory)}
    out["naive_cycle"] = _letters(ver.cycle)
    out["reference"] = None if ver.reference is None else _trajectory(ver.reference)
    return out


def _controller(solution: Solution) -> dict[str, Any]:
    """Whether ``controller.json`` is written, and why not."""
    if solution.failure is not None:
        return {"file": None, "why_not": "the execution failed"}
    why = why_no_bundle(solution)
    return {"file": None if why else "controller.json", "why_not": why}


def _laws(solution: Solution) -> dict[str, Any]:
    """The route segments and how each was executed (docs/route_laws.md)."""
    segments = solution.segments
    run = solution.run
    assert segments is not None and run is not None
    times = np.asarray(run.sample_times, dtype=float)
    executed = []
    for leg in run.legs:
        inside = (times >= leg.start) & (times < leg.end)
        executed.append(
            {
                "segment": leg.segment,
                "start": _num(leg.start),
                "end": _num(leg.end),
                "samples": int(inside.sum()),
                "start_cell": leg.start_cell,
                "restart_offset": _num(leg.restart_offset),
                "handover": str(leg.handover) if leg.handover is not None else None,
                "trigger": leg.trigger,
            }
        )
    return {
        "kind": "route",
        "seconds": round(segments.seconds, 6),
        "segments": [_jsonable(s.summary()) for s in segments.segments],
        "splits": segments.splits(),
        "executed": executed,
    }


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (_num(v) if isinstance(v, float) else v) for k, v in d.items()}


def trajectory_csv(solution: Solution) -> str:
    """``t, xe1…xen, xr1…xrn, event`` per output time of the run.

    ``event`` is the number of samples sent at that time (on the first row with
    that time; usually 1, 2 when two law switches fall on one instant), else 0.
    """
    if solution.run is None:
        raise ValueError("trajectory_csv: the solution has no run (it is unrealizable)")
    return run_csv(solution.run)


def run_csv(run: Run) -> str:
    """``t, xe1…xen, xr1…xrn, event`` per output time of ``run`` (see :func:`trajectory_csv`)."""
    n = run.states.shape[1]
    header = ["t", *[f"xe{i + 1}" for i in range(n)], *[f"xr{i + 1}" for i in range(n)], "event"]
    pending: dict[float, int] = {}
    for t in np.asarray(run.sample_times).tolist():
        pending[t] = pending.get(t, 0) + 1
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for t, xe, xr in zip(
        run.times.tolist(), run.states.tolist(), run.reference.tolist(), strict=True
    ):
        event = pending.pop(t, 0)
        row = [repr(t), *map(repr, xe), *map(repr, xr), str(event)]
        buf.write(",".join(row) + "\n")
    return buf.getvalue()


def _predicted(solution: Solution) -> dict[str, Any] | None:
    """The plan's predicted samples (``cost = "samples"``'s model) against the run's."""
    from ltlsyn.planning.sample_cost import predicted_samples

    p, planning, run, a = solution.problem, solution.planning, solution.run, solution.abstraction
    if planning is None or planning.plan is None or run is None or a is None:
        return None
    if solution.segments is None:
        return None
    plan = planning.plan
    steps = [*plan.prefix, *(list(plan.cycle) * p.simulation.laps)]
    try:
        per_step = predicted_samples(
            a.fts,
            p.dyn,
            eps=p.eps,
            contraction=p.planner.route_contraction,
            transitions=[s.transition for s in steps],
        )
    except LtlsynError:
        return None
    switches = len(run.legs) - 1
    triggered = float(per_step.sum())
    return {
        "triggered": _num(triggered),
        "switches": switches,
        "total": _num(triggered + switches),
        "simulated": run.n_events,
        "model": "the δ-trigger's inter-event bound with each cell's own rates (sample_cost)",
    }


def _draw_run(solution: Solution, out: OutputDir) -> list[str]:
    from ltlsyn.figures import save_figures  # matplotlib is imported only to draw

    assert solution.run is not None
    return save_figures(solution.problem, solution.run, out)


def _draw_reachability(solution: Solution, out: OutputDir) -> list[str]:
    from ltlsyn.figures import save_reachability

    assert solution.abstraction is not None
    return save_reachability(
        solution.problem, solution.abstraction.partition, solution.planning, out
    )


def write_outputs(
    solution: Solution,
    out: OutputDir,
    *,
    figures: bool = True,
    figures_skipped: str | None = None,
) -> list[str]:
    """Write every output file of ``solution`` into ``out``; returns the names written.

    The figures are an optional stage: they are timed (``timings.figures`` in
    ``report.json``; ``timings.total`` is the solve's), and when they cannot be drawn
    (the time limit strikes, or drawing fails) every other file is still written and
    ``report.json`` says why under ``skipped``.  ``figures_skipped`` gives the reason
    when the caller skips them (``figures=False`` without a reason: the user asked).
    ``report.json`` is written last.
    """
    import json
    import time

    from ltlsyn.exceptions import ResourceLimitError

    written = []
    written.append(out.write_text("buchi.hoa", solution.aut.hoa).name)
    if solution.abstraction is not None:
        cells = solution.planning.plan_cells() if solution.planning is not None else ()
        fts_dot = fts_to_dot(solution.abstraction.fts, name=solution.problem.name, highlight=cells)
        written.append(out.write_text("fts.dot", fts_dot).name)
    if solution.planning is not None:
        for name, text in planning_files(solution.planning).items():
            written.append(out.write_text(name, text).name)
    bundle = controller_json(solution) if solution.failure is None else None
    if bundle is not None:
        written.append(out.write_text("controller.json", bundle).name)
    skipped: dict[str, str] = {}
    seconds = None
    draw: Callable[[], list[str]] | None = None
    if solution.run is not None:
        written.append(out.write_text("trajectory.csv", trajectory_csv(solution)).name)
    if figures and solution.run is not None:
        draw = functools.partial(_draw_run, solution, out)
    elif figures and solution.status is Status.UNREALIZABLE and solution.abstraction is not None:
        draw = functools.partial(_draw_reachability, solution, out)
    if draw is not None:
        start = time.perf_counter()
        try:
            written.extend(draw())
        except ResourceLimitError as exc:
            skipped["figures"] = str(exc)
        except Exception as exc:  # an optional stage: it never loses the run
            skipped["figures"] = f"drawing failed: {type(exc).__name__}: {exc}"
        seconds = time.perf_counter() - start
    elif figures_skipped and (solution.run is not None or solution.status is Status.UNREALIZABLE):
        skipped["figures"] = figures_skipped
    data = build_report(solution)
    data["skipped"].update(skipped)
    if seconds is not None:
        data["timings"]["figures"] = round(seconds, 6)
    written.insert(0, out.write_text("report.json", json.dumps(data, indent=2) + "\n").name)
    return written


def build_error_report(
    model: str, stage: str, error: BaseException, *, problem: Any = None
) -> dict[str, Any]:
    """The report of a solve that stopped on an error: status ``error``, the stage, the message.

    Examples
    --------
    >>> r = build_error_report("m.toml", "load", ValueError("no such key"))
    >>> r["status"], r["error"]["stage"], r["error"]["type"], r["error"]["message"]
    ('error', 'load', 'ValueError', 'no such key')
    """
    from ltlsyn.exceptions import USER_ERRORS

    return {
        "model": getattr(problem, "name", None),
        "source": model,
        "formula": getattr(getattr(problem, "formula", None), "text", None),
        "epsilon": getattr(problem, "eps", None),
        "status": "error",
        "reason": f"stopped in the {stage} stage: {' '.join(str(error).split())}",
        "error": {
            "stage": stage,
            "type": type(error).__name__,
            "message": " ".join(str(error).split()),
            "bad_input": isinstance(error, USER_ERRORS),
        },
    }


def write_error_report(
    out: OutputDir, model: str, stage: str, error: BaseException, *, problem: Any = None
) -> str:
    """Write ``report.json`` for a solve that stopped on an error; returns its name."""
    import json

    data = build_error_report(model, stage, error, problem=problem)
    return out.write_text("report.json", json.dumps(data, indent=2) + "\n").name
