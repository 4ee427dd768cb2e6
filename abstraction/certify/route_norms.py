"""Log-norm bounds of a route law: how fast its closed loop can pull two states apart.

For the closed loop ``F(y) = A y + B γ(y) + c`` of a route law, the one-sided
Lipschitz constant of ``F`` on a segment is at most the largest log-norm
``μ₂(J) = λ_max((J + Jᵀ)/2)`` of its Jacobians along it (docs/route_laws.md §5):
:func:`cell_log_norms` computes it per cell (with the extension's Jacobians beyond
the domain's boundary), :func:`local_max` takes the largest over the cells within a
radius — what bounds ``d‖e‖/dt`` while the event-triggered state is within ε.

Examples
--------
>>> import numpy as np
>>> from abstraction.certify.route_norms import local_max
>>> from abstraction.geometry import box
>>> from abstraction.partition import build_partition
>>> part = build_partition(box([[0, 2], [0, 1]]), {}, max_cell_size=1.0)
>>> cells = np.arange(part.n_cells)
>>> values = np.where(cells == 0, 1.0, 0.0)
>>> near, far = local_max(part, cells, values, 0.0), local_max(part, cells, values, 5.0)
>>> bool(near[0] == 1.0), bool(far.min() == 1.0)
(True, True)
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import cKDTree

from abstraction.dynamics.piecewise import PiecewiseAffineLaw
from abstraction.dynamics.systems import Affine
from abstraction.partition.simplicial import Partition

__all__ = ["cell_log_norms", "local_max"]


def cell_log_norms(
    partition: Partition, flow: Affine, law: PiecewiseAffineLaw, cells: np.ndarray
) -> np.ndarray:
    """``λ_max((J + Jᵀ)/2)`` of ``J = A + B K_c`` per cell, and of the extension beyond the domain.

    Just outside a boundary facet (outward normal ``ν``) the law is ``u(Π(y))``,
    whose Jacobian is ``A + B K_c P`` with ``P = I − ννᵀ`` the derivative of the
    projection; beyond a corner of several boundary facets ``P`` projects onto their
    common direction space (``P = 0`` at a vertex).  A boundary cell's bound is the
    largest over its own piece and these.  The values are rounded up by ``1e-10`` times the
    matrices' size, above the eigenvalue solver's round-off: each is an upper bound
    in exact arithmetic.
    """
    BK = np.einsum("nm,cmk->cnk", flow.B, law.K[cells])
    J = flow.A[None] + BK
    mu = np.linalg.eigvalsh(0.5 * (J + np.transpose(J, (0, 2, 1))))[:, -1]
    normals = partition.facet_planes().normals
    n = partition.n
    for i in np.flatnonzero((partition.neighbours[cells] < 0).any(axis=1)):
        nus = normals[cells[i]][partition.neighbours[cells[i]] < 0]
        projectors = [np.zeros((n, n))]
        for r in range(1, len(nus) + 1):
            for combo in itertools.combinations(range(len(nus)), r):
                basis = nus[list(combo)].T  # the face's normals; P projects onto their complement
                q, _ = np.linalg.qr(basis)
                projectors.append(np.eye(n) - q @ q.T)
        for P in projectors:
            Jp = flow.A + BK[i] @ P
            mu[i] = max(mu[i], float(np.linalg.eigvalsh(0.5 * (Jp + Jp.T))[-1]))
    # rounded up past eigvalsh's round-off (relative to the matrix, not to the eigenvalue),
    # so that each bound holds in exact arithmetic (ltlsyn certify checks it)
    scale = np.abs(J).max(axis=(1, 2)) + np.abs(flow.A).max() + np.abs(BK).max(axis=(1, 2))
    return mu + 1e-10 * (1.0 + np.abs(mu) + scale)


def local_max(
    partition: Partition, cells: np.ndarray, values: np.ndarray, radius: float
) -> np.ndarray:
    """Per cell, the largest value over the cells (among ``cells``) within ``radius`` of it."""
    corners = partition.points[partition.simplices[cells]]
    centre = corners.mean(axis=1)
    reach = np.linalg.norm(corners - centre[:, None], axis=2).max(axis=1)
    tree = cKDTree(centre)
    close = tree.sparse_distance_matrix(
        tree, radius + 2.0 * float(reach.max()), output_type="coo_matrix"
    )
    i, j, d = close.row, close.col, close.data
    within = d <= radius + reach[i] + reach[j]
    out = np.asarray(values, dtype=float).copy()  # every cell is within reach of itself
    np.maximum.at(out, i[within], np.asarray(values, dtype=float)[j[within]])
    return out
