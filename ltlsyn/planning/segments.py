"""A plan cut into segments, each executed by one continuous route law.

A *segment* is a maximal run of plan steps in which no cell recurs (each cell has
one planned exit) and whose route law exists: it ends at a stay (a self-loop step:
the route stays in that cell), before a cell it already visited, where the prefix
or the cycle ends, or where the vertex conditions of one more cell would be
infeasible (the route wraps more than 180° around a mesh vertex, or reverses;
:class:`~abstraction.certify.routes.RouteGrowth`).  Each segment's law also
covers, where it can, the first cells of the next segment (its *overlap*): the
hand-over from one law to the next happens there (docs/route_laws.md).

:func:`~ltlsyn.planning.cutting.cut_plan` gives the segments of a plan with their
certified laws (:class:`~abstraction.certify.routes.RouteCertificate`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from abstraction.certify.route_geometry import halo_cells
from abstraction.certify.routes import RouteCertificate
from abstraction.partition.simplicial import Partition
from ltlsyn.exceptions import PlanError
from ltlsyn.planning.plans import Plan, Step

__all__ = [
    "SegmentEnd",
    "Segment",
    "Handover",
    "SegmentedPlan",
    "ENTRY_CELLS",
    "MAX_AMPLIFICATION",
    "EXPANSION_TOLERANCE",
    "SAFETY",
]

#: Log-norm bounds up to this above the cap count as met (LP round-off).
EXPANSION_TOLERANCE = 1e-6

#: Triggers keep the error bound below ``(1 − SAFETY) ε`` (``ε'``).
SAFETY = 1e-3

#: A segment ends before the cell where its law's amplification of the tube error
#: (``exp(Σ M⁺ T)`` from its start) would exceed this.
MAX_AMPLIFICATION = 1.5

#: A segment's first route cells after those it shares with the previous one that
#: count as its entry (with its feeders), where a hand-over to it may happen.
ENTRY_CELLS = 2


class SegmentEnd(enum.StrEnum):
    """Why a segment ends where it does."""

    STAY = "stay"  # its last step is a self-loop: the route stays in that cell
    REPEAT = "repeat"  # the next step's cell is already on the segment
    PREFIX_END = "prefix_end"  # the prefix ends; the cycle begins
    CYCLE_END = "cycle_end"  # the cycle closes
    INFEASIBLE = "infeasible"  # one more cell would make its vertex conditions infeasible
    EXPANSION = "expansion"  # with the next cell the law would have to expand (amplify errors)


@dataclass(frozen=True, kw_only=True, eq=False)
class Segment:
    """Consecutive plan steps executed by one route law.

    Attributes
    ----------
    index : int
        Position among the plan's segments (prefix segments first).
    in_cycle : bool
        Whether the segment belongs to the cycle.
    first_step : int
        Index of its first step in ``plan.prefix`` or ``plan.cycle``.
    steps : tuple of Step
    cells, exits : tuple of int
        The route: each step's cell and its exit facet (local index; ``-1`` for a stay).
    end : SegmentEnd
    lead : int
        How many of its first cells it shares with the previous segment of the same
        part (the last cells of that one): where that one hands over to this one.
    overlap : tuple of int
        Where a part ends (the prefix, or the cycle's last lap): the next segment's
        first cells that this segment's law also covers, to hand over there.
    certificate : RouteCertificate
        The route law of ``cells + overlap``.
    """

    index: int
    in_cycle: bool
    first_step: int
    steps: tuple[Step, ...]
    cells: tuple[int, ...]
    exits: tuple[int, ...]
    end: SegmentEnd
    lead: int
    overlap: tuple[int, ...]
    certificate: RouteCertificate

    def __repr__(self) -> str:
        part = "cycle" if self.in_cycle else "prefix"
        return f"Segment({self.index}, {part}, {len(self.cells)} cells, end={self.end.value})"

    @property
    def route(self) -> tuple[int, ...]:
        """The cells its law certifies, in order: ``cells + overlap``."""
        return self.cells + self.overlap

    @property
    def stays(self) -> bool:
        """Whether the segment ends by staying in its last cell."""
        return self.end is SegmentEnd.STAY

    def summary(self) -> dict[str, Any]:
        """The segment as a JSON-ready dict (for ``report.json``)."""
        cert = self.certificate
        return {
            "index": self.index,
            "part": "cycle" if self.in_cycle else "prefix",
            "first_step": self.first_step,
            "cells": list(self.cells),
            "lead": self.lead,
            "overlap": list(self.overlap),
            "end": self.end.value,
            "time_bound": cert.time_bound,
            "log_norm": cert.log_norm,
            "lipschitz": list(cert.lipschitz),
            "route_lipschitz": list(cert.route_lipschitz),
            "min_exit_speed": float(np.min(cert.exit_speeds)) if cert.exit_speeds.size else None,
            "halo_cells": int(cert.halo.size),
        }


@dataclass(frozen=True, kw_only=True)
class Handover:
    """Where one segment's law hands over to the next one's.

    Attributes
    ----------
    shared : tuple of int
        Cells both laws certify (the end of this route, the start of the next).
    entry : tuple of int
        Cells of the next segment (its first route cells, the shared ones among
        them, and its feeders) where the hand-over happens when the event-triggered
        state enters one: the next law takes over and the reference restarts there.
        Only cells where that restart keeps the planned word (up to stuttering)
        are entry cells (:meth:`SegmentedPlan.handover`).
    target : int
        The next segment's route cell after the shared ones, which this law's route
        leads into; the hand-over happens at the latest when the reference may have
        entered it.
    after_stay : bool
        The segment ends by staying in its last cell: the hand-over happens when the
        stay is over.
    """

    shared: tuple[int, ...]
    entry: tuple[int, ...]
    target: int
    after_stay: bool


@dataclass(frozen=True, kw_only=True, eq=False)
class SegmentedPlan:
    """A plan and its segments, in execution order: the prefix's, then one lap of the cycle's.

    Attributes
    ----------
    plan : Plan
    partition : Partition
        The partition of the plan's cells (the laws' mesh).
    prefix, cycle : tuple of Segment
    halo_radius : float
    seconds : float
        Time spent cutting and certifying.
    """

    plan: Plan
    partition: Partition
    prefix: tuple[Segment, ...]
    cycle: tuple[Segment, ...]
    halo_radius: float
    seconds: float

    def __repr__(self) -> str:
        return (
            f"SegmentedPlan({len(self.prefix)} prefix + {len(self.cycle)} cycle segments, "
            f"{self.partition.n_cells} mesh cells)"
        )

    @property
    def segments(self) -> tuple[Segment, ...]:
        """All segments, prefix first."""
        return self.prefix + self.cycle

    def unroll(self, laps: int) -> tuple[Segment, ...]:
        """The segments executed with ``laps`` copies of the cycle."""
        return self.prefix + self.cycle * laps

    def next_segment(self, index: int) -> Segment:
        """The segment executed after segment ``index`` (the cycle wraps around)."""
        segs = self.segments
        if index + 1 < len(segs):
            return segs[index + 1]
        if not self.cycle:
            raise PlanError("SegmentedPlan.next_segment: the plan has no cycle")
        return self.cycle[0]

    def handover(self, index: int) -> Handover:
        """Where segment ``index`` hands over to the next one (see :class:`Handover`)."""
        return self._handovers[index]

    @cached_property
    def _handovers(self) -> tuple[Handover, ...]:
        """Every segment's hand-over, computed once (each run activates them many times)."""
        return tuple(self._handover(i) for i in range(len(self.segments)))

    def _handover(self, index: int) -> Handover:
        seg = self.segments[index]
        nxt = self.next_segment(index)
        feeders = tuple(c for c, _ in nxt.certificate.feeders)
        if seg.stays:
            return Handover(
                shared=(seg.cells[-1],),
                entry=(seg.cells[-1],),
                target=nxt.cells[0],
                after_stay=True,
            )
        if seg.overlap:
            shared = seg.overlap
        elif nxt.lead and nxt.index == index + 1:
            shared = seg.cells[-nxt.lead :]
        else:
            shared = ()
        target = nxt.cells[len(shared)]
        candidates = nxt.route[: min(len(nxt.route), len(shared) + ENTRY_CELLS)] + feeders
        entry = self._word_safe(seg, nxt, len(shared), candidates)
        return Handover(shared=tuple(shared), entry=entry, target=target, after_stay=False)

    def _word_safe(
        self, seg: Segment, nxt: Segment, shared: int, candidates: tuple[int, ...]
    ) -> tuple[int, ...]:
        """The candidates where restarting the reference keeps the planned word.

        The old reference is on ``seg``'s route, within ε of the event-triggered
        state; the new one starts in the candidate.  Along the merged planned path
        (``seg.route`` then ``nxt.route`` past the shared cells), a jump forward
        from position ``i`` to ``j`` may cross at most one label change, a jump back
        none: then the references' word is the planned word up to stuttering, and
        φ^ε (no ``X``) cannot tell them apart (docs/route_laws.md, "Hand-over").
        """
        labels, nb = self.partition.labels, self.partition.neighbours
        path = list(seg.route) + list(nxt.route[shared:])
        offset = len(seg.route) - shared  # position of nxt.route[0] in the path
        new_at = {c: offset + k for k, c in enumerate(nxt.route)}
        for cell, facet in nxt.certificate.feeders:  # a feeder counts as its route cell
            new_at[cell] = new_at[int(nb[cell, facet])]
        old_at = {c: k for k, c in enumerate(seg.route)}
        for cell, facet in seg.certificate.feeders:
            old_at[cell] = old_at.get(int(nb[cell, facet]), 0)
        steps = [labels[a] != labels[b] for a, b in zip(path, path[1:], strict=False)]
        changes = np.r_[0, np.cumsum(steps)].astype(int)
        safe = []
        for cell in candidates:
            j = new_at[cell]
            near = set(halo_cells(self.partition, [cell], self.halo_radius).tolist()) | {cell}
            if all(
                abs(changes[j] - changes[old_at[r]]) <= (1 if j >= old_at[r] else 0)
                for r in near & old_at.keys()
            ):
                safe.append(cell)
        return tuple(safe)

    def splits(self) -> list[dict[str, Any]]:
        """Where a segment ended because the next cell's conditions were infeasible."""
        return [
            {"segment": s.index, "cell": s.cells[-1]}
            for s in self.segments
            if s.end is SegmentEnd.INFEASIBLE
        ]
