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
before anything is evaluated.  Expressions are differentiated symbolically and
evaluated with numpy by :mod:`ltlsyn.expressions.evaluation`.
"""

from __future__ import annotations

import math
import re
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
    "NUMPY_FUNCTIONS",
    "parse_expression",
    "to_text",
    "variables",
]

#: Longest expression text accepted (characters).
MAX_LENGTH = 2000
#: Deepest nesting accepted (parentheses, unary signs, powers).
MAX_DEPTH = 60

_CONSTANTS = {"pi": math.pi, "e": math.e}
#: The numpy function behind each name an expression may call.
NUMPY_FUNCTIONS = {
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
FUNCTIONS: dict[str, int] = {
    name: 2 if name in ("atan2", "min", "max") else 1 for name in NUMPY_FUNCTIONS
}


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
