"""The certificate check: ``controller.json`` re-checked from the file alone, exactly.

:func:`certify` reads nothing but the bundle (no partition, FTS, planner, Spot or
LP solver) and checks, in exact rational arithmetic (:mod:`~ltlsyn.certificate.
exact`), every claim the controller's guarantee rests on (docs/controller.md §3):

``exit`` / ``invariance``
    Habets–van Schuppen's vertex conditions of every cell a route law certifies, for
    its planned exit facet ``j``: at every vertex ``∇λ_j · ẋ_v < 0`` (the flow
    leaves through ``j``), and for every other facet ``k`` at its vertices
    ``∇λ_k · ẋ_v ≥ 0`` (it never leaves through ``k``); a staying cell: the second
    for all facets.  ``ẋ_v = A v + B u_v + c`` with the law's own vertex input.
``input``
    Every vertex input of every law in the input polytope ``H u ≤ h``.
``time_bound``
    Each claimed exit-time bound ``T ≥ 1/L(α, β)`` (up to the executor's relative
    ``1e-9``), the bound of ``λ̇_j ≤ −(λ_j α + (1 − λ_j) β)``, with the logarithm
    bounded above.
``route``
    Consecutive route cells share the exit facet; each segment's cells and exits
    are the plan's steps; the segments cover the plan.
``label`` / ``workspace``
    Every certified cell labelled ``p_in`` lies in region ``p`` contracted by the
    label margin (``(1 − safety) ε`` plus the look-ahead offset), every cell not
    labelled ``p_near`` at least that far from region ``p`` (a ball exactly; a
    polytope through the bundle's Farkas multipliers), every cell in the
    workspace contracted by it.
``run``
    The lasso's cells and automaton states form an accepting run of the robust
    formula's automaton (the HOA in the bundle) on the cells' labels.
``log_norm``
    Each cell's log-norm bound ``M_c`` (what the trigger's error bound integrates)
    is at least ``λ_max((J + Jᵀ)/2)`` of the cell's closed loop ``J = A + B K_c``.
``trigger``
    The trigger's settings: a known kind, ``0 < safety < 1``, a label margin that
    covers the tube.

Examples
--------
>>> import ltlsyn
>>> from ltlsyn.io.controller_file import controller_bundle
>>> sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
>>> report = certify(controller_bundle(sol))
>>> report.ok, report.passed[CheckKind.EXIT] > 100
(True, True)
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ltlsyn.certificate.exact import (
    Vec,
    dot,
    inverse,
    inverse_log_mean_upper,
    lambda_max_bounded,
    q,
    qvec,
    sqrt_upper,
)
from ltlsyn.certificate.handovers import check_handovers
from ltlsyn.certificate.hoa import read_hoa
from ltlsyn.certificate.regions import check_labels
from ltlsyn.certificate.report import CertificateReport, CheckKind, Finding, Tally
from ltlsyn.certificate.spec import check_spec
from ltlsyn.exceptions import BundleError
from ltlsyn.runtime.bundle import ControllerBundle, DynamicsKind, SegmentData, read_bundle

__all__ = ["CheckKind", "Finding", "CertificateReport", "certify"]

#: Claimed exit-time bounds are checked up to this relative slack (the executor's deadline has it).
TIME_SLACK = Fraction(1, 10**9)


class _Cells:
    """Exact vertices and barycentric gradients of the bundle's cells (cached)."""

    def __init__(self, bundle: ControllerBundle) -> None:
        self.bundle = bundle
        self.index = bundle.cell_index()
        self.points = [qvec(p) for p in bundle.points.tolist()]
        self._grads: dict[int, list[Vec] | None] = {}
        self._bary: dict[int, list[Vec] | None] = {}

    def vertex_ids(self, cell: int) -> tuple[int, ...]:
        return self.bundle.cells[self.index[cell]].vertices

    def vertices(self, cell: int) -> list[Vec]:
        return [self.points[v] for v in self.vertex_ids(cell)]

    def gradients(self, cell: int) -> list[Vec] | None:
        """``∇λ_0 … ∇λ_n`` (inward normals of the facets opposite each vertex)."""
        if cell not in self._grads:
            V = self.vertices(cell)
            n = len(V) - 1
            M = [[V[c + 1][r] - V[0][r] for c in range(n)] for r in range(n)]
            inv = inverse(M)
            if inv is None:
                self._grads[cell] = None
            else:
                first = [-sum((row[i] for row in inv), Fraction(0)) for i in range(n)]
                self._grads[cell] = [first, *inv]
        return self._grads[cell]

    def affine_rows(self, cell: int) -> list[Vec] | None:
        """``T`` with ``λ(y) = T (y, 1)``: the inverse of ``[Vᵀ; 1ᵀ]``."""
        if cell not in self._bary:
            V = self.vertices(cell)
            n = len(V) - 1
            M = [[V[c][r] for c in range(n + 1)] for r in range(n)] + [[Fraction(1)] * (n + 1)]
            self._bary[cell] = inverse(M)
        return self._bary[cell]


