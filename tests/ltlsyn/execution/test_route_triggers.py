"""The triggers of a route segment (docs/route_laws.md §5, §7).

Unit checks of the formulas (budget, thresholds, the oracle's line), the refusals,
and on a whole run the two facts the proofs rest on: the generator's bound ``η``
really bounds the error (Claim 3: ``‖e(t)‖ ≤ η(t)`` on the dense output) and the
dynamic trigger keeps ``η`` (or its budget) below ε' (Claims 7a, 7b).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ltlsyn
from ltlsyn.exceptions import ModelError, SimulationError, TriggerError
from ltlsyn.execution import (
    DeltaTrigger,
    DynamicDeltaTrigger,
    OracleTrigger,
    RemainingTime,
    SegmentBounds,
    TriggerDesign,
    route_trigger,
)
from ltlsyn.execution.route_triggers import SAFETY
from ltlsyn.execution.tube import coordinates_for
from ltlsyn.options import TriggerKind
from tests.ltlsyn.execution.route_runs import model_segments, run_segments
from tests.paths import REPO


def _bounds(**kw):
    base = dict(eps=0.1, restart_offset=0.02, time_bound=4.0, amplification=1.0, log_norm=0.0)
    base.update(kw)
    return SegmentBounds(start=0.0, **base)


@pytest.mark.parametrize(("offset", "amplification"), [(0.0, 1.0), (0.02, 1.0), (0.01, 1.4)])
def test_the_budget_is_what_the_bound_leaves(offset, amplification):
    b = _bounds(restart_offset=offset, amplification=amplification)
    assert b.budget == pytest.approx((1 - SAFETY) * 0.1 / amplification - offset)
    # spending exactly the budget brings R (η₀ + ∫‖δ‖) to ε'
    assert amplification * (offset + b.budget) == pytest.approx((1 - SAFETY) * 0.1)


def test_a_contracting_segment_gets_the_invariance_rule():
    b = _bounds(log_norm=-0.5)
    trig = DynamicDeltaTrigger(bounds=b, n=2, gain=2.0)
    assert trig.contracting
    g = trig.event_function(_Zero(), _ZeroLaw(), 0.0, np.zeros(2))
    top = (1 - SAFETY) * 0.1
    # δ = 0 here, so g is the threshold itself: λ ε' + κ (ε' − η)
    for eta in (0.0, 0.5 * top, top):
        z = np.r_[np.zeros(4), eta, 0.0]
        assert g(0.1, z) == pytest.approx(0.5 * top + 2.0 * (top - eta))
    # at η = ε' the bound cannot grow: η̇ ≤ −λ ε' + θ = 0
    z = np.r_[np.zeros(4), top, 0.0]
    assert -0.5 * top + g(0.1, z) == pytest.approx(0.0, abs=1e-15)


def test_a_neutral_segment_spreads_its_budget_over_the_time_bound():
    b = _bounds(log_norm=0.0, restart_offset=0.0)
    trig = DynamicDeltaTrigger(bounds=b, n=2, gain=1.0)
    assert not trig.contracting
    g = trig.event_function(_Zero(), _ZeroLaw(), 0.0, np.zeros(2))
    nu = b.budget / (2 * b.time_bound)
    # at the start W = B − ν T = B/2, so θ = ν + κ B/2
    assert g(0.0, np.r_[np.zeros(4), 0.0, 0.0]) == pytest.approx(nu + b.budget / 2)
    # at the time bound with the whole budget used, θ = ν: still positive (no Zeno)
    assert g(b.time_bound, np.r_[np.zeros(4), b.budget, b.budget]) == pytest.approx(nu)


def test_the_static_trigger_gets_budget_over_time_or_the_contraction_rate():
    design = TriggerDesign(kind=TriggerKind.DELTA, eps=0.1, constants="unit")
    neutral = route_trigger(design, _bounds(restart_offset=0.0), _Zero(), _ZeroLaw(), None)
    assert isinstance(neutral, DeltaTrigger)
    assert neutral.threshold == pytest.approx((1 - SAFETY) * 0.1 / 4.0)
    fast = route_trigger(
        design, _bounds(restart_offset=0.0, log_norm=-1.0), _Zero(), _ZeroLaw(), None
    )
    assert fast.threshold == pytest.approx(1.0 * (1 - SAFETY) * 0.1)


def test_a_segment_without_budget_is_refused_with_the_reason():
    design = TriggerDesign(kind=TriggerKind.DYNAMIC_DELTA, eps=0.1, constants="unit")
    with pytest.raises(SimulationError, match="cannot keep the tube"):
        route_trigger(design, _bounds(restart_offset=0.2), _Zero(), _ZeroLaw(), None)


def test_the_oracle_line_rises_from_half_the_tube_to_the_tube():
    b = _bounds(restart_offset=0.0)
    oracle = OracleTrigger(bounds=b, n=2)
    top = (1 - SAFETY) * 0.1
    assert oracle.level(0.0) == pytest.approx(top / 2)
    assert oracle.level(b.time_bound) == pytest.approx(top)
    assert oracle.level(10 * b.time_bound) == pytest.approx(top)
    assert oracle.slope == pytest.approx(top / 2 / b.time_bound)


def test_route_triggers_are_refused_for_one_law_and_for_a_given_feedback():
    design = TriggerDesign(kind=TriggerKind.DYNAMIC_DELTA, eps=0.1, constants="unit")
    with pytest.raises(TriggerError, match="runs on route segments"):
        design.for_law(_Zero(), _ZeroLaw(), 0.0, np.zeros(2))
    problem = ltlsyn.load_problem(REPO / "models" / "paper_example1.toml")
    with pytest.raises(ModelError, match="trigger.kind"):
        dataclasses.replace(problem, trigger=dataclasses.replace(problem.trigger, kind="oracle"))


@pytest.fixture(scope="module")
def affine_run():
    problem, cut = model_segments("reach_avoid_affine")
    _, run = run_segments(problem, cut, TriggerKind.DYNAMIC_DELTA)
    return problem, cut, run


def _augmented(run, t):
    """The simulator's whole state ``(x, x_e, η, I)`` at ``t`` (right-continuous)."""
    for t0, t1, sol in reversed(run.dense.segments):
        if t0 <= t <= t1:
            return np.asarray(sol(t))
    raise AssertionError(f"t = {t} outside the run")


