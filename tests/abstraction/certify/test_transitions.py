"""The certified FTS: soundness by simulation, completeness against an independent LP.

Meshes are built here (Kuhn triangulations, jittered and affinely distorted), and
the cell geometry used by the checks is computed here independently (facet normals
from the null space of the facet's edges), not taken from the code under test.
"""

import itertools

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from abstraction.certify.transitions import build_fts, certify_transitions
from abstraction.dynamics.bounds import InputBounds
from abstraction.dynamics.laws import AffineLaw, UnicycleLaw
from abstraction.dynamics.systems import Affine, InputAffine, Unicycle, single_integrator
from abstraction.exceptions import DimensionError, DynamicsError, LawError
from abstraction.partition.simplicial import Partition

seeds = st.integers(0, 2**32 - 1)
dims = st.sampled_from([2, 3])


# ---------------------------------------------------------------------------
# meshes and independent geometry


def kuhn_mesh(shape):
    """Kuhn triangulation of the grid of unit boxes of the given shape."""
    n = len(shape)
    grid = np.array(list(itertools.product(*[range(s + 1) for s in shape])), dtype=float)
    index = {tuple(p.astype(int)): i for i, p in enumerate(grid)}
    simplices = []
    for base in itertools.product(*[range(s) for s in shape]):
        for perm in itertools.permutations(range(n)):
            corner = list(base)
            verts = [index[tuple(corner)]]
            for axis in perm:
                corner[axis] += 1
                verts.append(index[tuple(corner)])
            simplices.append(verts)
    return grid, np.array(simplices)


def random_partition(rng, n, shape=None):
    """A jittered, affinely distorted Kuhn mesh with every simplex well oriented."""
    shape = shape or ((2, 2) if n == 2 else (2, 1, 1))
    grid, simplices = kuhn_mesh(shape)
    edges0 = grid[simplices[:, 1:]] - grid[simplices[:, :1]]
    sign0 = np.sign(np.linalg.det(edges0))
    while True:
        M = np.eye(n) + 0.25 * rng.uniform(-1, 1, size=(n, n))
        pts = (grid + 0.12 * rng.uniform(-1, 1, size=grid.shape)) @ M.T
        edges = pts[simplices[:, 1:]] - pts[simplices[:, :1]]
        dets = np.linalg.det(edges) * sign0 * np.sign(np.linalg.det(M))
        if (dets > 0.05).all():
            return Partition(
                points=pts, simplices=simplices, labels=[set()] * len(simplices), region_names=[]
            )


def planes(V):
    """Unit outward normals and offsets of the facets of simplex V (facet j opposite v_j)."""
    normals, offsets = [], []
    for j in range(len(V)):
        F = np.delete(V, j, axis=0)
        normal = np.linalg.svd(F[1:] - F[0])[2][-1]
        if normal @ (V[j] - F[0]) > 0:
            normal = -normal
        normals.append(normal)
        offsets.append(normal @ F[0])
    return np.array(normals), np.array(offsets)


def barycentric(V, x):
    return np.linalg.solve(np.vstack([V.T, np.ones(len(V))]), np.r_[x, 1.0])


def random_affine(rng, n, *, underactuated=False, polytope_bounds=False):
    m = n - 1 if underactuated else n
    B = np.eye(n)[:, :m] + 0.2 * rng.normal(size=(n, m))
    if polytope_bounds:
        angles = np.sort(rng.uniform(0, 2 * np.pi, size=3 * m + 2))
        dirs = rng.normal(size=(angles.size, m))
        bounds = InputBounds(
            H=np.r_[dirs, np.eye(m), -np.eye(m)],
            h=np.r_[rng.uniform(1, 2, size=angles.size), 3 * np.ones(2 * m)],
        )
    else:
        bounds = InputBounds.box(-2 * np.ones(m), 2 * np.ones(m))
    return Affine(
        A=0.3 * rng.normal(size=(n, n)), B=B, c=0.3 * rng.normal(size=n), input_bounds=bounds
    )


