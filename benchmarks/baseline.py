"""What the periodic-sampling baseline costs, and how far its screening runs can be trusted.

    python -m benchmarks.baseline            # every shipped model
    python -m benchmarks.baseline --quick    # paper_example1 and reach_avoid_affine

For each model, in one process: the solve with its baseline (``timings``: the
baseline's share of the whole solve, which the route-law issue wants at most a
quarter), the baseline's answer (period, events, runs of each kind, whether the
reported run is at the full tolerance), and, at periods around the answer
(``0.5, 0.9, 1, 1.02, 1.1, 2`` times it), the tube error of a periodic run at the
screening tolerance and at the model's own: their largest relative difference
where the tube error is within 20 % of the target (where a verdict could turn) is
what :data:`ltlsyn.execution.baseline.SCREEN_CONFIDENCE` must exceed (it lets a
screen's verdict stand when the screened tube error is that far from the target).
It also times one full-tolerance run at the answer: what confirming the answer
would have cost.  Writes ``benchmarks/results/baseline.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import ltlsyn
from ltlsyn.exceptions import SimulationError
from ltlsyn.execution import PeriodicTrigger
from ltlsyn.execution.baseline import SCREEN_CONFIDENCE
from ltlsyn.pipeline import SCREEN_RTOL, execute
from ltlsyn.run_setup import solver_options

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "baseline.json"
MODELS = (
    "paper_example1",
    "reach_avoid_affine",
    "paper_example2",
    "patrol_rooms",
    "single_integrator_3d",
)
QUICK = ("paper_example1", "reach_avoid_affine")
FACTORS = (0.5, 0.9, 1.0, 1.02, 1.1, 2.0)
NEAR = 0.2


def measure(model: str) -> dict:
    problem = ltlsyn.load_problem(ROOT / "models" / f"{model}.toml")
    sol = ltlsyn.solve(problem)
    base = sol.baseline
    assert base is not None, f"{model}: no baseline"
    full = solver_options(problem)
    screen = dataclasses.replace(
        full, rtol=max(full.rtol, SCREEN_RTOL), atol=max(full.atol, SCREEN_RTOL * 1e-2)
    )

    def periodic(period: float, options) -> tuple[float, float]:
        trigger = PeriodicTrigger(period=period, eps=problem.eps)
        start = time.perf_counter()
        try:
            run = execute(problem, segments=sol.segments, trigger=trigger, options=options)
        except SimulationError:
            return float("inf"), time.perf_counter() - start
        return run.tube_error, time.perf_counter() - start

    points = []
    for factor in FACTORS:
        period = base.period * factor
        e_full, s_full = periodic(period, full)
        e_screen, s_screen = periodic(period, screen)
        finite = e_full != float("inf") and e_screen != float("inf")
        points.append(
            {
                "factor": factor,
                "period": period,
                "tube_error_full": e_full,
                "tube_error_screen": e_screen,
                "relative_difference": abs(e_screen - e_full) / e_full if finite else None,
                "seconds_full": round(s_full, 4),
                "seconds_screen": round(s_screen, 4),
            }
        )
    target = sol.run.tube_error
    differences = [  # where a verdict could turn: tube errors within NEAR of the target
        p["relative_difference"]
        for p in points
        if p["relative_difference"] is not None
        and abs(p["tube_error_full"] - target) <= NEAR * target
    ]
    timings = sol.timings
    return {
        "model": model,
        "events": sol.run.n_events if sol.run else None,
        "periodic_events": base.events,
        "period": base.period,
        "failing_period": base.failing_period,
        "confirmed": base.confirmed,
        "full_tolerance_runs": base.evaluations,
        "screening_runs": base.screening,
        "baseline_s": round(timings["periodic_baseline"], 3),
        "total_s": round(timings["total"], 3),
        "baseline_share": round(timings["periodic_baseline"] / timings["total"], 3),
        "confirming_run_s": next(p["seconds_full"] for p in points if p["factor"] == 1.0),
        "largest_relative_difference_near_target": max(differences) if differences else None,
        "screen_confidence": SCREEN_CONFIDENCE,
        "points": points,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    args = parser.parse_args()
    rows = [measure(m) for m in (QUICK if args.quick else MODELS)]
    RESULTS.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    for row in rows:
        print(json.dumps({k: v for k, v in row.items() if k != "points"}))


if __name__ == "__main__":
    main()
