"""Communication-aware plans: the plan cost "samples" against "distance", by samples sent.

    python -m benchmarks.plan_cost            # every shipped model with route laws
    python -m benchmarks.plan_cost --quick    # reach_avoid_affine only

For each model and each cost, in one process: the plan (prefix and cycle steps, its
cost), the planning time, the predicted samples of the run
(:func:`ltlsyn.planning.sample_cost.predicted_samples` over the executed steps, plus
one switch sample per executed segment after the first) and the samples the run
sent with the model's trigger, with its status and tube error.  Writes
``benchmarks/results/plan_cost.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import ltlsyn
from ltlsyn.io.report import build_report
from ltlsyn.options import PlanCost

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "plan_cost.json"
MODELS = ("reach_avoid_affine", "paper_example2", "patrol_rooms", "single_integrator_3d")


def measure(model: str, cost: PlanCost) -> dict:
    problem = ltlsyn.load_problem(ROOT / "models" / f"{model}.toml")
    planner = dataclasses.replace(problem.planner, cost=cost)
    sol = ltlsyn.solve(dataclasses.replace(problem, planner=planner), baseline=False)
    plan, run = sol.planning.plan, sol.run
    predicted = build_report(sol)["simulation"]["predicted_samples"]
    return {
        "model": model,
        "cost": cost.value,
        "model_file_cost": problem.planner.cost.value,
        "status": sol.status.value,
        "prefix_steps": len(plan.prefix),
        "cycle_steps": len(plan.cycle),
        "plan_cost": plan.cost,
        "planning_s": round(sol.timings["planning"], 3),
        "segments_executed": len(run.legs),
        "predicted_samples": predicted["total"],
        "samples": run.n_events,
        "tube_error": run.tube_error,
        "eps": problem.eps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="reach_avoid_affine only")
    args = parser.parse_args()
    models = MODELS[:1] if args.quick else MODELS
    rows = [measure(m, c) for m in models for c in (PlanCost.DISTANCE, PlanCost.SAMPLES)]
    RESULTS.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
