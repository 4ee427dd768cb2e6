"""Planning problems as objects: what :func:`ltlsyn.pipeline.solve` works on.

A :class:`Problem` holds the parsed formula and its ε-robust version, the
workspace and the ORIGINAL regions (balls stay balls: the monitor reads them
exactly), the dynamics, the initial state, an optional given global feedback
(the paper's Example 1), and the options of the later stages
(:mod:`ltlsyn.options`).  Build one from a model file with
:func:`ltlsyn.io.problem_from_model`, or directly from objects.

The robustness margin.  The plan guarantees the reference trajectory keeps the
robust labels; the event trigger keeps the event-triggered trajectory within
ε of the reference in the tube coordinates.  For the unicycle those are the
look-ahead point's, and the robot's centre is within the look-ahead offset
``l`` of that point, so regions are contracted and expanded by ``ε + l``
(:attr:`Problem.margin`); for every other system by ε.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from scipy.optimize import minimize

from abstraction.dynamics.laws import Law
from abstraction.dynamics.systems import Dynamics, Unicycle
from abstraction.exceptions import AbstractionError
from abstraction.geometry.polytopes import Polytope
from abstraction.geometry.regions import Ball, chebyshev_radius, contract, expand
from ltlsyn.exceptions import AtomNameCollisionError, ModelError
from ltlsyn.logic.formula import Formula
from ltlsyn.logic.robust import AtomKind, RobustFormula, robustify
from ltlsyn.logic.spot.parsing import initially_false_atoms
from ltlsyn.options import (
    ROUTE_TRIGGERS,
    AbstractionSpec,
    LawKind,
    LimitsSpec,
    PlannerSpec,
    SimulationSpec,
    TriggerSpec,
)

__all__ = ["Problem", "Region", "Enclosure"]

#: A region of a problem: a polytope, or a ball (kept exact for the monitor).
Region = Polytope | Ball


Bounds = tuple[np.ndarray, np.ndarray]
TimeSpan = tuple[float, float]


class Enclosure(Protocol):
    """Proven enclosures ``(lo, hi)`` of the dynamics over a time span and a box of states.

    See :class:`ltlsyn.io.enclosure.ExpressionEnclosure`, the implementation for
    models given by expressions.
    """

    @property
    def has_feedback(self) -> bool: ...  # noqa: D102

    @property
    def differentiable(self) -> bool: ...  # noqa: D102

    def drift_bounds(self, t: TimeSpan, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102

    def field_bounds(self, t: TimeSpan, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102

    def feedback_bounds(self, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102

    def feedback_jacobian(self, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102

    def closed_loop(self, t: TimeSpan, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102

    def closed_loop_jacobian(self, t: TimeSpan, lo: Any, hi: Any) -> Bounds: ...  # noqa: D102


@dataclass(frozen=True, kw_only=True, eq=False)
class Problem:
    """A planning problem: dynamics, workspace, regions, formula, ε and options.

    Parameters
    ----------
    name : str
    formula : Formula
        The original formula (atoms = region names).
    eps : float
        The tolerance ε > 0.
    workspace : Polytope
    regions : mapping of str to Polytope or Ball
        The original regions.
    dyn : dynamics object (see :mod:`abstraction.dynamics`)
    x0 : array_like
        Initial state.
    feedback : law, optional
        A given global feedback; the problem is then verified and event-triggered
        instead of synthesized.
    abstraction, trigger, simulation, planner, limits : option specs
        As in a model file (:mod:`ltlsyn.io.model`).
    source : str, optional
        The model file, for messages and reports.
    state_names : tuple of str, optional
        Display names of the state's components (``[dynamics] state_names``), used
        on the figures' axes; default ``x1, x2, …``.
    enclosure : Enclosure, optional
        Proven interval bounds of the dynamics and the given feedback over boxes
        (:class:`~ltlsyn.io.enclosure.ExpressionEnclosure` for a model given by
        expressions); the verdict uses them for the monitor's speed bound and for
        proving that a trajectory settled (docs/verdicts.md).

    Examples
    --------
    >>> from abstraction.dynamics import single_integrator
    >>> from abstraction.geometry import box
    >>> from ltlsyn.logic import parse
    >>> p = Problem(name="demo", formula=parse("F a", regions=["a"]), eps=0.1,
    ...             workspace=box([[0, 4], [0, 4]]), regions={"a": box([[3, 4], [3, 4]])},
    ...             dyn=single_integrator(2, 1.0), x0=[1.0, 1.0])
    >>> p.robust.text, sorted(p.robust_regions())
    ('Fa_in', ['a_in'])
    """

    name: str
    formula: Formula
    eps: float
    workspace: Polytope
    regions: Mapping[str, Region]
    dyn: Dynamics
    x0: np.ndarray
    feedback: Law | None = None
    abstraction: AbstractionSpec = field(default_factory=AbstractionSpec)
    trigger: TriggerSpec = field(default_factory=TriggerSpec)
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    planner: PlannerSpec = field(default_factory=PlannerSpec)
    limits: LimitsSpec = field(default_factory=LimitsSpec)
    source: str | None = None
    enclosure: Enclosure | None = None
    state_names: tuple[str, ...] | None = None
    robust: RobustFormula = field(init=False)

    def __repr__(self) -> str:
        return (
            f"Problem({self.name!r}: {self.formula.text!r}, eps={self.eps:g}, "
            f"{self.dyn.name}, {len(self.regions)} regions)"
        )

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support: the read-only ``regions`` view is stored as a plain dict."""
        state = dict(self.__dict__)
        state["regions"] = dict(state["regions"])
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Pickle support: restore the read-only ``regions`` view."""
        state = dict(state)
        state["regions"] = MappingProxyType(state["regions"])
        self.__dict__.update(state)

    def __post_init__(self) -> None:
        object.__setattr__(self, "regions", MappingProxyType(dict(self.regions)))
        x0 = np.array(self.x0, dtype=float).reshape(-1)
        if x0.size != self.dyn.n or not np.all(np.isfinite(x0)):
            raise self.error(
                "initial.state",
                f"the initial state {x0.tolist()} must be {self.dyn.n} finite numbers",
            )
        x0.flags.writeable = False
        object.__setattr__(self, "x0", x0)
        if self.state_names is not None:
            names = tuple(str(name) for name in self.state_names)
            if len(names) != self.dyn.n or len(set(names)) != len(names):
                raise self.error(
                    "dynamics.state_names",
                    f"give {self.dyn.n} distinct names, one per state component, not {names}",
                )
            object.__setattr__(self, "state_names", names)
        if not (isinstance(self.eps, int | float) and np.isfinite(self.eps) and self.eps > 0):
            raise self.error("spec.epsilon", f"epsilon = {self.eps!r} must be a number > 0")
        unknown = sorted(self.formula.atoms - set(self.regions))
        if unknown:
            raise self.error("spec.formula", f"atoms {unknown} name no region")
        for name, region in self.regions.items():
            if region.n != self.workspace.n:
                raise self.error(
                    f"regions.{name}",
                    f"region has dimension {region.n}, the workspace {self.workspace.n}",
                )
        try:
            robust = robustify(self.formula)
        except AtomNameCollisionError as exc:
            raise self.error("regions", str(exc)) from None
        object.__setattr__(self, "robust", robust)
        kind = self.trigger.kind
        on_routes = self.feedback is None and self.planner.laws is LawKind.ROUTE
        if kind in ROUTE_TRIGGERS and not on_routes:
            raise self.error(
                "trigger.kind",
                f"{kind.value!r} runs on route segments (a synthesized plan with "
                '[planner] laws = "route"); with a given feedback or per-cell laws use '
                "'delta', 'state_difference', 'kappa' or 'periodic'",
            )

    @property
    def axis_names(self) -> tuple[str, ...]:
        """The state components' display names: ``state_names``, or ``x1, x2, …``."""
        if self.state_names is not None:
            return self.state_names
        return tuple(f"x{i + 1}" for i in range(self.dyn.n))

    def error(self, key: str, message: str) -> ModelError:
        """A :class:`ModelError` about ``key`` of this problem's model."""
        where = f"{self.source}: key '{key}'" if self.source else f"key '{key}'"
        return ModelError(f"{where}: {message}", file=self.source, key=key)

    @property
    def lookahead(self) -> float:
        """The unicycle's look-ahead offset (0 for other systems)."""
        return float(self.dyn.lookahead) if isinstance(self.dyn, Unicycle) else 0.0

    @property
    def margin(self) -> float:
        """Contraction/expansion margin of the abstraction: ε (+ the look-ahead offset)."""
        return float(self.eps) + self.lookahead

    def position(self, x: Any) -> np.ndarray:
        """The position part of a state (the robot's centre for the unicycle)."""
        return np.asarray(x, dtype=float)[..., : self.workspace.n]

    def tube_position(self, x: Any) -> np.ndarray:
        """The point whose cells the plan follows (the look-ahead point for the unicycle)."""
        pos = self.position(x)
        if isinstance(self.dyn, Unicycle):
            theta = np.asarray(x, dtype=float)[..., 2]
            return pos + self.lookahead * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        return pos

    def robust_regions(self) -> dict[str, Polytope]:
        """The regions of the robust atoms: contracted for ``p_in``, expanded for ``p_near``.

        Raises
        ------
        ModelError
            A region that must be entered is empty after contraction by the margin
            (the message names the region, the margin and the region's radius).
        """
        sides = self.abstraction.ball_sides
        out: dict[str, Polytope] = {}
        for atom, info in self.robust.atoms.items():
            region = self.regions[info.region]
            try:
                if info.kind is AtomKind.CONTRACTED:
                    out[atom] = contract(region, self.margin, sides=sides, name=info.region)
                else:
                    out[atom] = expand(region, self.margin, sides=sides, name=info.region)
            except AbstractionError as exc:
                hint = ""
                if self.lookahead:
                    hint = f" (margin = ε {self.eps:g} + look-ahead {self.lookahead:g})"
                raise self.error(
                    f"regions.{info.region}", f"{exc}{hint}; lower spec.epsilon"
                ) from None
        return out

    def contracted_workspace(self) -> Polytope:
        """The workspace contracted by the margin (a plan never comes closer to its boundary)."""
        try:
            return contract(self.workspace, self.margin, name="workspace")
        except AbstractionError as exc:
            raise self.error("workspace", f"{exc}; lower spec.epsilon") from None

    def check_geometry(self) -> None:
        """Checks that need geometry; raise a :class:`ModelError` naming the key.

        - every region meets the workspace;
        - every region that must be entered has Chebyshev radius above the margin;
        - the initial position lies in the workspace, not inside a region the
          formula forces false at time 0 (an obstacle of ``G !wall``; see
          :func:`~ltlsyn.logic.spot.initially_false_atoms`), and its tube point
          in the contracted workspace (when the problem is synthesized).
        """
        ws = self.workspace
        for name, region in self.regions.items():
            if not _meets(region, ws):
                raise self.error(
                    f"regions.{name}",
                    "the region lies outside the workspace; move it or grow the workspace",
                )
        for name in self.formula.positive_atoms:
            radius = chebyshev_radius(self.regions[name])
            if radius <= self.margin:
                raise self.error(
                    f"regions.{name}",
                    f"the formula must enter {name}, but its radius {radius:g} is not larger "
                    f"than the margin {self.margin:g} (ε = {self.eps:g}"
                    + (f" + look-ahead {self.lookahead:g}" if self.lookahead else "")
                    + "); lower spec.epsilon or enlarge the region",
                )
        pos = self.position(self.x0)
        if not ws.contains(pos):
            raise self.error(
                "initial.state", f"the initial position {pos.tolist()} lies outside the workspace"
            )
        for name in sorted(initially_false_atoms(self.formula.nnf)):
            if _inside(self.regions[name], pos):
                raise self.error(
                    "initial.state",
                    f"the initial position {pos.tolist()} lies inside {name}, which the formula "
                    f"must avoid from the start (it requires !{name} at time 0); start elsewhere",
                )
        if self.feedback is None and not self.contracted_workspace().contains(
            self.tube_position(self.x0)
        ):
            what = "look-ahead point" if self.lookahead else "position"
            raise self.error(
                "initial.state",
                f"the initial {what} {self.tube_position(self.x0).tolist()} is within the margin "
                f"{self.margin:g} of the workspace boundary; plans stay that far inside — "
                "start further in",
            )


def _meets(region: Region, ws: Polytope) -> bool:
    """Whether a region and the workspace share a point of positive measure (or, a ball, any)."""
    if isinstance(region, Ball):
        c = np.asarray(region.center, dtype=float)
        if ws.contains(c):
            return True
        # distance from the centre to the workspace: the projection is a small QP
        res = minimize(
            lambda y: float((y - c) @ (y - c)),
            ws.chebyshev_centre,
            jac=lambda y: 2 * (y - c),
            constraints=[
                {"type": "ineq", "fun": lambda y: ws.b - ws.A @ y, "jac": lambda y: -ws.A}
            ],
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 200},
        )
        return bool(np.sqrt(res.fun) < region.radius)
    try:
        Polytope(A=np.vstack([region.A, ws.A]), b=np.concatenate([region.b, ws.b]))
    except AbstractionError:
        return False
    return True


def _inside(region: Region, x: np.ndarray) -> bool:
    if isinstance(region, Ball):
        return bool(np.linalg.norm(x - np.asarray(region.center)) <= region.radius)
    return bool(region.contains(x))
