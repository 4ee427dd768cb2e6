"""The FTS of a simplicial partition, every transition certified by an affine feedback law.

For affine dynamics ``ẋ = A x + B u + c`` with inputs in a polytope
``U = {H u ≤ h}``, a transition ``c → c'`` across facet ``j`` of the simplex
``c`` (opposite its vertex ``v_j``, unit outward normal ``n_j``) is certified by
the vertex conditions of Habets & van Schuppen.  With ``ẋ_i = A v_i + B u_i + c``
the closed-loop velocity at vertex ``v_i`` under the vertex input ``u_i``:

* ``u_i ∈ U`` at every vertex;
* ``n_k · ẋ_i ≤ −σ`` for every facet ``k ≠ j`` containing ``v_i`` (strictly
  inward, workspace-boundary facets included);
* ``n_j · ẋ_i ≥ μ > 0`` at *every* vertex (the flow condition).

The law ``u(x) = Σ_i λ_i(x) u_i`` (barycentric interpolation, an
:class:`~abstraction.dynamics.AffineLaw`) makes the closed loop affine on the
simplex, so the conditions hold on every face by convexity: no trajectory
leaves through a facet ``k ≠ j`` (it would have to cross it outward), ``u``
stays in ``U``, and the distance to facet ``j``'s hyperplane, at most the
height ``h_j`` of ``v_j`` above it, decreases at rate ``≥ μ``.  Every state of
the cell therefore leaves through the relative interior of facet ``j`` into
``c'`` within ``h_j / μ`` — the transition's ``time_bounds[e]``.  Exits are
only certified across facets shared with a neighbour.  A self-loop ``c → c``
(invariance) needs ``n_k · ẋ_i ≤ −σ`` for every facet ``k`` containing ``v_i``:
the field points strictly into the simplex on its whole boundary, so the
simplex is forward invariant (robustly: a perturbation smaller than ``σ``
keeps it so) and holds an equilibrium (Brouwer).

Choosing the vertex inputs
--------------------------
The conditions decouple per vertex: each ``u_i`` solves its own LP in ``m + 1``
variables (:mod:`abstraction.certify.vertex_lp` solves them all in one vectorized
batch; the method is stated there and measured by
``python -m benchmarks.abstraction``).  Feasibility is the certificate; among
the feasible inputs we pick ones that are robust and make the law's Lipschitz
constants small, which is what the event trigger needs:

1. *Best slack.*  ``t*_i = max t`` with all flow conditions at slack ``t`` and
   ``u_i`` in ``U'``, the copy of ``U`` shrunk by ``input_reserve`` toward its
   centre (0 when ``0`` is interior, else the Chebyshev centre), so inputs
   never saturate.  The transition is certifiable iff ``min_i t*_i ≥ margin``.
2. *Target.*  A closed-loop field that meets every condition by itself: for
   an exit the constant velocity ``β (g_j − v_j)`` from ``v_j`` to the exit
   facet's centroid ``g_j`` (its barycentric rates are ``−β`` for ``λ_j`` and
   ``β/n`` for the others); for a self-loop ``β (g − x)`` toward the centroid
   ``g`` (an attractive equilibrium), with ``β ≤ max_gain``.  First the *fast*
   target, whose slack is ``slack_fraction · min_i t*_i``: if its inputs
   (``u_i = B⁺(target − A v_i − c)``) are exact and admissible at every
   vertex, they are the law — a constant closed-loop velocity, so
   ``K = −B⁻¹A``, the least any exit law can have, at a good fraction of the
   best speed.  Otherwise the *capped* target, whose slack ``τ`` is also at
   most ``max_gain ·`` (the cell's smallest height), so the velocities it asks
   for vary by about ``max_gain`` times the cell size and the law's gain stays
   near ``max_gain`` even on thin cells.
3. *Least deviation.*  At vertices where the capped target is not exactly
   reachable: ``u_i`` minimizing ``‖ẋ_i − target_i‖_∞`` subject to slack
   ``≥ τ`` and ``u_i ∈ U'`` (ties: nearest the centre).

Single integrator (``A = 0, B = I, c = 0``, ``0`` interior to ``U``): a closed
form replaces the LPs: exits use the constant input ``s (g_j − v_j)``
(``K = 0``) at ``1 − input_reserve`` of the largest admissible speed in that
direction; self-loops ``u = β (g − x)`` with ``β ≤ max_gain``.  Both go
through the same vertex-condition check as the LP path
(:func:`~abstraction.certify.vertex_conditions`); the few transitions of cells
too thin for the closed form's slack to reach ``margin`` go to the LP path
(the method is then reported as ``"closed-form+enumeration"``).

Unicycle: the FTS is built on the *planar* partition for the look-ahead point
``p`` as a single integrator with the polygon inscribed in the disk of radius
``min(v_max, l ω_max)`` as input set, and every point law is wrapped in a
:class:`~abstraction.dynamics.UnicycleLaw`.  The robot's centre is within ``l`` of
``p``: the caller must add ``l`` to the robustness margin ε when contracting
and expanding the regions, so that labels of ``p``'s cells hold for the robot.

The whole construction is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.certify.conditions import (
    SimplexGeometry,
    VertexConditions,
    closed_form_vertex_inputs,
    input_set,
    lp_vertex_inputs,
    simplex_geometry,
    vertex_conditions,
)
from abstraction.certify.fts import FTS
from abstraction.dynamics.laws import affine_laws, interpolation_coefficients, unicycle_laws
from abstraction.dynamics.systems import Affine, Dynamics, Unicycle
from abstraction.exceptions import DimensionError, DynamicsError, LawError
from abstraction.partition.simplicial import Partition

__all__ = [
    "CertifiedTransitions",
    "certify_transitions",
    "fts_from_certificates",
    "build_fts",
]


# ---------------------------------------------------------------------------
# the construction


@dataclass(frozen=True, kw_only=True, eq=False)
class CertifiedTransitions:
    """Certified transitions of a partition (parallel arrays, one entry per transition).

    ``sources``, ``targets``, ``facets`` (``-1`` for self-loops); the affine laws
    ``K`` (E, m, n), ``k`` (E, m) on the cells; ``time_bounds`` (``inf`` for
    self-loops); the measured ``conditions``; ``method``: ``"closed-form"``,
    ``"enumeration"``, ``"highs"`` (``"enumeration/highs"`` when the two LP
    passes used different methods), or ``"closed-form+enumeration"`` when
    some thin cells needed the LP path; ``lookahead``: set for a unicycle (the
    laws are for its look-ahead point and get wrapped), else ``None``.
    """

    sources: np.ndarray
    targets: np.ndarray
    facets: np.ndarray
    K: np.ndarray
    k: np.ndarray
    time_bounds: np.ndarray
    conditions: VertexConditions
    method: str
    lookahead: float | None = None


def _check_options(
    margin: float, input_reserve: float, slack_fraction: float, max_gain: float
) -> None:
    checks = (
        ("margin", margin, margin > 0),
        ("input_reserve", input_reserve, 0 <= input_reserve < 1),
        ("slack_fraction", slack_fraction, 0 < slack_fraction < 1),
        ("max_gain", max_gain, max_gain > 0),
    )
    for name, value, good in checks:
        if not (np.isfinite(value) and good):
            raise LawError(
                f"build_fts: {name}={value!r} is out of range (margin > 0, "
                "0 ≤ input_reserve < 1, 0 < slack_fraction < 1, max_gain > 0)"
            )


@dataclass(frozen=True, kw_only=True)
class _Checked:
    K: np.ndarray
    k: np.ndarray
    conditions: VertexConditions
    keep: np.ndarray


def _interpolate_and_check(
    geometry: SimplexGeometry,
    dyn: Affine,
    cells: np.ndarray,
    facets: np.ndarray,
    u: np.ndarray,
    margin: float,
) -> _Checked:
    """Interpolate the vertex inputs and check the conditions on the law's own vertex values."""
    V = geometry.vertices[cells]
    co = interpolation_coefficients(V, u)
    u_law = np.einsum("emn,ein->eim", co.K, V) + co.k[:, None, :]
    velocity = V @ dyn.A.T + u_law @ dyn.B.T + dyn.c
    cond = vertex_conditions(
        geometry, cells, facets, velocity, vertex_inputs=u_law, input_bounds=dyn.input_bounds
    )
    return _Checked(K=co.K, k=co.k, conditions=cond, keep=cond.certified(margin))


