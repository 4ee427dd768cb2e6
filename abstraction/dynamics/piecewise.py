"""Continuous piecewise-affine feedback laws on a simplicial mesh (route laws).

A :class:`PiecewiseAffineLaw` takes given inputs ``u_v`` at the vertices of a
simplicial mesh and interpolates them barycentrically inside each simplex:
``u(x) = Σ_i λ_i(x) u_{v_i}``.  Neighbouring simplices share their vertices, so
the law is continuous, affine on each cell (``u = K_c x + k_c``), and Lipschitz
with the largest per-cell constant (along any segment inside the mesh the law is
piecewise affine and continuous).

Outside the mesh the law is ``u(Π(x))`` with ``Π`` the Euclidean projection onto
the mesh's domain, a convex polytope ``{y : A y ≤ b}`` (the ε-contracted
workspace the partition covers): ``Π`` is 1-Lipschitz, so the extension is
continuous with the same Lipschitz constant.  This is the law's *extension*: the
event-triggered state is only within ε of the reference, and may lie outside the
cells the law was certified for, or outside the mesh.

The mesh is anything with ``points`` (P, n), ``simplices`` (C, n+1),
``neighbours`` (C, n+1) and ``barycentric(cell, x)`` (a
:class:`~abstraction.partition.Partition` is one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from scipy.optimize import minimize

from abstraction.dynamics.bounds import checked_array, checked_states
from abstraction.exceptions import LawError

__all__ = ["Mesh", "PiecewiseAffineLaw", "project_onto_polytope"]

_WALK_STEPS = 200


class Mesh(Protocol):
    """What a piecewise-affine law needs of its simplicial mesh."""

    @property
    def points(self) -> np.ndarray: ...  # noqa: D102

    @property
    def simplices(self) -> np.ndarray: ...  # noqa: D102

    @property
    def neighbours(self) -> np.ndarray: ...  # noqa: D102

    def barycentric(self, cell: Any, x: Any) -> np.ndarray: ...  # noqa: D102


def project_onto_polytope(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The nearest point of ``{y : A y ≤ b}`` to ``x`` (Euclidean).

    A box (rows ``±e_i``) is clipped exactly; any other polytope is projected by a
    small quadratic program (SLSQP) whose result is checked against the rows.

    Examples
    --------
    >>> A = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])
    >>> project_onto_polytope(A, np.array([1.0, 0, 1, 0]), np.array([2.0, 0.5])).tolist()
    [1.0, 0.5]
    """
    x = np.asarray(x, dtype=float)
    if (A @ x <= b).all():
        return x
    axis = np.abs(A).argmax(axis=1)
    if np.allclose(np.abs(A).max(axis=1), 1.0) and np.allclose(np.abs(A).sum(axis=1), 1.0):  # a box
        lo = np.full(x.size, -np.inf)
        hi = np.full(x.size, np.inf)
        sign = A[np.arange(len(A)), axis]
        for row, (i, s) in enumerate(zip(axis, sign, strict=True)):
            if s > 0:
                hi[i] = min(hi[i], b[row])
            else:
                lo[i] = max(lo[i], -b[row])
        return np.clip(x, lo, hi)
    res = minimize(
        lambda y: float((y - x) @ (y - x)),
        x,
        jac=lambda y: 2 * (y - x),
        constraints=[{"type": "ineq", "fun": lambda y: b - A @ y, "jac": lambda y: -A}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 200},
    )
    y = np.asarray(res.x, dtype=float)
    if not (A @ y <= b + 1e-9 * (1 + np.abs(b))).all():
        raise LawError(f"project_onto_polytope: no feasible projection of {x.tolist()}")
    return y


