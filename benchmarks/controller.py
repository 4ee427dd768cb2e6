"""The exported controller's costs: export, certificate check, runtime, against the solver.

    python -m benchmarks.controller            # every shipped model with route laws
    python -m benchmarks.controller --quick    # reach_avoid_affine only

For each model, in one process: the solve (its ``timings``), the export of
``controller.json`` (its size), ``certify`` on it (median of 3), and the runtime's
closed loop (:func:`ltlsyn.runtime.closed_loop`, ``dt = 2e-3``) against the
solver's own simulation of the same plan (the ``simulation`` timing): the ratio
says what running the controller outside the solver costs.  It also records the
events and tube error of both runs, and of the solver at the runtime's monitoring
step (``max_step = DT``), which the runtime reproduces (docs/controller.md §4).
Writes ``benchmarks/results/controller.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import time
from pathlib import Path

import ltlsyn
from ltlsyn.certificate import certify
from ltlsyn.io.controller_file import controller_json
from ltlsyn.pipeline import execute
from ltlsyn.run_setup import solver_options
from ltlsyn.runtime import Controller, closed_loop, read_bundle

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "controller.json"
MODELS = ("reach_avoid_affine", "paper_example2", "patrol_rooms", "single_integrator_3d")
DT = 2e-3  # the runtime's tick, and the same-step solver's max_step


def measure(model: str) -> dict:
    sol = ltlsyn.solve(ltlsyn.load_problem(ROOT / "models" / f"{model}.toml"), baseline=False)
    start = time.perf_counter()
    text = controller_json(sol)
    export = time.perf_counter() - start
    assert text is not None
    data = json.loads(text)
    checks = []
    for _ in range(3):
        report = certify(data)
        checks.append(report.seconds)
    bundle = read_bundle(data)
    start = time.perf_counter()
    loop = closed_loop(Controller(bundle), dt=DT)
    runtime = time.perf_counter() - start
    simulation = sol.timings.get("simulation", float("nan"))
    options = dataclasses.replace(solver_options(sol.problem), max_step=DT)
    same_step = execute(sol.problem, segments=sol.segments, options=options)
    return {
        "model": model,
        "bundle_kB": round(len(text) / 1000, 1),
        "export_s": round(export, 3),
        "certify_s_median": round(statistics.median(checks), 3),
        "certify_ok": report.ok,
        "checks": sum(report.passed.values()),
        "solver_simulation_s": round(simulation, 3),
        "runtime_loop_s": round(runtime, 3),
        "runtime_over_solver": round(runtime / simulation, 2) if simulation else None,
        "ticks": int(loop.times.size),
        "runtime_ms_per_tick": round(1e3 * runtime / loop.times.size, 3),
        "solver_events": sol.run.n_events,
        "runtime_events": loop.n_events,
        "solver_tube": sol.run.tube_error,
        "runtime_tube": loop.tube_error,
        "same_step_solver_events": same_step.n_events,
        "same_step_solver_tube": same_step.tube_error,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="reach_avoid_affine only")
    args = parser.parse_args()
    rows = [measure(m) for m in (MODELS[:1] if args.quick else MODELS)]
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