def random_dynamics(rng, n, kind):
    if kind == "single-integrator":
        return single_integrator(n, float(rng.uniform(0.5, 2)))
    return random_affine(
        rng, n, underactuated=kind == "underactuated", polytope_bounds=rng.random() < 0.3
    )


# ---------------------------------------------------------------------------
# simulation


def closed_loop(dyn, law):
    return lambda t, x: dyn.rhs(t, x, law(x))


def check_exit(dyn, law, V, j, x0, time_bound):
    """x0 leaves V through facet j within time_bound, touching no other facet's far side."""
    normals, offsets = planes(V)
    scale = 1e-9 * (1 + np.abs(V).max())

    def crossing(t, x):
        return normals[j] @ x - offsets[j]

    crossing.terminal, crossing.direction = True, 1
    horizon = time_bound * (1 + 1e-7) + 1e-12
    sol = solve_ivp(
        closed_loop(dyn, law),
        (0.0, horizon),
        x0,
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        events=crossing,
        dense_output=True,
    )
    assert sol.t_events[0].size == 1, f"no exit through facet {j} within {time_bound}"
    t_exit = sol.t_events[0][0]
    ts = np.union1d(np.linspace(0.0, t_exit, 400), sol.t[sol.t <= t_exit])
    X = sol.sol(ts).T
    others = np.delete(np.arange(len(V)), j)
    assert (X @ normals[others].T - offsets[others] <= scale).all(), "entered another cell"
    lam = barycentric(V, sol.y_events[0][0])
    assert abs(lam[j]) <= 1e-7 and (lam >= -1e-9).all(), "left outside the promised facet"


