"""Local feedback laws ``u = γ(x)``.

Every law follows the :class:`Law` protocol, which the FTS construction and
the event triggers (the paper's Section 4: ``γ_i`` with Lipschitz constants
``L_γ^i``, Assumption (A1)) rely on:

``law(x)``
    vectorized: ``x`` of shape ``(n,)`` gives ``(m,)``, ``(N, n)`` gives ``(N, m)``;
``law.jacobian(x)``
    ``∂γ/∂x``, shape ``(m, n)`` (``(N, m, n)`` for a batch);
``law.lipschitz``
    per-input Lipschitz constants ``(L_γ^1, …, L_γ^m)`` in the Euclidean
    norm, valid on the law's domain;
``law.n``, ``law.m``.

Kinds:

:class:`AffineLaw`
    ``u = K x + k``, the law of a Habets–van Schuppen transition on a
    simplex (:meth:`AffineLaw.interpolating` fixes it by its values at the
    ``n + 1`` vertices).  ``lipschitz`` is exact: the row norms of ``K``.
:class:`FunctionLaw`
    a user's global feedback, e.g. the paper's Example 1 ``u = −x2``
    (:func:`paper_example1_law`), with given or estimated Lipschitz constants.
:class:`UnicycleLaw`
    drives a unicycle through its look-ahead point ``p``, a planar single
    integrator ``ṗ = R(θ) diag(1, l) (v, ω)``: ``(v, ω) = diag(1, 1/l) R(θ)ᵀ ṗ*``
    for the point law's velocity ``ṗ*``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from abstraction.dynamics.bounds import checked_array, checked_states
from abstraction.exceptions import LawError

__all__ = [
    "Law",
    "AffineLaw",
    "AffineCoefficients",
    "UnicycleLaw",
    "affine_laws",
    "unicycle_laws",
    "interpolation_coefficients",
]


@runtime_checkable
class Law(Protocol):
    """What every feedback law provides (see the module docstring)."""

    @property
    def n(self) -> int: ...  # noqa: D102

    @property
    def m(self) -> int: ...  # noqa: D102

    @property
    def lipschitz(self) -> tuple[float, ...]: ...  # noqa: D102

    def __call__(self, x: Any) -> np.ndarray: ...  # noqa: D102

    def jacobian(self, x: Any) -> np.ndarray: ...  # noqa: D102


# ---------------------------------------------------------------------------
# affine laws


@dataclass(frozen=True, kw_only=True)
class AffineCoefficients:
    """Stacked affine laws ``u = K[e] x + k[e]``: ``K`` (E, m, n), ``k`` (E, m)."""

    K: np.ndarray
    k: np.ndarray


def interpolation_coefficients(vertices: Any, vertex_inputs: Any) -> AffineCoefficients:
    """The affine maps taking given values at the vertices of simplices.

    On a simplex with vertices ``v_0 … v_n`` an affine map is fixed by its
    values ``u_i`` there: ``u(x) = Σ_i λ_i(x) u_i`` with the barycentric
    coordinates ``λ``.  Writing ``u(x) = K x + k``, the conditions
    ``K v_i + k = u_i`` are the linear system ``[v_i, 1] [K k]ᵀ = u_i``.

    Parameters
    ----------
    vertices : array_like, shape (E, n+1, n)
    vertex_inputs : array_like, shape (E, n+1, m)

    Returns
    -------
    AffineCoefficients
        ``K`` (E, m, n) and ``k`` (E, m).

    Raises
    ------
    LawError
        When a simplex is degenerate (its vertices are affinely dependent).

    Examples
    --------
    >>> tri = [[[0, 0], [1, 0], [0, 1]]]
    >>> co = interpolation_coefficients(tri, [[[1.0], [3.0], [0.0]]])
    >>> co.K.round(12).tolist(), co.k.round(12).tolist()
    ([[[2.0, -1.0]]], [[1.0]])
    """
    V = np.asarray(vertices, dtype=float)
    U = np.asarray(vertex_inputs, dtype=float)
    if V.ndim != 3 or V.shape[1] != V.shape[2] + 1:
        raise LawError(
            f"interpolation_coefficients: vertices have shape {V.shape}; expected (E, n+1, n)"
        )
    if U.ndim != 3 or U.shape[:2] != V.shape[:2]:
        raise LawError(
            f"interpolation_coefficients: vertex_inputs have shape {U.shape}; "
            f"expected ({V.shape[0]}, {V.shape[1]}, m)"
        )
    n = V.shape[2]
    edges = V[:, 1:, :] - V[:, :1, :]
    scale = np.prod(np.linalg.norm(edges, axis=2), axis=1)
    volume = np.abs(np.linalg.det(edges)) if n else np.ones(V.shape[0])
    bad = ~(volume > 1e-12 * scale)
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        raise LawError(
            f"interpolation_coefficients: simplex {e} is degenerate "
            f"(vertices {V[e].tolist()}); give affinely independent vertices"
        )
    system = np.concatenate([V, np.ones(V.shape[:2] + (1,))], axis=2)
    solution = np.linalg.solve(system, U)  # (E, n+1, m) = [K k]^T
    K = np.ascontiguousarray(np.transpose(solution[:, :n, :], (0, 2, 1)))
    return AffineCoefficients(K=K, k=np.ascontiguousarray(solution[:, n, :]))


@dataclass(frozen=True, kw_only=True, eq=False)
class AffineLaw:
    """The affine feedback ``u = K x + k``.

    Parameters
    ----------
    K : array_like, shape (m, n)
    k : array_like, shape (m,)
    domain : array_like, shape (p, n), optional
        The vertices of the set where the law is meant to act (the cell).

    Attributes
    ----------
    lipschitz : tuple of float
        ``L_γ^i = ‖K_i‖₂``, the exact Lipschitz constants.

    Examples
    --------
    >>> law = AffineLaw(K=[[1.0, 0.0], [0.0, 2.0]], k=[0.0, 1.0])
    >>> law([1.0, 1.0]).tolist(), law([[1.0, 1.0], [0.0, 0.0]]).tolist()
    ([1.0, 3.0], [[1.0, 3.0], [0.0, 1.0]])
    >>> law.lipschitz
    (1.0, 2.0)
    """

    K: np.ndarray
    k: np.ndarray
    domain: np.ndarray | None = None
    lipschitz: tuple[float, ...] = field(init=False)

    def __post_init__(self) -> None:
        K = checked_array(self.K, (None, None), "AffineLaw.K", error=LawError)
        k = checked_array(self.k, (K.shape[0],), "AffineLaw.k", error=LawError)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "k", k)
        if self.domain is not None:
            dom = checked_array(self.domain, (None, K.shape[1]), "AffineLaw.domain", error=LawError)
            object.__setattr__(self, "domain", dom)
        object.__setattr__(self, "lipschitz", tuple(np.linalg.norm(K, axis=1).tolist()))

    @classmethod
    def interpolating(cls, vertices: Any, vertex_inputs: Any) -> AffineLaw:
        """The affine law on a simplex taking ``vertex_inputs[i]`` at ``vertices[i]``.

        Examples
        --------
        >>> law = AffineLaw.interpolating([[0, 0], [1, 0], [0, 1]], [[1.0], [3.0], [0.0]])
        >>> law([1.0, 0.0]).round(12).tolist()
        [3.0]
        """
        V = np.asarray(vertices, dtype=float)
        co = interpolation_coefficients(V[None], np.asarray(vertex_inputs, dtype=float)[None])
        return cls(K=co.K[0], k=co.k[0], domain=V)

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.K.shape[1])

    @property
    def m(self) -> int:
        """Input dimension."""
        return int(self.K.shape[0])

    def __call__(self, x: Any) -> np.ndarray:
        """``K x + k`` for ``x`` (n,) or a batch (N, n)."""
        xs = checked_states(x, self.n, "AffineLaw")
        return xs @ self.K.T + self.k

    def jacobian(self, x: Any) -> np.ndarray:
        """``K`` (m, n), or ``K`` stacked (N, m, n) for a batch."""
        xs = checked_states(x, self.n, "AffineLaw.jacobian")
        if xs.ndim == 1:
            return self.K.copy()
        return np.broadcast_to(self.K, (xs.shape[0],) + self.K.shape).copy()


def affine_laws(K: Any, k: Any, domains: Any) -> tuple[AffineLaw, ...]:
    """Many :class:`AffineLaw` objects at once, validated once for the whole batch.

    ``K`` (E, m, n), ``k`` (E, m), ``domains`` (E, p, n); the laws hold
    read-only views of these arrays (the FTS construction makes tens of
    thousands of laws; this keeps that cheap).

    Examples
    --------
    >>> laws = affine_laws(np.zeros((2, 1, 2)), np.ones((2, 1)), np.zeros((2, 3, 2)))
    >>> len(laws), laws[1]([5.0, 5.0]).tolist(), laws[0].lipschitz
    (2, [1.0], (0.0,))
    """
    Ks = checked_array(K, (None, None, None), "affine_laws: K", error=LawError)
    E, m, n = Ks.shape
    ks = checked_array(k, (E, m), "affine_laws: k", error=LawError)
    doms = checked_array(domains, (E, None, n), "affine_laws: domains", error=LawError)
    norms = np.linalg.norm(Ks, axis=2).tolist()
    laws = []
    for e in range(E):
        law = object.__new__(AffineLaw)
        object.__setattr__(law, "K", Ks[e])
        object.__setattr__(law, "k", ks[e])
        object.__setattr__(law, "domain", doms[e])
        object.__setattr__(law, "lipschitz", tuple(norms[e]))
        laws.append(law)
    return tuple(laws)


# ---------------------------------------------------------------------------
# unicycle through its look-ahead point


def _unicycle_lipschitz(gain: float, speed: float, lookahead: float) -> tuple[float, float]:
    """``(L_v, L_ω)`` from the point law's gain ``‖G‖₂`` and speed bound (see UnicycleLaw)."""
    l_v = gain * np.sqrt(1.0 + lookahead**2) + speed
    return float(l_v), float(l_v / lookahead)


