"""Trigger benchmark: events, tube error and simulation speed of the event-triggered loop.

Run ``python -m benchmarks.trigger`` (options: ``--repeats``, ``--quick``).  It prints
a table and writes ``benchmarks/results/trigger.json``: one row per (model, trigger)
with ``model``, ``trigger``, ``constants``, ``events`` (the initial sample excluded),
``trigger_events``, ``switch_events``, ``tube_error``, ``eps``, ``min_interval``,
``seconds`` (CPU seconds, median of the repeats; ``wall_seconds`` beside it),
``events_per_second``, and the periodic baseline
measured in the same process: the largest period whose periodic run keeps the same
tube error (:func:`ltlsyn.execution.periodic_baseline`, bisection), its events and run time,
``events_ratio_vs_periodic`` and ``seconds_ratio_vs_periodic``.

Models.

* ``example1``: the paper's Example 1 (ε = 0.05, x(0) = (0, 1) and horizon 15 from
  ``models/paper_example1.toml``; dynamics and law from the catalogue,
  ``paper_example1()``), the δ-trigger with the paper's unit constants and with
  estimated constants, the state-difference and κ triggers.
* ``example2``: the paper's Example 2 as ``models/paper_example2.toml`` poses it
  (unicycle, ``F r2 & (!r2 U r1) & G !r3``, ε = 0.25, look-ahead 0.2): the pipeline's
  abstraction (``ltlsyn.pipeline.abstract``), automaton and plan
  (``ltlsyn.planning.plan_problem``), executed for the model's laps on per-cell laws
  (``[planner] laws = "cell"``, the earlier design).  Constants ``"auto"``: the
  certified exit laws have K = 0, so the finite-horizon gain per step is what
  applies.
* ``example2_routes``: the same plan on route laws (``ltlsyn.pipeline.route_laws``,
  docs/route_laws.md): the dynamic δ-trigger (the model's default), the paper's
  δ-trigger with each segment's constants, and the oracle (the comparison; no
  guarantee).  The seconds of the laws stage are in ``example2_routes``.

Profile.  One extra run per model with the dynamics, the laws and the trigger's
event functions wrapped in timers, and ``solve_ivp`` timed, splits the run time
into: scipy's integrator machinery (``solve_ivp`` minus the callbacks it makes),
callbacks (dynamics, laws, event functions: the user's model and the trigger), and
the engine (everything else: segment set-up, the re-check grid, bookkeeping).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy

import ltlsyn.execution.engine as engine_module
from abstraction.certify.fts import FTS
from abstraction.dynamics.function_law import paper_example1_law
from abstraction.dynamics.systems import paper_example1
from ltlsyn import pipeline
from ltlsyn.execution.baseline import periodic_baseline
from ltlsyn.execution.linearization import estimate_constants
from ltlsyn.execution.simulation import simulate, simulate_plan
from ltlsyn.execution.trigger_design import (
    TriggerDesign,
    delta_trigger,
    kappa_trigger,
    state_difference_trigger,
)
from ltlsyn.execution.triggers import EventFunction, PeriodicTrigger
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model
from ltlsyn.planning.stage import plan_problem

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "trigger.json"


def _median_time(fn, repeats: int) -> tuple[float, float, Any]:
    """Median CPU seconds (``time.process_time``), median wall seconds, last result.

    CPU time is the headline figure: the machine is shared, and other processes
    inflate wall-clock time without changing the work done.
    """
    cpu, wall, result = [], [], None
    for _ in range(repeats):
        start_cpu, start_wall = time.process_time(), time.perf_counter()
        result = fn()
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start_wall)
    return statistics.median(cpu), statistics.median(wall), result


# --------------------------------------------------------------------- models


def example1():
    # ε, x(0) and the horizon from the model file; the dynamics and the law from the
    # catalogue (analytic callables: the model file's expressions evaluate slower, which
    # would measure the expression evaluator rather than the trigger engine)
    problem = problem_from_model(load_model(ROOT / "models" / "paper_example1.toml"))
    dyn, law, x0 = paper_example1(), paper_example1_law(), np.asarray(problem.x0, float)
    eps, horizon = float(problem.eps), float(problem.simulation.horizon)
    estimated = estimate_constants(dyn, law, x0, horizon=horizon)
    box = {"lo": [-2.0, -2.0], "hi": [2.0, 2.0]}
    triggers = {
        ("delta", "unit"): delta_trigger(eps, constants="unit"),
        ("delta", "estimate"): delta_trigger(eps, constants=estimated),
        ("state_difference", "unit"): state_difference_trigger(
            dyn, law, eps, constants="unit", **box
        ),
        ("kappa", "unit"): kappa_trigger(dyn, law, eps, constants="unit", **box),
    }

    def run_with(trigger, dyn=dyn, law=law):
        return simulate(dyn, law, x0, trigger=trigger, horizon=horizon)

    return {"eps": eps, "triggers": triggers, "run": run_with, "dyn": dyn, "law": law}


def example2():
    problem = problem_from_model(load_model(ROOT / "models" / "paper_example2.toml"))
    start = time.process_time()
    abstraction = pipeline.abstract(problem)
    abstraction_seconds = time.process_time() - start
    start = time.process_time()
    planning = plan_problem(problem, abstraction.fts, pipeline.robust_automaton(problem))
    planning_seconds = time.process_time() - start
    if planning.plan is None:
        raise SystemExit(f"example2 is unrealizable here: {planning.unrealizable}")
    plan, fts, laps = planning.plan, abstraction.fts, problem.simulation.laps
    x0 = np.asarray(problem.x0, float)
    eps = float(problem.eps)
    lo = np.append(problem.workspace.bbox[:, 0], -4 * np.pi)
    hi = np.append(problem.workspace.bbox[:, 1], 4 * np.pi)
    triggers = {
        (kind, "auto"): TriggerDesign(kind=kind, eps=eps, constants="auto", lo=lo, hi=hi)
        for kind in ("delta", "state_difference", "kappa")
    }

    def run_with(trigger, dyn=problem.dyn, fts=fts):
        return simulate_plan(dyn, fts, plan, x0, trigger=trigger, laps=laps)

    return {
        "eps": eps,
        "triggers": triggers,
        "run": run_with,
        "dyn": problem.dyn,
        "fts": fts,
        "meta": {
            "cells": abstraction.partition.n_cells,
            "transitions": fts.n_transitions,
            "abstraction_seconds": abstraction_seconds,
            "planning_seconds": planning_seconds,
            "plan_steps": len(plan.unroll(laps)),
            "laps": laps,
            "plan_source": f"ltlsyn planner ({planning.mode} lasso on the product)",
        },
    }


def example2_routes():
    problem = problem_from_model(load_model(ROOT / "models" / "paper_example2.toml"))
    abstraction = pipeline.abstract(problem)
    planning = plan_problem(problem, abstraction.fts, pipeline.robust_automaton(problem))
    if planning.plan is None:
        raise SystemExit(f"example2 is unrealizable here: {planning.unrealizable}")
    start = time.process_time()
    segments = pipeline.route_laws(problem, abstraction, planning.plan)
    laws_seconds = time.process_time() - start
    base = pipeline.trigger_design(problem)
    triggers = {
        (kind, "segment"): replace(base, kind=kind) for kind in ("dynamic_delta", "delta", "oracle")
    }

    def run_with(trigger):
        return pipeline.execute(problem, segments=segments, trigger=trigger)

    return {
        "eps": float(problem.eps),
        "triggers": triggers,
        "run": run_with,
        "meta": {
            "segments": len(segments.segments),
            "splits": len(segments.splits()),
            "laws_seconds": laws_seconds,
        },
    }


# -------------------------------------------------------------------- profile


class _Clock:
    """Accumulates time spent in callbacks, split by whether solve_ivp is running."""

    def __init__(self) -> None:
        self.inside = 0.0
        self.outside = 0.0
        self.ivp = 0.0
        self.depth = 0
        self.in_ivp = False

    def timed(self, fn):
        def wrapper(*args, **kwargs):
            if self.depth:
                return fn(*args, **kwargs)
            self.depth += 1
            start = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent = time.process_time() - start
                self.depth -= 1
                if self.in_ivp:
                    self.inside += spent
                else:
                    self.outside += spent

        return wrapper


class _TimedDynamics:
    _METHODS = ("f0", "f", "rhs", "jacobian_f0", "jacobian_f", "lipschitz")

    def __init__(self, dyn, clock):
        self._dyn, self._clock = dyn, clock

    def __getattr__(self, name):
        value = getattr(self._dyn, name)
        return self._clock.timed(value) if name in self._METHODS else value


class _TimedLaw:
    def __init__(self, law, clock):
        self._law, self._clock = law, clock
        self._call = clock.timed(law.__call__)

    def __call__(self, x):
        return self._call(x)

    def __getattr__(self, name):
        value = getattr(self._law, name)
        return self._clock.timed(value) if name == "jacobian" else value


class _TimedTrigger:
    def __init__(self, trigger, clock):
        self._trigger, self._clock = trigger, clock

    def event_function(self, *args, **kwargs):
        g = self._trigger.event_function(*args, **kwargs)
        return EventFunction(self._clock.timed(g.scalar), self._clock.timed(g.batch))

    def __getattr__(self, name):
        return getattr(self._trigger, name)


def profile(model, key) -> dict[str, float]:
    clock = _Clock()
    original = engine_module.solve_ivp

    def timed_ivp(*args, **kwargs):
        clock.in_ivp = True
        start = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            clock.ivp += time.process_time() - start
            clock.in_ivp = False

    dyn = _TimedDynamics(model["dyn"], clock)
    trigger = model["triggers"][key]
    if isinstance(trigger, TriggerDesign):

        class _TimedDesign(TriggerDesign):
            def for_law(self, *args, **kwargs):
                return _TimedTrigger(super().for_law(*args, **kwargs), clock)

        timed_trigger = _TimedDesign(**{f.name: getattr(trigger, f.name) for f in fields(trigger)})
    else:
        timed_trigger = _TimedTrigger(trigger, clock)
    engine_module.solve_ivp = timed_ivp
    try:
        start = time.process_time()
        if "fts" in model:
            fts = model["fts"]
            timed_fts = FTS(
                labels=fts.labels,
                sources=fts.sources,
                targets=fts.targets,
                laws=tuple(_TimedLaw(law, clock) for law in fts.laws),
                time_bounds=fts.time_bounds,
                centres=fts.centres,
                partition=fts.partition,
            )
            run = model["run"](timed_trigger, dyn=dyn, fts=timed_fts)
        else:
            run = model["run"](timed_trigger, dyn=dyn, law=_TimedLaw(model["law"], clock))
        total = time.process_time() - start
    finally:
        engine_module.solve_ivp = original
    integrator = clock.ivp - clock.inside
    callbacks = clock.inside + clock.outside
    engine = total - clock.ivp - clock.outside
    return {
        "seconds": total,
        "events": run.n_events,
        "integrator_share": integrator / total,
        "callback_share": callbacks / total,
        "engine_share": engine / total,
        "note": "timers add overhead; shares are of the instrumented run",
    }


# ----------------------------------------------------------------------- main


def bench(name, model, repeats):
    rows = []
    for (kind, constants), trigger in model["triggers"].items():
        seconds, wall, run = _median_time(lambda t=trigger: model["run"](t), repeats)
        base = periodic_baseline(run, model["run"], rel_tol=2e-2)
        periodic_seconds, _, periodic_run = _median_time(
            lambda p=base.period: model["run"](PeriodicTrigger(period=p, eps=model["eps"])),
            repeats,
        )
        rows.append(
            {
                "model": name,
                "trigger": kind,
                "constants": constants,
                "events": run.n_events,
                "trigger_events": run.sample_kinds.count("trigger"),
                "switch_events": run.sample_kinds.count("switch"),
                "tube_error": run.tube_error,
                "eps": model["eps"],
                "tube_coordinates": run.tube_coordinates,
                "min_interval": run.min_interval,
                "mean_interval": run.mean_interval,
                "duration": run.duration,
                "seconds": seconds,
                "wall_seconds": wall,
                "events_per_second": run.n_events / seconds,
                "periodic_period": base.period,
                "periodic_events": periodic_run.n_events,
                "periodic_tube_error": periodic_run.tube_error,
                "periodic_seconds": periodic_seconds,
                "events_ratio_vs_periodic": run.n_events / max(periodic_run.n_events, 1),
                "seconds_ratio_vs_periodic": seconds / periodic_seconds,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (median)")
    parser.add_argument("--quick", action="store_true", help="Example 1 only, 1 repeat")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    models = {"example1": example1()}
    if not args.quick:
        models["example2"] = example2()
        models["example2_routes"] = example2_routes()
    rows, profiles = [], {}
    for name, model in models.items():
        rows += bench(name, model, repeats)
        if name in ("example1", "example2"):
            profiles[name] = profile(model, ("delta", "unit" if name == "example1" else "auto"))
    header = (
        f"{'model':15} {'trigger':17} {'const':8} {'events':>6} {'tube':>8} {'eps':>5} "
        f"{'min gap':>8} {'sec':>7} {'ev/s':>7} {'periodic':>8} {'ev ratio':>8} {'t ratio':>7}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        print(
            f"{r['model']:15} {r['trigger']:17} {r['constants']:8} {r['events']:6d} "
            f"{r['tube_error']:8.4f} {r['eps']:5.2f} {r['min_interval']:8.4f} "
            f"{r['seconds']:7.3f} {r['events_per_second']:7.0f} {r['periodic_events']:8d} "
            f"{r['events_ratio_vs_periodic']:8.3f} {r['seconds_ratio_vs_periodic']:7.2f}"
        )
    print()
    for name, p in profiles.items():
        print(
            f"profile {name} (delta): {p['seconds']:.3f} s for {p['events']} events — "
            f"integrator {p['integrator_share']:.0%}, callbacks (model, laws, trigger) "
            f"{p['callback_share']:.0%}, engine {p['engine_share']:.0%}"
        )
    if "example2" in models:
        meta = models["example2"]["meta"]
        print(
            f"example2 abstraction: {meta['cells']} cells, {meta['transitions']} transitions "
            f"in {meta['abstraction_seconds']:.2f} s; plan in {meta['planning_seconds']:.2f} s, "
            f"{meta['plan_steps']} steps ({meta['plan_source']})"
        )
    out = {
        "rows": rows,
        "profiles": profiles,
        "example2": models.get("example2", {}).get("meta"),
        "example2_routes": models.get("example2_routes", {}).get("meta"),
        "repeats": repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
