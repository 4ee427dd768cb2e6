"""A segment's route law in the runtime, and the cells its reference passes.

:func:`route_law` builds the law of one bundle segment from its vertex inputs
(barycentric interpolation: ``u = Σ λ_i u_{v_i}``, affine on each cell, as
:class:`~abstraction.dynamics.piecewise.PiecewiseAffineLaw`);
:func:`segment_legs` is the schedule of time bounds the triggers budget (the
solver's executor uses it too).

Examples
--------
>>> import numpy as np
>>> segment_legs((4, 5, 6), (), (), np.zeros(0), np.array([1.0, 2.0, np.inf]), True, 5, 3.0)
(1, [(5, 2.0), (6, 3.0)])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlsyn.runtime.bundle import ControllerBundle, SegmentData
from ltlsyn.runtime.geometry import CellLocator

__all__ = ["RouteLaw", "route_law", "segment_legs"]


def segment_legs(
    route: tuple[int, ...],
    feeders: tuple[tuple[int, int], ...],
    feeder_entries: tuple[int, ...],
    feeder_time_bounds: np.ndarray,
    time_bounds: np.ndarray,
    stays: bool,
    start_cell: int,
    stay_time: float,
) -> tuple[int, list[tuple[int, float]]]:
    """The cells a segment's reference passes from ``start_cell``, with their time bounds.

    Returns the route index the reference joins at and ``[(cell, T_cell), …]``: a
    feeder start first leads onto the route; a staying last cell counts
    ``stay_time`` (0 for a segment that does not stay).
    """
    starts = [c for c, _ in feeders]
    if start_cell in starts:  # the reference joins the route from a feeder
        f = starts.index(start_cell)
        k = feeder_entries[f]
        head = [(start_cell, float(feeder_time_bounds[f]))]
    else:
        k = route.index(start_cell)
        head = []
    stay = stay_time if stays else 0.0
    times = np.where(np.isfinite(time_bounds[k:]), time_bounds[k:], stay)
    return k, head + list(zip(route[k:], times.tolist(), strict=True))


@dataclass
class RouteLaw:
    """A segment's route law on its region cells: ``w = K_c y + k_c`` in cell ``c``.

    Outside the region cells (the tube broke) the piece of the nearest cell is used.
    """

    cells: tuple[int, ...]
    locator: CellLocator
    K: np.ndarray
    k: np.ndarray
    log_norms: np.ndarray
    worst: float

    def value(self, y: np.ndarray) -> np.ndarray:
        """The law at the tube point ``y``."""
        c = self.locator.nearest(y)
        return self.K[c] @ y + self.k[c]

    def log_norm(self, y: np.ndarray) -> float:
        """The log-norm bound ``M`` at ``y`` (the largest when ``y`` is in no region cell)."""
        c = self.locator.find(y)
        return self.worst if c < 0 else float(self.log_norms[c])


def route_law(bundle: ControllerBundle, data: SegmentData) -> RouteLaw:
    """The route law of segment ``data`` on its region cells."""
    inputs = dict(zip(data.law_points, data.law_inputs, strict=True))
    index = bundle.cell_index()
    corners = bundle.corners(data.region)
    loc = CellLocator(corners)
    U = np.stack(
        [np.stack([inputs[v] for v in bundle.cells[index[c]].vertices]) for c in data.region]
    )
    # λ = T (y, 1), u = Σ λ_i U_i = (Tᵀ U)ᵀ (y, 1): Tᵀ U is [K | k]ᵀ
    KT = np.einsum("cji,cjm->cim", loc.T, U)
    nt = corners.shape[2]
    return RouteLaw(
        cells=data.region,
        locator=loc,
        K=np.ascontiguousarray(np.transpose(KT[:, :nt, :], (0, 2, 1))),
        k=np.ascontiguousarray(KT[:, nt, :]),
        log_norms=np.asarray(data.local_log_norms, dtype=float),
        worst=float(np.max(data.local_log_norms)),
    )
