"""The controller bundle: ``controller.json`` read into validated, frozen data.

``ltlsyn solve`` writes ``controller.json`` (schema ``ltlsyn-controller``, version
1, documented in docs/controller.md) next to ``plan.json``.  It holds everything
the synthesized controller executes and everything its certificate rests on: the
mesh cells the controller uses, the route law of each plan segment (inputs at the
mesh vertices), its exit facets and time bounds, the hand-overs, the trigger and
its constants, the robust labels and the regions they stand for, the automaton
(HOA) and the automaton states along the lasso, and hashes of the model and the
formula.  :func:`load_bundle` reads and checks it; :class:`ControllerBundle` is
what the runtime (:mod:`ltlsyn.runtime.controller`) and the certificate check
(:mod:`ltlsyn.certificate`) read.

Examples
--------
>>> read_bundle({"format": "plan"})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ltlsyn.exceptions.BundleError: controller.json: format is 'plan', expected ...
"""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from ltlsyn.exceptions import BundleError

__all__ = [
    "FORMAT",
    "VERSION",
    "DynamicsKind",
    "RuntimeTrigger",
    "DynamicsData",
    "CellData",
    "HandoverData",
    "SegmentData",
    "StepData",
    "ControllerBundle",
    "load_bundle",
    "read_bundle",
]

FORMAT = "ltlsyn-controller"
VERSION = 1


class DynamicsKind(enum.StrEnum):
    """The plants a bundle can describe."""

    AFFINE = "affine"  # ẋ = A x + B u + c (the single integrator is one)
    UNICYCLE = "unicycle"  # (ẋ, ẏ, θ̇) = (v cos θ, v sin θ, ω), steered by its look-ahead point


class RuntimeTrigger(enum.StrEnum):
    """The event generators the runtime executes."""

    DELTA = "delta"
    DYNAMIC_DELTA = "dynamic_delta"
    PERIODIC = "periodic"


