"""Cutting a plan into segments and certifying each one's route law.

:func:`cut_plan` grows each segment step by step while its route's vertex
conditions stay feasible (:class:`~abstraction.certify.route_growth.RouteGrowth`),
certifies its law (:func:`~abstraction.certify.routes.certify_route`), and ends it
earlier where the law's amplification of the tube error would exceed
:data:`~ltlsyn.planning.segments.MAX_AMPLIFICATION`.  Consecutive segments share
cells where they can, and each law also covers feeder cells beside its first
cells: the hand-over from one law to the next happens there (docs/route_laws.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from abstraction.certify.route_growth import RouteGrowth
from abstraction.certify.routes import RouteCertificate, RouteOptions, certify_route
from abstraction.dynamics.systems import Dynamics
from abstraction.partition.simplicial import Partition
from ltlsyn.exceptions import PlanError
from ltlsyn.planning.plans import Plan, Step
from ltlsyn.planning.segments import (
    ENTRY_CELLS,
    EXPANSION_TOLERANCE,
    MAX_AMPLIFICATION,
    Segment,
    SegmentedPlan,
    SegmentEnd,
)

__all__ = ["cut_plan"]


def _exit_facet(partition: Partition, cell: int, nxt: int) -> int:
    hits = np.flatnonzero(partition.neighbours[cell] == nxt)
    if hits.size == 0:
        raise PlanError(f"cut_plan: cells {cell} and {nxt} share no facet; the plan does not fit")
    return int(hits[0])


class _Cutter:
    """Cuts one part of a plan (its prefix or its cycle) into certified segments."""

    def __init__(
        self,
        partition: Partition,
        dyn: Dynamics,
        growth: RouteGrowth,
        options: RouteOptions,
        domain: tuple[np.ndarray, np.ndarray] | None,
        max_overlap: int,
    ) -> None:
        self.partition, self.dyn, self.growth = partition, dyn, growth
        self.options, self.domain, self.max_overlap = options, domain, max_overlap

    def exit_of(self, step: Step) -> int:
        """The step's exit facet (local index in its cell; ``-1`` for a stay)."""
        if step.is_stay:
            return -1
        return _exit_facet(self.partition, step.cell, step.next_cell)

    def grow(
        self, steps: tuple[Step, ...], first: int, last_end: SegmentEnd
    ) -> tuple[int, SegmentEnd]:
        """The longest feasible simple run of steps from ``first``: ``(stop, end)``."""
        growth = self.growth
        growth.reset()
        i = first
        while i < len(steps):
            step = steps[i]
            if step.cell in growth.cells:
                return i, SegmentEnd.REPEAT
            if not growth.try_add(step.cell, self.exit_of(step)):
                if i == first:  # cannot happen for an FTS transition; say so if it does
                    raise PlanError(
                        f"cut_plan: the transition {step.cell} -> {step.next_cell} has no law"
                    )
                return i, SegmentEnd.INFEASIBLE
            i += 1
            if step.is_stay:
                return i, SegmentEnd.STAY
        return i, last_end

    def lead(self, steps: tuple[Step, ...], first: int, stop: int) -> int:
        """How many steps before ``stop`` the next segment may start (shared cells)."""
        for lead in range(min(self.max_overlap, stop - first - 1), 0, -1):
            self.growth.reset()
            window = steps[stop - lead : stop + 1]
            if len({s.cell for s in window}) == len(window) and all(
                self.growth.try_add(s.cell, self.exit_of(s)) for s in window
            ):
                return lead
        return 0

    def overlap(self, route: list[int], exits: list[int], following: list[Step]) -> list[Step]:
        """The first steps of the following segment this route's law can also cover."""
        self.growth.reset()
        for c, j in zip(route, exits, strict=True):
            self.growth.try_add(c, j)
        out = []
        for s in following[: self.max_overlap]:
            if s.is_stay or s.cell in self.growth.cells:
                break
            if not self.growth.try_add(s.cell, self.exit_of(s)):
                break
            out.append(s)
        return out

    def certify(self, route: list[int], exits: list[int], entry_count: int) -> RouteCertificate:
        """The route's law, with feeders if they keep it non-expansive."""
        feeders = _feeders(self.partition, self.growth, route, exits, entry_count)
        cap = self.options.expansion_cap

        def law(feeders: list[tuple[int, int]]) -> RouteCertificate:
            return certify_route(
                self.partition,
                self.dyn,
                route,
                exits,
                options=self.options,
                domain=self.domain,
                feeders=feeders,
            )

        cert = law(feeders)
        if feeders and cert.log_norm > cap + EXPANSION_TOLERANCE:
            plain = law([])  # the feeders' conditions may force expansion: try without
            if plain.log_norm < cert.log_norm:
                cert = plain
        return cert

    def first_expansive(self, cert: RouteCertificate, count: int) -> int | None:
        """The first of the route's ``count`` cells where its amplification exceeds the limit.

        The amplification of a route from its start is ``exp(Σ_i M_i⁺ T_i)`` over its
        cells (``M_i`` the law's local log-norm bound, ``T_i`` the cell's time bound):
        what the tube error may grow by (docs/route_laws.md).
        """
        local = dict(zip(cert.region.tolist(), cert.local_log_norms.tolist(), strict=True))
        growth = 0.0
        for i, (c, T) in enumerate(zip(cert.cells[:count], cert.time_bounds, strict=False)):
            growth += max(local[c], 0.0) * (T if np.isfinite(T) else 0.0)
            if growth > math.log(MAX_AMPLIFICATION):
                return i
        return None

    def cut(
        self,
        steps: tuple[Step, ...],
        last_end: SegmentEnd,
        in_cycle: bool,
        following: Callable[[list[dict[str, Any]]], list[Step]],
    ) -> list[dict[str, Any]]:
        """The segments of ``steps``.

        The last one's law also covers, where it can, the steps ``following(out)``
        gives for the segments ``out`` cut so far (the cycle's first segment).
        """
        out: list[dict[str, Any]] = []
        first, lead = 0, 0
        while first < len(steps):
            stop, end = self.grow(steps, first, last_end)
            while True:
                seg_steps = steps[first:stop]
                cells = [s.cell for s in seg_steps]
                exits = [self.exit_of(s) for s in seg_steps]
                after = following(out) if end is last_end else []
                over = self.overlap(cells, exits, after)
                route = cells + [s.cell for s in over]
                route_exits = exits + [self.exit_of(s) for s in over]
                cert = self.certify(route, route_exits, lead + ENTRY_CELLS)
                bad = self.first_expansive(cert, len(cells))
                if bad is None or stop - first <= lead + 1:
                    break
                # the law cannot help expanding there: end the segment before that cell
                # (keeping at least one cell after those it shares with the previous one)
                stop, end = first + max(lead + 1, bad), SegmentEnd.EXPANSION
            out.append(
                {
                    "in_cycle": in_cycle,
                    "first": first,
                    "steps": seg_steps,
                    "cells": cells,
                    "exits": exits,
                    "end": end,
                    "lead": lead,
                    "overlap": [s.cell for s in over],
                    "certificate": cert,
                }
            )
            if end in (SegmentEnd.STAY, SegmentEnd.EXPANSION, last_end):
                # (after an expansion split the next law starts afresh: sharing cells with
                # this one could force the same expansion again)
                first, lead = stop, 0
            else:
                lead = self.lead(steps, first, stop)
                first = stop - lead
        return out