class _Checker:
    def __init__(self, raw: Mapping[str, Any], bundle: ControllerBundle) -> None:
        self.raw, self.bundle = raw, bundle
        self.cells = _Cells(bundle)
        self.tally = Tally()
        flow = raw["flow"]
        self.A = [qvec(r) for r in flow["A"]]
        self.B = [qvec(r) for r in flow["B"]]
        self.c = qvec(flow["c"])
        self.H = [qvec(r) for r in flow["input_H"]]
        self.h = qvec(flow["input_h"])
        self.aut = read_hoa(raw["automaton"]["hoa"])
        dyn = bundle.dynamics
        self.speed_disc = (
            min(q(dyn.v_max), q(dyn.lookahead) * q(dyn.omega_max))
            if dyn.kind is DynamicsKind.UNICYCLE
            else None
        )

    def velocity(self, v: Vec, u: Vec) -> Vec:
        return [dot(a, v) + dot(b, u) + ci for a, b, ci in zip(self.A, self.B, self.c, strict=True)]

    # -- route laws ------------------------------------------------------------------
    def segment(self, seg: SegmentData) -> None:
        t = self.tally
        inputs = {p: qvec(u) for p, u in zip(seg.law_points, seg.law_inputs.tolist(), strict=True)}
        disc = self.speed_disc
        for p, u in inputs.items():
            if disc is not None:
                speed = dot(u, u) - disc * disc
                t.check(
                    speed <= 0,
                    CheckKind.INPUT,
                    f"segment {seg.index}, law point {p}",
                    f"|u| <= min(v_max, l omega_max) = {float(disc):g}",
                    speed,
                )
            worst = max(dot(a, u) - b for a, b in zip(self.H, self.h, strict=True))
            t.check(
                worst <= 0,
                CheckKind.INPUT,
                f"segment {seg.index}, law point {p}",
                "H u <= h",
                worst,
            )
        route = list(zip(seg.route, seg.exits + seg.overlap_exits, strict=True))
        times = seg.time_bounds.tolist()
        certified = [(c, j, times[i], f"route cell {i}") for i, (c, j) in enumerate(route)]
        certified += [
            (c, j, float(seg.feeder_time_bounds[f]), f"feeder {f}")
            for f, (c, j) in enumerate(seg.feeders)
        ]
        for i, (c, j) in enumerate(route[:-1]):
            self.facet_leads(seg, c, j, route[i + 1][0], f"route cell {i}")
        for f, (c, j) in enumerate(seg.feeders):
            entry = seg.route[seg.feeder_entries[f]]
            self.facet_leads(seg, c, j, entry, f"feeder {f}")
        for cell, j, bound, what in certified:
            self.cell_conditions(seg, cell, j, bound, inputs, what)
        self.log_norms(seg, inputs)

    def facet_leads(self, seg: SegmentData, cell: int, j: int, nxt: int, what: str) -> None:
        ids = self.cells.vertex_ids(cell)
        shared = set(ids) - {ids[j]} if 0 <= j < len(ids) else set()
        ok = bool(shared) and shared <= set(self.cells.vertex_ids(nxt)) and nxt != cell
        self.tally.check(
            ok,
            CheckKind.ROUTE,
            f"segment {seg.index}, {what} (cell {cell})",
            f"exit facet {j} is shared with the next cell {nxt}",
            1.0,
        )

    def cell_conditions(
        self, seg: SegmentData, cell: int, j: int, bound: float, inputs: dict[int, Vec], what: str
    ) -> None:
        t = self.tally
        where = f"segment {seg.index}, {what}, cell {cell}"
        grads = self.cells.gradients(cell)
        ids = self.cells.vertex_ids(cell)
        if grads is None or any(v not in inputs for v in ids):
            t.check(False, CheckKind.ROUTE, where, "a non-degenerate cell with law inputs", 1.0)
            return
        V = self.cells.vertices(cell)
        vel = [self.velocity(V[i], inputs[v]) for i, v in enumerate(ids)]
        for k, g in enumerate(grads):
            norm = float(sqrt_upper(dot(g, g)))
            if k == j:
                continue
            for i in range(len(ids)):
                if i == k:
                    continue
                value = dot(g, vel[i])
                t.check(
                    value >= 0,
                    CheckKind.INVARIANCE if j < 0 else CheckKind.EXIT,
                    f"{where}, vertex {i}",
                    f"the flow does not leave through facet {k} (n_{k} . xdot <= 0)",
                    -float(value) / norm,
                )
        if j < 0:
            return
        g = grads[j]
        norm = float(sqrt_upper(dot(g, g)))
        rates = [-dot(g, vel[i]) for i in range(len(ids))]
        for i, r in enumerate(rates):
            t.check(
                r > 0,
                CheckKind.EXIT,
                f"{where}, vertex {i}",
                f"the flow leaves through facet {j} (n_{j} . xdot > 0)",
                -float(r) / norm,
            )
        if all(r > 0 for r in rates):
            alpha = rates[j]
            beta = min(r for i, r in enumerate(rates) if i != j)
            need = inverse_log_mean_upper(alpha, beta)
            claimed = q(bound) * (1 + TIME_SLACK) if bound != float("inf") else None
            t.check(
                claimed is not None and claimed >= need,
                CheckKind.TIME_BOUND,
                where,
                f"the exit-time bound {bound:.6g} covers 1/L(alpha, beta)",
                float(need) - bound,
            )

    def log_norms(self, seg: SegmentData, inputs: dict[int, Vec]) -> None:
        """Each cell's bound covers every region cell that may be within ε of it.

        The event generator uses ``M_c`` while ``x_e`` is in ``c`` and the error at
        most ε: the closed loop's log-norm on every cell ``c'`` within ε of ``c``
        must be below it.  ``c'`` counts when the centroids are within ``ε + ρ_c +
        ρ_c'`` (``ρ`` the circumradius about the centroid), which every cell within
        ε meets (the solver's own neighbourhood, ``local_max``).
        """
        region = list(seg.region)
        claimed = np.asarray(seg.local_log_norms, dtype=float)
        corners = self.bundle.corners(region)
        centres = corners.mean(axis=1)
        reach = np.linalg.norm(corners - centres[:, None, :], axis=2).max(axis=1)
        dist = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=2)
        near = dist <= self.bundle.eps + reach[:, None] + reach[None, :] + 1e-12
        for i, c in enumerate(region):
            T = self.cells.affine_rows(c)
            ids = self.cells.vertex_ids(c)
            where = f"segment {seg.index}, cell {c}"
            if T is None or any(v not in inputs for v in ids):
                self.tally.check(
                    False, CheckKind.LOG_NORM, where, "law inputs at every vertex", 1.0
                )
                continue
            n = len(ids) - 1
            U = [inputs[v] for v in ids]  # (n+1, m)
            m = len(U[0])
            # [K | k]ᵀ = Tᵀ U: K[a][d] = Σ_i T[i][d] U[i][a]
            K = [
                [sum((T[r][d] * U[r][a] for r in range(n + 1)), Fraction(0)) for d in range(n)]
                for a in range(m)
            ]
            J = [
                [
                    self.A[r][d] + sum((self.B[r][a] * K[a][d] for a in range(m)), Fraction(0))
                    for d in range(n)
                ]
                for r in range(n)
            ]
            S = [[(J[r][d] + J[d][r]) / 2 for d in range(n)] for r in range(n)]
            bound = q(float(claimed[near[i]].min()))  # floats compare exactly
            self.tally.check(
                lambda_max_bounded(S, bound),
                CheckKind.LOG_NORM,
                where,
                f"lambda_max(sym(A + B K)) <= M = {float(bound):.6g} of every cell within eps",
                0.0,
            )

    # -- plan and labels -------------------------------------------------------------
    def plan(self) -> None:
        b, t = self.bundle, self.tally
        for part, steps, order in (
            ("prefix", b.prefix, b.prefix_segments),
            ("cycle", b.cycle, b.cycle_segments),
        ):
            covered: set[int] = set()
            for index in order:
                seg = b.segments[index]
                for k, (c, j) in enumerate(zip(seg.cells, seg.exits, strict=True)):
                    s = seg.first_step + k
                    ok = s < len(steps) and steps[s].cell == c and steps[s].exit == j
                    t.check(
                        ok,
                        CheckKind.ROUTE,
                        f"segment {index}, cell {k}",
                        f"is {part} step {s} of the plan",
                        1.0,
                    )
                    covered.add(s)
            missing = sorted(set(range(len(steps))) - covered)
            t.check(
                not missing,
                CheckKind.ROUTE,
                f"the plan's {part}",
                f"every step is executed by a segment (steps {missing[:5]} are not)",
                len(missing),
            )

    def run(self) -> None:
        b, t = self.bundle, self.tally
        aut = self.aut
        labels = {c.id: set(c.labels) for c in b.cells}

        def edge(src: int, cell: int, dst: int, where: str) -> tuple[bool, bool]:
            succ = aut.successors(src, labels.get(cell, set()))
            hit = [acc for d, acc in succ if d == dst]
            t.check(
                bool(hit),
                CheckKind.RUN,
                where,
                f"the automaton moves {src} -> {dst} on the label of cell {cell}",
                1.0,
            )
            return bool(hit), any(hit)

        edge(aut.initial, b.start_cell, b.start_aut_state, "the start")
        cell, state = b.start_cell, b.start_aut_state
        marked = False
        steps = [("prefix", i, s) for i, s in enumerate(b.prefix)]
        steps += [("cycle", i, s) for i, s in enumerate(b.cycle)]
        cycle_start = (b.cycle[0].cell, b.cycle[0].aut_state) if b.cycle else None
        for part, i, s in steps:
            where = f"{part} step {i}"
            t.check(
                (s.cell, s.aut_state) == (cell, state),
                CheckKind.RUN,
                where,
                f"starts where the previous step ended (cell {cell}, state {state})",
                1.0,
            )
            if s.exit < 0:
                t.check(s.next_cell == s.cell, CheckKind.RUN, where, "a stay stays", 1.0)
            else:
                self.facet_leads_step(s.cell, s.exit, s.next_cell, where)
            _, acc = edge(s.aut_state, s.next_cell, s.next_aut_state, where)
            if part == "cycle":
                marked |= acc or aut.accepting_state(s.aut_state)
            cell, state = s.next_cell, s.next_aut_state
        t.check(
            cycle_start is not None and (cell, state) == cycle_start,
            CheckKind.RUN,
            "the cycle",
            "closes on its first step",
            1.0,
        )
        t.check(marked, CheckKind.RUN, "the cycle", "visits an accepting state", 1.0)

    def facet_leads_step(self, cell: int, j: int, nxt: int, where: str) -> None:
        ids = self.cells.vertex_ids(cell)
        shared = set(ids) - {ids[j]} if 0 <= j < len(ids) else set()
        ok = bool(shared) and nxt in self.cells.index and shared <= set(self.cells.vertex_ids(nxt))
        self.tally.check(ok, CheckKind.RUN, where, f"exit facet {j} leads to cell {nxt}", 1.0)


