"""Reading a model file's option tables into the specs of :mod:`ltlsyn.options`.

``[abstraction]``, ``[trigger]``, ``[simulation]`` (with ``[simulation.delay]``),
``[planner]`` and ``[limits]`` are all optional; :func:`option_sections` reads
those present, with the same messages as every other key (file, dotted key, fix).

Examples
--------
>>> from ltlsyn.io.schema import Where
>>> option_sections({"trigger": {"kind": "kappa"}}, Where(None))["trigger"].kind
<TriggerKind.KAPPA: 'kappa'>
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ltlsyn.io import schema as S
from ltlsyn.options import (
    CONSTANT_CHOICES,
    DELAY_KINDS,
    LAW_KINDS,
    PLAN_COSTS,
    SEARCH_MODES,
    TRIGGER_KINDS,
    AbstractionSpec,
    ConstantsChoice,
    DelayKind,
    DelaySpec,
    LawKind,
    LimitsSpec,
    PlanCost,
    PlannerSpec,
    SearchMode,
    SimulationSpec,
    TriggerKind,
    TriggerSpec,
)

__all__ = ["option_sections"]


def _trigger(value: Any, where: S.Where) -> TriggerSpec:
    data = S.table(value, where)
    S.check_keys(data, where, optional=["kind", "constants", "period"])
    kind = TriggerKind(S.choice(data.get("kind", "delta"), where / "kind", TRIGGER_KINDS))
    constants: ConstantsChoice | tuple[float, float, float, float] = ConstantsChoice.AUTO
    if "constants" in data:
        raw = data["constants"]
        if isinstance(raw, str):
            constants = ConstantsChoice(S.choice(raw, where / "constants", CONSTANT_CHOICES))
        else:
            w = where / "constants"
            tab = S.table(raw, w)
            S.check_keys(tab, w, required=["c1", "c2", "c3", "c4"])
            constants = tuple(
                S.number(tab[k], w / k, positive=True) for k in ("c1", "c2", "c3", "c4")
            )  # type: ignore[assignment]
    period = None
    if "period" in data:
        period = S.number(data["period"], where / "period", positive=True)
    if kind is TriggerKind.PERIODIC and period is None:
        raise (where / "period").error("missing; periodic sampling needs a period in seconds")
    return TriggerSpec(kind=kind, constants=constants, period=period)


def _simulation(value: Any, where: S.Where) -> SimulationSpec:
    data = S.table(value, where)
    S.check_keys(
        data,
        where,
        optional=["horizon", "laps", "rtol", "atol", "zeno_floor", "output_step", "delay"],
    )
    delay = DelaySpec()
    if "delay" in data:
        w = where / "delay"
        d = S.table(data["delay"], w)
        S.check_keys(d, w, required=["kind"], optional=["value", "seed"])
        dkind = DelayKind(S.choice(d["kind"], w / "kind", DELAY_KINDS))
        dval = S.number(d.get("value", 0.0), w / "value", nonnegative=True)
        if dkind != "none" and dval <= 0:
            raise (w / "value").error(f"a {dkind} delay needs value > 0 (seconds)")
        delay = DelaySpec(
            kind=dkind, value=dval, seed=S.integer(d.get("seed", 0), w / "seed", minimum=0)
        )
    kw: dict[str, Any] = {"delay": delay}
    for key in ("horizon", "rtol", "atol", "zeno_floor", "output_step"):
        if key in data:
            kw[key] = S.number(data[key], where / key, positive=True)
    if "laps" in data:
        kw["laps"] = S.integer(data["laps"], where / "laps", minimum=1)
    return SimulationSpec(**kw)


def option_sections(data: Mapping[str, Any], where: S.Where) -> dict[str, Any]:
    """The option specs of the option tables present in ``data``, by table name."""
    out: dict[str, Any] = {}
    if "abstraction" in data:
        w = where / "abstraction"
        a = S.table(data["abstraction"], w)
        S.check_keys(a, w, optional=["max_cell_size", "ball_sides", "max_cells"])
        kw: dict[str, Any] = {}
        if "max_cell_size" in a:
            kw["max_cell_size"] = S.number(a["max_cell_size"], w / "max_cell_size", positive=True)
        if "ball_sides" in a:
            kw["ball_sides"] = S.integer(a["ball_sides"], w / "ball_sides", minimum=3)
        if "max_cells" in a:
            kw["max_cells"] = S.integer(a["max_cells"], w / "max_cells", minimum=1)
        out["abstraction"] = AbstractionSpec(**kw)
    if "trigger" in data:
        out["trigger"] = _trigger(data["trigger"], where / "trigger")
    if "simulation" in data:
        out["simulation"] = _simulation(data["simulation"], where / "simulation")
    if "planner" in data:
        w = where / "planner"
        p = S.table(data["planner"], w)
        S.check_keys(p, w, optional=["mode", "cost", "laws", "route_contraction"])
        out["planner"] = PlannerSpec(
            mode=SearchMode(S.choice(p.get("mode", "optimal"), w / "mode", SEARCH_MODES)),
            cost=PlanCost(S.choice(p.get("cost", "distance"), w / "cost", PLAN_COSTS)),
            laws=LawKind(S.choice(p.get("laws", "route"), w / "laws", LAW_KINDS)),
            route_contraction=S.number(
                p.get("route_contraction", 0.1), w / "route_contraction", nonnegative=True
            ),
        )
    if "limits" in data:
        w = where / "limits"
        lim = S.table(data["limits"], w)
        S.check_keys(lim, w, optional=["max_product_states", "time_limit"])
        kw = {}
        if "max_product_states" in lim:
            kw["max_product_states"] = S.integer(
                lim["max_product_states"], w / "max_product_states", minimum=1
            )
        if "time_limit" in lim:
            kw["time_limit"] = S.number(lim["time_limit"], w / "time_limit", positive=True)
        out["limits"] = LimitsSpec(**kw)
    return out
