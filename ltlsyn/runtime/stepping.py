"""Integration rules of the runtime: Runge–Kutta steps cut at the pieces' boundaries, Hermite peaks.

The event generator's right-hand side is only piecewise smooth (the log-norm bound
jumps and the law's affine piece changes where a state crosses a cell facet), and a
fixed Runge–Kutta step across such a facet is first-order accurate there.
:func:`piecewise_rk4` cuts the step where the piece changes (bisection on the step
length) and steps the rest from there.  :func:`hermite_peak` measures a smooth
quantity between two ticks by cubic Hermite interpolation of the state.

Examples
--------
>>> import numpy as np
>>> rhs = lambda z: np.where(z < 1.0, 1.0, 2.0)   # ż jumps at z = 1
>>> piece = lambda z: int(z[0] >= 1.0)
>>> round(float(piecewise_rk4(rhs, piece, np.array([0.5]), 1.0)[0]), 6)  # 0.5 s to 1, then 2/s
2.0
>>> round(float(rk4(rhs, np.array([0.5]), 1.0)[0]), 6)  # one step across the jump
2.333333
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import numpy as np

__all__ = ["rk4", "piecewise_rk4", "hermite_peak"]

Field = Callable[[np.ndarray], np.ndarray]


def rk4(rhs: Field, z: np.ndarray, h: float) -> np.ndarray:
    """One classical Runge–Kutta step of ``ż = rhs(z)``."""
    k1 = rhs(z)
    k2 = rhs(z + 0.5 * h * k1)
    k3 = rhs(z + 0.5 * h * k2)
    k4 = rhs(z + h * k3)
    return z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


def piecewise_rk4(
    rhs: Field, piece: Callable[[np.ndarray], Hashable], z: np.ndarray, h: float
) -> np.ndarray:
    """A step of length ``h``, cut where ``piece(z)`` (the smooth piece ``z`` is in) changes."""
    for _ in range(4):  # at most a few crossings in one step
        end = rk4(rhs, z, h)
        start = piece(z)
        if piece(end) == start or h <= 1e-12:
            return end
        lo, hi = 0.0, h
        while hi - lo > 1e-10 * h:
            mid = 0.5 * (lo + hi)
            if piece(rk4(rhs, z, mid)) == start:
                lo = mid
            else:
                hi = mid
        # to the crossing with the old piece's field only (every stage before it), then a
        # tiny Euler nudge across, so that the rest is stepped with the new piece's field
        before = rk4(rhs, z, lo)
        slope, nudge = rhs(before), max(hi - lo, 1e-14 * h)
        after = before + nudge * slope
        while piece(after) == start and nudge < 1e-6 * h:
            nudge *= 4.0
            after = before + nudge * slope
        z, h = after, h - lo - nudge
        if h <= 0.0:
            return z
    return rk4(rhs, z, h)


def hermite_peak(
    value: Callable[[np.ndarray], float],
    z0: np.ndarray,
    d0: np.ndarray,
    z1: np.ndarray,
    d1: np.ndarray,
    h: float,
) -> float:
    """The largest ``value`` at the quarter points of a step, on the cubic Hermite interpolant."""
    worst = 0.0
    for f in (0.25, 0.5, 0.75):
        h00, h10 = 2 * f**3 - 3 * f**2 + 1, f**3 - 2 * f**2 + f
        h01, h11 = -2 * f**3 + 3 * f**2, f**3 - f**2
        worst = max(worst, value(h00 * z0 + h10 * h * d0 + h01 * z1 + h11 * h * d1))
    return worst
