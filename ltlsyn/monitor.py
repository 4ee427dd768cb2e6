"""Monitoring: the labels of a continuous trajectory, with every crossing located.

The last link of the guarantee chain is checked on every run, independently of
the plan: the event-triggered trajectory's labels are read on the ORIGINAL
regions (exact balls and polytopes, not their robust versions, not the cells),
every boundary crossing is located by root finding on the dense output, and the
resulting word is checked against the original formula (by Spot, in
:func:`ltlsyn.logic.accepts_word`).

How no visit is missed: each region has a membership function ``g`` with
``g(x) ≤ 0`` exactly on the closed region and ``|g(x) − g(y)| ≤ ‖x − y‖``
(for a ball ``‖x − c‖ − r``; for a polytope with unit rows ``max_i a_i·x − b_i``).
Along a trajectory whose speed is at most ``V``, ``g(x(t))`` is ``V``-Lipschitz in
time, so on ``[t_i, t_{i+1}]`` its minimum is at least
``(g_i + g_{i+1} − V Δ)/2`` and its maximum at most ``(g_i + g_{i+1} + V Δ)/2``.
An interval where that bound does not rule out a change of label (deeper than
a tolerance :data:`DEPTH_TOLERANCE`) is bisected until it does, or until a sign
change is found and its root located with :func:`scipy.optimize.brentq`.
``V`` is a bound the caller passes: the verdict passes one proven from the model
(:mod:`ltlsyn.verification.speed`); :func:`speed_bound` is an estimate from the
trajectory, used only where nothing is proven (and then said so).

The result is a :class:`Timeline`: the instants where the label changes and the
label on each open interval between them and at each instant (a point of
contact belongs to a closed region).  Its :meth:`Timeline.word` is the sequence
of distinct consecutive letters — enough for stutter-invariant formulas.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ltlsyn.exceptions import SimulationError

__all__ = ["Membership", "membership", "Timeline", "timeline", "speed_bound", "DEPTH_TOLERANCE"]

Positions = Callable[[np.ndarray], np.ndarray]
_MAX_INTERVALS = 2_000_000
#: Visits into (or out of) a region shallower than this (in length units) are not resolved.
DEPTH_TOLERANCE = 1e-9


@dataclass(frozen=True, kw_only=True, eq=False)
class Membership:
    """A region's 1-Lipschitz membership function: ``g(x) ≤ 0`` iff ``x`` is in the region."""

    name: str
    center: np.ndarray | None = None
    radius: float | None = None
    A: np.ndarray | None = None
    b: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.radius is None) == (self.A is None):
            raise SimulationError(f"membership of {self.name}: give a ball or a polytope")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Membership values at the points ``x`` (shape (N, n)); ≤ 0 inside."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if self.radius is not None:
            return np.linalg.norm(x - np.asarray(self.center), axis=1) - self.radius
        assert self.A is not None and self.b is not None  # checked at construction
        return np.max(x @ self.A.T - self.b, axis=1)


def membership(name: str, region: object) -> Membership:
    """The membership function of a region object (a ball, or a polytope ``A x ≤ b``).

    Polytope rows are normalized to unit length here, so ``g`` is 1-Lipschitz.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> g = membership("r", SimpleNamespace(center=[0.0, 0.0], radius=1.0))
    >>> g([[2.0, 0.0], [0.0, 0.5]]).tolist()
    [1.0, -0.5]
    """
    radius = getattr(region, "radius", None)
    if radius is not None:
        center = getattr(region, "center", None)
        if center is None:
            center = region.centre  # type: ignore[attr-defined] # the alias
        return Membership(name=name, center=np.asarray(center, dtype=float), radius=float(radius))
    A = np.asarray(getattr(region, "A"), dtype=float)  # noqa: B009 - any object with A, b
    b = np.asarray(getattr(region, "b"), dtype=float)  # noqa: B009
    norms = np.linalg.norm(A, axis=1)
    return Membership(name=name, A=A / norms[:, None], b=b / norms)


