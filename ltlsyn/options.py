"""The options of a problem's later stages, and the names every option may take.

The spec dataclasses (:class:`AbstractionSpec`, :class:`TriggerSpec`,
:class:`SimulationSpec`, :class:`PlannerSpec`, :class:`LimitsSpec`) are what a
:class:`~ltlsyn.problem.Problem` carries; model files fill them
(:mod:`ltlsyn.io.model`), and so can a user building a problem in Python.  Each
kind of option is a string enum (:class:`TriggerKind`, :class:`ConstantsChoice`,
:class:`DelayKind`, :class:`SearchMode`, :class:`PlanCost`,
:class:`DynamicsKind`), and the tuples of their values (:data:`TRIGGER_KINDS`, …)
are the one list the model schema checks against and the code compares with.
A member equals its string, so ``TriggerKind.DELTA == "delta"``.

Examples
--------
>>> TriggerSpec().kind == "delta", TriggerSpec(kind="kappa").kind is TriggerKind.KAPPA
(True, True)
>>> PLAN_COSTS
('distance', 'steps', 'samples')
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import TypeVar

from ltlsyn.exceptions import ModelError

__all__ = [
    "DynamicsKind",
    "TriggerKind",
    "ConstantsChoice",
    "DelayKind",
    "SearchMode",
    "PlanCost",
    "LawKind",
    "DYNAMICS_KINDS",
    "TRIGGER_KINDS",
    "CONSTANT_CHOICES",
    "DELAY_KINDS",
    "SEARCH_MODES",
    "PLAN_COSTS",
    "LAW_KINDS",
    "ROUTE_TRIGGERS",
    "TriggerSpec",
    "DelaySpec",
    "SimulationSpec",
    "AbstractionSpec",
    "PlannerSpec",
    "LimitsSpec",
]


class DynamicsKind(enum.StrEnum):
    """The dynamics a model file can name (``[dynamics] kind``)."""

    SINGLE_INTEGRATOR = "single_integrator"
    AFFINE = "affine"
    UNICYCLE = "unicycle"
    INPUT_AFFINE = "input_affine"


class TriggerKind(enum.StrEnum):
    """The event triggers of Section IV, their dynamic variant, the oracle, periodic sampling.

    ``DYNAMIC_DELTA`` integrates the bound of Proposition "pr:e" and lets ``‖δ‖``
    grow while the bound is far below ε; ``ORACLE`` simulates the reference and
    samples when the error itself nears ε (a lower bound for benchmarks, no
    guarantee under model error).
    """

    DELTA = "delta"
    DYNAMIC_DELTA = "dynamic_delta"
    STATE_DIFFERENCE = "state_difference"
    KAPPA = "kappa"
    ORACLE = "oracle"
    PERIODIC = "periodic"


class ConstantsChoice(enum.StrEnum):
    """Where a trigger's constants c1 … c4 come from (:class:`~ltlsyn.execution.TriggerDesign`)."""

    AUTO = "auto"
    LYAPUNOV = "lyapunov"
    HORIZON = "horizon"
    UNIT = "unit"
    ESTIMATED = "estimated"


class DelayKind(enum.StrEnum):
    """Transmission delays of the samples."""

    NONE = "none"
    CONSTANT = "constant"
    RANDOM = "random"


class SearchMode(enum.StrEnum):
    """How the lasso search picks a lasso (:func:`ltlsyn.planning.find_lasso`)."""

    FAST = "fast"
    OPTIMAL = "optimal"


class PlanCost(enum.StrEnum):
    """What a plan's transitions cost (:func:`ltlsyn.planning.transition_costs`).

    ``SAMPLES``: each transition's predicted samples
    (:func:`ltlsyn.planning.sample_cost.predicted_samples`), computed by the
    planning stage from the dynamics, ε and the route laws' contraction.
    """

    DISTANCE = "distance"
    STEPS = "steps"
    SAMPLES = "samples"


class LawKind(enum.StrEnum):
    """Which feedback laws execute a plan.

    ``ROUTE``: the plan cut into segments, one continuous route law and one
    reference per segment (:func:`ltlsyn.planning.cut_plan`, docs/route_laws.md).
    ``CELL``: each step by its transition's own affine law, the reference restarted
    at every step (the FTS's laws).
    """

    ROUTE = "route"
    CELL = "cell"


