"""The independent final check of a run (stage 6 of :func:`ltlsyn.solve`): :func:`verify`.

The event-triggered trajectory is monitored on the ORIGINAL regions, every crossing
located on the dense output with a *proven* speed bound (:mod:`.speed`), and the
workspace is monitored too.  The verdict is three-valued (docs/verdicts.md):

1. the monitored prefix is read; if every continuation of it satisfies the
   original formula, the run is ``SATISFIED``; if none does, ``VIOLATED``
   (Spot decides, :func:`~ltlsyn.logic.spot.verdict_after`);
2. otherwise the future is constrained by what is proven about it: the plan's
   certificates (:mod:`.plan_words`) for a synthesized controller, a proven
   invariant set the state settled in (:mod:`.settling`) for a given feedback;
   the verdict over those continuations is satisfied, violated, or
3. ``INCONCLUSIVE``, with the reason.

A trajectory that leaves the workspace is ``VIOLATED`` (the workspace is the
problem's state space; the proofs and the speed bound hold only inside it).  For a
given global feedback the reference trajectory is checked against φ^ε on the robust
regions by the same rule (the feedback is verified, not synthesized).

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> check = verify(problem, ltlsyn.execute(problem))
>>> str(check.status), check.tube_held, str(check.reference_status)
('satisfied', True, 'satisfied')
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlsyn.exceptions import SimulationError
from ltlsyn.execution.runs import Run
from ltlsyn.logic.continuation import Continuation
from ltlsyn.logic.spot.decisions import verdict_after
from ltlsyn.monitor import Membership, Timeline, membership, timeline
from ltlsyn.problem import Problem
from ltlsyn.status import Status
from ltlsyn.verification.settling import NotSettled, Settlement, settle
from ltlsyn.verification.speed import (
    SpeedBound,
    SpeedKind,
    checked_speed,
    fine_grid,
    reference_speed,
    states_speed,
)

__all__ = ["Verification", "TrajectoryVerdict", "verify", "WORKSPACE_MARGIN"]

#: The speed bound is proven over the workspace box widened by this fraction of its
#: extent; the monitor's grid is fine enough that no step can leave the widened box.
WORKSPACE_MARGIN = 0.05

Positions = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, kw_only=True, eq=False)
class TrajectoryVerdict:
    """The verdict on one monitored trajectory.

    Attributes
    ----------
    status : Status
        ``SATISFIED``, ``VIOLATED`` or ``INCONCLUSIVE``.
    reason : str
        What decided it (or why it could not be decided).
    prefix : list of frozenset
        The monitored word (up to the end of the run, or the workspace exit).
    continuation : Continuation
        What is proven about the word after the run.
    timeline : Timeline
    speed : SpeedBound
        The speed bound the crossing search used.
    left_workspace : float or None
        When the trajectory left the workspace, if it did.
    settlement : Settlement or None
        The invariant set the trajectory settled in, when that was proven.
    """

    status: Status
    reason: str
    prefix: list[frozenset[str]]
    continuation: Continuation
    timeline: Timeline
    speed: SpeedBound
    left_workspace: float | None = None
    settlement: Settlement | None = None


@dataclass(frozen=True, kw_only=True, eq=False)
class Verification:
    """The independent final check of a run.

    Attributes
    ----------
    trajectory : TrajectoryVerdict
        The event-triggered trajectory on the ORIGINAL regions against φ.
    tube_held : bool
        ``sup ‖x − x_e‖ ≤ ε`` in the tube coordinates, over the run.
    reference : TrajectoryVerdict or None
        For a given global feedback: its reference on the robust regions against φ^ε.
    cycle : list of frozenset
        The naive periodic part, for comparison: the last simulated lap of the plan's
        cycle, or the final label (the verdict does not use it).
    """

    trajectory: TrajectoryVerdict
    tube_held: bool
    cycle: list[frozenset[str]]
    reference: TrajectoryVerdict | None = None

    @property
    def status(self) -> Status:
        """Violated if anything is or the tube broke; else inconclusive if anything is."""
        statuses = [self.trajectory.status]
        if self.reference is not None:
            statuses.append(self.reference.status)
        if not self.tube_held or Status.VIOLATED in statuses:
            return Status.VIOLATED
        if Status.INCONCLUSIVE in statuses:
            return Status.INCONCLUSIVE
        return Status.SATISFIED

    @property
    def reason(self) -> str:
        """Why the status is what it is."""
        if not self.tube_held:
            return "the tube broke: the event-triggered state left the ε-tube"
        parts = [self.trajectory.reason]
        if self.reference is not None and self.reference.status is not Status.SATISFIED:
            parts.append(f"reference: {self.reference.reason}")
        return "; ".join(parts)

    @property
    def satisfied(self) -> bool:
        """The event-triggered trajectory provably satisfies the formula."""
        return self.trajectory.status is Status.SATISFIED

    @property
    def ok(self) -> bool:
        """Everything proven: formula, tube and (for a given feedback) the reference."""
        return self.status is Status.SATISFIED

    @property
    def prefix(self) -> list[frozenset[str]]:
        """The event-triggered trajectory's monitored word."""
        return self.trajectory.prefix

    @property
    def timeline(self) -> Timeline:
        """The event-triggered trajectory's labels over time."""
        return self.trajectory.timeline

    @property
    def reference_status(self) -> Status | None:
        """The reference's verdict (None without a given feedback)."""
        return None if self.reference is None else self.reference.status


