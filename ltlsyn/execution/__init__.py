"""Event-triggered execution (Section IV of the paper) and what it is measured against.

* triggers — :class:`DeltaTrigger` (eq. (E:event)), :class:`StateDifferenceTrigger`
  (Proposition "sufficiency"), :class:`KappaTrigger` (the earlier work's linear
  bound), :class:`PeriodicTrigger`; :class:`TriggerDesign` builds one per law;
* constants c1 … c4 — :class:`LyapunovConstants` (:func:`lyapunov_constants`,
  :func:`unit_constants`, :func:`estimate_constants`) and the finite-horizon
  :class:`HorizonGain`;
* tube coordinates — :class:`StateCoordinates`, :class:`LookaheadCoordinates`
  (the unicycle's look-ahead point);
* delays — :class:`ConstantDelay`, :class:`UniformDelay`, the Lambert-W bound
  (:func:`delay_bound`);
* simulation — :func:`simulate` (one law) and :func:`simulate_plan` (a plan's
  laws), returning a :class:`Run`; :func:`periodic_baseline` for the comparison,
  and :func:`a_priori_period` for the period a segmented plan's bounds prove;
* route segments (docs/route_laws.md) — :func:`simulate_route` runs a
  :class:`~ltlsyn.planning.SegmentedPlan` with one reference per segment and its
  route law, under :func:`route_trigger`'s triggers: the paper's static ones with the
  segment's constants, :class:`DynamicDeltaTrigger` (which follows the route's
  progress through :class:`RemainingTime`), :class:`OracleTrigger`.

Examples
--------
>>> import numpy as np
>>> from types import SimpleNamespace
>>> from ltlsyn.execution import DeltaTrigger, simulate
>>> dyn = SimpleNamespace(n=1, time_invariant=True, f=lambda t, x: np.eye(1),
...                       rhs=lambda t, x, u: -x + u)
>>> run = simulate(dyn, lambda x: -np.asarray(x), [1.0], trigger=DeltaTrigger(threshold=0.05),
...                horizon=5.0)
>>> run.n_events > 0, run.tube_error <= 0.05
(True, True)
"""

from ltlsyn.execution.apriori import (
    SegmentSampling,
    a_priori_period,
    held_input_rate,
    segment_sampling,
)
from ltlsyn.execution.baseline import PeriodicBaseline, periodic_baseline
from ltlsyn.execution.delays import (
    ConstantDelay,
    DelayBound,
    DelayTolerantTrigger,
    UniformDelay,
    delay_bound,
)
from ltlsyn.execution.linearization import closed_loop_jacobian, estimate_constants
from ltlsyn.execution.lyapunov import (
    HorizonGain,
    LyapunovConstants,
    horizon_gain,
    lyapunov_constants,
    unit_constants,
)
from ltlsyn.execution.route_triggers import (
    DynamicDeltaTrigger,
    OracleTrigger,
    RemainingTime,
    SegmentBounds,
    route_trigger,
)
from ltlsyn.execution.routes import segments_of, simulate_route
from ltlsyn.execution.runs import SAMPLE_KINDS, DenseTrajectory, HandoverKind, LegRecord, Run
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.simulation import simulate, simulate_plan
from ltlsyn.execution.trigger_design import (
    TriggerDesign,
    delta_trigger,
    kappa_bound,
    kappa_trigger,
    state_difference_trigger,
)
from ltlsyn.execution.triggers import (
    DeltaTrigger,
    EventFunction,
    KappaTrigger,
    PeriodicTrigger,
    StateDifferenceTrigger,
    Trigger,
)
from ltlsyn.execution.tube import LookaheadCoordinates, StateCoordinates, coordinates_for

__all__ = [
    "Trigger",
    "EventFunction",
    "DeltaTrigger",
    "StateDifferenceTrigger",
    "KappaTrigger",
    "PeriodicTrigger",
    "TriggerDesign",
    "delta_trigger",
    "state_difference_trigger",
    "kappa_trigger",
    "kappa_bound",
    "LyapunovConstants",
    "HorizonGain",
    "lyapunov_constants",
    "horizon_gain",
    "unit_constants",
    "estimate_constants",
    "closed_loop_jacobian",
    "StateCoordinates",
    "LookaheadCoordinates",
    "coordinates_for",
    "ConstantDelay",
    "UniformDelay",
    "DelayBound",
    "delay_bound",
    "DelayTolerantTrigger",
    "SimulationOptions",
    "simulate",
    "simulate_plan",
    "Run",
    "LegRecord",
    "DenseTrajectory",
    "SAMPLE_KINDS",
    "HandoverKind",
    "SegmentBounds",
    "RemainingTime",
    "a_priori_period",
    "held_input_rate",
    "segment_sampling",
    "SegmentSampling",
    "DynamicDeltaTrigger",
    "OracleTrigger",
    "route_trigger",
    "simulate_route",
    "segments_of",
    "PeriodicBaseline",
    "periodic_baseline",
]
