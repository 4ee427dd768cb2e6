"""The constants c1 … c4 of the error system's quadratic Lyapunov function.

Section IV of the paper (Assumption "AS:exp" and the converse Lyapunov theorem)
gives a quadratic Lyapunov function ``V(t, e)`` of the error system
``ė = A(t) e + f̃ e`` with

* ``c1 ‖e‖² ≤ V ≤ c2 ‖e‖²``,
* ``∂V/∂t + ∂V/∂e (A + f̃) e ≤ −c3 ‖e‖²``,
* ``‖∂V/∂e‖ ≤ c4 ‖e‖``.

Proposition "pr:e" then bounds ``‖e(t)‖ ≤ c4/(2 c1) ∫ exp(−(t−s) c3/(2 c2)) ‖δ(s)‖ ds
≤ (c2 c4)/(c1 c3) · sup ‖δ‖``, so ``sup ‖δ‖ ≤ ε1 = (c1 c3)/(c2 c4) · ε`` keeps the
tube ``sup ‖e‖ ≤ ε``.  :class:`LyapunovConstants` holds the four numbers and says
where they came from:

``"user"``
    given by the user (:class:`LyapunovConstants` directly);
``"unit"``
    the paper's choice in Example 1, ``c1 = c2 = c3 = c4 = 1`` so ``ε1 = ε``
    (:func:`unit_constants`): an explicit choice, not a proof;
``"lyapunov"``
    linear error dynamics ``ė = A e``: ``P`` solves ``AᵀP + PA = −Q``, and
    ``c1 = λmin(P)``, ``c2 = λmax(P)``, ``c3 = λmin(Q)``, ``c4 = 2 λmax(P)``
    (:func:`lyapunov_constants`): exact for linear error dynamics;
``"estimate"``
    nonlinear dynamics: a common ``P`` checked against the closed-loop Jacobian
    sampled along the reference trajectory (:func:`estimate_constants`).  This is an
    **estimate**: it holds for the linearisation at the sampled points only (the
    remainder ``f̃`` and the points between samples are not covered).

Local laws of a plan are often not exponentially stable (an exit law of constant
velocity has ``K = 0``), so Assumption "AS:exp" fails, but each law acts for a
bounded time and the reference restarts at every switch.  :func:`horizon_gain`
gives the finite-horizon version of Proposition "pr:e" for linear error dynamics
``ė = A e − δ``: ``‖e(t)‖ ≤ ∫_0^t ‖e^{A(t−s)}‖ ‖δ(s)‖ ds ≤ G(T) sup ‖δ‖`` on ``[0, T]``
with ``G(T) = (e^{μT} − 1)/μ`` (``T`` when ``μ = 0``) and ``μ = λmax((A + Aᵀ)/2)``
the logarithmic norm (``‖e^{As}‖₂ ≤ e^{μ s}``).  :class:`HorizonGain` offers the
same ``ratio``/``gain``/``threshold`` as :class:`LyapunovConstants`, so triggers
accept either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from ltlsyn.exceptions import SliverLawError, StabilityError, TriggerError

__all__ = [
    "LyapunovConstants",
    "HorizonGain",
    "Constants",
    "horizon_gain",
    "unit_constants",
    "lyapunov_constants",
]

_SOURCES = ("user", "unit", "lyapunov", "estimate")


@dataclass(frozen=True, kw_only=True, eq=False)
class LyapunovConstants:
    """The constants ``c1 … c4`` of Proposition "pr:e", with their provenance.

    Parameters
    ----------
    c1, c2, c3, c4 : float
        Positive constants with ``c1 ≤ c2``.
    source : {"user", "unit", "lyapunov", "estimate"}
        Where they came from (see the module docstring).
    estimated : bool
        True when the constants are not proven for the error system (``"estimate"``
        and ``"unit"`` are always estimated; user constants are taken as given).
    note : str
        A sentence on how they were obtained and what they cover.
    P, Q : ndarray or None
        The Lyapunov matrix and the decay matrix, when computed.

    Examples
    --------
    >>> c = LyapunovConstants(c1=1.0, c2=2.0, c3=1.0, c4=4.0)
    >>> c.ratio, c.threshold(0.1)
    (0.125, 0.0125)
    """

    c1: float
    c2: float
    c3: float
    c4: float
    source: str = "user"
    estimated: bool = False
    note: str = ""
    P: np.ndarray | None = None
    Q: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("c1", "c2", "c3", "c4"):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise TriggerError(
                    f"LyapunovConstants: {name} = {value!r} is not a number; give a float > 0"
                ) from None
            if not np.isfinite(value) or value <= 0.0:
                raise TriggerError(
                    f"LyapunovConstants: {name} = {value} must be finite and > 0 "
                    "(Proposition 'pr:e' divides by c1, c2, c3)"
                )
            object.__setattr__(self, name, value)
        if self.c1 > self.c2 * (1.0 + 1e-12):
            raise TriggerError(
                f"LyapunovConstants: c1 = {self.c1} exceeds c2 = {self.c2}; "
                "c1‖e‖² ≤ V ≤ c2‖e‖² needs c1 ≤ c2"
            )
        if self.source not in _SOURCES:
            raise TriggerError(
                f"LyapunovConstants: source {self.source!r} is not one of {_SOURCES}"
            )
        for name in ("P", "Q"):
            mat = getattr(self, name)
            if mat is not None:
                arr = np.array(mat, dtype=float)
                arr.flags.writeable = False
                object.__setattr__(self, name, arr)

    @property
    def ratio(self) -> float:
        """``(c1 c3)/(c2 c4)``: the factor with ``ε1 = ratio · ε``."""
        return self.c1 * self.c3 / (self.c2 * self.c4)

    @property
    def gain(self) -> float:
        """``(c2 c4)/(c1 c3)``: ``sup ‖e‖ ≤ gain · sup ‖δ‖`` (Proposition "pr:e")."""
        return 1.0 / self.ratio

    def threshold(self, eps: float) -> float:
        """The δ-threshold ``ε1 = (c1 c3)/(c2 c4) · ε`` of eq. (E:event).

        Raises
        ------
        TriggerError
            When ``eps`` is not a positive number.
        """
        eps = positive(eps, "eps", "LyapunovConstants.threshold")
        return self.ratio * eps


def positive(value: Any, name: str, where: str) -> float:
    """``float(value)``, or a :class:`TriggerError` naming ``name`` unless finite and > 0."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise TriggerError(
            f"{where}: {name} = {value!r} is not a number; give a float > 0"
        ) from None
    if not np.isfinite(out) or out <= 0.0:
        raise TriggerError(f"{where}: {name} = {out} must be finite and > 0")
    return out


