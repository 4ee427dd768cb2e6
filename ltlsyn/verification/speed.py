"""Proven bounds on how fast a monitored trajectory moves: :func:`states_speed`.

The monitor (:mod:`ltlsyn.monitor`) finds every visit deeper than 10⁻⁹ between its
evaluations *given* a bound ``V`` on the speed of the monitored position.  The bound
is proven here from the model, never read off the trajectory:

* the unicycle: its centre moves at ``|v|``, at most the largest ``|v|`` the
  controller held;
* affine dynamics ``A x + B u + c``: ``A x`` is enclosed exactly over the box
  (``A·mid ± |A|·half-width``), and ``B u`` is evaluated at every input the
  controller held (between samples the input is one of them);
* input-affine dynamics given by expressions: the interval extension of ``f0`` and
  of ``f`` over the box and the time span (:mod:`ltlsyn.io.enclosure`), times each
  held input; for the continuous-feedback reference, the closed loop
  ``f0 + f γ`` enclosed over the box.

A bound over a box holds while the trajectory stays in it; the verdict therefore
also monitors the workspace (docs/verdicts.md, "Speed bound").  Dynamics without
any of these (Python callables) get the old estimate — twice the largest speed
seen on a fine grid — marked :attr:`SpeedKind.ESTIMATED`, and a "satisfied"
verdict that rests on it is reported as inconclusive.

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> run = ltlsyn.execute(problem)
>>> bound = states_speed(problem, run, problem.workspace.bbox)
>>> bound.kind is SpeedKind.PROVEN, bound.value > 0
(True, True)
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from abstraction.dynamics.systems import Affine, InputAffine, Unicycle
from ltlsyn.execution.runs import Run
from ltlsyn.monitor import speed_bound
from ltlsyn.problem import Problem

__all__ = [
    "SpeedKind",
    "SpeedBound",
    "states_speed",
    "reference_speed",
    "checked_speed",
    "fine_grid",
]


class SpeedKind(enum.StrEnum):
    """Whether a speed bound is proven from the model or estimated from the trajectory."""

    PROVEN = "proven"
    ESTIMATED = "estimated"


@dataclass(frozen=True, kw_only=True)
class SpeedBound:
    """A bound on the speed of the monitored position, and where it comes from.

    Examples
    --------
    >>> SpeedBound(value=2.0, kind=SpeedKind.PROVEN, source="unicycle").value
    2.0
    """

    value: float
    kind: SpeedKind
    source: str


def _magnitude(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.maximum(np.abs(lo), np.abs(hi))


def _times_input(
    f_lo: np.ndarray, f_hi: np.ndarray, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure of ``f u`` for ``f`` in ``[f_lo, f_hi]`` (n, m) and a fixed ``u`` (m,)."""
    a, b = f_lo * u, f_hi * u
    return np.minimum(a, b).sum(axis=1), np.maximum(a, b).sum(axis=1)


def _norm_of_box(lo: np.ndarray, hi: np.ndarray, k: int) -> float:
    """Largest Euclidean norm of the first ``k`` components over a box (outward-safe).

    A NaN end (``inf · 0`` of an unbounded enclosure) counts as unbounded.
    """
    mag = _magnitude(lo[:k], hi[:k])
    if np.isnan(mag).any():
        return float("inf")
    return float(np.linalg.norm(mag)) * (1 + 1e-12)


