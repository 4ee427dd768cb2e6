"""Small systems shared by the event-trigger tests (triggers, Lyapunov, delays, simulation).

Everything here is built from plain numbers so the tests can compute expected values
independently: the paper's Example 1 with its closed forms, random stable linear and
nonlinear systems with provable Lyapunov constants, and a strip of triangles with
hand-made exit laws (a plan of AffineLaws on a few simplices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

from abstraction.certify.fts import FTS
from abstraction.dynamics.bounds import LipschitzBounds
from abstraction.dynamics.function_law import paper_example1_law
from abstraction.dynamics.laws import AffineLaw, UnicycleLaw
from abstraction.dynamics.systems import (
    Affine,
    InputAffine,
    Unicycle,
    paper_example1,
    single_integrator,
)
from abstraction.partition.simplicial import Partition
from ltlsyn.execution.lyapunov import LyapunovConstants

EPS = 0.05


def example1():
    """The paper's Example 1: dynamics, the law u = −x2 and x(0) = (0, 1)."""
    return paper_example1(), paper_example1_law(), np.array([0.0, 1.0])


def example1_delta_norm(x, x_k):
    """‖δ‖ for Example 1 by hand: f(x) = (−x2, x1), γ = −x2, so ‖δ‖ = ‖x‖·|x2 − x2_k|."""
    x, x_k = np.asarray(x, float), np.asarray(x_k, float)
    return float(np.hypot(x[0], x[1]) * abs(x[1] - x_k[1]))


def example1_jacobian(x):
    """∂F/∂x of Example 1's closed loop F = (−sin x1 + x2², −x2 − x1 x2), by hand."""
    return np.array([[-np.cos(x[0]), 2.0 * x[1]], [-x[1], -1.0 - x[0]]])


@dataclass(frozen=True)
class LinearCase:
    dyn: object
    law: object
    x0: np.ndarray
    closed_loop: np.ndarray
    constants: LyapunovConstants


@st.composite
def stable_linear(draw, *, nonlinear=False):
    """ẋ = Ax + Bu (+ β tanh(x)), u = Kx with A + BK Hurwitz, and provable constants.

    Linear: the Lyapunov constants of A + BK.  Nonlinear: with the same P (Q = I),
    V̇ ≤ −(1 − 2‖P‖β)‖e‖² + 2‖P‖‖e‖‖δ‖ because tanh is 1-Lipschitz, so
    c3 = 1 − 2‖P‖β (> 0 by construction) keeps Proposition "pr:e" a theorem.
    The matrices come from a drawn seed (cheap to generate, reproducible).
    """
    n = draw(st.integers(2, 3))
    m = draw(st.integers(1, 2))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    while True:
        M = rng.uniform(-1, 1, (n, n))
        A = M - (np.max(np.linalg.eigvals(M).real) + rng.uniform(0.3, 1.0)) * np.eye(n)
        B = rng.uniform(-1, 1, (n, m))
        K = rng.uniform(-1, 1, (m, n))
        closed = A + B @ K
        x0 = rng.uniform(-2, 2, n)
        if np.max(np.linalg.eigvals(closed).real) >= -0.2:
            continue
        P = solve_continuous_lyapunov(closed.T, -np.eye(n))
        P = 0.5 * (P + P.T)
        eig = np.linalg.eigvalsh(P)
        # keep (c1 c3)/(c2 c4) = λmin/(2 λmax²) ≥ 0.1: badly conditioned P make ε1 tiny
        # and runs of tens of thousands of events, which the tests cannot afford
        conditioned = eig[0] / (2 * eig[-1] ** 2) >= 0.1
        if (
            conditioned
            and min(np.linalg.norm(K), np.linalg.norm(B)) > 0.05
            and np.linalg.norm(x0) > 0.5
        ):
            break
    c3 = 1.0
    law = AffineLaw(K=K, k=np.zeros(m))
    if nonlinear:
        beta = rng.uniform(0.05, 0.45) / (2.0 * eig[-1])
        c3 = 1.0 - 2.0 * eig[-1] * beta
        a_norm = float(np.linalg.norm(A, 2))
        dyn = InputAffine(
            n=n,
            m=m,
            drift=lambda t, x: A @ x + beta * np.tanh(x),
            input_field=lambda t, x: B,
            drift_jacobian=lambda t, x: A + beta * np.diag(1.0 - np.tanh(x) ** 2),
            input_jacobian=lambda t, x: np.zeros((m, n, n)),
            lipschitz_bound=lambda lo, hi: LipschitzBounds(f0=a_norm + beta, f=(0.0,) * m),
            name="linear+tanh",
        )
    else:
        dyn = Affine(A=A, B=B)
    constants = LyapunovConstants(
        c1=eig[0], c2=eig[-1], c3=c3, c4=2.0 * eig[-1], source="user", note="test: proven"
    )
    return LinearCase(dyn=dyn, law=law, x0=x0, closed_loop=closed, constants=constants)