def certify(source: str | Path | Mapping[str, Any]) -> CertificateReport:
    """Check the certificate of a controller bundle (see the module docstring).

    Parameters
    ----------
    source : path or mapping
        ``controller.json``, or its parsed contents.

    Raises
    ------
    BundleError
        The file is unreadable or not a controller bundle of this version.
    """
    start = time.perf_counter()
    if isinstance(source, Mapping):
        raw = source
    else:
        path = Path(source)
        try:
            raw = json.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise BundleError(f"{path}: cannot read it ({exc.strerror})") from None
        except json.JSONDecodeError as exc:
            raise BundleError(f"{path}: not JSON (line {exc.lineno}: {exc.msg})") from None
    bundle = read_bundle(raw)
    for key in ("flow", "automaton", "regions", "atoms", "workspace"):
        if key not in raw:
            raise BundleError(f"controller.json: {key} is missing; re-export it with ltlsyn solve")
    checker = _Checker(raw, bundle)
    for seg in bundle.segments:
        checker.segment(seg)
    checker.plan()
    check_handovers(checker.tally, bundle, checker.cells.vertex_ids)
    check_spec(checker.tally, bundle, raw, checker.aut)
    checker.run()
    check_labels(checker.tally, bundle, raw, checker.cells.vertices)
    return checker.tally.report(time.perf_counter() - start)
