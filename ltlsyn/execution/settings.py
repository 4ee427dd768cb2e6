"""The integrator's and the guards' settings of a simulation.

Examples
--------
>>> from ltlsyn.execution.settings import SimulationOptions
>>> SimulationOptions().max_events
100000
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ltlsyn.exceptions import TriggerError

__all__ = ["SimulationOptions"]


@dataclass(frozen=True, kw_only=True)
class SimulationOptions:
    """Integrator and guard settings.

    Parameters
    ----------
    rtol, atol : float
        solve_ivp tolerances (the defaults of the model files).
    method : str
        solve_ivp method with dense output (``"RK45"``, ``"DOP853"``, …).
    max_step : float
        solve_ivp's largest step.
    check_per_step : int
        Interior re-check points per solver step (≥ 1).
    zeno_floor : float
        Smallest allowed inter-event time of a triggered sample.
    max_events : int
        Stop with :class:`~ltlsyn.exceptions.ResourceLimitError` beyond this many samples.
    self_loop_time : float
        Time spent on a self-loop step of a plan.
    step_timeout : float
        Safety factor on a plan step's time limit ``T_e (1 + ε/h)`` (``T_e`` the FTS time
        bound, ``h`` the height of the cell over its exit facet): a step that has not
        crossed its exit facet by then is an error.  The limit is also the horizon of
        ``constants="horizon"`` (``max_step_time`` when the FTS has no time bound).
    max_step_time : float
        Step time limit when the FTS has no time bound.
    tube_limit : float
        Stop with :class:`~ltlsyn.exceptions.TubeLimitError` as soon as the tube
        error on the re-check grid exceeds this (the periodic baseline's runs: one
        that breaks the tube it must keep need not be simulated to the end).

    Examples
    --------
    >>> SimulationOptions(rtol=1e-10).rtol
    1e-10
    >>> SimulationOptions(zeno_floor=0)
    Traceback (most recent call last):
    ...
    ltlsyn.exceptions.TriggerError: SimulationOptions: zeno_floor = 0 must be a number > 0
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    method: str = "RK45"
    max_step: float = math.inf
    check_per_step: int = 4
    zeno_floor: float = 1e-7
    max_events: int = 100_000
    self_loop_time: float = 5.0
    step_timeout: float = 1.5
    max_step_time: float = 1000.0
    tube_limit: float = math.inf

    def __post_init__(self) -> None:
        for name in (
            "rtol",
            "atol",
            "max_step",
            "zeno_floor",
            "self_loop_time",
            "step_timeout",
            "max_step_time",
            "tube_limit",
        ):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not value > 0 or math.isnan(value):
                raise TriggerError(f"SimulationOptions: {name} = {value!r} must be a number > 0")
        if not isinstance(self.check_per_step, int) or self.check_per_step < 1:
            raise TriggerError("SimulationOptions: check_per_step must be an integer ≥ 1")
        if not isinstance(self.max_events, int) or self.max_events < 1:
            raise TriggerError("SimulationOptions: max_events must be an integer ≥ 1")
