"""Event-triggered execution: the reference loop and the event-triggered loop side by side.

Both loops are integrated together (state ``z = (x, x_e)``) with
``scipy.integrate.solve_ivp``, one call per *segment*: a stretch with a fixed held
input and a fixed set of terminal events — the trigger (``g`` falls to 0), the exit
facet of a plan step (crossed outward), the arrival of a delayed sample, the end of
the leg.  Events are located by solve_ivp's root finding.

Missed events.  solve_ivp only sees sign changes between its step ends; a trigger
function that dips below zero and recovers inside one step is skipped.  After every
segment the event functions are re-evaluated on a fine grid of the dense output
(``check_per_step`` interior points per solver step); a violation before the
segment's end is located by ``brentq`` on the dense output, the segment is cut there
and the event taken (counted in :attr:`Run.recovered_events`).  Nothing is skipped
silently; a dip narrower than the grid can still escape, which is the limit of any
sampled check.

Restarts.  Right after a sample the trigger is positive by construction (δ = 0, the
state difference is 0).  At each segment start the event functions are evaluated
first: a trigger already ≤ 0 is an immediate event (a zero interval, which the Zeno
guard reports), an exit facet already crossed ends the leg at once.  Otherwise every
function has a strict sign at the start, so solve_ivp cannot fire at once.

Zeno guard.  A triggered sample closer than ``zeno_floor`` to the previous one raises
:class:`~ltlsyn.exceptions.ZenoError` naming the time and the state.

Delays.  A sample taken at ``t_k`` is applied at ``t_k + Δ_k`` (``Δ`` drawn from the
delay model; the initial sample is applied at once); the previous input is held
meanwhile, samples overtaken by a newer one are discarded, and the trigger cannot
fire while a sample is in flight: if it is due when the sample arrives, a new sample
is taken then (kind ``"late"``).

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
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ltlsyn.exceptions import (
    MissedEventError,
    ResourceLimitError,
    SimulationError,
    TriggerError,
    ZenoError,
)
from ltlsyn.run import LegRecord, Run
from ltlsyn.triggers import TriggerDesign
from ltlsyn.tube import coordinates_for

__all__ = ["SimulationOptions", "simulate", "simulate_plan"]


@dataclass(frozen=True, kw_only=True)
class SimulationOptions:
    """Integrator and guard settings.

    Parameters
    ----------
    rtol, atol : float
        solve_ivp tolerances (the defaults of the model files).
    method : str
        solve_ivp method with dense output (``"RK45"``, ``"DOP853"``, …).
    max_step : float
        solve_ivp's largest step.
    check_per_step : int
        Interior re-check points per solver step (≥ 1).
    zeno_floor : float
        Smallest allowed inter-event time of a triggered sample.
    max_events : int
        Stop with :class:`~ltlsyn.exceptions.ResourceLimitError` beyond this many samples.
    self_loop_time : float
        Time spent on a self-loop step of a plan.
    step_timeout : float
        Safety factor on a plan step's time limit ``T_e (1 + ε/h)`` (``T_e`` the FTS time
        bound, ``h`` the height of the cell over its exit facet): a step that has not
        crossed its exit facet by then is an error.  The limit is also the horizon of
        ``constants="horizon"`` (``max_step_time`` when the FTS has no time bound).
    max_step_time : float
        Step time limit when the FTS has no time bound.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    method: str = "RK45"
    max_step: float = math.inf
    check_per_step: int = 4
    zeno_floor: float = 1e-7
    max_events: int = 100_000
    self_loop_time: float = 5.0
    step_timeout: float = 1.5
    max_step_time: float = 1000.0

    def __post_init__(self) -> None:
        for name in (
            "rtol",
            "atol",
            "max_step",
            "zeno_floor",
            "self_loop_time",
            "step_timeout",
            "max_step_time",
        ):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not value > 0 or math.isnan(value):
                raise TriggerError(f"SimulationOptions: {name} = {value!r} must be a number > 0")
        if not isinstance(self.check_per_step, int) or self.check_per_step < 1:
            raise TriggerError("SimulationOptions: check_per_step must be an integer ≥ 1")
        if not isinstance(self.max_events, int) or self.max_events < 1:
            raise TriggerError("SimulationOptions: max_events must be an integer ≥ 1")


@dataclass(frozen=True)
class _Leg:
    law: Any
    duration: float
    must_exit: bool
    plane: tuple[np.ndarray, float] | None = None
    cell: int | None = None
    next_cell: int | None = None
    transition: int | None = None


@dataclass
class _Sample:
    index: int
    time: float
    state: np.ndarray
    kind: str
    arrival: float
    law: Any


@dataclass(frozen=True)
class _Check:
    """A terminal event of a segment: ``value(t, z)`` crossing 0 in ``direction``."""

    kind: str
    direction: int
    value: Callable[[float, np.ndarray], float]
    values: Callable[[np.ndarray, np.ndarray], np.ndarray]


