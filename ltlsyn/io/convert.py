"""Model files to problems: the objects of a validated :class:`~ltlsyn.io.model.Model`.

:func:`problem_from_model` turns the data of a model file into the geometric and
dynamical objects of the pipeline (regions, dynamics, a given feedback from
parsed expressions with symbolic Jacobians) and runs the checks that need
geometry (:meth:`~ltlsyn.problem.Problem.check_geometry`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from abstraction.dynamics.bounds import InputBounds
from abstraction.dynamics.function_law import FunctionLaw
from abstraction.dynamics.systems import Affine, Dynamics, InputAffine, Unicycle, single_integrator
from abstraction.exceptions import AbstractionError
from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import Ball
from ltlsyn.exceptions import LtlsynError, ModelError
from ltlsyn.expressions.evaluation import AtTime, Reshaped, compile_vector, derivative
from ltlsyn.expressions.parsing import variables
from ltlsyn.io.enclosure import ExpressionEnclosure
from ltlsyn.io.model import DynamicsSpec, Model, RegionSpec, load_model
from ltlsyn.logic.formula import parse
from ltlsyn.options import DynamicsKind
from ltlsyn.problem import Problem, Region

__all__ = ["load_problem", "problem_from_model", "region_from_spec", "dynamics_from_spec"]


_T = TypeVar("_T")


def _given(value: _T | None, key: str) -> _T:
    """A field the model reader sets for this kind of entry (never None here)."""
    if value is None:  # the reader checked the entry; a None here is a bug, not bad input
        raise AssertionError(f"model entry {key!r} is missing a field its kind requires")
    return value


def region_from_spec(spec: RegionSpec, *, file: str | None = None) -> Region:
    """The region object of a model's region entry (a ball stays a :class:`Ball`)."""
    try:
        if spec.kind == "ball":
            center = np.asarray(_given(spec.center, spec.key), dtype=float)
            return Ball(center=center, radius=_given(spec.radius, spec.key))
        if spec.kind == "box":
            return box(_given(spec.bounds, spec.key))
        A = np.asarray(_given(spec.A, spec.key), dtype=float)
        return Polytope(A=A, b=np.asarray(_given(spec.b, spec.key), dtype=float))
    except AbstractionError as exc:
        where = f"{file}: key '{spec.key}'" if file else f"key '{spec.key}'"
        raise ModelError(f"{where}: {exc}", file=file, key=spec.key) from None


def _expression_dynamics(spec: DynamicsSpec) -> InputAffine:
    """Input-affine dynamics from parsed expressions, with symbolic Jacobians."""
    n, m = spec.n, spec.m
    names = [f"x{i + 1}" for i in range(n)]
    drift = _given(spec.f0, "dynamics.f0")
    cols = [e for col in _given(spec.f, "dynamics.f") for e in col]  # f[i][j]: component j of f_i
    f0 = compile_vector(drift, n_states=n)
    fcols = compile_vector(cols, n_states=n)
    jf0 = compile_vector([derivative(e, v) for e in drift for v in names], n_states=n)
    jf = compile_vector([derivative(e, v) for e in cols for v in names], n_states=n)
    uses_t = any("t" in variables(e) for e in (*drift, *cols))
    return InputAffine(
        n=n,
        m=m,
        drift=f0,
        input_field=Reshaped(fcols, (m, n), transpose=True),
        drift_jacobian=Reshaped(jf0, (n, n)),
        input_jacobian=Reshaped(jf, (m, n, n)),
        time_invariant=not uses_t,
        name="input-affine (model expressions)",
    )


def _expression_feedback(spec: DynamicsSpec, lo: Any, hi: Any) -> FunctionLaw:
    """The given global feedback γ(x) from parsed expressions, with its symbolic Jacobian.

    Its Lipschitz constants are estimated on the box ``[lo, hi]`` (the workspace's).
    """
    n, m = spec.n, spec.m
    names = [f"x{i + 1}" for i in range(n)]
    feedback = _given(spec.feedback, "dynamics.feedback")
    g = compile_vector(feedback, n_states=n)
    jg = compile_vector([derivative(e, v) for e in feedback for v in names], n_states=n)
    return FunctionLaw(
        function=AtTime(g),
        jacobian_function=AtTime(jg, shape=(m, n)),
        n=n,
        m=m,
        lo=lo,
        hi=hi,
        vectorized=True,
        name="feedback (model expressions)",
    )


