"""``ltlsyn simulate``: the exported controller in closed loop, with the solver's outputs.

:func:`simulate_bundle` runs ``controller.json`` through :mod:`ltlsyn.runtime`
(:func:`~ltlsyn.runtime.closed_loop`, a fixed-step Runge–Kutta plant) and turns the
result into a :class:`~ltlsyn.execution.Run`, so that the solver's monitor, report
and figures apply to it unchanged.  Between ticks the plant's state is
re-integrated from the tick with the held input (the same rule), the reference
is interpolated linearly.  With the model the bundle was made from (its sha256 must
match), the run is verified on the original regions with what the bundle's plan
proves about the future (:func:`~ltlsyn.verification.plan_continuation`).

``ltlsyn simulate out/reach_avoid_affine/controller.json`` is this function with its
outputs written; tests/ltlsyn/io/test_simulate.py runs it on every shipped model.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ltlsyn.exceptions import BundleError
from ltlsyn.execution.runs import DenseTrajectory, Run
from ltlsyn.problem import Problem
from ltlsyn.runtime import ClosedLoopRun, Controller, closed_loop, load_bundle, rk4_step
from ltlsyn.runtime.bundle import ControllerBundle, RuntimeTrigger
from ltlsyn.runtime.plant import plant_rhs, tube_point
from ltlsyn.verification import Verification, plan_continuation, verify

__all__ = ["Simulation", "simulate_bundle", "runtime_run"]


@dataclass(frozen=True, kw_only=True)
class Simulation:
    """A closed-loop run of an exported controller, as a solver run, and its verdict."""

    bundle: ControllerBundle
    loop: ClosedLoopRun
    run: Run
    problem: Problem | None
    verification: Verification | None
    note: str


class _TickSegment:
    """Dense output on one tick interval: ``x_e`` re-integrated, the reference interpolated."""

    def __init__(
        self,
        bundle: ControllerBundle,
        t0: float,
        t1: float,
        x0: np.ndarray,
        u: np.ndarray,
        r0: np.ndarray,
        r1: np.ndarray,
    ) -> None:
        self.dyn, self.t0, self.t1 = bundle.dynamics, t0, t1
        self.x0, self.u, self.r0, self.r1 = x0, u, r0, r1

    def __call__(self, t: Any) -> np.ndarray:
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        span = self.t1 - self.t0
        out = np.empty((2 * self.x0.size, ts.size))
        for i, s in enumerate(ts):
            h = float(s) - self.t0
            f = h / span if span > 0 else 0.0
            out[: self.x0.size, i] = (1 - f) * self.r0 + f * self.r1
            out[self.x0.size :, i] = rk4_step(
                lambda x, u: plant_rhs(self.dyn, x, u), self.x0, self.u, h
            )
        return out


def runtime_run(bundle: ControllerBundle, loop: ClosedLoopRun) -> Run:
    """The closed-loop run as a :class:`~ltlsyn.execution.Run` (monitor, report, figures)."""
    dyn = bundle.dynamics
    t = loop.times
    segments = tuple(
        (
            float(t[k]),
            float(t[k + 1]),
            _TickSegment(
                bundle,
                float(t[k]),
                float(t[k + 1]),
                loop.states[k],
                loop.inputs[k],
                loop.restarted[k],
                loop.references[k + 1],
            ),
        )
        for k in range(len(t) - 1)
    )
    diff = np.array(
        [
            tube_point(dyn, a) - tube_point(dyn, b)
            for a, b in zip(loop.states, loop.references, strict=True)
        ]
    )
    samples = loop.samples
    return Run(
        times=t,
        reference=loop.references,
        states=loop.states,
        tube_errors=np.linalg.norm(diff, axis=1),
        tube_coordinates="look-ahead point" if bundle.coordinates == "lookahead" else "state",
        sample_times=np.array([s.time for s in samples]),
        sample_states=np.array([s.state for s in samples]),
        sample_kinds=tuple(s.kind for s in samples),
        arrival_times=np.array([s.time for s in samples]),
        legs=(),
        trigger=f"{bundle.trigger.value} (ltlsyn.runtime)",
        eps=bundle.eps,
        dense=DenseTrajectory(segments, n=dyn.n) if segments else None,
        held_inputs=np.unique(loop.inputs, axis=0),
        tube_proven=bundle.trigger is not RuntimeTrigger.PERIODIC,
    )


def _problem(bundle: ControllerBundle, model: str | Path | None) -> tuple[Problem | None, str]:
    from ltlsyn.io.convert import problem_from_model
    from ltlsyn.io.model import load_model

    info = bundle.raw.get("model", {})
    path = (
        Path(model) if model is not None else (Path(info["source"]) if info.get("source") else None)
    )
    if path is None or not path.is_file():
        return None, "the model file is not at hand: no verdict (pass --model)"
    if info.get("sha256") and hashlib.sha256(path.read_bytes()).hexdigest() != info["sha256"]:
        return None, f"{path} is not the model the controller was made from (sha256 differs)"
    return problem_from_model(load_model(path)), f"verified against {path}"


def simulate_bundle(
    path: str | Path,
    *,
    model: str | Path | None = None,
    x0: Any = None,
    horizon: float | None = None,
    dt: float = 2e-3,
) -> Simulation:
    """Run ``controller.json`` in closed loop and verify it (see the module docstring)."""
    bundle = load_bundle(path)
    ctrl = Controller(bundle)
    limit = float(horizon) if horizon is not None else 1e4  # default: until the laps are run
    loop = closed_loop(
        ctrl, x0=None if x0 is None else np.asarray(x0, dtype=float), dt=dt, horizon=limit
    )
    run = runtime_run(bundle, loop)
    problem, note = _problem(bundle, model)
    verification = None
    if problem is not None:
        labels = {c.id: frozenset(c.labels) for c in bundle.cells}
        plan = SimpleNamespace(
            cells_prefix=[s.cell for s in bundle.prefix],
            cells_cycle=[s.cell for s in bundle.cycle],
        )
        fts = SimpleNamespace(labels=labels)
        in_cycle = loop.finished and bool(bundle.cycle)
        continuation = plan_continuation(problem, fts, plan, in_cycle=in_cycle)  # type: ignore[arg-type]
        verification = verify(problem, run, continuation=continuation)
    if not loop.finished:
        note += f"; the horizon {limit:g} s ended the run before its laps"
    if x0 is not None and bundle.x0.tolist() != list(np.asarray(x0, dtype=float)):
        note += "; started from a given x0"
    if problem is None and model is not None:
        raise BundleError(note)
    return Simulation(
        bundle=bundle, loop=loop, run=run, problem=problem, verification=verification, note=note
    )
