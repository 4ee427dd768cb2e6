"""Exceptions of the :mod:`ltlsyn` package.

Every error :mod:`ltlsyn` raises on bad input derives from
:class:`LtlsynError` and, where it fits, from a builtin.  Errors of the
:mod:`abstraction` package are kept as they are (they derive from
:class:`abstraction.exceptions.AbstractionError`); :data:`USER_ERRORS` holds
both bases, which is what the CLI catches.  Spot's own exceptions never
escape: the Spot package (:mod:`ltlsyn.logic.spot`) converts them to the classes below.

Examples
--------
>>> from ltlsyn.logic import parse
>>> try:
...     parse("F goal", regions=["gaol"])
... except FormulaError as exc:
...     isinstance(exc, ValueError), type(exc).__name__
(True, 'UnknownAtomError')
"""

from __future__ import annotations

from abstraction.exceptions import AbstractionError

__all__ = [
    "LtlsynError",
    "FormulaError",
    "FormulaSyntaxError",
    "UnsupportedOperatorError",
    "UnknownAtomError",
    "FormulaTooLargeError",
    "FormulaTypeError",
    "AtomNameCollisionError",
    "AutomatonError",
    "ModelError",
    "ExpressionError",
    "SimulationError",
    "ZenoError",
    "MissedEventError",
    "TubeLimitError",
    "ExecutionFailure",
    "DeadlineMissError",
    "SliverLawError",
    "TriggerError",
    "StabilityError",
    "ProductError",
    "PlanError",
    "ResourceLimitError",
    "BundleError",
    "OutputError",
    "USER_ERRORS",
]


class LtlsynError(Exception):
    """Base class of every error raised by :mod:`ltlsyn`."""


class FormulaError(LtlsynError, ValueError):
    """A formula cannot be used: see the subclasses."""


class FormulaSyntaxError(FormulaError):
    """The formula text does not parse.

    Attributes
    ----------
    text : str
        The formula text as given.
    position : int or None
        0-based character offset of the first offending character, when known.
    """

    def __init__(self, message: str, *, text: str = "", position: int | None = None):
        super().__init__(message)
        self.text = text
        self.position = position


class UnsupportedOperatorError(FormulaError):
    """The formula uses an operator ltlsyn rejects (``X``, PSL/SERE operators)."""


class UnknownAtomError(FormulaError):
    """An atomic proposition names no region of the problem."""


class FormulaTooLargeError(FormulaError):
    """The formula exceeds the size limit that keeps translation fast."""


class FormulaTypeError(FormulaError, TypeError):
    """A formula (or a list of region names) was given as the wrong Python type."""


class AtomNameCollisionError(FormulaError):
    """A region name equals a robust atom name of another region (``a`` and ``a_in``)."""


class AutomatonError(LtlsynError, ValueError):
    """An automaton is malformed or could not be produced."""


class ModelError(LtlsynError, ValueError):
    """A model file (or the equivalent Python data) is malformed.

    Attributes
    ----------
    file : str or None
        The model file, when the model came from one.
    key : str or None
        Dotted key of the offending entry, e.g. ``"regions.r1.ball.radius"``.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        super().__init__(message)
        self.file = file
        self.key = key


class ExpressionError(ModelError):
    """An expression in a model file is outside the allowed grammar."""


class SimulationError(LtlsynError, RuntimeError):
    """A simulation could not go on (integrator failure, non-finite state)."""


class ZenoError(SimulationError):
    """Inter-event times fell below the configured floor."""


class MissedEventError(SimulationError):
    """An event was found on the re-check grid but could not be located exactly."""


class TubeLimitError(SimulationError):
    """The tube error passed ``SimulationOptions.tube_limit``: a run asked to stop there did.

    ``tube_error`` is the largest error seen up to the stop (a lower bound on the
    whole run's).
    """

    def __init__(self, message: str, *, tube_error: float) -> None:
        super().__init__(message)
        self.tube_error = float(tube_error)


class DeadlineMissError(SimulationError):
    """A plan step or route segment did not reach its exit within its proven time bound."""


class SliverLawError(SimulationError):
    """A law's trigger would need a threshold too small to use (the law of a sliver cell).

    Its finite-horizon gain overflows, or its threshold ε1 falls below
    ``THRESHOLD_FLOOR · ε`` (:mod:`ltlsyn.execution.trigger_design`): such a law
    would sample at every instant.
    """


class ExecutionFailure(SimulationError):
    """An execution failed on its own terms (a missed deadline, Zeno, the integrator).

    A step missed its deadline, the trigger chattered (Zeno), the integrator failed
    or the state blew up.  Not bad input: a failed run.  ``run`` is the run up to
    the failure (None when nothing was simulated), so that the report and the
    trajectory can still be written; ``cause`` says what failed (``"deadline"``,
    ``"zeno"``, ``"integrator"``).
    """

    def __init__(self, message: str, *, run: object = None, cause: str = "execution") -> None:
        super().__init__(message)
        self.run = run
        self.cause = cause


class TriggerError(LtlsynError, ValueError):
    """A trigger, delay model or Lyapunov constant is malformed (wrong value or shape)."""


class StabilityError(TriggerError):
    """The error dynamics are not exponentially stable (Assumption "AS:exp" fails)."""


class ProductError(LtlsynError, ValueError):
    """A product or lasso search was asked for with bad input (cell, cost, mode)."""


class PlanError(LtlsynError, ValueError):
    """A plan is malformed: its steps do not chain, or its JSON does not describe one."""


class ResourceLimitError(LtlsynError, RuntimeError):
    """A size or time limit was reached; the message names the parameter to change."""


class BundleError(LtlsynError, ValueError):
    """A controller bundle (``controller.json``) is unreadable, of another version, or malformed."""


class OutputError(LtlsynError, OSError):
    """The output directory cannot be written as asked."""


#: Every base class of errors that mean "bad input" to a user of ltlsyn.
USER_ERRORS: tuple[type[Exception], ...] = (LtlsynError, AbstractionError)
