"""The trigger kinds of Section IV: when to send a new state sample.

Between events the input is held, ``u(t) = γ(x_e(t_k))``.  Each trigger is a small
frozen object whose ``event_function`` binds it to the latest sample
``(t_k, x_k)`` and returns an :class:`EventFunction` ``g(t, x_e)``: continuous,
positive right after the sample, and zero at the event (the next sample is taken
when ``g`` falls to 0), which is what ``scipy.integrate.solve_ivp`` locates as a
terminal event.

* :class:`DeltaTrigger` — eq. (E:event): ``g = ε1 − ‖δ(t)‖`` with
  ``δ(t) = Σ_i f_i(t, x_e)(γ_i(x_k) − γ_i(x_e(t)))`` and ``ε1 = (c1 c3)/(c2 c4) ε``.
  Proposition "sufficiency" writes this ratio inverted (``ε1 = (c2 c4)/(c1 c3) ε``);
  the bound of Proposition "pr:e", ``sup ‖e‖ ≤ (c2 c4)/(c1 c3) sup ‖δ‖``, gives the form
  used here, which is the one that keeps ``sup ‖e‖ ≤ ε``.
* :class:`StateDifferenceTrigger` — Proposition "sufficiency":
  ``‖x_e(t) − x_k‖ ≤ β ε1/(β² + 4 α ε1)``, ``α = Σ L_γ^i L_f^i``,
  ``β(t) = Σ L_γ^i ‖f_i(t, x_k)‖`` (Lemma "l:del" bounds ‖δ‖ by ``α r² + β r``).
* :class:`KappaTrigger` — the linear bound of the earlier work (eq. (E:dl)):
  ``‖x_e(t) − x_k‖ ≤ ε1/κ``, ``κ = max_i L_γ^i · sup_Ω Σ_i ‖f_i‖``.
* :class:`PeriodicTrigger` — periodic sampling, the baseline.

In tube coordinates other than the state (the unicycle's look-ahead point,
:mod:`ltlsyn.execution.tube`) ``f_i`` is replaced by the input field seen in those
coordinates, ``g_i = J f_i``; the state difference is always the full state's.

Building them from ε and the constants, and per law of a plan, is
:mod:`ltlsyn.execution.trigger_design` (which re-exports everything here).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import TriggerError
from ltlsyn.execution.lyapunov import HorizonGain, LyapunovConstants
from ltlsyn.execution.tube import StateCoordinates, TubeCoordinates

__all__ = [
    "EventFunction",
    "Trigger",
    "DeltaTrigger",
    "StateDifferenceTrigger",
    "KappaTrigger",
    "PeriodicTrigger",
    "state_difference_radius",
    "radius_event",
]

_STATE = StateCoordinates()


@dataclass(frozen=True)
class EventFunction:
    """A trigger bound to a sample: ``g(t, x_e)``, positive after it, zero at the event.

    Calling it gives one value (what solve_ivp's event location uses);
    :meth:`values` evaluates many points at once (the simulator's re-check grid).
    With ``on_state`` it reads the simulator's whole augmented state (the reference,
    ``x_e`` and the integrated bounds, see :mod:`ltlsyn.execution.routes`) instead
    of ``x_e`` alone.

    Examples
    --------
    >>> import numpy as np
    >>> g = EventFunction(lambda t, y: 1.0 - t, lambda ts, ys: 1.0 - ts)
    >>> g(0.25, None), g.values(np.array([0.0, 2.0]), None).tolist()
    (0.75, [1.0, -1.0])
    """

    scalar: Callable[[float, np.ndarray], float]
    batch: Callable[[np.ndarray, np.ndarray], np.ndarray]
    on_state: bool = False

    def __call__(self, t: float, y: np.ndarray) -> float:
        """``g(t, y)`` for one time and state."""
        return self.scalar(t, y)

    def values(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``g`` at times ``t (N,)`` and states ``y (N, n)``."""
        return np.asarray(self.batch(t, y), dtype=float)

    @classmethod
    def pointwise(
        cls, scalar: Callable[[float, np.ndarray], float], *, on_state: bool = False
    ) -> EventFunction:
        """An event function whose batch evaluates ``scalar`` point by point.

        >>> g = EventFunction.pointwise(lambda t, y: float(y[0]) - t)
        >>> g.values(np.array([0.0, 1.0]), np.array([[2.0], [2.0]])).tolist()
        [2.0, 1.0]
        """
        return cls(scalar, pointwise(scalar), on_state=on_state)


def pointwise(
    scalar: Callable[[float, np.ndarray], float],
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``(t (N,), y (N, n)) → (N,)`` by calling ``scalar(t_i, y_i)`` for each point."""

    def batch(t: np.ndarray, ys: np.ndarray) -> np.ndarray:
        return np.array([scalar(float(a), row) for a, row in zip(t, ys, strict=True)])

    return batch


class Trigger(Protocol):
    """What the simulator needs from a trigger."""

    @property
    def name(self) -> str: ...  # noqa: D102

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """Bind to the sample ``x`` taken at ``t``; return ``g(t, x_e)``."""
        ...

    def describe(self) -> str:
        """One line naming the trigger and its numbers."""
        ...


def _positive(value: Any, name: str, where: str, *, allow_zero: bool = False) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise TriggerError(f"{where}: {name} = {value!r} is not a number") from None
    if not np.isfinite(out) or out < 0.0 or (out == 0.0 and not allow_zero):
        bound = "≥ 0" if allow_zero else "> 0"
        raise TriggerError(f"{where}: {name} = {out} must be finite and {bound}")
    return out


def _lipschitz_tuple(values: Any, where: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except TypeError:
        raise TriggerError(f"{where}: law_lipschitz must be a sequence of floats") from None
    if not out or any(not np.isfinite(v) or v < 0.0 for v in out):
        raise TriggerError(f"{where}: law_lipschitz = {out} must be one finite value ≥ 0 per input")
    return out


def _input(law: Law, x: np.ndarray) -> np.ndarray:
    return np.asarray(law(x), dtype=float).reshape(-1)


@dataclass(frozen=True, kw_only=True)
class DeltaTrigger:
    """The δ-trigger of eq. (E:event): ``g(t) = ε1 − ‖δ(t)‖``.

    ``δ(t) = Σ_i f_i(t, x_e)(γ_i(x_k) − γ_i(x_e(t)))`` is zero at every sample, and
    ``sup ‖δ‖ ≤ ε1 = (c1 c3)/(c2 c4) ε`` gives ``sup ‖e‖ ≤ ε`` by Proposition "pr:e"
    (the paper's Proposition "sufficiency" writes the ratio inverted; this follows
    the bound).

    Parameters
    ----------
    threshold : float
        ``ε1 > 0``.
    eps : float, optional
        The tube radius ε it was designed for (for reports).
    constants : LyapunovConstants or HorizonGain, optional
        The constants it was designed with (for reports).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[-x[1]], [x[0]]]))
    >>> law = lambda x: np.array([-x[1]])
    >>> g = DeltaTrigger(threshold=0.05).event_function(dyn, law, 0.0, np.array([0.0, 1.0]))
    >>> g(0.0, np.array([0.0, 1.0]))
    0.05
    """

    #: the tube bound is proven for all time (with its constants, without delays)
    proves_tube = True

    threshold: float
    eps: float | None = None
    constants: LyapunovConstants | HorizonGain | None = None
    name: str = "delta"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "threshold", _positive(self.threshold, "threshold", "DeltaTrigger")
        )

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """Bind to the sample ``x`` taken at ``t``: ``g(s, y) = ε1 − ‖G(s, y)(u_k − γ(y))‖``."""
        u_k = _input(law, np.asarray(x, dtype=float))
        threshold = self.threshold
        fields = coordinates.input_fields
        fields_batch = coordinates.input_fields_batch

        def g(s: float, y: np.ndarray) -> float:
            delta = fields(dyn, s, y) @ (u_k - _input(law, y))
            return threshold - math.sqrt(float(delta @ delta))

        def batch(s: np.ndarray, y: np.ndarray) -> np.ndarray:
            du = u_k[None, :] - np.asarray(law(y), dtype=float).reshape(len(y), -1)
            delta = np.einsum("kij,kj->ki", fields_batch(dyn, s, y), du)
            return threshold - np.linalg.norm(delta, axis=1)

        return EventFunction(g, batch)

    def describe(self) -> str:
        """One line: kind and ε1."""
        return f"delta trigger, eps1 = {self.threshold:.4g}"


def state_difference_radius(beta: float, alpha: float, threshold: float) -> float:
    """Radius ``β ε1/(β² + 4 α ε1)`` of Proposition "sufficiency".

    It lies below the exact root ``(√(β² + 4αε1) − β)/(2α)`` of ``α r² + β r = ε1``
    (the paper's relaxation), so ``‖x_e − x_k‖`` below it keeps ``‖δ‖ ≤ ε1``.

    The relaxation degenerates where ``β = 0`` (it gives 0, which would trigger
    without end): there the exact root ``√(ε1/α)`` is used, which the same proof
    shows sufficient; with ``α = β = 0`` as well, ``δ ≡ 0`` (a constant law under
    constant input fields) and no sample is ever needed: the radius is infinite.

    Examples
    --------
    >>> round(state_difference_radius(1.0, 1.0, 0.05), 12)
    0.041666666667
    >>> state_difference_radius(0.0, 0.0, 0.05), round(state_difference_radius(0.0, 4.0, 0.04), 12)
    (inf, 0.1)
    """
    if beta <= 0.0:
        return math.sqrt(threshold / alpha) if alpha > 0.0 else math.inf
    return beta * threshold / (beta * beta + 4.0 * alpha * threshold)


def radius_event(radius: Callable[[float], float], x: Any) -> EventFunction:
    """``g(s, y) = radius(s) − ‖y − x_k‖``: the event function of a state-difference bound.

    Examples
    --------
    >>> import numpy as np
    >>> g = radius_event(lambda s: 0.5, np.zeros(2))
    >>> g(0.0, np.array([0.3, 0.4]))
    0.0
    """
    x_k = np.array(x, dtype=float)

    def g(s: float, y: np.ndarray) -> float:
        diff = y - x_k
        return radius(s) - math.sqrt(float(diff @ diff))

    def batch(s: np.ndarray, y: np.ndarray) -> np.ndarray:
        radii = np.array([radius(v) for v in np.atleast_1d(s)])
        return radii - np.linalg.norm(np.asarray(y) - x_k[None, :], axis=1)

    return EventFunction(g, batch)


@dataclass(frozen=True, kw_only=True)
class StateDifferenceTrigger:
    """The state-difference trigger of Proposition "sufficiency".

    Fires when ``‖x_e(t) − x_k‖`` reaches ``β(t) ε1/(β(t)² + 4 α ε1)`` with
    ``β(t) = Σ_i L_γ^i ‖f_i(t, x_k)‖`` (in tube coordinates ``g_i`` for ``f_i``).

    Parameters
    ----------
    threshold : float
        ``ε1 > 0`` (the bound on ‖δ‖ it keeps).
    alpha : float
        ``α = Σ_i L_γ^i L_f^i ≥ 0`` of Lemma "l:del".
    law_lipschitz : tuple of float
        ``L_γ^i``, one per input.
    eps, constants : optional
        What it was designed for (for reports).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[-x[1]], [x[0]]]))
    >>> trig = StateDifferenceTrigger(threshold=0.05, alpha=1.0, law_lipschitz=(1.0,))
    >>> g = trig.event_function(dyn, None, 0.0, np.array([0.0, 1.0]))
    >>> round(g(0.0, np.array([0.0, 1.0])), 6)
    0.041667
    """

    #: the tube bound is proven for all time (with its constants, without delays)
    proves_tube = True

    threshold: float
    alpha: float
    law_lipschitz: tuple[float, ...]
    eps: float | None = None
    constants: LyapunovConstants | HorizonGain | None = None
    name: str = "state_difference"

    def __post_init__(self) -> None:
        where = "StateDifferenceTrigger"
        object.__setattr__(self, "threshold", _positive(self.threshold, "threshold", where))
        object.__setattr__(self, "alpha", _positive(self.alpha, "alpha", where, allow_zero=True))
        object.__setattr__(self, "law_lipschitz", _lipschitz_tuple(self.law_lipschitz, where))

    def radius_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> Callable[[float], float]:
        """``s -> h(s)``: the allowed ``‖x_e(s) − x_k‖`` for the sample ``x`` at ``t``."""
        x_k = np.asarray(x, dtype=float)
        weights = np.asarray(self.law_lipschitz)

        def beta(s: float) -> float:
            fields = np.asarray(coordinates.input_fields(dyn, s, x_k), dtype=float)
            if fields.shape[1] != weights.size:
                raise TriggerError(
                    f"StateDifferenceTrigger: {weights.size} Lipschitz constants for "
                    f"{fields.shape[1]} inputs; give one L_γ^i per input"
                )
            return float(weights @ np.linalg.norm(fields, axis=0))

        if getattr(dyn, "time_invariant", False):
            radius = state_difference_radius(beta(t), self.alpha, self.threshold)
            return lambda s: radius
        return lambda s: state_difference_radius(beta(s), self.alpha, self.threshold)

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """Bind to the sample: ``g(s, y) = h(s) − ‖y − x_k‖``."""
        radius = self.radius_function(dyn, law, t, x, coordinates=coordinates)
        return radius_event(radius, x)

    def describe(self) -> str:
        """One line: kind, ε1 and α."""
        return f"state-difference trigger, eps1 = {self.threshold:.4g}, alpha = {self.alpha:.4g}"


@dataclass(frozen=True, kw_only=True)
class KappaTrigger:
    """The linear bound of the earlier work: ``‖x_e(t) − x_k‖ ≤ ε1/κ`` (eq. (E:dl)).

    Valid while ``x_e`` stays in the domain Ω over which κ was computed.

    Parameters
    ----------
    threshold : float
        ``ε1 > 0``.
    kappa : float
        ``κ = max_i L_γ^i · sup_Ω Σ_i ‖f_i‖ > 0``.

    Examples
    --------
    >>> import numpy as np
    >>> g = KappaTrigger(threshold=0.1, kappa=2.0).event_function(None, None, 0.0, np.zeros(2))
    >>> g(0.0, np.array([0.03, 0.04]))
    0.0
    """

    #: the tube bound is proven for all time (with its constants, without delays)
    proves_tube = True

    threshold: float
    kappa: float
    eps: float | None = None
    constants: LyapunovConstants | HorizonGain | None = None
    name: str = "kappa"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "threshold", _positive(self.threshold, "threshold", "KappaTrigger")
        )
        object.__setattr__(
            self, "kappa", _positive(self.kappa, "kappa", "KappaTrigger", allow_zero=True)
        )

    def radius_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> Callable[[float], float]:
        """``s -> ε1/κ`` (constant; infinite for κ = 0, where δ ≡ 0)."""
        radius = self.threshold / self.kappa if self.kappa > 0.0 else math.inf
        return lambda s: radius

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """Bind to the sample: ``g(s, y) = ε1/κ − ‖y − x_k‖``."""
        return radius_event(self.radius_function(dyn, law, t, x, coordinates=coordinates), x)

    def describe(self) -> str:
        """One line: kind, ε1 and κ."""
        return f"kappa trigger, eps1 = {self.threshold:.4g}, kappa = {self.kappa:.4g}"


@dataclass(frozen=True, kw_only=True)
class PeriodicTrigger:
    """Periodic sampling with a fixed period: ``g(s) = t_k + period − s``.

    ``eps``, when given, is the tube radius it is compared at (reports, and a plan
    step's time limit, see :class:`~ltlsyn.execution.SimulationOptions`).

    Examples
    --------
    >>> g = PeriodicTrigger(period=0.5).event_function(None, None, 1.0, None)
    >>> g(1.25, None)
    0.25
    """

    #: a fixed period proves nothing about the tube
    proves_tube = False

    period: float
    eps: float | None = None
    name: str = "periodic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", _positive(self.period, "period", "PeriodicTrigger"))
        if self.eps is not None:
            object.__setattr__(self, "eps", _positive(self.eps, "eps", "PeriodicTrigger"))

    def event_function(
        self, dyn: Dynamics, law: Law, t: float, x: Any, *, coordinates: TubeCoordinates = _STATE
    ) -> EventFunction:
        """Bind to the sample time ``t``."""
        due = float(t) + self.period
        return EventFunction(lambda s, y: due - s, lambda s, y: due - np.asarray(s, dtype=float))

    def describe(self) -> str:
        """One line: the period."""
        return f"periodic sampling, period = {self.period:.4g}"
