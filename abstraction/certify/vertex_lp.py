"""Many tiny linear programs at once: the vertex LPs of the Habets–van Schuppen conditions.

The vertex conditions of a transition decouple per vertex (see
:mod:`abstraction.certify.transitions`): each vertex's input is the solution of an LP
in ``d = m + 1`` variables (the ``m`` inputs and one slack) with a dozen
constraints.  A transition system of 10,000 cells needs over 100,000 of them,
and one ``scipy.optimize.linprog`` call costs a few milliseconds of overhead
(far more than the arithmetic), so they are solved in batch:

``"enumeration"`` (the default for small ``d``)
    vertex enumeration, vectorized over all LPs: for every ``d``-subset of the
    ``r`` constraint rows, solve the ``d × d`` system (closed-form Cramer's
    rule for ``d ≤ 3``, batched LU otherwise), keep the feasible basic
    solutions, take the best.  For a bounded, pointed LP the optimum is a
    basic feasible solution, so this is exact; it costs ``C(r, d)`` tiny
    solves per LP, which for the HvS rows (``r ≈ 7–11``, ``d = 3``) is far
    cheaper than per-call LP overhead.  Among optimal basic solutions it picks
    the one nearest a given point (a deterministic tie-break).
``"highs"``
    one sparse block-diagonal LP for the whole batch with SciPy's HiGHS
    (used when ``C(r, d)`` is large, i.e. many inputs).  No tie-break.

``python -m benchmarks.abstraction`` measures both against one ``linprog`` call
per transition.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize
import scipy.sparse

from abstraction.exceptions import LawError

__all__ = ["SmallLPSolution", "solve_small_lps", "enumeration_cost"]

_FEASIBILITY_TOL = 1e-9
_SINGULAR_TOL = 1e-10
_MAX_ENUMERATION_SUBSETS = 5000
# Beyond d = 3 the subsets are solved by batched LU instead of Cramer's rule, and
# C(r, d) grows fast: for the 3-D single integrator (d = 4, r ≈ 12, 495 subsets)
# one HiGHS block LP is 7× faster than enumeration (measured on the 19,000-cell
# model models/single_integrator_3d.toml: 4.6 s against 34 s).
_MAX_ENUMERATION_SUBSETS_LU = 100
_CHUNK_SOLVES = 400_000  # subset solves per chunk (bounds memory to a few tens of MB)


@dataclass(frozen=True, kw_only=True)
class SmallLPSolution:
    """Solutions of a batch of LPs ``max c·z s.t. G z ≤ g``.

    Attributes
    ----------
    z : ndarray, shape (L, d)
        Optimal points (NaN where infeasible).
    value : ndarray, shape (L,)
        Optimal values ``c·z`` (``-inf`` where infeasible).
    feasible : ndarray of bool, shape (L,)
    method : str
        ``"enumeration"`` or ``"highs"``.
    """

    z: np.ndarray
    value: np.ndarray
    feasible: np.ndarray
    method: str


def enumeration_cost(rows: int, dim: int) -> int:
    """Number of basis candidates vertex enumeration tries per LP: ``C(rows, dim)``."""
    return math.comb(rows, dim)


def _normalized(G: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale rows to unit norm; zero rows become the always-true padding ``0 ≤ 1``."""
    norms = np.linalg.norm(G, axis=2)
    zero = norms <= 1e-300
    safe = np.where(zero, 1.0, norms)
    Gn = G / safe[..., None]
    gn = np.where(zero, np.maximum(g, 0.0) + 1.0, g / safe)
    return Gn, gn


