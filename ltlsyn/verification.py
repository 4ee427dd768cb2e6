"""The independent final check of a run (stage 5 of :func:`ltlsyn.solve`).

:func:`verify` monitors the event-triggered trajectory on the ORIGINAL regions,
locating every crossing on the dense output (:mod:`ltlsyn.monitor`), checks the
monitored lasso word against the ORIGINAL formula with Spot, and checks the tube.
For a given global feedback it also checks the reference against φ^ε on the robust
regions (the feedback is verified, not synthesized).

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> run = ltlsyn.execute(problem)
>>> check = verify(problem, run)
>>> check.satisfied, check.tube_held, check.reference_robust
(True, True, True)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlsyn.exceptions import SimulationError
from ltlsyn.execution.runs import Run
from ltlsyn.logic.spot.decisions import accepts_word
from ltlsyn.monitor import Timeline, membership, speed_bound, timeline
from ltlsyn.problem import Problem

__all__ = ["Verification", "verify"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Verification:
    """The independent final check of a run.

    Attributes
    ----------
    satisfied : bool
        The monitored word of the event-triggered trajectory, on the original
        regions, satisfies the original formula (Spot's word acceptance).
    tube_held : bool
        ``sup ‖x − x_e‖ ≤ ε`` in the tube coordinates.
    prefix, cycle : list of frozenset
        The monitored lasso word (cycle: the last lap, or the final label repeated).
    periodic_part : str
        How the cycle was chosen.
    timeline : Timeline
        Labels over time with their crossing instants.
    reference_robust : bool or None
        For a given global feedback: its reference trajectory satisfies φ^ε on the
        robust regions (the feedback is verified).
    """

    satisfied: bool
    tube_held: bool
    prefix: list[frozenset[str]]
    cycle: list[frozenset[str]]
    periodic_part: str
    timeline: Timeline
    reference_robust: bool | None = None

    @property
    def ok(self) -> bool:
        """Formula satisfied, tube held, and (for a given feedback) the reference robust."""
        return self.satisfied and self.tube_held and self.reference_robust is not False


def _dense(run: Run, which: str) -> Callable[[np.ndarray], np.ndarray]:
    """Evaluate the run's ``"states"`` or ``"reference"`` at any times (dense output)."""
    if run.dense is None:
        raise SimulationError("verify: the run carries no dense output to monitor")
    return getattr(run.dense, which)


def _monitor(
    positions: Callable[[np.ndarray], np.ndarray], regions: dict[str, Any], t0: float, t1: float
) -> Timeline:
    grid = np.linspace(t0, t1, max(200, int(50 * (t1 - t0)) + 1))
    speed = speed_bound(positions, np.linspace(t0, t1, 20 * grid.size))
    mems = [membership(name, region) for name, region in sorted(regions.items())]
    return timeline(positions, mems, grid, speed=speed)


def verify(problem: Problem, run: Run, *, lap_start: float | None = None) -> Verification:
    """Monitor a run on the original regions and check the original formula (stage 5).

    Parameters
    ----------
    problem : Problem
    run : Run
    lap_start : float, optional
        Start time of the last lap of the plan's cycle: the word from there on is
        the periodic part of the monitored lasso.  Without it (a trajectory that
        settles) the final label is repeated.
    """
    t0, t1 = float(run.times[0]), float(run.times[-1])
    states = _dense(run, "states")

    def positions(t: np.ndarray) -> np.ndarray:
        return problem.position(states(t))

    atoms = {name: problem.regions[name] for name in problem.formula.atoms}
    tl = _monitor(positions, atoms, t0, t1)
    if lap_start is not None and t0 < lap_start < t1:
        prefix, cycle = tl.word(t0, lap_start), tl.word(lap_start, t1)
        how = "the last simulated lap of the plan's cycle, repeated"
    else:
        prefix, cycle = tl.word(), [tl.interval_labels[-1]]
        how = "the final label, repeated (the trajectory settles)"
    satisfied = accepts_word(problem.formula.text, prefix, cycle)
    reference_robust = None
    if problem.feedback is not None:
        reference = _dense(run, "reference")

        def ref_positions(t: np.ndarray) -> np.ndarray:
            return problem.position(reference(t))

        rtl = _monitor(ref_positions, problem.robust_regions(), t0, t1)
        reference_robust = accepts_word(problem.robust.text, rtl.word(), [rtl.interval_labels[-1]])
    tube_held = bool(run.tube_error <= problem.eps * (1 + 1e-9))
    return Verification(
        satisfied=bool(satisfied),
        tube_held=tube_held,
        prefix=prefix,
        cycle=cycle,
        periodic_part=how,
        timeline=tl,
        reference_robust=reference_robust,
    )
