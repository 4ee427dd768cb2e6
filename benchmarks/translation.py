"""Translation benchmark: Spot's high-effort translation against the bounded one.

Run ``python -m benchmarks.translation`` (options: ``--repeats``, ``--cap``).  It
prints a table and writes ``benchmarks/results/translation.json``.

For each formula family the baseline, measured in the same process, is what the
Spot adapter did before translation was bounded: Spot's high-effort translation
(:data:`ltlsyn.logic.spot.TRANSLATION_OPTIONS`) with no time limit.  So that
a stall does not stall the benchmark, the baseline runs with a high-effort
budget of ``--cap`` seconds: a row whose baseline shows ``> cap`` did not
finish in that time.  Against it, :func:`ltlsyn.logic.spot.translate_bounded`
with the default budget (2 s at high effort in a child process, then low
effort; formulas of at most :data:`~ltlsyn.logic.spot.INLINE_NODES` nodes in
process).  Columns: nodes, the effort and state count of each, wall seconds
(median of the repeats; wall, not CPU time, since the work happens in child
processes) and their ratio.  The cache of translations is cleared before each
call.  Two last rows: the cost of isolation itself, the median round trip of
an empty computation in a child process (:func:`ltlsyn.logic.isolation.run_isolated`);
and the worst high-effort time over random formulas small enough to be
translated in process (:func:`inline_sweep`), which is what justifies
translating them there without a time bound.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import spot

import ltlsyn.logic.spot.translation as adapter
from ltlsyn.logic.budget import DEFAULT_BUDGET, Effort, TranslationBudget
from ltlsyn.logic.isolation import Status, run_isolated
from ltlsyn.logic.spot.parsing import parse_ltl
from ltlsyn.logic.spot.translation import translate_bounded

RESULTS = Path(__file__).parent / "results" / "translation.json"


def fairness(n: int) -> str:
    return " & ".join(f"(GF p{i} -> GF q{i})" for i in range(n))


def response(n: int) -> str:
    return " & ".join(f"G(p{i} -> F q{i})" for i in range(n))


def patrol(n: int) -> str:
    return " & ".join([f"GF r{i}" for i in range(n)] + [f"G !o{i}" for i in range(n)])


def sequence(n: int) -> str:
    text = f"p{n - 1}"
    for i in reversed(range(n - 1)):
        text = f"p{i} & F({text})"
    return f"F({text})"


FORMULAS = {
    "paper_example2": "F r2 & (!r2 U r1) & G !r3",
    "fairness_2": fairness(2),
    "fairness_3": fairness(3),
    "fairness_4": fairness(4),
    "fairness_5": fairness(5),
    "response_5": response(5),
    "response_6": response(6),
    "patrol_6": patrol(6),
    "sequence_8": sequence(8),
}


def _timed(text: str, budget: TranslationBudget, repeats: int, *, once_if_low: bool) -> dict:
    """Median wall seconds of ``repeats`` uncached translations (one, if it fell back)."""
    seconds, done = [], None
    for _ in range(repeats):
        adapter.spot_translation.cache_clear()
        start = time.perf_counter()
        done = translate_bounded(text, budget=budget)
        seconds.append(time.perf_counter() - start)
        if once_if_low and done.effort is Effort.LOW:
            break
    return {
        "effort": done.effort.value,
        "isolated": done.isolated,
        "states": done.automaton.n_states,
        "seconds": statistics.median(seconds),
    }


def _high_effort_seconds(text: str, cap: float) -> float | None:
    """Wall seconds of Spot's high-effort translation in a child process (None: > cap)."""
    f = spot.formula(text)

    def work() -> bytes:
        start = time.perf_counter()
        spot.translate(f, *adapter.TRANSLATION_OPTIONS)
        return repr(time.perf_counter() - start).encode()

    outcome = run_isolated(work, seconds=cap)
    return float(outcome.data) if outcome.status is Status.DONE else None