def unit_constants() -> LyapunovConstants:
    """The paper's unit constants ``c1 = c2 = c3 = c4 = 1`` (so ``ε1 = ε``).

    Section V, Example 1 of the paper uses these.  They are an explicit choice, not
    a Lyapunov certificate, so the result is marked ``estimated``.

    Examples
    --------
    >>> unit_constants().threshold(0.05)
    0.05
    """
    return LyapunovConstants(
        c1=1.0,
        c2=1.0,
        c3=1.0,
        c4=1.0,
        source="unit",
        estimated=True,
        note="the paper's Example 1 choice c1 = c2 = c3 = c4 = 1 (ε1 = ε); not a certificate",
    )


def _square_matrix(A: Any, name: str, where: str) -> np.ndarray:
    try:
        arr = np.array(A, dtype=float)
    except (TypeError, ValueError):
        raise StabilityError(f"{where}: {name} is not a numeric matrix") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.shape[0] == 0:
        raise StabilityError(f"{where}: {name} has shape {arr.shape}; give a square (n, n) matrix")
    if not np.all(np.isfinite(arr)):
        raise StabilityError(f"{where}: {name} holds NaN or inf; give finite numbers")
    return arr


def constants_of_lyapunov_matrix(P: np.ndarray, c3: float) -> tuple[float, float, float, float]:
    """``(c1, c2, c3, c4) = (λmin(P), λmax(P), c3, 2 λmax(P))`` of ``V = eᵀPe``."""
    eig = np.linalg.eigvalsh(P)
    return float(eig[0]), float(eig[-1]), float(c3), float(2.0 * eig[-1])