def certify_transitions(
    partition: Partition,
    dyn: Dynamics,
    *,
    margin: float = 1e-3,
    input_reserve: float = 0.1,
    slack_fraction: float = 0.5,
    max_gain: float = 1.0,
    self_loops: bool = True,
    closed_form: bool = True,
    lp_method: str = "auto",
    polygon_sides: int = 16,
) -> CertifiedTransitions:
    """Certify every exit and self-loop of a simplicial partition (see the module docstring).

    Parameters
    ----------
    partition : Partition
        A conforming simplicial partition (``points``, ``simplices``,
        ``neighbours``, ``facet_planes()``).
    dyn : Affine or Unicycle
        With input bounds.  A unicycle needs a planar partition (of its
        look-ahead point).
    margin : float
        Minimum certified slack ``σ = μ`` (state units per time unit).  Where
        the drift must be compensated differently at the vertices of a cell
        of smallest height ``h``, this slack takes gains of about
        ``margin / h``; so cells thinner than ``margin / max_gain`` may get
        laws with gains above ``max_gain`` (lower ``margin`` to avoid that).
    input_reserve : float
        Fraction of the input set kept in reserve (inputs stay in the copy of
        ``U`` shrunk by this factor toward its centre).
    slack_fraction : float
        The chosen law's slack as a fraction of the best achievable one.
    max_gain : float
        Largest gain (1/time) of a chosen closed loop that is not a constant
        velocity: a self-loop's target is ``β (g − x)`` with ``β ≤ max_gain``,
        and a capped exit target has slack ``≤ max_gain ·`` (smallest height).
    self_loops : bool
        Also certify invariance.
    closed_form : bool
        Use the single integrator's closed form when it applies.
    lp_method : {"auto", "enumeration", "highs"}
        See :mod:`abstraction.certify.vertex_lp`.
    polygon_sides : int
        Sides of the polygon inscribed in a unicycle's speed disk.

    Returns
    -------
    CertifiedTransitions
    """
    _check_options(margin, input_reserve, slack_fraction, max_gain)
    lookahead = None
    if isinstance(dyn, Unicycle):
        if partition.n != 2:
            raise DimensionError(
                f"build_fts: a unicycle needs a planar partition of its "
                f"look-ahead point; this one is {partition.n}-D"
            )
        lookahead = dyn.lookahead
        dyn = dyn.point_dynamics(sides=polygon_sides)
    if not isinstance(dyn, Affine):
        raise DynamicsError(
            f"build_fts: cannot certify transitions for {type(dyn).__name__} "
            "dynamics; use Affine (or single_integrator) or Unicycle, or give a "
            "global FunctionLaw and verify it"
        )
    if partition.n != dyn.n:
        raise DimensionError(
            f"build_fts: the partition is {partition.n}-D but the dynamics "
            f"have n={dyn.n}; give a partition of the state space"
        )
    inputs = input_set(dyn.input_bounds, input_reserve, "build_fts")
    geometry = simplex_geometry(partition)
    neighbours = np.asarray(partition.neighbours, dtype=np.int64)
    C, k = neighbours.shape
    cell_ids, facet_ids = np.nonzero(neighbours >= 0)
    if self_loops:
        cell_ids = np.r_[cell_ids, np.arange(C)]
        facet_ids = np.r_[facet_ids, np.full(C, -1)]
    order = np.lexsort((np.where(facet_ids < 0, k, facet_ids), cell_ids))
    cells, facets = cell_ids[order], facet_ids[order]
    u = np.zeros((cells.size, k, dyn.m))
    feasible = np.ones(cells.size, dtype=bool)
    retry = feasible.copy()
    method = ""
    if closed_form and dyn.is_single_integrator and inputs.origin_interior:
        method = "closed-form"
        u = closed_form_vertex_inputs(
            geometry, cells, facets, inputs, max_gain=max_gain, input_reserve=input_reserve
        )
        retry = ~_interpolate_and_check(geometry, dyn, cells, facets, u, margin).keep
    if retry.any():  # the LP path, also for cells too thin for the closed form's slack
        chosen = lp_vertex_inputs(
            geometry,
            cells[retry],
            facets[retry],
            dyn,
            inputs,
            margin=margin,
            slack_fraction=slack_fraction,
            max_gain=max_gain,
            lp_method=lp_method,
        )
        u[retry] = np.where(chosen.feasible[:, None, None], chosen.inputs, 0.0)
        feasible[retry] = chosen.feasible
        method = f"{method}+{chosen.method}" if method else chosen.method
    checked = _interpolate_and_check(geometry, dyn, cells, facets, u, margin)
    keep = feasible & checked.keep
    cells, facets = cells[keep], facets[keep]
    kept = VertexConditions(
        inward=checked.conditions.inward[keep],
        outward=checked.conditions.outward[keep],
        input_slack=checked.conditions.input_slack[keep],
    )
    heights = geometry.heights[cells, np.maximum(facets, 0)]
    time_bounds = np.where(facets >= 0, heights / kept.outward, np.inf)
    targets = np.where(facets >= 0, neighbours[cells, np.maximum(facets, 0)], cells)
    return CertifiedTransitions(
        sources=cells,
        targets=targets,
        facets=facets,
        K=checked.K[keep],
        k=checked.k[keep],
        time_bounds=time_bounds,
        conditions=kept,
        method=method,
        lookahead=lookahead,
    )


