"""The plant models a bundle describes, in numpy: right-hand side, tube point, input fields.

The affine plant ``ẋ = A x + B u + c`` has its tube in the state; the unicycle
``(ẋ, ẏ, θ̇) = (v cos θ, v sin θ, ω)`` has it on its look-ahead point
``p = (x + l cos θ, y + l sin θ)``, which the route law steers: ``(v, ω) =
(cos θ w₁ + sin θ w₂, (−sin θ w₁ + cos θ w₂)/l)`` makes ``ṗ = w`` exactly
(:class:`~abstraction.dynamics.UnicycleLaw`; the same formulas).

Examples
--------
>>> import numpy as np
>>> from ltlsyn.runtime.bundle import DynamicsData, DynamicsKind
>>> uni = DynamicsData(kind=DynamicsKind.UNICYCLE, A=np.zeros((0, 0)), B=np.zeros((0, 0)),
...                    c=np.zeros(0), lookahead=0.5, v_max=1.0, omega_max=2.0)
>>> x = np.array([0.0, 0.0, np.pi / 2])
>>> tube_point(uni, x).round(12).tolist()
[0.0, 0.5]
>>> plant_input(uni, x, np.array([1.0, 0.0])).round(12).tolist()
[0.0, -2.0]
"""

from __future__ import annotations

import math

import numpy as np

from ltlsyn.runtime.bundle import DynamicsData, DynamicsKind

__all__ = ["plant_rhs", "tube_point", "input_fields", "plant_input"]


def plant_rhs(dyn: DynamicsData, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``ẋ`` under the input ``u``."""
    if dyn.kind is DynamicsKind.UNICYCLE:
        c, s = math.cos(x[2]), math.sin(x[2])
        return np.array([u[0] * c, u[0] * s, u[1]])
    return dyn.A @ x + dyn.B @ u + dyn.c


def tube_point(dyn: DynamicsData, x: np.ndarray) -> np.ndarray:
    """The coordinates the tube is stated in: the state, or the look-ahead point."""
    if dyn.kind is DynamicsKind.UNICYCLE:
        heading = float(x[2])
        return np.array(
            [x[0] + dyn.lookahead * math.cos(heading), x[1] + dyn.lookahead * math.sin(heading)]
        )
    return np.asarray(x, dtype=float)


def input_fields(dyn: DynamicsData, x: np.ndarray) -> np.ndarray:
    """The input fields seen in tube coordinates, ``(n_tube, m)``: ``B``, or ``J_p f``."""
    if dyn.kind is DynamicsKind.UNICYCLE:
        c, s, l = math.cos(x[2]), math.sin(x[2]), dyn.lookahead  # noqa: E741
        return np.array([[c, -l * s], [s, l * c]])
    return dyn.B


def plant_input(dyn: DynamicsData, x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The plant's input for the route law's value ``w`` at the tube point of ``x``."""
    if dyn.kind is DynamicsKind.UNICYCLE:
        c, s = math.cos(x[2]), math.sin(x[2])
        return np.array([c * w[0] + s * w[1], (-s * w[0] + c * w[1]) / dyn.lookahead])
    return np.asarray(w, dtype=float)
