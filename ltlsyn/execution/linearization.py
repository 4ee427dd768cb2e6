"""The closed loop's Jacobian, and constants c1 … c4 estimated along a nonlinear reference.

:func:`closed_loop_jacobian` gives the matrix ``A(t)`` of Assumption "AS:exp";
:func:`estimate_constants` samples it along the reference trajectory and picks a
common quadratic Lyapunov candidate.  The result is an **estimate** (see
:mod:`ltlsyn.execution.lyapunov` for the exact cases).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_lyapunov

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import SimulationError, StabilityError, TriggerError
from ltlsyn.execution.lyapunov import LyapunovConstants, constants_of_lyapunov_matrix, positive

__all__ = ["closed_loop_jacobian", "estimate_constants"]


def closed_loop_jacobian(dyn: Dynamics, law: Law, t: float, x: Any) -> np.ndarray:
    """Jacobian ``∂F/∂x`` of the closed loop ``F = f0 + Σ f_i γ_i`` at ``(t, x)``.

    ``∂F/∂x = ∂f0/∂x + Σ_i γ_i(x) ∂f_i/∂x + Σ_i f_i ∇γ_iᵀ`` — the matrix ``A(t)`` of
    Assumption "AS:exp" when evaluated along the reference trajectory.

    Parameters
    ----------
    dyn : dynamics object
        With ``f(t, x)``, ``jacobian_f0(t, x)`` and ``jacobian_f(t, x)``.
    law : feedback law
        With ``law(x)`` and ``law.jacobian(x)``.
    t : float
        Time.
    x : array_like, shape (n,)
        State.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> import numpy as np
    >>> dyn = SimpleNamespace(f=lambda t, x: np.eye(1), jacobian_f0=lambda t, x: -np.eye(1),
    ...                       jacobian_f=lambda t, x: np.zeros((1, 1, 1)))
    >>> class Law:
    ...     def __call__(self, x): return -2.0 * np.asarray(x)
    ...     def jacobian(self, x): return np.array([[-2.0]])
    >>> closed_loop_jacobian(dyn, Law(), 0.0, np.zeros(1)).tolist()
    [[-3.0]]
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(law(x), dtype=float).reshape(-1)
    jac = np.array(dyn.jacobian_f0(t, x), dtype=float)
    jf = np.asarray(dyn.jacobian_f(t, x), dtype=float)
    jac = jac + np.tensordot(u, jf, axes=(0, 0))
    jac = jac + np.asarray(dyn.f(t, x), dtype=float) @ np.asarray(law.jacobian(x), dtype=float)
    return jac


