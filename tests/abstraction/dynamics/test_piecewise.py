"""PiecewiseAffineLaw: interpolation, exactness on affine data, continuity, projection.

Independent checks: an affine function's vertex values interpolate back to the same
function everywhere (exact arithmetic up to round-off); a random law agrees across
every facet; outside the domain the law equals its value at the projection, which
scipy's SLSQP finds independently; the stated Lipschitz constant holds on random pairs.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize

from abstraction.dynamics import PiecewiseAffineLaw, project_onto_polytope
from abstraction.geometry import box
from abstraction.partition import build_partition

PART = build_partition(box([[0, 3], [0, 2]]), {}, max_cell_size=0.7)
DOMAIN = (np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]]), np.array([3.0, 0, 2, 0]))


def _law(U):
    return PiecewiseAffineLaw(mesh=PART, vertex_inputs=U, domain_A=DOMAIN[0], domain_b=DOMAIN[1])


def test_affine_vertex_values_give_back_the_affine_function():
    K = np.array([[0.3, -1.2], [2.0, 0.5]])
    k = np.array([0.1, -0.4])
    law = _law(PART.points @ K.T + k)
    rng = np.random.default_rng(1)
    xs = rng.uniform([0, 0], [3, 2], size=(200, 2))
    np.testing.assert_allclose(law(xs), xs @ K.T + k, atol=1e-10)
    np.testing.assert_allclose(law.K, np.broadcast_to(K, law.K.shape), atol=1e-10)
    assert law.lipschitz == pytest.approx(tuple(np.linalg.norm(K, axis=1)))


def test_a_random_law_is_continuous_across_facets():
    rng = np.random.default_rng(2)
    law = _law(rng.normal(size=(len(PART.points), 2)))
    for cell in range(PART.n_cells):
        for f in range(3):
            other = int(PART.neighbours[cell, f])
            if other < 0:
                continue
            y = rng.dirichlet([1, 1]) @ PART.facet_vertices(cell, f)
            np.testing.assert_allclose(
                law.K[cell] @ y + law.k[cell], law.K[other] @ y + law.k[other], atol=1e-9
            )


@given(st.floats(-3.0, 6.0), st.floats(-3.0, 5.0))
def test_outside_the_domain_the_law_is_its_value_at_the_projection(x, y):
    rng = np.random.default_rng(3)
    law = _law(rng.normal(size=(len(PART.points), 1)))
    p = np.array([x, y])
    proj = project_onto_polytope(DOMAIN[0], DOMAIN[1], p)
    ref = minimize(
        lambda q: float(np.sum((q - p) ** 2)),
        np.clip(p, [0, 0], [3, 2]),
        constraints=[{"type": "ineq", "fun": lambda q: DOMAIN[1] - DOMAIN[0] @ q}],
        method="SLSQP",
        options={"ftol": 1e-14},
    )
    np.testing.assert_allclose(proj, ref.x, atol=1e-6)
    np.testing.assert_allclose(law(p), law(proj), atol=1e-9)


@given(st.lists(st.floats(-2.0, 5.0), min_size=4, max_size=4))
def test_the_stated_lipschitz_constant_holds_everywhere(v):
    rng = np.random.default_rng(4)
    law = _law(rng.normal(size=(len(PART.points), 2)))
    a, b = np.array(v[:2]), np.array(v[2:])
    gap = np.abs(law(a) - law(b))
    assert (gap <= np.array(law.lipschitz) * np.linalg.norm(a - b) + 1e-9).all()


def test_point_location_agrees_with_a_brute_force_search():
    rng = np.random.default_rng(5)
    law = _law(rng.normal(size=(len(PART.points), 1)))
    for y in rng.uniform([0, 0], [3, 2], size=(300, 2)):
        cell = law.cell_of(y)
        lam = PART.barycentric(np.arange(PART.n_cells), np.broadcast_to(y, (PART.n_cells, 2)))
        assert lam[cell].min() >= -1e-9
