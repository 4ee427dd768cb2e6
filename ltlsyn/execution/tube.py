"""Tube coordinates: the coordinates in which the ε-tube is guaranteed.

The paper's argument (Section IV) bounds ``e = x − x_e`` through the error dynamics
``ė = A(t) e + f̃ e − δ``, which must be exponentially stable (Assumption "AS:exp").
For most systems the tube lives in the state itself (:class:`StateCoordinates`).

For the unicycle ``(x, y, θ)`` driven through its look-ahead point
``p = (x + l cos θ, y + l sin θ)`` the heading has no stable error dynamics, so a
tube in the full state is not what the argument gives.  What it does give
(:class:`LookaheadCoordinates`):

* ``ṗ = J_p(x) f(x) u = R(θ) diag(1, l) u``, and the unicycle law makes the
  reference's ``p`` follow the point law exactly: ``ṗ = K p + k``;
* with the input held at ``u_k = γ(x_e(t_k))`` the event-triggered look-ahead point
  obeys ``ṗ_e = K p_e + k + δ_p`` with ``δ_p = Σ_i g_i(x_e)(γ_i(x_k) − γ_i(x_e))`` and
  ``g_i = J_p f_i`` (so ``‖δ_p‖ = ‖diag(1, l)(u_k − γ(x_e))‖``);
* hence ``e_p = p − p_e`` has the LINEAR error dynamics ``ė_p = K e_p − δ_p`` and
  Proposition "pr:e" holds exactly with the Lyapunov constants of ``K`` (when ``K`` is
  Hurwitz), giving ``sup ‖p − p_e‖ ≤ ε``;
* the robot's centre is within ``l`` of its look-ahead point, so the abstraction
  must add ``l`` to its robustness margin (:attr:`LookaheadCoordinates.margin`).

A coordinates object maps states to tube coordinates (:meth:`map`), gives the
input fields ``g_i`` seen in those coordinates (:meth:`input_fields`, and
``input_fields_batch`` for many states at once), their
Lipschitz constants (:meth:`input_field_lipschitz`) and the closed-loop matrix in
tube coordinates (:meth:`closed_loop_matrix`), which is what the triggers and the
Lyapunov constants need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics
from ltlsyn.exceptions import TriggerError
from ltlsyn.execution.linearization import closed_loop_jacobian

__all__ = ["TubeCoordinates", "StateCoordinates", "LookaheadCoordinates", "coordinates_for"]


class TubeCoordinates(Protocol):
    """What the triggers and the constants need of the coordinates the tube is stated in."""

    @property
    def name(self) -> str: ...  # noqa: D102

    @property
    def margin(self) -> float: ...  # noqa: D102

    def map(self, x: Any) -> np.ndarray: ...  # noqa: D102

    def input_fields(self, dyn: Dynamics, t: float, x: np.ndarray) -> np.ndarray: ...  # noqa: D102

    def input_fields_batch(  # noqa: D102
        self, dyn: Dynamics, t: np.ndarray, x: np.ndarray
    ) -> np.ndarray: ...

    def input_field_lipschitz(self, dyn: Dynamics, lo: Any, hi: Any) -> tuple[float, ...]: ...  # noqa: D102

    def closed_loop_matrix(  # noqa: D102
        self, dyn: Dynamics, law: Law, t: float, x: np.ndarray
    ) -> np.ndarray: ...


@dataclass(frozen=True, kw_only=True)
class StateCoordinates:
    """The tube in the state itself: ``y = x``, ``g_i = f_i``.

    Examples
    --------
    >>> StateCoordinates().map([1.0, 2.0]).tolist()
    [1.0, 2.0]
    """

    name: str = "state"

    @property
    def margin(self) -> float:
        """Extra margin the abstraction needs beyond ε (none)."""
        return 0.0

    def map(self, x: Any) -> np.ndarray:
        """Tube coordinates of a state ``(n,)`` or a batch ``(N, n)``."""
        return np.asarray(x, dtype=float)

    def input_fields(self, dyn: Dynamics, t: float, x: np.ndarray) -> np.ndarray:
        """``(n, m)`` matrix of the input fields ``f_i(t, x)`` (column ``i``)."""
        return np.asarray(dyn.f(t, x), dtype=float)

    def input_fields_batch(self, dyn: Dynamics, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``(N, n, m)``: :meth:`input_fields` at times ``t (N,)`` and states ``x (N, n)``."""
        return np.array([np.asarray(dyn.f(s, y), dtype=float) for s, y in zip(t, x, strict=True)])

    def input_field_lipschitz(self, dyn: Dynamics, lo: Any, hi: Any) -> tuple[float, ...]:
        """Lipschitz constants ``L_f^i`` of the input fields over the box ``[lo, hi]``."""
        return tuple(float(v) for v in dyn.lipschitz(lo, hi).f)

    def closed_loop_matrix(self, dyn: Dynamics, law: Law, t: float, x: np.ndarray) -> np.ndarray:
        """The closed-loop Jacobian ``A(t)`` of Assumption "AS:exp" at ``(t, x)``."""
        return closed_loop_jacobian(dyn, law, t, x)