def estimate_constants(
    dyn: Dynamics,
    law: Law,
    x: Any,
    *,
    t: float = 0.0,
    horizon: float,
    samples: int = 200,
    candidates: int = 12,
    jacobian: Any = None,
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> LyapunovConstants:
    """Estimate ``c1 … c4`` along the reference trajectory of a nonlinear closed loop.

    The reference ``ẋ = F(t, x)`` is simulated from ``x`` over ``[t, t + horizon]``
    and the closed-loop Jacobian ``A(t_j)`` (Assumption "AS:exp") is sampled at
    ``samples`` times.  Candidate matrices ``P`` — the identity and the Lyapunov
    solutions ``A(t_j)ᵀP + PA(t_j) = −I`` at up to ``candidates`` sample times — are
    each scored by ``c3(P) = min_j λmin(−(A(t_j)ᵀP + PA(t_j)))``, and the ``P`` with
    the largest ratio ``(c1 c3)/(c2 c4)`` wins (the ratio does not depend on the
    scale of ``P``).

    This is an **estimate** (the result says so): it certifies the linearisation at
    the sampled points only, not the remainder ``f̃`` of the paper nor the points
    between samples.

    Parameters
    ----------
    dyn, law : dynamics object and feedback law
        The closed loop (see :func:`closed_loop_jacobian`).
    x : array_like, shape (n,)
        Initial state of the reference.
    t : float
        Initial time.
    horizon : float
        Length of the sampled stretch of the reference trajectory.
    samples, candidates : int
        Number of sample times, and of sample times tried as Lyapunov candidates.
    jacobian : callable, optional
        ``jacobian(t, x) -> (d, d)`` overriding :func:`closed_loop_jacobian` (used for
        tube coordinates other than the state).
    rtol, atol : float
        Integrator tolerances for the reference.

    Raises
    ------
    StabilityError
        When no candidate makes ``V̇`` negative at every sample: the estimate cannot
        confirm Assumption "AS:exp"; give the constants yourself.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> dyn = SimpleNamespace(
    ...     f0=lambda t, x: -x, f=lambda t, x: np.eye(1),
    ...     jacobian_f0=lambda t, x: -np.eye(1), jacobian_f=lambda t, x: np.zeros((1, 1, 1)))
    >>> class Law:
    ...     def __call__(self, x): return -np.asarray(x)
    ...     def jacobian(self, x): return -np.eye(1)
    >>> c = estimate_constants(dyn, Law(), [1.0], horizon=1.0, samples=5)
    >>> c.source, c.estimated, round(c.ratio, 6)
    ('estimate', True, 2.0)
    """
    where = "estimate_constants"
    horizon = positive(horizon, "horizon", where)
    if samples < 1 or candidates < 0:
        raise TriggerError(f"{where}: samples must be ≥ 1 and candidates ≥ 0")
    x0 = np.asarray(x, dtype=float).reshape(-1)

    def rhs(s: float, y: np.ndarray) -> np.ndarray:
        u = np.asarray(law(y), dtype=float).reshape(-1)
        return np.asarray(dyn.f0(s, y), dtype=float) + np.asarray(dyn.f(s, y), dtype=float) @ u

    times = np.linspace(t, t + horizon, samples)
    sol = solve_ivp(rhs, (t, t + horizon), x0, t_eval=times, rtol=rtol, atol=atol)
    if sol.status != 0:
        raise SimulationError(f"{where}: the reference simulation failed: {sol.message}")
    jac = jacobian if jacobian is not None else (lambda s, y: closed_loop_jacobian(dyn, law, s, y))
    mats = np.array(
        [np.asarray(jac(s, y), dtype=float) for s, y in zip(sol.t, sol.y.T, strict=True)]
    )
    d = mats.shape[1]
    pick = np.unique(np.linspace(0, len(mats) - 1, min(candidates, len(mats))).astype(int))
    trials = [np.eye(d)]
    for j in pick:
        if np.max(np.linalg.eigvals(mats[j]).real) < 0.0:
            P = solve_continuous_lyapunov(mats[j].T, -np.eye(d))
            trials.append(0.5 * (P + P.T))
    best: tuple[float, np.ndarray, float] | None = None
    for P in trials:
        if np.linalg.eigvalsh(P)[0] <= 0.0:
            continue
        decay = -(np.transpose(mats, (0, 2, 1)) @ P + P @ mats)
        c3 = float(np.min(np.linalg.eigvalsh(0.5 * (decay + np.transpose(decay, (0, 2, 1))))))
        if c3 <= 0.0:
            continue
        c1, c2, _, c4 = constants_of_lyapunov_matrix(P, c3)
        ratio = c1 * c3 / (c2 * c4)
        if best is None or ratio > best[0]:
            best = (ratio, P, c3)
    if best is None:
        raise StabilityError(
            f"{where}: no quadratic Lyapunov candidate makes V̇ < 0 at every one of the "
            f"{len(mats)} sampled points of the reference; Assumption 'AS:exp' is not "
            "confirmed — give LyapunovConstants yourself or check the law"
        )
    _, P, c3 = best
    c1, c2, c3, c4 = constants_of_lyapunov_matrix(P, c3)
    return LyapunovConstants(
        c1=c1,
        c2=c2,
        c3=c3,
        c4=c4,
        source="estimate",
        estimated=True,
        note=(
            f"estimate: common P checked on the closed-loop Jacobian at {len(mats)} points "
            f"of the reference over [{t:g}, {t + horizon:g}]; the remainder f̃ and points "
            "between samples are not covered"
        ),
        P=P,
        Q=None,
    )
