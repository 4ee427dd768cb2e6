"""ltlsyn: event-triggered controller synthesis under temporal-logic constraints.

After Maity & Baras, *Event-Triggered Controller Synthesis for Dynamical Systems
with Temporal Logic Constraints*.  The pipeline (``docs/architecture.md``): formula
→ ε-robust formula → Büchi automaton (:mod:`ltlsyn.logic`, Spot); workspace and
regions → ε-robust partition → finite transition system with certified local
feedback laws (:mod:`abstraction`); product and accepting lasso → plan
(:mod:`ltlsyn.planning`); event-triggered execution (:mod:`ltlsyn.execution`);
independent monitoring of the result (:mod:`ltlsyn.monitor`).  Model files,
reports, exports and figures are :mod:`ltlsyn.io`; the command line
:mod:`ltlsyn.cli`.

The names here are the ones a user starts from: :func:`load_problem` (or
:func:`load_model` and :func:`problem_from_model`), :class:`Problem` for problems
built in Python, :func:`solve` for the whole pipeline, and its stages
:func:`abstract`, :func:`robust_automaton`, :func:`plan_problem`,
:func:`route_laws`, :func:`execute`, :func:`verify`.

Examples
--------
>>> import ltlsyn
>>> solution = ltlsyn.solve(ltlsyn.load_problem("models/paper_example1.toml"), baseline=False)
>>> solution.status is ltlsyn.Status.SATISFIED, solution.run.n_events
(True, 9)
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the same names, eagerly, for type checkers
    from abstraction.dynamics import (
        Affine,
        InputAffine,
        InputBounds,
        Unicycle,
        paper_example1,
        single_integrator,
    )
    from abstraction.geometry import Ball, Polytope, box
    from ltlsyn.exceptions import LtlsynError, ModelError
    from ltlsyn.io.convert import load_problem, problem_from_model
    from ltlsyn.io.model import Model, load_model
    from ltlsyn.logic.formula import Formula, parse
    from ltlsyn.options import (
        AbstractionSpec,
        LimitsSpec,
        PlannerSpec,
        SimulationSpec,
        TriggerSpec,
    )
    from ltlsyn.pipeline import (
        Abstraction,
        Solution,
        abstract,
        execute,
        robust_automaton,
        route_laws,
        solve,
    )
    from ltlsyn.planning.stage import Planning, plan_problem
    from ltlsyn.problem import Problem
    from ltlsyn.status import Status
    from ltlsyn.verification import Verification, verify

# Imported on first use (PEP 562), so that ``import ltlsyn.runtime`` — the exported
# controller's runtime, numpy only — does not load Spot, scipy or the solver.
_LAZY = {
    "Affine": "abstraction.dynamics",
    "InputAffine": "abstraction.dynamics",
    "InputBounds": "abstraction.dynamics",
    "Unicycle": "abstraction.dynamics",
    "paper_example1": "abstraction.dynamics",
    "single_integrator": "abstraction.dynamics",
    "Ball": "abstraction.geometry",
    "Polytope": "abstraction.geometry",
    "box": "abstraction.geometry",
    "LtlsynError": "ltlsyn.exceptions",
    "ModelError": "ltlsyn.exceptions",
    "load_problem": "ltlsyn.io.convert",
    "problem_from_model": "ltlsyn.io.convert",
    "Model": "ltlsyn.io.model",
    "load_model": "ltlsyn.io.model",
    "Formula": "ltlsyn.logic.formula",
    "parse": "ltlsyn.logic.formula",
    "AbstractionSpec": "ltlsyn.options",
    "LimitsSpec": "ltlsyn.options",
    "PlannerSpec": "ltlsyn.options",
    "SimulationSpec": "ltlsyn.options",
    "TriggerSpec": "ltlsyn.options",
    "Abstraction": "ltlsyn.pipeline",
    "Solution": "ltlsyn.pipeline",
    "abstract": "ltlsyn.pipeline",
    "execute": "ltlsyn.pipeline",
    "robust_automaton": "ltlsyn.pipeline",
    "route_laws": "ltlsyn.pipeline",
    "solve": "ltlsyn.pipeline",
    "Planning": "ltlsyn.planning.stage",
    "plan_problem": "ltlsyn.planning.stage",
    "Problem": "ltlsyn.problem",
    "Status": "ltlsyn.status",
    "Verification": "ltlsyn.verification",
    "verify": "ltlsyn.verification",
}


def _load(module: str) -> Any:
    """The module of a lazy name (static imports: nothing is imported by a computed name)."""
    if module == "abstraction.dynamics":
        import abstraction.dynamics

        return abstraction.dynamics
    if module == "abstraction.geometry":
        import abstraction.geometry

        return abstraction.geometry
    if module == "ltlsyn.exceptions":
        import ltlsyn.exceptions

        return ltlsyn.exceptions
    if module == "ltlsyn.io.convert":
        import ltlsyn.io.convert

        return ltlsyn.io.convert
    if module == "ltlsyn.io.model":
        import ltlsyn.io.model

        return ltlsyn.io.model
    if module == "ltlsyn.logic.formula":
        import ltlsyn.logic.formula

        return ltlsyn.logic.formula
    if module == "ltlsyn.options":
        import ltlsyn.options

        return ltlsyn.options
    if module == "ltlsyn.pipeline":
        import ltlsyn.pipeline

        return ltlsyn.pipeline
    if module == "ltlsyn.planning.stage":
        import ltlsyn.planning.stage

        return ltlsyn.planning.stage
    if module == "ltlsyn.problem":
        import ltlsyn.problem

        return ltlsyn.problem
    if module == "ltlsyn.status":
        import ltlsyn.status

        return ltlsyn.status
    if module == "ltlsyn.verification":
        import ltlsyn.verification

        return ltlsyn.verification
    raise AttributeError(module)  # the table above lists only these


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'ltlsyn' has no attribute {name!r}")
    value = getattr(_load(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__version__ = "0.1.0"

__all__ = [
    "solve",
    "abstract",
    "robust_automaton",
    "plan_problem",
    "route_laws",
    "execute",
    "verify",
    "load_problem",
    "load_model",
    "problem_from_model",
    "Problem",
    "Solution",
    "Abstraction",
    "Planning",
    "Verification",
    "Status",
    "Model",
    "Formula",
    "parse",
    "Polytope",
    "box",
    "Ball",
    "single_integrator",
    "Affine",
    "InputAffine",
    "InputBounds",
    "Unicycle",
    "paper_example1",
    "AbstractionSpec",
    "TriggerSpec",
    "SimulationSpec",
    "PlannerSpec",
    "LimitsSpec",
    "LtlsynError",
    "ModelError",
    "__version__",
]