@dataclass(frozen=True, kw_only=True, eq=False)
class UnicycleLaw:
    """A unicycle law ``(v, ω)`` from a law for its look-ahead point.

    The look-ahead point ``p = (x + l cos θ, y + l sin θ)`` of the unicycle
    ``(ẋ, ẏ, θ̇) = (v cos θ, v sin θ, ω)`` moves as
    ``ṗ = R(θ) diag(1, l) (v, ω)``, so the input
    ``(v, ω) = diag(1, 1/l) R(θ)ᵀ w`` with ``w = point_law(p)`` makes ``ṗ = w``
    exactly: the point follows the planar law.  The robot's centre stays
    within ``l`` of ``p``, so a plan for ``p`` with robustness margin
    ``ε + l`` keeps the centre's labels.

    Parameters
    ----------
    point_law : Law
        A planar law (n = m = 2), typically the :class:`AffineLaw` of an FTS
        transition for the point.
    lookahead : float
        ``l > 0``.
    speed_bound : float, optional
        A bound on ``‖point_law(p)‖`` over the domain; taken from the vertices
        of an :class:`AffineLaw`'s domain when omitted.

    Attributes
    ----------
    lipschitz : tuple of float
        ``(L_v, L_ω)`` with ``L_v = ‖G‖₂ √(1 + l²) + w_max`` and
        ``L_ω = L_v / l``, where ``G`` is the point law's Jacobian and
        ``w_max = speed_bound``: the gradient of ``v`` is
        ``(cos θ, sin θ) G ∂p/∂x + e_θ (−sin θ w_1 + cos θ w_2)`` and
        ``‖∂p/∂x‖₂ = √(1 + l²)``.  Valid on convex sets of states whose
        look-ahead points lie in the domain.

    Examples
    --------
    >>> point = AffineLaw(K=np.zeros((2, 2)), k=[1.0, 0.0], domain=[[0, 0], [1, 0], [0, 1]])
    >>> law = UnicycleLaw(point_law=point, lookahead=0.5)
    >>> law([0.0, 0.0, np.pi / 2]).round(12).tolist()   # facing +y, point must go +x
    [0.0, -2.0]
    """

    point_law: Law
    lookahead: float
    speed_bound: float | None = None
    lipschitz: tuple[float, ...] = field(init=False)

    def __post_init__(self) -> None:
        law = self.point_law
        if not all(hasattr(law, a) for a in ("n", "m", "lipschitz", "jacobian")) or (
            law.n,
            law.m,
        ) != (2, 2):
            raise LawError(
                "UnicycleLaw: point_law must be a law with n = m = 2 (a planar "
                "velocity for the look-ahead point)"
            )
        l = self.lookahead  # noqa: E741
        if not (isinstance(l, int | float | np.number) and np.isfinite(l) and l > 0):
            raise LawError(f"UnicycleLaw: lookahead={l!r}; give a finite number > 0")
        object.__setattr__(self, "lookahead", float(l))
        speed = self.speed_bound
        if speed is None:
            domain = getattr(law, "domain", None)
            if domain is None:
                raise LawError(
                    "UnicycleLaw: give speed_bound (a bound on ‖point_law(p)‖), or "
                    "a point law with a domain"
                )
            speed = float(np.linalg.norm(law(domain), axis=1).max())
        if not (np.isfinite(speed) and speed >= 0):
            raise LawError(f"UnicycleLaw: speed_bound={speed!r}; give a finite number ≥ 0")
        object.__setattr__(self, "speed_bound", float(speed))
        if isinstance(law, AffineLaw):
            gain = float(np.linalg.norm(law.K, 2))
        else:
            gain = float(np.sqrt(np.sum(np.square(law.lipschitz))))
        object.__setattr__(self, "lipschitz", _unicycle_lipschitz(gain, speed, self.lookahead))

    @property
    def n(self) -> int:
        """State dimension: 3 ``(x, y, θ)``."""
        return 3

    @property
    def m(self) -> int:
        """Input dimension: 2 ``(v, ω)``."""
        return 2

    @property
    def domain(self) -> np.ndarray | None:
        """The point law's domain (in the plane of the look-ahead point), if any."""
        return getattr(self.point_law, "domain", None)

    def _point_and_velocity(self, xs: np.ndarray) -> tuple[np.ndarray, ...]:
        cos, sin = np.cos(xs[..., 2]), np.sin(xs[..., 2])
        p = xs[..., :2] + self.lookahead * np.stack([cos, sin], axis=-1)
        return cos, sin, p, np.asarray(self.point_law(p))

    def __call__(self, x: Any) -> np.ndarray:
        """``(v, ω)`` for a state ``(x, y, θ)`` (3,) or a batch (N, 3)."""
        if isinstance(x, np.ndarray) and x.shape == (3,) and np.isfinite(x).all():
            c, s = math.cos(x[2]), math.sin(x[2])  # one state: the simulator's hot path
            l = self.lookahead  # noqa: E741
            w = self.point_law(np.array([x[0] + l * c, x[1] + l * s]))
            return np.array([c * w[0] + s * w[1], (-s * w[0] + c * w[1]) / l])
        xs = checked_states(x, 3, "UnicycleLaw")
        cos, sin, _, w = self._point_and_velocity(xs)
        v = cos * w[..., 0] + sin * w[..., 1]
        omega = (-sin * w[..., 0] + cos * w[..., 1]) / self.lookahead
        return np.stack([v, omega], axis=-1)

    def jacobian(self, x: Any) -> np.ndarray:
        """``∂(v, ω)/∂(x, y, θ)``, shape (2, 3) (or (N, 2, 3))."""
        xs = checked_states(x, 3, "UnicycleLaw.jacobian")
        single = xs.ndim == 1
        xb = np.atleast_2d(xs)
        cos, sin, p, w = self._point_and_velocity(xb)
        G = np.asarray(self.point_law.jacobian(p)).reshape(-1, 2, 2)
        l = self.lookahead  # noqa: E741
        Jp = np.zeros((xb.shape[0], 2, 3))
        Jp[:, 0, 0] = Jp[:, 1, 1] = 1.0
        Jp[:, 0, 2] = -l * sin
        Jp[:, 1, 2] = l * cos
        M = np.stack([np.stack([cos, sin], -1), np.stack([-sin, cos], -1) / l], axis=1)
        jac = M @ G @ Jp
        jac[:, 0, 2] += -sin * w[:, 0] + cos * w[:, 1]
        jac[:, 1, 2] += (-cos * w[:, 0] - sin * w[:, 1]) / l
        return jac[0] if single else jac


