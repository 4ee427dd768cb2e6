"""A restricted expression language for model files: parsed, never executed.

Model files give dynamics and feedback laws as text such as ``"-sin(x1) - x2*u"``.
Nothing in a model file is ever handed to ``eval``, ``exec`` or ``ast``: this
module has its own tokenizer and recursive-descent parser for exactly this
grammar, and evaluates the resulting tree with numpy::

    expr    := sum
    sum     := product (("+" | "-") product)*
    product := unary (("*" | "/") unary)*
    unary   := ("+" | "-") unary | power
    power   := atom ("**" unary)?          (right-associative; "^" is accepted too)
    atom    := NUMBER | NAME | FUNC "(" expr ("," expr)* ")" | "(" expr ")"

``NAME`` is a state variable ``x1 … xn``, the time ``t``, or a constant ``pi``
or ``e``; ``FUNC`` is one of :data:`FUNCTIONS`.  Anything else (attribute
access, strings, lambdas, comprehensions, unknown names, keyword arguments) is
rejected with an :class:`~ltlsyn.exceptions.ExpressionError` naming the position
before anything is evaluated.  Expressions are differentiated symbolically
(:func:`derivative`), which gives analytic Jacobians for model dynamics.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ltlsyn.exceptions import ExpressionError

__all__ = [
    "FUNCTIONS",
    "MAX_LENGTH",
    "Expr",
    "Num",
    "Var",
    "Call",
    "BinOp",
    "Neg",
    "parse_expression",
    "derivative",
    "to_text",
    "variables",
    "compile_vector",
]

#: Longest expression text accepted (characters).
MAX_LENGTH = 2000
#: Deepest nesting accepted (parentheses, unary signs, powers).
MAX_DEPTH = 60

_CONSTANTS = {"pi": math.pi, "e": math.e}
_NUMPY = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "tanh": np.tanh,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "atan": np.arctan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan2": np.arctan2,
    "min": np.minimum,
    "max": np.maximum,
    "sign": np.sign,
}
#: Functions an expression may call, with their arity.
FUNCTIONS: dict[str, int] = {name: 2 if name in ("atan2", "min", "max") else 1 for name in _NUMPY}


@dataclass(frozen=True)
class Num:
    """A numeric constant."""

    value: float


@dataclass(frozen=True)
class Var:
    """A variable: ``"t"`` or ``"x<i>"`` (1-based in the text)."""

    name: str


@dataclass(frozen=True)
class Call:
    """A call of one of :data:`FUNCTIONS`."""

    func: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class BinOp:
    """A binary operation: ``op`` in ``+ - * / **``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Neg:
    """Unary minus."""

    arg: Expr


Expr = Num | Var | Call | BinOp | Neg

_TOKEN = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|[-+*/^(),]))"
)


@dataclass(frozen=True)
class _Token:
    kind: str  # "num" | "name" | "op" | "end"
    text: str
    pos: int


def _tokenize(text: str, where: str) -> list[_Token]:
    tokens: list[_Token] = []
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            bad = text[pos:].lstrip()
            at = len(text) - len(bad)
            raise ExpressionError(
                f"{where}: character {bad[:1]!r} at position {at} is not allowed in an "
                f"expression {text!r}; use numbers, x1…xn, t, + - * / ** and "
                f"the functions {', '.join(sorted(FUNCTIONS))}"
            )
        kind = m.lastgroup or "op"
        tokens.append(_Token(kind, m.group(kind), m.start(kind)))
        pos = m.end()
    tokens.append(_Token("end", "", len(text)))
    return tokens


