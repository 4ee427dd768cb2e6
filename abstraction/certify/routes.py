"""Route laws: one continuous piecewise-affine law along a run of planned cells.

A *route* is a sequence of distinct cells ``c_1 … c_K`` of a simplicial partition,
each with its planned exit facet ``j_i`` (the facet shared with ``c_{i+1}``), or
``-1`` for the last cell when the route ends by staying there.  A route law is one
set of inputs ``u_v`` at the vertices of the route's cells, shared by neighbouring
cells and interpolated inside each simplex (:class:`~abstraction.dynamics.piecewise.
PiecewiseAffineLaw`), that meets every route cell's Habets–van Schuppen conditions
for its planned exit at once:

* ``n_k · ẋ_v ≤ −σ`` at every vertex ``v`` of ``c_i`` on a facet ``k ≠ j_i`` of
  ``c_i`` (``σ`` = ``margin``), with ``ẋ_v = A v + B u_v + c``;
* ``n_{j_i} · ẋ_v ≥ s_i > 0`` at every vertex of ``c_i`` (all facets inward for
  a staying cell);
* ``u_v`` in the input polytope, shrunk by ``input_reserve`` toward its centre.

By the argument of :mod:`abstraction.certify.transitions`, applied cell by cell,
every trajectory of the closed loop that starts in ``c_i`` leaves ``c_i`` through
the relative interior of its exit facet within ``h_i / s_i`` (``h_i`` the height of
``c_i`` over that facet), entering ``c_{i+1}``, where the same law takes over with
no jump: the law is continuous.  So a trajectory started anywhere in ``c_i`` visits
exactly ``c_i, c_{i+1}, …, c_K`` in this order, within the sum of the time bounds,
and then leaves ``c_K`` through ``j_K`` (or stays in ``c_K`` forever).

The conditions are linear in the vertex inputs and, for fixed slacks, decouple per
vertex: :class:`RouteGrowth` adds cells one at a time and tells when a vertex's
conditions become infeasible (a route that wraps around a vertex by more than
180°, or a reversal), which is where a route must be split.  Among the feasible
laws :func:`certify_route` solves two LPs: the largest uniform exit rate
``τ* = max min_i s_i / h_i`` (the fastest worst cell), then, with every
``s_i ≥ exit_fraction · τ* h_i``, the smoothest law: minimize ``Λ`` with
``|u_{v,a} − u_{w,a}| ≤ Λ ‖v − w‖`` on every mesh edge of the route and its halo.

The *halo* is every cell within ``halo_radius`` of the route (the event-triggered
state stays within ε of the reference): its vertices get inputs from the same LP
(input bounds, smoothness), so the law is certified on the route and smooth
around it.  Farther vertices get the McShane extension of the route's values
(``min_w u_w + L ‖v − w‖``, clipped to the input box), so the law is continuous
and Lipschitz on the whole mesh, and by projection beyond it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abstraction.certify.conditions import (
    InputSet,
    VertexConditions,
    input_set,
    simplex_geometry,
    vertex_conditions,
)
from abstraction.certify.route_geometry import exit_time_bounds, halo_cells
from abstraction.certify.route_growth import RouteGrowth, flow_dynamics
from abstraction.certify.route_lp import RouteLP
from abstraction.certify.route_norms import cell_log_norms, local_max
from abstraction.dynamics.piecewise import PiecewiseAffineLaw
from abstraction.dynamics.systems import Dynamics
from abstraction.exceptions import LawError
from abstraction.partition.simplicial import Partition

__all__ = [
    "RouteOptions",
    "RouteCertificate",
    "RouteGrowth",
    "certify_route",
    "flow_dynamics",
]


@dataclass(frozen=True, kw_only=True)
class RouteOptions:
    """How :func:`certify_route` chooses a route law.

    Parameters
    ----------
    halo_radius : float
        How far around the route the event-triggered state may be (ε): the halo.
    margin : float
        The inward slack ``σ`` and the smallest exit speed.
    exit_fraction : float
        The second LP keeps ``s_i ≥ exit_fraction · τ* h_i``, in ``(0, 1]``.
    input_reserve : float
        The input polytope is shrunk by this fraction toward its centre, in ``[0, 1)``.
    polygon_sides : int
        Sides of the polygon inside a unicycle's speed disc.
    expansion_cap : float
        The second LP penalizes each route and halo cell's Gershgorin bound of
        ``λ_max((J + Jᵀ)/2)`` above this (the law's local rate of expansion, which
        amplifies the tube error); ``−λ`` asks the law to contract at rate ``λ``.
    smoothness_weight, expansion_weight, time_weight, gradient_weight : float
        The second LP's objective: ``smoothness_weight · Λ`` (the edge Lipschitz
        bound) ``+ expansion_weight · Σ (excess over the cap)`` ``+ time_weight ·
        Σ h_i/s_i`` (the route's time, by tangents) ``+ gradient_weight ·`` the mean
        over the route's cells of their largest gain ``max |K_c[a, j]|`` (how fast a
        held input goes stale along the route).

    Examples
    --------
    >>> RouteOptions(halo_radius=0.1).exit_fraction
    0.5
    >>> RouteOptions(halo_radius=0.1, exit_fraction=2)
    Traceback (most recent call last):
    ...
    abstraction.exceptions.LawError: RouteOptions: exit_fraction = 2 must be in (0, 1]
    """

    halo_radius: float
    margin: float = 1e-3
    exit_fraction: float = 0.5
    input_reserve: float = 0.1
    polygon_sides: int = 16
    expansion_cap: float = 0.0
    smoothness_weight: float = 0.1
    expansion_weight: float = 1000.0
    time_weight: float = 0.0
    gradient_weight: float = 1.0

    def __post_init__(self) -> None:
        def number(name: str) -> float:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise LawError(f"RouteOptions: {name} = {value!r} must be a number")
            if not np.isfinite(value):
                raise LawError(f"RouteOptions: {name} = {value!r} must be finite")
            return float(value)

        for name in ("halo_radius", "margin", "smoothness_weight", "expansion_weight"):
            if not number(name) >= 0:
                raise LawError(f"RouteOptions: {name} = {getattr(self, name)!r} must be ≥ 0")
        if not 0 < number("exit_fraction") <= 1:
            raise LawError(
                f"RouteOptions: exit_fraction = {self.exit_fraction!r} must be in (0, 1]"
            )
        if not 0 <= number("input_reserve") < 1:
            raise LawError(
                f"RouteOptions: input_reserve = {self.input_reserve!r} must be in [0, 1)"
            )
        for name in ("time_weight", "gradient_weight"):
            if not number(name) >= 0:
                raise LawError(f"RouteOptions: {name} = {getattr(self, name)!r} must be ≥ 0")
        number("expansion_cap")
        if not isinstance(self.polygon_sides, int) or self.polygon_sides < 3:
            raise LawError(f"RouteOptions: polygon_sides = {self.polygon_sides!r} must be ≥ 3")

    @property
    def weights(self) -> tuple[float, float, float, float]:
        """``(smoothness, expansion, time, gradient)`` weights of the second LP."""
        return (
            self.smoothness_weight,
            self.expansion_weight,
            self.time_weight,
            self.gradient_weight,
        )


@dataclass(frozen=True, kw_only=True, eq=False)
class RouteCertificate:
    """A certified route law and what the trigger needs to know about it.

    Attributes
    ----------
    cells, exits : tuple of int
        The route and its exit facets (local index; ``-1``: stay in the last cell).
    feeders : tuple of (int, int)
        Cells off the route that the law certifies to lead onto it, with their exits.
    feeder_entries : tuple of int
        The route index each feeder leads into.
    feeder_time_bounds : ndarray
        Their time bounds.
    law : PiecewiseAffineLaw
        The law on the whole mesh (for a unicycle: the look-ahead point's law).
    halo : ndarray of int
        The cells around the route whose vertices the LP chose (see the module
        docstring).
    time_bounds : ndarray
        Per route cell, its exit-time bound ``h_i / L(a_i, b_i)`` (:func:`exit_time_bounds`;
        at most ``h_i / s_i``; ``inf`` for a staying cell).
    exit_speeds : ndarray
        Per route cell, the smallest certified speed through its exit facet.
    region : ndarray of int
        The route's cells followed by the halo's.
    local_log_norms : ndarray
        Per cell of ``region``: the largest cell log-norm (as in ``log_norm``) over
        the cells within ``halo_radius`` of it — what bounds the error's growth
        while the event-triggered state is in that cell.
    log_norm : float
        ``μ``: an upper bound of ``⟨d, F(y) − F(z)⟩ / ‖d‖²`` for ``d = y − z`` on
        segments inside the ``halo_radius``-neighbourhood of the route, where
        ``F(y) = A y + c + B u(y)`` is the closed loop — the largest
        ``λ_max((J + Jᵀ)/2)`` of ``J = A + B K_c`` over the route and halo cells,
        and ``μ(A) + ‖B K_c‖₂`` for those on the domain's boundary (the extension by
        projection).  The error of the event-triggered loop obeys
        ``d‖e‖/dt ≤ μ ‖e‖ + ‖δ‖`` while it is at most ``halo_radius``.
    lipschitz : tuple of float
        The law's Lipschitz constant per input over the whole mesh.
    route_lipschitz : tuple of float
        The same over the route and halo cells only.
    conditions : VertexConditions
        The vertex conditions measured on the law's own vertex values (route cells).
    exit_rate : float
        ``τ*`` of the first LP.
    halo_radius : float
    seconds : float
    """

    cells: tuple[int, ...]
    exits: tuple[int, ...]
    feeders: tuple[tuple[int, int], ...]
    feeder_entries: tuple[int, ...]
    feeder_time_bounds: np.ndarray
    law: PiecewiseAffineLaw
    halo: np.ndarray
    time_bounds: np.ndarray
    exit_speeds: np.ndarray
    log_norm: float
    region: np.ndarray
    local_log_norms: np.ndarray
    lipschitz: tuple[float, ...]
    route_lipschitz: tuple[float, ...]
    conditions: VertexConditions
    exit_rate: float
    halo_radius: float
    seconds: float = field(default=0.0)

    def __repr__(self) -> str:
        return (
            f"RouteCertificate({len(self.cells)} cells, {len(self.feeders)} feeders, time bound "
            f"{self.time_bound:.4g}, log-norm {self.log_norm:.3g})"
        )

    @property
    def time_bound(self) -> float:
        """Time for a trajectory started in the first cell to reach the last one and leave it.

        For a route that ends by staying, the time to reach the staying cell.
        """
        finite = self.time_bounds[np.isfinite(self.time_bounds)]
        return float(finite.sum())


def certify_route(
    partition: Partition,
    dyn: Dynamics,
    cells: Any,
    exits: Any,
    *,
    options: RouteOptions,
    domain: tuple[np.ndarray, np.ndarray] | None = None,
    feeders: Sequence[tuple[int, int]] = (),
) -> RouteCertificate:
    """The smoothest route law along ``cells`` (see the module docstring).

    Parameters
    ----------
    partition : Partition
    dyn : Affine or Unicycle
        A unicycle's route is certified for its look-ahead point.
    cells, exits : sequence of int
        Distinct cells and their exit facets (local index; ``-1`` for a last cell
        the route stays in).  Each exit must lead to the next cell.
    options : RouteOptions
        The halo radius, margins and the second LP's objective.
    domain : (A, b), optional
        The polytope the partition covers (the law's domain; default the partition's
        bounding box).
    feeders : sequence of (cell, facet)
        Cells off the route whose law must take them onto it: each leaves through
        its facet into a route cell (the same conditions as a route cell's).  A
        reference started in one joins the route there.

    Raises
    ------
    LawError
        The route's conditions are infeasible (use :class:`RouteGrowth` to split
        routes where they are), or an exit does not lead to the next cell.

    Examples
    --------
    >>> from abstraction.dynamics import single_integrator
    >>> from abstraction.geometry import box
    >>> from abstraction.partition import build_partition
    >>> part = build_partition(box([[0, 3], [0, 1]]), {}, max_cell_size=1.0)
    >>> route = [1, 2, 7]  # three cells in a row along the strip, staying in the last
    >>> exits = [list(part.neighbours[a]).index(b) for a, b in zip(route, route[1:])] + [-1]
    >>> options = RouteOptions(halo_radius=0.1)
    >>> cert = certify_route(part, single_integrator(2, 1.0), route, exits, options=options)
    >>> bool(cert.conditions.certified(1e-3).all()), cert.time_bound < 10
    (True, True)
    """
    start = time.perf_counter()
    halo_radius, margin = options.halo_radius, options.margin
    flow = flow_dynamics(dyn, polygon_sides=options.polygon_sides)
    cells = [int(c) for c in cells]
    exits = [int(j) for j in exits]
    if len(cells) != len(exits) or not cells:
        raise LawError("certify_route: give one exit facet per cell (and at least one cell)")
    if len(set(cells)) != len(cells):
        raise LawError("certify_route: a route visits each cell once")
    nb = partition.neighbours
    for i in range(len(cells) - 1):
        if exits[i] < 0 or nb[cells[i], exits[i]] != cells[i + 1]:
            raise LawError(
                f"certify_route: facet {exits[i]} of cell {cells[i]} does not lead to the "
                f"next cell {cells[i + 1]}"
            )
    feeder_cells = [int(c) for c, _ in feeders]
    feeder_exits = [int(j) for _, j in feeders]
    entry = []
    for c, j in zip(feeder_cells, feeder_exits, strict=True):
        target = int(nb[c, j]) if j >= 0 else -1
        if target not in cells or c in cells:
            raise LawError(f"certify_route: feeder cell {c} must leave off the route into it")
        entry.append(cells.index(target))
    certified = cells + feeder_cells
    certified_exits = exits + feeder_exits
    inputs = input_set(flow.input_bounds, options.input_reserve, "certify_route")
    geometry = simplex_geometry(partition)
    simp = partition.simplices
    halo = halo_cells(partition, certified, halo_radius)
    region = np.r_[np.asarray(certified, dtype=np.int64), halo]
    verts = np.unique(simp[region])
    lp = RouteLP(
        partition, flow, geometry, inputs, verts, certified, certified_exits, region, margin
    )
    tau = lp.best_exit_rate()
    solution = lp.smoothest(
        options.exit_fraction * tau, expansion_cap=options.expansion_cap, weights=options.weights
    )
    U_region = solution
    U = _extend(partition, verts, U_region, inputs)
    if domain is None:
        lo, hi = partition.points.min(axis=0), partition.points.max(axis=0)
        eye = np.eye(partition.n)
        domain = (np.vstack([eye, -eye]), np.r_[hi, -lo])
    law = PiecewiseAffineLaw(
        mesh=partition, vertex_inputs=U, domain_A=domain[0], domain_b=domain[1], name="route law"
    )
    route = np.asarray(certified, dtype=np.int64)
    facets = np.asarray(certified_exits, dtype=np.int64)
    V = geometry.vertices[route]
    u_v = U[simp[route]]
    velocity = V @ flow.A.T + u_v @ flow.B.T + flow.c
    conditions = vertex_conditions(
        geometry, route, facets, velocity, vertex_inputs=u_v, input_bounds=flow.input_bounds
    )
    if not conditions.certified(margin).all():
        bad = int(np.flatnonzero(~conditions.certified(margin))[0])
        raise LawError(
            f"certify_route: the law misses the vertex conditions of cell {certified[bad]} "
            "(numerical trouble in the LP); lower the margin or refine"
        )
    speeds = np.where(facets >= 0, conditions.outward, np.inf)
    h = np.where(facets >= 0, geometry.heights[route, np.maximum(facets, 0)], 0.0)
    time_bounds = exit_time_bounds(geometry.normals[route], velocity, facets, h)
    cell_mu = cell_log_norms(partition, flow, law, region)
    local_mu = local_max(partition, region, cell_mu, halo_radius)
    K = len(cells)
    return RouteCertificate(
        cells=tuple(cells),
        exits=tuple(exits),
        feeders=tuple(zip(feeder_cells, feeder_exits, strict=True)),
        feeder_entries=tuple(entry),
        feeder_time_bounds=time_bounds[K:],
        law=law,
        halo=halo,
        time_bounds=time_bounds[:K],
        exit_speeds=speeds[:K],
        log_norm=float(cell_mu.max()),
        region=region,
        local_log_norms=local_mu,
        lipschitz=law.lipschitz,
        route_lipschitz=tuple(np.linalg.norm(law.K[region], axis=2).max(axis=0).tolist()),
        conditions=conditions,
        exit_rate=tau,
        halo_radius=float(halo_radius),
        seconds=time.perf_counter() - start,
    )


def _extend(
    partition: Partition, verts: np.ndarray, values: np.ndarray, inputs: InputSet
) -> np.ndarray:
    """Vertex inputs on the whole mesh: the LP's on ``verts``, McShane's extension elsewhere."""
    pts = partition.points
    P, m = len(pts), values.shape[1]
    out = np.empty((P, m))
    out[verts] = values
    rest = np.setdiff1d(np.arange(P), verts)
    if rest.size == 0:
        return out
    X = pts[verts]
    dist_vv = np.linalg.norm(X[:, None] - X[None], axis=2)
    np.fill_diagonal(dist_vv, np.inf)
    lo, hi = _input_box(inputs)
    for a in range(m):
        diff = np.abs(values[:, a][:, None] - values[:, a][None])
        L = float((diff / dist_vv).max()) if len(verts) > 1 else 0.0
        best = np.full(rest.size, np.inf)
        for chunk in np.array_split(np.arange(rest.size), max(1, rest.size // 2048)):
            d = np.linalg.norm(pts[rest[chunk]][:, None] - X[None], axis=2)
            best[chunk] = (values[:, a][None] + L * d).min(axis=1)
        out[rest, a] = np.clip(best, lo[a], hi[a])
    return out


def _input_box(inputs: InputSet) -> tuple[np.ndarray, np.ndarray]:
    """The bounding box of the reserved input set."""
    return inputs.lo_reserved, inputs.hi_reserved
