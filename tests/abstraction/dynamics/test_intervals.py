"""Interval arithmetic: every value at sampled members lies in the enclosure (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from abstraction.dynamics.intervals import Interval, interval_function
from abstraction.exceptions import DynamicsError

finite = st.floats(-50, 50, allow_nan=False)


@st.composite
def intervals(draw: st.DrawFn) -> Interval:
    a, b = draw(finite), draw(finite)
    return Interval(min(a, b), max(a, b))


def members(iv: Interval, k: int = 64) -> np.ndarray:
    """The ends, the midpoint and points spread over the interval."""
    return np.unique(np.r_[np.linspace(iv.lo, iv.hi, k), iv.lo, iv.hi, 0.5 * (iv.lo + iv.hi)])


def inside(values: np.ndarray, iv: Interval) -> bool:
    values = values[np.isfinite(values)]
    return bool(np.all((values >= iv.lo) & (values <= iv.hi)))


UNARY = {
    "sin": np.sin,
    "cos": np.cos,
    "exp": np.exp,
    "tanh": np.tanh,
    "atan": np.arctan,
    "abs": np.abs,
    "sign": np.sign,
    "cosh": np.cosh,
    "sinh": np.sinh,
}


@settings(max_examples=200, deadline=None)
@given(intervals(), st.sampled_from(sorted(UNARY)))
def test_unary_functions_enclose_their_values(x, name):
    with np.errstate(all="ignore"):
        values = UNARY[name](members(x))
    assert inside(values, interval_function(name)(x))


@settings(max_examples=200, deadline=None)
@given(intervals(), intervals(), st.sampled_from(["+", "-", "*", "/"]))
def test_arithmetic_encloses_every_pair(x, y, op):
    X, Y = np.meshgrid(members(x, 16), members(y, 16))
    with np.errstate(all="ignore"):
        values = {"+": X + Y, "-": X - Y, "*": X * Y, "/": X / Y}[op].ravel()
    result = {"+": x + y, "-": x - y, "*": x * y, "/": x / y}[op]
    assert inside(values, result)


@settings(max_examples=200, deadline=None)
@given(intervals(), st.integers(-4, 6))
def test_integer_powers(x, k):
    with np.errstate(all="ignore"):
        values = members(x) ** float(k)
    assert inside(values, x**k)


@pytest.mark.parametrize(
    ("name", "iv", "expected"),
    [
        ("log", Interval(0.0, 1.0), -math.inf),  # unbounded below at 0
        ("sqrt", Interval(-1.0, 4.0), 0.0),
        ("tan", Interval(1.0, 2.0), -math.inf),  # holds the pole π/2
    ],
)
def test_unbounded_or_clipped_ends(name, iv, expected):
    assert interval_function(name)(iv).lo <= expected


def test_the_cosine_reaches_its_extremes_inside():
    c = Interval(-0.1, math.pi + 0.1).cos()
    assert c.hi == 1.0 and c.lo == -1.0
    narrow = Interval(0.2, 0.3).cos()
    assert narrow.lo <= math.cos(0.3) and narrow.hi >= math.cos(0.2) and narrow.hi < 1.0


def test_bad_intervals_and_names_are_refused():
    with pytest.raises(DynamicsError, match="lo ≤ hi"):
        Interval(1.0, 0.0)
    with pytest.raises(DynamicsError, match="no interval extension"):
        interval_function("erf")
