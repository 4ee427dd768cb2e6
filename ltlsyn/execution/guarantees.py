"""What a run's triggers prove beyond the run (docs/verdicts.md §3 and §4).

The verdict carries a plan's certificates past the end of a run only if the tube
bound holds for all time, and proves a given feedback's settled set with the bound
on ``‖δ‖`` the trigger enforces.  Both depend on the triggers that took the run's
samples, and both are void with transmission delays (the route laws' and the
δ-trigger's bounds are derived without them; a delay-tolerant trigger is made for
the given-feedback path only, and its tube is the state-difference condition's).

Examples
--------
>>> from ltlsyn.execution.triggers import DeltaTrigger, PeriodicTrigger
>>> delta_bound([DeltaTrigger(threshold=0.05)], delays=False)
0.05
>>> tube_proven([PeriodicTrigger(period=0.1)], delays=False)
False
"""

from __future__ import annotations

from collections.abc import Sequence

from ltlsyn.execution.triggers import DeltaTrigger, Trigger

__all__ = ["delta_bound", "tube_proven"]


def delta_bound(triggers: Sequence[Trigger], *, delays: bool) -> float | None:
    """``sup ‖δ‖`` the triggers enforce by construction: δ-triggers only, no delays."""
    if delays or not triggers:
        return None
    thresholds = [t.threshold for t in triggers if isinstance(t, DeltaTrigger)]
    if len(thresholds) != len(triggers):
        return None
    return max(float(x) for x in thresholds)


def tube_proven(triggers: Sequence[Trigger], *, delays: bool) -> bool:
    """Whether every trigger proves the tube bound for all time, without delays.

    A trigger says so by ``proves_tube = True`` (the δ-, dynamic δ-, state-difference
    and κ-triggers); periodic sampling and the oracle do not; constants that are
    estimates (the paper's unit constants, a linearization) prove nothing.
    """
    if delays or not triggers:
        return False
    for trig in triggers:
        if not getattr(trig, "proves_tube", False):
            return False
        if getattr(getattr(trig, "constants", None), "estimated", False):
            return False
    return True
