"""The ``ltlsyn`` command line.

Each subcommand is a pair of functions: ``add_<name>_command(subparsers)``
declares its arguments and sets ``run=run_<name>``; ``run_<name>(args) -> int``
does the work and returns the exit status.  To add a subcommand, write the pair
and append the ``add_`` function to :data:`COMMANDS`.

Exit status: 0 success, 1 violated (or a failed execution), 2 bad input or a
limit (one line on stderr; ``--debug`` shows the traceback instead), 3
unrealizable, 4 inconclusive, 5 internal error (one line on stderr naming the
error; ``--debug`` shows the traceback); see :mod:`ltlsyn.cli.commands` for
``solve`` and ``check``.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn, TextIO

from ltlsyn.cli.commands import add_check_command, add_solve_command, positive_float
from ltlsyn.cli.controller_commands import add_certify_command, add_simulate_command
from ltlsyn.exceptions import USER_ERRORS
from ltlsyn.logic.automaton import automaton_to_dot
from ltlsyn.logic.formula import Formula, parse
from ltlsyn.logic.robust import AtomKind, robustify
from ltlsyn.logic.spot.translation import translate

__all__ = ["COMMANDS", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_INTERNAL", "build_parser", "main"]

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 5


class _UsageError(Exception):
    """A command-line usage error (argparse's), reported in one line."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors become one line on stderr, exit status 2."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _region_list(text: str) -> list[str]:
    return [name.strip() for name in text.split(",")]


# ------------------------------------------------------------------------- automaton


def add_automaton_command(subparsers: argparse._SubParsersAction) -> None:
    """Declare ``ltlsyn automaton FORMULA [--regions ...] [--eps E] [--hoa|--dot]``."""
    cmd = subparsers.add_parser(
        "automaton",
        help="formula -> NNF -> eps-robust formula -> Buchi automaton (Spot)",
        description=(
            "Parse an LTL formula over region names, print its negation normal form, "
            "its eps-robust version (positive atoms p -> p_in on the eps-contracted "
            "region, negated atoms !p -> !p_near on the eps-expanded region) and the "
            "size of the state-based Buchi automaton of the robust formula."
        ),
    )
    cmd.add_argument("formula", help="LTL in Spot syntax, e.g. 'F r2 & (!r2 U r1) & G !r3'")
    cmd.add_argument(
        "--regions",
        type=_region_list,
        metavar="R1,R2,...",
        help="the known region names; every atom must be one of them",
    )
    cmd.add_argument("--eps", type=positive_float, metavar="E", help="the tolerance eps > 0")
    output = cmd.add_mutually_exclusive_group()
    output.add_argument("--hoa", action="store_true", help="print the automaton in HOA format")
    output.add_argument("--dot", action="store_true", help="print the automaton in DOT format")
    cmd.set_defaults(run=run_automaton)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _summary(formula: Formula, eps: float | None, out: TextIO) -> None:
    robust = robustify(formula)
    aut = translate(robust)
    eps_text = "eps" if eps is None else f"eps = {eps:g}"
    polarity = ", ".join(f"{a} {p.value}" for a, p in formula.polarity.items()) or "(no atoms)"
    rows = [
        ("formula", formula.text),
        ("nnf", formula.nnf),
        ("polarity", polarity),
        ("robust", robust.text),
    ]
    width = max([len(name) for name in robust.atoms] + [1])
    atom_lines = [
        f"{name:<{width}}  "
        + (
            f"X_{atom.region}^eps   the {eps_text} contraction of region {atom.region}"
            if atom.kind is AtomKind.CONTRACTED
            else f"X_{atom.region}^-eps  the {eps_text} expansion of region {atom.region}"
        )
        for name, atom in robust.atoms.items()
    ] or ["(none)"]
    rows += [("atoms", line) for line in atom_lines]
    rows.append(
        (
            "automaton",
            f"{_count(aut.n_states, 'state')}, {_count(aut.n_edges, 'edge')}, "
            f"{len(aut.accepting)} accepting (state-based Buchi, of the robust formula)",
        )
    )
    previous = None
    for name, value in rows:
        out.write(f"{name if name != previous else '':<10} {value}\n")
        previous = name


def run_automaton(args: argparse.Namespace) -> int:
    """Run ``ltlsyn automaton`` on parsed arguments; returns the exit status.

    Examples
    --------
    >>> args = build_parser().parse_args(["automaton", "F a", "--dot"])
    >>> run_automaton(args)  # doctest: +ELLIPSIS
    digraph buchi {
    ...
    0
    """
    formula = parse(args.formula, regions=args.regions)
    if args.hoa:
        sys.stdout.write(translate(robustify(formula)).hoa.rstrip("\n") + "\n")
    elif args.dot:
        sys.stdout.write(automaton_to_dot(translate(robustify(formula))) + "\n")
    else:
        _summary(formula, args.eps, sys.stdout)
    return EXIT_OK


# ------------------------------------------------------------------------- driver

#: The ``add_<name>_command`` functions, one per subcommand.
COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    add_solve_command,
    add_check_command,
    add_automaton_command,
    add_certify_command,
    add_simulate_command,
]


def _add_debug_flag(
    parser: argparse.ArgumentParser, *, default: object = argparse.SUPPRESS
) -> None:
    # SUPPRESS on subcommands so that 'ltlsyn --debug CMD' is not reset by CMD's default.
    parser.add_argument(
        "--debug", action="store_true", default=default, help="show tracebacks of errors"
    )


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ltlsyn")
    except PackageNotFoundError:  # pragma: no cover - run from a checkout without install
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    """The ``ltlsyn`` argument parser with every subcommand of :data:`COMMANDS`.

    Examples
    --------
    >>> args = build_parser().parse_args(["automaton", "F r1", "--regions", "r1,r2", "--hoa"])
    >>> args.command, args.regions, args.hoa, args.debug
    ('automaton', ['r1', 'r2'], True, False)
    """
    parser = _Parser(
        prog="ltlsyn",
        description="Event-triggered controller synthesis under LTL constraints.",
    )
    _add_debug_flag(parser, default=False)
    parser.add_argument("--version", action="version", version=f"ltlsyn {_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add_command in COMMANDS:
        add_command(subparsers)
    for command in subparsers.choices.values():  # 'ltlsyn CMD ... --debug' works too
        _add_debug_flag(command)
    return parser


#: The exit status when the reader of the output closed it, as a shell reports a
#: process that SIGPIPE ended (128 + 13).
EXIT_BROKEN_PIPE = 141


def _silence_stdout() -> None:
    """Point standard output at the null device, so the exit's flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file behind sys.stdout
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ltlsyn`` command line; returns the exit status.

    Examples
    --------
    >>> main(["automaton", "G !r3", "--regions", "r3"])  # doctest: +NORMALIZE_WHITESPACE
    formula    G!r3
    nnf        G!r3
    polarity   r3 negative
    robust     G!r3_near
    atoms      r3_near  X_r3^-eps  the eps expansion of region r3
    automaton  1 state, 1 edge, 1 accepting (state-based Buchi, of the robust formula)
    0
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"ltlsyn: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    try:
        return int(args.run(args))
    except BrokenPipeError:  # the reader went away (``ltlsyn check M | head -2``): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except USER_ERRORS as exc:
        if args.debug:
            raise
        print(f"ltlsyn: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug: say so in one line, the traceback with --debug
        if args.debug:
            raise
        detail = " ".join(str(exc).split())
        print(
            f"ltlsyn: internal error: {type(exc).__name__}: {detail} (a bug in ltlsyn or a "
            "dependency; rerun with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
