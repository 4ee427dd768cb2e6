"""An independent conformity diagnostic for simplicial partitions.

:func:`check_conforming` recomputes, from the points and simplices alone, what
the Habets–van Schuppen conditions need of a mesh: every facet either has a
neighbour on its other side or lies on the workspace boundary, and the cells
cover the workspace.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from abstraction.geometry.polytopes import Polytope
from abstraction.partition.simplicial import Partition

__all__ = ["ConformityReport", "check_conforming"]


@dataclass(frozen=True, kw_only=True)
class ConformityReport:
    """Result of :func:`check_conforming`.

    Attributes
    ----------
    n_interior_facets, n_boundary_facets : int
        Facets shared by two cells (counted once) and facets of one cell.
    folded_facets : ndarray of int, shape (k, 2)
        ``(cell, i)`` whose neighbour across facet ``i`` lies on the same side.
    stray_boundary_facets : ndarray of int, shape (k, 2)
        ``(cell, i)`` with no neighbour but not on the workspace boundary (a
        hanging vertex or a hole); empty when no workspace was given.
    volume_gap : float or None
        ``(Σ cell volumes − workspace volume) / workspace volume``.
    """

    n_interior_facets: int
    n_boundary_facets: int
    folded_facets: np.ndarray
    stray_boundary_facets: np.ndarray
    volume_gap: float | None

    @property
    def ok(self) -> bool:
        """No folded or stray facet, and (when checked) the volumes add up to 1e-9."""
        return (
            self.folded_facets.size == 0
            and self.stray_boundary_facets.size == 0
            and (self.volume_gap is None or abs(self.volume_gap) <= 1e-9)
        )


def check_conforming(
    part: Partition, workspace: Polytope | None = None, *, tol: float | None = None
) -> ConformityReport:
    """Diagnose a partition: folded neighbours, stray boundary facets, volume coverage.

    A partition built by :func:`~abstraction.partition.build_partition` is
    conforming iff every facet either has a neighbour on its other side or lies
    on a facet of the workspace.  (Each facet bounds at most two cells:
    :class:`Partition` rejects more.)

    Parameters
    ----------
    part : Partition
    workspace : Polytope, optional
        When given, boundary facets must lie on its boundary and the cell volumes
        must add up to its volume.
    tol : float, optional
        Distance tolerance (default ``workspace.tol`` or ``1e-9`` times the scale).

    Examples
    --------
    >>> from abstraction.partition import build_partition
    >>> from abstraction.geometry import box
    >>> report = check_conforming(build_partition(box([[0, 1], [0, 1]]), {}, max_cell_size=0.5),
    ...                           box([[0, 1], [0, 1]]))
    >>> report.ok, report.volume_gap == 0.0 or abs(report.volume_gap) < 1e-12
    (True, True)
    """
    if tol is None:
        scale = max(1.0, float(np.abs(part.points).max()))
        tol = workspace.tol if workspace is not None else 1e-9 * scale
    planes = part.facet_planes()
    nb = part.neighbours
    cells, local = np.nonzero(nb >= 0)
    others = nb[cells, local]
    facet_sum = part.simplices[cells].sum(axis=1) - part.simplices[cells, local]
    apex = part.simplices[others].sum(axis=1) - facet_sum
    height = (
        np.einsum("ij,ij->i", planes.normals[cells, local], part.points[apex])
        - planes.offsets[cells, local]
    )
    folded = np.stack([cells, local], axis=1)[height <= 0.0]
    bcells, blocal = np.nonzero(nb < 0)
    stray = np.zeros((0, 2), dtype=np.int64)
    gap = None
    if workspace is not None:
        k = part.n + 1
        cols = np.array([[j for j in range(k) if j != i] for i in range(k)])
        verts = part.points[
            part.simplices[bcells][np.arange(len(bcells))[:, None], cols[blocal]]
        ]  # (B, n, n)
        dist = np.abs(np.einsum("bvn,fn->bvf", verts, workspace.A) - workspace.b)
        on_some = (dist <= tol).all(axis=1).any(axis=1)
        stray = np.stack([bcells, blocal], axis=1)[~on_some]
        gap = float((part.volumes.sum() - workspace.volume) / workspace.volume)
    return ConformityReport(
        n_interior_facets=int(len(cells) // 2),
        n_boundary_facets=int(len(bcells)),
        folded_facets=folded,
        stray_boundary_facets=stray,
        volume_gap=gap,
    )
