"""Partition benchmark: the ε-robust conforming simplicial partition alone.

Run ``python -m benchmarks.partition`` (options: ``--repeats``).  It prints a table
and writes ``benchmarks/results/partition.json``: one row per scene and
``max_cell_size`` with ``cells``, ``seconds`` (median of the repeats),
``cells_per_second``, the shape quality of the cells (``n!·volume / longest
edge^n``; 0.5 for the Kuhn triangles, smaller is thinner: minimum, 0.1 % quantile,
count below 1e-3), and, for the 2-D scene, the baseline measured in the same
process: a TuLiP-style ``prop2part`` written with the ``polytope`` package (split
every cell into its intersection with and its difference from each region in
turn; exact, convex, unrefined cells), reported as seconds per cell and as the
ratio of its seconds per cell to ours.

Scenes: ``2d-ten-regions`` is the scene of :mod:`benchmarks.abstraction`
(workspace ``[0, 10]²`` contracted by ε = 0.1, five contracted and five expanded
polytopic regions); ``3d-six-regions`` is a ``[0, 4]³`` workspace with boxes, a
hull, a contracted ball and an expanded box.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import Ball, contract, expand
from abstraction.partition.construction import build_partition
from abstraction.partition.simplicial import Partition
from benchmarks.abstraction import scene_2d, timed

RESULTS = Path(__file__).parent / "results" / "partition.json"


def scene_3d() -> tuple[Polytope, dict[str, Polytope]]:
    eps = 0.05
    hull = Polytope.from_vertices([[1, 1, 2.5], [2, 1.2, 2.4], [1.4, 2, 2.6], [1.5, 1.5, 3.4]])
    regions = {
        "a_in": contract(box([[0.5, 1.5], [0.5, 1.5], [0.3, 1.2]]), eps),
        "b_in": contract(box([[2.5, 3.6], [2.2, 3.5], [0.5, 1.8]]), eps),
        "c_in": contract(hull, eps),
        "ball_in": contract(Ball(center=[2.8, 1.0, 2.8], radius=0.7), eps, sides=8),
        "d_near": expand(box([[0.4, 1.4], [2.4, 3.5], [2.0, 3.5]]), eps, sides=4),
        "e_near": expand(box([[2.0, 3.0], [2.0, 2.6], [2.4, 3.4]]), eps, sides=4),
    }
    return contract(box([[0, 4], [0, 4], [0, 4]]), eps), regions


SCENES = {
    "2d-ten-regions": (scene_2d, [0.4, 0.2, 0.14, 0.1]),
    "3d-six-regions": (scene_3d, [0.8, 0.5]),
}


def quality(part: Partition) -> np.ndarray:
    corners = part.points[part.simplices]
    longest = np.zeros(part.n_cells)
    for i in range(part.n + 1):
        for j in range(i + 1, part.n + 1):
            longest = np.maximum(longest, np.linalg.norm(corners[:, i] - corners[:, j], axis=1))
    return part.volumes * math.factorial(part.n) / longest**part.n


def prop2part_polytope(workspace: Polytope, regions: dict[str, Polytope]) -> list:
    """Baseline: refine [W] by every region (intersection and difference), polytope package."""
    import polytope as pc

    cells = [pc.Polytope(workspace.A, workspace.b)]
    for region in regions.values():
        target = pc.Polytope(region.A, region.b)
        refined = []
        for cell in cells:
            inside = pc.intersect(cell, target)
            if pc.is_fulldim(inside):
                refined.append(inside)
            outside = pc.mldivide(cell, target)
            refined.extend(p for p in getattr(outside, "list_poly", [outside]) if pc.is_fulldim(p))
        cells = refined
    return cells


def run(repeats: int) -> list[dict]:
    rows = []
    for scene, (make, sizes) in SCENES.items():
        workspace, regions = make()
        baseline = None
        if workspace.n == 2:
            seconds, cells = timed(lambda w=workspace, r=regions: prop2part_polytope(w, r), 1)
            baseline = {"seconds": seconds, "cells": len(cells)}
        for size in sizes:
            seconds, part = timed(
                lambda w=workspace, r=regions, s=size: build_partition(w, r, max_cell_size=s),
                repeats,
            )
            q = quality(part)
            row = {
                "scene": scene,
                "max_cell_size": size,
                "cells": part.n_cells,
                "seconds": seconds,
                "cells_per_second": part.n_cells / seconds,
                "min_quality": float(q.min()),
                "quality_q001": float(np.quantile(q, 0.001)),
                "cells_quality_below_1e-3": int((q < 1e-3).sum()),
                "repeats": repeats,
            }
            if baseline is not None:
                per_cell = baseline["seconds"] / baseline["cells"]
                row.update(
                    baseline="prop2part with the polytope package",
                    baseline_cells=baseline["cells"],
                    baseline_seconds=baseline["seconds"],
                    baseline_seconds_per_cell=per_cell,
                    speedup_per_cell=per_cell / (seconds / part.n_cells),
                )
            rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rows = run(args.repeats)
    header = (
        f"{'scene':<16}{'size':>6}{'cells':>9}{'seconds':>9}{'cells/s':>10}"
        f"{'min q':>10}{'q<1e-3':>8}{'speedup/cell':>14}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        speed = f"{r['speedup_per_cell']:.0f}x" if "speedup_per_cell" in r else "-"
        print(
            f"{r['scene']:<16}{r['max_cell_size']:>6}{r['cells']:>9}{r['seconds']:>9.3f}"
            f"{r['cells_per_second']:>10.0f}{r['min_quality']:>10.1e}"
            f"{r['cells_quality_below_1e-3']:>8}{speed:>14}"
        )
    for r in rows:
        if "baseline_seconds" in r:
            print(
                f"baseline ({r['baseline']}): {r['baseline_cells']} cells in "
                f"{r['baseline_seconds']:.2f} s"
            )
            break
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
