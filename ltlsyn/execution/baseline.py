"""The periodic-sampling comparison: how many samples periodic sampling needs for the same tube.

:func:`periodic_baseline` answers "how many samples would periodic sampling need
for the same tube error?" by bisection on the period.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ltlsyn.exceptions import SimulationError, TriggerError, TubeLimitError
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
        Periodic runs simulated at the run's own solver tolerance.
    screening : int
        Cheaper periodic runs that located the boundary (0 without ``screen``).
    """

    period: float
    events: int
    tube_error: float
    target: float
    ratio: float
    evaluations: int
    screening: int = 0


def periodic_baseline(
    run: Run,
    rerun: Callable[[Any], Run],
    *,
    screen: Callable[[Any], Run] | None = None,
    rel_tol: float = 0.02,
    max_evaluations: int = 24,
) -> PeriodicBaseline:
    """The largest sampling period with the same tube error as ``run``.

    ``rerun(trigger)`` must simulate the same problem with the given trigger (a
    :class:`~ltlsyn.execution.PeriodicTrigger` with ``eps = run.eps`` is passed); a
    rerun that stops with a :class:`~ltlsyn.exceptions.SimulationError` (a plan step
    that never reaches its exit facet under too slow sampling) counts as failing; one
    that stops with a :class:`~ltlsyn.exceptions.TubeLimitError` (run with
    ``SimulationOptions.tube_limit`` = the run's tube error, it stops once it breaks
    that tube) fails with the error it reached.

    The search starts at the run's mean inter-sample time ``p₀ = duration / samples``
    and steps by factors of 2 until a passing period ``p_lo`` (tube error ≤ the
    run's) and a failing one ``p_hi`` bracket the answer.  It then narrows the
    bracket by regula falsi on ``log e(p)`` against ``log p`` (the tube error of
    periodic sampling grows about like a power of the period), falling back to the
    geometric midpoint when a step would not shrink the bracket by a quarter or a
    run fails, until ``p_hi / p_lo − 1 < rel_tol`` (the count is then within about
    ``rel_tol`` of the boundary's).  The tube error need not be monotone in the
    period, so the result is the boundary between a passing and a failing period on
    that path, not necessarily the largest passing period.

    ``screen``, when given, is a cheaper simulation of the same problem (a looser
    solver tolerance): the bracket is found and narrowed with it, and only the
    answer is simulated by ``rerun``.  If that run does not keep the tube, the
    period steps down by factors ``1 + rel_tol`` (``rerun`` each time) until one
    does, and ``(1 + rel_tol)`` times the answer is simulated by ``rerun`` too: if it
    keeps the tube after all, the period steps up (at most 4 times each way; then
    the search is redone with ``rerun``).  So both sides of the reported boundary
    are full-tolerance runs, and the reported period, count and tube error are
    ``rerun``'s.

    Raises
    ------
    SimulationError
        When no period down to ``p₀ / 2**20`` keeps the tube.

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
    counts = {"full": 0, "screen": 0}
    duration = max(run.duration, 1e-12)

    def attempt(period: float, sim: Callable[[Any], Run], key: str) -> tuple[Run | None, float]:
        counts[key] += 1
        try:
            trial = sim(PeriodicTrigger(period=period, eps=run.eps))
        except TubeLimitError as stop:  # a run told to stop once it broke the tube
            return None, stop.tube_error
        except SimulationError:
            return None, math.inf
        return trial, trial.tube_error

    probe = screen if screen is not None else rerun
    key = "screen" if screen is not None else "full"
    found: Run | None
    lo, found = _boundary(
        lambda p: attempt(p, probe, key),
        target=target,
        start=min(duration / max(run.n_samples, 1), duration),
        duration=duration,
        rel_tol=rel_tol,
        budget=max_evaluations,
    )
    if screen is not None:
        found = None
        for _ in range(4):
            trial, err = attempt(lo, rerun, "full")
            if err <= target:
                found = trial
                break
            lo /= 1.0 + rel_tol
        climbed = 0
        while found is not None and climbed < 4:  # the boundary's failing side, at full tolerance
            trial, err = attempt(lo * (1.0 + rel_tol), rerun, "full")
            if err > target:
                break
            lo, found, climbed = lo * (1.0 + rel_tol), trial, climbed + 1
        if found is not None and climbed == 4:
            found = None  # the screen erred low all along: search again with full runs
        if found is None:  # the screening runs misled the search: search with full runs
            lo, found = _boundary(
                lambda p: attempt(p, rerun, "full"),
                target=target,
                start=lo,
                duration=duration,
                rel_tol=rel_tol,
                budget=max_evaluations,
            )
    assert found is not None
    ratio = run.n_events / found.n_events if found.n_events else math.inf
    return PeriodicBaseline(
        period=lo,
        events=found.n_events,
        tube_error=found.tube_error,
        target=target,
        ratio=ratio,
        evaluations=counts["full"],
        screening=counts["screen"],
    )


def _boundary(
    attempt: Callable[[float], tuple[Run | None, float]],
    *,
    target: float,
    start: float,
    duration: float,
    rel_tol: float,
    budget: int,
) -> tuple[float, Run]:
    """Bracket and narrow the passing/failing boundary (see :func:`periodic_baseline`)."""
    evaluations = 1
    trial, err = attempt(start)
    lo = hi = start
    good, e_lo, e_hi = None, math.nan, math.nan
    if err <= target:
        good, e_lo = trial, err
        hi = math.inf
        while hi == math.inf and lo < duration:
            cand = min(2.0 * lo, duration)
            trial, err = attempt(cand)
            evaluations += 1
            if err <= target:
                lo, good, e_lo = cand, trial, err
            else:
                hi, e_hi = cand, err
    else:
        e_hi = err
        halvings = 0
        while good is None:
            lo *= 0.5
            halvings += 1
            if halvings > 20:
                raise SimulationError(
                    f"periodic_baseline: no period down to {lo:.3g} keeps the tube error "
                    f"≤ {target:.4g}"
                )
            trial, err = attempt(lo)
            evaluations += 1
            if err <= target:
                good, e_lo = trial, err
            else:
                hi, e_hi = lo, err
    while hi < math.inf and hi / lo - 1.0 > rel_tol and evaluations < budget:
        mid = math.sqrt(lo * hi)
        if 0 < e_lo < target < e_hi < math.inf:
            slope = (math.log(e_hi) - math.log(e_lo)) / (math.log(hi) - math.log(lo))
            guess = math.exp(math.log(lo) + (math.log(target) - math.log(e_lo)) / slope)
            width = math.log(hi / lo)
            if math.log(guess / lo) > 0.25 * width and math.log(hi / guess) > 0.25 * width:
                mid = guess
        trial, err = attempt(mid)
        evaluations += 1
        if err <= target:
            lo, good, e_lo = mid, trial, err
        else:
            hi, e_hi = mid, err
    assert good is not None  # a passing period was found above
    return lo, good