def lyapunov_constants(A: Any, *, Q: Any = None) -> LyapunovConstants:
    """Constants of the quadratic Lyapunov function ``eᵀPe`` of ``ė = A e``.

    ``P`` solves ``AᵀP + PA = −Q`` (``scipy.linalg.solve_continuous_lyapunov``);
    then ``c1 = λmin(P)``, ``c2 = λmax(P)``, ``c3 = λmin(Q)``, ``c4 = 2 λmax(P)``
    (``∂V/∂e = 2Pe``).  For linear error dynamics these constants are exact, and
    the bound of Proposition "pr:e" is a theorem.

    Parameters
    ----------
    A : array_like, shape (n, n)
        The error system's matrix (for ``ẋ = Ax + Bu`` with ``u = Kx + k``: ``A + BK``).
    Q : array_like, shape (n, n), optional
        Symmetric positive definite decay matrix (default the identity).

    Returns
    -------
    LyapunovConstants
        With ``source="lyapunov"``, ``estimated=False`` and ``P``, ``Q`` attached.

    Raises
    ------
    StabilityError
        When ``A`` is not Hurwitz (Assumption "AS:exp" fails) or ``Q`` is not
        symmetric positive definite.

    Examples
    --------
    >>> c = lyapunov_constants([[-1.0, 0.0], [0.0, -2.0]])
    >>> round(c.c1, 6), round(c.c2, 6), c.c3, round(c.c4, 6)
    (0.25, 0.5, 1.0, 1.0)
    """
    where = "lyapunov_constants"
    A = _square_matrix(A, "A", where)
    n = A.shape[0]
    Q = np.eye(n) if Q is None else _square_matrix(Q, "Q", where)
    if Q.shape != A.shape:
        raise StabilityError(f"{where}: Q has shape {Q.shape}, A has {A.shape}; give equal shapes")
    if not np.allclose(Q, Q.T, rtol=1e-10, atol=1e-12):
        raise StabilityError(f"{where}: Q is not symmetric; give Q = Qᵀ > 0")
    q_eig = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    if q_eig[0] <= 0.0:
        raise StabilityError(
            f"{where}: Q is not positive definite (smallest eigenvalue {q_eig[0]:.3g}); give Q > 0"
        )
    spectrum = np.linalg.eigvals(A)
    worst = float(np.max(spectrum.real))
    if worst >= -1e-12 * max(1.0, float(np.abs(A).max())):  # round-off counts as 0
        raise StabilityError(
            f"{where}: the error matrix is not Hurwitz (largest real part of an eigenvalue "
            f"{worst:.3g} ≥ 0), so Assumption 'AS:exp' fails and no quadratic Lyapunov "
            "function exists; use a stabilizing law or give the constants yourself"
        )
    P = solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    c1, c2, c3, c4 = constants_of_lyapunov_matrix(P, q_eig[0])
    if c1 <= 0.0:  # cannot happen for Hurwitz A and Q > 0, up to round-off
        raise StabilityError(f"{where}: the Lyapunov solution is not positive definite")
    return LyapunovConstants(
        c1=c1,
        c2=c2,
        c3=c3,
        c4=c4,
        source="lyapunov",
        estimated=False,
        note="from AᵀP + PA = −Q for the linear error dynamics ė = A e",
        P=P,
        Q=Q,
    )