def check_invariant(dyn, law, V, starts, horizon):
    """All starts (integrated together, the law evaluated on the whole batch) stay in V."""
    normals, offsets = planes(V)
    N, n = starts.shape

    def stacked(t, y):
        X = y.reshape(N, n)
        return (X @ dyn.A.T + law(X) @ dyn.B.T + dyn.c).reshape(-1)

    sol = solve_ivp(
        stacked,
        (0.0, horizon),
        starts.reshape(-1),
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    ts = np.union1d(np.linspace(0.0, horizon, 2000), sol.t)
    X = sol.sol(ts).T.reshape(-1, n)
    assert (X @ normals.T - offsets <= 1e-9 * (1 + np.abs(V).max())).all(), "left the cell"


def start_points(rng, V, count=4):
    g = V.mean(axis=0)
    near_vertices = 0.999 * V + 0.001 * g
    interior = rng.dirichlet(np.ones(len(V)), size=count) @ V
    return np.vstack([near_vertices, interior])


@given(
    seed=seeds,
    n=dims,
    kind=st.sampled_from(["single-integrator", "affine", "underactuated", "single-lp"]),
)
def test_every_transition_of_a_cell_is_sound_by_simulation(seed, n, kind):
    rng = np.random.default_rng(seed)
    part = random_partition(rng, n)
    dyn = random_dynamics(rng, n, "single-integrator" if kind == "single-lp" else kind)
    fts = build_fts(part, dyn, closed_form=kind != "single-lp")
    if fts.n_transitions == 0:
        return
    cell = int(fts.sources[rng.integers(fts.n_transitions)])
    V = part.points[part.simplices[cell]]
    normals, offsets = planes(V)
    for e in fts.out_transitions(cell):
        law, target = fts.laws[e], int(fts.targets[e])
        assert isinstance(law, AffineLaw)
        U = law(np.vstack([V, rng.dirichlet(np.ones(n + 1), size=5) @ V]))
        assert dyn.input_bounds.contains(U).all(), "law leaves the input bounds"
        if target == cell:
            assert fts.time_bounds[e] == np.inf
            check_invariant(dyn, law, V, np.vstack([V, start_points(rng, V)]), horizon=30.0)
            continue
        j = int(np.flatnonzero(part.neighbours[cell] == target)[0])
        bound = float(fts.time_bounds[e])
        assert 0 < bound < np.inf
        for x0 in np.vstack([V[j], start_points(rng, V)]):
            check_exit(dyn, law, V, j, x0, bound)
        # vertices on the exit facet leave at once, moving into no other cell
        for i in np.delete(np.arange(n + 1), j):
            velocity = dyn.rhs(0.0, V[i], law(V[i]))
            assert normals[j] @ velocity > 0
            on = np.flatnonzero(np.abs(normals @ V[i] - offsets) < 1e-9)
            assert (normals[np.setdiff1d(on, [j])] @ velocity < 0).all()


def independent_best_slack(dyn, V, j, reserve):
    """min over vertices of the best flow slack (scipy linprog per vertex, U shrunk to 1−reserve).

    The input sets here have the origin inside, so the shrink centre is 0.
    """
    normals, _ = planes(V)
    H, h = dyn.input_bounds.H, (1 - reserve) * dyn.input_bounds.h
    m = dyn.m
    worst = np.inf
    for i, v in enumerate(V):
        q = dyn.A @ v + dyn.c
        rows, rhs = [], []
        for k in range(len(V)):
            if k == j:  # n_j · (q + B u) ≥ t
                rows.append(np.r_[-normals[k] @ dyn.B, 1.0])
                rhs.append(normals[k] @ q)
            elif k != i:  # n_k · (q + B u) ≤ −t
                rows.append(np.r_[normals[k] @ dyn.B, 1.0])
                rhs.append(-normals[k] @ q)
        A_ub = np.vstack([np.array(rows), np.c_[H, np.zeros(len(h))]])
        b_ub = np.r_[rhs, h]
        res = scipy.optimize.linprog(
            np.r_[np.zeros(m), -1.0], A_ub=A_ub, b_ub=b_ub, bounds=(None, None), method="highs"
        )
        assert res.status == 0
        worst = min(worst, -res.fun)
    return worst


@settings(max_examples=100)  # each example solves ~50 linprog calls
@given(seed=seeds, n=dims, underactuated=st.booleans())
def test_certified_exactly_when_an_independent_lp_finds_the_slack(seed, n, underactuated):
    rng = np.random.default_rng(seed)
    part = random_partition(rng, n)
    dyn = random_affine(rng, n, underactuated=underactuated)
    margin, reserve = 1e-3, 0.1
    cert = certify_transitions(part, dyn, margin=margin, input_reserve=reserve)
    certified = set(zip(cert.sources.tolist(), cert.facets.tolist(), strict=True))
    for cell in rng.choice(part.n_cells, size=4, replace=False).tolist():
        V = part.points[part.simplices[cell]]
        for j in [-1, *np.flatnonzero(part.neighbours[cell] >= 0).tolist()]:
            slack = independent_best_slack(dyn, V, j, reserve)
            if abs(slack - margin) < 1e-7:
                continue  # too close to call
            assert ((cell, j) in certified) == (slack >= margin), (cell, j, slack)


def test_single_integrator_certifies_every_facet_and_self_loop_by_both_paths():
    rng = np.random.default_rng(7)
    for n in (2, 3):
        part = random_partition(rng, n)
        dyn = single_integrator(n, 1.0)
        closed = certify_transitions(part, dyn)
        lp = certify_transitions(part, dyn, closed_form=False)
        # the LP path enumerates in 2-D (d = 3) and uses one HiGHS block LP in 3-D (d = 4)
        assert closed.method == "closed-form"
        assert lp.method == ("enumeration" if n == 2 else "highs")
        interior = int((part.neighbours >= 0).sum())
        for cert in (closed, lp):
            assert cert.sources.size == interior + part.n_cells
            assert (cert.conditions.inward >= 1e-3).all()
        np.testing.assert_array_equal(closed.sources, lp.sources)
        np.testing.assert_array_equal(closed.targets, lp.targets)
        exits = closed.facets >= 0
        np.testing.assert_allclose(closed.K[exits], 0.0, atol=1e-12)  # constant velocities
        # self-loops attract the centroid: u(g) = 0
        g = part.points[part.simplices[closed.sources[~exits]]].mean(axis=1)
        u_at_g = np.einsum("emn,en->em", closed.K[~exits], g) + closed.k[~exits]
        np.testing.assert_allclose(u_at_g, 0.0, atol=1e-12)


def test_cells_too_thin_for_the_closed_form_fall_back_to_the_lp_path_soundly():
    rng = np.random.default_rng(3)
    part = random_partition(rng, 2)
    dyn = single_integrator(2, 1.0)
    margin = 0.3  # more than the closed form's slack on some of these cells
    mixed = build_fts(part, dyn, margin=margin)
    lp_only = build_fts(part, dyn, margin=margin, closed_form=False)
    assert certify_transitions(part, dyn, margin=margin).method == "closed-form+enumeration"
    np.testing.assert_array_equal(mixed.sources, lp_only.sources)
    np.testing.assert_array_equal(mixed.targets, lp_only.targets)
    for e in range(mixed.n_transitions):
        cell, target, law = int(mixed.sources[e]), int(mixed.targets[e]), mixed.laws[e]
        V = part.points[part.simplices[cell]]
        if target == cell:
            check_invariant(dyn, law, V, np.vstack([V, start_points(rng, V)]), horizon=30.0)
            continue
        j = int(np.flatnonzero(part.neighbours[cell] == target)[0])
        for x0 in np.vstack([V[j], start_points(rng, V)]):
            check_exit(dyn, law, V, j, x0, float(mixed.time_bounds[e]))


def test_reachable_targets_give_constant_closed_loop_velocity():
    rng = np.random.default_rng(11)
    part = random_partition(rng, 2)
    A = 0.05 * rng.normal(size=(2, 2))
    dyn = Affine(A=A, B=np.eye(2), c=[0.02, -0.01], input_bounds=InputBounds.box(-5, 5, m=2))
    cert = certify_transitions(part, dyn)
    exits = cert.facets >= 0
    assert exits.sum() == (part.neighbours >= 0).sum()
    # closed loop A + B K = 0 on exits: the velocity is the same at every point
    np.testing.assert_allclose(A + cert.K[exits], 0.0, atol=1e-9)


def test_highs_block_lp_certifies_the_same_transitions_as_enumeration():
    rng = np.random.default_rng(12)
    for n, underactuated in ((2, False), (2, True), (3, False)):
        part = random_partition(rng, n)
        dyn = random_affine(rng, n, underactuated=underactuated)
        by_enumeration = certify_transitions(part, dyn, lp_method="enumeration")
        by_highs = certify_transitions(part, dyn, lp_method="highs")
        assert by_highs.method == "highs"
        np.testing.assert_array_equal(by_enumeration.sources, by_highs.sources)
        np.testing.assert_array_equal(by_enumeration.facets, by_highs.facets)
        assert (by_highs.conditions.inward >= 1e-3 * (1 - 1e-6)).all()


def test_vertex_conditions_checker_rejects_a_broken_law():
    from abstraction.certify.conditions import simplex_geometry, vertex_conditions

    part = random_partition(np.random.default_rng(2), 2)
    geo = simplex_geometry(part)
    cert = certify_transitions(part, single_integrator(2, 1.0))
    cells, facets = cert.sources, cert.facets
    V = geo.vertices[cells]
    u = np.einsum("emn,ein->eim", cert.K, V) + cert.k[:, None, :]
    good = vertex_conditions(geo, cells, facets, u)
    assert good.certified(1e-3).all()
    for e in range(cells.size):  # independent recomputation of the slacks
        normals, _ = planes(V[e])
        j = facets[e]
        inward = min(-normals[k] @ u[e, i] for i in range(3) for k in range(3) if k != i and k != j)
        assert good.inward[e] == pytest.approx(inward, rel=1e-9, abs=1e-12)
        if j >= 0:
            assert good.outward[e] == pytest.approx(min(normals[j] @ u[e, i] for i in range(3)))
    assert not vertex_conditions(geo, cells, facets, -u).certified(1e-3).any()


def test_construction_is_deterministic_and_fills_the_fts():
    part = random_partition(np.random.default_rng(5), 2)
    dyn = random_affine(np.random.default_rng(6), 2)
    a, b = build_fts(part, dyn), build_fts(part, dyn)
    for name in ("sources", "targets", "time_bounds"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    for la, lb in zip(a.laws, b.laws, strict=True):
        np.testing.assert_array_equal(la.K, lb.K)
        np.testing.assert_array_equal(la.k, lb.k)
    assert a.labels == part.labels and a.partition is part
    np.testing.assert_array_equal(a.centres, part.centres)
    loops = a.sources == a.targets
    assert np.isinf(a.time_bounds[loops]).all() and np.isfinite(a.time_bounds[~loops]).all()
    for s, t in zip(a.sources[~loops], a.targets[~loops], strict=True):
        assert t in part.neighbours[s]
    for e, law in enumerate(a.laws):
        np.testing.assert_array_equal(law.domain, part.points[part.simplices[a.sources[e]]])


@settings(max_examples=100)  # each example integrates 7 unicycle trajectories
@given(seed=seeds)
def test_unicycle_fts_drives_the_lookahead_point_through_the_promised_facet(seed):
    rng = np.random.default_rng(seed)
    part = random_partition(rng, 2)
    uni = Unicycle(lookahead=float(rng.uniform(0.1, 0.5)), v_max=1.0, omega_max=2.0)
    fts = build_fts(part, uni)
    assert all(isinstance(law, UnicycleLaw) for law in fts.laws)
    e = int(rng.integers(fts.n_transitions))
    cell, target, law = int(fts.sources[e]), int(fts.targets[e]), fts.laws[e]
    V = part.points[part.simplices[cell]]
    normals, offsets = planes(V)
    loop = target == cell
    exit_facet = 0 if loop else int(np.flatnonzero(part.neighbours[cell] == target)[0])
    kept_facets = np.arange(3) if loop else np.delete(np.arange(3), exit_facet)

    def crossing(t, x):
        return normals[exit_facet] @ uni.lookahead_point(x) - offsets[exit_facet]

    crossing.terminal, crossing.direction = True, 1
    horizon = 20.0 if loop else float(fts.time_bounds[e]) * (1 + 1e-7)
    for p0 in start_points(rng, V, count=3):
        theta = rng.uniform(-np.pi, np.pi)
        x0 = np.r_[p0 - uni.lookahead * np.array([np.cos(theta), np.sin(theta)]), theta]
        sol = solve_ivp(
            lambda t, x: uni.rhs(t, x, law(x)),
            (0.0, horizon),
            x0,
            method="DOP853",
            rtol=1e-10,
            atol=1e-12,
            events=None if loop else crossing,
            dense_output=True,
        )
        if not loop:
            assert sol.t_events[0].size == 1, "the look-ahead point did not exit in time"
        end = horizon if loop else sol.t_events[0][0]
        X = sol.sol(np.linspace(0.0, end, 500)).T
        P = uni.lookahead_point(X)
        assert (P @ normals[kept_facets].T - offsets[kept_facets] <= 1e-9).all()
        assert uni.input_bounds.contains(law(X)).all()


def test_bad_inputs_raise_clear_errors():
    part2 = random_partition(np.random.default_rng(0), 2)
    part3 = random_partition(np.random.default_rng(0), 3)
    with pytest.raises(DimensionError, match="3-D"):
        build_fts(part3, single_integrator(2, 1.0))
    with pytest.raises(DimensionError, match="planar"):
        build_fts(part3, Unicycle(lookahead=0.1, v_max=1, omega_max=1))
    with pytest.raises(LawError, match="no input_bounds"):
        build_fts(part2, Affine(A=np.eye(2), B=np.eye(2)))
    half = Affine(A=np.eye(2), B=np.eye(2), input_bounds=InputBounds(H=np.eye(2), h=[1, 1]))
    with pytest.raises(LawError, match="unbounded"):
        build_fts(part2, half)
    with pytest.raises(LawError, match="slack_fraction"):
        build_fts(part2, single_integrator(2, 1.0), slack_fraction=1.5)
    general = InputAffine(n=2, m=1, drift=lambda t, x: x, input_field=lambda t, x: [1.0, 0.0])
    with pytest.raises(DynamicsError, match="FunctionLaw"):
        build_fts(part2, general)
