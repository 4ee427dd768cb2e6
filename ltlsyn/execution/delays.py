"""Transmission delays and the Lambert-W delay bound (Section IV, "Implication of Delays").

A sample taken at ``t_k`` reaches the controller at ``t_k + Δ_k``; until then the
previous input is held.  Delay models are small frozen objects
(:class:`ConstantDelay`, :class:`UniformDelay` — random, bounded, seeded) whose
:meth:`sampler` gives a fresh, reproducible stream of delays for one run.

The paper's bound.  With ``h = h(ε)`` the radius of the state-difference condition,
``l = L_f^0 + Σ_i L_f^i |γ_i|`` and ``p`` the speed at the sample, the Grönwall-type
estimate ``‖x_e(t) − x_k‖ ≤ p (t − t_k) e^{l (t − t_k)}`` reaches ``h`` no earlier than
``w̃(h) = W(l h/p)/l`` (the time-invariant special case, :func:`lambert_time`), and
for ``ε̄_m ≥ h`` the concavity of W gives the sufficient condition (E:bd)

    ``sup_k (Δ_k + Δ_{k−1}) ≤ W(l ε̄_m/p_m)/(l ε̄_m) · h``  (:func:`delay_bound`).

Making it a guarantee.  The paper does not say how the event generator must behave
under delay; firing at ``‖x_e − x_k‖ = h`` and then waiting ``Δ`` for the new input
overshoots ``h``.  :class:`DelayTolerantTrigger` fires early instead, at the radius
``h_Δ = (h + p/l) e^{−l Δ̄} − p/l`` from which the worst-case growth
``ż ≤ l z + p`` (``z = ‖x_e − x_k‖``) cannot pass ``h`` within the largest delay
``Δ̄``.  Reaching ``h_Δ`` from 0 takes at least ``ln(1 + l h/p)/l − Δ̄``, so when
``2 Δ̄ ≤ ln(1 + l h/p)/l`` every sample arrives before the next event is due (the
paper's ``t_k ≥ t_{k−1} + Δ_{k−1}``) and the state-difference condition holds for the
input actually applied at all times.  Since ``W(y) ≤ ln(1 + y)``, delays within the
paper's bound (E:bd) with ``Δ̄ = bound/2`` satisfy this: the paper's bound is sufficient
for this trigger.  The growth constants ``l, p`` must cover every input that can be
held, :func:`growth_bounds` takes them over a box.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy.special import lambertw

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import TriggerError
from ltlsyn.execution.triggers import EventFunction, radius_event
from ltlsyn.execution.tube import StateCoordinates, TubeCoordinates

__all__ = [
    "DelayModel",
    "ConstantDelay",
    "UniformDelay",
    "lambert_time",
    "DelayBound",
    "delay_bound",
    "GrowthBounds",
    "growth_bounds",
    "delay_tolerant_radius",
    "absorbable_delay",
    "DelayTolerantTrigger",
]

_STATE = StateCoordinates()


def _nonnegative(value: Any, name: str, where: str, *, positive: bool = False) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise TriggerError(f"{where}: {name} = {value!r} is not a number") from None
    if not np.isfinite(out) or out < 0.0 or (positive and out == 0.0):
        raise TriggerError(
            f"{where}: {name} = {out} must be finite and {'>' if positive else '≥'} 0"
        )
    return out


class DelayModel(Protocol):
    """Transmission delays of the samples: a fresh stream of delays per run."""

    def sampler(self) -> Callable[[], float]: ...  # noqa: D102


@dataclass(frozen=True, kw_only=True)
class ConstantDelay:
    """Every sample is delayed by the same ``delay ≥ 0``.

    Examples
    --------
    >>> draw = ConstantDelay(delay=0.01).sampler()
    >>> draw(), draw()
    (0.01, 0.01)
    """

    delay: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "delay", _nonnegative(self.delay, "delay", "ConstantDelay"))

    @property
    def max_delay(self) -> float:
        """The largest delay the model produces."""
        return self.delay

    def sampler(self) -> Callable[[], float]:
        """A stream of delays for one run."""
        value = self.delay
        return lambda: value


@dataclass(frozen=True, kw_only=True)
class UniformDelay:
    """Random delays, independent and uniform on ``[low, high]``, from a seed.

    Each :meth:`sampler` call restarts the stream from ``seed``, so a run is
    reproducible.

    Examples
    --------
    >>> model = UniformDelay(high=0.1, seed=3)
    >>> a, b = model.sampler(), model.sampler()
    >>> [a() for _ in range(3)] == [b() for _ in range(3)]
    True
    """

    high: float
    low: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        where = "UniformDelay"
        object.__setattr__(self, "high", _nonnegative(self.high, "high", where))
        object.__setattr__(self, "low", _nonnegative(self.low, "low", where))
        if self.low > self.high:
            raise TriggerError(f"{where}: low = {self.low} exceeds high = {self.high}")
        if not isinstance(self.seed, int | np.integer):
            raise TriggerError(f"{where}: seed = {self.seed!r} must be an integer")

    @property
    def max_delay(self) -> float:
        """The largest delay the model produces."""
        return self.high

    def sampler(self) -> Callable[[], float]:
        """A reproducible stream of delays for one run."""
        rng = np.random.default_rng(int(self.seed))
        low, high = self.low, self.high
        return lambda: float(rng.uniform(low, high))


def lambert_time(eps_bar: float, l: float, p: float) -> float:  # noqa: E741 - paper's symbol
    """``w̃(ε̄) = W(l ε̄/p)/l``: the time ``τ`` with ``p τ e^{l τ} = ε̄``.

    The time-invariant special case of eq. (E:w); ``l = 0`` gives ``ε̄/p``.

    Parameters
    ----------
    eps_bar : float
        ``ε̄ ≥ 0``.
    l : float
        Growth rate ``l ≥ 0``.
    p : float
        Speed ``p > 0``.

    Examples
    --------
    >>> import math
    >>> tau = lambert_time(0.1, 2.0, 1.0)
    >>> round(1.0 * tau * math.exp(2.0 * tau), 12)
    0.1
    """
    where = "lambert_time"
    eps_bar = _nonnegative(eps_bar, "eps_bar", where)
    l = _nonnegative(l, "l", where)  # noqa: E741
    p = _nonnegative(p, "p", where, positive=True)
    # W(y)/l with y = l ε̄/p, written as (ε̄/p)·e^{−W(y)} (W(y) e^{W(y)} = y) so that a
    # tiny l does not lose precision; l = 0 gives ε̄/p
    return eps_bar / p * math.exp(-float(lambertw(l * eps_bar / p).real))


@dataclass(frozen=True, kw_only=True)
class DelayBound:
    """The delay bound (E:bd) and the numbers it came from.

    Attributes
    ----------
    bound : float
        ``W(l ε̄_m/p_m)/(l ε̄_m) · h``: the allowed ``sup_k (Δ_k + Δ_{k−1})``.
    h, l, p_m, eps_bar_m : float
        The radius ``h(ε)``, growth rate, speed bound and ``ε̄_m ≥ h`` used.
    w_tilde : float
        ``w̃(h) = W(l h/p_m)/l`` (≥ ``bound``; equal when ``ε̄_m = h``).
    """

    bound: float
    h: float
    l: float  # noqa: E741 - the paper's symbol
    p_m: float
    eps_bar_m: float
    w_tilde: float

    @property
    def per_sample(self) -> float:
        """``bound / 2``: a per-sample delay cap that keeps every ``Δ_k + Δ_{k−1}`` in bound."""
        return 0.5 * self.bound


def delay_bound(h: float, l: float, p_m: float, *, eps_bar_m: float | None = None) -> DelayBound:  # noqa: E741
    """The sufficient delay bound (E:bd): ``sup_k (Δ_k + Δ_{k−1}) ≤ W(l ε̄_m/p_m)/(l ε̄_m)·h``.

    Parameters
    ----------
    h : float
        ``h(ε) > 0``, the state-difference radius (Proposition "sufficiency" or ε1/κ).
    l : float
        ``l = L_f^0 + Σ L_f^i |γ_i| ≥ 0``.
    p_m : float
        ``p_m > 0``, a bound on the speed ``‖f0 + Σ f_i γ_i‖`` at the samples.
    eps_bar_m : float, optional
        ``ε̄_m ≥ h`` (default ``h``, the tightest).  ``l = 0`` gives ``h/p_m``.

    Examples
    --------
    >>> b = delay_bound(0.02, 1.0, 2.0)
    >>> b.bound == b.w_tilde
    True
    >>> delay_bound(0.02, 1.0, 2.0, eps_bar_m=0.2).bound < b.bound
    True
    """
    where = "delay_bound"
    h = _nonnegative(h, "h", where, positive=True)
    l = _nonnegative(l, "l", where)  # noqa: E741
    p_m = _nonnegative(p_m, "p_m", where, positive=True)
    eps_bar_m = (
        h if eps_bar_m is None else _nonnegative(eps_bar_m, "eps_bar_m", where, positive=True)
    )
    if eps_bar_m < h:
        raise TriggerError(f"{where}: eps_bar_m = {eps_bar_m} must be ≥ h = {h}")
    # W(y)/(l ε̄_m)·h with y = l ε̄_m/p_m equals (h/p_m)·e^{−W(y)}: stable for small l
    bound = h / p_m * math.exp(-float(lambertw(l * eps_bar_m / p_m).real))
    return DelayBound(
        bound=bound, h=h, l=l, p_m=p_m, eps_bar_m=eps_bar_m, w_tilde=lambert_time(h, l, p_m)
    )


@dataclass(frozen=True, kw_only=True)
class GrowthBounds:
    """``l`` and ``p`` of the delay analysis: ``‖ẋ_e‖ ≤ l ‖x_e − x_k‖ + p``.

    Attributes
    ----------
    l : float
        ``L_f^0 + Σ_i L_f^i max|γ_i|``.
    p : float
        ``max ‖f0(x) + Σ_i f_i(x) γ_i(x')‖`` over sample points ``x`` and held inputs
        ``γ(x')``.
    estimated : bool
        True when the maxima were taken over grid points (see :func:`growth_bounds`).
    note : str
        How they were obtained.
    """

    l: float  # noqa: E741 - the paper's symbol
    p: float
    estimated: bool = True
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "l", _nonnegative(self.l, "l", "GrowthBounds"))
        object.__setattr__(self, "p", _nonnegative(self.p, "p", "GrowthBounds", positive=True))


def growth_bounds(
    dyn: Dynamics, law: Law, lo: Any, hi: Any, *, t: float = 0.0, grid: int = 7
) -> GrowthBounds:
    """``l`` and ``p`` over the box ``[lo, hi]`` for the delay analysis.

    ``l = L_f^0 + Σ L_f^i max|γ_i|`` from ``dyn.lipschitz(lo, hi)`` and the largest
    inputs on the grid; ``p = max ‖f0(x) + f(x) γ(x')‖`` over all pairs of grid points
    (``x'`` ranges too because the held input may be an older sample's).  The grid
    (``grid`` points per axis, vertices included) makes these estimates; for affine
    dynamics with an affine law the maxima of these convex functions lie at vertices,
    so they are exact.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(f0=lambda t, x: -x, f=lambda t, x: np.eye(1),
    ...                       lipschitz=lambda lo, hi: SimpleNamespace(f0=1.0, f=(0.0,)))
    >>> law = lambda x: -np.asarray(x)
    >>> g = growth_bounds(dyn, law, [-1.0], [1.0], grid=3)
    >>> g.l, g.p
    (1.0, 2.0)
    """
    lo = np.asarray(lo, dtype=float).reshape(-1)
    hi = np.asarray(hi, dtype=float).reshape(-1)
    if lo.shape != hi.shape or np.any(lo > hi):
        raise TriggerError("growth_bounds: lo and hi must have equal length and lo ≤ hi")
    if grid < 2:
        raise TriggerError("growth_bounds: grid must be ≥ 2 (it includes the vertices)")
    points = np.array(
        list(itertools.product(*[np.linspace(a, b, grid) for a, b in zip(lo, hi, strict=True)]))
    )
    drift = np.array([np.asarray(dyn.f0(t, x), dtype=float) for x in points])
    fields = np.array([np.asarray(dyn.f(t, x), dtype=float) for x in points])
    inputs = np.array([np.asarray(law(x), dtype=float).reshape(-1) for x in points])
    lip = dyn.lipschitz(lo, hi)
    u_max = np.max(np.abs(inputs), axis=0)
    l_val = float(lip.f0) + float(np.dot(np.asarray(lip.f, dtype=float), u_max))
    speeds = drift[:, None, :] + np.einsum("anm,bm->abn", fields, inputs)
    p_val = float(np.max(np.linalg.norm(speeds, axis=2)))
    if p_val == 0.0:
        raise TriggerError("growth_bounds: the closed loop does not move on the box (p = 0)")
    return GrowthBounds(
        l=l_val,
        p=p_val,
        estimated=True,
        note=f"maxima over a {grid}-per-axis grid of [{lo.tolist()}, {hi.tolist()}] and held "
        "inputs of the law on it; exact for affine dynamics and laws",
    )


def delay_tolerant_radius(h: float, l: float, p: float, max_delay: float) -> float:  # noqa: E741
    """``h_Δ = (h + p/l) e^{−l Δ̄} − p/l`` (``h − p Δ̄`` when ``l = 0``).

    The radius from which ``ż ≤ l z + p`` cannot pass ``h`` within ``Δ̄``; ≤ 0 when
    ``Δ̄ ≥ ln(1 + l h/p)/l``, i.e. no trigger can absorb such a delay.

    Examples
    --------
    >>> round(delay_tolerant_radius(0.1, 0.0, 1.0, 0.02), 12)
    0.08
    """
    # (h + p/l) e^{−lΔ} − p/l = h e^{−lΔ} − p Δ (1 − e^{−lΔ})/(lΔ), stable for small l
    return h * math.exp(-l * max_delay) - p * max_delay * _one_minus_exp_ratio(l * max_delay)


def _one_minus_exp_ratio(x: float) -> float:
    """``(1 − e^{−x})/x`` for ``x ≥ 0`` (1 at 0), without cancellation."""
    if x < 1e-8:
        return 1.0 - 0.5 * x
    return -math.expm1(-x) / x


def absorbable_delay(h: float, l: float, p: float) -> float:  # noqa: E741 - paper's symbol
    """``ln(1 + l h/p)/l`` (``h/p`` if ``l = 0``): least time for ``ż ≤ l z + p`` to reach ``h``.

    A :class:`DelayTolerantTrigger` absorbs every per-sample delay up to half of it.

    Examples
    --------
    >>> absorbable_delay(0.1, 0.0, 2.0)
    0.05
    """
    y = l * h / p
    return h / p * (math.log1p(y) / y if y > 1e-12 else 1.0 - 0.5 * y)


@dataclass(frozen=True, kw_only=True)
class DelayTolerantTrigger:
    """A state-difference (or κ) trigger that fires early enough to absorb delays.

    Fires when ``‖x_e − x_k‖`` reaches ``h_Δ`` (:func:`delay_tolerant_radius`) instead
    of ``h``; with every delay ``≤ max_delay`` and ``2·max_delay ≤ ln(1 + l h/p)/l``
    (implied by the paper's bound (E:bd), see the module docstring) the held input's
    state difference never exceeds ``h``.

    Parameters
    ----------
    trigger : StateDifferenceTrigger or KappaTrigger
        Any trigger with ``radius_function``.
    max_delay : float
        ``Δ̄ ≥ 0``, the largest delay to absorb.
    growth : GrowthBounds
        ``l`` and ``p`` (see :func:`growth_bounds`).

    Examples
    --------
    >>> import numpy as np
    >>> from ltlsyn.execution import KappaTrigger
    >>> base = KappaTrigger(threshold=0.1, kappa=1.0)
    >>> trig = DelayTolerantTrigger(trigger=base, max_delay=0.02, growth=GrowthBounds(l=0.0, p=1.0))
    >>> round(trig.event_function(None, None, 0.0, np.zeros(2))(0.0, np.zeros(2)), 12)
    0.08
    """

    trigger: Any
    max_delay: float
    growth: GrowthBounds
    name: str = "delay_tolerant"

    def __post_init__(self) -> None:
        if not hasattr(self.trigger, "radius_function"):
            raise TriggerError(
                "DelayTolerantTrigger: the trigger has no state-difference radius; wrap a "
                "StateDifferenceTrigger or a KappaTrigger"
            )
        object.__setattr__(
            self, "max_delay", _nonnegative(self.max_delay, "max_delay", "DelayTolerantTrigger")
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
        """Bind to the sample: ``g(s, y) = h_Δ(s) − ‖y − x_k‖``."""
        x_k = np.array(x, dtype=float)
        radius = self.trigger.radius_function(dyn, law, t, x_k, coordinates=coordinates)
        l, p, delay = self.growth.l, self.growth.p, self.max_delay  # noqa: E741
        start = delay_tolerant_radius(radius(t), l, p, delay)
        if start <= 0.0:
            limit = absorbable_delay(radius(t), l, p)
            raise TriggerError(
                f"DelayTolerantTrigger: max_delay = {delay:.4g} cannot be absorbed at t = {t:.6g}, "
                f"x = {x_k.tolist()}: the radius h = {radius(t):.4g} is reached within "
                f"{limit:.4g} in the worst case; lower the delay or ε"
            )

        return radius_event(lambda s: delay_tolerant_radius(radius(s), l, p, delay), x_k)

    def describe(self) -> str:
        """One line: the wrapped trigger and the delay it absorbs."""
        return f"{self.trigger.describe()}, tolerant of delays ≤ {self.max_delay:.4g}"
