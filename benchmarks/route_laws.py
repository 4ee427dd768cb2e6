"""Which route-law objective gives the fewest samples: the evidence for the defaults.

    python -m benchmarks.route_laws            # every shipped synthesized model
    python -m benchmarks.route_laws --quick    # reach_avoid_affine only

For each model it cuts the same plan with several :class:`RouteOptions` (the
contraction the law must reach, ``expansion_cap = −route_contraction``, and the
weight of the route cells' gains in the LP's objective) and runs the dynamic
δ-trigger and the oracle on each, in the same process.  It writes
``benchmarks/results/route_laws.json``: one row per (model, options) with the
samples, the tube error, the number of segments and the seconds of the laws stage.
The defaults (``route_contraction = 0.1``, ``gradient_weight = 1``) are the
configuration with the fewest dynamic-δ samples on Example 2 and
reach_avoid_affine; patrol_rooms does best with neutral laws, which its model file
asks for (docs/route_laws.md §10).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import ltlsyn
from abstraction.certify import RouteOptions
from ltlsyn.exceptions import LtlsynError
from ltlsyn.pipeline import execute, trigger_design
from ltlsyn.planning import cut_plan

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "route_laws.json"
CONFIGS = (
    {"expansion_cap": 0.0, "gradient_weight": 0.0},
    {"expansion_cap": 0.0, "gradient_weight": 1.0},
    {"expansion_cap": -0.1, "gradient_weight": 0.0},
    {"expansion_cap": -0.1, "gradient_weight": 1.0},
    {"expansion_cap": -0.2, "gradient_weight": 1.0},
)


def sweep(model: str) -> list[dict]:
    problem = ltlsyn.load_problem(ROOT / "models" / f"{model}.toml")
    a = ltlsyn.abstract(problem)
    plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
    rows = []
    for config in CONFIGS:
        start = time.process_time()
        options = RouteOptions(halo_radius=float(problem.eps), **config)
        segments = cut_plan(
            plan, a.partition, problem.dyn, options=options, domain=(a.workspace.A, a.workspace.b)
        )
        row = {
            "model": model,
            **config,
            "segments": len(segments.segments),
            "laws_seconds": time.process_time() - start,
        }
        for kind in ("dynamic_delta", "oracle"):
            design = dataclasses.replace(trigger_design(problem), kind=kind)
            try:
                run = execute(problem, segments=segments, trigger=design)
            except LtlsynError as exc:  # this configuration cannot keep the tube: say so
                row[f"{kind}_samples"] = row[f"{kind}_tube_error"] = None
                row[f"{kind}_failure"] = str(exc)
                continue
            row[f"{kind}_samples"] = run.n_samples
            row[f"{kind}_tube_error"] = run.tube_error
        row["eps"] = float(problem.eps)
        dyn = row["dynamic_delta_samples"]
        print(
            f"{model:20s} cap {config['expansion_cap']:5.2f} gradient "
            f"{config['gradient_weight']:3.1f}: {row['segments']:3d} segments, dynamic_delta "
            + (f"{dyn:4d} (tube {row['dynamic_delta_tube_error']:.3f})" if dyn else "FAILED")
            + f", oracle {row['oracle_samples']}, laws {row['laws_seconds']:.1f} s",
            flush=True,
        )
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="reach_avoid_affine only")
    args = parser.parse_args()
    models = (
        ("reach_avoid_affine",)
        if args.quick
        else ("reach_avoid_affine", "paper_example2", "patrol_rooms", "single_integrator_3d")
    )
    rows = [row for model in models for row in sweep(model)]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
