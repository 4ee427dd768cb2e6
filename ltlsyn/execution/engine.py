"""The segment engine behind :mod:`ltlsyn.execution.simulation`.

One :class:`Engine` per run integrates the reference and the event-triggered loop
together (state ``z = (x, x_e)``) with ``scipy.integrate.solve_ivp``, one call per
*segment*: a stretch with a fixed held input and a fixed set of terminal events —
the trigger (``g`` falls to 0), the exit facet of a plan step (crossed outward), the
arrival of a delayed sample, the end of the leg.  Events are located by solve_ivp's
root finding.

Missed events.  solve_ivp only sees sign changes between its step ends; a trigger
function that dips below zero and recovers inside one step is skipped.  After every
segment the event functions are re-evaluated on a fine grid of the dense output
(``check_per_step`` interior points per solver step); a violation before the
segment's end is located by ``brentq`` on the dense output, the segment is cut there
and the event taken (counted in :attr:`~ltlsyn.execution.Run.recovered_events`).  Nothing
is skipped silently; a dip narrower than the grid can still escape, which is the
limit of any sampled check.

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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import (
    DeadlineMissError,
    ExecutionFailure,
    MissedEventError,
    ResourceLimitError,
    SimulationError,
    SliverLawError,
    TriggerError,
    TubeLimitError,
    ZenoError,
)
from ltlsyn.execution.delays import DelayModel
from ltlsyn.execution.guarantees import delta_bound, tube_proven
from ltlsyn.execution.runs import DenseTrajectory, LegRecord, Run
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.trigger_design import TriggerDesign
from ltlsyn.execution.triggers import EventFunction, Trigger
from ltlsyn.execution.tube import TubeCoordinates

__all__ = ["Leg", "Engine"]


@dataclass(frozen=True)
class Leg:
    """One law to execute: until its exit facet is crossed, or for ``duration``."""

    law: Law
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
    law: Law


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


class Engine:
    """One run: mutable bookkeeping behind :func:`simulate` and :func:`simulate_plan`."""

    def __init__(
        self,
        dyn: Dynamics,
        trigger: Trigger | TriggerDesign,
        delays: DelayModel | None,
        coords: TubeCoordinates,
        opts: SimulationOptions,
    ):
        self.dyn, self.trigger, self.coords, self.opts = dyn, trigger, coords, opts
        self.draw = delays.sampler() if delays is not None else None
        self.n = int(dyn.n)
        self.samples: list[_Sample] = []
        self.pending: list[_Sample] = []
        self.applied_index = -1
        self.u_applied: np.ndarray | None = None
        self.inputs: list[np.ndarray] = []  # every input held, in the order applied
        self.triggers: list[Trigger] = []  # every trigger that took a sample
        self.event_fn: EventFunction | None = None
        self.active_trigger: Trigger | None = None
        self.times: list[np.ndarray] = []
        self.blocks: list[np.ndarray] = []
        self.segments: list[tuple[float, float, Any]] = []
        self.legs: list[LegRecord] = []
        self.recovered = 0
        self.leg_start = True
        self.last_step: float | None = None

    # -- samples -----------------------------------------------------------------
    def take_sample(self, t: float, x_e: np.ndarray, kind: str, law: Law) -> None:
        """Send ``x_e`` at ``t`` (Zeno guard, delay draw, trigger re-bound to it)."""
        trigger = self.active_trigger
        assert trigger is not None  # set by run() before the first sample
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
                    f"x_e = {np.round(x_e, 9).tolist()} ({trigger.describe()}); "
                    "the trigger threshold is (nearly) zero here — check ε, the constants and "
                    "the law near this state"
                )
        delay = 0.0 if (self.draw is None or kind == "initial") else float(self.draw())
        if not (np.isfinite(delay) and delay >= 0.0):
            raise TriggerError(f"delay model produced {delay!r}; delays must be finite and ≥ 0")
        if not any(trigger is seen for seen in self.triggers):
            self.triggers.append(trigger)
        sample = _Sample(len(self.samples), t, x_e.copy(), kind, t + delay, law)
        self.samples.append(sample)
        self.event_fn = trigger.event_function(
            self.dyn, law, t, sample.state, coordinates=self.coords
        )
        if delay == 0.0:
            self.apply(sample)
        else:
            self.pending.append(sample)

    def apply(self, sample: _Sample) -> None:
        """The controller receives ``sample``; older samples than the applied one are dropped."""
        if sample.index > self.applied_index:
            self.applied_index = sample.index
            self.u_applied = np.asarray(sample.law(sample.state), dtype=float).reshape(-1)
            self.inputs.append(self.u_applied)

    # -- recording ---------------------------------------------------------------
    def record(self, t: np.ndarray, z: np.ndarray, dense: Any) -> None:
        """Keep a segment's grid times, states and dense output for the run."""
        self.segments.append((float(t[0]), float(t[-1]), dense))
        # A segment's first point repeats the previous segment's last one, except at
        # the start of a leg, where the reference has just restarted.
        skip = 0 if self.leg_start else 1
        self.leg_start = False
        self.times.append(t[skip:])
        self.blocks.append(z[:, skip:].T)

    # -- one segment -------------------------------------------------------------
    def trigger_checks(self) -> list[_Check]:
        """The trigger's event (none while a sample is in flight: it is armed only then)."""
        if self.pending:
            return []
        g = self.event_fn
        assert g is not None  # bound at every sample
        if g.on_state:  # a trigger that reads the whole augmented state
            return [_Check("trigger", -1, g.scalar, g.batch)]
        n = self.n
        return [
            _Check(
                "trigger",
                -1,
                lambda s, z: g(s, z[n : 2 * n]),
                lambda s, zs: g.values(s, zs[:, n : 2 * n]),
            )
        ]

    def _checks(self, plane: Any) -> list[_Check]:
        n = self.n
        checks = self.trigger_checks()
        if plane is not None:
            normal, offset = plane
            cmap = self.coords.map
            checks.append(
                _Check(
                    "exit",
                    +1,
                    lambda s, z: float(normal @ cmap(z[n : 2 * n])) - offset,
                    lambda s, zs: cmap(zs[:, n : 2 * n]) @ normal - offset,
                )
            )
        return checks

    def _leg_rhs(self, law: Law) -> Callable[[float, np.ndarray], np.ndarray]:
        """``ż`` of the reference under ``law`` and the loop under the held input."""
        dyn, n, u_held = self.dyn, self.n, self.u_applied

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            x, x_e = z[:n], z[n:]
            u = np.asarray(law(x), dtype=float).reshape(-1)
            return np.concatenate((dyn.rhs(s, x, u), dyn.rhs(s, x_e, u_held)))

        return rhs

    def segment(
        self,
        t0: float,
        z0: np.ndarray,
        t_stop: float,
        checks: Sequence[_Check],
        rhs: Callable[[float, np.ndarray], np.ndarray],
    ) -> tuple[float, np.ndarray, str]:
        """Integrate ``ż = rhs`` from ``(t0, z0)`` to the first event or ``t_stop``.

        Returns ``(t, z, kind)``; ``kind`` is the event's, or ``"stop"``.
        """
        n = self.n
        for check in checks:
            if check.value(t0, z0) * check.direction >= 0.0:
                return t0, z0, check.kind
        if t_stop <= t0:
            return t0, z0, "stop"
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
                f"integrator failed on [{t0:.6g}, {t_stop:.6g}] from x_e = "
                f"{z0[n : 2 * n].tolist()}: "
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
        self.record(grid, z_grid, sol.sol)
        if math.isfinite(opts.tube_limit):
            diff = self.coords.map(z_grid[:n].T) - self.coords.map(z_grid[n : 2 * n].T)
            worst = float(np.sqrt(np.einsum("ij,ij->i", diff, diff)).max())
            if worst > opts.tube_limit:
                raise TubeLimitError(
                    f"tube error {worst:.6g} above the limit {opts.tube_limit:.6g} by "
                    f"t = {t_end:.6g}",
                    tube_error=worst,
                )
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
    def guarded(self, execute: Callable[[], Run], eps: float | None) -> Run:
        """Run ``execute``; a failure of the run itself becomes an :class:`ExecutionFailure`.

        The failure carries the run up to it; a tube-limit stop is passed on as it is.
        """
        try:
            return execute()
        except (TubeLimitError, ExecutionFailure):
            raise
        except SimulationError as exc:
            causes = {
                ZenoError: "zeno",
                DeadlineMissError: "deadline",
                SliverLawError: "sliver_law",
            }
            cause = next((c for k, c in causes.items() if isinstance(exc, k)), "integrator")
            partial = None
            if self.times and self.active_trigger is not None:
                partial = self._result(self.active_trigger.describe(), eps)
            raise ExecutionFailure(str(exc), run=partial, cause=cause) from exc

    def run(
        self,
        legs: Sequence[Leg],
        x0: np.ndarray,
        t0: float,
        design: Trigger | TriggerDesign,
        eps: float | None,
    ) -> Run:
        """Execute ``legs`` from ``x0`` at ``t0`` with the trigger (or design) ``design``."""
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
                t, z, kind = self.segment(
                    t, z, t_stop, self._checks(leg.plane), self._leg_rhs(leg.law)
                )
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
                    g = self.event_fn
                    if not self.pending and g is not None and g(t, z[n:]) <= 0.0:
                        self.take_sample(t, z[n:], "late", leg.law)
                    continue
                if kind == "trigger":
                    self.take_sample(t, z[n:], "trigger", leg.law)
                    continue
                exited = kind == "exit"
                if kind == "deadline" and leg.must_exit:
                    raise DeadlineMissError(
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
        reference, states = z[:, :n], z[:, n : 2 * n]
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
            held_inputs=np.array(self.inputs).reshape(len(self.inputs), -1),
            delta_bound=delta_bound(self.triggers, delays=self.draw is not None),
            tube_proven=tube_proven(self.triggers, delays=self.draw is not None),
            dense=DenseTrajectory(tuple(self.segments), n=n) if self.segments else None,
        )
