"""Input sets, Lipschitz bounds and the numerics shared by dynamics and laws.

:class:`InputBounds` is the polytope ``{u : H u ≤ h}`` of admissible inputs,
:class:`LipschitzBounds` the constants ``L_f^0``, ``L_f^i`` of the paper's
Assumption (A1).  :func:`central_difference_jacobian` and
:func:`sup_spectral_norm` are the numerical fallbacks used where no analytic
Jacobian or Lipschitz constant is known (the result then says it is an
estimate).  The ``checked_*`` helpers validate array arguments and raise the
package's own errors with the expected shape in the message.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from abstraction.exceptions import AbstractionError, DynamicsError, LawError

__all__ = [
    "InputBounds",
    "LipschitzBounds",
    "central_difference_jacobian",
    "box_sample_points",
    "sup_spectral_norm",
    "checked_array",
    "checked_vector",
    "checked_states",
    "checked_box",
]


ErrorType = type[AbstractionError]


def checked_array(
    value: Any, shape: tuple[int | None, ...], what: str, *, error: ErrorType = DynamicsError
) -> np.ndarray:
    """A finite, read-only float copy of ``value`` with the given shape (``None`` = any size).

    Raises ``error`` (a subclass of :class:`AbstractionError`) naming ``what``
    and the expected shape otherwise.

    Examples
    --------
    >>> checked_array([[1, 2]], (1, None), "K").tolist()
    [[1.0, 2.0]]
    """
    try:
        arr = np.array(value, dtype=float, copy=True)
    except (TypeError, ValueError) as err:
        raise error(f"{what}: {value!r} is not numeric; give an array of numbers") from err
    if arr.ndim != len(shape) or any(
        s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)
    ):
        parts = ["any" if s is None else str(s) for s in shape]
        want = "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"
        raise error(f"{what}: has shape {arr.shape}; expected {want}")
    if not np.isfinite(arr).all():
        raise error(f"{what}: holds NaN or infinity; give finite numbers")
    arr.flags.writeable = False
    return arr


def checked_vector(
    value: Any, size: int, what: str, *, error: ErrorType = DynamicsError
) -> np.ndarray:
    """``value`` as a float array of shape ``(size,)`` (no copy); ``error`` otherwise."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise error(f"{what} has shape {arr.shape}; expected ({size},)")
    return arr