class _Reader:
    """Typed access to one JSON object, with messages naming the path."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, Mapping):
            raise BundleError(f"controller.json: {where} must be an object")
        self.data, self.where = data, where

    def _get(self, key: str) -> Any:
        if key not in self.data:
            raise BundleError(
                f"controller.json: {self.where}.{key} is missing; re-export it with ltlsyn solve"
            )
        return self.data[key]

    def sub(self, key: str) -> _Reader:
        return _Reader(self._get(key), f"{self.where}.{key}")

    def items(self, key: str) -> list[_Reader]:
        value = self._get(key)
        if not isinstance(value, list):
            raise BundleError(f"controller.json: {self.where}.{key} must be a list")
        return [_Reader(v, f"{self.where}.{key}[{i}]") for i, v in enumerate(value)]

    def text(self, key: str) -> str:
        value = self._get(key)
        if not isinstance(value, str):
            raise BundleError(f"controller.json: {self.where}.{key} must be a string")
        return value

    def number(self, key: str, *, allow_inf: bool = False) -> float:
        value = self._get(key)
        if value is None and allow_inf:
            return math.inf
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise BundleError(f"controller.json: {self.where}.{key} = {value!r} must be a number")
        return float(value)

    def integer(self, key: str) -> int:
        value = self._get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise BundleError(f"controller.json: {self.where}.{key} = {value!r} must be an integer")
        return value

    def flag(self, key: str) -> bool:
        value = self._get(key)
        if not isinstance(value, bool):
            raise BundleError(f"controller.json: {self.where}.{key} must be true or false")
        return value

    def array(
        self, key: str, ndim: int, *, dtype: Any = float, allow_inf: bool = False
    ) -> np.ndarray:
        value = self._get(key)
        try:
            if allow_inf:
                value = _nulls_to_inf(value)
            arr = np.array(value, dtype=dtype)
        except (TypeError, ValueError):
            raise BundleError(
                f"controller.json: {self.where}.{key} must be a rectangular array of numbers"
            ) from None
        if arr.ndim != ndim and not (arr.size == 0 and ndim >= 1):
            raise BundleError(
                f"controller.json: {self.where}.{key} has {arr.ndim} dimensions, expected {ndim}"
            )
        if arr.size and dtype is float and not (allow_inf or np.isfinite(arr).all()):
            raise BundleError(f"controller.json: {self.where}.{key} holds a non-finite number")
        arr.flags.writeable = False
        return arr

    def ints(self, key: str) -> tuple[int, ...]:
        return tuple(int(v) for v in self.array(key, 1, dtype=np.int64))

    def strings(self, key: str) -> tuple[str, ...]:
        value = self._get(key)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise BundleError(f"controller.json: {self.where}.{key} must be a list of strings")
        return tuple(value)

    def optional(self, key: str) -> Any:
        return self.data.get(key)


def _nulls_to_inf(value: Any) -> Any:
    if value is None:
        return math.inf
    if isinstance(value, list):
        return [_nulls_to_inf(v) for v in value]
    return value


@dataclass(frozen=True, kw_only=True)
class DynamicsData:
    """The plant: ``ẋ = A x + B u + c``, or the unicycle with its look-ahead offset."""

    kind: DynamicsKind
    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    lookahead: float
    v_max: float
    omega_max: float

    @property
    def n(self) -> int:
        """State dimension."""
        return 3 if self.kind is DynamicsKind.UNICYCLE else int(self.A.shape[0])

    @property
    def m(self) -> int:
        """Input dimension."""
        return 2 if self.kind is DynamicsKind.UNICYCLE else int(self.B.shape[1])


@dataclass(frozen=True, kw_only=True)
class CellData:
    """One mesh cell the controller uses: its id, vertex indices into ``points``, labels."""

    id: int
    vertices: tuple[int, ...]
    labels: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class HandoverData:
    """Where a segment hands over to the next (:class:`~ltlsyn.planning.segments.Handover`).

    ``facet`` is the local index, in the last route cell, of the facet toward
    ``target``; ``normal · y = offset`` its plane (outward unit normal).
    """

    shared: tuple[int, ...]
    entry: tuple[int, ...]
    target: int
    after_stay: bool
    facet: int
    normal: np.ndarray
    offset: float


@dataclass(frozen=True, kw_only=True)
class SegmentData:
    """One plan segment and its route law (:class:`~ltlsyn.planning.segments.Segment`)."""

    index: int
    in_cycle: bool
    first_step: int
    cells: tuple[int, ...]
    exits: tuple[int, ...]
    overlap: tuple[int, ...]
    overlap_exits: tuple[int, ...]
    lead: int
    end: str
    feeders: tuple[tuple[int, int], ...]
    feeder_entries: tuple[int, ...]
    feeder_time_bounds: np.ndarray
    time_bounds: np.ndarray
    exit_speeds: np.ndarray
    region: tuple[int, ...]
    local_log_norms: np.ndarray
    law_points: tuple[int, ...]
    law_inputs: np.ndarray
    handover: HandoverData

    @property
    def route(self) -> tuple[int, ...]:
        """The cells its law certifies, in order: ``cells + overlap``."""
        return self.cells + self.overlap

    @property
    def stays(self) -> bool:
        """Whether the segment ends by staying in its last cell."""
        return self.end == "stay"


@dataclass(frozen=True, kw_only=True)
class StepData:
    """One plan step: cell → next cell through ``exit`` (``-1``: a stay), automaton states."""

    cell: int
    next_cell: int
    exit: int
    aut_state: int
    next_aut_state: int


@dataclass(frozen=True, kw_only=True, eq=False)
class ControllerBundle:
    """Everything in ``controller.json`` (see the module docstring and docs/controller.md)."""

    raw: Mapping[str, Any]
    dynamics: DynamicsData
    coordinates: str
    eps: float
    safety: float
    label_margin: float
    points: np.ndarray
    cells: tuple[CellData, ...]
    segments: tuple[SegmentData, ...]
    prefix_segments: tuple[int, ...]
    cycle_segments: tuple[int, ...]
    trigger: RuntimeTrigger
    gain: float
    period: float | None
    stay_time: float
    x0: np.ndarray
    laps: int
    start_cell: int
    start_aut_state: int
    prefix: tuple[StepData, ...]
    cycle: tuple[StepData, ...]

    @property
    def tube_radius(self) -> float:
        """``ε' = (1 − safety) ε``: the tube the triggers keep."""
        return (1.0 - self.safety) * self.eps

    def cell_index(self) -> dict[int, int]:
        """Cell id → position in :attr:`cells` (computed once)."""
        return self._positions

    @cached_property
    def _positions(self) -> dict[int, int]:
        return {c.id: i for i, c in enumerate(self.cells)}

    def corners(self, ids: Any) -> np.ndarray:
        """Vertices ``(k, n+1, n)`` of the cells with ids ``ids``."""
        index = self._positions
        return np.stack(
            [self.points[list(self.cells[index[int(c)]].vertices)] for c in np.atleast_1d(ids)]
        )


