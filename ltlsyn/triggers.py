"""Event triggers of Section IV: when to send a new state sample.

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
:mod:`ltlsyn.tube`) ``f_i`` is replaced by the input field seen in those
coordinates, ``g_i = J f_i``; the state difference is always the full state's.

:class:`TriggerDesign` builds the right trigger for each local law of a plan (the
threshold depends on the law through the constants and the Lipschitz constants).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ltlsyn.exceptions import StabilityError, TriggerError
from ltlsyn.lyapunov import (
    HorizonGain,
    LyapunovConstants,
    estimate_constants,
    horizon_gain,
    lyapunov_constants,
    unit_constants,
)
from ltlsyn.tube import StateCoordinates, coordinates_for

__all__ = [
    "EventFunction",
    "Trigger",
    "DeltaTrigger",
    "StateDifferenceTrigger",
    "KappaTrigger",
    "PeriodicTrigger",
    "TriggerDesign",
    "delta_trigger",
    "state_difference_trigger",
    "kappa_trigger",
    "state_difference_radius",
    "radius_event",
    "kappa_bound",
]

_STATE = StateCoordinates()


@dataclass(frozen=True)
class EventFunction:
    """A trigger bound to a sample: ``g(t, x_e)``, positive after it, zero at the event.

    Calling it gives one value (what solve_ivp's event location uses);
    :meth:`values` evaluates many points at once (the simulator's re-check grid).

    Examples
    --------
    >>> import numpy as np
    >>> g = EventFunction(lambda t, y: 1.0 - t, lambda ts, ys: 1.0 - ts)
    >>> g(0.25, None), g.values(np.array([0.0, 2.0]), None).tolist()
    (0.75, [1.0, -1.0])
    """

    scalar: Callable[[float, np.ndarray], float]
    batch: Callable[[np.ndarray, np.ndarray], np.ndarray]

    def __call__(self, t: float, y: np.ndarray) -> float:
        """``g(t, y)`` for one time and state."""
        return self.scalar(t, y)

    def values(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``g`` at times ``t (N,)`` and states ``y (N, n)``."""
        return np.asarray(self.batch(t, y), dtype=float)


class Trigger(Protocol):
    """What the simulator needs from a trigger."""

    name: str

    def event_function(
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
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


def _input(law: Any, x: np.ndarray) -> np.ndarray:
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

    threshold: float
    eps: float | None = None
    constants: LyapunovConstants | HorizonGain | None = None
    name: str = "delta"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "threshold", _positive(self.threshold, "threshold", "DeltaTrigger")
        )

    def event_function(
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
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

    Examples
    --------
    >>> round(state_difference_radius(1.0, 1.0, 0.05), 12)
    0.041666666667
    """
    denominator = beta * beta + 4.0 * alpha * threshold
    if denominator <= 0.0:
        return 0.0
    return beta * threshold / denominator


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
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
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
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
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

    threshold: float
    kappa: float
    eps: float | None = None
    constants: LyapunovConstants | HorizonGain | None = None
    name: str = "kappa"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "threshold", _positive(self.threshold, "threshold", "KappaTrigger")
        )
        object.__setattr__(self, "kappa", _positive(self.kappa, "kappa", "KappaTrigger"))

    def radius_function(
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
    ) -> Callable[[float], float]:
        """``s -> ε1/κ`` (constant)."""
        radius = self.threshold / self.kappa
        return lambda s: radius

    def event_function(
        self, dyn: Any, law: Any, t: float, x: np.ndarray, *, coordinates: Any = _STATE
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
    step's time limit, see :class:`~ltlsyn.simulate.SimulationOptions`).

    Examples
    --------
    >>> g = PeriodicTrigger(period=0.5).event_function(None, None, 1.0, None)
    >>> g(1.25, None)
    0.25
    """

    period: float
    eps: float | None = None
    name: str = "periodic"

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", _positive(self.period, "period", "PeriodicTrigger"))
        if self.eps is not None:
            object.__setattr__(self, "eps", _positive(self.eps, "eps", "PeriodicTrigger"))

    def event_function(
        self, dyn: Any, law: Any, t: float, x: Any, *, coordinates: Any = _STATE
    ) -> EventFunction:
        """Bind to the sample time ``t``."""
        due = float(t) + self.period
        return EventFunction(lambda s, y: due - s, lambda s, y: due - np.asarray(s, dtype=float))

    def describe(self) -> str:
        """One line: the period."""
        return f"periodic sampling, period = {self.period:.4g}"


def _constants(value: Any, where: str) -> LyapunovConstants | HorizonGain:
    if isinstance(value, LyapunovConstants | HorizonGain):
        return value
    if value == "unit":
        return unit_constants()
    raise TriggerError(
        f"{where}: constants must be LyapunovConstants, HorizonGain or 'unit' (got {value!r}); "
        "use lyapunov_constants(A) or estimate_constants(...) to compute them"
    )


def delta_trigger(eps: float, *, constants: Any) -> DeltaTrigger:
    """The δ-trigger for tube radius ``eps``: ``ε1 = constants.threshold(eps)``.

    Examples
    --------
    >>> delta_trigger(0.05, constants="unit").threshold
    0.05
    """
    c = _constants(constants, "delta_trigger")
    return DeltaTrigger(threshold=c.threshold(eps), eps=float(eps), constants=c)


def _box(lo: Any, hi: Any, where: str) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(lo, dtype=float).reshape(-1)
    hi = np.asarray(hi, dtype=float).reshape(-1)
    if lo.shape != hi.shape or lo.size == 0 or not np.all(np.isfinite(lo) & np.isfinite(hi)):
        raise TriggerError(
            f"{where}: lo {lo.tolist()} and hi {hi.tolist()} must be finite, same length"
        )
    if np.any(lo > hi):
        raise TriggerError(f"{where}: lo {lo.tolist()} exceeds hi {hi.tolist()} somewhere")
    return lo, hi


def state_difference_trigger(
    dyn: Any,
    law: Any,
    eps: float,
    *,
    constants: Any,
    lo: Any,
    hi: Any,
    coordinates: Any = None,
) -> StateDifferenceTrigger:
    """The trigger of Proposition "sufficiency" for ``law`` on the box ``[lo, hi]``.

    ``α = Σ L_γ^i L_f^i`` with ``L_γ^i = law.lipschitz`` and ``L_f^i`` the input fields'
    Lipschitz constants over the box (in tube coordinates).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(lipschitz=lambda lo, hi: SimpleNamespace(f=(1.0,)))
    >>> law = SimpleNamespace(lipschitz=(1.0,))
    >>> state_difference_trigger(dyn, law, 0.05, constants="unit", lo=[-1, -1], hi=[1, 1]).alpha
    1.0
    """
    where = "state_difference_trigger"
    c = _constants(constants, where)
    lo, hi = _box(lo, hi, where)
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    l_gamma = _lipschitz_tuple(law.lipschitz, where)
    l_f = coords.input_field_lipschitz(dyn, lo, hi)
    if len(l_f) != len(l_gamma):
        raise TriggerError(
            f"{where}: the law has {len(l_gamma)} Lipschitz constants, the dynamics "
            f"{len(l_f)} inputs; they must match"
        )
    alpha = float(sum(a * b for a, b in zip(l_gamma, l_f, strict=True)))
    return StateDifferenceTrigger(
        threshold=c.threshold(eps), alpha=alpha, law_lipschitz=l_gamma, eps=float(eps), constants=c
    )


def kappa_bound(
    dyn: Any, law: Any, lo: Any, hi: Any, *, t: float = 0.0, coordinates: Any = None, grid: int = 9
) -> float:
    """``κ = max_i L_γ^i · sup_Ω Σ_i ‖f_i(t, x)‖`` over the box Ω = ``[lo, hi]``.

    The supremum is taken over a ``grid``-per-axis grid that includes the box's
    vertices: exact when ``Σ‖f_i‖`` is convex on the box (affine ``f_i``), otherwise an
    estimate.  Evaluated at the time ``t``; for time-varying fields give κ yourself.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[-x[1]], [x[0]]]))
    >>> law = SimpleNamespace(lipschitz=(1.0,))
    >>> round(kappa_bound(dyn, law, [-1, -1], [1, 1]), 6)
    1.414214
    """
    lo, hi = _box(lo, hi, "kappa_bound")
    coords = coordinates if coordinates is not None else coordinates_for(dyn)
    if grid < 2:
        raise TriggerError("kappa_bound: grid must be ≥ 2 (it includes the vertices)")
    axes = [np.linspace(a, b, grid) for a, b in zip(lo, hi, strict=True)]
    best = 0.0
    for point in itertools.product(*axes):
        fields = np.asarray(coords.input_fields(dyn, t, np.array(point)), dtype=float)
        best = max(best, float(np.linalg.norm(fields, axis=0).sum()))
    l_gamma = _lipschitz_tuple(law.lipschitz, "kappa_bound")
    return max(l_gamma) * best


def kappa_trigger(
    dyn: Any,
    law: Any,
    eps: float,
    *,
    constants: Any,
    lo: Any,
    hi: Any,
    coordinates: Any = None,
    grid: int = 9,
) -> KappaTrigger:
    """The κ-trigger for ``law`` on the box ``[lo, hi]`` (see :func:`kappa_bound`).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f=lambda t, x: np.array([[1.0], [0.0]]))
    >>> law = SimpleNamespace(lipschitz=(2.0,))
    >>> kappa_trigger(dyn, law, 0.1, constants="unit", lo=[0, 0], hi=[1, 1]).kappa
    2.0
    """
    c = _constants(constants, "kappa_trigger")
    kappa = kappa_bound(dyn, law, lo, hi, coordinates=coordinates, grid=grid)
    if kappa <= 0.0:
        raise TriggerError(
            "kappa_trigger: κ = 0 on the box (the law is constant or the input fields vanish); "
            "no sample is ever needed — use PeriodicTrigger or a larger box"
        )
    return KappaTrigger(threshold=c.threshold(eps), kappa=kappa, eps=float(eps), constants=c)


_KINDS = ("delta", "state_difference", "kappa", "periodic")
_CONSTANT_CHOICES = ("unit", "lyapunov", "horizon", "auto", "estimate")


def _linear_in_state(coords: Any, dyn: Any, law: Any, t: float, x: np.ndarray) -> bool:
    """Whether the closed-loop matrix is the same at a few nearby states (linear error)."""
    matrix = coords.closed_loop_matrix(dyn, law, t, x)
    probes = x + 0.1 * np.eye(x.size)[: min(x.size, 3)]
    return all(
        np.allclose(coords.closed_loop_matrix(dyn, law, t, p), matrix, rtol=1e-9, atol=1e-12)
        for p in probes
    )


def _mark_estimated(c: Any, why: str) -> Any:
    if isinstance(c, HorizonGain):
        return HorizonGain(
            gain=c.gain, horizon=c.horizon, log_norm=c.log_norm, estimated=True, note=why
        )
    return LyapunovConstants(
        c1=c.c1,
        c2=c.c2,
        c3=c.c3,
        c4=c.c4,
        source=c.source,
        estimated=True,
        note=why,
        P=c.P,
        Q=c.Q,
    )


@dataclass(frozen=True, kw_only=True)
class TriggerDesign:
    """How to build a trigger for each local law of a plan.

    A plan's steps use different laws, so thresholds differ per step: the
    simulator calls :meth:`for_law` at the start of each step, with the step's
    longest allowed duration as ``horizon``.

    Parameters
    ----------
    kind : {"delta", "state_difference", "kappa", "periodic"}
        Which trigger.
    eps : float, optional
        Tube radius ε (all kinds but periodic).
    constants : {"lyapunov", "horizon", "auto", "unit", "estimate"} or given constants
        ``"lyapunov"``: :func:`~ltlsyn.lyapunov.lyapunov_constants` of the closed-loop
        matrix in tube coordinates at the step's start state (needs it Hurwitz);
        ``"horizon"``: :func:`~ltlsyn.lyapunov.horizon_gain` of that matrix over the
        step's horizon (no stability needed: exit laws of constant velocity have
        ``K = 0``); ``"auto"``: whichever of the two gives the larger ε1.  These are
        exact for linear error dynamics; when the matrix differs at nearby points they
        are marked estimated.  ``"estimate"``:
        :func:`~ltlsyn.lyapunov.estimate_constants` along the reference over
        ``estimate_horizon``; ``"unit"``: the paper's choice.  A
        :class:`~ltlsyn.lyapunov.LyapunovConstants` or
        :class:`~ltlsyn.lyapunov.HorizonGain` is used as given.
    period : float, optional
        The period (periodic only).
    lo, hi : array_like, optional
        The domain box for the Lipschitz constants (state_difference, kappa).
    estimate_horizon : float
        Horizon of the reference stretch used by ``constants="estimate"``.

    Examples
    --------
    >>> TriggerDesign(kind="periodic", period=0.1).for_law(None, None, 0.0, None).period
    0.1
    """

    kind: str
    eps: float | None = None
    constants: Any = "lyapunov"
    period: float | None = None
    lo: Any = None
    hi: Any = None
    estimate_horizon: float = 10.0

    def __post_init__(self) -> None:
        where = "TriggerDesign"
        if self.kind not in _KINDS:
            raise TriggerError(f"{where}: kind {self.kind!r} is not one of {_KINDS}")
        if self.kind == "periodic":
            if self.period is None:
                raise TriggerError(f"{where}: kind 'periodic' needs period > 0")
            _positive(self.period, "period", where)
            return
        if self.eps is None:
            raise TriggerError(f"{where}: kind {self.kind!r} needs eps > 0")
        _positive(self.eps, "eps", where)
        if (
            not isinstance(self.constants, LyapunovConstants | HorizonGain)
            and self.constants not in _CONSTANT_CHOICES
        ):
            raise TriggerError(
                f"{where}: constants {self.constants!r} must be LyapunovConstants, HorizonGain "
                f"or one of {_CONSTANT_CHOICES}"
            )
        if self.kind in ("state_difference", "kappa") and (self.lo is None or self.hi is None):
            raise TriggerError(
                f"{where}: kind {self.kind!r} needs the domain box lo, hi for the Lipschitz "
                "constants (e.g. the workspace)"
            )

    def constants_for(
        self,
        dyn: Any,
        law: Any,
        t: float,
        x: np.ndarray,
        *,
        coordinates: Any = None,
        horizon: float | None = None,
    ) -> LyapunovConstants | HorizonGain:
        """The constants this design uses for ``law`` from state ``x`` at time ``t``.

        ``horizon`` is the longest time the law can act (needed by ``"horizon"``; used
        by ``"auto"`` when given).
        """
        coords = coordinates if coordinates is not None else coordinates_for(dyn)
        if isinstance(self.constants, LyapunovConstants | HorizonGain):
            return self.constants
        if self.constants == "unit":
            return unit_constants()
        x = np.asarray(x, dtype=float)
        if self.constants == "estimate":
            return estimate_constants(
                dyn,
                law,
                x,
                t=t,
                horizon=self.estimate_horizon,
                jacobian=lambda s, y: coords.closed_loop_matrix(dyn, law, s, y),
            )
        matrix = coords.closed_loop_matrix(dyn, law, t, x)
        if self.constants == "horizon" and (horizon is None or not math.isfinite(horizon)):
            raise TriggerError(
                "TriggerDesign: constants 'horizon' needs a finite horizon (the step's time "
                "bound); use 'lyapunov' for a law that acts forever"
            )
        options: list[LyapunovConstants | HorizonGain] = []
        if self.constants in ("horizon", "auto") and horizon is not None and math.isfinite(horizon):
            options.append(horizon_gain(matrix, horizon))
        if self.constants == "lyapunov" or (self.constants == "auto" and not options):
            try:
                options.append(lyapunov_constants(matrix))
            except StabilityError as exc:
                raise StabilityError(
                    f"{exc}. A plan's exit laws often have K = 0; constants='horizon' or "
                    "'auto' use the finite-horizon gain over the step's time limit instead"
                ) from None
        elif self.constants == "auto":
            try:
                options.append(lyapunov_constants(matrix))
            except StabilityError:
                pass
        best = max(options, key=lambda c: c.ratio)
        if _linear_in_state(coords, dyn, law, t, x):
            return best
        return _mark_estimated(
            best,
            f"{best.note}; the closed loop is not linear (matrix taken at the step's start "
            "state), so this is an estimate",
        )

    def for_law(
        self,
        dyn: Any,
        law: Any,
        t: float,
        x: Any,
        *,
        coordinates: Any = None,
        horizon: float | None = None,
    ) -> DeltaTrigger | StateDifferenceTrigger | KappaTrigger | PeriodicTrigger:
        """The trigger for ``law``, designed at the step's start ``(t, x)``."""
        if self.kind == "periodic":
            return PeriodicTrigger(period=float(self.period), eps=self.eps)
        coords = coordinates if coordinates is not None else coordinates_for(dyn)
        c = self.constants_for(dyn, law, t, x, coordinates=coords, horizon=horizon)
        if self.kind == "delta":
            return delta_trigger(self.eps, constants=c)
        if self.kind == "state_difference":
            return state_difference_trigger(
                dyn, law, self.eps, constants=c, lo=self.lo, hi=self.hi, coordinates=coords
            )
        return kappa_trigger(
            dyn, law, self.eps, constants=c, lo=self.lo, hi=self.hi, coordinates=coords
        )