def checked_states(x: Any, n: int, where: str, *, error: ErrorType = LawError) -> np.ndarray:
    """``x`` as a state ``(n,)`` or a batch ``(N, n)`` of floats (no copy); else ``error``."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim not in (1, 2) or arr.shape[-1] != n:
        raise error(f"{where}: x has shape {arr.shape}; expected ({n},) or (N, {n})")
    return arr


def checked_box(
    lo: Any, hi: Any, size: int, what: str, *, error: ErrorType = DynamicsError
) -> tuple[np.ndarray, np.ndarray]:
    """Finite corners ``lo ≤ hi`` of a box in ``size`` dimensions (scalars broadcast)."""
    try:
        lo_arr = np.broadcast_to(np.asarray(lo, dtype=float), (size,)).copy()
        hi_arr = np.broadcast_to(np.asarray(hi, dtype=float), (size,)).copy()
    except (TypeError, ValueError) as err:
        raise error(f"{what}: box corners {lo!r}, {hi!r} are not {size} numbers each") from err
    if not (np.isfinite(lo_arr).all() and np.isfinite(hi_arr).all()):
        raise error(f"{what}: box corners must be finite; got lo={lo!r}, hi={hi!r}")
    if (hi_arr < lo_arr).any():
        raise error(f"{what}: box has hi < lo (lo={lo_arr}, hi={hi_arr}); swap them")
    return lo_arr, hi_arr


# ---------------------------------------------------------------------------
# small data


@dataclass(frozen=True, kw_only=True, eq=False)
class InputBounds:
    """A polytope ``{u : H u ≤ h}`` in input space (rows normalized to unit length).

    Parameters
    ----------
    H : array_like, shape (r, m)
        Constraint normals; zero rows are rejected.
    h : array_like, shape (r,)
        Offsets.

    Examples
    --------
    >>> U = InputBounds.box([-1, -2], [1, 2])
    >>> U.m, U.contains([0.5, -2.0]), U.contains([1.5, 0.0])
    (2, True, False)
    """

    H: np.ndarray
    h: np.ndarray

    def __post_init__(self) -> None:
        H = checked_array(self.H, (None, None), "InputBounds.H")
        h = checked_array(self.h, (H.shape[0],), "InputBounds.h")
        if H.shape[0] == 0 or H.shape[1] == 0:
            raise DynamicsError(f"InputBounds.H has shape {H.shape}; give at least one row")
        norms = np.linalg.norm(H, axis=1)
        if (norms <= 1e-12).any():
            row = int(np.argmin(norms))
            raise DynamicsError(f"InputBounds.H: row {row} is zero; every row must be a normal")
        H = H / norms[:, None]
        h = h / norms
        H.flags.writeable = False
        h.flags.writeable = False
        object.__setattr__(self, "H", H)
        object.__setattr__(self, "h", h)

    @classmethod
    def box(cls, lo: Any, hi: Any, *, m: int | None = None) -> InputBounds:
        """The box ``lo ≤ u ≤ hi`` (scalars are broadcast to ``m`` inputs)."""
        lo_arr, hi_arr = np.atleast_1d(np.asarray(lo, float)), np.atleast_1d(np.asarray(hi, float))
        size = m if m is not None else max(lo_arr.size, hi_arr.size)
        lo_b, hi_b = checked_box(lo_arr, hi_arr, size, "InputBounds.box")
        eye = np.eye(size)
        return cls(H=np.vstack([eye, -eye]), h=np.concatenate([hi_b, -lo_b]))

    @classmethod
    def inner_polygon(cls, radius: float, *, sides: int = 16) -> InputBounds:
        """The regular polygon inscribed in the disk ``‖u‖₂ ≤ radius`` (a sound inner bound)."""
        if not (np.isfinite(radius) and radius > 0):
            raise DynamicsError(f"InputBounds.inner_polygon: radius {radius!r} must be > 0")
        if sides < 3:
            raise DynamicsError(f"InputBounds.inner_polygon: sides={sides}; give at least 3")
        angles = (np.arange(sides) + 0.5) * 2 * np.pi / sides
        H = np.column_stack([np.cos(angles), np.sin(angles)])
        return cls(H=H, h=np.full(sides, radius * np.cos(np.pi / sides)))

    @property
    def m(self) -> int:
        """Input dimension."""
        return int(self.H.shape[1])

    def contains(self, u: Any, *, tol: float = 1e-9) -> Any:
        """Whether ``u`` (shape (m,), or (N, m) for a batch) satisfies ``H u ≤ h + tol``."""
        arr = np.asarray(u, dtype=float)
        if arr.shape[-1:] != (self.m,) or arr.ndim > 2:
            raise DynamicsError(
                f"InputBounds.contains: u has shape {arr.shape}; "
                f"expected ({self.m},) or (N, {self.m})"
            )
        ok = (arr @ self.H.T <= self.h + tol).all(axis=-1)
        return bool(ok) if arr.ndim == 1 else ok


@dataclass(frozen=True, kw_only=True)
class LipschitzBounds:
    """Lipschitz constants ``L_f^0`` and ``L_f^i`` (Assumption (A1)) over a set.

    ``estimated`` is ``True`` when they come from sampling rather than analysis
    (then they are estimates, not proven bounds).
    """

    f0: float
    f: tuple[float, ...]
    estimated: bool = False

    def __post_init__(self) -> None:
        values = (self.f0, *self.f)
        if not all(np.isfinite(v) and v >= 0 for v in values):
            raise DynamicsError(f"LipschitzBounds: constants {values} must be finite and ≥ 0")
        object.__setattr__(self, "f0", float(self.f0))
        object.__setattr__(self, "f", tuple(float(v) for v in self.f))


# ---------------------------------------------------------------------------
# numerical helpers shared with the laws


def central_difference_jacobian(func: Callable[[np.ndarray], np.ndarray], x: Any) -> np.ndarray:
    """Jacobian of ``func`` at ``x`` by central differences, shape ``func(x).shape + (n,)``.

    The step of coordinate ``a`` is ``6e-6 · max(1, |x_a|)`` (about the cube
    root of machine epsilon, which balances truncation and rounding error).

    Examples
    --------
    >>> J = central_difference_jacobian(lambda x: np.array([x[0] * x[1]]), [2.0, 3.0])
    >>> np.round(J, 6).tolist()
    [[3.0, 2.0]]
    """
    x0 = np.asarray(x, dtype=float)
    steps = 6e-6 * np.maximum(1.0, np.abs(x0))
    columns = []
    for a in range(x0.size):
        dx = np.zeros_like(x0)
        dx[a] = steps[a]
        columns.append((np.asarray(func(x0 + dx)) - np.asarray(func(x0 - dx))) / (2 * steps[a]))
    return np.stack(columns, axis=-1)


def box_sample_points(lo: np.ndarray, hi: np.ndarray, *, budget: int = 4096) -> np.ndarray:
    """Grid points of the box ``[lo, hi]`` plus all its vertices (deterministic).

    The grid has ``k`` points per axis with ``k^n ≤ budget`` (at least 2, the
    vertices), so the total stays near ``budget``.
    """
    n = lo.size
    per_axis = max(2, int(np.floor(budget ** (1.0 / n) + 1e-9)))
    axes = [np.linspace(lo[a], hi[a], per_axis) for a in range(n)]
    grid = np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, n)
    return grid  # the grid includes the vertices: linspace keeps both ends


def sup_spectral_norm(jacobians: Callable[[np.ndarray], Any], points: np.ndarray) -> np.ndarray:
    """Max over ``points`` of the spectral norm of each matrix ``jacobians(p)`` returns.

    ``jacobians(p)`` returns a stack of shape ``(count, a, b)``; the result has
    shape ``(count,)``.  A ``(count, 1, b)`` stack gives the largest gradient
    norms of ``count`` scalar functions.

    Examples
    --------
    >>> pts = box_sample_points(np.array([0.0]), np.array([1.0]), budget=5)
    >>> sup_spectral_norm(lambda p: np.array([[[2 * p[0]]]]), pts).tolist()
    [2.0]
    """
    best: np.ndarray | None = None
    for p in points:
        mats = np.asarray(jacobians(p), dtype=float)
        norms = np.linalg.norm(mats, ord=2, axis=(1, 2))
        best = norms if best is None else np.maximum(best, norms)
    if best is None:
        raise ValueError("sup_spectral_norm: no points given")
    return best
