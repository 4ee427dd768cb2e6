"""``ltlsyn certify`` and ``ltlsyn simulate``: the exported controller outside the solver.

``ltlsyn certify out/controller.json`` re-checks the certificate from the file
alone (:func:`ltlsyn.certificate.certify`): exit 0 when every check holds, 1 with
the first failing item named.  ``ltlsyn simulate out/controller.json`` runs it in
closed loop through :mod:`ltlsyn.runtime` and writes ``trajectory.csv``,
``simulation.json`` and the figures, as ``solve`` does.

Examples
--------
>>> from ltlsyn.cli import main
>>> main(["certify", "no/such/controller.json"])
2
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ltlsyn.cli.commands import positive_float

__all__ = ["add_certify_command", "add_simulate_command", "run_certify", "run_simulate"]

EXIT_FAILS = 1


def add_certify_command(subparsers: argparse._SubParsersAction) -> None:
    """Declare ``ltlsyn certify BUNDLE``."""
    cmd = subparsers.add_parser(
        "certify",
        help="re-check an exported controller's certificate, exactly, from the file alone",
        description=(
            "Check controller.json without the solver: vertex conditions, inputs, exit-time "
            "bounds, robust labels, the accepting run, log-norm bounds, trigger settings "
            "(exact rational arithmetic). Exit 0: the certificate holds; 1: it fails "
            "(the first failing item is named)."
        ),
    )
    cmd.add_argument("bundle", help="a controller.json written by ltlsyn solve")
    cmd.add_argument("--all", action="store_true", help="list every failing item")
    cmd.add_argument(
        "--model",
        default=None,
        help="also check that the bundle's specification is this model's (hash, formula, "
        "regions, atoms, plant, automaton)",
    )
    cmd.set_defaults(run=run_certify)


def run_certify(args: argparse.Namespace) -> int:
    """Run ``ltlsyn certify``."""
    from ltlsyn.certificate import certify

    report = certify(args.bundle)
    print(report.summary())
    if args.all:
        for finding in report.failures[1:]:
            print(f"  {finding}")
    mismatches: list[str] = []
    if args.model is not None:
        from ltlsyn.cli.commands import _load
        from ltlsyn.io.controller_file import model_mismatches
        from ltlsyn.pipeline import robust_automaton

        problem = _load(args.model)
        raw = json.loads(Path(args.bundle).read_text(encoding="utf-8"))
        mismatches = model_mismatches(raw, problem, robust_automaton(problem))
        if mismatches:
            print(f"the bundle is NOT the model's: {mismatches[0]}")
            for line in mismatches[1:] if args.all else []:
                print(f"  {line}")
        else:
            print(f"the bundle's specification is {args.model}'s")
    return 0 if report.ok and not mismatches else EXIT_FAILS


def _vector(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give numbers separated by commas") from None


def add_simulate_command(subparsers: argparse._SubParsersAction) -> None:
    """Declare ``ltlsyn simulate BUNDLE``."""
    cmd = subparsers.add_parser(
        "simulate",
        help="run an exported controller in closed loop (ltlsyn.runtime)",
        description=(
            "Run controller.json through ltlsyn.runtime with a fixed-step Runge-Kutta plant; "
            "write trajectory.csv, simulation.json and the figures, and the verdict when the "
            "model the controller was made from is at hand."
        ),
    )
    cmd.add_argument("bundle", help="a controller.json written by ltlsyn solve")
    cmd.add_argument("--out", default=None, help="results directory (default: beside the bundle)")
    cmd.add_argument("--model", default=None, help="the model file (default: the bundle's source)")
    cmd.add_argument("--x0", type=_vector, default=None, help="initial state, e.g. 0.5,0.5")
    cmd.add_argument("--horizon", type=positive_float, default=None, help="stop after S seconds")
    cmd.add_argument("--dt", type=positive_float, default=2e-3, help="the plant's time step")
    cmd.add_argument("--force", action="store_true", help="write beside foreign files")
    cmd.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    cmd.set_defaults(run=run_simulate)


def run_simulate(args: argparse.Namespace) -> int:
    """Run ``ltlsyn simulate``; exit 0 satisfied, 1 violated, 4 inconclusive (as ``solve``)."""
    from ltlsyn.figures import save_figures
    from ltlsyn.io.output import OutputDir
    from ltlsyn.io.report import run_csv
    from ltlsyn.io.simulate import simulate_bundle
    from ltlsyn.status import Status

    sim = simulate_bundle(
        args.bundle, model=args.model, x0=args.x0, horizon=args.horizon, dt=args.dt
    )
    out = OutputDir(args.out or Path(args.bundle).parent / "simulation", force=args.force)
    run, loop = sim.run, sim.loop
    report: dict[str, Any] = {
        "bundle": str(args.bundle),
        "samples": len(loop.samples),
        "events": loop.n_events,
        "kinds": {k: sum(s.kind == k for s in loop.samples) for k in ("trigger", "switch")},
        "tube_error": loop.tube_error,
        "epsilon": sim.bundle.eps,
        "finished": loop.finished,
        "duration": float(loop.times[-1] - loop.times[0]),
        "dt": args.dt,
        "status": sim.verification.status.value if sim.verification else "inconclusive",
        "reason": sim.verification.reason if sim.verification else sim.note,
        "note": sim.note,
    }
    out.write_text("simulation.json", json.dumps(report, indent=2) + "\n")
    out.write_text("trajectory.csv", run_csv(run))
    if sim.problem is not None and not args.no_figures:
        save_figures(sim.problem, run, out)
    print(
        f"simulated {report['duration']:.4g} s: {loop.n_events} events "
        f"({report['kinds']['trigger']} triggered, {report['kinds']['switch']} law switches), "
        f"tube error {loop.tube_error:.4g} (eps = {sim.bundle.eps:g})"
    )
    print(f"status: {report['status']} — {report['reason']}")
    print(f"results in {out.path}/")
    status = sim.verification.status if sim.verification else Status.INCONCLUSIVE
    return {Status.SATISFIED: 0, Status.VIOLATED: 1}.get(status, 4)
