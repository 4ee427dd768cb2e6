"""The run's dense output: evaluated at any times, in any order, point by point."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from ltlsyn.execution.runs import DenseTrajectory


def _piecewise(n_segments: int) -> DenseTrajectory:
    """Segments [k, k+1] of ż = −(k + 1) z on an augmented state of size 2."""
    segments = []
    z = np.array([1.0, 2.0])
    for k in range(n_segments):
        sol = solve_ivp(lambda t, y, k=k: -(k + 1) * y, (k, k + 1), z, dense_output=True)
        segments.append((float(k), float(k + 1), sol.sol))
        z = sol.y[:, -1]
    return DenseTrajectory(tuple(segments), n=1)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 12),
    st.lists(st.floats(-0.5, 12.5, allow_nan=False), min_size=1, max_size=60),
)
def test_a_batch_is_each_time_on_its_own_segment(n_segments, times):
    """Any order of query times gives, at each time, its own segment's value (or the
    nearest end's, outside the run), as one query per time would."""
    dense = _piecewise(n_segments)
    got = dense(np.array(times))
    starts = [seg[0] for seg in dense.segments]
    for t, row in zip(times, got, strict=True):
        k = min(max(int(np.searchsorted(starts, t, side="right")) - 1, 0), n_segments - 1)
        t0, t1, sol = dense.segments[k]
        expected = np.asarray(sol(min(max(t, t0), t1))).reshape(-1)
        np.testing.assert_allclose(row, expected, rtol=1e-12, atol=0)  # (vector vs scalar call)
