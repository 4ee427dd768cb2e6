"""The Habets–van Schuppen vertex conditions on simplices, and the choice of vertex inputs.

The conditions, the argument why they certify a transition, and how the
vertex inputs are chosen are explained in :mod:`abstraction.certify.transitions`,
which assembles the FTS from the pieces here: the cells' geometry
(:func:`simplex_geometry`), the independent check of the conditions
(:func:`vertex_conditions`), the admissible input set with its reserve
(:func:`input_set`), and the vertex inputs from the batched vertex LPs
(:func:`lp_vertex_inputs`) or the single integrator's closed form
(:func:`closed_form_vertex_inputs`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from abstraction.certify.vertex_lp import solve_small_lps
from abstraction.dynamics.bounds import InputBounds
from abstraction.dynamics.systems import Affine
from abstraction.exceptions import LawError
from abstraction.partition.simplicial import Partition

__all__ = [
    "SimplexGeometry",
    "VertexConditions",
    "InputSet",
    "simplex_geometry",
    "vertex_conditions",
    "input_set",
    "flow_rows",
    "target_velocities",
    "TargetField",
    "VertexInputs",
    "lp_vertex_inputs",
    "closed_form_vertex_inputs",
]

# ---------------------------------------------------------------------------
# geometry and the vertex-condition check


@dataclass(frozen=True, kw_only=True)
class SimplexGeometry:
    """Vertices and facet planes of every cell; facet ``j`` is opposite vertex ``j``.

    ``vertices`` (C, n+1, n); ``normals`` (C, n+1, n) unit, outward;
    ``offsets`` (C, n+1) with the cell ``{normals @ x ≤ offsets}``; ``heights``
    (C, n+1): distance of vertex ``j`` from facet ``j``'s hyperplane.
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    heights: np.ndarray

    @property
    def facet_centroids(self) -> np.ndarray:
        """``[c, j]``: centroid of facet ``j`` of cell ``c`` (C, n+1, n)."""
        total = self.vertices.sum(axis=1, keepdims=True)
        return (total - self.vertices) / (self.vertices.shape[2])


def simplex_geometry(partition: Partition) -> SimplexGeometry:
    """The :class:`SimplexGeometry` of a partition (uses ``partition.facet_planes()``)."""
    vertices = np.asarray(partition.points, dtype=float)[np.asarray(partition.simplices)]
    planes = partition.facet_planes()
    normals = np.asarray(planes.normals, dtype=float)
    offsets = np.asarray(planes.offsets, dtype=float)
    heights = offsets - np.einsum("cjd,cjd->cj", normals, vertices)
    return SimplexGeometry(vertices=vertices, normals=normals, offsets=offsets, heights=heights)


@dataclass(frozen=True, kw_only=True)
class VertexConditions:
    """Measured slacks of the vertex conditions, one entry per transition.

    ``inward``: min over vertices ``v_i`` and facets ``k ≠ j`` containing
    ``v_i`` of ``−n_k · ẋ_i``; ``outward``: min over vertices of ``n_j · ẋ_i``
    (``inf`` for self-loops); ``input_slack``: min over vertices and rows of
    ``h − H u_i`` (``inf`` without input bounds).
    """

    inward: np.ndarray
    outward: np.ndarray
    input_slack: np.ndarray

    def certified(self, margin: float) -> np.ndarray:
        """Transitions meeting every condition with slack ``≥ margin`` (up to 1e-6 relative)."""
        floor = margin * (1.0 - 1e-6)
        return (self.inward >= floor) & (self.outward >= floor) & (self.input_slack >= -1e-9)


