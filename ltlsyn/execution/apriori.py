"""The a priori sampling period: the period a segmented plan's own bounds guarantee.

The periodic baseline (:mod:`ltlsyn.execution.baseline`) finds, by simulation, the
period that keeps the *measured* tube error.  This module gives the period that is
*proven*, before any run, to keep the tube with the same constants the route
triggers use (docs/route_laws.md §8, "Periodic sampling"):

* between samples the held-input error ``δ`` grows at most linearly,
  ``‖δ(t_k + τ)‖ ≤ c τ`` (:func:`held_input_rate`);
* on a segment with time bound ``T`` and amplification ``R`` (the worst over the
  cells its reference may start in) and restart offset ``η₀``, sampling every
  ``h`` from its start gives ``∫‖δ‖ ≤ ⌈T/h⌉ c h²/2 ≤ c h (T + h)/2``, so
  ``‖e‖ ≤ R (η₀ + c h (T + h)/2)``; where the law contracts at rate ``λ`` and
  ``c h ≤ λ ε'``, ``‖e‖ ≤ max(η₀, c h / λ)``;
* the next segment's restart offset is at most that bound, so one pass over the
  executed segments decides whether ``h`` keeps every ``‖e‖ ≤ ε'``
  (:func:`segment_offsets`), and :func:`a_priori_period` bisects for the largest
  such ``h``.

The rate ``c`` is exact (a bound, not an estimate) for the systems route laws
run on: an affine system ``ẋ = Ax + Bu + c₀`` and the unicycle through its
look-ahead point, both with a :class:`~abstraction.dynamics.PiecewiseAffineLaw`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.dynamics.laws import Law, UnicycleLaw
from abstraction.dynamics.piecewise import PiecewiseAffineLaw
from abstraction.dynamics.systems import Affine, Dynamics, Unicycle
from ltlsyn.execution.route_triggers import SAFETY
from ltlsyn.execution.routes import route_law, segment_legs
from ltlsyn.planning.segments import SegmentedPlan

__all__ = [
    "held_input_rate",
    "SegmentSampling",
    "segment_sampling",
    "segment_offsets",
    "a_priori_period",
    "a_priori_events",
]


def _spectral_lipschitz(law: PiecewiseAffineLaw, cells: Any) -> float:
    """``max_c ‖K_c‖₂`` over ``cells`` (all when None): a Lipschitz constant there.

    On a convex union of cells a continuous law, affine on each, has increments
    bounded piece by piece along any segment; outside the mesh domain it is
    evaluated at the (non-expansive) projection.
    """
    K = law.K if cells is None else law.K[np.asarray(cells, dtype=np.int64)]
    return float(np.linalg.norm(K, ord=2, axis=(1, 2)).max())


def _vertex_inputs(law: PiecewiseAffineLaw, cells: Any) -> np.ndarray:
    """The vertex inputs of ``cells`` (all when None): their hull holds the law's values there."""
    if cells is None:
        return np.asarray(law.vertex_inputs)
    verts = np.unique(np.asarray(law.mesh.simplices)[np.asarray(cells, dtype=np.int64)])
    return np.asarray(law.vertex_inputs)[verts]


