"""Plans: projection of lassos on cells and laws, unrolling, JSON round trip, validation."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import PlanError
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from ltlsyn.logic.spot.translation import translate
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.lasso import Lasso, find_lasso
from ltlsyn.planning.plans import Plan, Step, find_plan, plan_from_lasso
from ltlsyn.planning.unrealizable import Unrealizable
from tests.ltlsyn.planning.random_fts import fts_systems
from tests.reference.ltl import evaluate, formulas, to_spot

A = Guard(cubes=(Cube(pos=frozenset({"a"})),))
TRUE = Guard(cubes=(Cube(),))


def with_laws(fts: FTS) -> FTS:
    """The same FTS with a law object per transition that names its two cells."""
    laws = tuple(
        f"law {s}->{t}" for s, t in zip(fts.sources.tolist(), fts.targets.tolist(), strict=True)
    )
    return FTS(
        labels=fts.labels, sources=fts.sources, targets=fts.targets, laws=laws, centres=fts.centres
    )


@st.composite
def found_plans(draw: st.DrawFn) -> tuple[FTS, BuchiAutomaton, object, Lasso, Plan]:
    """A lasso on a random FTS (with laws, a stay in every cell) for a random formula."""
    base = draw(fts_systems())
    stays = [(c, c) for c in range(base.n_cells)]
    edges = list(zip(base.sources.tolist(), base.targets.tolist(), strict=True)) + stays
    fts = with_laws(FTS.from_edges(base.labels, edges, centres=base.centres))
    formula = draw(formulas())
    aut = translate(to_spot(formula))
    cell0 = draw(st.integers(0, fts.n_cells - 1))
    mode = draw(st.sampled_from(["fast", "optimal"]))
    lasso = find_lasso(build_product(fts, aut, cell0), mode=mode)
    assume(isinstance(lasso, Lasso))
    return fts, aut, formula, lasso, plan_from_lasso(lasso)


@st.composite
def random_plans(draw: st.DrawFn) -> Plan:
    """A chain of steps over random cells and states that closes into a cycle."""
    n_prefix, n_cycle = draw(st.integers(0, 4)), draw(st.integers(1, 4))
    points = draw(
        st.lists(
            st.tuples(st.integers(0, 9), st.integers(0, 3)),
            min_size=n_prefix + n_cycle,
            max_size=n_prefix + n_cycle,
        )
    )
    points.append(points[n_prefix])
    costs = st.one_of(st.floats(0, 1e6, allow_nan=False), st.integers(0, 10).map(float))
    steps = [
        Step(
            cell=a[0],
            next_cell=b[0],
            transition=draw(st.integers(0, 30)),
            aut_state=a[1],
            next_aut_state=b[1],
            cost=draw(costs),
        )
        for a, b in zip(points[:-1], points[1:], strict=True)
    ]
    return Plan(
        start_cell=points[0][0],
        start_aut_state=points[0][1],
        prefix=tuple(steps[:n_prefix]),
        cycle=tuple(steps[n_prefix:]),
        mode=draw(st.sampled_from(["fast", "optimal"])),
        formula=draw(st.text()),
    )


def hand_plan() -> Plan:
    go = Step(cell=0, next_cell=1, transition=0, aut_state=0, next_aut_state=1, cost=1.5)
    back = Step(cell=1, next_cell=2, transition=1, aut_state=1, next_aut_state=1, cost=2.0)
    loop = Step(cell=2, next_cell=1, transition=2, aut_state=1, next_aut_state=1, cost=0.5)
    return Plan(start_cell=0, start_aut_state=0, prefix=(go,), cycle=(back, loop))


@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(found_plans())
def test_plan_is_the_projection_of_its_lasso(case):
    fts, aut, formula, lasso, p = case
    prod = lasso.prod
    steps = p.prefix + p.cycle
    edges = lasso.prefix_edges.tolist() + lasso.cycle_edges.tolist()
    assert len(p.prefix) == len(lasso.prefix_edges) and len(p.cycle) == len(lasso.cycle_edges)
    for step, k in zip(steps, edges, strict=True):
        u, v = int(prod.sources[k]), int(prod.targets[k])
        assert (step.cell, step.aut_state) == (prod.cells[u], prod.aut_states[u])
        assert (step.next_cell, step.next_aut_state) == (prod.cells[v], prod.aut_states[v])
        assert fts.laws[step.transition] == f"law {step.cell}->{step.next_cell}"
        assert step.cost == lasso.edge_costs[k]
    assert p.cost == pytest.approx(lasso.cost, rel=1e-12, abs=1e-12)
    assert p.mode == lasso.mode and p.formula == aut.formula
    p.check(fts, aut)
    prefix = [fts.labels[c] for c in p.cells_prefix]
    cycle = [fts.labels[c] for c in p.cells_cycle]
    assert evaluate(formula, prefix, cycle)


@given(random_plans())
def test_json_round_trip_is_exact(p):
    text = p.to_json()
    back = Plan.from_json(text)
    assert back == p and back.cost == p.cost
    data = json.loads(text)
    assert data["cost"] == p.cost and len(data["cycle"]) == len(p.cycle)
    for part in ("prefix", "cycle"):
        assert data[f"{part}_cost"] == math.fsum(step["cost"] for step in data[part])


@given(st.integers(0, 6))
def test_unroll_repeats_the_cycle(k):
    p = hand_plan()
    steps = p.unroll(k)
    assert len(steps) == len(p.prefix) + k * len(p.cycle)
    assert steps[: len(p.prefix)] == p.prefix
    for a, b in zip(steps[:-1], steps[1:], strict=True):
        assert (a.next_cell, a.next_aut_state) == (b.cell, b.aut_state)
    for i in range(len(p.prefix), len(steps)):
        assert steps[i] == p.cycle[(i - len(p.prefix)) % len(p.cycle)]


def test_cells_and_costs_of_a_hand_made_plan():
    p = hand_plan()
    assert p.cells_prefix == (0,) and p.cells_cycle == (1, 2)
    assert (p.prefix_cost, p.cycle_cost, p.cost) == (1.5, 2.5, 4.0)
    assert not p.prefix[0].is_stay


def replace_step(p: Plan, where: str, i: int, **changes) -> dict:
    steps = list(getattr(p, where))
    steps[i] = dataclasses.replace(steps[i], **changes)
    return {
        "start_cell": p.start_cell,
        "start_aut_state": p.start_aut_state,
        "prefix": p.prefix,
        "cycle": p.cycle,
        where: tuple(steps),
    }


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"cycle": ()}, "the cycle is empty"),
        (("prefix", 0, {"cell": 5}), r"prefix step 0 starts at .* \(5, 0\) but the plan is at"),
        (("cycle", 1, {"next_cell": 0}), "the cycle ends at"),
        (("cycle", 0, {"aut_state": 2}), "cycle step 0 starts at"),
        ({"mode": "greedy"}, "mode 'greedy' is not one of"),
        ({"start_cell": -1}, "start_cell must be a non-negative integer"),
        ({"prefix": ("step",)}, "must hold Step objects"),
    ],
)
def test_malformed_plans_are_named(changes, match):
    p = hand_plan()
    if isinstance(changes, tuple):
        where, i, fields = changes
        kwargs = replace_step(p, where, i, **fields)
    else:
        kwargs = {
            "start_cell": 0,
            "start_aut_state": 0,
            "prefix": p.prefix,
            "cycle": p.cycle,
            **changes,
        }
    with pytest.raises(PlanError, match=match):
        Plan(**kwargs)


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"cost": -1.0}, "finite and >= 0"),
        ({"cost": float("nan")}, "finite and >= 0"),
        ({"cost": "1"}, "must be a number"),
        ({"cell": True}, "Step.cell must be a non-negative integer"),
        ({"transition": 1.0}, "Step.transition must be"),
    ],
)
def test_malformed_steps_are_named(fields, match):
    base = {
        "cell": 0,
        "next_cell": 1,
        "transition": 0,
        "aut_state": 0,
        "next_aut_state": 0,
        "cost": 1.0,
    }
    with pytest.raises(PlanError, match=match):
        Step(**{**base, **fields})
    with pytest.raises(PlanError, match="unroll: k must be"):
        hand_plan().unroll(-1)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: "not json", "not JSON text"),
        (lambda d: {**d, "format": "other"}, "not a plan"),
        (lambda d: {**d, "version": 9}, "version 9"),
        (lambda d: {k: v for k, v in d.items() if k != "cycle"}, r"missing key\(s\) \['cycle'\]"),
        (lambda d: {**d, "prefix": {}}, "'prefix' must be a list"),
        (lambda d: {**d, "cycle": [{**d["cycle"][0], "extra": 1}]}, r"cycle\[0\] must be"),
        (lambda d: {**d, "cycle": [{**d["cycle"][0], "cost": -2}]}, r"cycle\[0\]: Step.cost"),
    ],
)
def test_malformed_json_is_named(edit, match):
    data = json.loads(hand_plan().to_json())
    edited = edit(data)
    text = edited if isinstance(edited, str) else json.dumps(edited)
    with pytest.raises(PlanError, match=match):
        Plan.from_json(text)


def corridor() -> tuple[FTS, BuchiAutomaton]:
    """Cells 0 -> 1 -> 2 <-> 1, only 2 labelled a; GF a."""
    fts = FTS.from_edges([set(), set(), {"a"}], [(0, 1), (1, 2), (2, 1)])
    return fts, translate("G F a")


def test_check_rejects_a_plan_that_does_not_fit_the_problem():
    fts, aut = corridor()
    p = find_plan(fts, aut, 0)
    p.check(fts, aut)
    other_fts = FTS.from_edges([set(), set(), {"a"}], [(0, 1), (2, 1), (1, 2)])
    with pytest.raises(PlanError, match="names FTS transition"):
        p.check(other_fts, aut)
    unlabelled = FTS.from_edges([set(), set(), set()], [(0, 1), (1, 2), (2, 1)])
    with pytest.raises(PlanError, match="the automaton cannot go|does not follow|accepting"):
        p.check(unlabelled, aut)
    start = Plan(
        **{
            **replace_step(p, "cycle", 0),
            "start_aut_state": 7,
            "prefix": (dataclasses.replace(p.prefix[0], aut_state=7),) + p.prefix[1:],
        }
    )
    with pytest.raises(PlanError, match="does not follow from the initial state"):
        start.check(fts, aut)
    with pytest.raises(PlanError, match="start cell 0 is not a cell of the FTS"):
        p.check(FTS(labels=(), sources=[], targets=[]), aut)


def test_plan_runs_the_pipeline_in_both_modes():
    fts, aut = corridor()
    for mode in ("fast", "optimal"):
        p = find_plan(fts, aut, 0, mode=mode, cost="steps")
        assert p.cells_prefix == (0, 1) and set(p.cells_cycle) == {1, 2}
        assert p.cost == 4.0 and p.mode == mode
    none = find_plan(fts, translate("G a"), 0)
    assert isinstance(none, Unrealizable)
