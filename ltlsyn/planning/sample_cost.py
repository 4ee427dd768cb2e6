"""How many samples each FTS transition is predicted to cost: the plan cost ``"samples"``.

A transition ``e`` (cell ``c`` to its neighbour, within the time bound ``T_e``) is
executed by a law whose held input errs at a rate ``‖δ̇‖ ≤ r_e`` (Claim 8a of
docs/route_laws.md with the cell's own speed): ``r_e = g_e F_e`` for an affine
system, ``F_e`` the largest closed-loop speed at the cell's vertices under the
transition's law and ``g_e`` a bound on the route law's ``‖B K‖``; for the unicycle
(through its look-ahead point at distance ``l``) ``r_e = (g_e + F_e / l) F_e``.  The
δ-trigger samples when ``‖δ‖`` reaches ``ε₁``, so its inter-event time is at least
``ε₁ / r_e`` (the paper's inter-event lower bound, here with the held input's rate),
and the prediction is

    samples(e) = T_e r_e / ε₁,    ε₁ = λ ε'  (route laws that contract at rate λ)
                                  ε₁ = ε' / T_e  (neutral laws: the budget over T_e)

with ``ε' = (1 − 10⁻³) ε``.  A route law that contracts at ``λ`` has
``μ₂(A + B K) ≤ −λ``, so ``‖B K‖₂ ≥ λ + μ₂(A)``; a continuous route law may also
turn its field by up to its speed within one cell (of radius ``ρ_c`` about its
centroid): ``g_e = max(‖B K_e‖₂, λ + μ₂(A), F_e / ρ_c)`` (``K_e`` the
transition's certified law; the last term keeps a single integrator's constant
cell laws from predicting no samples at all).  A self-loop (a stay) costs 1: the sample
that starts its segment (an invariance law holds the state, so ``δ`` stays small).
Where a plan's segments start is known only after it is cut; the prediction
charges no switch sample to moves.

The prediction is a bound's, far above what the dynamic trigger sends (7 to 130
times on the shipped models), but it prices steps relative to each other:
planned with it, three of the four shipped route models send fewer samples than
with the shortest plan (docs/route_laws.md §11, ``python -m benchmarks.plan_cost``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from abstraction.certify.fts import FTS
from abstraction.certify.route_growth import flow_dynamics
from abstraction.dynamics.systems import Dynamics, Unicycle
from ltlsyn.exceptions import PlanError
from ltlsyn.planning.segments import SAFETY

__all__ = ["predicted_samples"]


def _gain(law: object) -> np.ndarray:
    """``K`` of a transition's affine law (of its point law for the unicycle)."""
    inner = getattr(law, "point_law", law)
    K = getattr(inner, "K", None)
    if K is None:
        raise PlanError(
            f"cost='samples' needs affine transition laws; this FTS has {type(law).__name__}"
        )
    return np.asarray(K, dtype=float)


def predicted_samples(
    fts: FTS,
    dyn: Dynamics,
    *,
    eps: float,
    contraction: float,
    transitions: Sequence[int] | None = None,
) -> np.ndarray:
    """Predicted samples of each FTS transition (see the module docstring).

    Parameters
    ----------
    fts : FTS
        With its laws, time bounds and partition (as :func:`ltlsyn.abstract` builds it).
    dyn : Affine or Unicycle
    eps : float
        The tube radius ε.
    contraction : float
        The route laws' contraction rate ``λ`` (``[planner] route_contraction``).
    transitions : sequence of int, optional
        Only these transitions (e.g. a plan's steps); default all.

    Returns
    -------
    numpy.ndarray
        One non-negative finite number per transition (per given transition).

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    >>> fts = ltlsyn.abstract(problem).fts
    >>> cost = predicted_samples(fts, problem.dyn, eps=problem.eps, contraction=0.1)
    >>> cost.shape == (fts.n_transitions,), bool((cost >= 0).all())
    (True, True)
    >>> bool((cost[fts.sources == fts.targets] == 1.0).all())  # a stay: its switch sample
    True
    """
    if fts.laws is None or fts.time_bounds is None or fts.partition is None:
        raise PlanError("cost='samples' needs an FTS with laws, time bounds and its partition")
    flow = flow_dynamics(dyn)
    A, B, c0 = flow.A, flow.B, flow.c
    mu_A = float(np.linalg.eigvalsh(0.5 * (A + A.T)).max())
    norm_B = float(np.linalg.norm(B, 2))
    lam = float(contraction)
    top = (1.0 - SAFETY) * float(eps)
    part = fts.partition
    chosen = np.arange(fts.n_transitions) if transitions is None else np.asarray(transitions)
    chosen = chosen.astype(np.int64).reshape(-1)
    out = np.ones(chosen.size)
    move = fts.sources[chosen] != fts.targets[chosen]
    edges = chosen[move]
    if edges.size == 0:
        return out
    inner = [getattr(fts.laws[e], "point_law", fts.laws[e]) for e in edges.tolist()]
    K = np.stack([_gain(law) for law in inner])  # (E, m, n)
    k = np.stack([np.asarray(law.k, dtype=float) for law in inner])  # (E, m)
    V = part.points[part.simplices[fts.sources[edges]]]  # (E, n+1, n)
    u = np.einsum("emn,evn->evm", K, V) + k[:, None, :]
    velocity = V @ A.T + u @ B.T + c0
    F = np.linalg.norm(velocity, axis=2).max(axis=1)
    size = np.linalg.norm(V - V.mean(axis=1, keepdims=True), axis=2).max(axis=1)
    # the route law may turn its field by up to its speed within a cell: F / size
    gain = np.linalg.norm(np.einsum("am,emn->ean", B, K), ord=2, axis=(1, 2))
    g = np.maximum(np.maximum(gain, lam + mu_A), F / np.maximum(size, 1e-12))
    if norm_B == 0.0:
        g = np.zeros_like(g)
    rate = g * F
    if isinstance(dyn, Unicycle):
        rate = (g + F / dyn.lookahead) * F
    T = np.asarray(fts.time_bounds, dtype=float)[edges]
    threshold = lam * top if lam > 0 else top / np.maximum(T, 1e-12)
    out[move] = T * rate / threshold
    return out
