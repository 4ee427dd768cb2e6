"""Growing a route cell by cell while its vertex conditions stay feasible.

A route's Habets–van Schuppen conditions (:mod:`abstraction.certify.routes`) are
linear in the vertex inputs and, for fixed slacks, decouple per vertex: a route
has a route law exactly when every vertex's conditions — those of every route
cell at that vertex, and the input bounds — are feasible.  :class:`RouteGrowth`
adds cells one at a time and says when that stops being true (a route that wraps
more than 180° around a mesh vertex, or reverses): where a route must be split.
"""

from __future__ import annotations

import numpy as np

from abstraction.certify.conditions import InputSet, SimplexGeometry, input_set, simplex_geometry
from abstraction.certify.vertex_lp import solve_small_lps
from abstraction.dynamics.systems import Affine, Dynamics, Unicycle
from abstraction.exceptions import DimensionError, DynamicsError, LawError
from abstraction.partition.simplicial import Partition

__all__ = ["RouteGrowth", "flow_dynamics"]


def flow_dynamics(dyn: Dynamics, *, polygon_sides: int = 16) -> Affine:
    """The affine dynamics the route's cells are certified for (a unicycle's look-ahead point)."""
    if isinstance(dyn, Unicycle):
        return dyn.point_dynamics(sides=polygon_sides)
    if not isinstance(dyn, Affine):
        raise DynamicsError(
            f"route laws: cannot certify {type(dyn).__name__} dynamics; use Affine "
            "(or single_integrator) or Unicycle"
        )
    return dyn


def _flow_rows(
    geometry: SimplexGeometry, dyn: Affine, cell: int, exit_facet: int, margin: float
) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Per local vertex ``i``: rows ``a u ≤ r`` of the cell's conditions at slack ``margin``.

    Returns ``(i, a (rows, m), r (rows,))`` with the slack already moved to ``r``
    (so ``a u + t ≤ r + margin`` is the form with a free slack ``t``).
    """
    V = geometry.vertices[cell]
    N = geometry.normals[cell]
    k = V.shape[0]
    out = []
    for i in range(k):
        q = dyn.A @ V[i] + dyn.c
        rows, rhs = [], []
        for f in range(k):
            if f == i or f == exit_facet:
                continue
            rows.append(N[f] @ dyn.B)  # inward: n_f·(q + Bu) ≤ −σ
            rhs.append(-margin - N[f] @ q)
        if exit_facet >= 0:
            rows.append(-(N[exit_facet] @ dyn.B))  # exit: n_j·(q + Bu) ≥ s ≥ σ
            rhs.append(-margin + N[exit_facet] @ q)
        out.append((i, np.array(rows).reshape(-1, dyn.m), np.array(rhs)))
    return out


class RouteGrowth:
    """Grow a route cell by cell, keeping every vertex's conditions feasible.

    :meth:`try_add` adds a cell with its exit facet when each of its vertices still
    has an input meeting the conditions of every route cell at that vertex (slack
    ``margin``, inputs in the reserved input set); otherwise it leaves the route as
    it was and returns False.  The vertex problems are independent, so this is
    exact: a route that :meth:`try_add` accepted has a route law.

    Examples
    --------
    >>> from abstraction.dynamics import single_integrator
    >>> square = Partition(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
    ...                    simplices=[[0, 1, 2], [1, 3, 2]], labels=[set(), set()],
    ...                    region_names=[])
    >>> growth = RouteGrowth(square, single_integrator(2, 1.0))
    >>> growth.try_add(0, 0), growth.try_add(1, -1), growth.cells
    (True, True, (0, 1))
    >>> RouteGrowth(square, single_integrator(2, 1.0)).try_add(1, 2)  # facet 2: no neighbour
    True
    """

    def __init__(
        self,
        partition: Partition,
        dyn: Dynamics,
        *,
        margin: float = 1e-3,
        input_reserve: float = 0.1,
        polygon_sides: int = 16,
    ) -> None:
        self.partition = partition
        self.dyn = flow_dynamics(dyn, polygon_sides=polygon_sides)
        if partition.n != self.dyn.n:
            raise DimensionError(
                f"route laws: the partition is {partition.n}-D, the dynamics {self.dyn.n}-D"
            )
        self.margin = float(margin)
        self.inputs: InputSet = input_set(self.dyn.input_bounds, input_reserve, "route laws")
        self.geometry = simplex_geometry(partition)
        self._rows: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
        # per vertex, an input that met its conditions the last time they were checked
        self._witness: dict[int, np.ndarray] = {}
        self._cells: list[int] = []

    @property
    def cells(self) -> tuple[int, ...]:
        """The route so far."""
        return tuple(self._cells)

    def reset(self) -> None:
        """Start a new route."""
        self._rows.clear()
        self._cells.clear()  # (witnesses stay: each is checked against the rows it meets)

    def _witnessed(self, v: int, a: np.ndarray, r: np.ndarray, others: list[int]) -> bool:
        """Whether a known input meets vertex ``v``'s conditions with slack ``margin``.

        The candidates are ``v``'s own witness, then those of ``others`` (the cell's
        other vertices: the law is continuous, so neighbours' inputs are often
        close).  Every witness met the input bounds when it was found, so this is a
        sufficient test; the LP decides when it fails.
        """
        for w in (v, *others):
            u = self._witness.get(w)
            if u is not None and float(np.min(r - a @ u)) >= 0.0:
                self._witness[v] = u
                return True
        return False

    def _feasible(self, vertices: list[int]) -> bool:
        m, inputs = self.dyn.m, self.inputs
        blocks, solved = [], []
        for v in vertices:
            flow = self._rows[v]
            a = np.vstack([r[0] for r in flow])
            r = np.concatenate([r[1] for r in flow])
            if self._witnessed(v, a, r, [w for w in vertices if w != v]):
                continue
            solved.append(v)
            G = np.vstack(
                [
                    np.c_[a, np.ones(len(a))],
                    np.c_[inputs.H, np.zeros(len(inputs.H))],
                ]
            )
            g = np.concatenate([r + self.margin, inputs.h_reserved])
            blocks.append((G, g))
        if not blocks:
            return True
        rows = max(G.shape[0] for G, _ in blocks)
        Gs = np.zeros((len(blocks), rows, m + 1))
        gs = np.ones((len(blocks), rows))
        for b, (G, g) in enumerate(blocks):
            Gs[b, : len(G)] = G
            gs[b, : len(g)] = g
        sol = solve_small_lps(Gs, gs, np.r_[np.zeros(m), 1.0])
        ok = bool(np.all(sol.feasible & (sol.value >= self.margin * (1 - 1e-6))))
        if ok:
            for v, z in zip(solved, sol.z, strict=True):
                if z[m] >= self.margin:  # meets the rows exactly as _still_met asks
                    self._witness[v] = z[:m].copy()
        return ok

    def try_add(self, cell: int, exit_facet: int) -> bool:
        """Add ``cell`` leaving through local facet ``exit_facet`` (``-1``: stay).

        Returns False, leaving the route unchanged, when that makes a vertex's
        conditions infeasible.
        """
        if cell in self._cells:
            raise LawError(f"RouteGrowth: cell {cell} is already on the route; routes are simple")
        simplex = self.partition.simplices[cell]
        added = []
        for i, a, r in _flow_rows(self.geometry, self.dyn, cell, exit_facet, self.margin):
            v = int(simplex[i])
            self._rows.setdefault(v, []).append((a, r))
            added.append(v)
        if self._feasible(added):
            self._cells.append(cell)
            return True
        for v in added:
            self._rows[v].pop()
            if not self._rows[v]:
                del self._rows[v]
        return False
