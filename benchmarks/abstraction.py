"""Abstraction benchmark: ε-robust partition plus certified transitions on a ten-region scene.

Run ``python -m benchmarks.abstraction`` (options: ``--repeats``, ``--sample``).
It prints a table and writes ``benchmarks/results/abstraction.json``: one row per
dynamics with ``dynamics``, ``cells``, ``transitions``, ``seconds`` (partition +
FTS, medians of the repeats), ``partition_seconds``, ``transitions_seconds``,
``cells_per_second``, ``lp_method``, the target and whether it is met, and two
baselines measured in the same process on a sample of the same transitions and
extrapolated linearly to all of them:

* ``per_transition_linprog``: the same vertex LPs, one ``scipy.optimize.linprog``
  (HiGHS) call per transition and pass — what a straightforward implementation
  does (TuLiP-style); reported as ``speedup_vs_per_transition_linprog``;
* ``block_highs``: all vertex LPs of a 10× larger sample stacked into one
  sparse HiGHS LP per pass (``lp_method="highs"``); HiGHS time grows faster
  than linearly in the block count, so the extrapolation flatters it.

The table also shows the median and 99th percentile of the laws' largest
Lipschitz constant ``max_i L_γ^i`` (the event trigger's concern); the maximum
is in the JSON (it comes from the thinnest cells, see ``margin`` and
``max_gain`` in :mod:`abstraction.certify.transitions`).

Scene: workspace ``[0, 10]²`` contracted by ε = 0.1; ten fixed polytopic
regions, five to be entered (ε-contracted, atoms ``*_in``) and five to be
avoided (ε-expanded, ``*_near``); ``max_cell_size = 0.2`` gives more than
10,000 cells.  Targets (2-core machine): single integrator ≤ 2 s, affine with
drift and input bounds ≤ 30 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from abstraction.certify.conditions import input_set, lp_vertex_inputs, simplex_geometry
from abstraction.certify.transitions import certify_transitions, fts_from_certificates
from abstraction.dynamics.bounds import InputBounds
from abstraction.dynamics.systems import Affine, Unicycle, single_integrator
from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import contract, expand
from abstraction.partition.construction import build_partition

RESULTS = Path(__file__).parent / "results" / "abstraction.json"
EPS = 0.1
MAX_CELL_SIZE = 0.2

REGIONS = {
    "a": box([[1, 2.5], [1, 2]]),
    "b": box([[7, 9], [1, 2.2]]),
    "c": Polytope.from_vertices([[4, 4], [6, 4.5], [5, 6]]),
    "d": box([[1, 2], [7, 9]]),
    "e": Polytope.from_vertices([[7, 7], [9, 7.5], [8.5, 9], [7.2, 8.6]]),
    "f": box([[3, 4], [1, 3]]),
    "g": Polytope.from_vertices([[2.5, 4.5], [3.5, 4], [3.8, 5.5], [2.6, 6]]),
    "h": box([[5.5, 6.5], [7.5, 9.5]]),
    "i": Polytope.from_vertices([[6.5, 3], [8, 3.2], [7.5, 4.5]]),
    "j": box([[4, 5], [8, 9]]),
}

DRIFT = dict(A=[[-0.05, 0.02], [-0.02, -0.05]], B=[[1.0, 0.2], [0.0, 1.0]], c=[0.3, 0.25])
DYNAMICS = {
    "single-integrator": (single_integrator(2, 1.0), 2.0),
    "affine-drift-box": (Affine(**DRIFT, input_bounds=InputBounds.box(-1, 1, m=2)), 30.0),
    "affine-drift-octagon": (
        Affine(**DRIFT, input_bounds=InputBounds.inner_polygon(1.0, sides=8)),
        30.0,
    ),
    "unicycle-lookahead": (Unicycle(lookahead=0.2, v_max=1.0, omega_max=3.0), None),
}


def scene_2d():
    """The contracted workspace and the robust regions (even regions entered, odd avoided)."""
    robust = {}
    for k, (name, region) in enumerate(REGIONS.items()):
        if k % 2 == 0:
            robust[f"{name}_in"] = contract(region, EPS, name=name)
        else:
            robust[f"{name}_near"] = expand(region, EPS, name=name)
    return contract(box([[0, 10], [0, 10]]), EPS, name="workspace"), robust


def scene_partition():
    workspace, robust = scene_2d()
    return build_partition(workspace, robust, max_cell_size=MAX_CELL_SIZE)


def build(part, dyn):
    """What ``build_fts`` does, keeping the certificates (for the LP method used)."""
    certified = certify_transitions(part, dyn)
    return certified, fts_from_certificates(part, certified)


def timed(func, repeats):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def candidates(part):
    cells, facets = np.nonzero(part.neighbours >= 0)
    return np.r_[cells, np.arange(part.n_cells)], np.r_[facets, np.full(part.n_cells, -1)]


def baselines(part, dyn, sample, rng):
    """Seconds per transition: one linprog per transition and pass, and one block LP."""
    point = dyn.point_dynamics() if isinstance(dyn, Unicycle) else dyn
    geometry = simplex_geometry(part)
    inputs = input_set(point.input_bounds, 0.1, "benchmark")
    cells, facets = candidates(part)
    pick = np.sort(rng.choice(cells.size, size=min(sample, cells.size), replace=False))
    options = dict(margin=1e-3, slack_fraction=0.5, max_gain=1.0, lp_method="highs")
    start = time.perf_counter()
    for e in pick:
        lp_vertex_inputs(geometry, cells[e : e + 1], facets[e : e + 1], point, inputs, **options)
    per_call = (time.perf_counter() - start) / pick.size
    block = np.sort(rng.choice(cells.size, size=min(10 * sample, cells.size), replace=False))
    start = time.perf_counter()
    lp_vertex_inputs(geometry, cells[block], facets[block], point, inputs, **options)
    per_block = (time.perf_counter() - start) / block.size
    return per_call, per_block, int(cells.size)


def run(repeats, sample):
    rng = np.random.default_rng(0)
    partition_seconds, part = timed(scene_partition, repeats)
    rows = []
    for name, (dyn, target) in DYNAMICS.items():
        fts_seconds, (certified, fts) = timed(lambda dyn=dyn: build(part, dyn), repeats)
        method = certified.method
        per_call, per_block, n_candidates = baselines(part, dyn, sample, rng)
        total = partition_seconds + fts_seconds
        gains = [max(law.lipschitz) for law in fts.laws]
        exits = np.isfinite(fts.time_bounds)
        rows.append(
            {
                "dynamics": name,
                "cells": part.n_cells,
                "transitions": fts.n_transitions,
                "candidate_transitions": n_candidates,
                "seconds": total,
                "partition_seconds": partition_seconds,
                "transitions_seconds": fts_seconds,
                "cells_per_second": part.n_cells / total,
                "lp_method": method,
                "target_seconds": target,
                "meets_target": None if target is None else bool(total <= target),
                "per_transition_linprog_extrapolated_seconds": per_call * n_candidates,
                "speedup_vs_per_transition_linprog": per_call * n_candidates / fts_seconds,
                "block_highs_extrapolated_seconds": per_block * n_candidates,
                "speedup_vs_block_highs": per_block * n_candidates / fts_seconds,
                "baseline_sample": sample,
                "median_law_lipschitz": float(np.median(gains)),
                "p99_law_lipschitz": float(np.quantile(gains, 0.99)),
                "max_law_lipschitz": float(np.max(gains)),
                "median_exit_time_bound": float(np.median(fts.time_bounds[exits])),
                "repeats": repeats,
            }
        )
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (median)")
    parser.add_argument("--sample", type=int, default=200, help="baseline sample size")
    args = parser.parse_args(argv)
    rows = run(args.repeats, args.sample)
    header = (
        f"{'dynamics':<22}{'cells':>7}{'trans.':>8}{'part s':>8}{'FTS s':>8}{'total s':>9}"
        f"{'cells/s':>9}{'target':>8}{'method':>25}{'×linprog':>10}{'×block':>8}"
        f"{'med Lγ':>8}{'p99 Lγ':>8}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        target = "-" if r["target_seconds"] is None else f"{r['target_seconds']:.0f}"
        print(
            f"{r['dynamics']:<22}{r['cells']:>7}{r['transitions']:>8}"
            f"{r['partition_seconds']:>8.2f}{r['transitions_seconds']:>8.2f}{r['seconds']:>9.2f}"
            f"{r['cells_per_second']:>9.0f}{target:>8}{r['lp_method']:>25}"
            f"{r['speedup_vs_per_transition_linprog']:>10.0f}{r['speedup_vs_block_highs']:>8.1f}"
            f"{r['median_law_lipschitz']:>8.2f}{r['p99_law_lipschitz']:>8.2f}"
        )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(rows, indent=2) + "\n")
    print(f"\nwrote {RESULTS}")


if __name__ == "__main__":
    main()