def cut_plan(
    plan: Plan,
    partition: Partition,
    dyn: Dynamics,
    *,
    options: RouteOptions,
    domain: tuple[np.ndarray, np.ndarray] | None = None,
    max_overlap: int = 3,
) -> SegmentedPlan:
    """Cut ``plan`` into segments and certify a route law for each.

    Parameters
    ----------
    plan : Plan
    partition : Partition
        The partition of the plan's FTS.
    dyn : Affine or Unicycle
        The dynamics (a unicycle's routes are for its look-ahead point).
    options : RouteOptions
        How each segment's law is chosen (its ``halo_radius`` is ε: how far around
        its route the event-triggered state may be).
    domain : (A, b), optional
        The polytope the partition covers (the laws' domain).
    max_overlap : int
        At most this many cells are shared by consecutive segments' laws.

    Examples
    --------
    >>> import ltlsyn
    >>> from abstraction.certify import RouteOptions
    >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    >>> a = ltlsyn.abstract(problem)
    >>> plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    >>> options = RouteOptions(halo_radius=problem.eps)
    >>> cut = cut_plan(plan, a.partition, problem.dyn, options=options)
    >>> [s.cells[0] for s in cut.segments][0] == plan.start_cell
    True
    >>> all(cut.handover(i).target in cut.next_segment(i).cells for i in range(len(cut.segments)))
    True
    """
    start = time.perf_counter()
    growth = RouteGrowth(partition, dyn, margin=options.margin, input_reserve=options.input_reserve)
    cutter = _Cutter(partition, dyn, growth, options, domain, max_overlap)

    def head(cut: list[dict[str, Any]]) -> list[Step]:
        """The cycle's first segment's steps but its last: where a part's end hands over."""
        return list(cut[0]["steps"][:-1]) if cut else []

    cycle = cutter.cut(plan.cycle, SegmentEnd.CYCLE_END, True, head)
    prefix = cutter.cut(plan.prefix, SegmentEnd.PREFIX_END, False, lambda _: head(cycle))
    segments = []
    for idx, raw in enumerate(prefix + cycle):
        segments.append(
            Segment(
                index=idx,
                in_cycle=raw["in_cycle"],
                first_step=raw["first"],
                steps=raw["steps"],
                cells=tuple(raw["cells"]),
                exits=tuple(raw["exits"]),
                end=raw["end"],
                lead=raw["lead"],
                overlap=tuple(raw["overlap"]),
                certificate=raw["certificate"],
            )
        )
    return SegmentedPlan(
        plan=plan,
        partition=partition,
        prefix=tuple(segments[: len(prefix)]),
        cycle=tuple(segments[len(prefix) :]),
        halo_radius=float(options.halo_radius),
        seconds=time.perf_counter() - start,
    )


def _feeders(
    partition: Partition, growth: RouteGrowth, route: list[int], exits: list[int], count: int
) -> list[tuple[int, int]]:
    """Neighbours of the route's first ``count`` cells that can be led onto it.

    A feeder has its route cell's label (a reference that starts there and joins
    the route reads the same word, stuttered) and leaves through the facet it
    shares with that cell; feeders are added while every vertex's conditions stay
    feasible together with the route's.
    """
    growth.reset()
    for c, j in zip(route, exits, strict=True):
        growth.try_add(c, j)
    out: list[tuple[int, int]] = []
    on_route = set(route)
    for c in route[: min(count, len(route))]:
        for neighbour in partition.neighbours[c]:
            nb = int(neighbour)
            if nb < 0 or nb in on_route or nb in growth.cells:
                continue
            if partition.labels[nb] != partition.labels[c]:
                continue
            back = int(np.flatnonzero(partition.neighbours[nb] == c)[0])
            if growth.try_add(nb, back):
                out.append((nb, back))
    return out