def _dynamics(r: _Reader) -> DynamicsData:
    try:
        kind = DynamicsKind(r.text("kind"))
    except ValueError:
        raise BundleError(
            f"controller.json: dynamics.kind = {r.text('kind')!r} is not one of "
            f"{[k.value for k in DynamicsKind]}"
        ) from None
    if kind is DynamicsKind.UNICYCLE:
        empty = np.zeros((0, 0))
        return DynamicsData(
            kind=kind,
            A=empty,
            B=empty,
            c=np.zeros(0),
            lookahead=r.number("lookahead"),
            v_max=r.number("v_max"),
            omega_max=r.number("omega_max"),
        )
    A, B, c = r.array("A", 2), r.array("B", 2), r.array("c", 1)
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or c.shape != (n,):
        raise BundleError(
            f"controller.json: dynamics A {A.shape}, B {B.shape}, c {c.shape} do not fit together"
        )
    return DynamicsData(kind=kind, A=A, B=B, c=c, lookahead=0.0, v_max=0.0, omega_max=0.0)


def _segment(r: _Reader, known: set[int]) -> SegmentData:
    h = r.sub("handover")
    handover = HandoverData(
        shared=h.ints("shared"),
        entry=h.ints("entry"),
        target=h.integer("target"),
        after_stay=h.flag("after_stay"),
        facet=h.integer("facet"),
        normal=h.array("normal", 1),
        offset=h.number("offset"),
    )
    feeders = r.array("feeders", 2, dtype=np.int64)
    seg = SegmentData(
        index=r.integer("index"),
        in_cycle=r.text("part") == "cycle",
        first_step=r.integer("first_step"),
        cells=r.ints("cells"),
        exits=r.ints("exits"),
        overlap=r.ints("overlap"),
        overlap_exits=r.ints("overlap_exits"),
        lead=r.integer("lead"),
        end=r.text("end"),
        feeders=tuple((int(a), int(b)) for a, b in feeders.reshape(-1, 2)),
        feeder_entries=r.ints("feeder_entries"),
        feeder_time_bounds=r.array("feeder_time_bounds", 1),
        time_bounds=r.array("time_bounds", 1, allow_inf=True),
        exit_speeds=r.array("exit_speeds", 1, allow_inf=True),
        region=r.ints("region"),
        local_log_norms=r.array("local_log_norms", 1),
        law_points=r.ints("law_points"),
        law_inputs=r.array("law_inputs", 2),
        handover=handover,
    )
    where = r.where
    if len(seg.exits) != len(seg.cells) or len(seg.overlap_exits) != len(seg.overlap):
        raise BundleError(f"controller.json: {where}: one exit per cell and per overlap cell")
    if len(seg.time_bounds) != len(seg.route) or len(seg.exit_speeds) != len(seg.route):
        raise BundleError(f"controller.json: {where}: one time bound and exit speed per route cell")
    if len(seg.local_log_norms) != len(seg.region):
        raise BundleError(f"controller.json: {where}: one local log-norm per region cell")
    if len(seg.law_points) != len(seg.law_inputs):
        raise BundleError(f"controller.json: {where}: one input row per law point")
    missing = sorted({*seg.region, *seg.route, handover.target, *handover.entry} - known)
    if missing:
        raise BundleError(f"controller.json: {where} names cells {missing[:5]} not in cells")
    return seg