@dataclass(frozen=True, kw_only=True)
class HorizonGain:
    """``sup_{[0,T]} ‖e‖ ≤ gain · sup ‖δ‖`` for ``ė = A e − δ``, ``e(0) = 0``, over a horizon ``T``.

    Parameters
    ----------
    gain : float
        ``G(T) > 0``.
    horizon : float
        ``T``.
    log_norm : float
        ``μ = λmax((A + Aᵀ)/2)``.
    estimated : bool
        True when the error dynamics were not verified to be linear.
    note : str
        How it was obtained.

    Examples
    --------
    >>> g = HorizonGain(gain=2.0, horizon=2.0, log_norm=0.0)
    >>> g.ratio, g.threshold(0.1), g.source
    (0.5, 0.05, 'horizon')
    """

    gain: float
    horizon: float
    log_norm: float
    estimated: bool = False
    note: str = ""
    source: str = "horizon"

    def __post_init__(self) -> None:
        for name in ("gain", "horizon"):
            object.__setattr__(self, name, positive(getattr(self, name), name, "HorizonGain"))

    @property
    def ratio(self) -> float:
        """``1/G(T)``: the factor with ``ε1 = ratio · ε``."""
        return 1.0 / self.gain

    def threshold(self, eps: float) -> float:
        """The δ-threshold ``ε1 = ε / G(T)``."""
        return positive(eps, "eps", "HorizonGain.threshold") / self.gain


#: Largest μT :func:`horizon_gain` accepts: beyond it the gain exceeds e^700 (overflow).
_LOG_GAIN_CAP = 700.0


def horizon_gain(A: Any, horizon: float) -> HorizonGain:
    """Finite-horizon gain ``G(T) = (e^{μT} − 1)/μ`` of ``ė = A e − δ`` (no stability needed).

    ``μ = λmax((A + Aᵀ)/2)`` is the logarithmic norm, so ``‖e^{As}‖₂ ≤ e^{μ s}`` and
    ``‖e(t)‖ ≤ ∫_0^t e^{μ(t−s)} ds · sup ‖δ‖ ≤ G(T) sup ‖δ‖`` for ``t ≤ T``: a theorem for
    linear error dynamics on a bounded horizon (a plan step with a time bound).

    Examples
    --------
    >>> horizon_gain([[0.0, 0.0], [0.0, 0.0]], 3.0).gain
    3.0
    >>> round(horizon_gain([[-1.0, 0.0], [0.0, -1.0]], 50.0).gain, 9)
    1.0
    """
    A = _square_matrix(A, "A", "horizon_gain")
    horizon = positive(horizon, "horizon", "horizon_gain")
    mu = float(np.linalg.eigvalsh(0.5 * (A + A.T))[-1])
    x = mu * horizon
    # (e^{μT} − 1)/μ = T · expm1(x)/x, stable near μ = 0; in log space for large μT
    if x > _LOG_GAIN_CAP:
        log_gain = math.log(horizon) + x + math.log1p(-math.exp(-x)) - math.log(x)
        raise SliverLawError(
            f"horizon_gain: the finite-horizon gain (e^(μT) − 1)/μ = e^{log_gain:.1f} overflows "
            f"(μ = {mu:.4g}, T = {horizon:.4g}): a trigger would need ε1 ≈ ε·e^-{log_gain:.1f}; "
            "this is the law of a sliver cell — refine the partition (abstraction.max_cell_size) "
            'or use route laws ([planner] laws = "route")'
        )
    gain = horizon * (math.expm1(x) / x if abs(x) > 1e-12 else 1.0 + 0.5 * x)
    return HorizonGain(
        gain=gain,
        horizon=horizon,
        log_norm=mu,
        note=f"finite-horizon gain over T = {horizon:.4g} from the logarithmic norm μ = {mu:.4g}",
    )


#: Either kind of constants a trigger is designed from: both give ``ratio``,
#: ``threshold(eps)`` and ``estimated``.
Constants = LyapunovConstants | HorizonGain
