"""Exact arithmetic of the certificate check against floats and brute force."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlsyn.certificate.exact import (
    inverse,
    inverse_log_mean_upper,
    lambda_max_bounded,
    log_upper,
    nearest_sq_distance,
    qvec,
    sqrt_upper,
)

positive = st.floats(1e-6, 1e6, allow_nan=False)


@given(positive)
def test_sqrt_upper_is_an_upper_bound_within_a_few_ulps(x):
    r = sqrt_upper(Fraction(x))
    assert r * r >= Fraction(x)
    assert float(r) <= math.sqrt(x) * (1 + 1e-14)


@given(st.floats(1.0, 1e8, allow_nan=False))
def test_log_upper_bounds_the_logarithm_tightly(x):
    bound = log_upper(Fraction(x))
    assert float(bound) >= math.log(x) * (1 - 1e-15)
    assert float(bound) - math.log(x) <= 1e-12 * max(1.0, math.log(x))


@given(positive, positive)
def test_the_inverse_log_mean_bound_covers_the_float_value(a, b):
    bound = float(inverse_log_mean_upper(Fraction(a), Fraction(b)))
    r = a / b - 1.0  # 1/L = log1p(r) / (b r): no cancellation when a is close to b
    if abs(r) < 1e-12:
        exact = 1 / a
    elif abs(r) < 0.5:
        exact = math.log1p(r) / (b * r)
    else:
        exact = math.log(a / b) / (a - b)
    assert bound >= exact * (1 - 1e-10)  # the float reference itself is off by round-off
    assert bound <= exact * (1 + 1e-9)


def test_inverse_of_a_rational_matrix_is_exact():
    M = [qvec(r) for r in [[2, 1, 0], [1, 3, 1], [0, 1, 4]]]
    inv = inverse(M)
    assert inv is not None
    product = [[sum(M[i][k] * inv[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    assert product == [[Fraction(int(i == j)) for j in range(3)] for i in range(3)]
    assert inverse([qvec([1, 2]), qvec([2, 4])]) is None


@given(st.lists(st.floats(-2, 2, allow_nan=False), min_size=8, max_size=8))
def test_the_exact_distance_matches_dense_sampling(values):
    V = np.array(values[:6]).reshape(3, 2)
    y = np.array(values[6:])
    if abs(np.linalg.det(V[1:] - V[0])) < 1e-3:
        return
    d2 = float(nearest_sq_distance([qvec(v) for v in V], qvec(y)))
    rng = np.random.default_rng(1)
    pts = np.vstack([V, rng.dirichlet(np.ones(3), 4000) @ V])
    assert d2 <= (np.linalg.norm(pts - y, axis=1) ** 2).min() + 1e-12
    assert math.sqrt(d2) >= np.linalg.norm(pts - y, axis=1).min() - 0.05


@given(st.lists(st.floats(-3, 3, allow_nan=False), min_size=6, max_size=6), st.floats(-5, 5))
def test_lambda_max_bound_agrees_with_eigvalsh(entries, mu):
    a, b, c, d, e, f = entries
    S = np.array([[a, b, c], [b, d, e], [c, e, f]])
    top = float(np.linalg.eigvalsh(S)[-1])
    if abs(top - mu) < 1e-9:
        return  # too close to call in floats
    Sq = [[Fraction(v) for v in row] for row in S.tolist()]
    assert lambda_max_bounded(Sq, Fraction(mu)) == (top <= mu)


def test_log_upper_refuses_arguments_below_one():
    with pytest.raises(ValueError):
        log_upper(Fraction(1, 2))
