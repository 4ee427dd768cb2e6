"""simplex_distance against brute force: the minimum over a fine barycentric grid."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from abstraction.geometry import simplex_distance


def _grid(k: int, steps: int) -> np.ndarray:
    """Barycentric weights on a grid of the (k−1)-simplex."""
    out = []
    for c in itertools.product(range(steps + 1), repeat=k - 1):
        if sum(c) <= steps:
            out.append([*c, steps - sum(c)])
    return np.array(out, dtype=float) / steps


coords = st.floats(-3.0, 3.0, allow_nan=False)


@settings(max_examples=60)
@given(
    st.integers(1, 4),
    st.lists(coords, min_size=12, max_size=12),
    st.lists(coords, min_size=3, max_size=3),
)
def test_simplex_distance_matches_a_fine_grid(k, vertex_coords, point):
    n = 3
    V = np.array(vertex_coords[: k * n]).reshape(k, n)
    x = np.array(point)
    d = simplex_distance(V, x)
    W = _grid(k, 60 if k <= 3 else 24)
    brute = np.linalg.norm(W @ V - x, axis=1).min()
    assert d <= brute + 1e-9  # never more than a point of the simplex
    # and within the grid's resolution of the true minimum
    diam = max((np.linalg.norm(a - b) for a, b in itertools.combinations(V, 2)), default=0.0)
    assert brute - d <= diam / (60 if k <= 3 else 24) * 2 + 1e-9


def test_inside_is_zero_and_a_vertex_is_its_distance():
    tri = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    assert simplex_distance(tri, [0.5, 0.5]) == 0.0
    assert simplex_distance(tri, [-3.0, -4.0]) == 5.0