def speed_bound(positions: Positions, t: np.ndarray, *, safety: float = 2.0) -> float:
    """A speed bound along a trajectory from its dense output on a fine grid ``t``.

    The largest difference quotient between consecutive grid times, times
    ``safety``.  This is an estimate, not a proof: a motion that happens to be slow
    at every grid point goes unseen.  The verdict uses the proven bounds of
    :mod:`ltlsyn.verification.speed` and falls back on this only when none exists
    (and reports a "satisfied" that rests on it as inconclusive).
    """
    x = positions(np.asarray(t, dtype=float))
    dt = np.diff(t)
    good = dt > 0
    if not good.any():
        return 0.0
    v = np.linalg.norm(np.diff(x, axis=0), axis=1)[good] / dt[good]
    return float(safety * v.max()) if v.size else 0.0


@dataclass(frozen=True, kw_only=True, eq=False)
class Timeline:
    """Labels of a trajectory over time.

    Attributes
    ----------
    t0, t1 : float
        The monitored time span.
    times : ndarray
        Instants where some region's membership changes, increasing.
    point_labels : tuple of frozenset
        The label at each instant of ``times`` (closed regions: a touching point is inside).
    interval_labels : tuple of frozenset
        ``len(times) + 1`` labels: on ``[t0, times[0])``, between instants, and on
        ``(times[-1], t1]``.
    """

    t0: float
    t1: float
    times: np.ndarray
    point_labels: tuple[frozenset[str], ...]
    interval_labels: tuple[frozenset[str], ...]

    def letters(self) -> list[tuple[float, frozenset[str]]]:
        """``(time, label)`` pairs in order: each interval's label at its start, each instant's."""
        out = [(self.t0, self.interval_labels[0])]
        for k, tk in enumerate(self.times):
            out.append((float(tk), self.point_labels[k]))
            out.append((float(tk), self.interval_labels[k + 1]))
        return out

    def word(self, t_from: float | None = None, t_to: float | None = None) -> list[frozenset[str]]:
        """Letters between two times, consecutive repeats merged (stutter-free)."""
        lo = self.t0 if t_from is None else t_from
        hi = self.t1 if t_to is None else t_to
        pairs = self.letters()
        word: list[frozenset[str]] = []
        for k, (tk, lab) in enumerate(pairs):
            t_next = pairs[k + 1][0] if k + 1 < len(pairs) else self.t1
            if t_next < lo or tk > hi:
                continue
            if not word or word[-1] != lab:
                word.append(lab)
        return word

    def label_at(self, t: float) -> frozenset[str]:
        """The label at time ``t``."""
        k = int(np.searchsorted(self.times, t, side="left"))
        if k < len(self.times) and self.times[k] == t:
            return self.point_labels[k]
        return self.interval_labels[k]


def _crossings(
    mem: Membership,
    positions: Positions,
    grid: np.ndarray,
    values: np.ndarray,
    speed: float,
    tol: float,
) -> list[float]:
    """Instants in the span of ``grid`` where ``mem`` changes sign (≤ 0 vs > 0).

    All unresolved intervals are refined together (one vectorized evaluation of
    the dense output per round).  Visits or excursions shallower than ``tol``
    are not resolved; the speed bound proves every deeper one is found.
    """

    def g(s: float) -> float:
        return float(mem(positions(np.array([s])))[0])

    ta, tb, ga, gb = grid[:-1], grid[1:], values[:-1], values[1:]
    found: list[float] = []
    span = float(grid[-1] - grid[0])
    while ta.size:
        dt = tb - ta
        change = (ga <= 0) != (gb <= 0)
        tiny = dt <= 1e-14 * max(span, 1.0)
        # a sign change whose interval cannot hide a further excursion deeper than tol
        root_here = change & ((speed * dt <= np.abs(ga) + np.abs(gb) + 2 * tol) | tiny)
        for a, b in zip(ta[root_here], tb[root_here], strict=True):
            found.append(float(brentq(g, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps)))
        bound_in = (ga + gb + speed * dt) / 2 <= tol  # inside at both ends, cannot leave
        bound_out = (ga + gb - speed * dt) / 2 > -tol  # outside at both ends, cannot enter
        settled = ~change & (np.where(ga <= 0, bound_in, bound_out) | tiny)
        todo = ~(root_here | settled)
        if todo.sum() > _MAX_INTERVALS:
            k = int(np.flatnonzero(todo)[0])
            raise SimulationError(
                f"monitor: the trajectory grazes region {mem.name} near t = {ta[k]:.9g} for too "
                f"long to resolve its label (more than {_MAX_INTERVALS} intervals at depth "
                f"tolerance {tol:g}); raise the tolerance or check the speed bound {speed:.3g}"
            )
        ta, tb, ga, gb = ta[todo], tb[todo], ga[todo], gb[todo]
        tm = 0.5 * (ta + tb)
        gm = mem(positions(tm)) if tm.size else tm
        ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        ga, gb = np.concatenate([ga, gm]), np.concatenate([gm, gb])
    return sorted(found)


