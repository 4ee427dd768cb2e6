"""A user's global feedback ``u = γ(x)`` given by a callable (verified, not synthesized).

The paper's Example 1 chooses ``u = −x2`` (:func:`paper_example1_law`) rather
than synthesizing local laws; such a law is a :class:`FunctionLaw`, with given
or estimated Lipschitz constants ``L_γ^i`` (Assumption (A1)).  It follows the
:class:`abstraction.dynamics.Law` protocol and is re-exported there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abstraction.dynamics.bounds import (
    box_sample_points,
    central_difference_jacobian,
    checked_box,
    checked_states,
    sup_spectral_norm,
)
from abstraction.exceptions import LawError

__all__ = ["FunctionLaw", "paper_example1_law"]


@dataclass(frozen=True, kw_only=True, eq=False)
class FunctionLaw:
    """A feedback ``u = γ(x)`` given by a callable (verified, not synthesized).

    Parameters
    ----------
    function : callable ``x (n,) -> (m,)``
        The feedback (a scalar is accepted when ``m == 1``).  With
        ``vectorized=True`` it must also map ``(N, n)`` to ``(N, m)``.
    n, m : int
    jacobian_function : callable ``x (n,) -> (m, n)``, optional
        ``∂γ/∂x``; central differences when omitted.
    lipschitz : tuple of float, optional
        Known constants ``L_γ^i``.  When omitted (or empty) they are estimated on the box
        ``[lo, hi]`` (largest gradient norm of each ``γ_i`` on a grid plus the
        box's vertices) and ``estimated`` is ``True``.
    lo, hi : array_like, optional
        The box the law is meant for (needed to estimate ``lipschitz``).
    vectorized : bool
    name : str

    Examples
    --------
    >>> law = FunctionLaw(function=lambda x: [x[0] ** 2], n=2, m=1, lo=[0, 0], hi=[1, 1])
    >>> law([[1.0, 0.0], [2.0, 5.0]]).tolist()
    [[1.0], [4.0]]
    >>> law.estimated, round(law.lipschitz[0], 4)
    (True, 2.0)
    """

    function: Callable[[np.ndarray], Any]
    n: int
    m: int
    jacobian_function: Callable[[np.ndarray], Any] | None = None
    lipschitz: tuple[float, ...] = ()
    lo: Any = None
    hi: Any = None
    vectorized: bool = False
    name: str = "gamma"
    estimated: bool = field(init=False, default=False)

    def __post_init__(self) -> None:
        where = f"FunctionLaw {self.name!r}"
        for what in ("n", "m"):
            value = getattr(self, what)
            if not isinstance(value, int | np.integer) or value < 1:
                raise LawError(f"{where}: {what}={value!r}; give an int ≥ 1")
        if not callable(self.function):
            raise LawError(f"{where}: function must be callable x -> u")
        if (self.lo is None) != (self.hi is None):
            raise LawError(f"{where}: give both lo and hi (the law's box), or neither")
        if self.lo is not None:
            lo, hi = checked_box(self.lo, self.hi, self.n, where, error=LawError)
            object.__setattr__(self, "lo", lo)
            object.__setattr__(self, "hi", hi)
        if not self.lipschitz:
            if self.lo is None:
                raise LawError(
                    f"{where}: give lipschitz=(L_1, …, L_m), or lo and hi to "
                    "estimate them on that box"
                )
            points = box_sample_points(self.lo, self.hi, budget=1024 if self.n <= 3 else 256)
            rows = sup_spectral_norm(lambda p: self.jacobian(p)[:, None, :], points)
            object.__setattr__(self, "lipschitz", tuple(rows.tolist()))
            object.__setattr__(self, "estimated", True)
        else:
            values = tuple(float(v) for v in self.lipschitz)
            if len(values) != self.m or not all(np.isfinite(v) and v >= 0 for v in values):
                raise LawError(
                    f"{where}: lipschitz={self.lipschitz!r}; give {self.m} finite numbers ≥ 0"
                )
            object.__setattr__(self, "lipschitz", values)

    def _one(self, x: np.ndarray) -> np.ndarray:
        out = np.asarray(self.function(x), dtype=float).reshape(-1)
        if out.shape != (self.m,) or not np.isfinite(out).all():
            raise LawError(
                f"FunctionLaw {self.name!r}: function(x) at x={x.tolist()} gave "
                f"{out.tolist()}; expected {self.m} finite numbers"
            )
        return out

    def __call__(self, x: Any) -> np.ndarray:
        """``γ(x)`` for ``x`` (n,) or a batch (N, n)."""
        xs = checked_states(x, self.n, f"FunctionLaw {self.name!r}")
        if xs.ndim == 1:
            return self._one(xs)
        if not self.vectorized:
            return np.array([self._one(row) for row in xs]).reshape(xs.shape[0], self.m)
        out = np.asarray(self.function(xs), dtype=float).reshape(xs.shape[0], -1)
        if out.shape != (xs.shape[0], self.m) or not np.isfinite(out).all():
            raise LawError(
                f"FunctionLaw {self.name!r}: vectorized function gave shape {out.shape} "
                f"(or non-finite values); expected ({xs.shape[0]}, {self.m})"
            )
        return out

    def jacobian(self, x: Any) -> np.ndarray:
        """``∂γ/∂x`` (m, n): analytic if given, else central differences; (N, m, n) for a batch."""
        xs = checked_states(x, self.n, f"FunctionLaw {self.name!r}.jacobian")
        if xs.ndim == 2:
            return np.array([self.jacobian(row) for row in xs]).reshape(-1, self.m, self.n)
        if self.jacobian_function is None:
            return central_difference_jacobian(self._one, xs)
        jac = np.asarray(self.jacobian_function(xs), dtype=float)
        if jac.shape != (self.m, self.n) or not np.isfinite(jac).all():
            raise LawError(
                f"FunctionLaw {self.name!r}: jacobian_function gave shape {jac.shape}; "
                f"expected ({self.m}, {self.n}) finite numbers"
            )
        return jac


def _example1_feedback(x: np.ndarray) -> np.ndarray:
    return -np.asarray(x)[..., 1:2]


def _example1_feedback_jacobian(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -1.0]])


def paper_example1_law() -> FunctionLaw:
    """The paper's Example 1 feedback ``u = −x2`` (``L_γ = 1``).

    Examples
    --------
    >>> paper_example1_law()([0.0, 1.0]).tolist()
    [-1.0]
    """
    return FunctionLaw(
        function=_example1_feedback,
        jacobian_function=_example1_feedback_jacobian,
        n=2,
        m=1,
        lipschitz=(1.0,),
        vectorized=True,
        name="paper-example-1",
    )