def inline_sweep(count: int, cap: float) -> dict:
    """Worst high-effort time over random formulas small enough to be translated inline.

    Spot's ``randltl`` (no ``X``; two priority settings: many ``F``/``G``, many
    ``U``/``R``), 6 atoms, tree sizes around :data:`~ltlsyn.logic.spot.INLINE_NODES`;
    kept if at most that many nodes.
    """
    times: list[float] = []
    over_cap = 0
    priorities = ("xor=0,X=0,F=3,G=3,implies=2,equiv=1", "xor=1,X=0,U=2,R=2")
    limit = adapter.INLINE_NODES
    for seed, prio in enumerate(priorities):
        generator = spot.randltl(
            6, count, tree_size=(limit - 8, limit + 4), seed=seed, ltl_priorities=prio
        )
        for f in generator:
            text = str(f)
            if parse_ltl(text).n_nodes > limit:
                continue
            seconds = _high_effort_seconds(text, cap)
            if seconds is None:
                over_cap += 1
            else:
                times.append(seconds)
    times.sort()
    return {
        "formulas": len(times) + over_cap,
        "max_nodes": limit,
        "over_cap": over_cap,
        "median_seconds": statistics.median(times),
        "p99_seconds": times[int(0.99 * (len(times) - 1))],
        "max_seconds": times[-1],
    }


def run(repeats: int, cap: float, random_count: int) -> dict:
    baseline_budget = TranslationBudget(high_effort_seconds=cap, fallback_seconds=600)
    rows = []
    for name, text in FORMULAS.items():
        # a stalled baseline is measured once: it only says 'more than cap'
        base = _timed(text, baseline_budget, repeats, once_if_low=True)
        stalled = base["effort"] == Effort.LOW.value
        bounded = _timed(text, DEFAULT_BUDGET, repeats, once_if_low=False)
        rows.append(
            {
                "formula": name,
                "text": text,
                "nodes": parse_ltl(text).n_nodes,
                "baseline_states": None if stalled else base["states"],
                "baseline_seconds": None if stalled else base["seconds"],
                "baseline_finished_within_cap": not stalled,
                "bounded_effort": bounded["effort"],
                "bounded_isolated": bounded["isolated"],
                "bounded_states": bounded["states"],
                "bounded_seconds": bounded["seconds"],
                "seconds_ratio_bounded_vs_baseline": (
                    None if stalled else bounded["seconds"] / base["seconds"]
                ),
            }
        )
    trips = []
    for _ in range(max(repeats, 20)):
        start = time.perf_counter()
        run_isolated(lambda: b"", seconds=60)
        trips.append(time.perf_counter() - start)
    return {
        "python": platform.python_version(),
        "cap_seconds": cap,
        "repeats": repeats,
        "default_budget": {
            "high_effort_seconds": DEFAULT_BUDGET.high_effort_seconds,
            "fallback_seconds": DEFAULT_BUDGET.fallback_seconds,
        },
        "inline_nodes": adapter.INLINE_NODES,
        "isolation_round_trip_seconds": statistics.median(trips),
        "inline_sweep": inline_sweep(random_count, cap),
        "rows": rows,
    }


def _table(result: dict) -> str:
    cap = result["cap_seconds"]
    head = (
        f"{'formula':15} {'nodes':>5}  {'high effort (baseline)':>24}  "
        f"{'bounded':>24}  {'ratio':>6}"
    )
    lines = [head, "-" * len(head)]
    for r in result["rows"]:
        if r["baseline_finished_within_cap"]:
            base = f"{r['baseline_states']:5d} st {r['baseline_seconds']:9.4f} s"
            ratio = f"{r['seconds_ratio_bounded_vs_baseline']:6.2f}"
        else:
            base, ratio = f"{'':8} > {cap:g} s", "   -  "
        where = "child" if r["bounded_isolated"] else "inline"
        bounded = (
            f"{r['bounded_states']:5d} st {r['bounded_effort']:4} {where:6} "
            f"{r['bounded_seconds']:7.3f} s"
        )
        lines.append(f"{r['formula']:15} {r['nodes']:5d}  {base:>24}  {bounded:>24}  {ratio}")
    lines.append(
        f"isolation round trip (fork, pipe, wait): "
        f"{result['isolation_round_trip_seconds'] * 1e3:.1f} ms (median)"
    )
    sweep = result["inline_sweep"]
    lines.append(
        f"high effort on {sweep['formulas']} random formulas of <= {sweep['max_nodes']} nodes: "
        f"median {sweep['median_seconds'] * 1e3:.1f} ms, p99 {sweep['p99_seconds'] * 1e3:.1f} ms, "
        f"max {sweep['max_seconds'] * 1e3:.1f} ms, {sweep['over_cap']} over {cap:g} s"
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cap", type=float, default=30.0, help="baseline cap in seconds")
    parser.add_argument(
        "--random", type=int, default=1000, help="random formulas per priority setting"
    )
    args = parser.parse_args()
    result = run(args.repeats, args.cap, args.random)
    print(_table(result))
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
