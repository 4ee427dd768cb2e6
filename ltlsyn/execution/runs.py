"""The result of an event-triggered simulation, and the periodic-sampling comparison.

:class:`Run` holds what :func:`ltlsyn.execution.simulate` and
:func:`ltlsyn.execution.simulate_plan` produce: the trajectories (dense enough to
redraw the paper's figures), the samples (events) with their kinds and delays, the
law switches, and the summary figures — number of events (the sample at the start
is counted separately), minimum and mean inter-event time, and the tube error
``sup_t ‖x(t) − x_e(t)‖`` in the coordinates the guarantee is about.

:func:`periodic_baseline` answers "how many samples would periodic sampling need
for the same tube error?" by bisection on the period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from ltlsyn.exceptions import SimulationError

__all__ = [
    "SAMPLE_KINDS",
    "DenseTrajectory",
    "HandoverKind",
    "LegRecord",
    "Run",
]

#: Kinds of samples: the one at the start, those the trigger asked for, those a law
#: switch forced, and those taken when a delayed sample arrived and the trigger was
#: already due (the trigger cannot fire while a sample is in flight).
SAMPLE_KINDS = ("initial", "trigger", "switch", "late")


class HandoverKind(StrEnum):
    """How an executed route segment ended (docs/route_laws.md, "Hand-over").

    ``ENTRY``: the event-triggered state entered one of the next segment's entry
    cells (the reference restarts at it).  ``FALLBACK``: the reference may have
    crossed the segment's exit facet (the reference restarts at the nearest point of
    the next segment's entry cells).  ``REFERENCE``: the reference crossed the exit
    facet (the oracle trigger's generator knows it).  ``STAY``: a stay is over.
    ``END``: the last segment of the run.

    Examples
    --------
    >>> HandoverKind("entry") is HandoverKind.ENTRY
    True
    """

    ENTRY = "entry"
    FALLBACK = "fallback"
    REFERENCE = "reference"
    STAY = "stay"
    END = "end"


@dataclass(frozen=True, eq=False)
class DenseTrajectory:
    """The integrator's dense output of a run, segment by segment.

    ``segments[i] = (t0, t1, sol)`` with ``sol`` a :class:`scipy.integrate.OdeSolution`
    of the augmented state ``(x, x_e, …)`` on ``[t0, t1]`` (its first ``2n``
    components are used).  Evaluation is
    right-continuous at a segment boundary (a law switch restarts the reference
    there; the event-triggered state is continuous).

    Examples
    --------
    >>> from scipy.integrate import solve_ivp
    >>> sol = solve_ivp(lambda t, z: -z, (0, 1), [1.0, 2.0], dense_output=True, rtol=1e-10)
    >>> dense = DenseTrajectory(((0.0, 1.0, sol.sol),), n=1)
    >>> dense.states([0.5]).round(6).tolist()
    [[1.213061]]
    """

    segments: tuple[tuple[float, float, Any], ...]
    n: int

    def __call__(self, t: Any) -> np.ndarray:
        """Augmented states ``(x, x_e)`` at the times ``t``, shape ``(N, 2n)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        starts = np.array([seg[0] for seg in self.segments])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((t.size, 2 * self.n))
        # group the query times by segment in one (stable) sort: linear in the queries
        # for sorted times, instead of one mask over all queries per segment
        order = np.argsort(idx, kind="stable")
        cuts = np.flatnonzero(np.diff(idx[order])) + 1
        for sel in np.split(order, cuts):
            if sel.size == 0:
                continue
            t0, t1, sol = self.segments[int(idx[sel[0]])]
            values = np.asarray(sol(np.clip(t[sel], t0, t1)))
            out[sel] = values.reshape(values.shape[0], -1)[: 2 * self.n].T
        return out

    def states(self, t: Any) -> np.ndarray:
        """Event-triggered states ``x_e`` at the times ``t``."""
        return self(t)[:, self.n :]

    def reference(self, t: Any) -> np.ndarray:
        """Reference states ``x`` at the times ``t``."""
        return self(t)[:, : self.n]


def _frozen(values: Any, name: str, *, ndim: int) -> np.ndarray:
    arr = np.array(values, dtype=float, copy=True)
    if arr.ndim != ndim:
        raise SimulationError(f"Run: {name} has {arr.ndim} dimensions, expected {ndim}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, kw_only=True)
class LegRecord:
    """One stretch under a single law: a plan step, or the whole run of a global law.

    Attributes
    ----------
    index : int
        Position in the executed sequence (plan steps unrolled over the laps).
    start, end : float
        Times the leg began and ended.
    cell, next_cell, transition : int or None
        The plan step's cells and FTS transition (None for a global law).
    exited : bool
        True when the leg ended by crossing its exit facet.
    trigger : str
        The trigger used on this leg (thresholds differ per law).
    segment : int or None
        For a segmented plan: the segment executed (its index in the plan).
    cells : tuple of int
        For a segment: the route its law certifies.
    start_cell : int or None
        For a segment: the cell the reference (re)started in (a route cell or a feeder).
    restart_offset : float
        For a segment: ``‖reference − x_e‖`` at the restart (0 when the reference
        restarted at ``x_e`` itself).
    handover : HandoverKind or None
        For a segment: how it ended.
    reference_cell : int or None
        For a segment: the cell the reference was in when it ended.
    """

    index: int
    start: float
    end: float
    cell: int | None = None
    next_cell: int | None = None
    transition: int | None = None
    exited: bool = False
    trigger: str = ""
    segment: int | None = None
    cells: tuple[int, ...] = ()
    start_cell: int | None = None
    restart_offset: float = 0.0
    handover: HandoverKind | None = None
    reference_cell: int | None = None


@dataclass(frozen=True, kw_only=True, eq=False)
class Run:
    """An event-triggered simulation: trajectories, samples, switches and figures.

    Attributes
    ----------
    times : ndarray, shape (N,)
        Non-decreasing time grid (the dense-output re-check grid of every
        segment).  At a law switch the reference restarts from the event-triggered
        state, so a switch time appears twice: end of the old leg, start of the new.
    reference, states : ndarray, shape (N, n)
        Reference (continuous feedback) and event-triggered states.
    tube_errors : ndarray, shape (N,)
        ``‖φ(x) − φ(x_e)‖`` in the tube coordinates ``φ`` (:attr:`tube_coordinates`).
    tube_coordinates : str
        ``"state"`` or ``"look-ahead point"`` (the unicycle), what the tube is about.
    sample_times, sample_states : ndarray
        The samples sent, the one at the start first.
    sample_kinds : tuple of str
        One of :data:`SAMPLE_KINDS` per sample.
    arrival_times : ndarray
        When each sample reached the controller (``= sample_times`` without delays).
    legs : tuple of LegRecord
        The laws executed, in order.
    trigger : str
        Description of the trigger (the first leg's, for a plan).
    eps : float or None
        The tube radius the trigger was designed for, when known.
    dense : DenseTrajectory or None
        The integrator's dense output, to evaluate the trajectories at any time
        (the monitor locates region crossings on it).
    recovered_events : int
        Events ``solve_ivp`` missed (a sign change inside one step) that the re-check
        grid found and located on the dense output.
    held_inputs : ndarray or None, shape (K, m)
        Every input the controller held, in the order applied (the monitor's proven
        speed bound ranges over them, docs/verdicts.md).
    delta_bound : float or None
        ``sup_t ‖δ(t)‖`` enforced by construction: the largest threshold ε1 when every
        sample was taken by a δ-trigger and there were no delays (docs/verdicts.md §4).
    tube_proven : bool
        Every trigger of the run proves the tube bound beyond the run (not periodic
        sampling, not the oracle, no estimated constants; docs/verdicts.md §3).
    """

    times: np.ndarray
    reference: np.ndarray
    states: np.ndarray
    tube_errors: np.ndarray
    tube_coordinates: str
    sample_times: np.ndarray
    sample_states: np.ndarray
    sample_kinds: tuple[str, ...]
    arrival_times: np.ndarray
    legs: tuple[LegRecord, ...]
    trigger: str
    eps: float | None = None
    recovered_events: int = 0
    dense: DenseTrajectory | None = field(default=None, repr=False)
    held_inputs: np.ndarray | None = field(default=None, repr=False)
    delta_bound: float | None = None
    tube_proven: bool = False

    def __repr__(self) -> str:
        return (
            f"Run({self.n_samples} samples over [{self.times[0]:.4g}, {self.times[-1]:.4g}], "
            f"tube error {self.tube_error:.4g}, {self.trigger})"
        )

    def __post_init__(self) -> None:
        for name, ndim in (
            ("times", 1),
            ("reference", 2),
            ("states", 2),
            ("tube_errors", 1),
            ("sample_times", 1),
            ("sample_states", 2),
            ("arrival_times", 1),
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name), name, ndim=ndim))
        n_points = self.times.size
        if self.reference.shape != self.states.shape or self.reference.shape[0] != n_points:
            raise SimulationError("Run: times, reference and states must have one row per time")
        if self.tube_errors.size != n_points:
            raise SimulationError("Run: tube_errors needs one value per time")
        kinds = tuple(self.sample_kinds)
        if not (
            len(kinds)
            == self.sample_times.size
            == self.arrival_times.size
            == self.sample_states.shape[0]
        ):
            raise SimulationError("Run: one kind, state and arrival time per sample")
        if not kinds or kinds[0] != "initial" or any(k not in SAMPLE_KINDS for k in kinds):
            raise SimulationError(
                f"Run: sample kinds must start with 'initial', be in {SAMPLE_KINDS}"
            )
        object.__setattr__(self, "sample_kinds", kinds)
        object.__setattr__(self, "legs", tuple(self.legs))

    @property
    def n_events(self) -> int:
        """Samples after the initial one (triggered, forced by switches, late)."""
        return self.sample_times.size - 1

    @property
    def n_samples(self) -> int:
        """All samples, the initial one included."""
        return self.sample_times.size

    @property
    def event_times(self) -> np.ndarray:
        """Times of the events (the initial sample excluded)."""
        return self.sample_times[1:]

    @property
    def switch_times(self) -> np.ndarray:
        """Times at which a new law took over."""
        return np.array([leg.start for leg in self.legs[1:]])

    @property
    def delays(self) -> np.ndarray:
        """``Δ_k`` of every sample."""
        return self.arrival_times - self.sample_times

    @property
    def inter_event_times(self) -> np.ndarray:
        """Differences of consecutive sample times."""
        return np.diff(self.sample_times)

    @property
    def min_interval(self) -> float:
        """Smallest inter-event time ending in a triggered (or late) sample; inf if none.

        Intervals ending in a sample forced by a law switch are left out: a facet
        crossing may follow a triggered sample arbitrarily soon, which says nothing
        about Zeno behaviour of the trigger.
        """
        kinds = np.array(self.sample_kinds[1:])
        gaps = self.inter_event_times[(kinds == "trigger") | (kinds == "late")]
        return float(gaps.min()) if gaps.size else math.inf

    @property
    def mean_interval(self) -> float:
        """Mean of all inter-event times (inf without events)."""
        gaps = self.inter_event_times
        return float(gaps.mean()) if gaps.size else math.inf

    @property
    def tube_error(self) -> float:
        """``sup_t ‖φ(x(t)) − φ(x_e(t))‖`` over :attr:`times`."""
        return float(self.tube_errors.max()) if self.tube_errors.size else 0.0

    @property
    def final_state(self) -> np.ndarray:
        """The event-triggered state at the end."""
        return self.states[-1]

    @property
    def duration(self) -> float:
        """Simulated time."""
        return float(self.times[-1] - self.times[0])

    def summary(self) -> dict[str, Any]:
        """The summary figures as a JSON-ready dict."""
        return {
            "trigger": self.trigger,
            "eps": self.eps,
            "events": self.n_events,
            "samples": self.n_samples,
            "trigger_events": self.sample_kinds.count("trigger"),
            "switch_events": self.sample_kinds.count("switch"),
            "late_events": self.sample_kinds.count("late"),
            "min_interval": self.min_interval,
            "mean_interval": self.mean_interval,
            "tube_error": self.tube_error,
            "tube_coordinates": self.tube_coordinates,
            "duration": self.duration,
            "legs": len(self.legs),
            "recovered_events": self.recovered_events,
            "max_delay": float(self.delays.max()) if self.delays.size else 0.0,
        }