def held_input_rate(
    dyn: Dynamics, law: Law, *, lo: Any, hi: Any, cells: Any = None
) -> float | None:
    """``c`` with ``‖δ(t_k + τ)‖ ≤ c τ`` while ``x_e`` stays in the box ``[lo, hi]``.

    ``δ`` is the held-input error in tube coordinates (as the triggers see it,
    :func:`~ltlsyn.execution.route_triggers.delta_norm`).  With ``cells``, the
    law's constants are taken over those mesh cells only: valid while the tube
    point of ``x_e`` (and of the sample) stays in them, as it does in a route's
    region (its cells and their ε-halo) while the tube holds.

    * Affine ``ẋ = Ax + Bu + c₀`` with a piecewise-affine law ``γ`` (``L = max_c
      ‖K_c‖₂``): ``δ = B (u_k − γ(x_e))``, so ``‖δ‖ ≤ ‖B‖₂ L ‖x_e − x_k‖`` and
      ``‖x_e − x_k‖ ≤ F τ`` with ``F = max ‖A x + c₀ + B u‖`` over the box's corners
      and the law's vertex inputs (a convex function of ``(x, u)`` is largest at an
      extreme point, and ``γ`` takes values in the hull of its vertex inputs).
    * The unicycle with look-ahead ``l`` under a :class:`~abstraction.dynamics.UnicycleLaw`
      whose point law ``w`` has vertex inputs of norm ≤ ``W`` and constant ``L``:
      ``δ = R(θ − θ_k) w(p_k) − w(p)``, so ``‖δ‖ ≤ |θ − θ_k| W + L ‖p − p_k‖``; with
      the input held, ``‖ṗ‖ = ‖w(p_k)‖ ≤ W`` and ``|θ̇| = |ω_k| ≤ W / l``, hence
      ``c = (L + W / l) W``.

    Returns None for other systems or laws (no bound derived).

    Examples
    --------
    >>> from abstraction.dynamics import PiecewiseAffineLaw, single_integrator
    >>> from types import SimpleNamespace
    >>> mesh = SimpleNamespace(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
    ...                        simplices=[[0, 1, 2], [1, 3, 2]],
    ...                        neighbours=[[1, -1, -1], [-1, 0, -1]])
    >>> law = PiecewiseAffineLaw(mesh=mesh, vertex_inputs=[[0, 0], [1, 0], [0, 0], [1, 0]],
    ...                          domain_A=[[1, 0], [-1, 0], [0, 1], [0, -1]], domain_b=[1, 0, 1, 0])
    >>> held_input_rate(single_integrator(2, 1.0), law, lo=[0, 0], hi=[1, 1])
    1.0
    """
    if isinstance(dyn, Unicycle) and isinstance(law, UnicycleLaw):
        point = law.point_law
        if not isinstance(point, PiecewiseAffineLaw):
            return None
        W = float(np.linalg.norm(_vertex_inputs(point, cells), axis=1).max())
        return (_spectral_lipschitz(point, cells) + W / float(dyn.lookahead)) * W
    if isinstance(dyn, Affine) and isinstance(law, PiecewiseAffineLaw):
        A, B, c0 = np.asarray(dyn.A), np.asarray(dyn.B), np.asarray(dyn.c)
        lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        corners = np.array(list(itertools.product(*zip(lo_a, hi_a, strict=True))))
        drift = corners @ A.T + c0  # (2^n, n)
        pushes = np.unique(_vertex_inputs(law, cells), axis=0) @ B.T  # (V, n)
        speed = max(float(np.linalg.norm(d + pushes, axis=1).max()) for d in drift)
        return float(np.linalg.norm(B, ord=2)) * _spectral_lipschitz(law, cells) * speed
    return None


@dataclass(frozen=True, kw_only=True)
class SegmentSampling:
    """What periodic sampling of one executed segment must respect (worst cases).

    Attributes
    ----------
    rate : float
        ``c`` of :func:`held_input_rate` for the segment's law on its region.
    time_bound : float
        ``T``: the largest time bound over the cells its reference may start in.
    amplification : float
        ``R = exp(Σ M_i⁺ T_i)``, the largest over those cells.
    contraction : float
        ``λ > 0`` when the law contracts on the whole region (``M ≤ −λ``), else 0.
    """

    rate: float
    time_bound: float
    amplification: float
    contraction: float


def segment_sampling(
    plan: SegmentedPlan,
    dyn: Dynamics,
    *,
    eps: float,
    laps: int,
    lo: Any,
    hi: Any,
    stay_time: float,
) -> list[SegmentSampling] | None:
    """One :class:`SegmentSampling` per executed segment, in order; None without a rate.

    A segment after the first may start in any of its predecessor's hand-over
    cells (its entry cells and target; the next segment's first cell after a
    stay), so ``T`` and ``R`` are the largest over those.
    """
    order = plan.unroll(laps)
    lo_e = np.asarray(lo, dtype=float) - eps
    hi_e = np.asarray(hi, dtype=float) + eps
    cache: dict[int, tuple[float, dict[int, float], float]] = {}
    out: list[SegmentSampling] = []
    starts: list[int] = [order[0].cells[0]] if order else []
    for pos, seg in enumerate(order):
        cert = seg.certificate
        if seg.index not in cache:
            rate = held_input_rate(dyn, route_law(cert, dyn), lo=lo_e, hi=hi_e, cells=cert.region)
            if rate is None:
                return None
            local = {
                int(c): float(m) for c, m in zip(cert.region, cert.local_log_norms, strict=True)
            }
            cache[seg.index] = (rate, local, float(max(local.values())))
        rate, local, worst = cache[seg.index]
        candidates = [c for c in starts if c in seg.route or c in dict(cert.feeders)]
        T_max = R_max = 0.0
        for cell in candidates or [seg.cells[0]]:
            _, legs = segment_legs(seg, cell, stay_time)
            T_max = max(T_max, sum(T for _, T in legs))
            growth = sum(max(local[c], 0.0) * T for c, T in legs)
            R_max = max(R_max, math.exp(growth) if growth < 709.0 else math.inf)
        out.append(
            SegmentSampling(
                rate=rate,
                time_bound=T_max,
                amplification=R_max,
                contraction=-worst if worst < 0.0 else 0.0,
            )
        )
        if pos + 1 < len(order):
            handover = plan.handover(seg.index)
            starts = (
                [order[pos + 1].cells[0]]
                if handover.after_stay
                else [*handover.entry, handover.target]
            )
    return out