def _first_violation(
    checks: Sequence[_Check], grid: np.ndarray, z_grid: np.ndarray, t_end: float
) -> tuple[int, int] | None:
    """(check index, grid index) of the earliest strict violation before ``t_end``."""
    time_tol = 1e-10 * max(1.0, abs(t_end))
    inner = grid < t_end - time_tol
    inner[0] = False
    best: tuple[int, int] | None = None
    for c, check in enumerate(checks):
        signed = check.values(grid, z_grid.T) * check.direction
        value_tol = 1e-9 * max(1.0, abs(float(signed[0])))
        bad = np.nonzero(inner & (signed > value_tol))[0]
        if bad.size and (best is None or bad[0] < best[1]):
            best = (c, int(bad[0]))
    return best


def _locate(
    checks: Sequence[_Check], missed: tuple[int, int], grid: np.ndarray, dense: Any
) -> tuple[float, str]:
    """Root of the missed event on the dense output, between two grid points."""
    c, j = missed
    check = checks[c]

    def value(s: float) -> float:
        return check.value(s, dense(s))

    a, b = float(grid[j - 1]), float(grid[j])
    fa, fb = value(a), value(b)
    if fa == 0.0:
        return a, check.kind
    if fa * fb > 0.0:
        raise MissedEventError(
            f"a {check.kind} event between t = {a:.9g} and {b:.9g} could not be bracketed on "
            "the dense output; lower rtol or raise check_per_step"
        )
    root = brentq(value, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps)
    return float(root), check.kind


