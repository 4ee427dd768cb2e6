"""Every shipped model with its triggers: the README's results table and figures.

    python -m benchmarks.examples            # all models, all their triggers
    python -m benchmarks.examples --quick    # each model's own trigger only

For a model with a synthesized plan it runs, on route laws (docs/route_laws.md),
the dynamic δ-trigger (the shipped default), the paper's δ-trigger of eq.
(E:event) with the segment's constants, and the oracle (the comparison, no
guarantee), and, for comparison with the earlier design, the δ-trigger on per-cell
laws (``[planner] laws = "cell"``).  For the paper's Example 1 (a given feedback):
the δ-trigger, the state-difference trigger of Proposition "sufficiency" and the
linear κ-bound.  Each solve (:func:`ltlsyn.pipeline.solve`) records samples, the
tube error, the periodic sampling that keeps the same tube error (in the same
process), the monitor's verdict and the seconds per stage, and it writes

- ``benchmarks/results/examples.json`` (one row per model and trigger),
- ``docs/figures/<model>_{workspace,events,errors}.png`` for the paper's examples
  (δ-trigger),
- the table between the ``results`` markers of ``README.md``.
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import replace
from pathlib import Path

from ltlsyn.execution.apriori import a_priori_events
from ltlsyn.figures import plot_errors, plot_events, plot_workspace
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model
from ltlsyn.io.output import OutputDir
from ltlsyn.pipeline import solve

ROOT = Path(__file__).resolve().parent.parent
MODELS = sorted((ROOT / "models").glob("*.toml"))
FEEDBACK_RUNS = (("—", "delta"), ("—", "state_difference"), ("—", "kappa"))
PLAN_RUNS = (("route", "dynamic_delta"), ("route", "delta"), ("route", "oracle"), ("cell", "delta"))
FIGURE_MODELS = ("paper_example1", "paper_example2")


def runs_of(path: Path, quick: bool) -> tuple[tuple[str, str], ...]:
    """The (laws, trigger) pairs run for a model; its own trigger first."""
    problem = problem_from_model(load_model(path))
    runs = FEEDBACK_RUNS if problem.feedback is not None else PLAN_RUNS
    own = ("—" if problem.feedback is not None else "route", problem.trigger.kind.value)
    rest = tuple(r for r in runs if r != own)
    return (own,) if quick else (own, *rest)


def run_one(path: Path, laws: str, trigger: str) -> tuple[dict, object]:
    problem = problem_from_model(load_model(path))
    problem = replace(problem, trigger=replace(problem.trigger, kind=trigger))
    if laws != "—":
        problem = replace(problem, planner=replace(problem.planner, laws=laws))
    sol = solve(problem)
    run, base, ver = sol.run, sol.baseline, sol.verification
    row = {
        "model": path.stem,
        "laws": laws,
        "trigger": trigger,
        "status": sol.status,
        "segments": len(sol.segments.segments) if sol.segments else None,
        "samples": run.n_samples if run else None,
        "cells": sol.abstraction.fts.n_cells if sol.abstraction else None,
        "plan_steps": (len(sol.planning.plan.prefix) + len(sol.planning.plan.cycle))
        if sol.planning and sol.planning.plan
        else None,
        "events": run.n_events if run else None,
        "trigger_events": run.sample_kinds.count("trigger") if run else None,
        "switch_events": run.sample_kinds.count("switch") if run else None,
        "periodic_events": base.events if base else None,
        "events_over_periodic": base.ratio if base else None,
        "a_priori_events": (
            a_priori_events(run.legs, sol.a_priori_period)
            if run and sol.a_priori_period is not None
            else None
        ),
        "a_priori_period": sol.a_priori_period,
        "tube_error": run.tube_error if run else None,
        "tube_radius": problem.eps,
        "min_inter_event": run.min_interval if run else None,
        "satisfied": ver.satisfied if ver else None,
        "seconds": {k: round(v, 4) for k, v in sol.timings.items()},
    }
    return row, sol


def _cell(x: object, fmt: str = "{}") -> str:
    return "—" if x is None else fmt.format(x)


def table(rows: list[dict]) -> str:
    head = (
        "| model | laws | trigger | status | cells | segments "
        "| events (triggered + law switches) | periodic, same tube | events / periodic "
        "| periodic, a priori | tube error / ε | laws s | simulation s | baseline s "
        "| total s |\n"
        "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    )
    lines = []
    for r in rows:
        s = r["seconds"]
        lines.append(
            f"| {r['model']} | {r['laws']} | {r['trigger']} | {r['status']} | {_cell(r['cells'])} "
            f"| {_cell(r['segments'])} "
            f"| {_cell(r['events'])} ({_cell(r['trigger_events'])} + {_cell(r['switch_events'])}) "
            f"| {_cell(r['periodic_events'])} | {_cell(r['events_over_periodic'], '{:.2f}')} "
            f"| {_cell(r['a_priori_events'])} "
            f"| {r['tube_error']:.3g} / {r['tube_radius']:g} "
            f"| {_cell(s.get('laws'), '{:.2f}')} | {_cell(s.get('simulation'), '{:.2f}')} "
            f"| {_cell(s.get('periodic_baseline'), '{:.2f}')} | {_cell(s.get('total'), '{:.2f}')} |"
        )
    return head + "\n".join(lines) + "\n"


def update_readme(text: str) -> None:
    readme = ROOT / "README.md"
    body = readme.read_text()
    pattern = re.compile(r"(<!-- results:start -->\n).*?(<!-- results:end -->)", re.S)
    if not pattern.search(body):
        raise SystemExit("README.md has no <!-- results:start --> … <!-- results:end --> markers")
    readme.write_text(pattern.sub(lambda m: m.group(1) + text + m.group(2), body))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="each model's own trigger only")
    parser.add_argument("--no-readme", action="store_true", help="do not rewrite README.md")
    args = parser.parse_args()
    figures = OutputDir(ROOT / "docs" / "figures", force=True)
    rows = []
    for path in MODELS:
        for number, (laws, trigger) in enumerate(runs_of(path, args.quick)):
            row, sol = run_one(path, laws, trigger)
            rows.append(row)
            print(
                f"{row['model']:22s} {laws:6s} {trigger:17s} {row['status']:12s} "
                f"events {row['events']!s:>5} periodic {row['periodic_events']!s:>6} "
                f"tube {row['tube_error']:.4f}",
                flush=True,
            )
            if number == 0 and path.stem in FIGURE_MODELS and sol.run is not None:
                for kind, fig in (
                    ("workspace", plot_workspace(sol.problem, sol.run)),
                    ("events", plot_events(sol.run)),
                    ("errors", plot_errors(sol.problem, sol.run)),
                ):
                    figures.write_with(
                        f"{path.stem}_{kind}.png",
                        lambda p, fig=fig: fig.savefig(
                            p, format="png", dpi=110, bbox_inches="tight", pad_inches=0.05
                        ),
                    )
    out = ROOT / "benchmarks" / "results" / "examples.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=2) + "\n")
    print(table(rows))
    if not args.no_readme and not args.quick:
        update_readme(table(rows))
    print(f"wrote {out.relative_to(ROOT)} and docs/figures/")


if __name__ == "__main__":
    main()