def _step(r: _Reader) -> StepData:
    return StepData(
        cell=r.integer("cell"),
        next_cell=r.integer("next_cell"),
        exit=r.integer("exit"),
        aut_state=r.integer("aut_state"),
        next_aut_state=r.integer("next_aut_state"),
    )


def read_bundle(data: Any) -> ControllerBundle:
    """Validate a parsed ``controller.json`` (see :func:`load_bundle`)."""
    r = _Reader(data, "bundle")
    fmt = data.get("format") if isinstance(data, Mapping) else None
    if fmt != FORMAT:
        raise BundleError(
            f"controller.json: format is {fmt!r}, expected {FORMAT!r}; give the "
            "controller.json that ltlsyn solve wrote"
        )
    version = r.integer("version")
    if version != VERSION:
        raise BundleError(
            f"controller.json: schema version {version}; this ltlsyn reads version {VERSION}"
        )
    dyn = _dynamics(r.sub("dynamics"))
    points = r.array("points", 2)
    cells = tuple(
        CellData(id=c.integer("id"), vertices=c.ints("vertices"), labels=c.strings("labels"))
        for c in r.items("cells")
    )
    n_tube = 2 if dyn.kind is DynamicsKind.UNICYCLE else dyn.n
    if points.shape[1:] != (n_tube,):
        raise BundleError(f"controller.json: points must have {n_tube} coordinates each")
    for i, c in enumerate(cells):
        if len(c.vertices) != n_tube + 1 or not all(0 <= v < len(points) for v in c.vertices):
            raise BundleError(
                f"controller.json: cells[{i}] (id {c.id}) needs {n_tube + 1} vertex indices "
                "into points"
            )
    known = {c.id for c in cells}
    segments = tuple(_segment(s, known) for s in r.items("segments"))
    for i, s in enumerate(segments):
        if s.index != i:
            raise BundleError(f"controller.json: segments[{i}].index is {s.index}, expected {i}")
    trig = r.sub("trigger")
    try:
        kind = RuntimeTrigger(trig.text("kind"))
    except ValueError:
        raise BundleError(
            f"controller.json: trigger.kind = {trig.text('kind')!r}; the runtime executes "
            f"{[k.value for k in RuntimeTrigger]}"
        ) from None
    period = trig.optional("period")
    plan = r.sub("plan")
    order = r.sub("order")
    bundle = ControllerBundle(
        raw=data,
        dynamics=dyn,
        coordinates=r.text("tube_coordinates"),
        eps=r.number("epsilon"),
        safety=trig.number("safety"),
        label_margin=r.number("label_margin"),
        points=points,
        cells=cells,
        segments=segments,
        prefix_segments=order.ints("prefix"),
        cycle_segments=order.ints("cycle"),
        trigger=kind,
        gain=trig.number("gain"),
        period=float(period) if period is not None else None,
        stay_time=r.number("stay_time"),
        x0=r.array("x0", 1),
        laps=r.integer("laps"),
        start_cell=plan.integer("start_cell"),
        start_aut_state=plan.integer("start_aut_state"),
        prefix=tuple(_step(s) for s in plan.items("prefix")),
        cycle=tuple(_step(s) for s in plan.items("cycle")),
    )
    if bundle.x0.shape != (dyn.n,):
        raise BundleError(f"controller.json: x0 must have {dyn.n} components")
    if kind is RuntimeTrigger.PERIODIC and not (bundle.period and bundle.period > 0):
        raise BundleError("controller.json: a periodic trigger needs trigger.period > 0")
    if not bundle.prefix_segments + bundle.cycle_segments:
        raise BundleError("controller.json: order lists no segment to execute")
    return bundle


def load_bundle(path: str | Path) -> ControllerBundle:
    """Read and validate ``controller.json``.

    Raises
    ------
    BundleError
        The file is missing, not JSON, of another format or version, or a field is
        missing or malformed (the message names it).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise BundleError(f"{p}: cannot read it ({exc.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise BundleError(f"{p}: not JSON (line {exc.lineno}: {exc.msg})") from None
    return read_bundle(data)