class _Engine:
    """One run: mutable bookkeeping behind :func:`simulate` and :func:`simulate_plan`."""

    def __init__(self, dyn: Any, trigger: Any, delays: Any, coords: Any, opts: SimulationOptions):
        self.dyn, self.trigger, self.coords, self.opts = dyn, trigger, coords, opts
        self.draw = delays.sampler() if delays is not None else None
        self.n = int(dyn.n)
        self.samples: list[_Sample] = []
        self.pending: list[_Sample] = []
        self.applied_index = -1
        self.u_applied: np.ndarray | None = None
        self.event_fn: Callable[[float, np.ndarray], float] | None = None
        self.active_trigger: Any = None
        self.times: list[np.ndarray] = []
        self.blocks: list[np.ndarray] = []
        self.legs: list[LegRecord] = []
        self.recovered = 0
        self.leg_start = True
        self.last_step: float | None = None

    # -- samples -----------------------------------------------------------------
    def take_sample(self, t: float, x_e: np.ndarray, kind: str, law: Any) -> None:
        if len(self.samples) >= self.opts.max_events:
            raise ResourceLimitError(
                f"simulation: more than max_events = {self.opts.max_events} samples "
                f"by t = {t:.6g}; "
                "raise SimulationOptions.max_events or shorten the horizon"
            )
        if kind in ("trigger", "late") and self.samples:
            gap = t - self.samples[-1].time
            if gap < self.opts.zeno_floor:
                raise ZenoError(
                    f"Zeno guard: inter-event time {gap:.3g} < zeno_floor "
                    f"{self.opts.zeno_floor:.3g} at t = {t:.9g}, "
                    f"x_e = {np.round(x_e, 9).tolist()} ({self.active_trigger.describe()}); "
                    "the trigger threshold is (nearly) zero here — check ε, the constants and "
                    "the law near this state"
                )
        delay = 0.0 if (self.draw is None or kind == "initial") else float(self.draw())
        if not (np.isfinite(delay) and delay >= 0.0):
            raise TriggerError(f"delay model produced {delay!r}; delays must be finite and ≥ 0")
        sample = _Sample(len(self.samples), t, x_e.copy(), kind, t + delay, law)
        self.samples.append(sample)
        self.event_fn = self.active_trigger.event_function(
            self.dyn, law, t, sample.state, coordinates=self.coords
        )
        if delay == 0.0:
            self.apply(sample)
        else:
            self.pending.append(sample)

    def apply(self, sample: _Sample) -> None:
        if sample.index > self.applied_index:
            self.applied_index = sample.index
            self.u_applied = np.asarray(sample.law(sample.state), dtype=float).reshape(-1)

    # -- recording ---------------------------------------------------------------
    def record(self, t: np.ndarray, z: np.ndarray) -> None:
        # A segment's first point repeats the previous segment's last one, except at
        # the start of a leg, where the reference has just restarted.
        skip = 0 if self.leg_start else 1
        self.leg_start = False
        self.times.append(t[skip:])
        self.blocks.append(z[:, skip:].T)

    # -- one segment -------------------------------------------------------------
    def _checks(self, plane: Any) -> list[_Check]:
        n = self.n
        checks = []
        if not self.pending:  # the trigger is armed only when no sample is in flight
            g = self.event_fn
            checks.append(
                _Check(
                    "trigger", -1, lambda s, z: g(s, z[n:]), lambda s, zs: g.values(s, zs[:, n:])
                )
            )
        if plane is not None:
            normal, offset = plane
            cmap = self.coords.map
            checks.append(
                _Check(
                    "exit",
                    +1,
                    lambda s, z: float(normal @ cmap(z[n:])) - offset,
                    lambda s, zs: cmap(zs[:, n:]) @ normal - offset,
                )
            )
        return checks

    def segment(
        self, law: Any, t0: float, z0: np.ndarray, t_stop: float, plane: Any
    ) -> tuple[float, np.ndarray, str]:
        dyn, n = self.dyn, self.n
        u_held = self.u_applied
        checks = self._checks(plane)
        for check in checks:
            if check.value(t0, z0) * check.direction >= 0.0:
                return t0, z0, check.kind
        if t_stop <= t0:
            return t0, z0, "stop"

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            x, x_e = z[:n], z[n:]
            u = np.asarray(law(x), dtype=float).reshape(-1)
            return np.concatenate((dyn.rhs(s, x, u), dyn.rhs(s, x_e, u_held)))

        events = []
        for check in checks:
            fn = check.value
            fn.terminal = True  # type: ignore[attr-defined]
            fn.direction = check.direction  # type: ignore[attr-defined]
            events.append(fn)
        opts = self.opts
        first_step = None
        if self.last_step is not None:
            first_step = min(self.last_step, t_stop - t0)
        sol = solve_ivp(
            rhs,
            (t0, t_stop),
            z0,
            method=opts.method,
            events=events or None,
            dense_output=True,
            rtol=opts.rtol,
            atol=opts.atol,
            max_step=opts.max_step,
            first_step=first_step,
        )
        if sol.status == -1:
            raise SimulationError(
                f"integrator failed on [{t0:.6g}, {t_stop:.6g}] from x_e = {z0[n:].tolist()}: "
                f"{sol.message}; lower rtol/atol or check the dynamics"
            )
        if sol.t.size > 2:  # the last step may be cut short by an event or t_stop
            self.last_step = float(sol.t[-2] - sol.t[-3])
        t_end, kind = float(sol.t[-1]), "stop"
        if sol.status == 1:
            hits = [(float(te[0]), i) for i, te in enumerate(sol.t_events) if te.size]
            t_end, which = min(hits)
            kind = checks[which].kind
        grid = self._grid(sol.t, t0, t_end)
        z_grid = sol.sol(grid)
        if not np.all(np.isfinite(z_grid)):
            raise SimulationError(
                f"non-finite state on [{t0:.6g}, {t_end:.6g}]; the dynamics blow up"
            )
        missed = _first_violation(checks, grid, z_grid, t_end)
        if missed is not None:
            t_end, kind = _locate(checks, missed, grid, sol.sol)
            self.recovered += 1
            keep = grid < t_end
            grid = np.append(grid[keep], t_end)
            z_grid = np.column_stack((z_grid[:, keep], sol.sol(t_end)))
        z_end = z_grid[:, -1].copy()
        self.record(grid, z_grid)
        return t_end, z_end, kind

    def _grid(self, steps: np.ndarray, t0: float, t_end: float) -> np.ndarray:
        steps = steps[steps < t_end]
        k = self.opts.check_per_step + 1
        frac = np.arange(k) / k
        if steps.size:
            ends = np.append(steps[1:], t_end)
            grid = (steps[:, None] + (ends - steps)[:, None] * frac[None, :]).ravel()
        else:
            grid = np.array([t0])
        return np.append(grid, t_end)

    # -- the whole run -----------------------------------------------------------
    def run(
        self, legs: Sequence[_Leg], x0: np.ndarray, t0: float, design: Any, eps: float | None
    ) -> Run:
        n = self.n
        x_e = np.array(x0, dtype=float)
        z = np.concatenate((x_e, x_e))
        t = float(t0)
        description = ""
        for index, leg in enumerate(legs):
            self.active_trigger = (
                design.for_law(
                    self.dyn, leg.law, t, z[n:], coordinates=self.coords, horizon=leg.duration
                )
                if isinstance(design, TriggerDesign)
                else design
            )
            if index == 0:
                description = self.active_trigger.describe()
            z = np.concatenate((z[n:], z[n:]))  # the reference restarts from x_e
            self.leg_start = True
            self.take_sample(t, z[n:], "initial" if index == 0 else "switch", leg.law)
            start, deadline, exited = t, t + leg.duration, False
            while True:
                arrival = min((s.arrival for s in self.pending), default=math.inf)
                t_stop = min(deadline, arrival)
                t, z, kind = self.segment(leg.law, t, z, t_stop, leg.plane)
                if kind == "stop":
                    if t >= arrival:
                        kind = "arrival"
                    elif t >= deadline:
                        kind = "deadline"
                    else:  # pragma: no cover - solve_ivp ends only at t_stop or an event
                        raise SimulationError(f"segment ended early at t = {t:.9g}")
                if kind == "arrival":
                    due = [s for s in self.pending if s.arrival <= t]
                    self.pending = [s for s in self.pending if s.arrival > t]
                    for s in sorted(due, key=lambda s: s.index):
                        self.apply(s)
                    if not self.pending and self.event_fn(t, z[n:]) <= 0.0:
                        self.take_sample(t, z[n:], "late", leg.law)
                    continue
                if kind == "trigger":
                    self.take_sample(t, z[n:], "trigger", leg.law)
                    continue
                exited = kind == "exit"
                if kind == "deadline" and leg.must_exit:
                    raise SimulationError(
                        f"plan step {index} (cell {leg.cell} → {leg.next_cell}) did not cross "
                        f"its exit facet within {leg.duration:.4g} (t = {t:.6g}, "
                        f"x_e = {z[n:].tolist()}); the event-triggered state left the law's "
                        "region — lower ε or refine"
                    )
                break
            self.legs.append(
                LegRecord(
                    index=index,
                    start=start,
                    end=t,
                    cell=leg.cell,
                    next_cell=leg.next_cell,
                    transition=leg.transition,
                    exited=exited,
                    trigger=self.active_trigger.describe(),
                )
            )
        return self._result(description, eps)

    def _result(self, description: str, eps: float | None) -> Run:
        n = self.n
        times = np.concatenate(self.times) if self.times else np.zeros(0)
        z = np.vstack(self.blocks) if self.blocks else np.zeros((0, 2 * n))
        reference, states = z[:, :n], z[:, n:]
        diff = self.coords.map(reference) - self.coords.map(states)
        return Run(
            times=times,
            reference=reference,
            states=states,
            tube_errors=np.linalg.norm(diff, axis=1) if times.size else np.zeros(0),
            tube_coordinates=self.coords.name,
            sample_times=np.array([s.time for s in self.samples]),
            sample_states=np.array([s.state for s in self.samples]).reshape(-1, n),
            sample_kinds=tuple(s.kind for s in self.samples),
            arrival_times=np.array([s.arrival for s in self.samples]),
            legs=tuple(self.legs),
            trigger=description,
            eps=eps,
            recovered_events=self.recovered,
        )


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


