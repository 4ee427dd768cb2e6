"""Interval arithmetic, rounded outward: enclosures that are proofs, not estimates.

An :class:`Interval` ``[lo, hi]`` stands for every real number in it.  Each
operation returns an interval that contains every result of the operation on
members of its operands (the *natural extension*), widened outward by a few
units in the last place so that floating-point rounding (and the libm error of
``sin``, ``exp`` …, at most a few ulps) cannot make it too narrow.  An operation
whose result is not bounded on its operands (a division by an interval holding 0,
``log`` of an interval reaching 0) returns the whole line ``[-inf, inf]``, which is
still an enclosure.

Examples
--------
>>> x = Interval(-1.0, 2.0)
>>> y = x * x - x
>>> y.lo <= -2.0 and y.hi >= 5.0    # the natural extension over-approximates x² − x
True
>>> Interval(0.0, math.pi).sin().contains(1.0)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from abstraction.exceptions import DynamicsError

__all__ = ["Interval", "interval_function"]

_ULPS = 4.0
_TINY = 1e-300


def _down(x: float) -> float:
    if math.isinf(x) or math.isnan(x):
        return -math.inf if math.isnan(x) else x
    return x - _ULPS * 2.2e-16 * abs(x) - _TINY


def _up(x: float) -> float:
    if math.isinf(x) or math.isnan(x):
        return math.inf if math.isnan(x) else x
    return x + _ULPS * 2.2e-16 * abs(x) + _TINY


@dataclass(frozen=True)
class Interval:
    """The closed interval ``[lo, hi]`` (``lo ≤ hi``; infinite ends allowed)."""

    lo: float
    hi: float

    def __post_init__(self) -> None:
        lo, hi = float(self.lo), float(self.hi)
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise DynamicsError(f"Interval: need lo ≤ hi, got [{self.lo}, {self.hi}]")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def point(cls, x: float) -> Interval:
        """The degenerate interval ``[x, x]``."""
        return cls(float(x), float(x))

    @classmethod
    def whole(cls) -> Interval:
        """``[-inf, inf]``."""
        return cls(-math.inf, math.inf)

    @staticmethod
    def _out(lo: float, hi: float) -> Interval:
        if math.isnan(lo) or math.isnan(hi):
            return Interval.whole()
        return Interval(_down(lo), _up(hi))

    @property
    def magnitude(self) -> float:
        """``max |x|`` over the interval."""
        return max(abs(self.lo), abs(self.hi))

    @property
    def is_bounded(self) -> bool:
        """Both ends finite."""
        return math.isfinite(self.lo) and math.isfinite(self.hi)

    def contains(self, x: float) -> bool:
        """Whether ``x`` lies in the interval."""
        return self.lo <= x <= self.hi

    def hull(self, other: Interval) -> Interval:
        """The smallest interval holding both."""
        return Interval(min(self.lo, other.lo), max(self.hi, other.hi))

    # arithmetic --------------------------------------------------------------------
    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        return Interval._out(self.lo + o.lo, self.hi + o.hi)

    __radd__ = __add__

    def __sub__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        return Interval._out(self.lo - o.hi, self.hi - o.lo)

    def __rsub__(self, other: float) -> Interval:
        return _as_interval(other) - self

    def __mul__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        if (self.lo == self.hi == 0.0) or (o.lo == o.hi == 0.0):
            return Interval.point(0.0)
        products = [_mul(a, b) for a in (self.lo, self.hi) for b in (o.lo, o.hi)]
        return Interval._out(min(products), max(products))

    __rmul__ = __mul__

    def __truediv__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        if o.lo <= 0.0 <= o.hi:
            return Interval.whole()
        return self * Interval._out(1.0 / o.hi, 1.0 / o.lo)

    def __rtruediv__(self, other: float) -> Interval:
        return _as_interval(other) / self

    def __pow__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        if o.lo == o.hi and float(o.lo).is_integer() and abs(o.lo) <= 64:
            k = int(o.lo)
            if k == 0:
                return Interval.point(1.0)
            if k < 0:
                return Interval.point(1.0) / self ** (-k)
            try:
                lo, hi = self.lo**k, self.hi**k
            except OverflowError:
                return Interval.whole()
            if k % 2 == 1:
                return Interval._out(lo, hi)
            if self.lo <= 0.0 <= self.hi:
                return Interval._out(0.0, max(lo, hi))
            return Interval._out(min(lo, hi), max(lo, hi))
        if self.lo <= 0.0:  # a real power of a possibly negative base
            return Interval.whole()
        return (o * self.log()).exp()

    # functions ---------------------------------------------------------------------
    def exp(self) -> Interval:
        """``exp`` (monotone)."""
        return Interval._out(_exp(self.lo), _exp(self.hi))

    def log(self) -> Interval:
        """``log``; unbounded below when the interval reaches 0."""
        if self.hi <= 0.0:
            return Interval.whole()
        lo = -math.inf if self.lo <= 0.0 else math.log(self.lo)
        return Interval._out(lo, math.log(self.hi) if math.isfinite(self.hi) else math.inf)

    def sqrt(self) -> Interval:
        """``sqrt`` of the non-negative part."""
        if self.hi < 0.0:
            return Interval.whole()
        return Interval._out(math.sqrt(max(self.lo, 0.0)), math.sqrt(self.hi))

    def abs(self) -> Interval:
        """``|x|``."""
        if self.lo >= 0.0:
            return self
        if self.hi <= 0.0:
            return -self
        return Interval(0.0, self.magnitude)

    def sign(self) -> Interval:
        """``sign(x)`` ∈ {−1, 0, 1}."""
        lo = -1.0 if self.lo < 0.0 else (0.0 if self.lo == 0.0 else 1.0)
        hi = 1.0 if self.hi > 0.0 else (0.0 if self.hi == 0.0 else -1.0)
        return Interval(lo, hi)

    def sin(self) -> Interval:
        """``sin``: the extreme points of the sine inside the interval are included."""
        return (self - math.pi / 2).cos()

    def cos(self) -> Interval:
        """``cos``: ``1`` where the interval holds a multiple of 2π, ``−1`` an odd multiple of π."""
        if not self.is_bounded or self.hi - self.lo >= 2 * math.pi:
            return Interval(-1.0, 1.0)
        values = [math.cos(self.lo), math.cos(self.hi)]
        k_lo, k_hi = math.ceil(self.lo / math.pi - 1e-12), math.floor(self.hi / math.pi + 1e-12)
        for k in range(k_lo, k_hi + 1):
            values.append(1.0 if k % 2 == 0 else -1.0)
        lo, hi = min(values), max(values)
        return Interval(max(-1.0, _down(lo)), min(1.0, _up(hi)))

    def tan(self) -> Interval:
        """``tan``; unbounded when the interval holds a pole."""
        if not self.is_bounded:
            return Interval.whole()
        k = math.floor((self.lo + math.pi / 2) / math.pi)
        if (self.hi + math.pi / 2) / math.pi >= k + 1 - 1e-12:
            return Interval.whole()
        return Interval._out(math.tan(self.lo), math.tan(self.hi))

    def _monotone(
        self, f: object, lo_domain: float = -math.inf, hi_domain: float = math.inf
    ) -> Interval:
        fn = f  # a monotone increasing function on its domain
        lo, hi = max(self.lo, lo_domain), min(self.hi, hi_domain)
        if lo > hi:
            return Interval.whole()
        return Interval._out(fn(lo), fn(hi))  # type: ignore[operator]

    def tanh(self) -> Interval:
        """``tanh`` (monotone)."""
        out = self._monotone(math.tanh)
        return Interval(max(out.lo, -1.0), min(out.hi, 1.0))

    def sinh(self) -> Interval:
        """``sinh`` (monotone)."""
        return self._monotone(_sinh)

    def cosh(self) -> Interval:
        """``cosh`` (least at 0)."""
        a = self.abs()
        return Interval._out(_cosh(a.lo), _cosh(a.hi))

    def atan(self) -> Interval:
        """``atan`` (monotone)."""
        return self._monotone(math.atan)

    def asin(self) -> Interval:
        """``asin`` on the part inside [−1, 1]."""
        return self._monotone(math.asin, -1.0, 1.0)

    def acos(self) -> Interval:
        """``acos`` on the part inside [−1, 1] (decreasing)."""
        lo, hi = max(self.lo, -1.0), min(self.hi, 1.0)
        if lo > hi:
            return Interval.whole()
        return Interval._out(math.acos(hi), math.acos(lo))


def _as_interval(x: Interval | float) -> Interval:
    return x if isinstance(x, Interval) else Interval.point(float(x))


def _mul(a: float, b: float) -> float:
    if a == 0.0 or b == 0.0:
        return 0.0  # 0 · inf is 0 here: the finite operand is exactly 0
    return a * b


def _exp(x: float) -> float:
    return math.inf if x > 709.0 else math.exp(x)


def _sinh(x: float) -> float:
    return math.copysign(math.inf, x) if abs(x) > 709.0 else math.sinh(x)


def _cosh(x: float) -> float:
    return math.inf if abs(x) > 709.0 else math.cosh(x)


def _atan2(y: Interval, x: Interval) -> Interval:
    if x.lo > 0.0:
        return (y / x).atan()
    return Interval._out(-math.pi, math.pi)  # math.pi is a hair below π


def _min(a: Interval, b: Interval) -> Interval:
    return Interval(min(a.lo, b.lo), min(a.hi, b.hi))


def _max(a: Interval, b: Interval) -> Interval:
    return Interval(max(a.lo, b.lo), max(a.hi, b.hi))


_FUNCTIONS = {
    "sin": Interval.sin,
    "cos": Interval.cos,
    "tan": Interval.tan,
    "exp": Interval.exp,
    "log": Interval.log,
    "sqrt": Interval.sqrt,
    "abs": Interval.abs,
    "tanh": Interval.tanh,
    "sinh": Interval.sinh,
    "cosh": Interval.cosh,
    "atan": Interval.atan,
    "asin": Interval.asin,
    "acos": Interval.acos,
    "sign": Interval.sign,
    "atan2": _atan2,
    "min": _min,
    "max": _max,
}


def interval_function(name: str) -> object:
    """The interval extension of a named elementary function (``"sin"``, ``"atan2"`` …).

    Examples
    --------
    >>> f = interval_function("max")
    >>> f(Interval(0.0, 1.0), Interval(0.5, 2.0))
    Interval(lo=0.5, hi=2.0)
    """
    try:
        return _FUNCTIONS[name]
    except KeyError:
        raise DynamicsError(
            f"interval_function: no interval extension of {name!r}; known: {sorted(_FUNCTIONS)}"
        ) from None
