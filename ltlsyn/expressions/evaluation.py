"""Calculus and evaluation of parsed model expressions: derivatives and numpy evaluation.

:func:`derivative` differentiates an expression tree symbolically (which gives
model dynamics analytic Jacobians) and :func:`compile_vector` evaluates a list of
trees with numpy.  Only trees made by :func:`~ltlsyn.expressions.parsing.parse_expression`
come here: no text is ever executed.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ltlsyn.expressions.parsing import (
    NUMPY_FUNCTIONS,
    BinOp,
    Call,
    Expr,
    Neg,
    Num,
    Var,
)

__all__ = [
    "derivative",
    "compile_vector",
    "evaluate_tree",
    "CompiledVector",
    "Reshaped",
    "AtTime",
]

#: What evaluating a tree gives: an array of values, or one number (a constant).
_Value = np.ndarray | np.float64


def _simplify(expr: Expr) -> Expr:
    """Fold constants and drop neutral elements (keeps derivatives small)."""
    if isinstance(expr, Neg):
        arg = _simplify(expr.arg)
        if isinstance(arg, Num):
            return Num(-arg.value)
        return Neg(arg)
    if isinstance(expr, Call):
        return Call(expr.func, tuple(_simplify(a) for a in expr.args))
    if isinstance(expr, BinOp):
        a, b = _simplify(expr.left), _simplify(expr.right)
        if isinstance(a, Num) and isinstance(b, Num):
            with np.errstate(all="ignore"):
                val = _eval(BinOp(expr.op, a, b), {})
            if np.isfinite(val):
                return Num(float(val))
        if expr.op == "+":
            if a == Num(0.0):
                return b
            if b == Num(0.0):
                return a
        if expr.op == "-":
            if b == Num(0.0):
                return a
            if a == Num(0.0):
                return Neg(b)
        if expr.op == "*":
            if Num(0.0) in (a, b):
                return Num(0.0)
            if a == Num(1.0):
                return b
            if b == Num(1.0):
                return a
        if expr.op == "/" and b == Num(1.0):
            return a
        if expr.op == "**" and b == Num(1.0):
            return a
        return BinOp(expr.op, a, b)
    return expr


def _d(expr: Expr, var: str) -> Expr:
    if isinstance(expr, Num):
        return Num(0.0)
    if isinstance(expr, Var):
        return Num(1.0 if expr.name == var else 0.0)
    if isinstance(expr, Neg):
        return Neg(_d(expr.arg, var))
    if isinstance(expr, BinOp):
        a, b = expr.left, expr.right
        da, db = _d(a, var), _d(b, var)
        if expr.op in "+-":
            return BinOp(expr.op, da, db)
        if expr.op == "*":
            return BinOp("+", BinOp("*", da, b), BinOp("*", a, db))
        if expr.op == "/":
            return BinOp(
                "/", BinOp("-", BinOp("*", da, b), BinOp("*", a, db)), BinOp("**", b, Num(2.0))
            )
        # a ** b = exp(b log a): d = a**b * (db log a + b da / a); constant b: b a**(b-1) da
        if _simplify(db) == Num(0.0):
            return BinOp("*", BinOp("*", b, BinOp("**", a, BinOp("-", b, Num(1.0)))), da)
        return BinOp(
            "*",
            expr,
            BinOp("+", BinOp("*", db, Call("log", (a,))), BinOp("/", BinOp("*", b, da), a)),
        )
    u = expr.args[0]
    du = _d(u, var)
    f = expr.func
    outer: Expr
    if f == "sin":
        outer = Call("cos", (u,))
    elif f == "cos":
        outer = Neg(Call("sin", (u,)))
    elif f == "tan":
        outer = BinOp("+", Num(1.0), BinOp("**", Call("tan", (u,)), Num(2.0)))
    elif f == "exp":
        outer = Call("exp", (u,))
    elif f == "log":
        outer = BinOp("/", Num(1.0), u)
    elif f == "sqrt":
        outer = BinOp("/", Num(0.5), Call("sqrt", (u,)))
    elif f == "abs":
        outer = Call("sign", (u,))
    elif f == "sign":
        outer = Num(0.0)
    elif f == "tanh":
        outer = BinOp("-", Num(1.0), BinOp("**", Call("tanh", (u,)), Num(2.0)))
    elif f == "sinh":
        outer = Call("cosh", (u,))
    elif f == "cosh":
        outer = Call("sinh", (u,))
    elif f == "atan":
        outer = BinOp("/", Num(1.0), BinOp("+", Num(1.0), BinOp("**", u, Num(2.0))))
    elif f in ("asin", "acos"):
        root = Call("sqrt", (BinOp("-", Num(1.0), BinOp("**", u, Num(2.0))),))
        outer = BinOp("/", Num(1.0 if f == "asin" else -1.0), root)
    elif f == "atan2":
        y, x = expr.args
        dy, dx = _d(y, var), _d(x, var)
        den = BinOp("+", BinOp("**", x, Num(2.0)), BinOp("**", y, Num(2.0)))
        return BinOp("/", BinOp("-", BinOp("*", x, dy), BinOp("*", y, dx)), den)
    else:  # min, max: piecewise; derivative of the active branch
        a, b = expr.args
        pick_a = BinOp("*", Num(0.5), BinOp("+", Num(1.0), Call("sign", (BinOp("-", a, b),))))
        if f == "min":
            pick_a = BinOp("-", Num(1.0), pick_a)
        return BinOp(
            "+",
            BinOp("*", pick_a, _d(a, var)),
            BinOp("*", BinOp("-", Num(1.0), pick_a), _d(b, var)),
        )
    return BinOp("*", outer, du)


def derivative(expr: Expr, var: str) -> Expr:
    """Symbolic partial derivative of ``expr`` with respect to ``var`` (``"x1"``, ``"t"``…).

    Examples
    --------
    >>> from ltlsyn.expressions.parsing import parse_expression, to_text
    >>> to_text(derivative(parse_expression("x1*sin(x2)", n_states=2), "x2"))
    '(x1 * cos(x2))'
    """
    return _simplify(_d(expr, var))


def evaluate_tree(
    expr: Expr,
    env: Mapping[str, Any],
    *,
    call: Callable[[str], Callable[..., Any]],
    constant: Callable[[float], Any],
) -> Any:
    """Evaluate a tree over any values with ``+ - * / **`` (arrays, intervals …).

    ``env`` maps the variables to values, ``call(name)`` gives a function's
    implementation for those values, ``constant`` turns a number into one.

    Examples
    --------
    >>> from ltlsyn.expressions.parsing import parse_expression
    >>> e = parse_expression("2*x1 + sin(x1)", n_states=1)
    >>> float(evaluate_tree(e, {"x1": 0.0}, call=NUMPY_FUNCTIONS.get, constant=np.float64))
    0.0
    """
    if isinstance(expr, Num):
        return constant(expr.value)
    if isinstance(expr, Var):
        return env[expr.name]
    if isinstance(expr, Neg):
        return -evaluate_tree(expr.arg, env, call=call, constant=constant)
    if isinstance(expr, Call):
        args = (evaluate_tree(a, env, call=call, constant=constant) for a in expr.args)
        return call(expr.func)(*args)
    assert isinstance(expr, BinOp)
    a = evaluate_tree(expr.left, env, call=call, constant=constant)
    b = evaluate_tree(expr.right, env, call=call, constant=constant)
    return _BINARY[expr.op](a, b)


_BINARY: dict[str, Callable[[Any, Any], Any]] = {
    "+": operator.add,
    "-": operator.sub,
    "*": operator.mul,
    "/": operator.truediv,
    "**": lambda a, b: np.power(a, b) if isinstance(a, np.ndarray | np.generic) else a**b,
}


def _numpy_function(name: str) -> Callable[..., Any]:
    return NUMPY_FUNCTIONS[name]


def _eval(expr: Expr, env: Mapping[str, _Value]) -> _Value:
    value: _Value = evaluate_tree(expr, env, call=_numpy_function, constant=np.float64)
    return value


def compile_vector(exprs: list[Expr] | tuple[Expr, ...], *, n_states: int) -> CompiledVector:
    """Turn a list of expressions into ``F(t, x) -> ndarray`` of their values.

    ``x`` may be one state ``(n,)`` (result ``(len(exprs),)``) or a batch
    ``(N, n)`` (result ``(N, len(exprs))``).  Evaluation walks the parsed tree
    with numpy; no text is ever executed.

    Examples
    --------
    >>> from ltlsyn.expressions.parsing import parse_expression
    >>> F = compile_vector([parse_expression(s, n_states=2) for s in ("-x2", "x1*t")], n_states=2)
    >>> F(2.0, np.array([1.0, 3.0])).tolist()
    [-3.0, 2.0]
    """
    return CompiledVector(trees=tuple(exprs), n_states=n_states)


class CompiledVector:
    """``F(t, x)``: the values of parsed expressions (a plain object, so it pickles).

    Parameters
    ----------
    trees : tuple of Expr
    n_states : int
    """

    def __init__(self, *, trees: tuple[Expr, ...], n_states: int) -> None:
        self.trees, self.n_states = trees, n_states

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Evaluate at time ``t`` and state(s) ``x``."""
        xa = np.asarray(x, dtype=float)
        env: dict[str, _Value] = {f"x{i + 1}": xa[..., i] for i in range(self.n_states)}
        env["t"] = np.float64(t)
        shape = xa.shape[:-1]
        with np.errstate(all="ignore"):
            cols = [np.broadcast_to(_eval(e, env), shape) for e in self.trees]
        return np.stack(cols, axis=-1).astype(float) if cols else np.zeros(shape + (0,))


class Reshaped:
    """``(t, x) → F(t, x)`` reshaped to ``shape`` (and transposed), for one state ``x``.

    A plain object rather than a lambda, so that dynamics built from model files pickle.
    """

    def __init__(self, vector: CompiledVector, shape: tuple[int, ...], *, transpose: bool = False):
        self.vector, self.shape, self.transpose = vector, shape, transpose

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """The reshaped values at ``(t, x)``."""
        out = self.vector(t, x).reshape(self.shape)
        return out.T if self.transpose else out


class AtTime:
    """``x → F(t0, x)`` (reshaped to ``shape`` if given): a time-invariant law of a vector."""

    def __init__(
        self, vector: CompiledVector, *, t0: float = 0.0, shape: tuple[int, ...] | None = None
    ):
        self.vector, self.t0, self.shape = vector, t0, shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The values at ``x``."""
        out = self.vector(self.t0, x)
        return out if self.shape is None else out.reshape(self.shape)