def segment_offsets(segments: list[SegmentSampling], h: float, eps: float) -> list[float] | None:
    """Bounds on each segment's restart offset under sampling every ``h``; None if one fails.

    The first offset is 0.  A segment keeps the tube when it contracts with
    ``c h ≤ λ ε'`` and ``η₀ ≤ ε'`` (then ``‖e‖ ≤ max(η₀, c h/λ)``), or when
    ``R (η₀ + c h (T + h)/2) ≤ ε'`` (that bound); the next offset is at most the
    bound (docs/route_laws.md §8).  The returned list has one more entry than
    ``segments``: the bound at the end.

    Examples
    --------
    >>> seg = SegmentSampling(rate=2.0, time_bound=3.0, amplification=1.0, contraction=0.0)
    >>> [round(x, 6) for x in segment_offsets([seg, seg], 0.01, 1.0)]
    [0.0, 0.0301, 0.0602]
    >>> segment_offsets([seg], 1.0, 1.0) is None
    True
    """
    top = (1.0 - SAFETY) * eps
    offset = 0.0
    out = [offset]
    for s in segments:
        if s.contraction > 0.0 and s.rate * h <= s.contraction * top and offset <= top:
            offset = max(offset, s.rate * h / s.contraction)
        else:
            offset = s.amplification * (offset + s.rate * h * (s.time_bound + h) / 2.0)
            if not offset <= top:
                return None
        out.append(offset)
    return out


def a_priori_period(segments: list[SegmentSampling], eps: float, *, rel_tol: float = 1e-6) -> float:
    """The largest ``h`` (to ``rel_tol``) with :func:`segment_offsets` keeping the tube.

    ``inf`` when every rate is 0; 0 when no period does (a segment's amplification
    alone breaks the tube).

    Examples
    --------
    >>> seg = SegmentSampling(rate=2.0, time_bound=3.0, amplification=1.0, contraction=0.0)
    >>> h = a_priori_period([seg], 0.1)
    >>> round(2.0 * h * (3.0 + h) / 2, 6) == round((1 - SAFETY) * 0.1, 6)
    True
    """
    if all(s.rate <= 0.0 for s in segments):
        return math.inf

    def keeps(h: float) -> bool:
        return segment_offsets(segments, h, eps) is not None

    h = 1.0 / max(s.rate for s in segments)
    if keeps(h):
        lo, hi = h, 2.0 * h
        while keeps(hi):
            if hi > 1e12:
                return math.inf
            lo, hi = hi, 2.0 * hi
    else:
        lo, hi = 0.5 * h, h
        while not keeps(lo):
            if lo < 1e-300:
                return 0.0
            lo, hi = 0.5 * lo, lo
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        if keeps(mid):
            lo = mid
        else:
            hi = mid
    return lo


def a_priori_events(legs: Any, h: float) -> int | None:
    """Events (initial sample excluded) of sampling every ``h`` over the legs of a run.

    A sample at each leg's start (none for a leg that hands over at once), then
    one per period: what the a priori schedule sends over a run of the same
    segments and durations.  None when ``h`` is not a positive period.
    """
    if not h > 0.0:
        return None
    if not math.isfinite(h):
        return sum(1 for i, leg in enumerate(legs) if i == 0 or leg.end > leg.start) - 1
    per_leg = (math.ceil((leg.end - leg.start) / h - 1e-12) for leg in legs)
    return sum(max(1 if i == 0 else 0, k) for i, k in enumerate(per_leg)) - 1
