"""The triggers of a route segment: their bounds, the dynamic δ-trigger, the oracle.

For a segment executed by its route law (:mod:`ltlsyn.execution.routes`), the tube
error obeys ``d‖e‖/dt ≤ M(x_e) ‖e‖ + ‖δ‖`` while ``‖e‖ ≤ ε`` (``M`` the law's
log-norm bound around the cell of ``x_e``).  :class:`SegmentBounds` holds what the
triggers need of a segment: the restart offset ``η₀``, the time bound ``T`` and the
amplification ``R = exp(Σ_i M_i⁺ T_i)`` over its route, so that
``‖e‖ ≤ R (η₀ + ∫‖δ‖)``.  :func:`route_trigger` builds the trigger of a
:class:`~ltlsyn.execution.TriggerDesign` for one segment; the proofs are in
docs/route_laws.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import SimulationError, TriggerError
from ltlsyn.execution.lyapunov import HorizonGain
from ltlsyn.execution.trigger_design import TriggerDesign, kappa_trigger, state_difference_trigger
from ltlsyn.execution.triggers import DeltaTrigger, EventFunction, PeriodicTrigger, Trigger
from ltlsyn.execution.tube import StateCoordinates, TubeCoordinates
from ltlsyn.options import TriggerKind
from ltlsyn.planning.segments import SAFETY

_STATE = StateCoordinates()

__all__ = [
    "SAFETY",
    "SegmentBounds",
    "RemainingTime",
    "DynamicDeltaTrigger",
    "OracleTrigger",
    "route_trigger",
    "delta_norm",
]


@dataclass(frozen=True, kw_only=True)
class SegmentBounds:
    """What a trigger needs to know about one executed segment.

    Attributes
    ----------
    eps : float
        The tube radius ε.
    restart_offset : float
        ``η₀ = ‖x(t_s) − x_e(t_s)‖`` at the segment's start.
    time_bound : float
        ``T``: the hand-over happens within ``T`` of the start.
    amplification : float
        ``R ≥ 1``: ``‖e(t)‖ ≤ R (η₀ + ∫_{t_s}^t ‖δ‖)`` while ``‖e‖ ≤ ε``.
    log_norm : float
        The largest log-norm bound over the segment's cells and halo.
    start : float
        ``t_s``.
    """

    eps: float
    restart_offset: float
    time_bound: float
    amplification: float
    log_norm: float
    start: float

    @property
    def budget(self) -> float:
        """``ε'/R − η₀``: what ``∫‖δ‖`` may reach over the segment (``ε' = (1 − SAFETY) ε``)."""
        return (1.0 - SAFETY) * self.eps / self.amplification - self.restart_offset


@dataclass(frozen=True, kw_only=True, eq=False)
class RemainingTime:
    """What the event generator knows of the reference's progress: a bound on its time left.

    ``table[c]`` bounds the reference's time to the hand-over while ``x_e``'s tube
    point is in cell ``c`` and ``‖e‖ ≤ ε'``: the largest remaining time bound
    (Habets–van Schuppen's, summed along the rest of the route) over the route
    cells within ``ε'`` of ``c`` (docs/route_laws.md §7).  At each sample the
    generator takes ``R_k = min(R_{k−1} − (t_k − t_{k−1}), table[c(x_k)])`` and
    uses ``R_k − (s − t_k)`` until the next: a bound that never rises, which is
    what the dynamic trigger's proof needs.

    Parameters
    ----------
    table : mapping of int to float
        Cell → time bound; cells not in it give no information.
    locate : callable
        ``x → `` the cell of its tube point.
    start, total : float
        The segment's start ``t_s`` and time bound ``T``.
    """

    table: Mapping[int, float]
    locate: Callable[[np.ndarray], int]
    start: float
    total: float
    _memory: list[float] = field(default_factory=list, repr=False)

    def at_sample(self, t: float, x: np.ndarray) -> float:
        """``R_k`` for a sample ``x`` at ``t`` (and remember it)."""
        if self._memory:
            last_t, last_bound = self._memory
        else:
            last_t, last_bound = self.start, self.total
        bound = min(last_bound - (t - last_t), self.table.get(int(self.locate(x)), math.inf))
        self._memory[:] = [t, bound]
        return bound


def delta_norm(
    dyn: Dynamics, law: Law, coords: TubeCoordinates, u_k: np.ndarray, s: float, y: np.ndarray
) -> float:
    """``‖δ(s)‖ = ‖Σ_i g_i(s, y) (u_k,i − γ_i(y))‖`` in tube coordinates, at ``x_e = y``."""
    delta = coords.input_fields(dyn, s, y) @ (u_k - np.asarray(law(y), dtype=float).reshape(-1))
    return math.sqrt(float(delta @ delta))


@dataclass(frozen=True, kw_only=True)
class DynamicDeltaTrigger:
    """The dynamic δ-trigger: the threshold on ``‖δ‖`` grows while the error bound is far below ε.

    The event generator integrates ``η̇ = M(x_e) η + ‖δ‖`` (the right-hand side of
    Proposition "pr:e" for the route law, ``η ≥ ‖e‖``) and ``I = ∫‖δ‖``, and
    generates an event when ``‖δ‖`` reaches ``θ``:

    * if the law contracts around the route (every ``M ≤ −λ < 0``):
      ``θ = λ ε' + κ (ε' − η)``.  Then ``η̇ ≤ (λ + κ)(ε' − η)``: ``η ≤ ε'`` is invariant;
    * otherwise, with a reserve ``ν = B / (2T)`` of the segment's budget ``B`` for
      each second of its time bound ``T``: ``θ = ν + κ W`` with the excess
      ``W = B − I − ν T_rem`` (``T_rem`` what is left of ``T``).  Then
      ``Ẇ ≥ −κ W``, so ``W > 0`` and ``I < B`` up to the time bound, and
      ``‖e‖ ≤ R (η₀ + I) < ε'``.  When the amplification ``R`` is 1 (no cell
      expands), ``η`` replaces ``η₀ + I`` (it is tighter where cells contract).

    Both allow a large ``‖δ‖`` while the bound is far from ε, where the static
    trigger of eq. (E:event) keeps ``‖δ‖ ≤ ε1`` throughout.  Proofs in
    docs/route_laws.md.

    Parameters
    ----------
    bounds : SegmentBounds
    n : int
        The state dimension (``η`` and ``I`` follow ``x`` and ``x_e`` in the
        simulator's state).
    gain : float
        ``κ`` (1/s).
    remaining : RemainingTime, optional
        When given, ``T_rem`` is ``min(t_s + T − s, R_k − (s − t_k))``: the excess
        grows as the route is left behind faster than its time bound assumed.
    """

    #: the tube bound is proven for all time (with its constants, without delays)
    proves_tube = True

    bounds: SegmentBounds
    n: int
    gain: float = 2.0
    remaining: RemainingTime | None = None
    name: str = "dynamic_delta"

    @property
    def contracting(self) -> bool:
        """Whether the invariance rule applies (``M ≤ −λ < 0`` everywhere)."""
        return self.bounds.log_norm < 0.0

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """Bind to the sample ``x`` at ``t``: ``g(s, z) = θ(s, z) − ‖δ(s)‖``."""
        u_k = np.asarray(law(np.asarray(x, dtype=float)), dtype=float).reshape(-1)
        b, n, kappa = self.bounds, self.n, self.gain
        top = (1.0 - SAFETY) * b.eps
        end = b.start + b.time_bound
        if self.contracting:
            lam = -b.log_norm

            def theta(s: float, z: np.ndarray) -> float:
                return lam * top + kappa * (top - float(z[2 * n]))

        else:
            reserve = b.budget / (2.0 * b.time_bound)
            plain = b.amplification <= 1.0
            t_k = float(t)
            left = (
                self.remaining.at_sample(t_k, np.asarray(x, dtype=float))
                if self.remaining is not None
                else math.inf
            )

            def theta(s: float, z: np.ndarray) -> float:
                rest = max(min(end - s, left - (s - t_k)), 0.0)
                used = float(z[2 * n]) - b.restart_offset if plain else float(z[2 * n + 1])
                return reserve + kappa * (b.budget - used - reserve * rest)

        def g(s: float, z: np.ndarray) -> float:
            return theta(s, z) - delta_norm(dyn, law, coordinates, u_k, s, z[n : 2 * n])

        return EventFunction.pointwise(g, on_state=True)

    def describe(self) -> str:
        """One line: kind and its regime."""
        b = self.bounds
        if self.contracting:
            return f"dynamic delta trigger, contraction {-b.log_norm:.3g}"
        return f"dynamic delta trigger, budget {b.budget:.3g} over {b.time_bound:.3g} s"


@dataclass(frozen=True, kw_only=True)
class OracleTrigger:
    """Samples when the true error to the simulated reference reaches a rising line.

    The event generator integrates the reference itself and knows the plant's state
    exactly, which no real generator does.  It samples when ``‖e(t)‖`` has reached
    ``ℓ(t) = ℓ₀ + (ε' − ℓ₀) (t − t_s) / T`` (``ℓ₀ = max(η₀, ε'/2)``: the budget spread
    over the segment's time bound as the dynamic trigger spreads it, but on the
    exact error instead of a bound of it) and the held input is off by at least the
    line's slope, ``‖δ‖ ≥ ν = (ε' − ℓ₀)/T``.  The second condition keeps it from
    sampling where sampling cannot help (where the law expands, ``‖e‖`` grows with
    ``δ = 0``): a sample resets ``δ`` to 0, and ``‖δ‖`` must regrow to ``ν`` before
    the next, so events are separated.  No guarantee under model error; it is what
    the benchmarks compare every trigger against.

    Parameters
    ----------
    bounds : SegmentBounds
    n : int
        The state dimension.
    """

    #: the oracle samples by the true error; nothing is proven about the tube after a run
    proves_tube = False

    bounds: SegmentBounds
    n: int
    name: str = "oracle"

    def _low(self) -> float:
        top = (1.0 - SAFETY) * self.bounds.eps
        return min(max(self.bounds.restart_offset, 0.5 * top), top)

    @property
    def slope(self) -> float:
        """``ν``: the line's slope, the least ``‖δ‖`` at which the oracle samples."""
        b = self.bounds
        top = (1.0 - SAFETY) * b.eps
        span = max(top - self._low(), 0.5 * top)
        return span / b.time_bound if b.time_bound > 0 else span

    def level(self, s: float) -> float:
        """``ℓ(s)``, the error at which the oracle samples."""
        b = self.bounds
        top = (1.0 - SAFETY) * b.eps
        low = self._low()
        frac = (s - b.start) / b.time_bound if b.time_bound > 0 else 1.0
        return low + (top - low) * min(max(frac, 0.0), 1.0)

    def event_function(
        self,
        dyn: Dynamics,
        law: Law,
        t: float,
        x: np.ndarray,
        *,
        coordinates: TubeCoordinates = _STATE,
    ) -> EventFunction:
        """``g(s, z) = max(ℓ(s) − ‖φ(x) − φ(x_e)‖, ν − ‖δ(s)‖)`` (``φ``: tube coordinates)."""
        n, cmap = self.n, coordinates.map
        u_k = np.asarray(law(np.asarray(x, dtype=float)), dtype=float).reshape(-1)
        slope = self.slope

        def g(s: float, z: np.ndarray) -> float:
            d = cmap(z[:n]) - cmap(z[n : 2 * n])
            gap = self.level(s) - math.sqrt(float(d @ d))
            return max(gap, slope - delta_norm(dyn, law, coordinates, u_k, s, z[n : 2 * n]))

        return EventFunction.pointwise(g, on_state=True)

    def describe(self) -> str:
        """One line: kind and its line."""
        b = self.bounds
        line = f"{self.level(b.start):.3g} over {b.time_bound:.3g} s"
        return f"oracle trigger, error line from {line}"