class _Parser:
    def __init__(self, text: str, n_states: int, where: str):
        self.text = text
        self.n_states = n_states
        self.where = where
        self.tokens = _tokenize(text, where)
        self.i = 0
        self.depth = 0

    def fail(self, msg: str, tok: _Token) -> ExpressionError:
        shown = tok.text or "end of text"
        return ExpressionError(
            f"{self.where}: {msg} at position {tok.pos} ({shown!r}) in expression {self.text!r}"
        )

    @property
    def tok(self) -> _Token:
        return self.tokens[self.i]

    def take(self, text: str | None = None) -> _Token:
        tok = self.tokens[self.i]
        if text is not None and tok.text != text:
            raise self.fail(f"expected {text!r}", tok)
        self.i += 1
        return tok

    def enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail(f"expression nests deeper than {MAX_DEPTH} levels", self.tok)

    def parse(self) -> Expr:
        expr = self.sum()
        if self.tok.kind != "end":
            raise self.fail("unexpected text", self.tok)
        return expr

    def sum(self) -> Expr:
        left = self.product()
        while self.tok.text in ("+", "-"):
            op = self.take().text
            left = BinOp(op, left, self.product())
        return left

    def product(self) -> Expr:
        left = self.unary()
        while self.tok.text in ("*", "/"):
            op = self.take().text
            left = BinOp(op, left, self.unary())
        return left

    def unary(self) -> Expr:
        if self.tok.text in ("+", "-"):
            op = self.take().text
            self.enter()
            arg = self.unary()
            self.depth -= 1
            return Neg(arg) if op == "-" else arg
        return self.power()

    def power(self) -> Expr:
        base = self.atom()
        if self.tok.text in ("**", "^"):
            self.take()
            self.enter()
            exponent = self.unary()
            self.depth -= 1
            return BinOp("**", base, exponent)
        return base

    def atom(self) -> Expr:
        tok = self.tok
        if tok.kind == "num":
            self.take()
            value = float(tok.text)
            if not math.isfinite(value):
                raise self.fail("number too large for a float (it would be inf)", tok)
            return Num(value)
        if tok.text == "(":
            self.take()
            self.enter()
            inner = self.sum()
            self.depth -= 1
            self.take(")")
            return inner
        if tok.kind == "name":
            self.take()
            if self.tok.text == "(":
                return self.call(tok)
            return self.name(tok)
        raise self.fail("expected a number, a variable, a function call or '('", tok)

    def name(self, tok: _Token) -> Expr:
        name = tok.text
        if name in _CONSTANTS:
            return Num(_CONSTANTS[name])
        if name == "t":
            return Var("t")
        m = re.fullmatch(r"x([1-9]\d*)", name)
        if m and int(m.group(1)) <= self.n_states:
            return Var(name)
        if m:
            raise self.fail(
                f"state variable {name} does not exist (the state has {self.n_states} "
                f"components: x1…x{self.n_states})",
                tok,
            )
        if name in FUNCTIONS:
            raise self.fail(f"function {name} must be called, e.g. {name}(x1)", tok)
        raise self.fail(f"unknown name {name!r}; allowed: x1…x{self.n_states}, t, pi, e", tok)

    def call(self, tok: _Token) -> Expr:
        func = tok.text
        if func not in FUNCTIONS:
            raise self.fail(
                f"unknown function {func!r}; allowed: {', '.join(sorted(FUNCTIONS))}", tok
            )
        self.take("(")
        self.enter()
        args = [self.sum()]
        while self.tok.text == ",":
            self.take()
            args.append(self.sum())
        self.take(")")
        self.depth -= 1
        if len(args) != FUNCTIONS[func]:
            raise self.fail(f"{func} takes {FUNCTIONS[func]} argument(s), got {len(args)}", tok)
        return Call(func, tuple(args))