def fts_from_certificates(partition: Partition, certified: CertifiedTransitions) -> FTS:
    """The :class:`~abstraction.certify.FTS` holding the certified transitions and their laws."""
    vertices = np.asarray(partition.points, dtype=float)[np.asarray(partition.simplices)]
    laws: tuple[Any, ...] = affine_laws(certified.K, certified.k, vertices[certified.sources])
    if certified.lookahead is not None:
        laws = unicycle_laws(laws, certified.lookahead)
    return FTS(
        labels=partition.labels,
        sources=certified.sources,
        targets=certified.targets,
        laws=laws,
        time_bounds=certified.time_bounds,
        centres=np.asarray(partition.centres),
        partition=partition,
    )


def build_fts(
    partition: Partition,
    dyn: Dynamics,
    *,
    margin: float = 1e-3,
    input_reserve: float = 0.1,
    slack_fraction: float = 0.5,
    max_gain: float = 1.0,
    self_loops: bool = True,
    closed_form: bool = True,
    lp_method: str = "auto",
    polygon_sides: int = 16,
) -> FTS:
    """The FTS of ``partition`` under ``dyn``, every transition certified by its law.

    The options are those of :func:`certify_transitions`; the FTS holds the
    partition's labels and centres, the transitions, their laws
    (:class:`~abstraction.dynamics.AffineLaw`, or
    :class:`~abstraction.dynamics.UnicycleLaw` for a unicycle) and time bounds.

    Examples
    --------
    >>> from abstraction.dynamics import single_integrator
    >>> from abstraction.partition import Partition
    >>> square = Partition(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
    ...                    simplices=[[0, 1, 2], [1, 3, 2]], labels=[{"a"}, set()],
    ...                    region_names=["a"])
    >>> fts = build_fts(square, single_integrator(2, 1.0))
    >>> sorted(zip(fts.sources.tolist(), fts.targets.tolist()))
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    >>> law = fts.laws[fts.transition(0, 1)]
    >>> law([0.2, 0.2]).round(3).tolist()   # constant velocity toward the shared facet
    [0.9, 0.9]
    """
    certified = certify_transitions(
        partition,
        dyn,
        margin=margin,
        input_reserve=input_reserve,
        slack_fraction=slack_fraction,
        max_gain=max_gain,
        self_loops=self_loops,
        closed_form=closed_form,
        lp_method=lp_method,
        polygon_sides=polygon_sides,
    )
    return fts_from_certificates(partition, certified)
