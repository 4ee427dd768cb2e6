"""The periodic-sampling comparison: how many samples periodic sampling needs for the same tube.

:func:`periodic_baseline` answers "how many samples would periodic sampling need
for the same tube error?" by bisection on the period.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ltlsyn.exceptions import SimulationError, TriggerError
from ltlsyn.execution.runs import Run
from ltlsyn.execution.triggers import PeriodicTrigger

__all__ = ["PeriodicBaseline", "periodic_baseline"]


@dataclass(frozen=True, kw_only=True)
class PeriodicBaseline:
    """Periodic sampling that keeps the same tube error as an event-triggered run.

    Attributes
    ----------
    period : float
        The largest period found whose periodic run keeps ``tube_error ≤ target``.
    events : int
        Events of that periodic run (initial sample excluded, like :attr:`Run.n_events`).
    tube_error : float
        Its tube error.
    target : float
        The event-triggered run's tube error.
    ratio : float
        Event-triggered events / periodic events (< 1: the trigger needs fewer).
    evaluations : int
        Periodic runs simulated.
    """

    period: float
    events: int
    tube_error: float
    target: float
    ratio: float
    evaluations: int


def periodic_baseline(
    run: Run,
    rerun: Callable[[Any], Run],
    *,
    rel_tol: float = 1e-3,
    max_evaluations: int = 60,
) -> PeriodicBaseline:
    """The largest sampling period with the same tube error as ``run``, by bisection.

    ``rerun(trigger)`` must simulate the same problem with the given trigger (a
    :class:`~ltlsyn.execution.PeriodicTrigger` with ``eps = run.eps`` is passed); a
    rerun that stops with a :class:`~ltlsyn.exceptions.SimulationError` (a plan step
    that never reaches its exit facet under too slow sampling) counts as failing.
    The bracket starts at ``[p_lo, p_hi]`` with ``p_hi`` the run's duration and
    ``p_lo`` its :attr:`Run.min_interval` (the smallest triggered inter-event time; a
    switch may follow a sample arbitrarily soon), halved until its periodic run keeps the
    tube; the bisection is geometric and stops when ``p_hi/p_lo − 1 < rel_tol``.
    The tube error of periodic sampling need not be monotone in the period, so the
    result is the boundary between a passing and a failing period found by
    bisection — the largest passing period on that path, not necessarily the
    global one.

    Raises
    ------
    SimulationError
        When no period down to ``p_lo / 2**20`` keeps the tube.

    Examples
    --------
    The paper's Example 1, event-triggered, against periodic sampling with its tube:

    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/paper_example1.toml")
    >>> run = ltlsyn.execute(problem)
    >>> base = periodic_baseline(run, lambda trig: ltlsyn.execute(problem, trigger=trig))
    >>> base.tube_error <= run.tube_error, base.events > run.n_events
    (True, True)
    """
    if not rel_tol > 0.0:
        raise TriggerError("periodic_baseline: rel_tol must be > 0")
    target = run.tube_error
    evaluations = 0

    def attempt(period: float) -> Run | None:
        nonlocal evaluations
        evaluations += 1
        try:
            return rerun(PeriodicTrigger(period=period, eps=run.eps))
        except SimulationError:
            return None

    def keeps(trial: Run | None) -> bool:
        return trial is not None and trial.tube_error <= target

    hi = max(run.duration, 1e-12)
    lo = run.min_interval if 0.0 < run.min_interval < math.inf else hi / (run.n_events + 1)
    lo = min(lo, hi)
    good = attempt(lo)
    halvings = 0
    while not keeps(good):
        lo *= 0.5
        halvings += 1
        if halvings > 20:
            raise SimulationError(
                f"periodic_baseline: no period down to {lo:.3g} keeps the tube error ≤ {target:.4g}"
            )
        good = attempt(lo)
    top = attempt(hi)
    if keeps(top):
        lo, good = hi, top
    else:
        while hi / lo - 1.0 > rel_tol and evaluations < max_evaluations:
            mid = math.sqrt(lo * hi)
            trial = attempt(mid)
            if keeps(trial):
                lo, good = mid, trial
            else:
                hi = mid
    assert good is not None  # keeps(good) holds here
    ratio = run.n_events / good.n_events if good.n_events else math.inf
    return PeriodicBaseline(
        period=lo,
        events=good.n_events,
        tube_error=good.tube_error,
        target=target,
        ratio=ratio,
        evaluations=evaluations,
    )