def _cross(
    a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _solve_bases(
    rows: list[tuple[np.ndarray, ...]], rhs: list[np.ndarray]
) -> tuple[list[np.ndarray], np.ndarray]:
    """Solve the stacked ``d × d`` systems with rows ``rows[i]`` (components) and ``rhs[i]``.

    Components are arrays of a common shape; returns the solution components
    and the mask of nonsingular systems (singular ones get zeros).
    """
    d = len(rows)
    if d == 1:
        det = rows[0][0]
        ok = np.abs(det) > _SINGULAR_TOL
        return [np.where(ok, rhs[0] / np.where(ok, det, 1.0), 0.0)], ok
    if d == 2:
        (a, b), (c, e) = rows
        det = a * e - b * c
        ok = np.abs(det) > _SINGULAR_TOL
        safe = np.where(ok, det, 1.0)
        return [(rhs[0] * e - rhs[1] * b) / safe, (rhs[1] * a - rhs[0] * c) / safe], ok
    if d == 3:
        c1, c2, c3 = _cross(rows[1], rows[2]), _cross(rows[2], rows[0]), _cross(rows[0], rows[1])
        det = rows[0][0] * c1[0] + rows[0][1] * c1[1] + rows[0][2] * c1[2]
        ok = np.abs(det) > _SINGULAR_TOL
        inv = 1.0 / np.where(ok, det, 1.0)
        return [(rhs[0] * c1[a] + rhs[1] * c2[a] + rhs[2] * c3[a]) * inv for a in range(3)], ok
    A = np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)
    det = np.linalg.det(A)
    ok = np.abs(det) > _SINGULAR_TOL
    A_safe = np.where(ok[..., None, None], A, np.eye(d))
    z = np.linalg.solve(A_safe, np.stack(rhs, axis=-1)[..., None])[..., 0]
    return [z[..., a] for a in range(d)], ok


