"""Executing a segmented plan: route laws, one reference per segment, sound hand-overs.

Each segment of a :class:`~ltlsyn.planning.segments.SegmentedPlan` is executed by
its route law: the reference (the continuous closed loop) and the event-triggered
loop (input held between samples) run side by side through all the segment's
cells; crossing a facet inside a segment is no event.  The simulator integrates,
besides ``x`` and ``x_e``, two bounds the event generator can compute itself:

* ``η``, with ``η̇ = M(x_e) η + ‖δ‖``, ``η(t_s) = ‖x(t_s) − x_e(t_s)‖``: a bound on
  the tube error ``‖e‖`` (``M`` the route law's log-norm bound around the cell of
  ``x_e``, see :class:`~abstraction.certify.routes.RouteCertificate`);
* ``I = ∫_{t_s} ‖δ‖``, which the triggers budget.

A segment hands over to the next one (docs/route_laws.md) when ``x_e`` enters a
cell both laws certify (the reference restarts at ``x_e``), or at the latest when
``x_e`` is within ``η`` of the next segment's first cell after those (the
reference may have entered it; it restarts at the nearest point of that cell);
a segment that ends by staying hands over when its stay is over.  The law switch
forces a sample.  The hand-over cannot come later than the segment's time bound:
if it does, the tube broke, which is an error.

The triggers (:func:`route_trigger`) are built per segment from ε, the restart
offset ``η₀``, the segment's time bound ``T`` and its amplification
``R = exp(Σ_i M_i⁺ T_i)`` over the route's cells from the restart on:
``‖e‖ ≤ R (η₀ + I)`` while ``‖e‖ ≤ ε`` (Grönwall), so every trigger keeps
``I ≤ ε'/R − η₀`` up to the time bound.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.certify.routes import RouteCertificate
from abstraction.dynamics.laws import Law, UnicycleLaw
from abstraction.dynamics.piecewise import PiecewiseAffineLaw
from abstraction.dynamics.systems import Dynamics, Unicycle
from abstraction.geometry.polytopes import simplex_distance
from ltlsyn.exceptions import DeadlineMissError, SimulationError
from ltlsyn.execution.delays import DelayModel
from ltlsyn.execution.engine import Engine, _Check
from ltlsyn.execution.route_triggers import (
    SAFETY,
    RemainingTime,
    SegmentBounds,
    delta_norm,
    route_trigger,
)
from ltlsyn.execution.runs import HandoverKind, LegRecord, Run
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.trigger_design import TriggerDesign
from ltlsyn.execution.triggers import EventFunction, pointwise
from ltlsyn.execution.tube import TubeCoordinates, coordinates_for
from ltlsyn.options import TriggerKind
from ltlsyn.planning.segments import Handover, Segment, SegmentedPlan
from ltlsyn.runtime.geometry import nearest_in_simplex, remaining_table
from ltlsyn.runtime.laws import segment_legs as runtime_legs

__all__ = ["RouteEngine", "simulate_route", "segments_of", "segment_legs", "route_law"]


@dataclass
class _Active:
    """The segment being executed."""

    segment: Segment
    cert: RouteCertificate
    law: Law
    point_law: PiecewiseAffineLaw
    local: dict[int, float]
    start_index: int
    start_cell: int
    handover: Handover
    bounds: SegmentBounds
    remaining: RemainingTime | None


def route_law(cert: RouteCertificate, dyn: Dynamics) -> Law:
    """The law that executes ``cert`` (for a unicycle, through its look-ahead point)."""
    if isinstance(dyn, Unicycle):
        speeds = np.linalg.norm(cert.law.vertex_inputs, axis=1)
        return UnicycleLaw(
            point_law=cert.law, lookahead=dyn.lookahead, speed_bound=float(speeds.max())
        )
    return cert.law


class RouteEngine(Engine):
    """The engine behind :func:`simulate_route` (one reference per segment)."""

    def __init__(
        self,
        dyn: Dynamics,
        design: TriggerDesign,
        delays: DelayModel | None,
        coords: TubeCoordinates,
        opts: SimulationOptions,
        *,
        eps: float,
        partition: Any,
    ) -> None:
        super().__init__(dyn, design, delays, coords, opts)
        self.design, self.eps, self.partition = design, float(eps), partition
        self._laws: dict[int, Law] = {}

    # -- per segment -----------------------------------------------------------
    def activate(
        self, plan: SegmentedPlan, index: int, start_cell: int, offset: float, t: float
    ) -> _Active:
        """Prepare segment ``index`` started with the reference in ``start_cell``."""
        seg = plan.segments[index]
        cert = seg.certificate
        local = {int(c): float(m) for c, m in zip(cert.region, cert.local_log_norms, strict=True)}
        k, legs = segment_legs(seg, start_cell, self.opts.self_loop_time)
        times = np.array([T for _, T in legs])
        growth = sum(max(local[c], 0.0) * T for c, T in legs)
        bounds = SegmentBounds(
            eps=self.eps,
            restart_offset=offset,
            time_bound=float(times.sum()),
            amplification=math.exp(growth) if growth < 709.0 else math.inf,
            log_norm=float(max(local.values())),
            start=t,
        )
        if index not in self._laws:
            self._laws[index] = route_law(cert, self.dyn)
        handover = plan.handover(index)
        remaining = None
        if not handover.after_stay:
            remaining = RemainingTime(
                table=remaining_table(
                    lambda ids: self.partition.points[self.partition.simplices[ids]],
                    [c for c, _ in legs],
                    times,
                    cert.region,
                    (1.0 - SAFETY) * self.eps,
                ),
                locate=_locator(cert.law, self.coords),
                start=t,
                total=float(times.sum()),
            )
        return _Active(
            segment=seg,
            cert=cert,
            law=self._laws[index],
            point_law=cert.law,
            local=local,
            start_index=k,
            start_cell=start_cell,
            handover=handover,
            bounds=bounds,
            remaining=remaining,
        )

    def route_rhs(self, active: _Active) -> Callable[[float, np.ndarray], np.ndarray]:
        """``ż`` for ``z = (x, x_e, η, I)`` under the active segment's law."""
        dyn, n, coords = self.dyn, self.n, self.coords
        law, pwa, local = active.law, active.point_law, active.local
        worst = active.bounds.log_norm
        u_held = self.u_applied
        assert u_held is not None

        def rhs(s: float, z: np.ndarray) -> np.ndarray:
            x, x_e, eta = z[:n], z[n : 2 * n], z[2 * n]
            u = np.asarray(law(x), dtype=float).reshape(-1)
            d = delta_norm(dyn, law, coords, u_held, s, x_e)
            m = local.get(pwa.cell_of(coords.map(x_e)), worst)
            return np.concatenate((dyn.rhs(s, x, u), dyn.rhs(s, x_e, u_held), [m * eta + d, d]))

        return rhs

    def handover_checks(self, active: _Active) -> list[_Check]:
        """The hand-over events (see the module docstring and docs/route_laws.md).

        ``"entry"``: ``x_e`` enters one of the next segment's entry cells (its first
        route cells and its feeders, which its law certifies).  ``"fallback"``: the
        reference may have crossed the last certified cell's exit facet ``F``
        (hyperplane ``n·y = b``) into the next segment: ``dist(x_e, F) ≤ η`` and
        ``n·x_e ≥ b − η``, which hold when the reference crosses ``F`` (``‖x − x_e‖ ≤
        η``).  That condition can hold for a moment only (``x_e`` passing beside
        ``F``'s end), shorter than the solver's grid; so the simulator also ends the
        segment when the reference itself crosses ``F``, the latest moment the event
        generator's condition is due (it holds then).  The oracle trigger's generator
        knows the reference, so it hands over exactly then (``"reference"``).
        """
        n, cmap, part = self.n, self.coords.map, self.partition
        checks: list[_Check] = []
        handover = active.handover
        if handover.after_stay:
            return checks
        last = active.segment.route[-1]
        j = int(np.flatnonzero(part.neighbours[last] == handover.target)[0])
        planes = part.facet_planes()
        normal, offset = planes.normals[last, j], float(planes.offsets[last, j])

        def reference_crossed(s: float, z: np.ndarray) -> float:
            return float(normal @ cmap(z[:n])) - offset

        if self.design.kind is TriggerKind.ORACLE:
            return [_Check("reference", +1, reference_crossed, pointwise(reference_crossed))]
        entry = np.array(handover.entry, dtype=np.int64)

        def inside(s: float, z: np.ndarray) -> float:
            p = cmap(z[n : 2 * n])
            return float(
                part.barycentric(entry, np.broadcast_to(p, (len(entry), p.size))).min(1).max()
            )

        if len(entry):
            checks.append(_Check("entry", +1, inside, pointwise(inside)))
        facet = part.facet_vertices(last, j)

        def crossed(s: float, z: np.ndarray) -> float:
            p, eta = cmap(z[n : 2 * n]), float(z[2 * n])
            beyond = float(normal @ p) - offset + eta
            return min(beyond, eta - simplex_distance(facet, p))

        checks.append(_Check("fallback", +1, crossed, pointwise(crossed)))
        # the simulator's backstop: when the reference crosses F the event generator's
        # condition holds (‖x − x_e‖ ≤ η), so its event is due at the latest then, even if
        # the solver's grid missed the moment it began to hold
        checks.append(_Check("fallback", +1, reference_crossed, pointwise(reference_crossed)))
        return checks

    # -- the whole run ----------------------------------------------------------
    def run_route(self, plan: SegmentedPlan, laps: int, x0: np.ndarray, t0: float) -> Run:
        """Execute the plan's segments (the cycle ``laps`` times) from ``x0`` at ``t0``."""
        n, cmap, part = self.n, self.coords.map, self.partition
        order = [s.index for s in plan.unroll(laps)]
        if not order:
            raise SimulationError("simulate_route: the plan has no segment to execute")
        x_e = np.array(x0, dtype=float)
        z = np.concatenate((x_e, x_e, [0.0, 0.0]))
        t = float(t0)
        start_cell = plan.segments[order[0]].cells[0]
        offset = 0.0
        description = ""
        for pos, index in enumerate(order):
            active = self.activate(plan, index, start_cell, offset, t)
            self.active_trigger = route_trigger(
                self.design,
                active.bounds,
                self.dyn,
                active.law,
                self.coords,
                remaining=active.remaining,
            )
            if pos == 0:
                description = self.active_trigger.describe()
            self.leg_start = True
            seg_start = t
            deadline = t + active.bounds.time_bound * (1 + 1e-9) + 1e-9
            last = pos == len(order) - 1
            # a segment whose hand-over is already due when it starts applies no input:
            # the event generator hands over at once and sends no sample for it
            immediate = (
                None if pos == 0 or last else _due_at_once(self.handover_checks(active), t, z)
            )
            if immediate is not None:
                kind = immediate
            else:
                self.take_sample(t, z[n : 2 * n], "initial" if pos == 0 else "switch", active.law)
                while True:
                    arrival = min((s.arrival for s in self.pending), default=math.inf)
                    checks = self.trigger_checks() + self.handover_checks(active)
                    t, z, kind = self.segment(
                        t, z, min(deadline, arrival), checks, self.route_rhs(active)
                    )
                    if kind == "stop" and t >= arrival and arrival < deadline:
                        due = [s for s in self.pending if s.arrival <= t]
                        self.pending = [s for s in self.pending if s.arrival > t]
                        for s in sorted(due, key=lambda s: s.index):
                            self.apply(s)
                        g = self.event_fn
                        if not self.pending and g is not None and _trigger_due(g, t, z, n):
                            self.take_sample(t, z[n : 2 * n], "late", active.law)
                        continue
                    if kind == "trigger":
                        self.take_sample(t, z[n : 2 * n], "trigger", active.law)
                        continue
                    break
            if kind == "stop":
                if not active.handover.after_stay:
                    raise DeadlineMissError(
                        f"segment {index} (cells {list(active.segment.cells)}) did not hand "
                        f"over within its time bound {active.bounds.time_bound:.4g} (t = "
                        f"{t:.6g}, x_e = {z[n : 2 * n].tolist()}): the tube broke"
                    )
                kind = "stay"
            ref_cell = int(active.point_law.cell_of(cmap(z[:n])))
            nxt = plan.next_segment(index)
            p_e = cmap(z[n : 2 * n])
            if kind != "stay":  # the nearest of the cells the next law starts from
                candidates = [*active.handover.entry, active.handover.target]
                start_cell = min(
                    reversed(candidates),
                    key=lambda c: simplex_distance(part.points[part.simplices[c]], p_e),
                )
            else:
                start_cell = nxt.cells[0]
            self.legs.append(
                LegRecord(
                    index=pos,
                    start=seg_start,
                    end=t,
                    cell=active.segment.cells[0],
                    next_cell=start_cell,
                    exited=kind != "stay",
                    trigger=self.active_trigger.describe(),
                    segment=index,
                    cells=active.segment.route,
                    start_cell=active.start_cell,
                    restart_offset=active.bounds.restart_offset,
                    handover=HandoverKind.END if last else HandoverKind(kind),
                    reference_cell=ref_cell,
                )
            )
            if last:
                break
            x_new, offset = _restart(part, self.coords, self.dyn, start_cell, z[n : 2 * n])
            z = np.concatenate((x_new, z[n : 2 * n], [offset, 0.0]))
        return self._result(description, self.eps)