def vertex_conditions(
    geometry: SimplexGeometry,
    cells: Any,
    facets: Any,
    vertex_velocities: Any,
    *,
    vertex_inputs: Any = None,
    input_bounds: InputBounds | None = None,
) -> VertexConditions:
    """Check the Habets–van Schuppen vertex conditions of transitions.

    Parameters
    ----------
    geometry : SimplexGeometry
    cells, facets : array_like of int, shape (E,)
        Transition ``e`` leaves ``cells[e]`` through its facet ``facets[e]``
        (``-1``: a self-loop, i.e. invariance).
    vertex_velocities : array_like, shape (E, n+1, n)
        Closed-loop velocity at each vertex of the cell.
    vertex_inputs : array_like, shape (E, n+1, m), optional
    input_bounds : InputBounds, optional
        Together: also check ``u_i ∈ U``.

    Returns
    -------
    VertexConditions

    Examples
    --------
    The triangle (0,0), (1,0), (0,1) under the constant field (1, 1): it leaves
    through facet 0 (opposite vertex 0, the hypotenuse) and crosses no other facet.

    >>> from abstraction.partition import Partition
    >>> tri = Partition(points=[[0, 0], [1, 0], [0, 1]], simplices=[[0, 1, 2]],
    ...                 labels=[set()], region_names=[])
    >>> field = np.ones((2, 3, 2))
    >>> cond = vertex_conditions(simplex_geometry(tri), [0, 0], [0, -1], field)
    >>> cond.certified(0.5).tolist(), round(float(cond.outward[0]), 6)
    ([True, False], 1.414214)
    """
    cells = np.asarray(cells, dtype=np.int64)
    facets = np.asarray(facets, dtype=np.int64)
    vel = np.asarray(vertex_velocities, dtype=float)
    k = geometry.vertices.shape[1]
    # speeds[e, i, f] = n_f · ẋ_i
    speeds = np.einsum("efd,eid->eif", geometry.normals[cells], vel)
    local = np.arange(k)
    on_facet = local[None, :] != local[:, None]  # [i, f]: vertex i lies on facet f
    exit_facet = facets[:, None, None] == local[None, None, :]
    inward_rows = on_facet[None] & ~exit_facet
    inward = np.where(inward_rows, -speeds, np.inf).min(axis=(1, 2))
    is_exit = facets >= 0
    exit_speeds = np.take_along_axis(speeds, np.maximum(facets, 0)[:, None, None], axis=2)
    outward = np.where(is_exit, exit_speeds[:, :, 0].min(axis=1), np.inf)
    if vertex_inputs is not None and input_bounds is not None:
        u = np.asarray(vertex_inputs, dtype=float)
        slack = input_bounds.h - np.einsum("rm,eim->eir", input_bounds.H, u)
        input_slack = slack.min(axis=(1, 2))
    else:
        input_slack = np.full(cells.size, np.inf)
    return VertexConditions(inward=inward, outward=outward, input_slack=input_slack)


# ---------------------------------------------------------------------------
# input set preparation


@dataclass(frozen=True, kw_only=True)
class InputSet:
    """The input polytope ``U = {H u ≤ h}`` and its reserved copy ``U' = {H u ≤ h_reserved}``.

    ``U' = centre + (1 − reserve)(U − centre)``; ``centre`` is the origin when
    it is interior to ``U`` (``origin_interior``), else ``U``'s Chebyshev centre.
    ``lo_reserved`` and ``hi_reserved`` bound ``U'`` (its bounding box).
    """

    H: np.ndarray
    h: np.ndarray
    h_reserved: np.ndarray
    centre: np.ndarray
    origin_interior: bool
    lo_reserved: np.ndarray
    hi_reserved: np.ndarray


def input_set(bounds: InputBounds | None, input_reserve: float, where: str) -> InputSet:
    """Check that ``bounds`` is a bounded, full-dimensional polytope and reserve a margin.

    Raises :class:`~abstraction.exceptions.LawError` (naming ``where``) when
    there are no bounds, they are unbounded, or have an empty interior.  The
    answer for the same bounds and reserve is computed once (it takes ``2m + 1``
    LPs, and route laws ask for it once per route).

    Examples
    --------
    >>> inputs = input_set(InputBounds.box([-1, 0], [1, 2]), 0.1, "example")
    >>> (inputs.centre + 0.0).tolist()  # the origin is not interior: the Chebyshev centre
    [0.0, 1.0]
    >>> inputs.lo_reserved.round(12).tolist(), inputs.hi_reserved.round(12).tolist()
    ([-0.9, 0.1], [0.9, 1.9])
    """
    if bounds is None:
        raise LawError(
            f"{where}: the dynamics have no input_bounds; the vertex conditions need "
            "a bounded input polytope (give input_bounds, e.g. InputBounds.box)"
        )
    H = np.ascontiguousarray(bounds.H, dtype=float)
    h = np.ascontiguousarray(bounds.h, dtype=float)
    return _input_set(H.tobytes(), H.shape, h.tobytes(), float(input_reserve), where)


