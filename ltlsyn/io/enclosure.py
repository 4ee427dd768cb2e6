"""Proven bounds of a model's expressions over boxes: :class:`ExpressionEnclosure`.

The natural interval extension (:class:`~abstraction.dynamics.intervals.Interval`)
of each parsed expression tree, evaluated over a box of states and an interval of
times, encloses every value the expression takes there.  For an input-affine model
with a given feedback ``γ`` this gives the enclosures the verdict needs
(:mod:`ltlsyn.verification`): of the drift ``f0``, the input fields ``f_i``, the
feedback, and the closed loop ``F = f0 + Σ_i f_i γ_i`` with its Jacobian (its trees
are built and differentiated symbolically here, then enclosed).

Examples
--------
>>> import ltlsyn
>>> enc = ltlsyn.load_problem("models/paper_example1.toml").enclosure
>>> lo, hi = enc.closed_loop((0.0, 0.0), [-0.1, -0.1], [0.1, 0.1])
>>> bool(lo[0] <= -0.1 and hi[0] >= 0.1)   # F1 = -sin(x1) + x2**2 spans at least that
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abstraction.dynamics.intervals import Interval, interval_function
from ltlsyn.expressions.evaluation import _simplify, derivative, evaluate_tree
from ltlsyn.expressions.parsing import BinOp, Call, Expr, Neg

__all__ = ["enclose", "ExpressionEnclosure"]


def enclose(expr: Expr, env: Mapping[str, Interval]) -> Interval:
    """The natural interval extension of ``expr`` with its variables in ``env``.

    Examples
    --------
    >>> from ltlsyn.expressions.parsing import parse_expression
    >>> e = parse_expression("x1*sin(x2) + 1", n_states=2)
    >>> box = enclose(e, {"x1": Interval(0.0, 2.0), "x2": Interval(0.0, 0.1), "t": Interval(0, 0)})
    >>> bool(box.lo <= 1.0 and box.hi >= 1 + 2 * np.sin(0.1)), round(box.hi, 6)
    (True, 1.199667)
    """
    return evaluate_tree(expr, env, call=_interval_call, constant=Interval.point)


def _interval_call(name: str) -> Any:
    return interval_function(name)


def _calls(expr: Expr, names: set[str]) -> bool:
    """Whether ``expr`` calls any of ``names``."""
    if isinstance(expr, Call):
        return expr.func in names or any(_calls(a, names) for a in expr.args)
    if isinstance(expr, Neg):
        return _calls(expr.arg, names)
    if isinstance(expr, BinOp):
        return _calls(expr.left, names) or _calls(expr.right, names)
    return False


def _env(t: tuple[float, float], lo: Any, hi: Any) -> dict[str, Interval]:
    lo = np.asarray(lo, dtype=float).reshape(-1)
    hi = np.asarray(hi, dtype=float).reshape(-1)
    env = {
        f"x{i + 1}": Interval(float(a), float(b))
        for i, (a, b) in enumerate(zip(lo, hi, strict=True))
    }
    env["t"] = Interval(float(t[0]), float(t[1]))
    return env


def _bounds(trees: Sequence[Expr], env: Mapping[str, Interval]) -> tuple[np.ndarray, np.ndarray]:
    boxes = [enclose(e, env) for e in trees]
    return np.array([b.lo for b in boxes]), np.array([b.hi for b in boxes])


@dataclass(frozen=True, kw_only=True, eq=False)
class ExpressionEnclosure:
    """Enclosures of an input-affine model given by expressions, and of its given feedback.

    Every method takes a time interval ``t = (t_lo, t_hi)`` (the feedback ignores it)
    and a box ``[lo, hi]`` of states and returns ``(lo, hi)`` arrays that enclose the
    quantity over all those times and states.

    Parameters
    ----------
    n, m : int
    drift : sequence of Expr
        ``f0``, one tree per state.
    fields : sequence of sequence of Expr
        ``fields[i][j]``: component ``j`` of the input field ``f_i``.
    feedback : sequence of Expr, optional
        ``γ``, one tree per input.
    """

    n: int
    m: int
    drift: tuple[Expr, ...]
    fields: tuple[tuple[Expr, ...], ...]
    feedback: tuple[Expr, ...] | None = None
    _closed: tuple[Expr, ...] = field(init=False, repr=False)
    _closed_jac: tuple[Expr, ...] = field(init=False, repr=False)
    _feedback_jac: tuple[Expr, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "drift", tuple(self.drift))
        object.__setattr__(self, "fields", tuple(tuple(c) for c in self.fields))
        names = [f"x{i + 1}" for i in range(self.n)]
        closed: tuple[Expr, ...] = ()
        jac: tuple[Expr, ...] = ()
        gjac: tuple[Expr, ...] = ()
        if self.feedback is not None:
            object.__setattr__(self, "feedback", tuple(self.feedback))
            rows = []
            for j in range(self.n):
                e: Expr = self.drift[j]
                for i in range(self.m):
                    e = BinOp("+", e, BinOp("*", self.fields[i][j], self.feedback[i]))
                rows.append(_simplify(e))
            closed = tuple(rows)
            jac = tuple(derivative(e, v) for e in closed for v in names)
            gjac = tuple(derivative(e, v) for e in self.feedback for v in names)
        object.__setattr__(self, "_closed", closed)
        object.__setattr__(self, "_closed_jac", jac)
        object.__setattr__(self, "_feedback_jac", gjac)

    @property
    def differentiable(self) -> bool:
        """No ``sign`` or ``atan2`` in the model: the mean-value theorem holds for its trees.

        ``sign`` jumps, and ``atan2`` jumps by 2π across the negative axis, where the
        symbolic derivative (0, and the derivative of the continuous branch) does not
        bound the change; ``abs``, ``min`` and ``max`` are Lipschitz and fine.
        """
        trees = (*self.drift, *(e for col in self.fields for e in col), *(self.feedback or ()))
        return not any(_calls(e, {"sign", "atan2"}) for e in trees)

    @property
    def has_feedback(self) -> bool:
        """Whether a feedback (and so the closed loop) is known."""
        return self.feedback is not None

    def drift_bounds(
        self, t: tuple[float, float], lo: Any, hi: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """``f0`` over the box, shape (n,)."""
        return _bounds(self.drift, _env(t, lo, hi))

    def field_bounds(
        self, t: tuple[float, float], lo: Any, hi: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """``[f_1 … f_m]`` over the box, shape (n, m)."""
        env = _env(t, lo, hi)
        cols = [_bounds(col, env) for col in self.fields]
        return np.stack([c[0] for c in cols], axis=1), np.stack([c[1] for c in cols], axis=1)

    def feedback_bounds(self, lo: Any, hi: Any) -> tuple[np.ndarray, np.ndarray]:
        """``γ`` over the box, shape (m,)."""
        return _bounds(self._need(self.feedback), _env((0.0, 0.0), lo, hi))

    def feedback_jacobian(self, lo: Any, hi: Any) -> tuple[np.ndarray, np.ndarray]:
        """``∂γ/∂x`` over the box, shape (m, n)."""
        self._need(self.feedback)
        a, b = _bounds(self._feedback_jac, _env((0.0, 0.0), lo, hi))
        return a.reshape(self.m, self.n), b.reshape(self.m, self.n)

    def closed_loop(
        self, t: tuple[float, float], lo: Any, hi: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """``F = f0 + Σ f_i γ_i`` over the box, shape (n,)."""
        self._need(self.feedback)
        return _bounds(self._closed, _env(t, lo, hi))

    def closed_loop_jacobian(
        self, t: tuple[float, float], lo: Any, hi: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """``∂F/∂x`` over the box, shape (n, n)."""
        self._need(self.feedback)
        a, b = _bounds(self._closed_jac, _env(t, lo, hi))
        return a.reshape(self.n, self.n), b.reshape(self.n, self.n)

    def _need(self, trees: tuple[Expr, ...] | None) -> tuple[Expr, ...]:
        if trees is None:
            raise ValueError("ExpressionEnclosure: this model has no given feedback")
        return trees