@dataclass(frozen=True, kw_only=True, eq=False)
class PiecewiseAffineLaw:
    """The continuous law interpolating ``vertex_inputs`` on the simplices of ``mesh``.

    Parameters
    ----------
    mesh : Mesh
        The simplicial mesh (a :class:`~abstraction.partition.Partition`).
    vertex_inputs : array_like, shape (P, m)
        The input at every mesh point.
    domain_A, domain_b : array_like
        The convex polytope ``{y : A y ≤ b}`` the mesh covers; outside it the law is
        evaluated at the projection (see the module docstring).
    name : str

    Attributes
    ----------
    lipschitz : tuple of float
        ``L_γ^i = max_c ‖K_c,i‖₂``: the exact Lipschitz constant of each input
        over the whole domain (and, through the projection, over all of ``R^n``).

    Examples
    --------
    >>> from abstraction.partition import Partition
    >>> square = Partition(points=[[0, 0], [1, 0], [0, 1], [1, 1]],
    ...                    simplices=[[0, 1, 2], [1, 3, 2]], labels=[set(), set()],
    ...                    region_names=[])
    >>> law = PiecewiseAffineLaw(mesh=square, vertex_inputs=[[0.0], [1.0], [1.0], [2.0]],
    ...                          domain_A=[[1, 0], [-1, 0], [0, 1], [0, -1]], domain_b=[1, 0, 1, 0])
    >>> law([0.5, 0.5]).tolist(), law([[0.25, 0.25], [3.0, 3.0]]).tolist(), law.lipschitz
    ([1.0], [[0.5], [2.0]], (1.4142135623730951,))
    """

    mesh: Any
    vertex_inputs: np.ndarray
    domain_A: np.ndarray
    domain_b: np.ndarray
    name: str = "piecewise-affine"
    K: np.ndarray = field(init=False, repr=False)
    k: np.ndarray = field(init=False, repr=False)
    lipschitz: tuple[float, ...] = field(init=False)
    _last: list[int] = field(init=False, repr=False)
    _bary: np.ndarray = field(init=False, repr=False)
    _domain_reach: np.ndarray = field(init=False, repr=False)
    _mesh_in_domain: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.mesh.points, dtype=float)
        simp = np.asarray(self.mesh.simplices, dtype=np.int64)
        n = pts.shape[1]
        U = checked_array(self.vertex_inputs, (pts.shape[0], None), f"{self.name}: vertex_inputs")
        A = checked_array(self.domain_A, (None, n), f"{self.name}: domain_A")
        b = checked_array(self.domain_b, (A.shape[0],), f"{self.name}: domain_b")
        for name, arr in (("vertex_inputs", U), ("domain_A", A), ("domain_b", b)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        V = pts[simp]  # (C, n+1, n)
        system = np.concatenate([V, np.ones(V.shape[:2] + (1,))], axis=2)
        solution = np.linalg.solve(system, U[simp])  # (C, n+1, m) = [K k]^T
        K = np.ascontiguousarray(np.transpose(solution[:, :n, :], (0, 2, 1)))
        k = np.ascontiguousarray(solution[:, n, :])
        K.flags.writeable = False
        k.flags.writeable = False
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "lipschitz", tuple(np.linalg.norm(K, axis=2).max(axis=0).tolist()))
        object.__setattr__(self, "_last", [0])
        # λ(y) = T_c @ (y, 1): the inverse of [V_cᵀ; 1ᵀ], one small product per test
        object.__setattr__(self, "_bary", np.linalg.inv(np.transpose(system, (0, 2, 1))))
        object.__setattr__(self, "_domain_reach", b + 1e-9 * (1 + np.abs(b)))
        # every mesh point well inside the domain's tolerance: then so is every point a
        # cell contains (up to the walk's 1e-12 in barycentric coordinates)
        inner = b + 1e-10 * (1 + np.abs(b))
        object.__setattr__(self, "_mesh_in_domain", bool(np.all(pts @ A.T <= inner)))

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.K.shape[2])

    @property
    def m(self) -> int:
        """Input dimension."""
        return int(self.K.shape[1])

    def inside(self, x: Any) -> bool:
        """Whether ``x`` lies in the domain the mesh covers (up to 1e-9 relative)."""
        y = np.asarray(x, dtype=float)
        return bool(np.all(self.domain_A @ y <= self._domain_reach))

    def _contained(self, y: np.ndarray) -> int:
        """The cell containing ``y``, walking from the last one found; ``-1`` if the walk fails."""
        neighbours = self.mesh.neighbours
        y1 = np.empty(y.size + 1)
        y1[:-1] = y
        y1[-1] = 1.0
        cell = self._last[0]
        for _ in range(_WALK_STEPS):
            lam = self._bary[cell] @ y1
            worst = int(lam.argmin())
            if lam[worst] >= -1e-12:
                self._last[0] = cell
                return cell
            nxt = int(neighbours[cell, worst])
            if nxt < 0:
                break
            cell = nxt
        return -1

    def _walk(self, y: np.ndarray) -> int:
        """The cell containing ``y`` (inside the domain), walking from the last one found."""
        cell = self._contained(y)
        if cell >= 0:
            return cell
        lam = self._bary @ np.append(y, 1.0)
        cell = int(np.argmax(lam.min(axis=1)))  # the containing cell, or the nearest one
        self._last[0] = cell
        return cell

    def cell_of(self, x: Any) -> int:
        """The cell whose affine piece the law uses at ``x`` (after projection)."""
        y = np.asarray(x, dtype=float)
        if self._mesh_in_domain:  # a point in a cell is in the domain: no test, no projection
            cell = self._contained(y)
            if cell >= 0:
                return cell
        if not self.inside(y):
            y = project_onto_polytope(self.domain_A, self.domain_b, y)
        return self._walk(y)

    def _one(self, x: np.ndarray) -> np.ndarray:
        if self._mesh_in_domain:  # the simulator's common case, answered by the walk alone
            c = self._contained(x)
            if c >= 0:
                return self.K[c] @ x + self.k[c]
        y = x if self.inside(x) else project_onto_polytope(self.domain_A, self.domain_b, x)
        c = self._walk(y)
        return self.K[c] @ y + self.k[c]

    def __call__(self, x: Any) -> np.ndarray:
        """The input at a state ``(n,)`` or at each state of a batch ``(N, n)``."""
        if isinstance(x, np.ndarray) and x.shape == (self.n,) and x.dtype == float:
            if np.isfinite(x).all():  # one state: the simulator's hot path
                return self._one(x)
        xs = checked_states(x, self.n, self.name)
        if xs.ndim == 1:
            return self._one(xs)
        return np.array([self._one(row) for row in xs]).reshape(len(xs), self.m)

    def jacobian(self, x: Any) -> np.ndarray:
        """``K_c`` of the cell used at ``x``, shape (m, n) (or (N, m, n) for a batch).

        Outside the domain this is the piece at the projection; the extension's
        derivative there is ``K_c ∂Π``, of norm at most ``‖K_c‖``.
        """
        xs = checked_states(x, self.n, f"{self.name}.jacobian")
        if xs.ndim == 1:
            return self.K[self.cell_of(xs)].copy()
        return np.stack([self.K[self.cell_of(row)] for row in xs])
