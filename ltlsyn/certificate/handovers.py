"""The hand-overs and the segments' order, re-derived from the plan's segments.

The runtime restarts the reference where one segment's law hands over to the
next (docs/route_laws.md, "Hand-over"); these checks tie every hand-over field of
the bundle to the segments it joins, as the solver derives them
(:meth:`~ltlsyn.planning.segments.SegmentedPlan.handover`):

* the segments are numbered in execution order (the prefix's, then the cycle's);
* a segment that stays hands over in its last cell to the next one's first;
  otherwise the shared cells are its overlap (or the next one's lead), the target
  is the next segment's first cell after them, the entry cells are cells the next
  law certifies (its route or its feeders), and the exit facet toward the target
  is shared with it, with the plane the runtime tests;
* an overlap is the next segment's first cells;
* a feeder carries the labels of the route cell it feeds (a reference started in it
  reads the same letter).

What is not re-derived: which of the next law's cells are word-safe entries (the
label-change rule of ``SegmentedPlan._word_safe``, which needs each cell's
ε-neighbourhood); docs/controller.md §3 says so.

Examples
--------
>>> facet_plane_ok(np.array([1.0, 0.0]), 1.0, [np.array([1.0, 0.0]), np.array([1.0, 1.0])],
...                np.array([0.0, 0.0]))
True
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ltlsyn.certificate.report import CheckKind, Tally
from ltlsyn.runtime.bundle import ControllerBundle, SegmentData

__all__ = ["check_handovers", "facet_plane_ok"]


def facet_plane_ok(
    normal: np.ndarray, offset: float, facet: Sequence[np.ndarray], opposite: np.ndarray
) -> bool:
    """Whether ``normal · y = offset`` is the facet's plane, ``normal`` a unit outward normal."""
    scale = 1.0 + max(float(np.abs(v).max()) for v in facet)
    on_plane = all(abs(float(normal @ v) - offset) <= 1e-9 * scale for v in facet)
    unit = abs(float(normal @ normal) - 1.0) <= 1e-9
    return on_plane and unit and float(normal @ opposite) < offset


def _next(b: ControllerBundle, index: int) -> SegmentData:
    order = b.prefix_segments + b.cycle_segments
    k = order.index(index)
    return b.segments[order[k + 1] if k + 1 < len(order) else b.cycle_segments[0]]


def check_handovers(
    t: Tally, b: ControllerBundle, vertex_ids: Callable[[int], tuple[int, ...]]
) -> None:
    """The order, hand-overs, overlaps and feeder labels (see the module docstring)."""
    n_prefix = len(b.prefix_segments)
    expected = tuple(range(len(b.segments)))
    t.check(
        b.prefix_segments + b.cycle_segments == expected
        and all(s.in_cycle == (s.index >= n_prefix) for s in b.segments),
        CheckKind.ROUTE,
        "order",
        "lists every segment once, in execution order (prefix, then cycle)",
        1.0,
    )
    if b.prefix_segments + b.cycle_segments != expected or not b.cycle_segments:
        return
    labels = {c.id: set(c.labels) for c in b.cells}
    for seg in b.segments:
        _handover(t, b, seg, _next(b, seg.index), vertex_ids)
        for f, (cell, _) in enumerate(seg.feeders):
            fed = seg.route[seg.feeder_entries[f]]
            t.check(
                labels.get(cell) == labels.get(fed),
                CheckKind.LABEL,
                f"segment {seg.index}, feeder {f} (cell {cell})",
                f"carries the labels of the route cell {fed} it feeds",
                1.0,
            )


def _handover(
    t: Tally,
    b: ControllerBundle,
    seg: SegmentData,
    nxt: SegmentData,
    vertex_ids: Callable[[int], tuple[int, ...]],
) -> None:
    h, where = seg.handover, f"segment {seg.index}, hand-over"
    t.check(h.after_stay == seg.stays, CheckKind.ROUTE, where, "after_stay iff it stays", 1.0)
    t.check(
        seg.overlap == nxt.cells[: len(seg.overlap)],
        CheckKind.ROUTE,
        where,
        f"the overlap {list(seg.overlap)} is the next segment's first cells",
        1.0,
    )
    if seg.stays:
        t.check(
            h.entry == (seg.cells[-1],) and h.target == nxt.cells[0],
            CheckKind.ROUTE,
            where,
            "a stay hands over in its last cell to the next segment's first",
            1.0,
        )
        return
    if seg.overlap:
        shared = seg.overlap
    elif nxt.lead and nxt.index == seg.index + 1:
        shared = seg.cells[-nxt.lead :]
    else:
        shared = ()
    t.check(h.shared == shared, CheckKind.ROUTE, where, f"shares the cells {list(shared)}", 1.0)
    if len(shared) >= len(nxt.cells):
        t.check(
            False, CheckKind.ROUTE, where, "the next segment goes on past the shared cells", 1.0
        )
        return
    target = nxt.cells[len(shared)]
    t.check(h.target == target, CheckKind.ROUTE, where, f"targets the next cell {target}", 1.0)
    certified = set(nxt.route) | {c for c, _ in nxt.feeders}
    t.check(
        set(h.entry) <= certified,
        CheckKind.ROUTE,
        where,
        "enters only cells the next law certifies",
        len(set(h.entry) - certified),
    )
    last = seg.route[-1]
    ids = vertex_ids(last)
    if not 0 <= h.facet < len(ids):
        t.check(False, CheckKind.ROUTE, where, f"facet {h.facet} is a facet of cell {last}", 1.0)
        return
    shared_vertices = set(ids) - {ids[h.facet]}
    t.check(
        shared_vertices <= set(vertex_ids(h.target)),
        CheckKind.ROUTE,
        where,
        f"facet {h.facet} of cell {last} is shared with the target {h.target}",
        1.0,
    )
    facet = [b.points[v] for v in sorted(shared_vertices)]
    t.check(
        facet_plane_ok(h.normal, h.offset, facet, b.points[ids[h.facet]]),
        CheckKind.ROUTE,
        where,
        f"normal . y = offset is the plane of facet {h.facet} of cell {last}, outward",
        1.0,
    )
