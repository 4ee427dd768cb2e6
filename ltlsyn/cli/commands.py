"""The ``ltlsyn solve`` and ``ltlsyn check`` subcommands (see :mod:`ltlsyn.cli`).

``ltlsyn solve MODEL --out DIR`` runs the pipeline (docs/architecture.md) on a model file,
prints a short summary with progress on the long stages, writes the outputs of
:func:`ltlsyn.io.write_outputs`, and exits with

- 0: satisfied — the event-triggered trajectory provably satisfies the formula
  (its monitored prefix and what is proven after the run) and the tube held,
- 1: violated — the formula is provably violated, the tube broke, the state left
  the workspace, or the execution failed (a step missed its deadline); the report
  and the trajectory up to the failure are written,
- 2: bad input (one line on stderr naming the file, key and fix), or a limit hit,
- 3: unrealizable on this abstraction (the reason and a hint are printed),
- 4: inconclusive — neither satisfaction nor violation could be proven (the
  reason is printed and in ``report.json``; docs/verdicts.md),
- 5: internal error — a bug in ltlsyn or a dependency (``--debug`` shows the
  traceback).

Whatever the exit status, ``report.json`` is written (status ``error`` with the
stage and the message when the solve stopped on an error), unless ``--out``
itself cannot be written.

``ltlsyn check MODEL`` validates a model without solving it: schema, geometry,
formula, robust regions and the automaton.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ltlsyn.cli.deadline import deadline
from ltlsyn.exceptions import ResourceLimitError
from ltlsyn.status import Status

if TYPE_CHECKING:  # the CLI imports the pipeline only when a command runs
    from ltlsyn.pipeline import Solution

__all__ = [
    "EXIT_SATISFIED",
    "EXIT_VIOLATED",
    "EXIT_UNREALIZABLE",
    "EXIT_INCONCLUSIVE",
    "EXIT_ERROR",
    "add_solve_command",
    "add_check_command",
    "run_solve",
    "run_check",
]

EXIT_SATISFIED = 0
EXIT_VIOLATED = 1
EXIT_UNREALIZABLE = 3
EXIT_INCONCLUSIVE = 4
EXIT_ERROR = 5

_EXIT = {
    Status.SATISFIED: EXIT_SATISFIED,
    Status.VIOLATED: EXIT_VIOLATED,
    Status.UNREALIZABLE: EXIT_UNREALIZABLE,
    Status.INCONCLUSIVE: EXIT_INCONCLUSIVE,
}


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def add_solve_command(subparsers: argparse._SubParsersAction) -> None:
    """Declare ``ltlsyn solve MODEL --out DIR [--force] [--time-limit S] …``."""
    cmd = subparsers.add_parser(
        "solve",
        help="synthesize, execute event-triggered, and verify a model",
        description=(
            "Run the whole pipeline on a TOML model: eps-robust formula and Buchi automaton, "
            "partition and certified local laws, product and accepting lasso, event-triggered "
            "execution, and the independent monitor on the original regions. Exit status: "
            "0 satisfied, 1 violated (or the execution failed), 2 bad input or a limit, "
            "3 unrealizable, 4 inconclusive, 5 internal error; report.json is always written."
        ),
    )
    cmd.add_argument("model", help="a model file (see models/README.md)")
    cmd.add_argument(
        "--out", default=None, metavar="DIR", help="directory for the results (out/MODEL)"
    )
    cmd.add_argument(
        "--force",
        action="store_true",
        help="write into DIR even if it holds files ltlsyn did not write (nothing is deleted)",
    )
    cmd.add_argument(
        "--time-limit",
        type=positive_float,
        metavar="S",
        help="give up after S seconds (overrides limits.time_limit of the model)",
    )
    cmd.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    cmd.add_argument(
        "--no-baseline",
        action="store_true",
        help="skip the search for the periodic sampling with the same tube error",
    )
    cmd.add_argument("--quiet", action="store_true", help="print nothing but errors")
    cmd.set_defaults(run=run_solve)


def add_check_command(subparsers: argparse._SubParsersAction) -> None:
    """Declare ``ltlsyn check MODEL``."""
    cmd = subparsers.add_parser(
        "check",
        help="validate a model file without solving it",
        description="Validate a model: keys, geometry, formula, robust regions, automaton.",
    )
    cmd.add_argument("model", help="a model file (see models/README.md)")
    cmd.set_defaults(run=run_check)


def _time_limit(seconds: float | None) -> Any:
    """The ``--time-limit`` deadline (see :mod:`ltlsyn.cli.deadline`)."""

    def error() -> ResourceLimitError:
        return ResourceLimitError(
            f"time limit of {seconds:g} s reached; raise --time-limit (limits.time_limit) or "
            "coarsen the abstraction (abstraction.max_cell_size)"
        )

    return deadline(seconds, error)


def _load(path: str) -> Any:
    from ltlsyn.io.convert import problem_from_model
    from ltlsyn.io.model import load_model

    return problem_from_model(load_model(path))


def run_solve(args: argparse.Namespace) -> int:
    """Run ``ltlsyn solve``; returns the exit status."""
    import time
    from dataclasses import replace
    from pathlib import Path

    from ltlsyn.cli.progress import Progress
    from ltlsyn.io.output import OutputDir
    from ltlsyn.io.report import write_error_report, write_outputs
    from ltlsyn.pipeline import solve

    say = (lambda _msg: None) if args.quiet else (lambda msg: print(msg, flush=True))

    out = OutputDir(args.out or Path("out") / Path(args.model).stem, force=args.force)
    current = {"stage": "load"}
    problem = None
    try:
        problem = _load(args.model)
        limit = args.time_limit if args.time_limit is not None else problem.limits.time_limit
        if args.time_limit is not None:
            problem = replace(problem, limits=replace(problem.limits, time_limit=args.time_limit))
        say(f"{problem.name}: {problem.formula.text}   (ε = {problem.eps:g})")
        say(f"  robust formula  {problem.robust.text}")

        show = Progress(quiet=args.quiet)

        def progress(stage: str) -> None:
            current["stage"] = stage
            show.start(stage)

        started = time.perf_counter()
        with _time_limit(limit):
            solution = solve(problem, progress=progress, baseline=not args.no_baseline)
            show.done()
            current["stage"] = "output"
            late = limit is not None and time.perf_counter() - started > limit
            show.start("figures and files")
            written = write_outputs(
                solution,
                out,
                figures=not args.no_figures and not late,
                figures_skipped=f"the time limit of {limit:g} s was reached" if late else None,
            )
            show.done()
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt | SystemExit):
            raise
        write_error_report(out, args.model, current["stage"], exc, problem=problem)
        raise
    _print_summary(solution, say)
    if "reachability.png" in written:
        say("  figure          reachability.png: the cells the search reached, where it accepts")
    report = out.path / "report.json"
    for stage, why in _skipped(report).items():
        say(f"  skipped         {stage}: {why}")
    say(f"  results in {out.path}/")
    return _EXIT[solution.status]


def _skipped(report: Any) -> dict[str, str]:
    """The optional stages ``report.json`` says were skipped."""
    import json

    try:
        return dict(json.loads(report.read_text()).get("skipped") or {})
    except (OSError, ValueError):
        return {}


def _print_summary(solution: Solution, say: Callable[[str], None]) -> None:
    from ltlsyn.io.report import build_report

    data = build_report(solution)
    if data["abstraction"]:
        a = data["abstraction"]
        say(
            f"  abstraction     {a['cells']} cells, {a['transitions']} certified transitions "
            f"({a['seconds']:.2f} s)"
        )
    aut, prod = data["automaton"], data.get("product")
    say(f"  automaton       {aut['states']} states, {aut['edges']} edges")
    if prod:
        say(f"  product         {prod['states']} states, {prod['edges']} edges")
    if solution.status is Status.UNREALIZABLE:
        reason = data.get("unrealizable") or {}
        say(f"  UNREALIZABLE    {reason.get('reason', '')}")
        if reason.get("message"):
            say(f"  why             {reason['message']}")
        if reason.get("hint"):
            say(f"  hint            {reason['hint']}")
        return
    if data.get("plan"):
        plan = data["plan"]
        say(
            f"  plan            {len(plan['prefix'])} prefix steps, {len(plan['cycle'])} cycle "
            f"steps, cost {plan['cost']:.3g}"
        )
    laws = data.get("laws")
    if laws:
        ends = [s["end"] for s in laws["segments"]]
        say(
            f"  route laws      {len(ends)} segments ({ends.count('infeasible')} split where one "
            f"law could not go on), {len(laws['executed'])} executed ({laws['seconds']:.2f} s)"
        )
    sim = data["simulation"]
    if solution.failure is not None:
        f = solution.failure
        say(f"  FAILED          {f.stage} ({f.cause}): {f.message}")
    if sim is None:
        say(f"  status          {solution.status}")
        return
    periodic = ""
    if sim["periodic_equivalent_events"] is not None:
        periodic = f" (periodic sampling needs {sim['periodic_equivalent_events']} for that tube)"
    say(f"  events          {sim['events']}{periodic}")
    if sim.get("a_priori_events") is not None:
        h = sim["a_priori_period"]
        period = "any period" if h is None else f"period {h:.3g} s"
        say(
            f"  a priori        {period} proven by the laws' bounds: "
            f"{sim['a_priori_events']} events"
        )
    elif sim.get("a_priori_period") == 0:
        say("  a priori        no sampling period is proven by the laws' bounds")
    if sim.get("more_than_periodic"):
        say(
            "  NOTE            the trigger sent MORE samples than periodic sampling with the "
            "same tube would"
        )
    say(
        f"  tube error      {sim['tube_error']:.4g} ≤ ε = {sim['tube_radius']:g}: "
        f"{'held' if sim['tube_held'] else 'BROKEN'} ({sim['tube_coordinates']})"
    )
    monitor = data.get("monitor") or {}
    if monitor.get("reference"):
        say(f"  given feedback  reference on the robust regions: {monitor['reference']['status']}")
    if monitor:
        speed = monitor["speed_bound"]
        say(
            f"  monitor         formula {monitor['status']} on the original regions "
            f"(speed bound {speed['value']:.3g}, {speed['kind']})"
        )
    ctrl = data.get("controller") or {}
    if ctrl.get("file"):
        say("  controller      controller.json (check it: ltlsyn certify; run it: ltlsyn simulate)")
    elif ctrl.get("why_not"):
        say(f"  controller      not exported: {ctrl['why_not']}")
    say(f"  status          {solution.status}")
    if solution.status is not Status.SATISFIED:
        say(f"  reason          {solution.reason}")


def run_check(args: argparse.Namespace) -> int:
    """Run ``ltlsyn check``: validate without solving; returns the exit status.

    Examples
    --------
    >>> run_check(argparse.Namespace(model="models/paper_example1.toml"))  # doctest: +ELLIPSIS
    models/paper_example1.toml: ok — paper-example-1, 2-D state, verify the given feedback
    ...
    0
    """
    from ltlsyn.pipeline import robust_automaton
    from ltlsyn.planning.diagnosis import start_warnings, unused_regions

    problem = _load(args.model)
    regions = problem.robust_regions()
    problem.contracted_workspace()
    aut = robust_automaton(problem)
    warnings = [
        f"region {name} is defined but the formula does not use it"
        for name in unused_regions(problem)
    ]
    if problem.feedback is None:
        warnings += start_warnings(problem, aut)
    mode = "verify the given feedback" if problem.feedback is not None else "synthesize"
    print(f"{problem.source}: ok — {problem.name}, {problem.dyn.n}-D state, {mode}")
    print(f"  formula         {problem.formula.text}")
    print(f"  robust formula  {problem.robust.text}")
    print(f"  robust regions  {', '.join(sorted(regions))}")
    print(f"  automaton       {aut.n_states} states, {aut.n_edges} edges")
    for warning in warnings:
        print(f"  warning         {warning}")
    return 0