def _dense(run: Run, which: str) -> Callable[[np.ndarray], np.ndarray]:
    """Evaluate the run's ``"states"`` or ``"reference"`` at any times (dense output)."""
    if run.dense is None:
        raise SimulationError("verify: the run carries no dense output to monitor")
    return getattr(run.dense, which)


def _widened(problem: Problem) -> tuple[np.ndarray, float]:
    box = np.array(problem.workspace.bbox, dtype=float)
    margin = WORKSPACE_MARGIN * float(np.max(box[:, 1] - box[:, 0]))
    return np.stack([box[:, 0] - margin, box[:, 1] + margin], axis=1), margin


def _verdict(
    text: str,
    prefix: list[frozenset[str]],
    continuation: Continuation,
) -> tuple[Status, str]:
    alone = verdict_after(text, prefix, Continuation.anything())
    if alone is True:
        return Status.SATISFIED, "every continuation of the monitored prefix satisfies the formula"
    if alone is False:
        return Status.VIOLATED, "no continuation of the monitored prefix satisfies the formula"
    if continuation.is_anything:
        return Status.INCONCLUSIVE, (
            "the monitored prefix decides nothing and nothing is proven about the time after "
            f"the run ({continuation.reason})"
        )
    after = verdict_after(text, prefix, continuation)
    if after is True:
        return Status.SATISFIED, f"the prefix and what is proven after it: {continuation.reason}"
    if after is False:
        return Status.VIOLATED, f"the prefix and what is proven after it: {continuation.reason}"
    return Status.INCONCLUSIVE, (
        f"what is proven after the run ({continuation.reason}) leaves the formula undecided"
    )


def _check_trajectory(
    problem: Problem,
    run: Run,
    positions: Positions,
    regions: Mapping[str, Any],
    formula: str,
    speed: SpeedBound,
    future: Callable[[list[Membership]], Continuation | Settlement | NotSettled],
) -> TrajectoryVerdict:
    t0, t1 = float(run.times[0]), float(run.times[-1])
    _, margin = _widened(problem)
    speed = checked_speed(speed, positions, fine_grid(t0, t1))
    # no grid step may carry the position from the workspace out of the widened box
    step = margin / speed.value if speed.value > 0 else t1 - t0
    n_grid = max(200, int(50 * (t1 - t0)) + 1, int(np.ceil((t1 - t0) / step)) + 1)
    grid = np.linspace(t0, t1, n_grid)
    mems = [membership(name, region) for name, region in sorted(regions.items())]
    tl = timeline(positions, mems, grid, speed=speed.value)
    ws = timeline(positions, [membership("workspace", problem.workspace)], grid, speed=speed.value)
    outside = [t for t, lab in ws.letters() if "workspace" not in lab]
    left = float(outside[0]) if outside else None
    if left is not None:
        return TrajectoryVerdict(
            status=Status.VIOLATED,
            reason=f"the trajectory left the workspace at t = {left:.6g}",
            prefix=tl.word(t0, left),
            continuation=Continuation.anything(),
            timeline=tl,
            speed=speed,
            left_workspace=left,
        )
    prefix = tl.word()
    found = future(mems)
    settlement = None
    if isinstance(found, NotSettled):
        continuation = Continuation.anything(reason=found.reason)
    elif isinstance(found, Settlement):
        settlement = found
        continuation = Continuation.settled(found.constraint, reason=found.describe())
    else:
        continuation = found
    status, reason = _verdict(formula, prefix, continuation)
    if status is Status.SATISFIED and speed.kind is SpeedKind.ESTIMATED:
        status = Status.INCONCLUSIVE
        reason = (
            f"{reason}, but the monitor's speed bound is an estimate ({speed.source}): "
            "a visit between its evaluations cannot be excluded"
        )
    return TrajectoryVerdict(
        status=status,
        reason=reason,
        prefix=prefix,
        continuation=continuation,
        timeline=tl,
        speed=speed,
        settlement=settlement,
    )


