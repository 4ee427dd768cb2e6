"""Product benchmark: accepting-lasso search on N×N grids against Spot and networkx.

Run ``python -m benchmarks.product`` (options: ``--sizes``, ``--repeats``,
``--networkx-max-n``, ``--quick`` for a smoke run at N = 20, 40 that writes
``product_quick.json`` instead).  It prints a table and writes
``benchmarks/results/product.json``: one row per (N, formula, impl) with ``N``,
``formula``, ``impl``, ``product_states``, ``product_edges``, ``seconds``
(median of the repeats), ``cost`` and details, plus a summary with the ratios
and the fitted exponent of time against N².

Instance: an N×N 4-connected grid FTS with a self-loop on every cell, cell
centres one unit apart (cost = Euclidean distance, so 1 per move and 0 per
stay), start in the top-left corner; ``a`` on a block in the top-right
corner, ``b`` on a block in the bottom-right corner, ``c`` on a wall between
them that reaches the right edge (each N/5 cells thick).

Implementations, in the same process on the same instance:

* ``fast``: :func:`ltlsyn.planning.build_product` (reachable part, one
  vectorized pass) + :func:`ltlsyn.planning.find_lasso` ``mode="fast"``;
* ``fast_early_stop``: the same search on a product explored on the fly that
  stops once a lasso is in sight (``stop_at_lasso=True``);
* ``optimal``: the whole reachable product + ``mode="optimal"`` (exact minimum
  of prefix + cycle cost);
* ``spot``: Spot's own on-the-fly product and emptiness check of the FTS (as a
  Kripke-like HOA automaton, :func:`ltlsyn.io.fts_to_hoa`) with the
  formula's automaton, via :func:`ltlsyn.logic.spot.hoa_intersects`; only the
  check is timed (``seconds``), parsing is reported as ``parse_seconds``;
* ``networkx``: the obvious Python implementation of the optimal search: the
  reachable product as an ``nx.DiGraph`` built by a loop, strongly connected
  components, a multi-source Dijkstra from the initial states, then for each
  accepting state on a cycle, in order of its prefix cost, a Dijkstra from it
  (cut off at the best total so far) for its cheapest cycle, stopping when the
  prefix cost alone reaches the best total.  Its cost must equal ``optimal``'s.

Targets (2-core machine): ``fast`` within 2× of ``spot``; ``optimal`` at least
10× faster than ``networkx``; time growing linearly in N² (exponent ≈ 1).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import statistics
import time
from pathlib import Path

import networkx as nx
import numpy as np

from abstraction.certify.fts import FTS
from ltlsyn.io.export import fts_to_hoa
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.logic.spot.decisions import hoa_intersects
from ltlsyn.logic.spot.translation import translate
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.costs import transition_costs
from ltlsyn.planning.lasso import Lasso, find_lasso
from tests.ltlsyn.planning.random_fts import grid_fts

RESULTS = Path(__file__).parent / "results" / "product.json"
FORMULAS = ("GF a & GF b & G !c", "F(a & F(b & F c))", "(!b U a) & F b & G !c")
SIZES = (50, 100, 200, 400)
QUICK_SIZES = (20, 40)


def benchmark_fts(n: int) -> FTS:
    """The N×N grid with the a, b, c blocks described in the module docstring."""
    k = max(1, n // 5)

    def label_of(r: int, c: int) -> frozenset[str]:
        if r < k and c >= n - k:
            return frozenset({"a"})
        if r >= n - k and c >= n - k:
            return frozenset({"b"})
        if 2 * k <= r < 3 * k and c >= 2 * k:
            return frozenset({"c"})
        return frozenset()

    return grid_fts(n, n, label_of)


def networkx_optimal(fts: FTS, aut: BuchiAutomaton, cell0: int, costs: np.ndarray) -> dict:
    """The straightforward networkx implementation (see the module docstring)."""
    successors: dict[tuple[int, frozenset[str]], list[int]] = {}

    def moves(q: int, label: frozenset[str]) -> list[int]:
        key = (q, label)
        if key not in successors:
            successors[key] = sorted(
                {
                    int(t)
                    for s, t, g in zip(aut.sources, aut.targets, aut.guards, strict=True)
                    if s == q and g.holds(label & frozenset(aut.atoms))
                }
            )
        return successors[key]

    graph = nx.DiGraph()
    initial = [(cell0, q) for q in moves(aut.initial, fts.labels[cell0])]
    graph.add_nodes_from(initial)
    stack, seen = list(initial), set(initial)
    out = [fts.out_transitions(c).tolist() for c in range(fts.n_cells)]
    targets = fts.targets.tolist()
    while stack:
        cell, q = node = stack.pop()
        for e in out[cell]:
            nxt_cell = targets[e]
            for nxt_q in moves(q, fts.labels[nxt_cell]):
                nxt = (nxt_cell, nxt_q)
                w = float(costs[e])
                if not graph.has_edge(node, nxt) or graph[node][nxt]["weight"] > w:
                    graph.add_edge(node, nxt, weight=w)
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append(nxt)
    on_cycle = set()
    for component in nx.strongly_connected_components(graph):
        if len(component) > 1:
            on_cycle |= component
    on_cycle |= {u for u, v in nx.selfloop_edges(graph)}
    prefix = nx.multi_source_dijkstra_path_length(graph, set(initial))
    candidates = sorted(
        (d, s) for s, d in prefix.items() if s[1] in aut.accepting and s in on_cycle
    )
    best = math.inf
    for d, s in candidates:
        if d >= best:
            break
        back = nx.single_source_dijkstra_path_length(graph, s, cutoff=best - d)
        cycle = min(
            (back[u] + graph[u][s]["weight"] for u in graph.predecessors(s) if u in back),
            default=math.inf,
        )
        best = min(best, d + cycle)
    return {"cost": best, "states": graph.number_of_nodes(), "edges": graph.number_of_edges()}


def measure(n: int, text: str, repeats: int, with_networkx: bool) -> list[dict]:
    fts = benchmark_fts(n)
    aut = translate(text)
    base = {"N": n, "formula": text, "cells": fts.n_cells, "transitions": fts.n_transitions}
    hoa_start = time.perf_counter()
    fts_hoa = fts_to_hoa(fts, 0, aut.atoms)
    hoa_seconds = time.perf_counter() - hoa_start

    def search(mode: str, **options):
        prod = build_product(fts, aut, 0, **options)
        return prod, find_lasso(prod, mode=mode)

    runs = {
        "fast": lambda: search("fast"),
        "fast_early_stop": lambda: search("fast", stop_at_lasso=True),
        "optimal": lambda: search("optimal"),
        "build": lambda: (build_product(fts, aut, 0), None),
        "spot": lambda: hoa_intersects(fts_hoa, aut.hoa),
    }
    times: dict[str, list[float]] = {name: [] for name in runs}
    parse: list[float] = []
    results: dict[str, object] = {}
    for _ in range(repeats):  # interleaved, so that load drifts hit every impl alike
        for name, run in runs.items():
            gc.collect()
            start = time.perf_counter()
            results[name] = run()
            elapsed = time.perf_counter() - start
            if name == "spot":
                times[name].append(results[name].seconds)
                parse.append(elapsed - results[name].seconds)
            else:
                times[name].append(elapsed)
    seconds = {name: statistics.median(ts) for name, ts in times.items()}
    whole, best = results["optimal"]
    optimal_cost = best.cost if isinstance(best, Lasso) else None
    rows = []
    for name in ("fast", "fast_early_stop", "optimal"):
        prod, lasso = results[name]
        rows.append(
            {
                **base,
                "impl": name,
                "product_states": prod.n_states,
                "product_edges": prod.n_edges,
                "complete": prod.complete,
                "seconds": seconds[name],
                "cost": lasso.cost if isinstance(lasso, Lasso) else None,
            }
        )
    rows[-1]["build_seconds"] = seconds["build"]
    nonempty = results["spot"].nonempty
    rows.append(
        {
            **base,
            "impl": "spot",
            "product_states": whole.n_states,
            "product_edges": whole.n_edges,
            "seconds": seconds["spot"],
            "parse_seconds": statistics.median(parse),
            "hoa_text_seconds": hoa_seconds,
            "nonempty": nonempty,
            "cost": None,
        }
    )
    if (optimal_cost is not None) != nonempty:
        raise SystemExit(f"disagreement with Spot on N={n}, {text!r}")
    if with_networkx:
        gc.collect()
        start = time.perf_counter()
        baseline = networkx_optimal(fts, aut, 0, transition_costs(fts, "distance"))
        elapsed = time.perf_counter() - start
        theirs = baseline["cost"] if math.isfinite(baseline["cost"]) else None
        rows.append(
            {
                **base,
                "impl": "networkx",
                "product_states": baseline["states"],
                "product_edges": baseline["edges"],
                "seconds": elapsed,
                "cost": theirs,
                "repeats": 1,
            }
        )
        agree = (theirs is None) == (optimal_cost is None) and (
            theirs is None or math.isclose(theirs, optimal_cost, rel_tol=1e-9, abs_tol=1e-9)
        )
        if not agree:
            raise SystemExit(
                f"networkx cost {theirs} differs from optimal {optimal_cost} on N={n}, {text!r}"
            )
    for row in rows:
        row.setdefault("repeats", repeats)
    return rows


def exponent(rows: list[dict], impl: str, text: str) -> float | None:
    """Least-squares slope of log(seconds) against log(N²)."""
    pts = [
        (r["N"] ** 2, r["seconds"])
        for r in rows
        if r["impl"] == impl and r["formula"] == text and r["seconds"] > 0
    ]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def summarize(rows: list[dict]) -> dict:
    by = {(r["N"], r["formula"], r["impl"]): r for r in rows}
    ratios = []
    for (n, text, impl), row in by.items():
        if impl != "optimal":
            continue
        spot = by[(n, text, "spot")]["seconds"]
        entry = {"N": n, "formula": text, "fast_over_spot": by[(n, text, "fast")]["seconds"] / spot}
        if (n, text, "networkx") in by:
            entry["networkx_over_optimal"] = by[(n, text, "networkx")]["seconds"] / row["seconds"]
        ratios.append(entry)
    exponents = {
        impl: {text: exponent(rows, impl, text) for text in FORMULAS}
        for impl in ("fast", "fast_early_stop", "optimal", "spot", "networkx")
    }
    fast_ok = all(r["fast_over_spot"] <= 2.0 for r in ratios)
    nx_ratios = [r["networkx_over_optimal"] for r in ratios if "networkx_over_optimal" in r]
    return {
        "ratios": ratios,
        "exponent_vs_N2": exponents,
        "targets": {
            "fast_within_2x_of_spot": fast_ok,
            "worst_fast_over_spot": max(r["fast_over_spot"] for r in ratios),
            "optimal_10x_faster_than_networkx": bool(nx_ratios) and min(nx_ratios) >= 10.0,
            "least_networkx_over_optimal": min(nx_ratios) if nx_ratios else None,
        },
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--networkx-max-n",
        type=int,
        default=max(SIZES),
        help="run the networkx baseline only up to this N (it is slow)",
    )
    parser.add_argument("--quick", action="store_true", help=f"sizes {QUICK_SIZES}, 1 repeat")
    args = parser.parse_args(argv)
    sizes, repeats = (QUICK_SIZES, 1) if args.quick else (args.sizes, args.repeats)
    rows: list[dict] = []
    header = (
        f"{'N':>4} {'formula':<24} {'impl':<15} {'states':>9} {'edges':>9} "
        f"{'seconds':>9} {'cost':>8}  note"
    )
    print(header)
    print("-" * len(header))
    for n in sizes:
        for text in FORMULAS:
            new = measure(n, text, repeats, with_networkx=n <= args.networkx_max_n)
            rows += new
            by = {r["impl"]: r for r in new}
            for row in new:
                note = ""
                if row["impl"].startswith("fast"):
                    note = f"{row['seconds'] / by['spot']['seconds']:.2f}x spot"
                elif row["impl"] == "networkx":
                    note = f"{row['seconds'] / by['optimal']['seconds']:.1f}x optimal"
                elif row["impl"] == "spot":
                    note = f"parse {row['parse_seconds']:.3f} s"
                cost = "-" if row["cost"] is None else f"{row['cost']:.0f}"
                print(
                    f"{n:>4} {text:<24} {row['impl']:<15} {row['product_states']:>9} "
                    f"{row['product_edges']:>9} {row['seconds']:>9.4f} {cost:>8}  {note}"
                )
    summary = summarize(rows)
    print("\nexponent of time vs N² (least squares over the sizes run):")
    for impl, per in summary["exponent_vs_N2"].items():
        values = ", ".join(f"{t}: {'-' if v is None else f'{v:.2f}'}" for t, v in per.items())
        print(f"  {impl:<15} {values}")
    print("targets:", json.dumps(summary["targets"]))
    # a smoke run must not overwrite the committed results
    out = RESULTS.with_name("product_quick.json") if args.quick else RESULTS
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"rows": rows, "summary": summary}, indent=2) + "\n")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
