"""Robust labels of the used cells, checked exactly against the regions they stand for.

A cell labelled ``p_in`` must lie in region ``p`` contracted by the label margin
``m`` (every vertex: ``a·v + m‖a‖ ≤ b`` for each row of a polytope, ``‖v − c‖ ≤ r −
m`` for a ball; a simplex is the hull of its vertices); a cell not labelled
``p_near`` must keep ``m`` away from region ``p``: for a ball the exact squared
distance from the centre to the simplex is at least ``(r + m)²``; for a polytope
``{Ax ≤ b}`` the bundle's Farkas multipliers ``y ≥ 0`` give ``w = −Aᵀy`` with
``w·x ≥ −bᵀy`` on the region, so ``−bᵀy − max_v w·v ≥ m ‖w‖`` proves the distance
(docs/controller.md §3).  ``‖a‖`` and ``‖w‖`` are bounded above by rationals.

Examples
--------
>>> from fractions import Fraction as F
>>> t = Tally()
>>> square = {"kind": "polytope", "A": [[1, 0], [-1, 0], [0, 1], [0, -1]], "b": [1, 1, 1, 1]}
>>> cell = [[F(0), F(0)], [F(1, 2), F(0)], [F(0), F(1, 2)]]
>>> _inside(t, cell, square, F(1, 2), CheckKind.LABEL, "cell 0", "square"), t.failures
(None, [])
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import Any

from ltlsyn.certificate.exact import Vec, dot, nearest_sq_distance, q, qvec, sqrt_upper, sub
from ltlsyn.certificate.report import CheckKind, Tally
from ltlsyn.runtime.bundle import ControllerBundle

__all__ = ["check_labels"]


def check_labels(
    t: Tally, b: ControllerBundle, raw: Mapping[str, Any], vertices: Callable[[int], list[Vec]]
) -> None:
    """The robust labels, the workspace and the label margin (see the module docstring)."""
    m = q(b.label_margin)
    lookahead = q(b.dynamics.lookahead)
    t.check(
        m >= q(b.eps) * (1 - q(b.safety)) + lookahead,
        CheckKind.TRIGGER,
        "label_margin",
        "covers the tube radius (1 - safety) eps plus the look-ahead offset",
        float(q(b.eps) * (1 - q(b.safety)) + lookahead - m),
    )
    t.check(0 < b.safety < 1, CheckKind.TRIGGER, "trigger.safety", "0 < safety < 1", 1.0)
    t.check(b.gain > 0, CheckKind.TRIGGER, "trigger.gain", "gain > 0", -b.gain)
    witnesses = {(w["cell"], w["atom"]): w["multipliers"] for w in raw.get("separations", [])}
    certified = sorted(
        {c for s in b.segments for c in s.route} | {c for s in b.segments for c, _ in s.feeders}
    )
    atoms = raw["atoms"]
    index = b.cell_index()
    for cell in certified:
        V = vertices(cell)
        label = set(b.cells[index[cell]].labels)
        _inside(t, V, raw["workspace"], m, CheckKind.WORKSPACE, f"cell {cell}", "workspace")
        for atom, info in atoms.items():
            region = raw["regions"][info["region"]]
            where = f"cell {cell}, atom {atom}"
            if info["kind"] == "in" and atom in label:
                _inside(t, V, region, m, CheckKind.LABEL, where, info["region"])
            elif info["kind"] == "near" and atom not in label:
                _outside(t, V, region, m, where, info["region"], witnesses.get((cell, atom)))


def _inside(
    t: Tally,
    V: list[Vec],
    region: Mapping[str, Any],
    m: Fraction,
    kind: CheckKind,
    where: str,
    name: str,
) -> None:
    if region["kind"] == "ball":
        c, r = qvec(region["center"]), q(region["radius"])
        worst = max(dot(sub(v, c), sub(v, c)) for v in V) - (r - m) ** 2
        t.check(
            r > m and worst <= 0,
            kind,
            where,
            f"the cell lies in {name} contracted by {float(m):.6g}",
            float(worst),
        )
        return
    worst = max(
        dot(qvec(a), v) + m * sqrt_upper(dot(qvec(a), qvec(a))) - q(b)
        for a, b in zip(region["A"], region["b"], strict=True)
        for v in V
    )
    t.check(
        worst <= 0,
        kind,
        where,
        f"the cell lies in {name} contracted by {float(m):.6g}",
        float(worst),
    )


def _outside(
    t: Tally,
    V: list[Vec],
    region: Mapping[str, Any],
    m: Fraction,
    where: str,
    name: str,
    multipliers: Any,
) -> None:
    if region["kind"] == "ball":
        c, r = qvec(region["center"]), q(region["radius"])
        gap = nearest_sq_distance(V, c) - (r + m) ** 2
        t.check(
            gap >= 0,
            CheckKind.LABEL,
            where,
            f"the cell keeps {float(m):.6g} away from {name}",
            -float(gap),
        )
        return
    if multipliers is None:
        t.check(False, CheckKind.LABEL, where, f"a separation witness from {name}", 1.0)
        return
    y = qvec(multipliers)
    A, b = [qvec(a) for a in region["A"]], qvec(region["b"])
    if len(y) != len(A) or len(b) != len(A):
        rows = f"a separation witness with one multiplier per row of {name}"
        t.check(False, CheckKind.LABEL, where, rows, 1.0)
        return
    n = len(V[0])
    w = [-sum((yi * a[d] for yi, a in zip(y, A, strict=True)), Fraction(0)) for d in range(n)]
    low_region = -dot(b, y)  # min over the region of w·x is at least this (Farkas)
    gap = low_region - max(dot(w, v) for v in V) - m * sqrt_upper(dot(w, w))
    t.check(
        all(yi >= 0 for yi in y) and gap >= 0 and any(wi != 0 for wi in w),
        CheckKind.LABEL,
        where,
        f"the cell keeps {float(m):.6g} away from {name}",
        -float(gap),
    )