# --------------------------------------------------------------------------- plans


@dataclass(frozen=True)
class Step:
    cell: int
    next_cell: int
    transition: int


@dataclass(frozen=True)
class StripPlan:
    """Stand-in for ltlsyn.plan.Plan: a prefix of steps and a cycle (here: a self-loop)."""

    prefix: tuple[Step, ...]
    cycle: tuple[Step, ...]

    def unroll(self, k):
        return list(self.prefix) + list(self.cycle) * k


STRIP_PATH = (1, 0, 3, 2, 5, 4, 7, 6)
EXIT_OVERSHOOT = 0.3  # exit target's barycentric depth beyond the exit facet


def strip_partition(length=4):
    """Kuhn triangulation of [0, length] × [0, 1]: cells 2i, 2i+1 in square i."""
    points = [[i, j] for i in range(length + 1) for j in (0, 1)]
    simplices = []
    for i in range(length):
        a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
        simplices += [[a, c, d], [a, d, b]]
    return Partition(
        points=points, simplices=simplices, labels=[set()] * len(simplices), region_names=[]
    )


def exit_law(part, cell, facet, gain=1.0):
    """u = gain (target − x), target beyond facet `facet` of `cell` (barycentric −a there).

    Straight lines to the target leave the simplex through that facet only (the
    barycentric coordinates are affine along them), in time ≤ ln((1 + a)/a)/gain.
    """
    vertices = part.points[part.simplices[cell]]
    lam = np.full(3, (1.0 + EXIT_OVERSHOOT) / 2.0)
    lam[facet] = -EXIT_OVERSHOOT
    return AffineLaw(K=-gain * np.eye(2), k=gain * (lam @ vertices), domain=vertices)


def strip_fts(*, unicycle_lookahead=None, gain=1.0):
    """FTS along STRIP_PATH with a self-loop (invariance law to the centroid) at the end."""
    part = strip_partition()
    sources, targets, laws = [], [], []
    for cell, nxt in zip(STRIP_PATH, STRIP_PATH[1:], strict=False):
        facet = int(np.nonzero(part.neighbours[cell] == nxt)[0][0])
        sources.append(cell)
        targets.append(nxt)
        laws.append(exit_law(part, cell, facet, gain))
    last = STRIP_PATH[-1]
    vertices = part.points[part.simplices[last]]
    laws.append(AffineLaw(K=-gain * np.eye(2), k=gain * vertices.mean(axis=0), domain=vertices))
    sources.append(last)
    targets.append(last)
    bounds = [np.log((1 + EXIT_OVERSHOOT) / EXIT_OVERSHOOT) / gain] * (len(laws) - 1) + [np.inf]
    if unicycle_lookahead is not None:
        laws = [UnicycleLaw(point_law=law, lookahead=unicycle_lookahead) for law in laws]
    fts = FTS(
        labels=part.labels,
        sources=sources,
        targets=targets,
        laws=laws,
        time_bounds=bounds,
        partition=part,
    )
    steps = tuple(Step(c, n, i) for i, (c, n) in enumerate(zip(sources, targets, strict=True)))
    plan = StripPlan(prefix=steps[:-1], cycle=steps[-1:])
    return fts, plan


def strip_start():
    """A point inside the plan's first cell (its centroid)."""
    part = strip_partition()
    return part.points[part.simplices[STRIP_PATH[0]]].mean(axis=0)


def strip_single_integrator():
    return single_integrator(2, 5.0)


def strip_unicycle(lookahead=0.2):
    return Unicycle(lookahead=lookahead, v_max=3.0, omega_max=20.0)


def certified_route(
    dyn, *, bounds=((0.0, 4.0), (0.0, 2.0)), size=0.7, start=(0.3, 0.3), goal=(3.7, 1.7)
):
    """A plan on an FTS certified by abstraction.transitions.build_fts: the shortest route
    (by cell centres) from the cell of `start` to the cell of `goal`, then its self-loop."""
    import networkx as nx

    from abstraction.certify.transitions import build_fts
    from abstraction.geometry.polytopes import box
    from abstraction.partition.construction import build_partition

    part = build_partition(box(bounds), {}, max_cell_size=size)
    fts = build_fts(part, dyn)
    graph = nx.DiGraph()
    for s, t in zip(fts.sources.tolist(), fts.targets.tolist(), strict=True):
        if s != t:
            graph.add_edge(s, t, weight=float(np.linalg.norm(part.centres[s] - part.centres[t])))
    first, last = int(part.locate(start)), int(part.locate(goal))
    path = nx.shortest_path(graph, first, last, weight="weight")
    steps = tuple(Step(a, b, fts.transition(a, b)) for a, b in zip(path, path[1:], strict=False))
    return fts, StripPlan(prefix=steps, cycle=(Step(last, last, fts.transition(last, last)),))
