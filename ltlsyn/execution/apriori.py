"""The a priori sampling period: the period a route segment's own bounds guarantee.

The periodic baseline (:mod:`ltlsyn.execution.baseline`) finds, by simulation, the
period that keeps the *measured* tube error.  This module gives the period that is
*proven* to keep the tube with the same constants the route triggers use
(docs/route_laws.md §8, "Periodic sampling"):

* between samples the held-input error ``δ`` grows at most linearly,
  ``‖δ(t_k + τ)‖ ≤ c τ`` (:func:`held_input_rate`);
* on a segment with budget ``B = ε'/R − η₀`` on ``∫‖δ‖`` and time bound ``T``
  (:class:`~ltlsyn.execution.route_triggers.SegmentBounds`), sampling every ``h``
  from the segment's start gives ``∫‖δ‖ ≤ ⌈T/h⌉ c h²/2 ≤ c h (T + h)/2``, so
  every ``h`` with ``c h (T + h) ≤ 2B`` keeps ``‖e‖ ≤ R (η₀ + ∫‖δ‖) ≤ ε'``;
  where the law contracts at rate ``λ``, ``c h ≤ λ ε'`` suffices too
  (:func:`a_priori_period`).

The rate ``c`` is exact (a bound, not an estimate) for the systems route laws
run on: an affine system ``ẋ = Ax + Bu + c₀`` and the unicycle through its
look-ahead point, both with a :class:`~abstraction.dynamics.PiecewiseAffineLaw`.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from abstraction.dynamics.laws import Law, UnicycleLaw
from abstraction.dynamics.piecewise import PiecewiseAffineLaw
from abstraction.dynamics.systems import Affine, Dynamics, Unicycle
from ltlsyn.execution.route_triggers import SAFETY, SegmentBounds

__all__ = ["held_input_rate", "a_priori_period"]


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


def a_priori_period(rate: float, bounds: SegmentBounds) -> float:
    """The period that keeps a segment's tube, given ``‖δ(t_k + τ)‖ ≤ rate · τ``.

    The larger of two sufficient conditions (the module docstring):

    * the budget: the largest ``h`` with ``rate · h (T + h) / 2 ≤ B``;
    * when the law contracts (log-norm bound ``−λ < 0`` on the whole route) and the
      restart offset is at most ``ε'``: ``h = λ ε' / rate``, which keeps
      ``‖δ‖ ≤ λ ε'`` and so ``d‖e‖/dt ≤ −λ‖e‖ + ‖δ‖ ≤ 0`` wherever ``‖e‖ = ε'``.

    ``inf`` when ``rate`` is 0 (the held input never errs); 0 when neither applies.

    Examples
    --------
    >>> b = SegmentBounds(eps=1.0, restart_offset=0.0, time_bound=3.0, amplification=1.0,
    ...                   log_norm=0.5, start=0.0)
    >>> h = a_priori_period(2.0, b)
    >>> round(2.0 * h * (3.0 + h) / 2, 12) == round(b.budget, 12)
    True
    """
    top = (1.0 - SAFETY) * bounds.eps
    contracting = bounds.log_norm < 0.0 and bounds.restart_offset <= top
    budget = bounds.budget
    if budget <= 0.0 and not contracting:
        return 0.0
    if rate <= 0.0:
        return math.inf
    h = 0.0
    if budget > 0.0:
        T = max(float(bounds.time_bound), 0.0)
        h = 0.5 * (-T + math.sqrt(T * T + 8.0 * budget / rate))
    if contracting:
        h = max(h, -bounds.log_norm * top / rate)
    return h
