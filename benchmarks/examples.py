"""Every shipped model with every trigger: the README's results table and figures.

    python -m benchmarks.examples            # all models, all triggers
    python -m benchmarks.examples --quick    # the δ-trigger only

For each model of ``models/`` and each trigger (δ-trigger of eq. (E:event), the
state-difference trigger of Proposition "sufficiency", the linear κ-bound), it
solves the problem (:func:`ltlsyn.pipeline.solve`), records events, the tube
error, the periodic sampling that keeps the same tube error, the monitor's
verdict and the seconds per stage, and writes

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

from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model
from ltlsyn.io.output import OutputDir
from ltlsyn.io.plots import plot_errors, plot_events, plot_workspace
from ltlsyn.pipeline import solve

ROOT = Path(__file__).resolve().parent.parent
MODELS = sorted((ROOT / "models").glob("*.toml"))
TRIGGERS = ("delta", "state_difference", "kappa")
FIGURE_MODELS = ("paper_example1", "paper_example2")


def run_one(path: Path, trigger: str) -> tuple[dict, object]:
    problem = problem_from_model(load_model(path))
    problem = replace(problem, trigger=replace(problem.trigger, kind=trigger))
    sol = solve(problem)
    run, base, ver = sol.run, sol.baseline, sol.verification
    row = {
        "model": path.stem,
        "trigger": trigger,
        "status": sol.status,
        "cells": sol.abstraction.fts.n_cells if sol.abstraction else None,
        "plan_steps": (len(sol.planning.plan.prefix) + len(sol.planning.plan.cycle))
        if sol.planning and sol.planning.plan
        else None,
        "events": run.n_events if run else None,
        "trigger_events": run.sample_kinds.count("trigger") if run else None,
        "switch_events": run.sample_kinds.count("switch") if run else None,
        "periodic_events": base.events if base else None,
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
        "| model | trigger | status | cells | events (triggered + law switches) "
        "| periodic, same tube | tube error / ε | abstraction s | planning s | simulation s |\n"
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n"
    )
    lines = []
    for r in rows:
        s = r["seconds"]
        lines.append(
            f"| {r['model']} | {r['trigger']} | {r['status']} | {_cell(r['cells'])} "
            f"| {_cell(r['events'])} ({_cell(r['trigger_events'])} + {_cell(r['switch_events'])}) "
            f"| {_cell(r['periodic_events'])} "
            f"| {r['tube_error']:.3g} / {r['tube_radius']:g} "
            f"| {_cell(s.get('abstraction'), '{:.2f}')} | {_cell(s.get('planning'), '{:.2f}')} "
            f"| {_cell(s.get('simulation'), '{:.2f}')} |"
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
    parser.add_argument("--quick", action="store_true", help="the δ-trigger only")
    parser.add_argument("--no-readme", action="store_true", help="do not rewrite README.md")
    args = parser.parse_args()
    triggers = ("delta",) if args.quick else TRIGGERS
    figures = OutputDir(ROOT / "docs" / "figures", force=True)
    rows = []
    for path in MODELS:
        for trigger in triggers:
            row, sol = run_one(path, trigger)
            rows.append(row)
            print(
                f"{row['model']:24s} {trigger:17s} {row['status']:12s} events {row['events']!s:>5} "
                f"periodic {row['periodic_events']!s:>6} tube {row['tube_error']:.4f}",
                flush=True,
            )
            if trigger == "delta" and path.stem in FIGURE_MODELS and sol.run is not None:
                for kind, fig in (
                    ("workspace", plot_workspace(sol.problem, sol.run)),
                    ("events", plot_events(sol.run)),
                    ("errors", plot_errors(sol.problem, sol.run)),
                ):
                    figures.write_with(
                        f"{path.stem}_{kind}.png",
                        lambda p, fig=fig: fig.savefig(p, format="png", dpi=110),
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
