from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from ltlsyn.monitor import membership, speed_bound, timeline


def line(p0, v):
    p0, v = np.asarray(p0, float), np.asarray(v, float)
    return lambda s: p0 + np.asarray(s, float)[:, None] * v


def ball_interval(p0, v, c, r):
    """Times where |p0 + s v - c| <= r, by the quadratic formula."""
    d = np.asarray(p0, float) - c
    a, b, cc = v @ v, 2 * d @ v, d @ d - r * r
    disc = b * b - 4 * a * cc
    if disc <= 0:
        return None
    q = np.sqrt(disc)
    return (-b - q) / (2 * a), (-b + q) / (2 * a)


def box_interval(p0, v, lo, hi):
    """Times where lo <= p0 + s v <= hi, by slab clipping."""
    s0, s1 = -np.inf, np.inf
    for i in range(len(p0)):
        if v[i] == 0:
            if not lo[i] <= p0[i] <= hi[i]:
                return None
            continue
        a, b = (lo[i] - p0[i]) / v[i], (hi[i] - p0[i]) / v[i]
        s0, s1 = max(s0, min(a, b)), min(s1, max(a, b))
    return (s0, s1) if s0 < s1 else None


def box_region(lo, hi):
    n = len(lo)
    A = np.vstack([np.eye(n), -np.eye(n)])
    return SimpleNamespace(A=A, b=np.concatenate([hi, -np.asarray(lo)]))


coords = st.floats(-3, 3, allow_nan=False)


@given(
    p0=st.tuples(coords, coords),
    v=st.tuples(coords, coords),
    c=st.tuples(coords, coords),
    r=st.floats(0.05, 2),
    n_grid=st.integers(2, 6),
)
def test_ball_crossings_match_the_quadratic_formula(p0, v, c, r, n_grid):
    v = np.array(v)
    assume(np.linalg.norm(v) > 1e-3)
    for q in (np.array(p0), np.array(p0) + v):
        assume(abs(np.linalg.norm(q - np.array(c)) - r) > 1e-6)
    # no (near-)tangency: the closest approach is not within 1e-6 of the circle
    s_star = np.clip((np.array(c) - np.array(p0)) @ v / (v @ v), 0, 1)
    assume(abs(np.linalg.norm(np.array(p0) + s_star * v - np.array(c)) - r) > 1e-6)
    g = membership("r", SimpleNamespace(center=np.array(c), radius=r))
    tl = timeline(line(p0, v), [g], np.linspace(0, 1, n_grid), speed=float(np.linalg.norm(v)))
    exact = ball_interval(p0, v, np.array(c), r)
    expected = [] if exact is None else [s for s in exact if 0 < s < 1]
    # a crossing deeper than the tolerance is found; shallow (grazing) ones may not be
    if exact is not None:
        depth = r - np.linalg.norm(np.array(p0) + np.clip(np.mean(exact), 0, 1) * v - c)
        if (
            depth < 1e-6
            or min(abs(s) for s in exact) < 1e-9
            or min(abs(s - 1) for s in exact) < 1e-9
        ):
            return
    np.testing.assert_allclose(tl.times, expected, atol=1e-9)
    for s in np.linspace(0, 1, 23):
        inside = np.linalg.norm(np.array(p0) + s * v - c) <= r
        if min([abs(s - e) for e in expected] or [1]) > 1e-6:
            assert ("r" in tl.label_at(s)) == inside


@given(
    p0=st.tuples(coords, coords, coords),
    v=st.tuples(coords, coords, coords),
    lo=st.tuples(coords, coords, coords),
    size=st.tuples(*[st.floats(0.1, 2)] * 3),
)
def test_box_crossings_match_slab_clipping(p0, v, lo, size):
    v, lo, p0 = np.array(v), np.array(lo), np.array(p0)
    hi = lo + np.array(size)
    # generic position: no motion parallel to a face within 1e-6 of it, no start or end on a face
    assume(np.all(np.abs(v) > 1e-6))
    for q in (p0, p0 + v):
        assume(np.all(np.abs(q - lo) > 1e-6) and np.all(np.abs(q - hi) > 1e-6))
    g = membership("b", box_region(lo, hi))
    tl = timeline(line(p0, v), [g], np.array([0.0, 1.0]), speed=float(np.linalg.norm(v)))
    exact = box_interval(np.array(p0), v, lo, hi)
    if exact is not None:
        mid = np.array(p0) + np.clip(np.mean(exact), 0, 1) * v
        depth = np.min(np.concatenate([mid - lo, hi - mid]))
        if (
            depth < 1e-6
            or exact[1] - exact[0] < 1e-6
            or min(abs(exact[0]), abs(exact[1]), abs(exact[0] - 1), abs(exact[1] - 1)) < 1e-9
        ):
            return
    expected = [] if exact is None else [s for s in exact if 0 < s < 1]
    np.testing.assert_allclose(tl.times, expected, atol=1e-9)


def test_a_brief_visit_between_two_samples_is_found():
    # a circle of radius 1 around the origin, sampled only at its start and end;
    # the small ball near (0, 1) is visited for a short moment in between
    def circle(s):
        s = np.asarray(s, float)
        return np.stack([np.cos(2 * np.pi * s), np.sin(2 * np.pi * s)], axis=-1)

    g = membership("blip", SimpleNamespace(center=np.array([0.0, 1.02]), radius=0.05))
    tl = timeline(circle, [g], np.array([0.0, 1.0]), speed=2 * np.pi)
    assert [sorted(w) for w in tl.word()] == [[], ["blip"], []]
    # crossing times are where |circle(s) - c| = r, checked independently
    for s in tl.times:
        assert np.linalg.norm(circle([s])[0] - [0, 1.02]) == pytest.approx(0.05, abs=1e-10)


def test_labels_at_crossings_and_overlaps():
    g1 = membership("a", SimpleNamespace(center=np.array([1.0, 0.0]), radius=0.5))
    g2 = membership("b", box_region([1.2, -1], [3, 1]))
    tl = timeline(line([0, 0], [1, 0]), [g1, g2], np.linspace(0, 4, 5), speed=1.0)
    np.testing.assert_allclose(tl.times, [0.5, 1.2, 1.5, 3.0], atol=1e-12)
    assert tl.word() == [frozenset(), frozenset("a"), frozenset("ab"), frozenset("b"), frozenset()]
    assert tl.label_at(1.5) == frozenset("ab")  # on a's boundary: still in a (closed)
    assert tl.word(1.3, 2.0) == [frozenset("ab"), frozenset("b")]


def test_speed_bound_is_at_least_the_true_speed():
    traj = line([0, 0], [3, 4])
    assert speed_bound(traj, np.linspace(0, 1, 11)) >= 5.0


def test_bad_grid_is_rejected():
    g = membership("a", SimpleNamespace(center=np.zeros(2), radius=1.0))
    from ltlsyn.exceptions import SimulationError

    with pytest.raises(SimulationError, match="increasing"):
        timeline(line([0, 0], [1, 0]), [g], np.array([1.0, 0.0]), speed=1.0)
