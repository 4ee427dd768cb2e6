"""One reference per segment (docs/route_laws.md §5–6), checked on the shipped models.

* each executed segment's reference, re-simulated from its restart at rtol 1e-10
  under its route law, visits a contiguous run of the segment's planned cells, in
  order, from the cell the run says it started in (Claim 1);
* the references' label word over the whole run is the plan's, up to stuttering
  (Claim 5) — the property a hand-over that skipped a labelled cell broke;
* the tube holds, also when the whole run is re-simulated at rtol 1e-10.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ltlsyn.execution import HandoverKind, SimulationOptions
from ltlsyn.execution.routes import route_law
from ltlsyn.execution.tube import coordinates_for
from ltlsyn.options import TriggerKind
from tests.ltlsyn.execution.route_runs import model_segments, run_segments

#: end-to-end runs of shipped models (seconds each); they run in CI too
pytestmark = pytest.mark.slow

MODELS = ["reach_avoid_affine", "paper_example2"]


@pytest.fixture(scope="module", params=MODELS)
def routed(request):
    problem, cut = model_segments(request.param)
    design, run = run_segments(problem, cut, TriggerKind.DYNAMIC_DELTA)
    return request.param, problem, cut, design, run


def _cell_of(part, p):
    lam = part.barycentric(np.arange(part.n_cells), np.broadcast_to(p, (part.n_cells, p.size)))
    return int(np.argmax(lam.min(axis=1)))


def _cells_at(part, p):
    """Every cell whose closure holds ``p`` (a point on a facet lies in both cells)."""
    lam = part.barycentric(np.arange(part.n_cells), np.broadcast_to(p, (part.n_cells, p.size)))
    return set(np.flatnonzero(lam.min(axis=1) >= -1e-9).tolist())


def _reduce(seq):
    return [x for i, x in enumerate(seq) if i == 0 or x != seq[i - 1]]


def test_each_reference_visits_its_planned_cells_in_order(routed):
    name, problem, cut, _, run = routed
    dyn, part = problem.dyn, cut.partition
    cmap = coordinates_for(dyn).map
    for leg in run.legs:
        seg = cut.segments[leg.segment]
        law = route_law(seg.certificate, dyn)
        x0 = run.dense.reference([leg.start])[0]
        if leg.end - leg.start < 1e-9:
            continue
        sol = solve_ivp(
            lambda t, x, law=law: dyn.rhs(t, x, law(x)),
            (leg.start, leg.end),
            x0,
            rtol=1e-10,
            atol=1e-12,
            max_step=0.02,
            dense_output=True,
        )
        route = list(seg.route)
        target = seg.certificate.exits[-1]
        path = route + ([] if target < 0 else [int(part.neighbours[route[-1], target])])
        for feeder, entry in zip(
            [c for c, _ in seg.certificate.feeders], seg.certificate.feeder_entries, strict=True
        ):
            if feeder == leg.start_cell:  # a reference started in a feeder joins the route
                path = [feeder] + path[entry:]
        # walk along the planned path: the reference leaves each cell into the next one
        # (a short visit near a shared vertex is found by bisection on the dense output)
        k = path.index(leg.start_cell)
        t_prev = float(sol.t[0])
        for t in sol.t[1:]:
            while path[k] not in _cells_at(part, cmap(sol.sol(t))):
                lo, hi = t_prev, float(t)
                for _ in range(40):  # the first moment it is outside path[k]
                    mid = 0.5 * (lo + hi)
                    if path[k] in _cells_at(part, cmap(sol.sol(mid))):
                        lo = mid
                    else:
                        hi = mid
                after = _cells_at(part, cmap(sol.sol(hi)))
                assert k + 1 < len(path) and path[k + 1] in after, (name, leg.index, k, after)
                k += 1
                t_prev = hi
            t_prev = float(t)


def test_the_references_word_is_the_plans_up_to_stuttering(routed):
    name, problem, cut, _, run = routed
    part = cut.partition
    cmap = coordinates_for(problem.dyn).map
    labels = []
    for leg in run.legs:
        times = np.linspace(leg.start, leg.end, max(20, int(200 * (leg.end - leg.start))))
        refs = run.dense.reference(times[:-1] if len(times) > 1 else times)
        seg = cut.segments[leg.segment]
        planned_cells = set(seg.route) | {c for c, _ in seg.certificate.feeders}
        # the restart point is in the (closed) start cell, if only for an instant
        labels.append(part.labels[leg.start_cell])
        for x in refs[1:]:
            inside = _cells_at(part, cmap(x))
            on_route = inside & planned_cells  # a point on a facet lies in both cells
            cell = min(on_route) if on_route else _cell_of(part, cmap(x))
            labels.append(part.labels[cell])
    plan = cut.plan
    steps = list(plan.prefix) + list(plan.cycle) * problem.simulation.laps
    planned = _reduce([part.labels[s.cell] for s in steps])
    observed = _reduce(labels)
    # the run ends somewhere in the last planned cell's stretch: compare what it covered
    assert observed == planned[: len(observed)], name
    assert len(observed) >= len(planned) - 1, name


def test_the_tube_holds_and_holds_again_at_tight_tolerance(routed):
    name, problem, cut, design, run = routed
    assert run.tube_error <= problem.eps
    _, tight = run_segments(
        problem,
        cut,
        design.kind,
        SimulationOptions(rtol=1e-10, atol=1e-12, zeno_floor=problem.simulation.zeno_floor),
    )
    assert tight.tube_error <= problem.eps, name
    assert abs(tight.n_samples - run.n_samples) <= max(3, 0.1 * run.n_samples), name


def test_segments_switch_laws_only_at_their_boundaries(routed):
    _, problem, cut, _, run = routed
    assert [leg.segment for leg in run.legs] == [
        s.index for s in cut.unroll(problem.simulation.laps)
    ]
    # one forced sample where each later segment starts, except a segment whose
    # hand-over is due the moment it starts (it applies no input: no sample)
    kinds = np.array(run.sample_kinds)
    switches = np.asarray(run.sample_times)[kinds == "switch"]
    starts = [leg.start for leg in run.legs[1:] if leg.end > leg.start]
    assert switches == pytest.approx(starts, abs=1e-12)
    assert all(isinstance(leg.handover, HandoverKind) for leg in run.legs)
    assert run.legs[-1].handover is HandoverKind.END


def test_the_reference_restarts_only_where_a_segment_starts(routed):
    _, _, _, _, run = routed
    t = np.asarray(run.times)
    ref = np.asarray(run.reference)
    jumps = np.linalg.norm(np.diff(ref, axis=0), axis=1)
    # a restart is a jump of the reference at one instant (two output rows, one time)
    restarts = t[1:][(np.diff(t) < 1e-12) & (jumps > 1e-9)]
    starts = np.array([leg.start for leg in run.legs[1:]])
    for r in restarts:
        assert np.min(np.abs(starts - r)) < 1e-9, r
    # each restart with an offset shows as a jump (the check above is not vacuous)
    moved = [leg.start for leg in run.legs[1:] if leg.restart_offset > 1e-6]
    assert len(restarts) >= len(moved) > 0 or not moved