def parse_expression(text: object, *, n_states: int, where: str = "expression") -> Expr:
    """Parse ``text`` in the restricted grammar of this module.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"-sin(x1) - x2"``.
    n_states : int
        Number of state components; ``x1 … x{n_states}`` are the allowed variables.
    where : str
        Where the text came from (file and key), used in error messages.

    Returns
    -------
    Expr
        The expression tree.

    Raises
    ------
    ExpressionError
        Anything outside the grammar, with the position and the allowed forms.

    Examples
    --------
    >>> tree = parse_expression("-sin(x1) - x2", n_states=2)
    >>> to_text(tree)
    '(-sin(x1) - x2)'
    """
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ExpressionError(
            f'{where}: expected an expression as a string (e.g. "-x2"), got '
            f"{type(text).__name__} {text!r}"
        )
    if not isinstance(text, str):
        if not math.isfinite(text):
            raise ExpressionError(f"{where}: {text!r} is not a finite number")
        return Num(float(text))
    if len(text) > MAX_LENGTH:
        raise ExpressionError(
            f"{where}: expression is {len(text)} characters long; the limit is {MAX_LENGTH}"
        )
    if not text.strip():
        raise ExpressionError(f'{where}: the expression is empty; write e.g. "0"')
    return _Parser(text, n_states, where).parse()


def variables(expr: Expr) -> frozenset[str]:
    """The variables an expression uses (``"t"``, ``"x1"``, …).

    Examples
    --------
    >>> sorted(variables(parse_expression("x2 * sin(t)", n_states=2)))
    ['t', 'x2']
    """
    if isinstance(expr, Var):
        return frozenset({expr.name})
    if isinstance(expr, Num):
        return frozenset()
    if isinstance(expr, Neg):
        return variables(expr.arg)
    if isinstance(expr, Call):
        return frozenset().union(*(variables(a) for a in expr.args))
    return variables(expr.left) | variables(expr.right)


def to_text(expr: Expr) -> str:
    """Render an expression tree back to text (fully parenthesized binary operations)."""
    if isinstance(expr, Num):
        return repr(expr.value)
    if isinstance(expr, Var):
        return expr.name
    if isinstance(expr, Neg):
        return f"-{to_text(expr.arg)}"
    if isinstance(expr, Call):
        return f"{expr.func}({', '.join(to_text(a) for a in expr.args)})"
    return f"({to_text(expr.left)} {expr.op} {to_text(expr.right)})"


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
    >>> to_text(derivative(parse_expression("x1*sin(x2)", n_states=2), "x2"))
    '(x1 * cos(x2))'
    """
    return _simplify(_d(expr, var))


def _eval(expr: Expr, env: dict[str, np.ndarray]) -> np.ndarray:
    if isinstance(expr, Num):
        return np.float64(expr.value)
    if isinstance(expr, Var):
        return env[expr.name]
    if isinstance(expr, Neg):
        return -_eval(expr.arg, env)
    if isinstance(expr, Call):
        return _NUMPY[expr.func](*(_eval(a, env) for a in expr.args))
    a, b = _eval(expr.left, env), _eval(expr.right, env)
    if expr.op == "+":
        return a + b
    if expr.op == "-":
        return a - b
    if expr.op == "*":
        return a * b
    if expr.op == "/":
        return a / b
    return np.power(a, b)


def compile_vector(
    exprs: list[Expr] | tuple[Expr, ...], *, n_states: int
) -> Callable[[float, np.ndarray], np.ndarray]:
    """Turn a list of expressions into ``F(t, x) -> ndarray`` of their values.

    ``x`` may be one state ``(n,)`` (result ``(len(exprs),)``) or a batch
    ``(N, n)`` (result ``(N, len(exprs))``).  Evaluation walks the parsed tree
    with numpy; no text is ever executed.

    Examples
    --------
    >>> F = compile_vector([parse_expression(s, n_states=2) for s in ("-x2", "x1*t")], n_states=2)
    >>> F(2.0, np.array([1.0, 3.0])).tolist()
    [-3.0, 2.0]
    """
    trees = tuple(exprs)

    def evaluate(t: float, x: np.ndarray) -> np.ndarray:
        xa = np.asarray(x, dtype=float)
        env = {f"x{i + 1}": xa[..., i] for i in range(n_states)}
        env["t"] = np.float64(t)
        shape = xa.shape[:-1]
        with np.errstate(all="ignore"):
            cols = [np.broadcast_to(_eval(e, env), shape) for e in trees]
        return np.stack(cols, axis=-1).astype(float) if cols else np.zeros(shape + (0,))

    return evaluate