def segment_legs(
    seg: Segment, start_cell: int, stay_time: float
) -> tuple[int, list[tuple[int, float]]]:
    """The cells a segment's reference passes from ``start_cell``, with their time bounds.

    Returns the route index the reference joins at and ``[(cell, T_cell), …]``
    (:func:`ltlsyn.runtime.laws.segment_legs`, which the exported controller runs).
    """
    cert = seg.certificate
    return runtime_legs(
        seg.route,
        cert.feeders,
        cert.feeder_entries,
        cert.feeder_time_bounds,
        cert.time_bounds,
        seg.stays,
        start_cell,
        stay_time,
    )


def _locator(point_law: PiecewiseAffineLaw, coords: TubeCoordinates) -> Callable[[np.ndarray], int]:
    def locate(x: np.ndarray) -> int:
        return int(point_law.cell_of(coords.map(x)))

    return locate


def _due_at_once(checks: Sequence[_Check], t: float, z: np.ndarray) -> str | None:
    """The kind of the first hand-over check that already holds at ``(t, z)``, if any."""
    for check in checks:
        if check.value(t, z) * check.direction >= 0.0:
            return check.kind
    return None


def _trigger_due(g: EventFunction, t: float, z: np.ndarray, n: int) -> bool:
    value = g(t, z) if g.on_state else g(t, z[n : 2 * n])
    return value <= 0.0


