"""Proving that a trajectory has settled: :func:`settle`.

A finite run says nothing about the time after it, unless something proves what
happens next.  For a given feedback ``γ`` the event-triggered state obeys

    ẋ = F(x) + δ(t),   F = f0 + Σ_i f_i γ_i,   δ(t) = Σ_i f_i(x) (γ_i(x_k) − γ_i(x)),

where ``x_k`` is the sample held.  :func:`settle` looks for an equilibrium ``x*`` of
``F`` near the final state, takes the Lyapunov function ``V(e) = eᵀ P e`` of the
linearization (``JᵀP + PJ = −I``, ``J = DF(x*)``), and searches a level ``c`` such
that the sublevel set ``S = {V ≤ c}`` holds the final state and every sample still
held, and ``V̇ < 0`` on the boundary of ``S`` for every disturbance the trigger
allows — proven with interval enclosures (:mod:`ltlsyn.io.enclosure`):

* the mean-value theorem gives ``F(x) = F(x*) + M (x − x*)`` with ``M`` in the
  interval hull ``[DF]`` of the Jacobian over a box holding ``S``; with
  ``R = max |[DF] − J|`` (entrywise), ``‖M − J‖₂ ≤ ‖R‖₂``;
* so ``V̇ ≤ −(q − 2‖P‖‖R‖) ‖e‖² + 2‖P‖ (‖F(x*)‖ + D) ‖e‖`` with ``D ≥ ‖δ‖`` and
  ``q = λmin(−(JᵀP + PJ)) ≈ 1``, which
  is negative on ``∂S`` (where ``‖e‖ ≥ sqrt(c/λmax P)``) when the test below holds;
* ``D``: the δ-trigger keeps ``‖δ‖ ≤ ε1`` by construction (without delays); and
  while every held sample and the state are in ``S``,
  ``‖δ‖ ≤ ‖|f|‖₂ ‖|Dγ|‖₂ diam(S)`` (the enclosures over the box) — for any trigger.
  A first-exit argument closes the loop: before the state first leaves ``S`` every
  new sample is taken inside ``S``, so the bound holds up to that instant, and
  ``V̇ < 0`` on ``∂S`` forbids the exit.

The ball around ``x*`` that holds ``S`` must lie inside the workspace.  Then the
state stays in ``S`` forever, and every atom whose region contains, or
misses, the ball around ``x*`` that holds ``S`` keeps its value forever: a
:class:`~ltlsyn.logic.continuation.LetterConstraint` for the verdict.  The
continuous-feedback reference is the case ``δ = 0``.  docs/verdicts.md has the
argument in full.

Examples
--------
>>> import ltlsyn
>>> from ltlsyn.monitor import membership
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> run = ltlsyn.execute(problem)
>>> found = settle(problem, run.states[-1], held=run.sample_states[-1:], trigger_bound=0.05,
...                memberships=[membership("r1", problem.regions["r1"])])
>>> found.constraint.describe(), bool(found.radius < 0.1)
('r1', True)

Without the δ-trigger's bound the sample held since t ≈ 1 must lie in the set too,
and no set that small holds it:

>>> settle(problem, run.states[-1], held=run.sample_states[-1:],
...        memberships=[membership("r1", problem.regions["r1"])]).reason[:30]
'no sublevel set of the lineari'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov
from scipy.optimize import root

from abstraction.exceptions import AbstractionError
from ltlsyn.logic.continuation import LetterConstraint
from ltlsyn.monitor import Membership, membership
from ltlsyn.problem import Problem

__all__ = ["Settlement", "NotSettled", "settle"]

#: How far outside or inside a region (length units) the settled ball must stay.
LABEL_MARGIN = 1e-9
#: Relative error allowed for the integrator's final state (its global error is not
#: proven; the default tolerances keep it far below this on the shipped models).
INTEGRATION_SLACK = 1e-6


@dataclass(frozen=True, kw_only=True, eq=False)
class Settlement:
    """A proven invariant set the trajectory is in, and the atoms it decides.

    Attributes
    ----------
    equilibrium : ndarray
        ``x*``.
    P : ndarray
        ``V(e) = eᵀ P e``.
    level : float
        ``c``: the set is ``{V(x − x*) ≤ c}``.
    radius : float
        A ball around ``x*`` of this radius holds the set.
    disturbance : float
        The bound ``D ≥ ‖δ‖`` the proof allowed for.
    constraint : LetterConstraint
        Atoms true (region holds the ball) and false (region misses it) forever.
    """

    equilibrium: np.ndarray
    P: np.ndarray
    level: float
    radius: float
    disturbance: float
    constraint: LetterConstraint

    def describe(self) -> str:
        """One line for reports."""
        x = np.round(self.equilibrium, 6).tolist()
        return (
            f"settled: within {self.radius:.3g} of the equilibrium {x} in a proven invariant "
            f"sublevel set of a Lyapunov function (disturbance ≤ {self.disturbance:.3g}); "
            f"forever {self.constraint.describe()}"
        )


@dataclass(frozen=True)
class NotSettled:
    """Why no settled set could be proven."""

    reason: str


def _closed_loop(problem: Problem, x: np.ndarray) -> np.ndarray:
    assert problem.feedback is not None
    return np.asarray(problem.dyn.rhs(0.0, x, problem.feedback(x)), dtype=float)


def _decided(
    memberships: Sequence[Membership], centre: np.ndarray, radius: float
) -> LetterConstraint:
    true, false = set(), set()
    for mem in memberships:
        g = float(mem(centre[None, :])[0])
        if g <= -(radius + LABEL_MARGIN):
            true.add(mem.name)
        elif g > radius + LABEL_MARGIN:
            false.add(mem.name)
    return LetterConstraint(true=frozenset(true), false=frozenset(false))


def settle(
    problem: Problem,
    x_end: np.ndarray,
    *,
    held: np.ndarray,
    memberships: Sequence[Membership],
    trigger_bound: float | None = None,
    continuous: bool = False,
) -> Settlement | NotSettled:
    """Prove that the state ``x_end`` is in an invariant set of the closed loop.

    Parameters
    ----------
    problem : Problem
        With a given feedback and an :attr:`~ltlsyn.problem.Problem.enclosure`.
    x_end : ndarray
        The state at the end of the run.
    held : ndarray, shape (K, n)
        The samples that may still be held after the end (the one applied and any in
        flight); must lie in the set too, unless ``trigger_bound`` covers δ.
    memberships : sequence of Membership
        The regions whose atoms the verdict needs (on the monitored positions).
    trigger_bound : float, optional
        A bound on ``‖δ‖`` the trigger enforces by itself (the δ-trigger's ε1).
    continuous : bool
        The continuous-feedback reference: ``δ = 0``.
    """
    enc, dyn = problem.enclosure, problem.dyn
    if problem.feedback is None or enc is None or not enc.has_feedback:
        return NotSettled("no interval enclosure of the closed loop (give it as expressions)")
    if not dyn.time_invariant:
        return NotSettled("the closed loop is time-varying: no equilibrium to settle at")
    if not enc.differentiable:
        return NotSettled(
            "the model calls sign or atan2, which jump: the mean-value argument does not hold"
        )
    x_end = np.asarray(x_end, dtype=float)
    try:
        sol = root(lambda x: _closed_loop(problem, x), x_end, method="hybr", tol=1e-14)
    except (AbstractionError, ArithmeticError, ValueError):  # the search left the model's domain
        return NotSettled("no equilibrium of the closed loop was found near the final state")
    x_star = np.asarray(sol.x, dtype=float)
    if not (sol.success and np.all(np.isfinite(x_star))):
        return NotSettled("no equilibrium of the closed loop was found near the final state")
    point = (0.0, 0.0)
    J_lo, J_hi = enc.closed_loop_jacobian(point, x_star, x_star)
    J = (J_lo + J_hi) / 2
    if not np.all(np.isfinite(J)) or np.max(np.linalg.eigvals(J).real) >= 0:
        return NotSettled(
            f"the closed loop's linearization at its equilibrium {np.round(x_star, 6).tolist()} "
            "is not exponentially stable"
        )
    n = x_star.size
    P = solve_continuous_lyapunov(J.T, -np.eye(n))
    P = (P + P.T) / 2
    eig = np.linalg.eigvalsh(P)
    # the decay JᵀP + PJ ≤ −q I actually achieved (q ≈ 1, up to the solver's rounding)
    q = float(np.linalg.eigvalsh(-(J.T @ P + P @ J))[0])
    if eig[0] <= 0 or q <= 0:
        return NotSettled("the Lyapunov equation gave no positive definite P")
    P_norm, P_inv_diag = float(eig[-1]), np.diag(np.linalg.inv(P))
    F_lo, F_hi = enc.closed_loop(point, x_star, x_star)
    residual = float(np.linalg.norm(np.maximum(np.abs(F_lo), np.abs(F_hi))))
    held = np.asarray(held, dtype=float).reshape(-1, n)

    def V(x: np.ndarray) -> np.ndarray:
        e = np.atleast_2d(x) - x_star
        return np.einsum("ij,jk,ik->i", e, P, e)

    # the final state is the integrator's: allow for its error (the one numerical
    # assumption, docs/verdicts.md §4) by growing its distance in the P-norm
    slack = INTEGRATION_SLACK * (1.0 + float(np.linalg.norm(x_end)))
    v_end = (np.sqrt(float(V(x_end)[0])) + np.sqrt(eig[-1]) * slack) ** 2
    v_held = float(V(held).max()) if held.size else 0.0
    lo_ws, hi_ws = problem.workspace.bbox.T
    extent = float(np.max(hi_ws - lo_ws))
    k = problem.workspace.n
    ws_mem = membership("workspace", problem.workspace)
    c = max(v_end, 1e-24) * (1 + 1e-9)
    last = "no level tried"
    for _ in range(120):
        radius = float(np.sqrt(c / eig[0]))
        if radius > 2 * extent:
            break
        half = np.sqrt(c * P_inv_diag) * (1 + 1e-9)
        lo, hi = x_star - half, x_star + half
        M_lo, M_hi = enc.closed_loop_jacobian(point, lo, hi)
        R = np.maximum(np.abs(M_lo - J), np.abs(M_hi - J))
        shrink = q - 2.0 * P_norm * float(np.linalg.norm(R, 2))
        if continuous:
            D = 0.0
        else:
            bounds = []
            if trigger_bound is not None:
                bounds.append(float(trigger_bound))
            if v_held <= c:
                f_lo, f_hi = enc.field_bounds(point, lo, hi)
                g_lo, g_hi = enc.feedback_jacobian(lo, hi)
                f_mag = np.maximum(np.abs(f_lo), np.abs(f_hi))
                g_mag = np.maximum(np.abs(g_lo), np.abs(g_hi))
                bounds.append(
                    float(np.linalg.norm(f_mag, 2) * np.linalg.norm(g_mag, 2)) * 2 * radius
                )
            D = min(bounds) if bounds else np.inf
        e_min = float(np.sqrt(c / eig[-1]))
        inside = ws_mem(x_star[None, :k])[0] <= -(radius + LABEL_MARGIN)
        if (
            inside
            and shrink > 0
            and np.isfinite(D)
            and shrink * e_min > 2 * P_norm * (residual + D)
        ):
            constraint = _decided(memberships, x_star[:k], radius)
            return Settlement(
                equilibrium=x_star,
                P=P,
                level=c,
                radius=radius,
                disturbance=float(D),
                constraint=constraint,
            )
        last = (
            f"at level {c:.3g} (radius {radius:.3g}): nonlinearity factor {shrink:.3g}, "
            f"disturbance bound {D:.3g}"
        )
        c *= 2.0
    return NotSettled(
        "no sublevel set of the linearization's Lyapunov function around the equilibrium "
        f"{np.round(x_star, 6).tolist()} holds the final state and is provably invariant "
        f"(last try {last})"
    )