def unicycle_laws(point_laws: Sequence[AffineLaw], lookahead: float) -> tuple[UnicycleLaw, ...]:
    """:class:`UnicycleLaw` objects for many affine point laws with domains, in one batch.

    Equal to ``UnicycleLaw(point_law=law, lookahead=lookahead)`` for each law
    (speed bounds from the domain vertices, gains ``‖K‖₂``), computed
    vectorized: an FTS for a unicycle holds tens of thousands of them.

    Examples
    --------
    >>> point = AffineLaw(K=np.zeros((2, 2)), k=[1.0, 0.0], domain=[[0, 0], [1, 0], [0, 1]])
    >>> unicycle_laws([point], 0.5)[0].lipschitz
    (1.0, 2.0)
    """
    if not point_laws:
        return ()
    first = UnicycleLaw(point_law=point_laws[0], lookahead=lookahead)  # validates the options
    if not all(isinstance(law, AffineLaw) and law.domain is not None for law in point_laws):
        raise LawError("unicycle_laws: every point law must be an AffineLaw with a domain")
    K = np.stack([law.K for law in point_laws])
    k = np.stack([law.k for law in point_laws])
    domains = np.stack([np.asarray(law.domain) for law in point_laws])
    if K.shape[1:] != (2, 2):
        raise LawError(f"unicycle_laws: point laws have K of shape {K.shape[1:]}; expected (2, 2)")
    speeds = np.linalg.norm(np.einsum("emn,evn->evm", K, domains) + k[:, None], axis=2).max(1)
    gains = np.linalg.norm(K, 2, axis=(1, 2))
    laws = [first]
    for law, gain, speed in zip(point_laws[1:], gains[1:], speeds[1:], strict=True):
        obj = object.__new__(UnicycleLaw)
        object.__setattr__(obj, "point_law", law)
        object.__setattr__(obj, "lookahead", first.lookahead)
        object.__setattr__(obj, "speed_bound", float(speed))
        object.__setattr__(obj, "lipschitz", _unicycle_lipschitz(gain, speed, first.lookahead))
        laws.append(obj)
    return tuple(laws)