def _restart(
    part: Any, coords: TubeCoordinates, dyn: Dynamics, cell: int, x_e: np.ndarray
) -> tuple[np.ndarray, float]:
    """The new reference: ``x_e`` if its tube point is in ``cell``, else the nearest point."""
    p = coords.map(x_e)
    lam = part.barycentric(cell, p)
    if lam.min() >= -1e-12:
        return x_e.copy(), 0.0
    shift = nearest_in_simplex(part.points[part.simplices[cell]], p) - p
    x_new = x_e.copy()
    x_new[: shift.size] += (
        shift  # the tube point moves with the position (the unicycle's heading stays)
    )
    return x_new, float(np.linalg.norm(shift))


def simulate_route(
    dyn: Dynamics,
    plan: SegmentedPlan,
    x: Any,
    *,
    trigger: TriggerDesign,
    eps: float,
    laps: int = 1,
    t: float = 0.0,
    delays: DelayModel | None = None,
    coordinates: TubeCoordinates | None = None,
    options: SimulationOptions | None = None,
) -> Run:
    """Execute a segmented plan event-triggered (see the module docstring).

    Parameters
    ----------
    dyn : dynamics object
    plan : SegmentedPlan
        From :func:`~ltlsyn.planning.cut_plan`.
    x : array_like
        Initial state; its tube point must lie in the plan's first cell.
    trigger : TriggerDesign
        Which trigger; a segment's thresholds come from its law (:func:`route_trigger`).
    eps : float
        The tube radius ε (the plan's halo radius).
    laps, t, delays, coordinates, options
        As for :func:`~ltlsyn.execution.simulate_plan`.

    Returns
    -------
    Run
        With one :class:`~ltlsyn.execution.LegRecord` per executed segment.
    """
    opts = options or SimulationOptions()
    if not isinstance(laps, int) or laps < 0:
        raise SimulationError(f"simulate_route: laps = {laps!r} must be an integer ≥ 0")
    x0 = np.array(x, dtype=float).reshape(-1)
    if x0.size != dyn.n or not np.isfinite(x0).all():
        raise SimulationError(f"simulate_route: x must be {dyn.n} finite numbers")
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    partition = plan.partition
    first = plan.segments[0].cells[0]
    lam = partition.barycentric(first, coords.map(x0))
    if lam.min() < -1e-9:
        raise SimulationError(
            f"simulate_route: the initial {coords.name} {np.round(coords.map(x0), 9).tolist()} "
            f"lies outside the plan's first cell {first}; start inside it"
        )
    bounds = np.concatenate([seg.certificate.time_bounds for seg in plan.segments])
    bounds = bounds[np.isfinite(bounds) & (bounds > 0)]
    if bounds.size:  # hand-over windows last about a cell's time: let no solver step skip one
        opts = dataclasses.replace(
            opts, max_step=min(opts.max_step, 0.25 * float(np.median(bounds)))
        )
    engine = RouteEngine(dyn, trigger, delays, coords, opts, eps=eps, partition=partition)
    return engine.guarded(lambda: engine.run_route(plan, laps, x0, float(t)), eps)


def segments_of(run: Run) -> Sequence[LegRecord]:
    """The segment records of a run (legs with a segment index)."""
    return [leg for leg in run.legs if leg.segment is not None]
