"""Building the ε-robust, proposition-preserving, conforming simplicial partition.

:func:`build_partition` cuts the workspace into a
:class:`~abstraction.partition.simplicial.Partition` whose cells lie inside or
outside each region; the mesh algorithm lives in the private modules
``_cutting`` (Kuhn grid, edge bisection by hyperplanes) and ``_mesh`` (adjacency,
snapping, point location).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from abstraction.exceptions import DimensionError, GeometryError, PartitionLimitError
from abstraction.geometry.polytopes import Polytope
from abstraction.partition._cutting import (
    Mesh,
    compact,
    cubes_meeting,
    cut,
    keep_cells,
    kuhn_grid,
    settle,
)
from abstraction.partition._mesh import boundary_points, polytope_faces, snap_points
from abstraction.partition.simplicial import DEGENERACY_RATIO, Partition

__all__ = ["build_partition", "DEGENERACY_RATIO", "SNAP_FRACTION", "GRID_ATTEMPTS"]


#: Before cutting, grid points move at most this fraction of the grid step onto nearby
#: region faces (:func:`abstraction.partition._mesh.snap_points`).
SNAP_FRACTION = 0.25

#: When the cuts leave a numerically flat cell (regions' facets meeting the grid in a
#: near-degenerate way), the partition is rebuilt with the grid step reduced by 3.7 %,
#: up to this many grids in all, before giving up with an error.
GRID_ATTEMPTS = 4


def _check_inputs(workspace: Any, regions: Any, max_cell_size: Any, max_cells: Any) -> float:
    if not isinstance(workspace, Polytope):
        raise GeometryError(
            f"partition: workspace is a {type(workspace).__name__}; give a Polytope "
            "(e.g. abstraction.regions.box(...), ε-contracted)"
        )
    if not isinstance(regions, Mapping):
        raise GeometryError("partition: regions must be a mapping from names to Polytopes")
    for name, region in regions.items():
        if not isinstance(name, str):
            raise GeometryError(f"partition: region name {name!r} is not a string")
        if not isinstance(region, Polytope):
            raise GeometryError(
                f"partition: region {name!r} is a {type(region).__name__}; give a Polytope "
                "(a Ball becomes one through contract/expand or Ball.inscribed/circumscribed)"
            )
        if region.n != workspace.n:
            raise DimensionError(
                f"partition: region {name!r} is {region.n}-D but the workspace is "
                f"{workspace.n}-D; give regions of the workspace's dimension"
            )
    try:
        size = float(max_cell_size)
    except (TypeError, ValueError):
        raise GeometryError(f"partition: max_cell_size={max_cell_size!r} is not a number") from None
    if not math.isfinite(size) or size <= 0:
        raise GeometryError(f"partition: max_cell_size={max_cell_size!r}; give a finite size > 0")
    if isinstance(max_cells, bool) or not isinstance(max_cells, int | np.integer) or max_cells < 1:
        raise GeometryError(f"partition: max_cells={max_cells!r}; give a positive integer")
    return size


def _limit_error(count: int, max_cells: int, size: float, stage: str) -> PartitionLimitError:
    return PartitionLimitError(
        f"partition: {stage} {count} cells, more than max_cells={max_cells}; raise max_cells "
        f"or increase max_cell_size (now {size:g})"
    )


def _check_count(mesh: Mesh, max_cells: int, size: float, what: str) -> None:
    if mesh.n_cells > max_cells:
        raise _limit_error(mesh.n_cells, max_cells, size, f"cutting by {what} gave")


def _inside(points: np.ndarray, simplices: np.ndarray, region: Polytope, tol: float) -> np.ndarray:
    """Cells with every vertex on the inner side (within ``tol``) of every facet of ``region``."""
    lo, hi = region.bbox[:, 0] - tol, region.bbox[:, 1] + tol
    near = ((points >= lo) & (points <= hi)).all(axis=1)
    near_idx = np.flatnonzero(near)
    point_in = np.zeros(len(points), dtype=bool)
    point_in[near_idx] = (points[near_idx] @ region.A.T <= region.b + tol).all(axis=1)
    cell_in = point_in[simplices[:, 0]]
    for i in range(1, simplices.shape[1]):
        cell_in &= point_in[simplices[:, i]]
    return cell_in


def _grid_mesh(workspace: Polytope, step: float, size: float, max_cells: int, tol: float) -> Mesh:
    lo, hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    counts = np.maximum(1, np.ceil((hi - lo) / step - 1e-9)).astype(np.int64)
    per_cube = math.factorial(workspace.n)
    estimate = int(workspace.volume / float(np.prod((hi - lo) / counts)) * per_cube)
    total = int(np.prod(counts.astype(object)))
    if estimate > max_cells or total > 64 * max_cells:
        raise _limit_error(max(estimate, 1), max_cells, size, "the grid alone would need about")
    cubes = cubes_meeting(lo, hi, counts, workspace.A, workspace.b, tol)
    if len(cubes) * per_cube > max_cells:
        raise _limit_error(len(cubes) * per_cube, max_cells, size, "the grid has")
    return kuhn_grid(lo, hi, counts, cubes)


def build_partition(
    workspace: Polytope,
    regions: Mapping[str, Polytope],
    *,
    max_cell_size: float,
    max_cells: int = 500_000,
) -> Partition:
    """Conforming simplicial partition of ``workspace`` with exact region labels.

    The cells cover ``workspace`` (pass the ε-contracted workspace), have disjoint
    interiors, form a conforming mesh (every interior facet of a cell is a whole
    facet of one neighbour), each fits in an axis-aligned cube of side
    ``max_cell_size``, and each lies inside or outside each region, so
    ``labels[c] = {name : cell c ⊆ regions[name]}`` is exact.  Decisions use the
    tolerance ``tol = workspace.tol`` (``1e-9`` times the workspace's scale): a
    cell is inside a region when every vertex satisfies ``A x <= b + tol``, and
    every other cell has its interior disjoint from the region (all its vertices
    beyond one facet by ``-tol``, or its bounding box away from the region's).

    Algorithm (the private modules ``_cutting`` and ``_mesh``):

    1. Kuhn triangulation of a grid over the workspace's bounding box with step
       ``max_cell_size / (1 + 2·SNAP_FRACTION)``; grid points within
       ``SNAP_FRACTION`` of a step of a vertex, (3-D) edge or facet of a polytope
       are moved onto it first (fewer slivers; a cell stays within its cube
       inflated by that much, hence the step).
    2. Cut by each facet hyperplane of the workspace, then drop the cells outside.
    3. For each region, cut by each facet hyperplane ``H`` the simplices whose
       cross-section with ``H`` meets the facet (edge bisection keeps the mesh
       conforming); then cut every cell that is still neither inside the region
       nor beyond one of its facets by all its facets.  A cell meeting the
       interior of a region without lying in it would cross a facet hyperplane at
       a point of that facet's relative interior, so step 3 leaves none.

    Thin cells are possible where region facets nearly meet.  When a cell comes
    out numerically flat, the grid step is reduced slightly and the partition
    rebuilt (deterministically, at most ``GRID_ATTEMPTS`` grids); if every attempt
    leaves one, a ``GeometryError`` says where — flat cells are never returned.

    Parameters
    ----------
    workspace : Polytope
        The (ε-contracted) workspace.
    regions : mapping of str to Polytope
        Named robust regions (e.g. ``{"a_in": contract(...), "b_near": expand(...)}``).
    max_cell_size : float
        Grid cube side bound; smaller means more, smaller cells.
    max_cells : int
        Hard limit on the number of cells.

    Raises
    ------
    PartitionLimitError
        The partition would have more than ``max_cells`` cells.
    GeometryError, DimensionError
        Malformed input.

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> part = build_partition(box([[0, 4], [0, 4]]), {"goal": box([[1, 2], [1, 3]])},
    ...                  max_cell_size=1.0)
    >>> goal = part.cells_with("goal")
    >>> round(float(part.volumes.sum()), 12), round(float(part.volumes[goal].sum()), 12)
    (16.0, 2.0)
    """
    size = _check_inputs(workspace, regions, max_cell_size, max_cells)
    tol = workspace.tol
    # grid points move up to SNAP_FRACTION of a step; cut points are convex combinations
    step = size / (1.0 + 2.0 * SNAP_FRACTION)
    for attempt in range(GRID_ATTEMPTS):
        mesh = _cut_mesh(workspace, regions, step * (1.0 - 0.037 * attempt), size, max_cells)
        flat = _flat_cell(mesh)
        if flat is None:
            break
    else:
        assert flat is not None  # the loop ended on a flat cell
        raise GeometryError(
            f"partition: cutting by the region facets left a numerically flat cell near "
            f"{np.round(flat, 6).tolist()} with {GRID_ATTEMPTS} slightly different grid steps "
            "(facets of the regions nearly meet there at a tiny angle or distance, or a "
            "region has a feature far smaller than max_cell_size); merge nearly coincident "
            "regions or vertices, or use fewer sides for balls and expansions"
        )
    names = tuple(regions)
    member = np.zeros((mesh.n_cells, len(names)), dtype=bool)
    for k, region in enumerate(regions.values()):
        member[:, k] = _inside(mesh.points, mesh.simplices, region, tol)
    distinct, which = np.unique(np.packbits(member, axis=1), axis=0, return_inverse=True)
    sets = [
        frozenset(nm for nm, bit in zip(names, row, strict=True) if bit)
        for row in np.unpackbits(distinct, axis=1, count=len(names)).astype(bool)
    ]
    labels = tuple(sets[w] for w in which.ravel().tolist())
    return Partition(
        points=mesh.points, simplices=mesh.simplices, labels=labels, region_names=names
    )


def _cut_mesh(
    workspace: Polytope, regions: Mapping[str, Polytope], step: float, size: float, max_cells: int
) -> Mesh:
    """Steps 1–3 of :func:`build_partition` with the given grid step."""
    tol = workspace.tol
    mesh = _grid_mesh(workspace, step, size, max_cells, tol)
    targets = polytope_faces(workspace)
    for region in regions.values():
        targets.extend(polytope_faces(region))
    fixed = boundary_points(mesh.simplices, len(mesh.points))
    reach = SNAP_FRACTION * float(mesh.step.min())
    mesh = replace(
        mesh, points=snap_points(mesh.points, mesh.simplices, fixed, targets, reach=reach)
    )
    for i in range(workspace.n_facets):
        others = (np.delete(workspace.A, i, axis=0), np.delete(workspace.b, i))
        mesh = cut(mesh, workspace.A[i], float(workspace.b[i]), tol=tol, beyond=others)
        _check_count(mesh, max_cells, size, "the workspace")
    mesh = settle(mesh, workspace.A, workspace.b, workspace.bbox, tol=tol)
    _check_count(mesh, max_cells, size, "the workspace")
    mesh = keep_cells(mesh, _inside(mesh.points, mesh.simplices, workspace, tol))
    ws_lo, ws_hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    for name, region in regions.items():
        what = f"region {name!r}"
        for i in range(region.n_facets):
            facet = region.facet_vertices(i)
            window = (np.maximum(facet.min(axis=0), ws_lo), np.minimum(facet.max(axis=0), ws_hi))
            if (window[0] > window[1] + tol).any():
                continue
            others = (np.delete(region.A, i, axis=0), np.delete(region.b, i))
            mesh = cut(mesh, region.A[i], float(region.b[i]), tol=tol, window=window, beyond=others)
            _check_count(mesh, max_cells, size, what)
        mesh = settle(mesh, region.A, region.b, region.bbox, tol=tol)
        _check_count(mesh, max_cells, size, what)
    return compact(keep_cells(mesh, np.argsort(mesh.origin, kind="stable")))  # cube order


def _flat_cell(mesh: Mesh) -> np.ndarray | None:
    """Centroid of a numerically flat cell (see ``DEGENERACY_RATIO``), or ``None``."""
    corners = mesh.points[mesh.simplices]
    n = mesh.points.shape[1]
    longest = np.zeros(mesh.n_cells)
    for i in range(n + 1):
        for j in range(i + 1, n + 1):
            longest = np.maximum(longest, np.linalg.norm(corners[:, i] - corners[:, j], axis=1))
    volume = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1]))
    flat = np.flatnonzero(volume <= DEGENERACY_RATIO * longest**n)
    return corners[flat[0]].mean(axis=0) if flat.size else None