def _held_after(run: Run) -> np.ndarray:
    """The samples that may still be held after the run: the last applied and any in flight."""
    t1 = float(run.times[-1])
    arrived = np.flatnonzero(run.arrival_times <= t1)
    first = int(arrived[-1]) if arrived.size else 0
    return run.sample_states[first:]


def verify(
    problem: Problem,
    run: Run,
    *,
    continuation: Continuation | None = None,
    lap_start: float | None = None,
    trigger_bound: float | None = None,
) -> Verification:
    """Monitor a run on the original regions and give the three-valued verdict.

    Parameters
    ----------
    problem : Problem
    run : Run
    continuation : Continuation, optional
        What the plan proves about the word after the run
        (:func:`~ltlsyn.verification.plan_continuation`); for a given feedback the
        settled set is searched instead.
    lap_start : float, optional
        Start of the last simulated lap of the plan's cycle: the naive periodic part
        reported for comparison (default: the final label).
    trigger_bound : float, optional
        A bound on ``‖δ‖`` the trigger enforces; default :attr:`Run.delta_bound`
        (the δ-trigger's ε1, without delays).
    """
    box, _ = _widened(problem)
    states = _dense(run, "states")

    def positions(t: np.ndarray) -> np.ndarray:
        return problem.position(states(t))

    atoms = {name: problem.regions[name] for name in problem.formula.atoms}

    def states_future(mems: list[Membership]) -> Continuation | Settlement | NotSettled:
        if continuation is not None:
            return continuation
        if problem.feedback is None:
            return NotSettled("no plan and no given feedback to prove anything after the run")
        return settle(
            problem,
            run.states[-1],
            held=_held_after(run),
            memberships=mems,
            trigger_bound=trigger_bound if trigger_bound is not None else run.delta_bound,
        )

    trajectory = _check_trajectory(
        problem,
        run,
        positions,
        atoms,
        problem.formula.text,
        states_speed(problem, run, box),
        states_future,
    )
    reference = None
    if problem.feedback is not None:
        ref = _dense(run, "reference")

        def ref_positions(t: np.ndarray) -> np.ndarray:
            return problem.position(ref(t))

        def ref_future(mems: list[Membership]) -> Settlement | NotSettled:
            return settle(
                problem,
                run.reference[-1],
                held=run.reference[-1:],
                memberships=mems,
                continuous=True,
            )

        reference = _check_trajectory(
            problem,
            run,
            ref_positions,
            problem.robust_regions(),
            problem.robust.text,
            reference_speed(problem, run, box),
            ref_future,
        )
    tube_held = bool(run.tube_error <= problem.eps * (1 + 1e-9))
    tl = trajectory.timeline
    t0, t1 = tl.t0, tl.t1
    if lap_start is not None and t0 < lap_start < t1:
        cycle = tl.word(lap_start, t1)
    else:
        cycle = [tl.interval_labels[-1]]
    return Verification(
        trajectory=trajectory,
        tube_held=tube_held,
        cycle=cycle,
        reference=reference,
    )