def timeline(
    positions: Positions,
    regions: Sequence[Membership] | Mapping[str, Membership],
    t: np.ndarray,
    *,
    speed: float,
    tol: float = DEPTH_TOLERANCE,
) -> Timeline:
    """Labels of ``positions(t)`` over the span of the grid ``t``, every crossing located.

    Parameters
    ----------
    positions : callable
        ``positions(times) -> (N, n)`` evaluates the trajectory (dense output) at times.
    regions : sequence or mapping of Membership
        The ORIGINAL regions.
    t : ndarray
        An increasing grid covering the span; it only seeds the search (every
        interval is refined until the speed bound rules out a missed visit).
    speed : float
        Upper bound on ``‖d positions/dt‖`` over the span (see :func:`speed_bound`).
    tol : float
        Visits into a region (or excursions out of it) shallower than this are not
        resolved; every deeper one is found.

    Examples
    --------
    A point moving right at unit speed through the unit ball around (2, 0):

    >>> from types import SimpleNamespace
    >>> g = membership("r", SimpleNamespace(center=[2.0, 0.0], radius=1.0))
    >>> tl = timeline(lambda s: np.stack([s, 0 * s], axis=-1), [g], np.linspace(0, 4, 3), speed=1.0)
    >>> tl.times.round(12).tolist(), [sorted(w) for w in tl.word()]
    ([1.0, 3.0], [[], ['r'], []])
    """
    mems = list(regions.values()) if isinstance(regions, Mapping) else list(regions)
    grid = np.asarray(t, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0):
        raise SimulationError("timeline: the time grid must be increasing with at least 2 points")
    if not np.isfinite(speed) or speed < 0:
        raise SimulationError(f"timeline: speed bound {speed} must be finite and ≥ 0")
    X = positions(grid)
    events: list[tuple[float, str]] = []
    start = frozenset(m.name for m in mems if m(X[0])[0] <= 0)
    for mem in mems:
        found = _crossings(mem, positions, grid, mem(X), speed, tol)
        events.extend((tc, mem.name) for tc in found)
    events.sort()
    times: list[float] = []
    points: list[frozenset[str]] = []
    intervals = [start]
    current = set(start)
    k = 0
    while k < len(events):
        tc = events[k][0]
        toggled: list[str] = []
        while k < len(events) and events[k][0] - tc <= 1e-12:
            toggled.append(events[k][1])
            k += 1
        before = set(current)
        for name in toggled:
            current ^= {name}
        if current == before:  # entered and left at one instant: a touch
            touch = before | {n for n in toggled}
            times.append(tc)
            points.append(frozenset(touch))
            intervals.append(frozenset(current))
            continue
        times.append(tc)
        points.append(frozenset(before | current))  # on the boundary: in the closed regions
        intervals.append(frozenset(current))
    return Timeline(
        t0=float(grid[0]),
        t1=float(grid[-1]),
        times=np.array(times),
        point_labels=tuple(points),
        interval_labels=tuple(intervals),
    )