def _trigger_eps(trigger: Any) -> float | None:
    """The ε a trigger (or design, or delay-tolerant wrapper) was made for, if known."""
    eps = getattr(trigger, "eps", None)
    if eps is None:
        eps = getattr(getattr(trigger, "trigger", None), "eps", None)
    return eps


def simulate(
    dyn: Any,
    law: Any,
    x: Any,
    *,
    trigger: Any,
    horizon: float,
    t: float = 0.0,
    delays: Any = None,
    coordinates: Any = None,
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
        When to sample (:mod:`ltlsyn.triggers`, :class:`~ltlsyn.delays.DelayTolerantTrigger`).
    horizon : float
        Simulated time.
    t : float
        Initial time.
    delays : ConstantDelay or UniformDelay, optional
        Transmission delays of the samples (:mod:`ltlsyn.delays`).
    coordinates : optional
        Tube coordinates (default :func:`ltlsyn.tube.coordinates_for`).
    options : SimulationOptions, optional
        Integrator and guard settings.

    Returns
    -------
    Run

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from ltlsyn.triggers import DeltaTrigger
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
    engine = _Engine(dyn, trigger, delays, coords, opts)
    legs = [_Leg(law=law, duration=horizon, must_exit=False)]
    return engine.run(legs, x0, t, trigger, _trigger_eps(trigger))


def _exit_facet(partition: Any, cell: int, next_cell: int) -> tuple[np.ndarray, float, float]:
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
    dyn: Any,
    fts: Any,
    plan: Any,
    x: Any,
    *,
    trigger: Any,
    laps: int = 1,
    t: float = 0.0,
    delays: Any = None,
    coordinates: Any = None,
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
        With one :class:`~ltlsyn.run.LegRecord` per executed step.

    Examples
    --------
    See ``tests/ltlsyn/test_simulate.py`` (a hand-made plan on a triangulated square).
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
                _Leg(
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
            _Leg(
                law=law,
                duration=_step_time_limit(bound, height, eps, opts),
                must_exit=True,
                plane=(normal, offset),
                cell=cell,
                next_cell=nxt,
                transition=edge,
            )
        )
    engine = _Engine(dyn, trigger, delays, coords, opts)
    return engine.run(legs, x0, t, trigger, eps)