def _enclosure(spec: DynamicsSpec) -> ExpressionEnclosure:
    """Proven interval bounds of the model's expressions (docs/verdicts.md)."""
    return ExpressionEnclosure(
        n=spec.n,
        m=spec.m,
        drift=tuple(_given(spec.f0, "dynamics.f0")),
        fields=tuple(tuple(col) for col in _given(spec.f, "dynamics.f")),
        feedback=None if spec.feedback is None else tuple(spec.feedback),
    )


def dynamics_from_spec(spec: DynamicsSpec) -> Dynamics:
    """The dynamics object of a model's ``[dynamics]`` table (without the feedback)."""
    key = "dynamics"
    if spec.kind is DynamicsKind.SINGLE_INTEGRATOR:
        return single_integrator(spec.n, _given(spec.u_max, key))
    if spec.kind is DynamicsKind.UNICYCLE:
        return Unicycle(
            lookahead=_given(spec.lookahead, key),
            v_max=_given(spec.v_max, key),
            omega_max=_given(spec.omega_max, key),
        )
    if spec.kind is DynamicsKind.AFFINE:
        if spec.u_box is not None:
            lo, hi = zip(*spec.u_box, strict=True)
            bounds = InputBounds.box(list(lo), list(hi))
        else:
            H = np.asarray(_given(spec.u_polytope_A, key), dtype=float)
            bounds = InputBounds(H=H, h=np.asarray(_given(spec.u_polytope_b, key), dtype=float))
        A = np.asarray(_given(spec.A, key), dtype=float)
        B = np.asarray(_given(spec.B, key), dtype=float)
        c = None if spec.c is None else np.asarray(spec.c, dtype=float)
        return Affine(A=A, B=B, c=c, input_bounds=bounds)
    return _expression_dynamics(spec)


def problem_from_model(model: Model) -> Problem:
    """Build the :class:`Problem` of a validated model, with its geometric checks.

    Raises
    ------
    ModelError
        Any problem found, naming the file and the key.

    Examples
    --------
    >>> from ltlsyn.io import load_model
    >>> p = problem_from_model(load_model("models/paper_example1.toml"))
    >>> p.robust.text, p.feedback is not None
    ('FGr1_in', True)
    """
    file = model.file

    def err(key: str, message: str) -> ModelError:
        where = f"{file}: key '{key}'" if file else f"key '{key}'"
        return ModelError(f"{where}: {message}", file=file, key=key)

    workspace = region_from_spec(model.workspace, file=file)
    assert isinstance(workspace, Polytope)  # the model reader allows no ball as workspace
    regions = {r.name: region_from_spec(r, file=file) for r in model.regions}
    try:
        formula = parse(model.formula, regions=regions)
    except LtlsynError as exc:
        raise err("spec.formula", str(exc)) from None
    feedback = None
    enclosure = None
    try:
        dyn = dynamics_from_spec(model.dynamics)
        if model.dynamics.kind is DynamicsKind.INPUT_AFFINE:
            if model.dynamics.feedback is None:
                raise err(
                    "dynamics.feedback",
                    "input_affine dynamics need a global feedback (feedback = [...]); "
                    "synthesis by partition handles single_integrator, affine and unicycle",
                )
            lo, hi = workspace.bbox.T
            feedback = _expression_feedback(model.dynamics, lo, hi)
            enclosure = _enclosure(model.dynamics)
    except AbstractionError as exc:
        raise err("dynamics", str(exc)) from None
    problem = Problem(
        name=model.name,
        formula=formula,
        eps=model.epsilon,
        workspace=workspace,
        regions=regions,
        dyn=dyn,
        x0=np.asarray(model.initial_state, dtype=float),
        feedback=feedback,
        abstraction=model.abstraction,
        trigger=model.trigger,
        simulation=model.simulation,
        planner=model.planner,
        limits=model.limits,
        source=file,
        enclosure=enclosure,
        state_names=model.dynamics.state_names,
    )
    problem.check_geometry()
    return problem


def load_problem(path: str | Path) -> Problem:
    """The :class:`~ltlsyn.problem.Problem` of a model file: load, validate, convert, check.

    ``load_problem(path)`` is ``problem_from_model(load_model(path))``.

    Raises
    ------
    ModelError
        Anything wrong with the file, naming the file, the key and the fix.

    Examples
    --------
    >>> sorted(load_problem("models/patrol_rooms.toml").formula.atoms)
    ['a', 'b', 'w1', 'w2']
    """
    return problem_from_model(load_model(path))