def route_trigger(
    design: TriggerDesign,
    bounds: SegmentBounds,
    dyn: Dynamics,
    law: Law,
    coords: TubeCoordinates,
    *,
    remaining: RemainingTime | None = None,
) -> Trigger:
    """The trigger of ``design`` for one segment (see the module docstring).

    The static triggers get ``ε1 = B / T`` (``‖δ‖ ≤ ε1`` keeps ``∫‖δ‖ ≤ B``), or,
    when the log-norm bound is negative everywhere (``μ ≤ −λ < 0``, the law
    contracts), the larger of that and ``λ ε'`` (``d‖e‖/dt ≤ −λ‖e‖ + ‖δ‖`` keeps
    ``‖e‖ ≤ ε'`` — the paper's ``ε1 = c1c3/(c2c4) ε`` with ``V = ‖e‖²``).
    """
    n = int(dyn.n)
    kind = design.kind
    if kind is TriggerKind.PERIODIC:
        assert design.period is not None
        return PeriodicTrigger(period=float(design.period), eps=bounds.eps)
    budget = bounds.budget
    if budget <= 0.0:
        raise SimulationError(
            f"the segment starting at t = {bounds.start:.6g} cannot keep the tube: the "
            f"restart offset {bounds.restart_offset:.3g} times the amplification "
            f"{bounds.amplification:.3g} of its law exceeds eps = {bounds.eps:g}; lower eps "
            "or refine the abstraction"
        )
    if kind is TriggerKind.ORACLE:
        return OracleTrigger(bounds=bounds, n=n)
    if kind is TriggerKind.DYNAMIC_DELTA:
        return DynamicDeltaTrigger(bounds=bounds, n=n, remaining=remaining)
    eps1 = budget / bounds.time_bound if bounds.time_bound > 0 else math.inf
    note = f"eps1 = budget {budget:.3g} / time bound {bounds.time_bound:.3g}"
    if bounds.log_norm < 0.0 and bounds.restart_offset <= (1 - SAFETY) * bounds.eps:
        contraction = -bounds.log_norm * (1.0 - SAFETY) * bounds.eps
        if contraction > eps1:
            eps1, note = contraction, f"eps1 = lambda eps, lambda = {-bounds.log_norm:.3g}"
    if not math.isfinite(eps1):
        eps1 = budget
    constants = HorizonGain(
        gain=bounds.eps / eps1,
        horizon=max(bounds.time_bound, 1e-12),
        log_norm=bounds.log_norm,
        note=note,
    )
    if kind is TriggerKind.DELTA:
        return DeltaTrigger(threshold=eps1, eps=bounds.eps, constants=constants)
    if kind is TriggerKind.STATE_DIFFERENCE:
        return state_difference_trigger(
            dyn,
            law,
            bounds.eps,
            constants=constants,
            lo=design.lo,
            hi=design.hi,
            coordinates=coords,
        )
    if kind is TriggerKind.KAPPA:
        return kappa_trigger(
            dyn,
            law,
            bounds.eps,
            constants=constants,
            lo=design.lo,
            hi=design.hi,
            coordinates=coords,
        )
    raise TriggerError(f"route_trigger: no route trigger for kind {kind!r}")
