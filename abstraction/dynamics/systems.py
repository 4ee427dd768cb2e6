"""Input-affine dynamics ``ẋ = f0(t, x) + Σ_i f_i(t, x) u_i`` (the paper's eq. (1)).

Every dynamics object is a small frozen dataclass following the
:class:`Dynamics` protocol, which the feedback laws, the FTS construction and
the event triggers rely on:

``n``, ``m``
    state and input dimension;
``f0(t, x) -> (n,)``, ``f(t, x) -> (n, m)``
    the drift and the input fields (column ``i`` of ``f`` is ``f_i``);
``rhs(t, x, u) -> (n,)``
    the right-hand side ``f0 + f @ u``;
``jacobian_f0(t, x) -> (n, n)``, ``jacobian_f(t, x) -> (m, n, n)``
    ``∂f0/∂x`` and ``[i] = ∂f_i/∂x``;
``lipschitz(lo, hi) -> LipschitzBounds``
    the constants ``L_f^0``, ``L_f^i`` of Assumption (A1) over the box
    ``[lo, hi]``;
``time_invariant``, ``input_bounds``, ``name``.

The catalogue: :class:`InputAffine` (general, from Python callables),
:class:`Affine` (``ẋ = Ax + Bu + c``), :func:`single_integrator`,
:class:`Unicycle` and :func:`paper_example1` (the paper's Example 1).

Lipschitz constants are taken in the Euclidean norm: ``L`` bounds
``‖g(x) − g(y)‖₂ / ‖x − y‖₂`` over the box, and for a C¹ map on a convex set
that is the supremum of the spectral norm of its Jacobian (mean-value
inequality).  The catalogue gives it exactly; for a general
:class:`InputAffine` system it is estimated by maximizing the Jacobian's
spectral norm on a grid plus the box's vertices, and the result says so
(``estimated=True``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from abstraction.dynamics.bounds import (
    InputBounds,
    LipschitzBounds,
    box_sample_points,
    central_difference_jacobian,
    checked_array,
    checked_box,
    checked_vector,
    sup_spectral_norm,
)
from abstraction.exceptions import DynamicsError

__all__ = [
    "Dynamics",
    "InputAffine",
    "Affine",
    "Unicycle",
    "single_integrator",
    "paper_example1",
]


@runtime_checkable
class Dynamics(Protocol):
    """What every dynamics object provides (see the module docstring)."""

    @property
    def name(self) -> str: ...  # noqa: D102

    @property
    def n(self) -> int: ...  # noqa: D102

    @property
    def m(self) -> int: ...  # noqa: D102

    @property
    def time_invariant(self) -> bool: ...  # noqa: D102

    @property
    def input_bounds(self) -> InputBounds | None: ...  # noqa: D102

    def f0(self, t: float, x: Any) -> np.ndarray: ...  # noqa: D102

    def f(self, t: float, x: Any) -> np.ndarray: ...  # noqa: D102

    def rhs(self, t: float, x: Any, u: Any) -> np.ndarray: ...  # noqa: D102

    def jacobian_f0(self, t: float, x: Any) -> np.ndarray: ...  # noqa: D102

    def jacobian_f(self, t: float, x: Any) -> np.ndarray: ...  # noqa: D102

    def lipschitz(self, lo: Any, hi: Any) -> LipschitzBounds: ...  # noqa: D102


# ---------------------------------------------------------------------------
# the catalogue


@dataclass(frozen=True, kw_only=True, eq=False)
class InputAffine:
    """A general input-affine system given by callables.

    Parameters
    ----------
    n, m : int
        State and input dimension.
    drift : callable ``(t, x) -> (n,)``
        The drift ``f0``.
    input_field : callable ``(t, x) -> (n, m)``
        The input fields as columns (``(n,)`` is accepted when ``m == 1``).
    drift_jacobian : callable ``(t, x) -> (n, n)``, optional
        ``∂f0/∂x``; central differences (:func:`central_difference_jacobian`)
        when omitted.
    input_jacobian : callable ``(t, x) -> (m, n, n)``, optional
        ``[i] = ∂f_i/∂x``; central differences when omitted.
    time_invariant : bool
        Whether ``drift`` and ``input_field`` ignore ``t``.
    input_bounds : InputBounds, optional
    lipschitz_bound : callable ``(lo, hi) -> LipschitzBounds``, optional
        Known (analytic) Lipschitz constants over a box; when omitted,
        :meth:`lipschitz` estimates them on a grid (``estimated=True``).
    name : str

    Examples
    --------
    >>> dyn = InputAffine(n=1, m=1, drift=lambda t, x: -x, input_field=lambda t, x: [1.0])
    >>> dyn.rhs(0.0, [2.0], [0.5]).tolist()
    [-1.5]
    >>> round(float(dyn.jacobian_f0(0.0, [2.0])[0, 0]), 6)
    -1.0
    """

    n: int
    m: int
    drift: Callable[[float, np.ndarray], Any]
    input_field: Callable[[float, np.ndarray], Any]
    drift_jacobian: Callable[[float, np.ndarray], Any] | None = None
    input_jacobian: Callable[[float, np.ndarray], Any] | None = None
    time_invariant: bool = True
    input_bounds: InputBounds | None = None
    lipschitz_bound: Callable[[np.ndarray, np.ndarray], LipschitzBounds] | None = None
    name: str = "input-affine"

    def __post_init__(self) -> None:
        for what in ("n", "m"):
            value = getattr(self, what)
            if not isinstance(value, int | np.integer) or value < 1:
                raise DynamicsError(f"InputAffine {self.name!r}: {what}={value!r}; give an int ≥ 1")
            object.__setattr__(self, what, int(value))
        for what in ("drift", "input_field"):
            if not callable(getattr(self, what)):
                raise DynamicsError(f"InputAffine {self.name!r}: {what} must be callable (t, x)")
        if self.input_bounds is not None and self.input_bounds.m != self.m:
            raise DynamicsError(
                f"InputAffine {self.name!r}: input_bounds are for {self.input_bounds.m} inputs, "
                f"the system has m={self.m}"
            )

    def _checked(self, value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float)
        if what == "input_field" and self.m == 1 and arr.shape == (self.n,):
            arr = arr.reshape(self.n, 1)
        if arr.shape != shape:
            raise DynamicsError(
                f"InputAffine {self.name!r}: {what}(t, x) returned shape {arr.shape}; "
                f"expected {shape}"
            )
        if not np.isfinite(arr).all():
            raise DynamicsError(
                f"InputAffine {self.name!r}: {what}(t, x) is not finite at this state"
            )
        return arr

    def f0(self, t: float, x: Any) -> np.ndarray:
        """Drift ``f0(t, x)``, shape (n,)."""
        xs = checked_vector(x, self.n, f"InputAffine {self.name!r}.f0: state x")
        return self._checked(self.drift(t, xs), (self.n,), "drift")

    def f(self, t: float, x: Any) -> np.ndarray:
        """Input fields ``[f_1 … f_m](t, x)``, shape (n, m)."""
        xs = checked_vector(x, self.n, f"InputAffine {self.name!r}.f: state x")
        return self._checked(self.input_field(t, xs), (self.n, self.m), "input_field")

    def rhs(self, t: float, x: Any, u: Any) -> np.ndarray:
        """``f0(t, x) + f(t, x) @ u``."""
        us = checked_vector(u, self.m, f"InputAffine {self.name!r}.rhs: input u")
        return self.f0(t, x) + self.f(t, x) @ us

    def jacobian_f0(self, t: float, x: Any) -> np.ndarray:
        """``∂f0/∂x`` at ``(t, x)``: analytic if given, else central differences."""
        xs = checked_vector(x, self.n, f"InputAffine {self.name!r}.jacobian_f0: state x")
        if self.drift_jacobian is not None:
            return self._checked(self.drift_jacobian(t, xs), (self.n, self.n), "drift_jacobian")
        return central_difference_jacobian(lambda y: self.f0(t, y), xs)

    def jacobian_f(self, t: float, x: Any) -> np.ndarray:
        """``[i] = ∂f_i/∂x`` at ``(t, x)``, shape (m, n, n): analytic if given, else numerical."""
        xs = checked_vector(x, self.n, f"InputAffine {self.name!r}.jacobian_f: state x")
        if self.input_jacobian is not None:
            shape = (self.m, self.n, self.n)
            return self._checked(self.input_jacobian(t, xs), shape, "input_jacobian")
        # d f[a, i] / d x_b  ->  [i, a, b]
        return np.transpose(central_difference_jacobian(lambda y: self.f(t, y), xs), (1, 0, 2))

    def lipschitz(
        self, lo: Any, hi: Any, *, t_range: tuple[float, float] = (0.0, 0.0)
    ) -> LipschitzBounds:
        """Lipschitz constants of ``f0`` and each ``f_i`` in ``x`` over the box ``[lo, hi]``.

        Uses ``lipschitz_bound`` when given (exact); otherwise maximizes the
        spectral norm of the Jacobians on :func:`box_sample_points` (and, for a
        time-varying system, at 5 times in ``t_range``) and returns an
        estimate (``estimated=True``).
        """
        lo_arr, hi_arr = checked_box(lo, hi, self.n, f"InputAffine {self.name!r}.lipschitz")
        if self.lipschitz_bound is not None:
            return self.lipschitz_bound(lo_arr, hi_arr)
        times = [t_range[0]] if self.time_invariant else np.linspace(*t_range, 5).tolist()
        points = box_sample_points(lo_arr, hi_arr, budget=1024 if self.n <= 3 else 256)
        best = np.zeros(1 + self.m)
        for t in times:

            def stacked(p: np.ndarray, t: float = t) -> np.ndarray:
                return np.concatenate([self.jacobian_f0(t, p)[None], self.jacobian_f(t, p)])

            best = np.maximum(best, sup_spectral_norm(stacked, points))
        return LipschitzBounds(f0=best[0], f=tuple(best[1:]), estimated=True)


@dataclass(frozen=True, kw_only=True, eq=False)
class Affine:
    """Affine dynamics ``ẋ = A x + B u + c`` with optional polytopic input bounds.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m) (``(n,)`` means m = 1)
    c : array_like, shape (n,), optional
        Constant drift (zero when omitted).
    input_bounds : InputBounds, optional
        A box (:meth:`InputBounds.box`) or any polytope.
    name : str

    Examples
    --------
    >>> dyn = Affine(A=[[0, 1], [0, 0]], B=[[0], [1]], input_bounds=InputBounds.box(-1, 1))
    >>> dyn.n, dyn.m, dyn.rhs(0.0, [1.0, 2.0], [0.5]).tolist()
    (2, 1, [2.0, 0.5])
    >>> dyn.lipschitz([0, 0], [1, 1]).f0
    1.0
    """

    A: np.ndarray
    B: np.ndarray
    c: np.ndarray | None = None
    input_bounds: InputBounds | None = None
    name: str = "affine"
    time_invariant: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        A = checked_array(self.A, (None, None), f"Affine {self.name!r}: A")
        n = A.shape[0]
        if A.shape != (n, n) or n == 0:
            raise DynamicsError(f"Affine {self.name!r}: A has shape {A.shape}; expected (n, n)")
        b_shape = (n,) if np.ndim(self.B) == 1 else (n, None)
        B = checked_array(self.B, b_shape, f"Affine {self.name!r}: B")
        B = B.reshape(n, -1)
        if B.shape[1] == 0:
            raise DynamicsError(f"Affine {self.name!r}: B has no columns; give at least one input")
        c_value = np.zeros(n) if self.c is None else self.c
        c = checked_array(c_value, (n,), f"Affine {self.name!r}: c")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "c", c)
        if self.input_bounds is not None and self.input_bounds.m != B.shape[1]:
            raise DynamicsError(
                f"Affine {self.name!r}: input_bounds are for {self.input_bounds.m} inputs, "
                f"B has {B.shape[1]} columns"
            )

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        """Input dimension."""
        return int(self.B.shape[1])

    @property
    def is_single_integrator(self) -> bool:
        """``A = 0``, ``B = I``, ``c = 0`` (then closed-form laws apply)."""
        return (
            self.n == self.m
            and not self.A.any()
            and not np.any(self.c)
            and bool(np.array_equal(self.B, np.eye(self.n)))
        )

    def f0(self, t: float, x: Any) -> np.ndarray:
        """Drift ``A x + c``."""
        return self.A @ checked_vector(x, self.n, f"Affine {self.name!r}.f0: state x") + self.c

    def f(self, t: float, x: Any) -> np.ndarray:
        """Input fields: ``B`` (a copy)."""
        checked_vector(x, self.n, f"Affine {self.name!r}.f: state x")
        return self.B.copy()

    def rhs(self, t: float, x: Any, u: Any) -> np.ndarray:
        """``A x + B u + c``."""
        us = checked_vector(u, self.m, f"Affine {self.name!r}.rhs: input u")
        return self.f0(t, x) + self.B @ us

    def jacobian_f0(self, t: float, x: Any) -> np.ndarray:
        """``A`` (exact)."""
        checked_vector(x, self.n, f"Affine {self.name!r}.jacobian_f0: state x")
        return self.A.copy()

    def jacobian_f(self, t: float, x: Any) -> np.ndarray:
        """Zeros of shape (m, n, n): the input fields are constant."""
        checked_vector(x, self.n, f"Affine {self.name!r}.jacobian_f: state x")
        return np.zeros((self.m, self.n, self.n))

    def lipschitz(self, lo: Any, hi: Any) -> LipschitzBounds:
        """Exact constants: ``L_f^0 = ‖A‖₂``, ``L_f^i = 0``."""
        checked_box(lo, hi, self.n, f"Affine {self.name!r}.lipschitz")
        return LipschitzBounds(f0=float(np.linalg.norm(self.A, 2)), f=(0.0,) * self.m)


def single_integrator(n: int, u_max: Any, *, name: str = "single-integrator") -> Affine:
    """The single integrator ``ẋ = u`` in ``n`` dimensions with ``|u_i| ≤ u_max_i``.

    Examples
    --------
    >>> dyn = single_integrator(2, 1.0)
    >>> dyn.is_single_integrator, dyn.input_bounds.contains([1.0, -1.0])
    (True, True)
    """
    if not isinstance(n, int | np.integer) or n < 1:
        raise DynamicsError(f"single_integrator: n={n!r}; give an int ≥ 1")
    bound = np.broadcast_to(np.asarray(u_max, dtype=float), (int(n),))
    if not (np.isfinite(bound).all() and (bound > 0).all()):
        raise DynamicsError(f"single_integrator: u_max={u_max!r} must be finite and > 0")
    return Affine(
        A=np.zeros((n, n)), B=np.eye(n), input_bounds=InputBounds.box(-bound, bound), name=name
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class Unicycle:
    """The unicycle ``(ẋ, ẏ, θ̇) = (v cos θ, v sin θ, ω)`` (the paper's Example 2).

    State ``(x, y, θ)``, input ``(v, ω)`` with ``|v| ≤ v_max``,
    ``|ω| ≤ omega_max``.  ``lookahead`` is the offset ``l > 0`` of the
    look-ahead point ``p = (x + l cos θ, y + l sin θ)``, which obeys the single
    integrator ``ṗ = R(θ) diag(1, l) (v, ω)``; the FTS is built for ``p``
    (:meth:`point_dynamics`).

    Examples
    --------
    >>> uni = Unicycle(lookahead=0.5, v_max=1.0, omega_max=1.0)
    >>> uni.rhs(0.0, [0.0, 0.0, 0.0], [1.0, 0.5]).tolist()
    [1.0, 0.0, 0.5]
    >>> uni.point_speed_bound
    0.5
    """

    lookahead: float
    v_max: float
    omega_max: float
    name: str = "unicycle"
    n: int = field(default=3, init=False)
    m: int = field(default=2, init=False)
    time_invariant: bool = field(default=True, init=False)

    def __post_init__(self) -> None:
        for what in ("lookahead", "v_max", "omega_max"):
            value = getattr(self, what)
            numeric = isinstance(value, int | float | np.number)
            if not (numeric and np.isfinite(value) and value > 0):
                raise DynamicsError(f"Unicycle: {what}={value!r}; give a finite number > 0")
            object.__setattr__(self, what, float(value))

    @property
    def input_bounds(self) -> InputBounds:
        """The box ``|v| ≤ v_max``, ``|ω| ≤ omega_max``."""
        bound = np.array([self.v_max, self.omega_max])
        return InputBounds.box(-bound, bound)

    @property
    def point_speed_bound(self) -> float:
        """``min(v_max, l · omega_max)``: any ``‖ṗ‖ ≤`` this is realizable within the bounds."""
        return min(self.v_max, self.lookahead * self.omega_max)

    def point_dynamics(self, *, sides: int = 16) -> Affine:
        """The look-ahead point as a planar single integrator.

        Its input set is the polygon inscribed in the disk of radius
        :attr:`point_speed_bound`, so every point velocity it allows maps to
        ``(v, ω)`` within the unicycle's bounds.
        """
        return Affine(
            A=np.zeros((2, 2)),
            B=np.eye(2),
            input_bounds=InputBounds.inner_polygon(self.point_speed_bound, sides=sides),
            name=f"{self.name}-lookahead-point",
        )

    def lookahead_point(self, x: Any) -> np.ndarray:
        """``p = (x + l cos θ, y + l sin θ)`` for a state (3,) or a batch (N, 3)."""
        arr = np.asarray(x, dtype=float)
        if arr.shape[-1:] != (3,) or arr.ndim > 2:
            raise DynamicsError(f"Unicycle.lookahead_point: x has shape {arr.shape}; expected (3,)")
        theta = arr[..., 2]
        offset = self.lookahead * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        return arr[..., :2] + offset

    def f0(self, t: float, x: Any) -> np.ndarray:
        """Zero drift."""
        checked_vector(x, 3, "Unicycle.f0: state x")
        return np.zeros(3)

    def f(self, t: float, x: Any) -> np.ndarray:
        """``[[cos θ, 0], [sin θ, 0], [0, 1]]``."""
        theta = checked_vector(x, 3, "Unicycle.f: state x")[2]
        return np.array([[np.cos(theta), 0.0], [np.sin(theta), 0.0], [0.0, 1.0]])

    def rhs(self, t: float, x: Any, u: Any) -> np.ndarray:
        """``(v cos θ, v sin θ, ω)``."""
        return self.f(t, x) @ checked_vector(u, 2, "Unicycle.rhs: input u")

    def jacobian_f0(self, t: float, x: Any) -> np.ndarray:
        """Zeros (3, 3)."""
        checked_vector(x, 3, "Unicycle.jacobian_f0: state x")
        return np.zeros((3, 3))

    def jacobian_f(self, t: float, x: Any) -> np.ndarray:
        """``∂f_v/∂θ = (−sin θ, cos θ, 0)``; ``f_ω`` is constant."""
        theta = checked_vector(x, 3, "Unicycle.jacobian_f: state x")[2]
        jac = np.zeros((2, 3, 3))
        jac[0, 0, 2] = -np.sin(theta)
        jac[0, 1, 2] = np.cos(theta)
        return jac

    def lipschitz(self, lo: Any, hi: Any) -> LipschitzBounds:
        """Exact: ``L_f^0 = 0``, ``L_f^v = 1`` (unless θ is fixed: 0), ``L_f^ω = 0``."""
        lo_arr, hi_arr = checked_box(lo, hi, 3, "Unicycle.lipschitz")
        return LipschitzBounds(f0=0.0, f=(1.0 if hi_arr[2] > lo_arr[2] else 0.0, 0.0))


def _example1_drift(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([-np.sin(x[0]), -x[1]])


def _example1_field(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([[-x[1]], [x[0]]])


def _example1_drift_jacobian(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([[-np.cos(x[0]), 0.0], [0.0, -1.0]])


def _example1_field_jacobian(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([[[0.0, -1.0], [1.0, 0.0]]])


def _example1_lipschitz(lo: np.ndarray, hi: np.ndarray) -> LipschitzBounds:
    # ‖diag(−cos x1, −1)‖₂ = max(|cos x1|, 1) = 1 everywhere; ‖[[0, −1], [1, 0]]‖₂ = 1.
    return LipschitzBounds(f0=1.0, f=(1.0,))


def paper_example1(*, input_bounds: InputBounds | None = None) -> InputAffine:
    """The paper's Example 1: ``ẋ1 = −sin x1 − x2 u``, ``ẋ2 = −x2 + x1 u``.

    Jacobians and Lipschitz constants are analytic: ``L_f^0 = L_f^1 = 1`` on
    every box (the paper's "values 1").

    Examples
    --------
    >>> dyn = paper_example1()
    >>> dyn.rhs(0.0, [0.0, 1.0], [-1.0]).tolist()
    [1.0, -1.0]
    >>> dyn.lipschitz([-1, -1], [1, 1])
    LipschitzBounds(f0=1.0, f=(1.0,), estimated=False)
    """
    return InputAffine(
        n=2,
        m=1,
        drift=_example1_drift,
        input_field=_example1_field,
        drift_jacobian=_example1_drift_jacobian,
        input_jacobian=_example1_field_jacobian,
        input_bounds=input_bounds,
        lipschitz_bound=_example1_lipschitz,
        name="paper-example-1",
    )