@functools.lru_cache(maxsize=32)
def _input_set(
    H_bytes: bytes, shape: tuple[int, int], h_bytes: bytes, input_reserve: float, where: str
) -> InputSet:
    H = np.frombuffer(H_bytes).reshape(shape)
    h = np.frombuffer(h_bytes)
    m = H.shape[1]
    lo, hi = np.empty(m), np.empty(m)
    for a in range(m):
        for sign in (1.0, -1.0):
            res = scipy.optimize.linprog(
                -sign * np.eye(m)[a], A_ub=H, b_ub=h, bounds=(None, None), method="highs"
            )
            if res.status == 3:
                raise LawError(
                    f"{where}: input_bounds are unbounded in direction "
                    f"{'+' if sign > 0 else '-'}u_{a}; add constraints bounding it"
                )
            if res.status == 0:
                (hi if sign > 0 else lo)[a] = -sign * res.fun
    cheb = scipy.optimize.linprog(
        np.r_[np.zeros(m), -1.0],
        A_ub=np.c_[H, np.ones(len(h))],
        b_ub=h,
        bounds=[(None, None)] * m + [(0, None)],
        method="highs",
    )
    if cheb.status != 0 or cheb.x[-1] <= 1e-12:
        raise LawError(
            f"{where}: input_bounds have an empty interior; give a full-dimensional input polytope"
        )
    origin_interior = bool((h > 1e-12).all())
    centre = np.zeros(m) if origin_interior else cheb.x[:m]
    base = H @ centre
    h_reserved = base + (1.0 - input_reserve) * (h - base)
    shrink = 1.0 - input_reserve
    out = InputSet(
        H=H,
        h=h,
        h_reserved=h_reserved,
        centre=centre,
        origin_interior=origin_interior,
        lo_reserved=centre + shrink * (lo - centre),
        hi_reserved=centre + shrink * (hi - centre),
    )
    for arr in (out.h_reserved, out.centre, out.lo_reserved, out.hi_reserved):
        arr.flags.writeable = False  # the answer is shared by every caller
    return out


# ---------------------------------------------------------------------------
# vertex inputs: LP path and single-integrator closed form


def flow_rows(geometry: SimplexGeometry, cells: np.ndarray, facets: np.ndarray) -> np.ndarray:
    """Signed normals of the flow conditions, (E, n+1 vertices, n+1 rows, n).

    Row ``f`` at vertex ``i``: ``+n_f`` (inward, ``n_f·ẋ ≤ −t``) if ``v_i`` lies on facet
    ``f ≠ j``; ``−n_j`` (outward, ``n_j·ẋ ≥ t``) if ``f = j``; zero (padding) otherwise.
    """
    k = geometry.vertices.shape[1]
    local = np.arange(k)
    is_exit_row = facets[:, None, None] == local[None, None, :]
    on_facet = (local[None, :] != local[:, None])[None]
    sign = np.where(is_exit_row, -1.0, np.where(on_facet, 1.0, 0.0))
    return sign[..., None] * geometry.normals[cells][:, None, :, :]


@dataclass(frozen=True, kw_only=True)
class TargetField:
    """Target closed-loop velocities at the vertices (E, n+1, n) and their minimum slack (E,)."""

    velocities: np.ndarray
    slack: np.ndarray


@dataclass(frozen=True, kw_only=True)
class VertexInputs:
    """Chosen vertex inputs (E, n+1, m), which transitions are feasible (E,), and the LP method."""

    inputs: np.ndarray
    feasible: np.ndarray
    method: str


def target_velocities(
    geometry: SimplexGeometry,
    cells: np.ndarray,
    facets: np.ndarray,
    tau: np.ndarray,
    max_gain: float,
) -> TargetField:
    """The target fields of step 2 in :mod:`abstraction.certify.transitions`, with slack ``≥ tau``.

    Exits: the constant ``β (g_j − v_j)``; self-loops: ``β (g − v_i)`` with
    ``β ≤ max_gain`` (then the slack may fall below ``tau``).
    """
    V = geometry.vertices[cells]
    H = geometry.heights[cells]
    n = V.shape[2]
    is_exit = facets >= 0
    j = np.maximum(facets, 0)
    rows = np.arange(cells.size)
    # exit: β (g_j − v_j), slack β · min(h_j, min_{k≠j} h_k / n)
    others = np.where(np.arange(n + 1)[None, :] == j[:, None], np.inf, H / n).min(axis=1)
    exit_unit = np.minimum(H[rows, j], others)
    direction = geometry.facet_centroids[cells][rows, j] - V[rows, j]
    # self-loop: β (g − v_i), slack β · min_k h_k / (n + 1)
    loop_unit = H.min(axis=1) / (n + 1)
    beta = np.where(is_exit, tau / exit_unit, np.minimum(max_gain, tau / loop_unit))
    exit_field = np.broadcast_to((beta[:, None] * direction)[:, None, :], V.shape)
    loop_field = beta[:, None, None] * (V.mean(axis=1, keepdims=True) - V)
    field = np.where(is_exit[:, None, None], exit_field, loop_field)
    return TargetField(velocities=field, slack=beta * np.where(is_exit, exit_unit, loop_unit))


