"""Cutting a plan into route segments (docs/route_laws.md §2, §6).

* the segments cover the plan's steps in order (shared cells aside);
* each ends for a stated reason, and an ``infeasible`` end is one: the next cell's
  conditions cannot be added (checked with a fresh :class:`RouteGrowth`);
* every entry cell of a hand-over is word-safe, checked by brute force: for every
  cell of the old route within ε of it (exact triangle distances, shapely), the
  labels along the planned path change at most once going forward, never going back.
"""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon

import ltlsyn
from abstraction.certify.route_growth import RouteGrowth
from ltlsyn.pipeline import route_laws
from ltlsyn.planning import SegmentEnd
from tests.paths import REPO

#: end-to-end runs of shipped models (seconds each); they run in CI too
pytestmark = pytest.mark.slow

MODELS = ["reach_avoid_affine", "paper_example2", "patrol_rooms"]


@pytest.fixture(scope="module", params=MODELS)
def cut(request):
    problem = ltlsyn.load_problem(REPO / "models" / f"{request.param}.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    return problem, route_laws(problem, a, plan)


def test_the_segments_cover_the_plan_in_order(cut):
    _, segmented = cut
    plan = segmented.plan
    for part, steps in (("prefix", plan.prefix), ("cycle", plan.cycle)):
        segs = segmented.prefix if part == "prefix" else segmented.cycle
        covered: list[int] = []
        for seg in segs:
            assert seg.in_cycle == (part == "cycle")
            cells = list(seg.cells)
            if seg.lead:  # its first cells are the previous segment's last
                assert covered[-seg.lead :] == cells[: seg.lead]
                cells = cells[seg.lead :]
            covered += cells
        assert covered == [s.cell for s in steps], part


def test_every_segment_says_why_it_ends_and_infeasible_ends_are(cut):
    problem, segmented = cut
    part = segmented.partition
    plan = segmented.plan
    for seg in segmented.segments:
        assert isinstance(seg.end, SegmentEnd)
        if seg.end is not SegmentEnd.INFEASIBLE:
            continue
        steps = plan.cycle if seg.in_cycle else plan.prefix
        nxt = seg.first_step + len(seg.steps)
        growth = RouteGrowth(part, problem.dyn)
        for c, j in zip(seg.cells, seg.exits, strict=True):
            assert growth.try_add(c, j)
        following = steps[nxt]
        exit_facet = (
            -1
            if following.is_stay
            else list(part.neighbours[following.cell]).index(following.next_cell)
        )
        assert not growth.try_add(following.cell, exit_facet), seg.index


def _distance(P, Q) -> float:
    from abstraction.geometry import simplex_distance

    if Polygon(P).intersects(Polygon(Q)):
        return 0.0
    return min(min(simplex_distance(Q, p) for p in P), min(simplex_distance(P, q) for q in Q))


def test_every_entry_cell_keeps_the_planned_word(cut):
    problem, segmented = cut
    part = segmented.partition
    corners = part.points[part.simplices]
    labels = part.labels
    for i, seg in enumerate(segmented.segments):
        handover = segmented.handover(i)
        if handover.after_stay:
            continue
        nxt = segmented.next_segment(i)
        shared = len(handover.shared)
        path = list(seg.route) + list(nxt.route[shared:])
        old = {c: k for k, c in enumerate(seg.route)}
        for cell, facet in seg.certificate.feeders:
            old.setdefault(cell, old.get(int(part.neighbours[cell, facet]), 0))
        new = {c: len(seg.route) - shared + k for k, c in enumerate(nxt.route)}
        for cell, facet in nxt.certificate.feeders:
            new[cell] = new[int(part.neighbours[cell, facet])]
        for entry in handover.entry:
            j = new[entry]
            for r, k in old.items():
                if _distance(corners[entry], corners[r]) > problem.eps:
                    continue
                lo, hi = min(j, k), max(j, k)
                changes = sum(
                    labels[a] != labels[b]
                    for a, b in zip(path[lo:hi], path[lo + 1 : hi + 1], strict=True)
                )
                assert changes <= (1 if j >= k else 0), (i, entry, r, changes)


def test_the_laws_cover_their_routes_and_the_time_bounds_are_finite(cut):
    _, segmented = cut
    for seg in segmented.segments:
        cert = seg.certificate
        assert cert.cells == seg.route
        finite = cert.time_bounds[np.isfinite(cert.time_bounds)]
        assert (finite > 0).all()
        assert np.isfinite(cert.time_bound)
        if seg.stays:
            assert cert.exits[-1] == -1
