"""The runtime's simplex geometry against independent computations."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from abstraction.geometry.polytopes import simplex_distance as reference_distance
from ltlsyn.runtime.geometry import CellLocator, nearest_in_simplex, simplex_distance

coords = st.floats(-3, 3, allow_nan=False)


@given(
    st.integers(2, 3).flatmap(
        lambda n: st.tuples(
            arrays(float, (n + 1, n), elements=coords), arrays(float, n, elements=coords)
        )
    )
)
def test_nearest_point_is_in_the_simplex_and_no_sampled_point_is_nearer(case):
    V, y = case
    if abs(np.linalg.det(V[1:] - V[0])) < 1e-3:
        return  # a degenerate simplex: no cell of a mesh
    p = nearest_in_simplex(V, y)
    lam = np.linalg.solve(np.vstack([V.T, np.ones(len(V))]), np.r_[p, 1.0])
    assert lam.min() >= -1e-9
    rng = np.random.default_rng(0)
    others = rng.dirichlet(np.ones(len(V)), 2000) @ V
    assert np.linalg.norm(p - y) <= np.linalg.norm(others - y, axis=1).min() + 1e-9
    assert abs(simplex_distance(V, y) - reference_distance(V, y)) < 1e-9


def test_the_locator_finds_the_cell_of_every_point_of_a_mesh():
    from abstraction.geometry import box
    from abstraction.partition import build_partition

    part = build_partition(box([[0, 2], [0, 1]]), {}, max_cell_size=0.3)
    loc = CellLocator(part.points[part.simplices])
    rng = np.random.default_rng(3)
    for _ in range(300):
        y = rng.uniform([0, 0], [2, 1])
        c = loc.find(y)
        assert c >= 0 and part.barycentric(c, y).min() >= -1e-12
    assert loc.find(np.array([5.0, 5.0])) == -1
