"""The two linear programs behind a route law (:func:`~abstraction.certify.routes.certify_route`).

The first finds the largest uniform exit rate ``τ* = max min_i s_i / h_i``; the
second, with every ``s_i ≥ exit_fraction · τ* h_i``, the law that expands least
(a Gershgorin bound of each cell's ``λ_max((J + Jᵀ)/2)``, ``J = A + B K_c``, above a
cap, and of the extension's Jacobians ``A + B K_c P`` on the domain's boundary),
then is smoothest (``|u_{v,a} − u_{w,a}| ≤ Λ ‖v − w‖`` on every mesh edge) and, if
asked, fastest.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from abstraction.certify.conditions import InputSet, SimplexGeometry
from abstraction.dynamics.systems import Affine
from abstraction.exceptions import LawError
from abstraction.partition.simplicial import Partition

__all__ = ["RouteLP"]


def _lp(
    c: np.ndarray,
    A: sp.csr_matrix,
    b: np.ndarray,
    bounds: list[Any],
    what: str,
    method: str = "highs",
) -> Any:
    res = linprog(
        c,
        A_ub=A,
        b_ub=b,
        bounds=bounds,
        method=method,
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if res.status != 0:
        raise LawError(f"certify_route: the {what} LP failed ({res.message})")
    return res


class RouteLP:
    """The two LPs of :func:`certify_route`, over named blocks of variables.

    Variables: the vertex inputs ``u`` (one row per vertex of the route and halo),
    the route cells' exit speeds ``s``, one scalar (``τ`` in the first LP, the
    smoothness bound ``Λ`` in the second), and in the second per region cell
    ``g`` (a Gershgorin bound of the symmetric part of ``J = A + B K_c``), its
    excess ``p = max(g − cap, 0)`` and the absolute values ``β`` of the symmetric
    part's off-diagonal entries.
    """

    def __init__(
        self,
        partition: Partition,
        flow: Affine,
        geometry: SimplexGeometry,
        inputs: InputSet,
        verts: np.ndarray,
        cells: list[int],
        exits: list[int],
        region: np.ndarray,
        margin: float,
    ) -> None:
        self.partition, self.flow, self.geometry, self.inputs = partition, flow, geometry, inputs
        self.verts, self.cells, self.exits, self.region = verts, cells, exits, region
        self.margin = margin
        self.index = {int(v): i for i, v in enumerate(verts)}
        self.m = flow.m
        self.n_u = len(verts) * self.m
        self.i_s = self.n_u
        self.i_scalar = self.n_u + len(cells)

    def _u(self, vertex: int) -> list[int]:
        base = self.index[int(vertex)] * self.m
        return list(range(base, base + self.m))

    def _base_rows(self, rate: float | None) -> tuple[list[Any], list[float]]:
        """HvS rows, rate rows (``s ≥ τ h`` with ``τ`` a variable, or ``s ≥ rate·h``), inputs."""
        geo, flow, simp = self.geometry, self.flow, self.partition.simplices
        out: list[Any] = []
        rhs: list[float] = []
        for pos, (cell, j) in enumerate(zip(self.cells, self.exits, strict=True)):
            V, N = geo.vertices[cell], geo.normals[cell]
            for i in range(V.shape[0]):
                u = self._u(simp[cell, i])
                q = flow.A @ V[i] + flow.c
                for f in range(V.shape[0]):
                    if f != i and f != j:  # inward: n_f·(q + B u) ≤ −σ
                        out.append((u, list(N[f] @ flow.B)))
                        rhs.append(-self.margin - float(N[f] @ q))
                if j >= 0:  # exit: s ≤ n_j·(q + B u)
                    out.append((u + [self.i_s + pos], [*(-(N[j] @ flow.B)), 1.0]))
                    rhs.append(float(N[j] @ q))
            if j >= 0:
                h = float(geo.heights[cell, j])
                if rate is None:  # s ≥ τ h
                    out.append(([self.i_s + pos, self.i_scalar], [-1.0, h]))
                    rhs.append(0.0)
                else:
                    out.append(([self.i_s + pos], [-1.0]))
                    rhs.append(-rate * h)
        H, h_res = self.inputs.H, self.inputs.h_reserved
        for v in self.verts:
            u = self._u(v)
            for r in range(len(H)):
                out.append((u, list(H[r])))
                rhs.append(float(h_res[r]))
        return out, rhs

    def _bounds(self, extra: int) -> list[tuple[float | None, float | None]]:
        speeds: list[tuple[float | None, float | None]] = [
            (self.margin, None) if j >= 0 else (0.0, 0.0) for j in self.exits
        ]
        return [(None, None)] * self.n_u + speeds + [(0.0, None)] + [(None, None)] * extra

    @staticmethod
    def _solve(
        c: np.ndarray,
        rows: list[Any],
        rhs: list[float],
        bounds: list[Any],
        what: str,
        method: str = "highs",
    ) -> Any:
        r = np.concatenate([np.full(len(cols), k) for k, (cols, _) in enumerate(rows)])
        cc = np.concatenate([np.asarray(cols) for cols, _ in rows])
        vv = np.concatenate([np.asarray(vals, dtype=float) for _, vals in rows])
        A = sp.csr_matrix((vv, (r, cc)), shape=(len(rows), len(c)))
        return _lp(c, A, np.asarray(rhs), bounds, what, method)

    def best_exit_rate(self) -> float:
        """``τ* = max min_i s_i / h_i`` (0 for a route that only stays)."""
        if not any(j >= 0 for j in self.exits):
            return 0.0
        rows, rhs = self._base_rows(None)
        c = np.zeros(self.i_scalar + 1)
        c[self.i_scalar] = -1.0
        return float(self._solve(c, rows, rhs, self._bounds(0), "exit-rate").x[self.i_scalar])

    def smoothest(
        self, rate: float, *, expansion_cap: float, weights: tuple[float, float, float, float]
    ) -> np.ndarray:
        """Vertex inputs of the second LP, shape (vertices, m)."""
        part, flow, m = self.partition, self.flow, self.m
        rows, rhs = self._base_rows(rate)
        n = part.n
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        C = len(self.region)
        i_g = self.i_scalar + 1
        i_p = i_g + C
        i_b = i_p + C
        i_t = i_b + C * len(pairs)  # per route cell: t ≥ h/s (tangents)
        i_k = i_t + len(self.cells)  # per route cell: k ≥ |K_c[a, j]| (its largest gain)
        n_var = i_k + len(self.cells)
        pts, simp = part.points, part.simplices
        edges = set()
        for cell in self.region:
            s_ = simp[cell]
            for a in range(len(s_)):
                for b in range(a + 1, len(s_)):
                    edges.add((int(min(s_[a], s_[b])), int(max(s_[a], s_[b]))))
        for v, w in sorted(edges):  # |u_v − u_w| ≤ Λ ‖v − w‖, per input
            length = float(np.linalg.norm(pts[v] - pts[w]))
            uv, uw = self._u(v), self._u(w)
            for a in range(m):
                rows.append(([uv[a], uw[a], self.i_scalar], [1.0, -1.0, -length]))
                rhs.append(0.0)
                rows.append(([uv[a], uw[a], self.i_scalar], [-1.0, 1.0, -length]))
                rhs.append(0.0)
        for ci, cell in enumerate(self.region):
            V = pts[simp[cell]]
            Minv = np.linalg.inv(np.c_[V, np.ones(len(V))])  # [K k]ᵀ = Minv @ U
            us = [self._u(v) for v in simp[cell]]

            def entry(
                i: int, j: int, sign: float = 1.0, Minv: np.ndarray = Minv, us: list[Any] = us
            ) -> tuple[list[int], list[float], float]:
                """``J_ij = A_ij + Σ B_ia Minv[j, l] u_{l,a}``: (columns, values, constant)."""
                cols, vals = [], []
                for ell in range(len(Minv)):
                    for a in range(m):
                        coef = flow.B[i, a] * Minv[j, ell]
                        if coef:
                            cols.append(us[ell][a])
                            vals.append(sign * coef)
                return cols, vals, sign * float(flow.A[i, j])

            for i in range(n):  # J_ii + Σ_j β_ij − g ≤ 0
                cols, vals, const = entry(i, i)
                for k, (a, b) in enumerate(pairs):
                    if i in (a, b):
                        cols.append(i_b + ci * len(pairs) + k)
                        vals.append(1.0)
                rows.append((cols + [i_g + ci], vals + [-1.0]))
                rhs.append(-const)
            for k, (a, b) in enumerate(pairs):  # ±(J_ab + J_ba)/2 ≤ β_ab
                c1, v1, k1 = entry(a, b, 0.5)
                c2, v2, k2 = entry(b, a, 0.5)
                for sign in (1.0, -1.0):
                    rows.append(
                        (
                            c1 + c2 + [i_b + ci * len(pairs) + k],
                            [sign * x for x in v1 + v2] + [-1.0],
                        )
                    )
                    rhs.append(-sign * (k1 + k2))
            rows.append(([i_g + ci, i_p + ci], [1.0, -1.0]))  # p ≥ g − cap
            rhs.append(expansion_cap)
            if ci < len(self.cells) and weights[3] > 0:  # ±K_c[a, j] ≤ k_c
                for a in range(m):
                    cols = [us[ell][a] for ell in range(len(Minv))]
                    for j in range(n):
                        for sign in (1.0, -1.0):
                            rows.append((cols + [i_k + ci], [*(sign * Minv[j]), -1.0]))
                            rhs.append(0.0)
        for pos, j in enumerate(self.exits):
            if j < 0 or rate <= 0:
                continue
            h = float(self.geometry.heights[self.cells[pos], j])
            for f in (1.0, 1.5, 2.0, 3.0, 5.0, 8.0):  # tangent of h/s at s0: t ≥ 2h/s0 − h s/s0²
                s0 = f * rate * h
                rows.append(([i_t + pos, self.i_s + pos], [-1.0, -h / s0**2]))
                rhs.append(-2.0 * h / s0)
        c = np.zeros(n_var)
        c[self.i_scalar] = weights[0]
        c[i_p : i_p + C] = weights[1]
        c[i_t : i_t + len(self.cells)] = weights[2]
        c[i_k : i_k + len(self.cells)] = weights[3] / max(len(self.cells), 1)
        if rate > 0:  # a small reward for speed breaks ties among equally good laws
            reward = 1e-3 / rate / max(len(self.cells), 1)
            for pos, j in enumerate(self.exits):
                if j >= 0:
                    c[self.i_s + pos] = -reward / self.geometry.heights[self.cells[pos], j]
        bounds = self._bounds(0)[:i_g] + [(None, None)] * C + [(0.0, None)] * C
        bounds += [(0.0, None)] * (C * len(pairs)) + [(0.0, None)] * (2 * len(self.cells))
        # the interior-point method (with crossover) is several times faster than the
        # simplex on this LP in 3-D and no slower in 2-D (measured on the shipped models)
        sol = self._solve(c, rows, rhs, bounds, "smoothness", method="highs-ipm")
        return np.asarray(sol.x[: self.n_u]).reshape(len(self.verts), m)