def _enumerate(
    G: np.ndarray, g: np.ndarray, c: np.ndarray, near: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    L, r, d = G.shape
    Gn, gn = _normalized(G, g)
    combos = np.array(list(itertools.combinations(range(r), d)), dtype=np.int64)
    z_best = np.full((L, d), np.nan)
    v_best = np.full(L, -np.inf)
    step = max(1, _CHUNK_SOLVES // max(1, len(combos)))
    for start in range(0, L, step):
        sl = slice(start, min(L, start + step))
        # component-major layout: comp[a][row, lp], rhs[row, lp]; bases are (S, l) arrays
        comp = [np.ascontiguousarray(Gn[sl, :, a].T) for a in range(d)]
        rhs = np.ascontiguousarray(gn[sl].T)
        rows = [tuple(comp[a][combos[:, i]] for a in range(d)) for i in range(d)]
        z, ok = _solve_bases(rows, [rhs[combos[:, i]] for i in range(d)])
        feasible = ok
        for row in range(r):
            lhs = z[0] * comp[0][row]
            for a in range(1, d):
                lhs += z[a] * comp[a][row]
            feasible &= lhs <= rhs[row] + _FEASIBILITY_TOL * (1.0 + np.abs(rhs[row]))
        objective = z[0] * c[0]
        for a in range(1, d):
            objective += z[a] * c[a]
        value = np.where(feasible, objective, -np.inf)  # (S, l)
        best = value.max(axis=0)
        scale = 1.0 + np.abs(np.where(np.isfinite(best), best, 0.0))
        optimal = feasible & (value >= best - 1e-9 * scale)
        distance = sum(weights[a] * (z[a] - near[sl, a]) ** 2 for a in range(d))
        pick = np.argmin(np.where(optimal, distance, np.inf), axis=0)
        cols = np.arange(pick.size)
        found = np.isfinite(best)
        chosen = np.stack([z[a][pick, cols] for a in range(d)], axis=-1)
        z_best[sl] = np.where(found[:, None], chosen, np.nan)
        v_best[sl] = best
    return z_best, v_best


def _highs(G: np.ndarray, g: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    L, r, d = G.shape
    rows = np.repeat(np.arange(L * r), d)
    cols = (np.arange(L)[:, None, None] * d + np.arange(d)[None, None, :]).repeat(r, axis=1)
    A_ub = scipy.sparse.csr_matrix((G.reshape(-1), (rows, cols.reshape(-1))), (L * r, L * d))
    result = scipy.optimize.linprog(
        -np.tile(c, L), A_ub=A_ub, b_ub=g.reshape(-1), bounds=(None, None), method="highs"
    )
    if result.status == 0:
        z = result.x.reshape(L, d)
        return z, z @ c
    # Some block is infeasible (or numerically troublesome): solve the blocks one by one.
    z = np.full((L, d), np.nan)
    value = np.full(L, -np.inf)
    for ell in range(L):
        single = scipy.optimize.linprog(
            -c, A_ub=G[ell], b_ub=g[ell], bounds=(None, None), method="highs"
        )
        if single.status == 0:
            z[ell] = single.x
            value[ell] = float(single.x @ c)
    return z, value


def solve_small_lps(
    G: Any,
    g: Any,
    c: Any,
    *,
    near: Any = None,
    weights: Any = None,
    method: str = "auto",
) -> SmallLPSolution:
    """Solve ``max c·z s.t. G[l] z ≤ g[l]`` for every ``l`` (all LPs share ``c`` and shapes).

    Every LP must be bounded and its feasible set pointed (no line in it),
    e.g. because some rows bound ``z`` in every direction the objective
    rewards; then an optimum is a basic feasible solution.  All-zero rows are
    padding and ignored.

    Parameters
    ----------
    G : array_like, shape (L, r, d)
    g : array_like, shape (L, r)
    c : array_like, shape (d,)
    near : array_like, shape (L, d), optional
        Tie-break (enumeration only): among optimal basic solutions pick the
        one minimizing ``Σ_a weights[a] (z_a − near[l, a])²``; default the origin.
    weights : array_like, shape (d,), optional
        Default all ones.
    method : {"auto", "enumeration", "highs"}
        ``"auto"`` enumerates when ``C(r, d) ≤ 5000`` for ``d ≤ 3`` (Cramer's rule)
        and when ``C(r, d) ≤ 100`` beyond (batched LU), else uses HiGHS.

    Returns
    -------
    SmallLPSolution

    Examples
    --------
    >>> # max z0 + z1 s.t. z0 ≤ 1, z1 ≤ 2, -z0 ≤ 0, -z1 ≤ 0
    >>> G = np.array([[[1, 0], [0, 1], [-1, 0], [0, -1]]], dtype=float)
    >>> sol = solve_small_lps(G, [[1, 2, 0, 0]], [1, 1])
    >>> sol.z.tolist(), sol.value.tolist(), sol.method
    ([[1.0, 2.0]], [3.0], 'enumeration')
    """
    G_arr = np.asarray(G, dtype=float)
    if G_arr.ndim != 3:
        raise LawError(f"solve_small_lps: G has shape {G_arr.shape}; expected (L, r, d)")
    L, r, d = G_arr.shape
    g_arr = np.asarray(g, dtype=float).reshape(L, r)
    c_arr = np.asarray(c, dtype=float).reshape(d)
    if method == "auto":
        limit = _MAX_ENUMERATION_SUBSETS if d <= 3 else _MAX_ENUMERATION_SUBSETS_LU
        method = "enumeration" if enumeration_cost(r, d) <= limit else "highs"
    if L == 0:
        z, value = np.zeros((0, d)), np.zeros(0)
    elif method == "enumeration":
        near_arr = np.zeros((L, d)) if near is None else np.asarray(near, float).reshape(L, d)
        w = np.ones(d) if weights is None else np.asarray(weights, float).reshape(d)
        z, value = _enumerate(G_arr, g_arr, c_arr, near_arr, w)
    elif method == "highs":
        z, value = _highs(G_arr, g_arr, c_arr)
    else:
        raise LawError(f"solve_small_lps: method={method!r}; use 'auto', 'enumeration' or 'highs'")
    return SmallLPSolution(z=z, value=value, feasible=np.isfinite(value), method=method)
