"""Route laws (docs/route_laws.md §3–4): certification checked by re-simulation and by hand.

The claims: every closed-loop trajectory started in a route cell visits the
following route cells in order within the time bounds (Claim 1, re-simulated at
rtol 1e-10); the law is continuous across facets and Lipschitz with the stated
constant everywhere (Claim 2, on random pairs); the halo contains every cell
within the radius (brute force); the vertex conditions hold when recomputed from
the vertex inputs by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from abstraction.certify import RouteOptions, certify_route, halo_cells
from abstraction.certify.route_growth import RouteGrowth
from abstraction.dynamics import single_integrator
from abstraction.exceptions import LawError
from abstraction.geometry import box
from abstraction.partition import build_partition
from tests.paths import REPO


def _strip(length: int = 6, size: float = 1.0):
    return build_partition(box([[0, length], [0, 1]]), {}, max_cell_size=size)


def _route_along(part, start: int, steps: int, dyn=None) -> list[int]:
    """Up to ``steps`` cells from ``start``, each to the right-most unvisited neighbour.

    With ``dyn``, the route stops before the first cell whose conditions are
    infeasible (by :class:`RouteGrowth`), keeping that cell as the last one (stay).
    """
    route = [start]
    for _ in range(steps - 1):
        nb = [int(c) for c in part.neighbours[route[-1]] if c >= 0 and c not in route]
        route.append(max(nb, key=lambda c: part.centres[c, 0]))
    if dyn is None:
        return route
    growth = RouteGrowth(part, dyn, margin=1e-3, input_reserve=0.1)
    for i, (a, b) in enumerate(zip(route, route[1:], strict=False)):
        if not growth.try_add(a, list(part.neighbours[a]).index(b)):
            return route[: i + 1]
    return route


def _exits(part, route: list[int], stay: bool) -> list[int]:
    out = [list(part.neighbours[a]).index(b) for a, b in zip(route, route[1:], strict=False)]
    return out + [-1] if stay else out


def _cells_at(part, p):
    """Every cell whose closure holds ``p`` (a point on a facet lies in both cells)."""
    lam = part.barycentric(np.arange(part.n_cells), np.broadcast_to(p, (part.n_cells, p.size)))
    return set(np.flatnonzero(lam.min(axis=1) >= -1e-9).tolist())


def _walk(part, sol, path):
    """How far along ``path`` the dense trajectory ``sol`` follows it, leaving each cell
    into the next (a visit too short for the solver's grid is found by bisection).

    Returns ``(k, t, entries)``: the trajectory stays in ``path[:k+1]``, in order, and
    at ``t`` it leaves ``path[k]`` into a cell off the path (``t = None``: it never
    does); ``entries[i]`` is when it entered ``path[i]``.
    """
    k = 0
    entries = [float(sol.t[0])]
    assert path[0] in _cells_at(part, sol.sol(sol.t[0]))
    t_prev = float(sol.t[0])
    for t in sol.t[1:]:
        while path[k] not in _cells_at(part, sol.sol(t)):
            lo, hi = t_prev, float(t)
            for _ in range(40):  # the first moment it is outside path[k]
                mid = 0.5 * (lo + hi)
                if path[k] in _cells_at(part, sol.sol(mid)):
                    lo = mid
                else:
                    hi = mid
            if k + 1 < len(path) and path[k + 1] in _cells_at(part, sol.sol(hi)):
                k, t_prev = k + 1, hi
                entries.append(hi)
            else:
                return k, hi, entries
        t_prev = float(t)
    return k, None, entries


@pytest.fixture(scope="module")
def affine_cut():
    """The route segments of reach_avoid_affine (drift ``ẋ = Ax + Bu + c``), from the pipeline."""
    import ltlsyn
    from ltlsyn.pipeline import route_laws

    problem = ltlsyn.load_problem(REPO / "models" / "reach_avoid_affine.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    return problem, route_laws(problem, a, plan)


def test_every_segment_is_visited_in_order_within_its_time_bounds(affine_cut):
    problem, cut = affine_cut
    dyn, part = problem.dyn, cut.partition

    def rhs(x, u):
        return dyn.A @ x + dyn.B @ u + dyn.c

    checked = 0
    for seg in cut.segments:
        cert = seg.certificate
        route = list(cert.cells)
        target = -1 if cert.exits[-1] < 0 else int(part.neighbours[route[-1], cert.exits[-1]])
        for start in range(len(route)):
            finite = cert.time_bounds[start:]
            budget = float(np.sum(finite[np.isfinite(finite)]))
            sol = solve_ivp(
                lambda t, x, law=cert.law: rhs(x, law(x)),
                (0.0, budget + 0.5),
                part.centres[route[start]],
                rtol=1e-10,
                atol=1e-12,
                max_step=0.01,
                dense_output=True,
            )
            path = route[start:] + ([] if target < 0 else [target])
            k, t_off, entries = _walk(part, sol, path)
            if target < 0:  # a staying route: it never leaves the last cell
                assert (k, t_off) == (len(path) - 1, None), (seg.index, start, k, t_off)
            else:  # exactly the rest of the route, in order, into the target, in time
                assert k == len(path) - 1, (seg.index, start, k)
                assert entries[-1] <= budget + 1e-6
            checked += 1
    assert checked >= 10


def test_the_vertex_conditions_hold_when_recomputed_by_hand(affine_cut):
    problem, cut = affine_cut
    dyn, part = problem.dyn, cut.partition
    planes = part.facet_planes()
    margin = 1e-3  # RouteOptions' default
    for seg in cut.segments:
        U = seg.certificate.law.vertex_inputs
        for cell, exit_facet in zip(seg.certificate.cells, seg.certificate.exits, strict=True):
            verts = part.simplices[cell]
            for local, v in enumerate(verts):
                velocity = dyn.A @ part.points[v] + dyn.B @ U[v] + dyn.c
                for f in range(3):
                    if f == local:
                        continue  # the facet opposite v does not contain v
                    outward = float(planes.normals[cell, f] @ velocity)
                    if f == exit_facet:
                        assert outward > 0
                    else:
                        assert outward <= -margin + 1e-9
            assert (np.abs(U[verts]) <= 1.0 + 1e-9).all()


def test_the_law_is_continuous_across_every_facet(affine_cut):
    _, cut = affine_cut
    part = cut.partition
    law = cut.segments[0].certificate.law
    rng = np.random.default_rng(0)
    for cell in range(part.n_cells):
        for f in range(3):
            other = int(part.neighbours[cell, f])
            if other < 0:
                continue
            y = rng.dirichlet([1.0, 1.0]) @ part.facet_vertices(cell, f)
            left = law.K[cell] @ y + law.k[cell]
            right = law.K[other] @ y + law.k[other]
            np.testing.assert_allclose(left, right, atol=1e-9)


@given(
    st.lists(st.floats(-2.0, 8.0), min_size=2, max_size=2),
    st.lists(st.floats(-2.0, 8.0), min_size=2, max_size=2),
)
def test_the_extension_is_lipschitz_with_the_stated_constant_everywhere(xs, ys):
    law = _law_of_the_first_affine_segment()
    a = np.array([xs[0], ys[0]])
    b = np.array([xs[1], ys[1]])
    gap = np.abs(law(a) - law(b))
    assert (gap <= np.array(law.lipschitz) * np.linalg.norm(a - b) + 1e-9).all()


_CACHE: dict[str, object] = {}


def _law_of_the_first_affine_segment():
    if "law" not in _CACHE:
        import ltlsyn
        from ltlsyn.pipeline import route_laws

        problem = ltlsyn.load_problem(REPO / "models" / "reach_avoid_affine.toml")
        a = ltlsyn.abstract(problem)
        plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
        _CACHE["law"] = route_laws(problem, a, plan).segments[0].certificate.law
    return _CACHE["law"]


def _triangle_distance(P: np.ndarray, Q: np.ndarray) -> float:
    """Distance between two triangles in the plane (brute force: vertex-to-triangle both ways)."""
    from abstraction.geometry import simplex_distance

    if _overlap(P, Q):
        return 0.0
    return min(
        min(simplex_distance(Q, p) for p in P),
        min(simplex_distance(P, q) for q in Q),
    )


def _overlap(P, Q) -> bool:
    from shapely.geometry import Polygon

    return Polygon(P).intersects(Polygon(Q))


@pytest.mark.parametrize("radius", [0.0, 0.15, 0.6])
def test_the_halo_holds_every_cell_within_the_radius(affine_cut, radius):
    _, cut = affine_cut
    part = cut.partition
    route = list(cut.segments[0].cells)
    halo = set(halo_cells(part, route, radius).tolist())
    assert not halo & set(route)
    corners = part.points[part.simplices]
    for c in range(part.n_cells):
        if c in route:
            continue
        d = min(_triangle_distance(corners[c], corners[r]) for r in route)
        if d <= radius:
            assert c in halo, (c, d)


def test_a_route_that_turns_back_is_infeasible_and_growth_says_so():
    part = _strip(3)
    growth = RouteGrowth(part, single_integrator(2, 1.0), margin=1e-3, input_reserve=0.1)
    route = _route_along(part, int(np.argmin(part.centres[:, 0])), 3)
    for c, j in zip(route[:-1], _exits(part, route, stay=False), strict=True):
        assert growth.try_add(c, j)
    # the last cell leaving back into the one before it: the shared vertices would need
    # opposite velocities
    assert not growth.try_add(route[-1], list(part.neighbours[route[-1]]).index(route[-2]))


def test_certify_route_rejects_a_route_whose_exit_does_not_lead_on():
    part = _strip()
    route = _route_along(part, int(np.argmin(part.centres[:, 0])), 3)
    exits = _exits(part, route, stay=True)
    exits[0] = (exits[0] + 1) % 3
    with pytest.raises(LawError, match="does not lead to the next cell"):
        certify_route(
            part, single_integrator(2, 1.0), route, exits, options=RouteOptions(halo_radius=0.1)
        )


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("exit_fraction", 0.0, "must be in \\(0, 1\\]"),
        ("input_reserve", 1.0, "must be in \\[0, 1\\)"),
        ("halo_radius", -1.0, "must be ≥ 0"),
        ("polygon_sides", 2, "must be ≥ 3"),
        ("expansion_cap", float("nan"), "must be finite"),
        ("margin", True, "must be a number"),
    ],
)
def test_route_options_are_validated(field, value, message):
    kwargs = {"halo_radius": 0.1, field: value}
    with pytest.raises(LawError, match=message):
        RouteOptions(**kwargs)


# ------------------------------------------------------------- exit-time bounds


@pytest.mark.parametrize("j", [0, 1, 2])
def test_exit_time_bound_is_attained_when_speed_grows_along_the_flow(j):
    """``ẋ = a + (b − a) x`` from the opposite vertex: the exit takes exactly ``h / L(a, b)``.

    The triangle's vertices are rolled so that the exit facet is facet ``j``.
    """
    from abstraction.certify.route_geometry import exit_time_bounds

    a, b = 0.05, 1.3
    # triangle v0 = (0, 0), v1 = (1, -1), v2 = (1, 1); facet 0 (v1 v2) is x = 1, h = 1
    verts = np.array([[0.0, 0.0], [1.0, -1.0], [1.0, 1.0]])
    normals = np.array([[[1.0, 0.0], [-1.0, -1.0], [-1.0, 1.0]]]) / np.array(
        [[[1.0], [np.sqrt(2)], [np.sqrt(2)]]]
    )
    velocity = np.array([[[a + (b - a) * v[0], 0.0] for v in verts]])
    order = np.roll(np.arange(3), j)  # local vertex j is the old vertex 0
    normals, velocity = normals[:, order], velocity[:, order]
    assert np.allclose(verts[order][j], [0.0, 0.0])
    bound = float(exit_time_bounds(normals, velocity, np.array([j]), np.array([1.0]))[0])

    def crossed(t, x):
        return x[0] - 1.0

    crossed.terminal = True
    sol = solve_ivp(
        lambda t, x: [a + (b - a) * x[0], 0.0],
        (0, 100),
        [0.0, 0.0],
        events=crossed,
        rtol=1e-12,
        atol=1e-14,
    )
    assert sol.t_events[0][0] == pytest.approx(bound, rel=1e-9)
    assert bound < 1.0 / min(a, b)  # Habets–van Schuppen's h / min speed


@settings(max_examples=60)
@given(
    st.lists(st.floats(0.05, 2.0), min_size=3, max_size=3),
    st.floats(0.0, 0.9),
    st.integers(0, 2**16),
)
def test_exit_time_bound_bounds_every_start(speeds, drift, seed):
    """Affine fields with outward speeds ``speeds`` at the vertices: every start exits in time."""
    from abstraction.certify.route_geometry import exit_time_bounds

    verts = np.array([[0.0, 0.0], [1.0, -1.0], [1.0, 1.0]])
    # ẋ = s(x, y) > 0 with s affine, and ẏ = −d y s pulling towards y = 0: |y| shrinks
    # while x grows, so the flow stays in the triangle until it crosses x = 1
    M = np.column_stack([verts, np.ones(3)])
    coef = np.linalg.solve(M, np.asarray(speeds))  # s(x, y) = coef · (x, y, 1)

    def field(x):
        s = coef @ np.r_[x, 1.0]
        return np.array([s, -drift * x[1] * s])

    velocity = np.array([[field(v) for v in verts]])
    normals = np.array([[[1.0, 0.0], [-1.0, -1.0], [-1.0, 1.0]]]) / np.array(
        [[[1.0], [np.sqrt(2)], [np.sqrt(2)]]]
    )
    bound = float(exit_time_bounds(normals, velocity, np.array([0]), np.array([1.0]))[0])
    rng = np.random.default_rng(seed)
    lam = rng.dirichlet(np.ones(3), size=4)

    def crossed(t, x):
        return x[0] - 1.0

    crossed.terminal = True
    for x0 in np.vstack([verts[:1], lam @ verts]):
        sol = solve_ivp(
            lambda t, x: field(x),
            (0, 2 * bound),
            x0,
            events=crossed,
            rtol=1e-10,
            atol=1e-12,
        )
        assert sol.t_events[0].size, x0
        assert sol.t_events[0][0] <= bound * (1 + 1e-8)
