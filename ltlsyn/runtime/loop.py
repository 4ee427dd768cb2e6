"""A plain fixed-step closed loop around the exported controller.

:func:`closed_loop` is what a user's own simulator does with the runtime: step the
plant by the classical Runge–Kutta rule with the input the controller holds, and
hand the controller every new measured state.  With ``locate=True`` an event is
placed where it falls inside a step (bisection on the step length, the plant and
the controller's own prediction both stepped from the last tick), which is what a
continuously monitoring event generator does; with ``locate=False`` events fall on
the grid, as on a robot ticking at ``1/dt``.

Examples
--------
>>> from ltlsyn.runtime import load_controller
>>> run = closed_loop(load_controller("out/controller.json"))  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ltlsyn.runtime.controller import Controller, Sample
from ltlsyn.runtime.plant import plant_rhs

__all__ = ["ClosedLoopRun", "closed_loop", "rk4_step"]

Plant = Callable[[np.ndarray, np.ndarray], np.ndarray]


def rk4_step(rhs: Plant, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """One classical Runge–Kutta step of ``ẋ = rhs(x, u)`` with ``u`` held."""
    k1 = rhs(x, u)
    k2 = rhs(x + 0.5 * h * k1, u)
    k3 = rhs(x + 0.5 * h * k2, u)
    k4 = rhs(x + h * k3, u)
    return x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


@dataclass(frozen=True, kw_only=True)
class ClosedLoopRun:
    """A closed-loop run driven by the runtime.

    Attributes
    ----------
    times : ndarray (N,)
    states : ndarray (N, n)
        The plant's states at the ticks.
    references : ndarray (N, n)
        The controller's reference at each tick (before a hand-over restarts it).
    restarted : ndarray (N, n)
        The reference right after the tick (where a hand-over restarted it).
    inputs : ndarray (N, m)
        The input held from each tick to the next.
    sampled : ndarray of bool (N,)
        Whether a sample was sent at the tick.
    samples : list of Sample
    tube_error : float
        The largest ``‖x_e − x_r‖`` in tube coordinates over the ticks.
    finished : bool
        Whether the controller ran its laps before the horizon.
    """

    times: np.ndarray
    states: np.ndarray
    references: np.ndarray
    restarted: np.ndarray
    inputs: np.ndarray
    sampled: np.ndarray
    samples: list[Sample]
    tube_error: float
    finished: bool

    @property
    def n_events(self) -> int:
        """Samples after the first (as the solver's runs count them)."""
        return max(len(self.samples) - 1, 0)


def closed_loop(
    ctrl: Controller,
    *,
    x0: np.ndarray | None = None,
    dt: float = 2e-3,
    horizon: float = 1e4,
    plant: Plant | None = None,
    locate: bool = True,
    time_tol: float = 1e-11,
) -> ClosedLoopRun:
    """Run ``ctrl`` in closed loop from ``x0`` until it finishes its laps or ``horizon``.

    ``plant(x, u)`` is the plant's right-hand side (default the bundle's nominal model).
    """
    rhs = plant if plant is not None else (lambda x, u: plant_rhs(ctrl.dyn, x, u))
    u = ctrl.reset(x0)
    x = ctrl.z[: ctrl.n].copy()
    t = ctrl.t
    times, states, refs, sampled = [t], [x.copy()], [ctrl.reference], [True]
    after, inputs = [ctrl.reference], [u.copy()]
    while not ctrl.finished and t < horizon:
        h = min(dt, horizon - t)
        x_next = rk4_step(rhs, x, u, h)
        if locate and ctrl.due(t + h, x_next) is not None:
            lo, hi = 0.0, h
            while hi - lo > time_tol * max(1.0, abs(t)):
                mid = 0.5 * (lo + hi)
                if ctrl.due(t + mid, rk4_step(rhs, x, u, mid)) is not None:
                    hi = mid
                else:
                    lo = mid
            h = hi
            x_next = rk4_step(rhs, x, u, h)
        t, x = t + h, x_next
        u, sent = ctrl.step(t, x)
        refs.append(ctrl.reference_before_tick)  # step ran every event due at this instant
        times.append(t)
        states.append(x.copy())
        sampled.append(sent)
        after.append(ctrl.reference)
        inputs.append(u.copy())
    return ClosedLoopRun(
        times=np.array(times),
        states=np.array(states),
        references=np.array(refs),
        restarted=np.array(after),
        inputs=np.array(inputs),
        sampled=np.array(sampled),
        samples=list(ctrl.samples),
        tube_error=float(max(ctrl.max_tube_error, 0.0)),
        finished=ctrl.finished,
    )