def states_speed(problem: Problem, run: Run, box: np.ndarray) -> SpeedBound:
    """A bound on the event-triggered position's speed while the state is in ``box``.

    ``box`` is ``(n_pos, 2)`` (the position box; the unicycle's heading is free).
    """
    dyn, k = problem.dyn, problem.workspace.n
    t_span = (float(run.times[0]), float(run.times[-1]))
    inputs = run.held_inputs
    if inputs is None or inputs.size == 0:
        return _estimated(problem, run, "states", "the run records no held inputs")
    lo, hi = _state_box(problem, box)
    if isinstance(dyn, Unicycle):
        v = float(np.max(np.abs(inputs[:, 0])))
        return SpeedBound(
            value=v * (1 + 1e-12), kind=SpeedKind.PROVEN, source="largest |v| held (unicycle)"
        )
    if isinstance(dyn, Affine):
        A, B = np.asarray(dyn.A, dtype=float), np.asarray(dyn.B, dtype=float)
        c = np.zeros(dyn.n) if dyn.c is None else np.asarray(dyn.c, dtype=float)
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        drift_lo = A @ mid + c - np.abs(A) @ half
        drift_hi = A @ mid + c + np.abs(A) @ half
        best = max(_norm_of_box(drift_lo + B @ u, drift_hi + B @ u, k) for u in inputs)
        return SpeedBound(
            value=best,
            kind=SpeedKind.PROVEN,
            source="A x + c enclosed over the workspace box, B u at every held input",
        )
    enc = problem.enclosure
    if isinstance(dyn, InputAffine) and enc is not None:
        f0_lo, f0_hi = enc.drift_bounds(t_span, lo, hi)
        f_lo, f_hi = enc.field_bounds(t_span, lo, hi)
        best = 0.0
        for u in np.unique(inputs, axis=0):
            g_lo, g_hi = _times_input(f_lo, f_hi, u)
            best = max(best, _norm_of_box(f0_lo + g_lo, f0_hi + g_hi, k))
        if not np.isfinite(best):
            return _estimated(problem, run, "states", "the enclosure is unbounded on the box")
        return SpeedBound(
            value=best,
            kind=SpeedKind.PROVEN,
            source="interval extension of f0 + f u over the workspace box, every held input",
        )
    return _estimated(problem, run, "states", "no interval enclosure of these dynamics")


def reference_speed(problem: Problem, run: Run, box: np.ndarray) -> SpeedBound:
    """A bound on the continuous-feedback reference's speed while it is in ``box``."""
    enc = problem.enclosure
    if enc is None or not enc.has_feedback:
        return _estimated(problem, run, "reference", "no interval enclosure of the closed loop")
    lo, hi = _state_box(problem, box)
    t_span = (float(run.times[0]), float(run.times[-1]))
    F_lo, F_hi = enc.closed_loop(t_span, lo, hi)
    value = _norm_of_box(F_lo, F_hi, problem.workspace.n)
    if not np.isfinite(value):
        return _estimated(problem, run, "reference", "the enclosure is unbounded on the box")
    return SpeedBound(
        value=value,
        kind=SpeedKind.PROVEN,
        source="interval extension of the closed loop f0 + f γ over the workspace box",
    )


def checked_speed(
    bound: SpeedBound, positions: Callable[[np.ndarray], np.ndarray], t: np.ndarray
) -> SpeedBound:
    """``bound``, unless the dense output itself moves faster (then an estimate, said so).

    The monitor reads the integrator's dense output, which differs from the exact
    flow by the integration error; a difference quotient above the proven bound
    means the two disagree, and the bound cannot be trusted for that curve.
    """
    seen = speed_bound(positions, t, safety=1.0)
    if seen <= bound.value * (1 + 1e-3) + 1e-9:
        return bound
    return SpeedBound(
        value=2.0 * seen,
        kind=SpeedKind.ESTIMATED,
        source=(
            f"the dense output moved at {seen:.4g} > the proven {bound.value:.4g} "
            f"({bound.source}); twice the speed seen is used"
        ),
    )


def _state_box(problem: Problem, box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The state box over a position box: extra state components (a heading) unbounded."""
    lo, hi = np.asarray(box, dtype=float).T
    extra = problem.dyn.n - lo.size
    return np.r_[lo, np.full(extra, -np.inf)], np.r_[hi, np.full(extra, np.inf)]


def fine_grid(t0: float, t1: float) -> np.ndarray:
    """The grid on which the dense output's own speed is read: 1000 points per unit time."""
    return np.linspace(t0, t1, max(4000, int(1000 * (t1 - t0)) + 1))


def _estimated(problem: Problem, run: Run, which: str, why: str) -> SpeedBound:
    dense = run.dense
    t0, t1 = float(run.times[0]), float(run.times[-1])
    grid = fine_grid(t0, t1)
    if dense is None:
        value = 0.0
    else:
        evaluate = getattr(dense, which)
        value = speed_bound(lambda s: problem.position(evaluate(s)), grid)
    return SpeedBound(
        value=value,
        kind=SpeedKind.ESTIMATED,
        source=f"twice the largest speed seen on a fine grid ({why})",
    )