DYNAMICS_KINDS = tuple(k.value for k in DynamicsKind)
TRIGGER_KINDS = tuple(k.value for k in TriggerKind)
CONSTANT_CHOICES = tuple(k.value for k in ConstantsChoice)
DELAY_KINDS = tuple(k.value for k in DelayKind)
SEARCH_MODES = tuple(k.value for k in SearchMode)
PLAN_COSTS = tuple(k.value for k in PlanCost)
LAW_KINDS = tuple(k.value for k in LawKind)
#: The trigger kinds that exist only for route segments (their bounds come from the law).
ROUTE_TRIGGERS = frozenset({TriggerKind.DYNAMIC_DELTA, TriggerKind.ORACLE})


_Kind = TypeVar("_Kind", bound=enum.StrEnum)


def _member(enum_type: type[_Kind], value: object, where: str) -> _Kind:
    """``value`` as a member of ``enum_type``, or a :class:`ModelError` naming ``where``."""
    if isinstance(value, str):
        try:
            return enum_type(value)
        except ValueError:
            pass
    choices = ", ".join(repr(k.value) for k in enum_type)
    raise ModelError(f"{where} = {value!r} is not one of {choices}", key=where)


@dataclass(frozen=True, kw_only=True)
class TriggerSpec:
    """Which event trigger, and where its constants c1…c4 come from."""

    kind: TriggerKind = TriggerKind.DELTA
    constants: ConstantsChoice | tuple[float, float, float, float] = ConstantsChoice.AUTO
    period: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", _member(TriggerKind, self.kind, "trigger.kind"))
        if not isinstance(self.constants, tuple):
            choice = _member(ConstantsChoice, self.constants, "trigger.constants")
            object.__setattr__(self, "constants", choice)


@dataclass(frozen=True, kw_only=True)
class DelaySpec:
    """Transmission delays of the samples: none, constant, or random in [0, max]."""

    kind: DelayKind = DelayKind.NONE
    value: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", _member(DelayKind, self.kind, "simulation.delay.kind"))


@dataclass(frozen=True, kw_only=True)
class SimulationSpec:
    """Simulation options."""

    horizon: float = 30.0
    laps: int = 2
    rtol: float = 1e-8
    atol: float = 1e-10
    zeno_floor: float = 1e-7
    output_step: float | None = None
    delay: DelaySpec = field(default_factory=DelaySpec)


@dataclass(frozen=True, kw_only=True)
class AbstractionSpec:
    """Partition options: cell size, polygon sides for balls, size limit."""

    max_cell_size: float | None = None
    ball_sides: int = 16
    max_cells: int = 200_000


@dataclass(frozen=True, kw_only=True)
class PlannerSpec:
    """Lasso search options, and which laws execute the plan.

    ``route_contraction`` (1/s) is the rate ``λ`` every route law must contract the
    tube error at (its log-norm bound ``μ ≤ −λ`` on every cell; 0 lets a law be
    neutral, and lets a segment amplify errors by at most
    :data:`~ltlsyn.planning.segments.MAX_AMPLIFICATION`).
    """

    mode: SearchMode = SearchMode.OPTIMAL
    cost: PlanCost = PlanCost.DISTANCE
    laws: LawKind = LawKind.ROUTE
    route_contraction: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", _member(SearchMode, self.mode, "planner.mode"))
        object.__setattr__(self, "cost", _member(PlanCost, self.cost, "planner.cost"))
        object.__setattr__(self, "laws", _member(LawKind, self.laws, "planner.laws"))
        c = self.route_contraction
        if not isinstance(c, int | float) or isinstance(c, bool) or not c >= 0 or math.isinf(c):
            raise ModelError(
                f"planner.route_contraction = {c!r} must be a finite number ≥ 0 (1/s: the "
                "rate at which route laws must contract errors; 0 lets them be neutral)",
                key="planner.route_contraction",
            )


@dataclass(frozen=True, kw_only=True)
class LimitsSpec:
    """Resource limits."""

    max_product_states: int = 5_000_000
    time_limit: float | None = None
