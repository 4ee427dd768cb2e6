"""Batched small LPs: vertex enumeration and the HiGHS block LP against one linprog per LP."""

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given
from hypothesis import strategies as st

from abstraction.certify.vertex_lp import enumeration_cost, solve_small_lps
from abstraction.exceptions import LawError

seeds = st.integers(0, 2**32 - 1)


def random_bounded_lps(rng, L, d, extra_rows):
    """Random rows plus a box |z| ≤ 1..3 (so every LP is bounded and pointed), with padding."""
    G = rng.normal(size=(L, extra_rows, d))
    g = rng.uniform(-0.5, 1.0, size=(L, extra_rows))
    box = np.concatenate([np.eye(d), -np.eye(d)])
    G = np.concatenate([G, np.broadcast_to(box, (L, 2 * d, d)), np.zeros((L, 1, d))], axis=1)
    g = np.concatenate([g, rng.uniform(1, 3, size=(L, 2 * d)), np.ones((L, 1))], axis=1)
    return G, g


def reference(G, g, c):
    values = []
    for Gl, gl in zip(G, g, strict=True):
        res = scipy.optimize.linprog(-c, A_ub=Gl, b_ub=gl, bounds=(None, None), method="highs")
        values.append(-res.fun if res.status == 0 else -np.inf)
    return np.array(values)


@given(seed=seeds, d=st.integers(1, 4), extra=st.integers(0, 5))
def test_both_methods_find_the_optimum_of_every_lp(seed, d, extra):
    rng = np.random.default_rng(seed)
    G, g = random_bounded_lps(rng, 12, d, extra)
    c = rng.normal(size=d)
    expected = reference(G, g, c)
    for method in ("enumeration", "highs"):
        sol = solve_small_lps(G, g, c, method=method)
        assert sol.method == method
        np.testing.assert_array_equal(sol.feasible, np.isfinite(expected))
        ok = sol.feasible
        np.testing.assert_allclose(sol.value[ok], expected[ok], rtol=1e-7, atol=1e-7)
        slack = g[ok] - np.einsum("lrd,ld->lr", G[ok], sol.z[ok])
        assert (slack >= -1e-7).all()
        np.testing.assert_allclose(sol.z[ok] @ c, sol.value[ok], atol=1e-9)


def test_tie_break_picks_the_optimal_vertex_nearest_the_given_point():
    # max z1 over the square [-1, 1]²: the optimal face is the top edge, vertices (±1, 1)
    G = np.array([[[1, 0], [-1, 0], [0, 1], [0, -1]]], dtype=float).repeat(2, axis=0)
    g = np.ones((2, 4))
    sol = solve_small_lps(G, g, [0.0, 1.0], near=[[0.9, 0.0], [-0.9, 0.0]])
    np.testing.assert_allclose(sol.z, [[1.0, 1.0], [-1.0, 1.0]])


def test_infeasible_lps_are_reported():
    G = np.array([[[1.0], [-1.0]], [[1.0], [-1.0]]])
    g = np.array([[1.0, -2.0], [1.0, 1.0]])  # z ≤ 1 and z ≥ 2: infeasible; then [-1, 1]
    for method in ("enumeration", "highs"):
        sol = solve_small_lps(G, g, [1.0], method=method)
        assert sol.feasible.tolist() == [False, True]
        assert sol.value[1] == pytest.approx(1.0)


def test_auto_method_and_errors():
    assert enumeration_cost(7, 3) == 35
    G, g = random_bounded_lps(np.random.default_rng(0), 3, 2, 2)
    assert solve_small_lps(G, g, [1.0, 0.0]).method == "enumeration"
    G_big, g_big = random_bounded_lps(np.random.default_rng(0), 3, 6, 10)
    assert solve_small_lps(G_big, g_big, np.ones(6)).method == "highs"
    with pytest.raises(LawError, match="method"):
        solve_small_lps(G, g, [1.0, 0.0], method="simplex")
    with pytest.raises(LawError, match=r"\(L, r, d\)"):
        solve_small_lps(np.ones((2, 2)), np.ones(2), [1.0, 0.0])
