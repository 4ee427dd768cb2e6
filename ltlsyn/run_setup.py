"""How a problem is executed: its trigger design, delays and solver settings.

The pieces :func:`ltlsyn.execute` builds from a :class:`~ltlsyn.problem.Problem`'s
``[trigger]`` and ``[simulation]`` tables: :func:`trigger_design`,
:func:`delay_model`, :func:`solver_options`, and :func:`delay_tolerant`, which makes
a given feedback's trigger absorb the model's transmission delays or refuses them
with the bound of Section "Implication of Delays".

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> trigger_design(problem).kind.value, delay_model(problem), solver_options(problem).rtol
('delta', None, 1e-08)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ltlsyn.execution.delays import (
    ConstantDelay,
    DelayTolerantTrigger,
    UniformDelay,
    absorbable_delay,
    delay_bound,
    growth_bounds,
)
from ltlsyn.execution.lyapunov import LyapunovConstants
from ltlsyn.execution.settings import SimulationOptions
from ltlsyn.execution.trigger_design import TriggerDesign
from ltlsyn.options import ConstantsChoice
from ltlsyn.problem import Problem

__all__ = ["trigger_design", "delay_model", "solver_options", "delay_tolerant"]


def trigger_design(problem: Problem) -> TriggerDesign:
    """The trigger the problem asks for (``[trigger]`` of its model)."""
    spec = problem.trigger
    constants: ConstantsChoice | LyapunovConstants
    if isinstance(spec.constants, tuple):
        c1, c2, c3, c4 = spec.constants
        constants = LyapunovConstants(c1=c1, c2=c2, c3=c3, c4=c4, source="user")
    else:
        constants = spec.constants
    lo, hi = problem.workspace.bbox.T
    extra = problem.dyn.n - lo.size  # the unicycle's heading: its Lipschitz bounds are 2π-periodic
    lo = np.r_[lo, np.full(extra, -np.pi)]
    hi = np.r_[hi, np.full(extra, np.pi)]
    return TriggerDesign(
        kind=spec.kind,
        eps=float(problem.eps),
        constants=constants,
        period=spec.period,
        lo=lo,
        hi=hi,
    )


def delay_model(problem: Problem) -> Any:
    """The model's delay model (:class:`ConstantDelay`, :class:`UniformDelay`), or None."""
    d = problem.simulation.delay
    if d.kind == "constant":
        return ConstantDelay(delay=d.value)
    if d.kind == "random":
        return UniformDelay(high=d.value, seed=d.seed)
    return None


def solver_options(problem: Problem) -> SimulationOptions:
    """The solver settings of the model's ``[simulation]`` table."""
    sim = problem.simulation
    return SimulationOptions(rtol=sim.rtol, atol=sim.atol, zeno_floor=sim.zeno_floor)


def delay_tolerant(problem: Problem, trigger: Any) -> DelayTolerantTrigger:
    """The given feedback's trigger made to absorb the model's delays, or a refusal.

    Section "Implication of Delays": the state-difference condition survives delays
    that the growth ``ż ≤ l z + p`` cannot turn into a violation;
    :class:`~ltlsyn.execution.delays.DelayTolerantTrigger` fires early enough for
    every delay up to half of ``ln(1 + l h/p)/l``, which the paper's bound (E:bd)
    implies.  The δ-trigger has no such analysis: it is refused, naming the bound.
    """
    assert problem.feedback is not None
    d = problem.simulation.delay
    lo, hi = problem.workspace.bbox.T
    growth = growth_bounds(problem.dyn, problem.feedback, lo, hi)
    if not hasattr(trigger, "radius_function"):
        raise problem.error(
            "simulation.delay",
            f"transmission delays with the {trigger.name} trigger: the paper's delay analysis "
            "(Section 'Implication of Delays', bound (E:bd)) is for the state-difference "
            "condition; use trigger.kind = 'state_difference' or 'kappa', which ltlsyn then "
            "makes delay-tolerant",
        )
    h = float(trigger.radius_function(problem.dyn, problem.feedback, 0.0, problem.x0)(0.0))
    limit = 0.5 * absorbable_delay(h, growth.l, growth.p)
    if d.value > limit:
        paper = delay_bound(h, growth.l, growth.p).bound
        raise problem.error(
            "simulation.delay",
            f"a delay of {d.value:g} exceeds what the trigger can absorb at the start: "
            f"{limit:.4g} (half of ln(1 + l h/p)/l with h = {h:.4g}, l = {growth.l:.4g}, "
            f"p = {growth.p:.4g}; the paper's bound (E:bd) on Δ_k + Δ_(k−1) is {paper:.4g}); "
            "lower the delay or raise ε",
        )
    return DelayTolerantTrigger(trigger=trigger, max_delay=float(d.value), growth=growth)
