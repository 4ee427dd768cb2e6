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

__all__ = ["PeriodicBaseline", "periodic_baseline", "tube_limit"]


@dataclass(frozen=True, kw_only=True)
class PeriodicBaseline:
    """Periodic sampling that keeps the same tube error as an event-triggered run.

    Attributes
    ----------
    period : float
        The largest period found whose periodic run keeps ``tube_error ≤ target``.
    failing_period : float
        The period just above it (within a factor ``1 + rel_tol``) whose run breaks
        that tube (``inf`` when every period up to the run's duration keeps it).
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
    confirmed : bool
        Whether the reported run (its period, events and tube error) is at the full
        tolerance; False when the screen's verdicts on both sides of the boundary
        were clear of the target and stand (see :func:`periodic_baseline`).
    """

    period: float
    failing_period: float
    events: int
    tube_error: float
    target: float
    ratio: float
    evaluations: int
    screening: int = 0
    confirmed: bool = True


def periodic_baseline(
    run: Run,
    rerun: Callable[[Any], Run],
    *,
    screen: Callable[[Any], Run] | None = None,
    confidence: float | None = None,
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
    and jumps to ``p · target / e(p)`` (at least a factor ``1 + rel_tol``, at most 4;
    the tube error of periodic sampling grows about like ``p^k``, ``k ≥ 1``, so one
    such jump usually crosses the boundary) until a passing period ``p_lo`` (tube
    error ≤ the run's) and a failing one ``p_hi`` bracket the answer.  It then
    narrows the bracket by regula falsi on ``log e(p)`` against ``log p``, each
    guess followed by a probe a factor ``1 + rel_tol`` beside it (towards the
    bracket's far end), until ``p_hi / p_lo − 1 < rel_tol`` (the count is then within
    about ``rel_tol`` of the boundary's).  The tube error need not be monotone in the
    period, so the result is the boundary between a passing and a failing period on
    that path, not necessarily the largest passing period.

    ``screen``, when given, is a cheaper simulation of the same problem (a looser
    solver tolerance): the bracket is found and narrowed with it.  With a
    ``confidence`` (the relative margin by which a screened tube error must clear
    the target for its verdict to stand, measured for that screen: the pipeline's
    1e-5 screen has :data:`SCREEN_CONFIDENCE`), when both sides of the boundary are
    that clear (after at most one more screened run at the bracket's far end), the
    screened run is reported (``confirmed`` is False).  Otherwise the answer is
    simulated by ``rerun``: if that run does not keep the tube, the period steps down by factors
    ``1 + rel_tol`` (``rerun`` each time) until one does, and ``(1 + rel_tol)`` times
    the answer is simulated by ``rerun`` too: if it keeps the tube after all, the
    period steps up (at most 4 times each way; then the search is redone with
    ``rerun``).  Then both sides of the reported boundary are full-tolerance runs,
    and the reported period, count and tube error are ``rerun``'s.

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
    goal = run.tube_error
    target = tube_limit(run)  # what a periodic run must keep (the run's, up to round-off)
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
    lo, found, hi, e_hi = _boundary(
        lambda p: attempt(p, probe, key),
        target=target,
        start=min(duration / max(run.n_samples, 1), duration),
        duration=duration,
        rel_tol=rel_tol,
        budget=max_evaluations,
    )
    confirmed = screen is None
    margin = confidence if confidence is not None else math.inf
    if (
        screen is not None
        and confidence is not None
        and not _clear(found.tube_error, e_hi, target, margin)
    ):
        # one more screened run at the bracket's far end (still within rel_tol of the
        # other side) may make the ambiguous side clear, which costs far less than
        # confirming both sides at full tolerance
        if found.tube_error > target * (1.0 - margin) and math.isfinite(hi):
            trial, err = attempt(hi / (1.0 + rel_tol), screen, "screen")
            if trial is not None and err <= target * (1.0 - margin):
                lo, found = hi / (1.0 + rel_tol), trial
        elif e_hi < target * (1.0 + margin):
            trial, err = attempt(lo * (1.0 + rel_tol), screen, "screen")
            if err >= target * (1.0 + margin):
                hi, e_hi = lo * (1.0 + rel_tol), err
    if screen is not None and not _clear(found.tube_error, e_hi, target, margin):
        found = None
        for _ in range(4):
            trial, err = attempt(lo, rerun, "full")
            if err <= target:
                found = trial
                break
            lo /= 1.0 + rel_tol
        climbed = 0
        while found is not None and climbed < 4:  # the boundary's failing side, at full tolerance
            hi = lo * (1.0 + rel_tol)
            trial, err = attempt(hi, rerun, "full")
            if err > target:
                break
            lo, found, climbed = hi, trial, climbed + 1
        if found is not None and climbed == 4:
            found = None  # the screen erred low all along: search again with full runs
        if found is None:  # the screening runs misled the search: search with full runs
            lo, found, hi, _ = _boundary(
                lambda p: attempt(p, rerun, "full"),
                target=target,
                start=lo,
                duration=duration,
                rel_tol=rel_tol,
                budget=max_evaluations,
            )
        confirmed = True
    assert found is not None
    ratio = run.n_events / found.n_events if found.n_events else math.inf
    return PeriodicBaseline(
        period=lo,
        failing_period=hi,
        events=found.n_events,
        tube_error=found.tube_error,
        target=goal,
        ratio=ratio,
        evaluations=counts["full"],
        screening=counts["screen"],
        confirmed=confirmed,
    )


def tube_limit(run: Run) -> float:
    """The tube error a periodic run must keep to match ``run``: its own, up to round-off.

    ``tube_error · (1 + 10⁻⁹) + 10⁻¹² ε``: a run whose error is round-off (a law whose
    held input never errs) is matched by periodic runs with round-off errors too.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> tube_limit(SimpleNamespace(tube_error=0.0, eps=0.1))
    1e-13
    """
    return float(run.tube_error) * (1.0 + 1e-9) + 1e-12 * float(run.eps or 0.0)


#: With the pipeline's screen (``rtol = 1e-5``), a screened verdict on a period
#: stands, unrerun, when its tube error is this far (relative to the target) on its
#: side of the target: more than five times the
#: largest change of the tube error between the screening and the full tolerance
#: measured near the target on the shipped models, 9.3e-4 (``python -m
#: benchmarks.baseline``; docs/route_laws.md §8).
SCREEN_CONFIDENCE = 5e-3


def _clear(e_pass: float, e_fail: float, target: float, margin: float) -> bool:
    """Whether both sides of the screened boundary are ``margin`` (relative) clear."""
    return e_pass <= target * (1.0 - margin) and e_fail >= target * (1.0 + margin)


def _jump(period: float, err: float, target: float, rel_tol: float, streak: int = 0) -> float:
    """The next period to try from one on the wrong side of the boundary.

    Periodic sampling's tube error grows about like ``p^k`` with ``k ≥ 1`` (the
    held input errs linearly in the time since the sample), so ``p · target / e(p)``
    lies across the boundary from ``p``: one step brackets it when that holds.  The
    step is at most a factor 4, and at least ``(1 + rel_tol)^(2^streak)`` after
    ``streak`` tries that stayed on the same side: ``1 + rel_tol`` at first, then
    gently more (an error that hardly depends on the period, e.g. a law whose held
    input never errs, would otherwise creep); a failed run (``e = inf``) halves the
    period.
    """
    if not math.isfinite(err):
        return 0.5 * period
    if err <= 0.0:
        return 4.0 * period
    least = min((1.0 + rel_tol) ** (2.0**streak), 4.0)
    factor = target / err
    if factor >= 1.0:
        factor = min(max(factor, least), 4.0)
    else:
        factor = max(min(factor, 1.0 / least), 0.25)
    return factor * period


def _boundary(
    attempt: Callable[[float], tuple[Run | None, float]],
    *,
    target: float,
    start: float,
    duration: float,
    rel_tol: float,
    budget: int,
) -> tuple[float, Run, float, float]:
    """Bracket and narrow the passing/failing boundary (see :func:`periodic_baseline`).

    Returns the passing period, its run, and the failing period just above it with
    its tube error (``inf`` and ``inf`` when every period up to the run's duration
    passes).
    """
    evaluations = 1
    trial, err = attempt(start)
    lo = hi = start
    good, e_lo, e_hi = None, math.nan, math.inf
    if err <= target:
        good, e_lo = trial, err
        hi = math.inf
        while hi == math.inf and lo < duration:
            cand = min(_jump(lo, err, target, rel_tol, evaluations - 1), duration)
            trial, err = attempt(cand)
            evaluations += 1
            if err <= target:
                lo, good, e_lo = cand, trial, err
            else:
                hi, e_hi = cand, err
    else:
        e_hi = err
        steps = 0
        while good is None:
            lo = _jump(lo, err, target, rel_tol, steps)
            steps += 1
            if steps > 40 or lo < start * 2.0**-20:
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
    probe = 0  # after a guess: +1 probe just above a passing one, -1 just below a failing one
    while hi < math.inf and hi / lo - 1.0 > rel_tol and evaluations < budget:
        if probe > 0:
            cand = lo * (1.0 + rel_tol)
        elif probe < 0:
            cand = hi / (1.0 + rel_tol)
        else:
            cand = math.sqrt(lo * hi)
            if 0 < e_lo < target < e_hi < math.inf and e_hi > e_lo:
                slope = (math.log(e_hi) - math.log(e_lo)) / (math.log(hi) - math.log(lo))
                guess = math.exp(math.log(lo) + (math.log(target) - math.log(e_lo)) / slope)
                pad = math.sqrt(1.0 + rel_tol)
                cand = min(max(guess, lo * pad), hi / pad)
        trial, err = attempt(cand)
        evaluations += 1
        if err <= target:
            lo, good, e_lo = cand, trial, err
        else:
            hi, e_hi = cand, err
        probe = 0 if probe else (1 if err <= target else -1)
    assert good is not None  # a passing period was found above
    return lo, good, hi, e_hi