def _reach(
    dyn: Affine,
    inputs: InputSet,
    a: np.ndarray,
    rhs: np.ndarray,
    pad: np.ndarray,
    q: np.ndarray,
    velocities: np.ndarray,
    slack: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Inputs realizing the target velocities exactly, and where they are admissible.

    ``u = centre + B⁺ (target − q − B centre)``; admissible at a vertex when
    ``B u + q`` equals the target, ``u ∈ U'`` and every flow row has slack
    ``≥ slack[e]``.  Returns ``u`` (E, k, m) and the mask (E, k).
    """
    wanted = velocities - q
    u = inputs.centre + (wanted - inputs.centre @ dyn.B.T) @ np.linalg.pinv(dyn.B).T
    exact = np.abs(u @ dyn.B.T - wanted).max(axis=2) <= 1e-9 * (1.0 + np.abs(wanted).max(axis=2))
    fits = (u @ inputs.H.T <= inputs.h_reserved + 1e-9).all(axis=2)
    excess = np.einsum("eifm,eim->eif", a, u) - rhs + slack[:, None, None]
    flow = (np.where(pad, -np.inf, excess) <= 1e-9 * (1.0 + np.abs(rhs))).all(axis=2)
    return u, exact & fits & flow


def lp_vertex_inputs(
    geometry: SimplexGeometry,
    cells: np.ndarray,
    facets: np.ndarray,
    dyn: Affine,
    inputs: InputSet,
    *,
    margin: float,
    slack_fraction: float,
    max_gain: float,
    lp_method: str,
) -> VertexInputs:
    """Vertex inputs by the batched vertex LPs (steps 1–3 of the certify.transitions module).

    A transition is feasible when its best uniform slack ``t*`` is ``≥ margin``.
    Its inputs are, in order of preference: the exact inputs of the *fast*
    target (slack ``slack_fraction · t*``) if they are admissible at every
    vertex; else, per vertex, the exact inputs of the *capped* target (slack
    ``≤ max_gain · (smallest height of the cell)``) where admissible, and the
    step-3 LP towards it elsewhere; if a step-3 LP fails numerically, the
    step-1 input (slack ``t*``) is kept.
    """
    E, k, n, m = cells.size, geometry.vertices.shape[1], dyn.n, dyn.m
    V = geometry.vertices[cells]  # (E, k, n)
    q = V @ dyn.A.T + dyn.c  # drift at the vertices
    rows = flow_rows(geometry, cells, facets)  # (E, k, k, n)
    a = rows @ dyn.B  # (E, k, k, m)
    rhs = -np.einsum("eifd,eid->eif", rows, q)
    pad = np.asarray(~rows.any(axis=3))
    rH = inputs.H.shape[0]
    H_rows = np.broadcast_to(inputs.H, (E, k, rH, m))
    # step 1: max t  s.t.  a u + t ≤ rhs (flow), H u ≤ h' (reserved input set)
    G1 = np.concatenate(
        [
            np.concatenate([a, np.where(pad, 0.0, 1.0)[..., None]], axis=3),
            np.concatenate([H_rows, np.zeros((E, k, rH, 1))], axis=3),
        ],
        axis=2,
    )
    g1 = np.concatenate(
        [np.where(pad, 1.0, rhs), np.broadcast_to(inputs.h_reserved, (E, k, rH))], axis=2
    )
    c1 = np.r_[np.zeros(m), 1.0]
    first = solve_small_lps(
        G1.reshape(E * k, k + rH, m + 1), g1.reshape(E * k, -1), c1, method=lp_method
    )
    t_star = first.value.reshape(E, k).min(axis=1)
    ok = t_star >= margin
    u_first = first.z[:, :m].reshape(E, k, m)
    best = slack_fraction * np.where(ok, t_star, margin)
    # step 2, fast target: used when exactly reachable at every vertex of the transition
    tau_fast = np.maximum(margin, best)
    fast = target_velocities(geometry, cells, facets, tau_fast, max_gain)
    u_fast, reach_fast = _reach(dyn, inputs, a, rhs, pad, q, fast.velocities, np.full(E, margin))
    use_fast = ok & reach_fast.all(axis=1)
    # step 2, capped target for the others
    h_min = geometry.heights[cells].min(axis=1)
    tau = np.maximum(margin, np.minimum(best, max_gain * h_min))
    capped = target_velocities(geometry, cells, facets, tau, max_gain)
    tau = np.maximum(margin, np.minimum(tau, capped.slack))
    u_capped, reach_capped = _reach(dyn, inputs, a, rhs, pad, q, capped.velocities, tau)
    u = np.where(
        use_fast[:, None, None], u_fast, np.where(reach_capped[..., None], u_capped, u_first)
    )
    todo = (ok & ~use_fast)[:, None] & ~reach_capped  # (E, k)
    if todo.any():
        # step 3: min s  s.t.  flow slack ≥ τ, |B u + q − target|_∞ ≤ s, H u ≤ h'
        idx = np.nonzero(todo)
        a2, pad2 = a[idx], pad[idx]
        r2 = np.where(pad2, 1.0, rhs[idx] - tau[idx[0]][:, None])
        N = a2.shape[0]
        dev_G = np.concatenate(
            [
                np.concatenate([dyn.B, -np.ones((n, 1))], 1),
                np.concatenate([-dyn.B, -np.ones((n, 1))], 1),
            ],
            0,
        )
        G2 = np.concatenate(
            [
                np.concatenate([a2, np.zeros((N, k, 1))], axis=2),
                np.broadcast_to(dev_G, (N, 2 * n, m + 1)),
                np.broadcast_to(np.c_[inputs.H, np.zeros(rH)], (N, rH, m + 1)),
            ],
            axis=1,
        )
        w = (capped.velocities - q)[idx]
        g2 = np.concatenate([r2, w, -w, np.broadcast_to(inputs.h_reserved, (N, rH))], axis=1)
        near = np.concatenate([np.broadcast_to(inputs.centre, (N, m)), np.zeros((N, 1))], 1)
        second = solve_small_lps(
            G2,
            g2,
            np.r_[np.zeros(m), -1.0],
            near=near,
            weights=np.r_[np.ones(m), 0.0],
            method=lp_method,
        )
        u[idx] = np.where(second.feasible[:, None], second.z[:, :m], u_first[idx])
        if second.method != first.method:
            return VertexInputs(inputs=u, feasible=ok, method=f"{first.method}/{second.method}")
    return VertexInputs(inputs=u, feasible=ok, method=first.method)


def closed_form_vertex_inputs(
    geometry: SimplexGeometry,
    cells: np.ndarray,
    facets: np.ndarray,
    inputs: InputSet,
    *,
    max_gain: float,
    input_reserve: float,
) -> np.ndarray:
    """Single integrator: constant exit velocities, centroid-attracting self-loops."""
    V = geometry.vertices[cells]
    rows = np.arange(cells.size)
    j = np.maximum(facets, 0)
    direction = geometry.facet_centroids[cells][rows, j] - V[rows, j]  # (E, n)
    to_centre = V.mean(axis=1, keepdims=True) - V  # (E, k, n)

    def largest_scale(vectors: np.ndarray) -> np.ndarray:
        """Largest s with s·vectors ∈ U (0 interior), min over the last-but-one axis."""
        proj = vectors @ inputs.H.T
        ratio = np.where(proj > 1e-300, inputs.h / np.where(proj > 1e-300, proj, 1.0), np.inf)
        return ratio.min(axis=-1)

    speed = (1.0 - input_reserve) * largest_scale(direction)
    gain = np.minimum(max_gain, (1.0 - input_reserve) * largest_scale(to_centre).min(1))
    exit_u = np.broadcast_to((speed[:, None] * direction)[:, None, :], V.shape)
    loop_u = gain[:, None, None] * to_centre
    return np.where((facets >= 0)[:, None, None], exit_u, loop_u)