@dataclass(frozen=True, kw_only=True)
class LookaheadCoordinates:
    """The tube on the unicycle's look-ahead point ``p = (x + l cos θ, y + l sin θ)``.

    Valid for the unicycle ``ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω`` (state ``(x, y, θ)``,
    input ``(v, ω)``) with a law that drives ``p`` by a point law
    (``law.point_law``, e.g. ``UnicycleLaw``).  See the module docstring for why the
    guarantee is on ``p`` and not on the full state.

    Parameters
    ----------
    lookahead : float
        The offset ``l > 0``.

    Examples
    --------
    >>> import numpy as np
    >>> LookaheadCoordinates(lookahead=0.5).map([0.0, 0.0, np.pi / 2]).round(12).tolist()
    [0.0, 0.5]
    """

    lookahead: float
    name: str = "look-ahead point"

    def __post_init__(self) -> None:
        try:
            value = float(self.lookahead)
        except (TypeError, ValueError):
            raise TriggerError(
                f"LookaheadCoordinates: lookahead = {self.lookahead!r} is not a number"
            ) from None
        if not np.isfinite(value) or value <= 0.0:
            raise TriggerError(f"LookaheadCoordinates: lookahead = {value} must be finite and > 0")
        object.__setattr__(self, "lookahead", value)

    @property
    def margin(self) -> float:
        """The robot's centre is within ``l`` of ``p``: the abstraction adds ``l``."""
        return self.lookahead

    def map(self, x: Any) -> np.ndarray:
        """Look-ahead point of a state ``(3,)`` or a batch ``(N, 3)``."""
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != 3:
            raise TriggerError(
                f"LookaheadCoordinates.map: state has {x.shape[-1]} components; "
                "the unicycle state is (x, y, θ)"
            )
        if x.ndim == 1:  # the event functions' hot path: one state
            heading = float(x[2])
            return np.array(
                [
                    x[0] + self.lookahead * math.cos(heading),
                    x[1] + self.lookahead * math.sin(heading),
                ]
            )
        heading = x[..., 2]
        return np.stack(
            (
                x[..., 0] + self.lookahead * np.cos(heading),
                x[..., 1] + self.lookahead * np.sin(heading),
            ),
            axis=-1,
        )

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """``∂p/∂x`` at a state ``(3,)``: shape ``(2, 3)``."""
        heading = float(x[2])
        l = self.lookahead  # noqa: E741 - the paper's symbol
        return np.array([[1.0, 0.0, -l * np.sin(heading)], [0.0, 1.0, l * np.cos(heading)]])

    def input_fields(self, dyn: Dynamics, t: float, x: np.ndarray) -> np.ndarray:
        """``(2, m)``: the input fields seen by ``p``, ``g_i = J_p(x) f_i(t, x)``."""
        return self.jacobian(x) @ np.asarray(dyn.f(t, x), dtype=float)

    def input_fields_batch(self, dyn: Dynamics, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``(N, 2, m)``: :meth:`input_fields` at times ``t (N,)`` and states ``x (N, 3)``."""
        x = np.asarray(x, dtype=float)
        l = self.lookahead  # noqa: E741 - the paper's symbol
        jac = np.zeros((x.shape[0], 2, 3))
        jac[:, 0, 0] = jac[:, 1, 1] = 1.0
        jac[:, 0, 2] = -l * np.sin(x[:, 2])
        jac[:, 1, 2] = l * np.cos(x[:, 2])
        fields = np.array([np.asarray(dyn.f(s, y), dtype=float) for s, y in zip(t, x, strict=True)])
        return jac @ fields

    def input_field_lipschitz(self, dyn: Dynamics, lo: Any, hi: Any) -> tuple[float, ...]:
        """``(1, l)``: ``g_v = (cos θ, sin θ)`` and ``g_ω = l(−sin θ, cos θ)``.

        Exact for the unicycle: both depend on θ only, with derivative norms 1 and l.
        """
        if getattr(dyn, "m", 2) != 2 or getattr(dyn, "n", 3) != 3:
            raise TriggerError(
                "LookaheadCoordinates: the dynamics are not a unicycle (n = 3, m = 2); "
                "use StateCoordinates"
            )
        return (1.0, self.lookahead)

    def closed_loop_matrix(self, dyn: Dynamics, law: Law, t: float, x: np.ndarray) -> np.ndarray:
        """``∂(point law)/∂p`` at ``p(x)``: the matrix ``K`` of ``ė_p = K e_p − δ_p``."""
        point_law = getattr(law, "point_law", None)
        if point_law is None:
            raise TriggerError(
                "LookaheadCoordinates: the law has no point_law; the look-ahead tube needs "
                "a law that steers p (UnicycleLaw)"
            )
        return np.asarray(point_law.jacobian(self.map(x)), dtype=float)


def coordinates_for(dyn: Dynamics) -> StateCoordinates | LookaheadCoordinates:
    """The tube coordinates that fit ``dyn``: the look-ahead point for a unicycle.

    A dynamics object with a ``lookahead`` attribute (the unicycle) gets
    :class:`LookaheadCoordinates`, any other :class:`StateCoordinates`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> coordinates_for(SimpleNamespace(lookahead=0.2)).margin
    0.2
    >>> coordinates_for(SimpleNamespace()).name
    'state'
    """
    lookahead = getattr(dyn, "lookahead", None)
    if lookahead is not None:
        return LookaheadCoordinates(lookahead=lookahead)
    return StateCoordinates()
