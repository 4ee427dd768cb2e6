"""Event-triggered execution of a global law or of a plan (Section IV of the paper).

:func:`simulate` runs one law (the paper's Example 1) and :func:`simulate_plan` the
local laws of a plan, each time the reference loop (continuous feedback) and the
event-triggered loop (input held between samples, ``u = γ(x_e(t_k))``) side by
side; the mechanics (segments, exact event location, the re-check of the dense
output, restarts, the Zeno guard, delays) are in :mod:`ltlsyn.execution.engine`.

Plans (:func:`simulate_plan`).  Each step's law runs until the event-triggered state
crosses the hyperplane of the step's exit facet (the facet of ``cell`` shared with
``next_cell``; for the unicycle, the look-ahead point crosses it); the crossing is a
law switch and forces a sample.  A self-loop step runs for ``self_loop_time``.  The
reference is the continuous-feedback loop restarted from the event-triggered state
at each switch, so the paper's error bound applies per step.  Caveat: ``x_e`` is
within ε of the reference, not necessarily inside the planned cell — the switching
rule watches ``x_e``, and the abstraction's ε-margin is what makes that safe.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from abstraction.certify.fts import FTS
from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from abstraction.partition.simplicial import Partition
from ltlsyn.exceptions import SimulationError
from ltlsyn.execution.delays import DelayModel
from ltlsyn.execution.engine import Engine, Leg
from ltlsyn.execution.runs import Run
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.trigger_design import TriggerDesign
from ltlsyn.execution.triggers import Trigger
from ltlsyn.execution.tube import TubeCoordinates, coordinates_for
from ltlsyn.planning.plans import Plan

__all__ = ["simulate", "simulate_plan"]


def _state(x: Any, n: int, where: str) -> np.ndarray:
    try:
        arr = np.array(x, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise SimulationError(f"{where}: x = {x!r} is not a numeric state") from None
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise SimulationError(
            f"{where}: x must be {n} finite numbers (got {np.asarray(x).tolist()})"
        )
    return arr


def _trigger_eps(trigger: Trigger | TriggerDesign) -> float | None:
    """The ε a trigger (or design, or delay-tolerant wrapper) was made for, if known."""
    eps = getattr(trigger, "eps", None)
    if eps is None:
        eps = getattr(getattr(trigger, "trigger", None), "eps", None)
    return eps


def simulate(
    dyn: Dynamics,
    law: Law,
    x: Any,
    *,
    trigger: Trigger | TriggerDesign,
    horizon: float,
    t: float = 0.0,
    delays: DelayModel | None = None,
    coordinates: TubeCoordinates | None = None,
    options: SimulationOptions | None = None,
) -> Run:
    """Simulate a global law continuously (reference) and event-triggered, side by side.

    Parameters
    ----------
    dyn : dynamics object
        ``n``, ``rhs(t, x, u)``, ``f(t, x)`` (see :mod:`abstraction.dynamics`).
    law : feedback law
        ``law(x) -> u`` (and what the trigger needs: ``lipschitz``).
    x : array_like, shape (n,)
        Initial state (both loops start there).
    trigger : trigger or TriggerDesign
        When to sample (:mod:`ltlsyn.execution.triggers`,
        :class:`~ltlsyn.execution.DelayTolerantTrigger`).
    horizon : float
        Simulated time.
    t : float
        Initial time.
    delays : ConstantDelay or UniformDelay, optional
        Transmission delays of the samples (:mod:`ltlsyn.execution.delays`).
    coordinates : optional
        Tube coordinates (default :func:`ltlsyn.execution.coordinates_for`).
    options : SimulationOptions, optional
        Integrator and guard settings.

    Returns
    -------
    Run

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from ltlsyn.execution import DeltaTrigger
    >>> dyn = SimpleNamespace(n=1, time_invariant=True, f=lambda t, x: np.eye(1),
    ...                       rhs=lambda t, x, u: -x + u)
    >>> law = lambda x: -np.asarray(x)
    >>> run = simulate(dyn, law, [1.0], trigger=DeltaTrigger(threshold=0.05), horizon=5.0)
    >>> run.n_events > 0 and run.tube_error <= 0.05
    True
    """
    opts = options or SimulationOptions()
    horizon = float(horizon)
    if not horizon > 0.0:
        raise SimulationError(f"simulate: horizon = {horizon} must be > 0")
    x0 = _state(x, int(dyn.n), "simulate")
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    engine = Engine(dyn, trigger, delays, coords, opts)
    legs = [Leg(law=law, duration=horizon, must_exit=False)]
    eps = _trigger_eps(trigger)
    return engine.guarded(lambda: engine.run(legs, x0, t, trigger, eps), eps)


def _exit_facet(partition: Partition, cell: int, next_cell: int) -> tuple[np.ndarray, float, float]:
    """Unit outward normal, offset and height (distance of the opposite vertex) of the exit."""
    neighbours = np.asarray(partition.neighbours)
    hits = np.nonzero(neighbours[cell] == next_cell)[0]
    if hits.size == 0:
        raise SimulationError(
            f"simulate_plan: cells {cell} and {next_cell} share no facet in the partition; "
            "the plan does not fit this FTS"
        )
    planes = partition.facet_planes()
    facet = int(hits[0])
    normal = np.array(planes.normals[cell, facet], dtype=float)
    offset = float(planes.offsets[cell, facet])
    apex = np.asarray(partition.points[partition.simplices[cell, facet]], dtype=float)
    return normal, offset, offset - float(normal @ apex)


def _step_time_limit(
    bound: float, height: float, eps: float | None, opts: SimulationOptions
) -> float:
    """How long a plan step may take before its exit is overdue.

    The FTS bound ``T_e = h/μ`` lets the reference reach the exit hyperplane from
    anywhere in the cell (it gains at least ``μ = h/T_e`` on the facet's normal per unit
    time).  ``x_e`` is only within ε of the reference, so it is certain to have crossed
    once the reference is ε beyond: ``T_e (1 + ε/h)``, times the safety factor
    ``step_timeout``.
    """
    if not math.isfinite(bound):
        return opts.max_step_time
    margin = 1.0 + (eps or 0.0) / height if height > 0 else 1.0
    return opts.step_timeout * bound * margin


def simulate_plan(
    dyn: Dynamics,
    fts: FTS,
    plan: Plan,
    x: Any,
    *,
    trigger: Trigger | TriggerDesign,
    laps: int = 1,
    t: float = 0.0,
    delays: DelayModel | None = None,
    coordinates: TubeCoordinates | None = None,
    options: SimulationOptions | None = None,
) -> Run:
    """Execute a plan event-triggered: each step's law until its exit facet is crossed.

    ``plan.unroll(laps)`` gives the steps (prefix, then ``laps`` copies of the cycle);
    step ``s`` runs ``fts.laws[s.transition]`` until ``x_e`` (its look-ahead point for
    the unicycle) crosses the hyperplane of the facet of ``s.cell`` shared with
    ``s.next_cell``, which switches the law and forces a sample; self-loops run for
    ``options.self_loop_time``.  The reference restarts from ``x_e`` at every switch.
    See the module docstring for the caveat of this rule.

    Parameters
    ----------
    dyn : dynamics object
    fts : FTS
        With ``laws``, ``partition`` (``neighbours``, ``facet_planes()`` with ``normals``
        and ``offsets``) and optionally
        ``time_bounds``.
    plan : Plan
        With ``unroll(k)`` giving steps with ``cell``, ``next_cell``, ``transition``.
    x : array_like
        Initial state; it (its tube coordinates) must lie in the first step's cell.
    trigger : trigger or TriggerDesign
        A TriggerDesign builds a trigger per law (thresholds depend on the law).
    laps : int
        Copies of the cycle to run (≥ 0).
    t, delays, coordinates, options
        As for :func:`simulate`.

    Returns
    -------
    Run
        With one :class:`~ltlsyn.execution.LegRecord` per executed step.

    Examples
    --------
    See ``tests/ltlsyn/execution/test_simulation.py`` (a hand-made plan on a triangulated square).
    """
    opts = options or SimulationOptions()
    if not isinstance(laps, int) or laps < 0:
        raise SimulationError(f"simulate_plan: laps = {laps!r} must be an integer ≥ 0")
    if fts.laws is None or fts.partition is None:
        raise SimulationError(
            "simulate_plan: the FTS has no laws or no partition; build it with "
            "abstraction.transitions.build_fts"
        )
    x0 = _state(x, int(dyn.n), "simulate_plan")
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    partition = fts.partition
    steps = list(plan.unroll(laps))
    if not steps:
        raise SimulationError("simulate_plan: the plan has no steps")
    planes = partition.facet_planes()
    normals, offsets = planes.normals, planes.offsets
    first = int(steps[0].cell)
    y0 = coords.map(x0)
    outside = float(np.max(np.asarray(normals[first]) @ y0 - np.asarray(offsets[first])))
    if outside > 1e-9:
        raise SimulationError(
            f"simulate_plan: the initial state's {coords.name} {np.round(y0, 9).tolist()} lies "
            f"outside the plan's first cell {first} (by {outside:.3g}); start inside it"
        )
    eps = _trigger_eps(trigger)
    legs = []
    for step in steps:
        cell, nxt, edge = int(step.cell), int(step.next_cell), int(step.transition)
        law = fts.laws[edge]
        if cell == nxt:
            legs.append(
                Leg(
                    law=law,
                    duration=opts.self_loop_time,
                    must_exit=False,
                    cell=cell,
                    next_cell=nxt,
                    transition=edge,
                )
            )
            continue
        bound = math.inf if fts.time_bounds is None else float(fts.time_bounds[edge])
        normal, offset, height = _exit_facet(partition, cell, nxt)
        legs.append(
            Leg(
                law=law,
                duration=_step_time_limit(bound, height, eps, opts),
                must_exit=True,
                plane=(normal, offset),
                cell=cell,
                next_cell=nxt,
                transition=edge,
            )
        )
    engine = Engine(dyn, trigger, delays, coords, opts)
    return engine.guarded(lambda: engine.run(legs, x0, t, trigger, eps), eps)