@pytest.fixture(scope="module")
def patrol_run():
    problem, cut = model_segments("patrol_rooms")
    _, run = run_segments(problem, cut, TriggerKind.DYNAMIC_DELTA)
    return problem, cut, run


@pytest.mark.parametrize("which", ["affine_run", "patrol_run"])
def test_the_generators_bound_bounds_the_error_and_stays_below_the_tube(which, request):
    """Contracting laws (reach_avoid_affine) and neutral ones with the budget rule and
    the route's progress (patrol_rooms)."""
    problem, cut, run = request.getfixturevalue(which)
    n = problem.dyn.n
    cmap = coordinates_for(problem.dyn).map
    top = (1 - SAFETY) * problem.eps
    checked = 0
    for leg in run.legs:
        for t in np.linspace(leg.start, leg.end, 60)[1:-1]:
            z = _augmented(run, t)
            e = float(np.linalg.norm(cmap(z[:n]) - cmap(z[n : 2 * n])))
            eta = float(z[2 * n])
            assert e <= eta + 1e-6, (leg.index, t, e, eta)  # Claim 3
            assert eta <= top + 1e-6, (leg.index, t, eta)  # Claims 7a/7b (R = 1 here)
            checked += 1
    assert checked > 100
    assert run.tube_error <= problem.eps


@settings(max_examples=200)
@given(
    st.dictionaries(st.integers(0, 5), st.floats(0.0, 10.0), max_size=6),
    st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 7)), min_size=1, max_size=12),
    st.floats(0.1, 10.0),
)
def test_the_remaining_time_never_rises(table, steps, total):
    """``R_k ≤ R_{k−1} − (t_k − t_{k−1})`` and ``R_k ≤ table[c_k]``: what Claim 7b needs."""
    cells = iter([])
    remaining = RemainingTime(table=table, locate=lambda x: next(cells), start=0.0, total=total)
    t, last_t, last = 0.0, 0.0, total
    for gap, cell in steps:
        t += gap
        cells = iter([cell])
        bound = remaining.at_sample(t, np.zeros(2))
        assert bound <= last - (t - last_t) + 1e-12
        assert bound <= table.get(cell, math.inf)
        last_t, last = t, bound


def test_the_remaining_table_covers_every_route_cell_within_the_radius(patrol_run):
    """Brute force: a route cell with a point within ε' of a region cell counts for it."""
    from abstraction.geometry.polytopes import simplex_distance
    from ltlsyn.runtime.geometry import remaining_table

    problem, cut, _ = patrol_run
    part = cut.partition
    radius = (1 - SAFETY) * problem.eps
    rng = np.random.default_rng(7)
    checked = 0
    for seg in cut.segments[:8]:
        cert = seg.certificate
        route = list(seg.route)
        times = np.where(np.isfinite(cert.time_bounds), cert.time_bounds, 0.0)
        table = remaining_table(
            lambda ids: part.points[part.simplices[ids]], route, times, cert.region, radius
        )
        left = np.cumsum(times[::-1])[::-1]
        for c in cert.region:
            Vc = part.points[part.simplices[c]]
            for k, r in enumerate(route):
                Vr = part.points[part.simplices[r]]
                pts = np.vstack([Vr, rng.dirichlet(np.ones(len(Vr)), 20) @ Vr])
                if min(simplex_distance(Vc, p) for p in pts) <= radius:
                    assert table[int(c)] >= left[k] - 1e-12, (seg.index, c, r)
                    checked += 1
    assert checked > 100


def test_the_oracle_hands_over_when_its_reference_crosses(affine_run):
    problem, cut, _ = affine_run
    _, run = run_segments(problem, cut, TriggerKind.ORACLE)
    kinds = {str(leg.handover) for leg in run.legs[:-1]}
    assert kinds <= {"reference", "stay"}
    assert math.isfinite(run.tube_error)


class _Zero:
    """A 2-D system with no input effect: δ = 0 whatever the law."""

    n = 2
    m = 2
    time_invariant = True

    def f(self, t, x):
        return np.zeros((2, 2))

    def rhs(self, t, x, u):
        return np.zeros(2)


class _ZeroLaw:
    n = 2
    m = 2

    def __call__(self, x):
        return np.zeros(2)
