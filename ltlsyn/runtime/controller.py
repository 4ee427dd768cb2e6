"""The exported controller: the route laws, their hand-overs and the event generator.

:class:`Controller` is what a robot runs.  Called with the measured state at each
tick, :meth:`Controller.step` decides whether a sample is sent now (the event
generator) and returns the input the controller holds, as the paper's loop does.
Between ticks it integrates, by the classical Runge–Kutta rule, what the event
generator of the solver integrates (docs/route_laws.md): the segment's reference
``x_r`` under the continuous route law, the prediction of the plant under the held
input (replaced by the measurement at every tick), the error bound
``η̇ = M(x_e) η + ‖δ‖`` and ``I = ∫‖δ‖``.  Then, in the solver's order, it tests

* the trigger: ``‖δ‖ ≥ ε1`` (``delta``), ``‖δ‖ ≥ θ(η, I, t)`` (``dynamic_delta``),
  or the period;
* the hand-over: the plant enters one of the next segment's entry cells, or the
  reference may have crossed the last certified cell's exit facet (``dist(x_e, F)
  ≤ η`` beyond it, or the reference itself across it), or a stay is over;

and executes the first that holds exactly as the solver's executor
(:mod:`ltlsyn.execution.routes`) does: a sample re-binds the trigger, a hand-over
restarts the reference in the next segment's nearest start cell and sends a sample
(the law switches).  A segment that does not hand over within its time bound has
lost its tube: :class:`~ltlsyn.exceptions.DeadlineMissError`.

Examples
--------
>>> import ltlsyn
>>> from ltlsyn.io.controller_file import controller_bundle
>>> from ltlsyn.runtime import read_bundle
>>> sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
>>> ctrl = Controller(read_bundle(controller_bundle(sol)))
>>> u0 = ctrl.reset()           # the initial sample: the first segment's law at x0
>>> u, sampled = ctrl.step(0.01, ctrl.bundle.x0 + 0.01 * u0)
>>> ctrl.segment, ctrl.plan_step, sampled
(0, ('prefix', 0), False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ltlsyn.exceptions import DeadlineMissError, SimulationError
from ltlsyn.runtime.bundle import ControllerBundle, RuntimeTrigger, SegmentData, load_bundle
from ltlsyn.runtime.geometry import (
    CellLocator,
    nearest_in_simplex,
    remaining_table,
    simplex_distance,
)
from ltlsyn.runtime.laws import RouteLaw, route_law, segment_legs
from ltlsyn.runtime.plant import input_fields, plant_input, plant_rhs, tube_point
from ltlsyn.runtime.stepping import hermite_peak, piecewise_rk4

__all__ = ["Controller", "Sample", "load_controller"]

#: Most events one tick executes (each is due at the tick's instant).
_EVENTS_PER_TICK = 8


@dataclass(frozen=True)
class Sample:
    """One sample sent: its time, the state sent, and why (``initial``, ``trigger``, ``switch``)."""

    time: float
    state: np.ndarray
    kind: str


@dataclass
class _Segment:
    """The segment being executed, with its constants (``SegmentBounds`` of the solver)."""

    data: SegmentData
    position: int
    law: RouteLaw
    start: float
    offset: float
    time_bound: float
    amplification: float
    deadline: float
    table: dict[int, float] | None
    entry: CellLocator | None
    facet: np.ndarray
    memory: list[float] = field(default_factory=list)


class Controller:
    """The event-triggered controller of a bundle (see the module docstring).

    Parameters
    ----------
    bundle : ControllerBundle
    laps : int, optional
        How many laps of the cycle to run before :attr:`finished` (default the
        bundle's, as the solver ran).
    forever : bool
        Run the cycle for ever (never :attr:`finished`), as a robot would.
    max_substep : float
        The longest Runge–Kutta step between two ticks.
    """

    def __init__(
        self,
        bundle: ControllerBundle,
        *,
        laps: int | None = None,
        forever: bool = False,
        max_substep: float = 0.01,
    ) -> None:
        self.bundle = bundle
        self.dyn = bundle.dynamics
        self.n = self.dyn.n
        self.laps: int | None = None if forever else (bundle.laps if laps is None else laps)
        self.max_substep = float(max_substep)
        self._laws: dict[int, RouteLaw] = {}
        self._corners = {c.id: bundle.points[list(c.vertices)] for c in bundle.cells}
        self.samples: list[Sample] = []
        self.finished = False
        self.tube_error = self.max_tube_error = 0.0
        self.reference_before_tick = np.zeros(self.n)
        self._due_cache: tuple[float, bytes, np.ndarray, int] | None = None
        self._ticks = 0

    # -- the public loop -----------------------------------------------------------
    def reset(self, x0: np.ndarray | None = None, t0: float = 0.0) -> np.ndarray:
        """Start the plan at ``x0`` (default the bundle's) at ``t0``; returns the first input."""
        x = np.array(self.bundle.x0 if x0 is None else x0, dtype=float).reshape(-1)
        if x.shape != (self.n,) or not np.isfinite(x).all():
            raise SimulationError(f"Controller.reset: x0 must be {self.n} finite numbers")
        first = self.bundle.segments[self._order(0)]
        lam = CellLocator(self._corners[first.cells[0]][None]).coordinates(tube_point(self.dyn, x))
        if lam.min() < -1e-9:
            raise SimulationError(
                f"Controller.reset: the tube point of x0 lies outside the plan's first cell "
                f"{first.cells[0]}; start inside it"
            )
        self.samples, self.finished = [], False
        self.tube_error = self.max_tube_error = 0.0
        self._ticks += 1
        self.t = float(t0)
        self.z = np.concatenate((x, x, [0.0, 0.0]))
        self.pos = 0
        self.seg = self._activate(0, first.cells[0], 0.0, self.t)
        self._sample(self.t, x, "initial")
        return self.u.copy()

    def due(self, t: float, x: np.ndarray) -> str | None:
        """What :meth:`step` would do at ``(t, x)``, without doing it: an event kind or None."""
        if self.finished:
            return None
        z = self._advance(t, x)
        return self._first_due(t, z)

    def step(self, t: float, x: np.ndarray) -> tuple[np.ndarray, bool]:
        """One tick: the measured state ``x`` at ``t``; returns ``(input to hold, sampled)``."""
        if self.finished:
            return self.u.copy(), False
        z0, t0 = self.z, self.t
        self.z = self._advance(t, x)
        self._ticks += 1
        self.t = float(t)
        self.tube_error = self._error(self.z)
        self.max_tube_error = max(self.max_tube_error, self.tube_error, self._peak(t0, z0))
        self.reference_before_tick = self.z[: self.n].copy()
        sent = False
        for _ in range(_EVENTS_PER_TICK):  # a trigger and a hand-over can fall due together
            kind = None if self.finished else self._first_due(self.t, self.z)
            if kind is None:
                break
            if kind == "trigger":
                self._sample(self.t, self.z[self.n : 2 * self.n], "trigger")
                sent = True
            else:
                sent = self._handover(kind) or sent
        return self.u.copy(), sent

    # -- what can be read ------------------------------------------------------------
    @property
    def segment(self) -> int:
        """Index of the segment being executed."""
        return self.seg.data.index

    @property
    def reference(self) -> np.ndarray:
        """The segment's reference state."""
        return self.z[: self.n].copy()

    @property
    def error_bound(self) -> float:
        """``η``: the event generator's bound on the tube error."""
        return float(self.z[2 * self.n])

    @property
    def plan_step(self) -> tuple[str, int]:
        """``("prefix" | "cycle", index)``: the plan step the reference is on."""
        data = self.seg.data
        cell = self._cell_of(tube_point(self.dyn, self.reference), data.cells)
        k = data.cells.index(cell) if cell in data.cells else 0
        return ("cycle" if data.in_cycle else "prefix", data.first_step + k)

    @property
    def automaton_state(self) -> int:
        """The Büchi automaton state of the current plan step."""
        part, index = self.plan_step
        steps = self.bundle.cycle if part == "cycle" else self.bundle.prefix
        return steps[index].aut_state if index < len(steps) else self.bundle.start_aut_state

    # -- internals -------------------------------------------------------------------
    def _order(self, pos: int) -> int:
        prefix, cycle = self.bundle.prefix_segments, self.bundle.cycle_segments
        if pos < len(prefix):
            return prefix[pos]
        return cycle[(pos - len(prefix)) % len(cycle)]

    def _is_last(self, pos: int) -> bool:
        if self.laps is None:
            return False
        b = self.bundle
        return pos == len(b.prefix_segments) + len(b.cycle_segments) * self.laps - 1

    def _next_index(self, index: int) -> int:
        b = self.bundle
        order = b.prefix_segments + b.cycle_segments
        k = order.index(index)
        return order[k + 1] if k + 1 < len(order) else b.cycle_segments[0]

    def _law(self, index: int) -> RouteLaw:
        law = self._laws.get(index)
        if law is None:
            law = self._laws[index] = route_law(self.bundle, self.bundle.segments[index])
        return law

    def _activate(self, pos: int, start_cell: int, offset: float, t: float) -> _Segment:
        index = self._order(pos)
        data = self.bundle.segments[index]
        law = self._law(index)
        local = dict(zip(data.region, law.log_norms.tolist(), strict=True))
        _, legs = segment_legs(
            data.route,
            data.feeders,
            data.feeder_entries,
            data.feeder_time_bounds,
            data.time_bounds,
            data.stays,
            start_cell,
            self.bundle.stay_time,
        )
        times = np.array([T for _, T in legs])
        growth = sum(max(local[c], 0.0) * T for c, T in legs)
        total = float(times.sum())
        table = None
        if not data.handover.after_stay:
            table = remaining_table(
                lambda ids: np.stack([self._corners[int(c)] for c in ids]),
                [c for c, _ in legs],
                times,
                data.region,
                self.bundle.tube_radius,
            )
        seg = _Segment(
            data=data,
            position=pos,
            law=law,
            start=t,
            offset=offset,
            time_bound=total,
            amplification=math.exp(growth) if growth < 709.0 else math.inf,
            deadline=t + total * (1 + 1e-9) + 1e-9,
            table=table,
            entry=(
                CellLocator(np.stack([self._corners[c] for c in data.handover.entry]))
                if data.handover.entry
                else None
            ),
            facet=(
                np.delete(self._corners[data.route[-1]], data.handover.facet, axis=0)
                if data.handover.facet >= 0
                else self._corners[data.route[-1]]
            ),
        )
        if self._budget(seg) <= 0.0 and self.bundle.trigger is not RuntimeTrigger.PERIODIC:
            raise SimulationError(
                f"segment {index}: the restart offset {offset:.3g} times the amplification "
                f"{seg.amplification:.3g} of its law exceeds eps = {self.bundle.eps:g}"
            )
        return seg

    def _budget(self, seg: _Segment) -> float:
        return self.bundle.tube_radius / seg.amplification - seg.offset

    def _input(self, x: np.ndarray) -> np.ndarray:
        return plant_input(self.dyn, x, self.seg.law.value(tube_point(self.dyn, x)))

    def _delta(self, x_e: np.ndarray) -> float:
        d = input_fields(self.dyn, x_e) @ (self.u - self._input(x_e))
        return math.sqrt(float(d @ d))

    def _rhs(self, z: np.ndarray) -> np.ndarray:
        n, dyn = self.n, self.dyn
        x, x_e, eta = z[:n], z[n : 2 * n], z[2 * n]
        d = self._delta(x_e)
        m = self.seg.law.log_norm(tube_point(dyn, x_e))
        return np.concatenate(
            (plant_rhs(dyn, x, self._input(x)), plant_rhs(dyn, x_e, self.u), [m * eta + d, d])
        )

    def _advance(self, t: float, x: np.ndarray) -> np.ndarray:
        """The generator's state at ``t`` (Runge–Kutta from the last tick), ``x_e`` measured."""
        key = np.asarray(x, dtype=float).tobytes()
        cache = self._due_cache
        if cache is not None and cache[0] == t and cache[1] == key and cache[3] == self._ticks:
            return cache[2].copy()
        z = self._integrate(t, x)
        self._due_cache = (float(t), key, z.copy(), self._ticks)
        return z

    def _error(self, z: np.ndarray) -> float:
        n = self.n
        d = tube_point(self.dyn, z[n : 2 * n]) - tube_point(self.dyn, z[:n])
        return float(np.sqrt(d @ d))

    def _peak(self, t0: float, z0: np.ndarray) -> float:
        """The tube error inside the last tick interval (:func:`~.stepping.hermite_peak`).

        Its maximum can fall between ticks (kinks where the law's piece changes);
        the interpolated path is the model's prediction, one more right-hand side
        per tick.
        """
        h = self.t - t0
        if h <= 0:
            return 0.0
        z1 = self.z.copy()
        z1[self.n : 2 * self.n] = self._prediction
        return hermite_peak(self._error, z0, self._k1, z1, self._rhs(z1), h)

    def _integrate(self, t: float, x: np.ndarray) -> np.ndarray:
        h_total = float(t) - self.t
        if h_total < 0:
            raise SimulationError(f"Controller.step: time went back (t = {t} < {self.t})")
        z = self.z.copy()
        steps = max(1, math.ceil(h_total / self.max_substep)) if h_total > 0 else 0
        h = h_total / steps if steps else 0.0
        if steps:
            self._k1 = self._rhs(z)
        for _ in range(steps):
            z = piecewise_rk4(self._rhs, self._pieces, z, h)
        if steps:
            self._prediction = z[self.n : 2 * self.n].copy()
        z[self.n : 2 * self.n] = np.asarray(x, dtype=float)
        return z

    def _pieces(self, z: np.ndarray) -> tuple[int, int]:
        """The region cells of ``x_e`` and ``x_r``: where the right-hand side changes form."""
        n, loc = self.n, self.seg.law.locator
        return loc.find(tube_point(self.dyn, z[n : 2 * n])), loc.find(tube_point(self.dyn, z[:n]))

    def _threshold(self, s: float, z: np.ndarray) -> float:
        """The trigger's value ``g``: a sample is due when it is ≤ 0."""
        b, seg, n = self.bundle, self.seg, self.n
        if b.trigger is RuntimeTrigger.PERIODIC:
            assert b.period is not None
            return self._t_k + b.period - s
        delta = self._delta(z[n : 2 * n])
        top, budget = b.tube_radius, self._budget(seg)
        worst = seg.law.worst
        if b.trigger is RuntimeTrigger.DELTA:
            eps1 = budget / seg.time_bound if seg.time_bound > 0 else math.inf
            if worst < 0.0 and seg.offset <= top:
                eps1 = max(eps1, -worst * top)
            if not math.isfinite(eps1):
                eps1 = budget
            return eps1 - delta
        kappa = b.gain
        if worst < 0.0:
            theta = -worst * top + kappa * (top - float(z[2 * n]))
        else:
            reserve = budget / (2.0 * seg.time_bound)
            rest = max(min(seg.start + seg.time_bound - s, self._left - (s - self._t_k)), 0.0)
            plain = seg.amplification <= 1.0
            used = float(z[2 * n]) - seg.offset if plain else float(z[2 * n + 1])
            theta = reserve + kappa * (budget - used - reserve * rest)
        return theta - delta

    def _handover_due(self, s: float, z: np.ndarray) -> str | None:
        n, seg = self.n, self.seg
        h = seg.data.handover
        if h.after_stay:
            return "stop" if s >= seg.deadline else None
        p_e, p_r = tube_point(self.dyn, z[n : 2 * n]), tube_point(self.dyn, z[:n])
        if seg.entry is not None:
            if float(seg.entry.coordinates(p_e).min(axis=1).max()) >= 0.0:
                return "entry"
        eta = float(z[2 * n])
        facet = seg.facet
        beyond = float(h.normal @ p_e) - h.offset + eta
        if min(beyond, eta - simplex_distance(facet, p_e)) >= 0.0:
            return "fallback"
        if float(h.normal @ p_r) - h.offset >= 0.0:
            return "fallback"
        return "stop" if s >= seg.deadline else None

    def _first_due(self, s: float, z: np.ndarray) -> str | None:
        if self._threshold(s, z) <= 0.0:
            return "trigger"
        return self._handover_due(s, z)

    def _sample(self, t: float, x: np.ndarray, kind: str) -> None:
        x = np.array(x, dtype=float)
        self.u = self._input(x)
        self._t_k = t
        self._left = math.inf
        seg = self.seg
        if seg.table is not None:
            if seg.memory:
                last_t, last_bound = seg.memory
            else:
                last_t, last_bound = seg.start, seg.time_bound
            found = seg.law.locator.find(tube_point(self.dyn, x))  # the law's own cells
            cell = seg.law.cells[found] if found >= 0 else -1
            bound = min(last_bound - (t - last_t), seg.table.get(cell, math.inf))
            seg.memory[:] = [t, bound]
            self._left = bound
        self.samples.append(Sample(time=t, state=x, kind=kind))

    def _cell_of(self, y: np.ndarray, cells: tuple[int, ...]) -> int:
        """The cell among ``cells`` holding ``y`` (-1 if none)."""
        c = CellLocator(np.stack([self._corners[i] for i in cells])).find(y)
        return cells[c] if c >= 0 else -1

    def _handover(self, kind: str) -> bool:
        """Hand over to the next segment (chained while due at once); True if a sample was sent."""
        n = self.n
        while True:
            seg = self.seg
            if kind == "stop":
                if not seg.data.handover.after_stay:
                    raise DeadlineMissError(
                        f"segment {seg.data.index} (cells {list(seg.data.cells)}) did not hand "
                        f"over within its time bound {seg.time_bound:.4g} (t = {self.t:.6g}): "
                        "the tube broke"
                    )
                kind = "stay"
            nxt = self.bundle.segments[self._next_index(seg.data.index)]
            x_e = self.z[n : 2 * n]
            p_e = tube_point(self.dyn, x_e)
            if kind != "stay":
                h = seg.data.handover
                candidates = [*h.entry, h.target]
                start_cell = min(
                    reversed(candidates),
                    key=lambda c: simplex_distance(self._corners[c], p_e),
                )
            else:
                start_cell = nxt.cells[0]
            if self._is_last(seg.position):
                self.finished = True
                return False
            x_new, offset = self._restart(start_cell, x_e)
            self.z = np.concatenate((x_new, x_e, [offset, 0.0]))
            self.max_tube_error = max(self.max_tube_error, offset)  # the restarted reference
            self.pos = seg.position + 1
            self.seg = self._activate(self.pos, start_cell, offset, self.t)
            if not self._is_last(self.pos):
                immediate = self._handover_due(self.t, self.z)
                if immediate is not None:
                    kind = immediate
                    continue
            self._sample(self.t, x_e, "switch")
            return True

    def _restart(self, cell: int, x_e: np.ndarray) -> tuple[np.ndarray, float]:
        """The new reference: ``x_e`` if its tube point is in ``cell``, else the nearest point."""
        p = tube_point(self.dyn, x_e)
        V = self._corners[cell]
        if CellLocator(V[None]).coordinates(p).min() >= -1e-12:
            return x_e.copy(), 0.0
        shift = nearest_in_simplex(V, p) - p
        x_new = x_e.copy()
        x_new[: shift.size] += shift
        return x_new, float(np.linalg.norm(shift))


def load_controller(
    path: str | Path, *, laps: int | None = None, forever: bool = False
) -> Controller:
    """The controller of ``controller.json`` (options as for :class:`Controller`)."""
    return Controller(load_bundle(path), laps=laps, forever=forever)
