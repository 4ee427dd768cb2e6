"""Exact rational arithmetic for the certificate check (``fractions.Fraction``).

Every float of ``controller.json`` is a dyadic rational, and :func:`q` turns it
into that rational exactly; sums, products and the small linear systems of a
simplex are then exact.  Square roots and logarithms are bounded, not
approximated: :func:`sqrt_upper` is a rational ``r`` with ``r² ≥ x``, and
:func:`log_upper` a rational upper bound of ``ln x`` from the series of
``2 atanh``, with its remainder bounded.

Examples
--------
>>> from fractions import Fraction
>>> q(0.1) == Fraction(3602879701896397, 36028797018963968)
True
>>> r = sqrt_upper(Fraction(2)); r * r >= 2, float(r) - 2 ** 0.5 < 1e-14
(True, True)
>>> import math; 0 <= float(log_upper(Fraction(3))) - math.log(3) < 1e-15
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

__all__ = [
    "q",
    "qvec",
    "dot",
    "sub",
    "inverse",
    "sqrt_upper",
    "log_upper",
    "inverse_log_mean_upper",
    "nearest_sq_distance",
    "lambda_max_bounded",
]

Vec = list[Fraction]


def q(x: float | int) -> Fraction:
    """The exact rational value of a float."""
    return Fraction(x)


def qvec(xs: Sequence[float]) -> Vec:
    """A vector of exact rationals."""
    return [Fraction(x) for x in xs]


def dot(a: Sequence[Fraction], b: Sequence[Fraction]) -> Fraction:
    """``a · b`` exactly."""
    return sum((x * y for x, y in zip(a, b, strict=True)), Fraction(0))


def sub(a: Sequence[Fraction], b: Sequence[Fraction]) -> Vec:
    """``a − b`` exactly."""
    return [x - y for x, y in zip(a, b, strict=True)]


def inverse(M: Sequence[Sequence[Fraction]]) -> list[Vec] | None:
    """The inverse of a square matrix by Gauss–Jordan elimination (None if singular)."""
    n = len(M)
    A = [list(row) + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(M)]
    for col in range(n):
        pivot = next((r for r in range(col, n) if A[r][col] != 0), None)
        if pivot is None:
            return None
        A[col], A[pivot] = A[pivot], A[col]
        p = A[col][col]
        A[col] = [v / p for v in A[col]]
        for r in range(n):
            if r != col and A[r][col] != 0:
                f = A[r][col]
                A[r] = [a - f * b for a, b in zip(A[r], A[col], strict=True)]
    return [row[n:] for row in A]


def _limit(x: Fraction, bits: int = 64, *, up: bool = True) -> Fraction:
    """``x`` rounded up (or down) to ``bits`` significant bits (keeps the numbers small)."""
    if x == 0:
        return x
    scale = Fraction(2) ** (bits - max(int(math.log2(abs(float(x)) or 1.0)), -1000))
    scaled = x * scale
    return Fraction(math.ceil(scaled) if up else math.floor(scaled), 1) / scale


def inverse_log_mean_upper(a: Fraction, b: Fraction) -> Fraction:
    """An upper bound of ``1 / L(a, b)``, ``L(a, b) = (a − b)/ln(a/b)`` the logarithmic mean.

    With ``r = hi/lo − 1``: for ``r ≤ 10⁻³`` the alternating series gives
    ``ln(1 + r) ≤ r − r²/2 + r³/3 − r⁴/4 + r⁵/5`` (exact, no rounding); otherwise ``1/L``
    decreases in each argument, so both are rounded down to 64 bits and the
    logarithm is bounded above (:func:`log_upper`).
    """
    if a <= 0 or b <= 0:
        raise ValueError("inverse_log_mean_upper: arguments must be > 0")
    hi, lo = (a, b) if a >= b else (b, a)
    r = (hi - lo) / lo
    if r <= Fraction(1, 1000):  # 1/L = ln(1+r)/(lo r); the alternating series, cut after r⁵/5
        return (1 - r / 2 + r**2 / 3 - r**3 / 4 + r**4 / 5) / lo
    hi, lo = _limit(hi, up=False), _limit(lo, up=False)
    return log_upper(hi / lo) / (hi - lo)


def sqrt_upper(x: Fraction) -> Fraction:
    """A rational ``r ≥ √x`` within a few ulps (``x ≥ 0``)."""
    if x < 0:
        raise ValueError("sqrt_upper: negative argument")
    if x == 0:
        return Fraction(0)
    r = Fraction(math.sqrt(float(x)))
    if r * r >= x:  # exact (a perfect square) or already above
        return r
    r = _limit(r * (1 + Fraction(1, 2**50)))
    while r * r < x:  # float rounding went low: step up
        r = _limit(r * (1 + Fraction(1, 2**48)))
    return r


def log_upper(x: Fraction, *, terms: int = 40) -> Fraction:
    """A rational upper bound of ``ln x`` for ``x ≥ 1``.

    ``ln x = 2 Σ_{k≥0} z^{2k+1}/(2k+1)`` with ``z = (x−1)/(x+1) ∈ [0, 1)``; the
    terms after the first ``K`` sum to at most ``2 z^{2K+1} / ((2K+1)(1 − z²))``.
    """
    if x < 1:
        raise ValueError("log_upper: argument below 1")
    x = _limit(x)
    shift = 0
    while x > 2:  # ln x = ln 2 · s + ln(x / 2^s), with ln 2 bounded the same way
        x /= 2
        shift += 1
    z = (x - 1) / (x + 1)
    z2, power, total = z * z, z, Fraction(0)
    for k in range(terms):
        total += power / (2 * k + 1)
        power *= z2
    remainder = power / ((2 * terms + 1) * (1 - z2))
    bound = 2 * (total + remainder)
    if shift:
        bound += shift * log_upper(Fraction(2), terms=terms)
    return bound


def nearest_sq_distance(V: Sequence[Vec], y: Vec) -> Fraction:
    """The squared Euclidean distance from ``y`` to the simplex with vertices ``V``, exactly.

    Over every face (vertex subset), the projection onto its affine hull, kept
    when its barycentric coordinates are ≥ 0; the least of those distances.
    """
    k = len(V)
    best: Fraction | None = None
    for mask in range(1, 2**k):
        face = [V[i] for i in range(k) if mask >> i & 1]
        E = [sub(v, face[0]) for v in face[1:]]
        r = sub(y, face[0])
        if E:
            G = [[dot(a, b) for b in E] for a in E]
            Gi = inverse(G)
            if Gi is None:
                continue
            rhs = [dot(a, r) for a in E]
            coef = [dot(row, rhs) for row in Gi]
            if any(c < 0 for c in coef) or sum(coef) > 1:
                continue
            p = list(face[0])
            for c, e in zip(coef, E, strict=True):
                p = [pi + c * ei for pi, ei in zip(p, e, strict=True)]
            d = sub(y, p)
        else:
            d = r
        value = dot(d, d)
        if best is None or value < best:
            best = value
    assert best is not None
    return best


def _det(M: list[list[Fraction]]) -> Fraction:
    n = len(M)
    if n == 1:
        return M[0][0]
    if n == 2:
        return M[0][0] * M[1][1] - M[0][1] * M[1][0]
    return sum(
        ((-1) ** j * M[0][j] * _det([row[:j] + row[j + 1 :] for row in M[1:]]) for j in range(n)),
        Fraction(0),
    )


def lambda_max_bounded(S: list[list[Fraction]], mu: Fraction) -> bool:
    """Whether ``λ_max(S) ≤ mu`` for a symmetric ``S``: ``mu I − S`` is positive semidefinite.

    Exactly, by all principal minors ≥ 0 (fine for the small ``n`` of a cell).
    """
    n = len(S)
    D = [[(mu if i == j else Fraction(0)) - S[i][j] for j in range(n)] for i in range(n)]
    for mask in range(1, 2**n):
        idx = [i for i in range(n) if mask >> i & 1]
        if _det([[D[i][j] for j in idx] for i in idx]) < 0:
            return False
    return True
