"""``controller.json``: the synthesized controller and its certificate, as one file.

:func:`controller_bundle` turns a :class:`~ltlsyn.solution.Solution` with route
laws into the bundle of docs/controller.md (schema ``ltlsyn-controller``, version
1): what :mod:`ltlsyn.runtime` executes and what ``ltlsyn certify`` re-checks.
Besides the solver's data it writes one witness per pair of a used cell and a
polytope region the cell must avoid: Farkas multipliers ``y ≥ 0`` that prove the
cell's distance to the region (``w = −Aᵀy`` separates them, docs/controller.md §3),
found here by a small LP so that the check needs none.

A solution without route laws (per-cell laws, a given global feedback) has no
bundle yet: :func:`controller_bundle` returns ``None`` and
:func:`why_no_bundle` says why.

Examples
--------
>>> import ltlsyn
>>> sol = ltlsyn.solve(ltlsyn.load_problem("models/paper_example1.toml"), baseline=False)
>>> controller_bundle(sol) is None, why_no_bundle(sol)
(True, 'a given global feedback is verified, not synthesized: there is no route law to export')
"""

from __future__ import annotations

import hashlib
import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import linprog, minimize

from abstraction.certify.route_growth import flow_dynamics
from abstraction.certify.routes import RouteOptions
from abstraction.dynamics.systems import Affine, Unicycle
from abstraction.geometry.regions import Ball
from ltlsyn.execution.route_triggers import SAFETY, DynamicDeltaTrigger
from ltlsyn.logic.robust import AtomKind
from ltlsyn.planning.plans import Step
from ltlsyn.run_setup import delay_model, solver_options, trigger_design
from ltlsyn.runtime.bundle import FORMAT, VERSION
from ltlsyn.solution import Solution

__all__ = ["controller_bundle", "controller_json", "why_no_bundle", "model_mismatches"]


def why_no_bundle(solution: Solution) -> str | None:
    """Why ``solution`` has no ``controller.json`` (None when it has one)."""
    if solution.problem.feedback is not None:
        return (
            "a given global feedback is verified, not synthesized: there is no route law to export"
        )
    if solution.segments is None:
        if solution.planning is not None and solution.planning.plan is None:
            return "there is no plan"
        return 'only route laws are exported ([planner] laws = "route"); per-cell laws are not'
    kind = trigger_design(solution.problem).kind.value
    if kind not in ("delta", "dynamic_delta", "periodic"):
        return f"the runtime executes the delta, dynamic_delta and periodic triggers, not {kind}"
    if delay_model(solution.problem) is not None:
        return "delays are a property of the simulated network, not of the controller: not exported"
    return None


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _region(region: Any) -> dict[str, Any]:
    if isinstance(region, Ball):
        return {"kind": "ball", "center": region.center.tolist(), "radius": float(region.radius)}
    return {"kind": "polytope", "A": region.A.tolist(), "b": region.b.tolist()}


def _dynamics(dyn: Any) -> dict[str, Any]:
    if isinstance(dyn, Unicycle):
        return {
            "kind": "unicycle",
            "lookahead": dyn.lookahead,
            "v_max": dyn.v_max,
            "omega_max": dyn.omega_max,
        }
    assert isinstance(dyn, Affine)
    c = dyn.c if dyn.c is not None else np.zeros(dyn.n)
    return {"kind": "affine", "A": dyn.A.tolist(), "B": dyn.B.tolist(), "c": c.tolist()}


def _exit(part: Any, step: Step) -> int:
    if step.cell == step.next_cell:
        return -1
    return int(np.flatnonzero(part.neighbours[step.cell] == step.next_cell)[0])


def _finite(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]


def separation_witness(V: np.ndarray, A: np.ndarray, b: np.ndarray) -> list[float]:
    """Multipliers ``y ≥ 0`` of ``{Ax ≤ b}`` whose ``w = −Aᵀy`` best separates the simplex ``V``.

    The direction is the one between the nearest points of the two sets (a small
    QP); the multipliers are the LP dual that proves ``min_{Ax≤b} w·x ≥ −bᵀy``.
    """
    k, n = V.shape
    x0 = np.r_[np.full(k, 1.0 / k), np.zeros(n)]

    def gap(z: np.ndarray) -> float:
        d = V.T @ z[:k] - z[k:]
        return float(d @ d)

    res = minimize(
        gap,
        x0,
        jac=lambda z: np.r_[2 * V @ (V.T @ z[:k] - z[k:]), -2 * (V.T @ z[:k] - z[k:])],
        constraints=[
            {"type": "eq", "fun": lambda z: np.array([z[:k].sum() - 1.0])},
            {
                "type": "ineq",
                "fun": lambda z: b - A @ z[k:],
                "jac": lambda z: np.c_[np.zeros((len(b), k)), -A],
            },
        ],
        bounds=[(0, None)] * k + [(None, None)] * n,
        method="SLSQP",
        options={"ftol": 1e-15, "maxiter": 300},
    )
    w = res.x[k:] - V.T @ res.x[:k]
    norm = float(np.linalg.norm(w))
    w = w / norm if norm > 0 else np.zeros(n)
    lp = linprog(b, A_eq=A.T, b_eq=-w, bounds=[(0, None)] * len(b), method="highs")
    if lp.status != 0:
        return [0.0] * len(b)
    return [max(float(v), 0.0) for v in lp.x]


def controller_bundle(solution: Solution) -> dict[str, Any] | None:
    """The ``controller.json`` data of ``solution`` (None: see :func:`why_no_bundle`)."""
    if why_no_bundle(solution) is not None:
        return None
    problem, segs = solution.problem, solution.segments
    assert segs is not None and solution.planning is not None
    plan = solution.planning.plan
    part = segs.partition
    design = trigger_design(problem)
    opts = solver_options(problem)
    exact = Fraction(problem.eps) * (1 - Fraction(SAFETY)) + Fraction(problem.lookahead)
    margin = float(exact)
    if Fraction(margin) < exact:  # rounded up: the labels are checked at this margin
        margin = math.nextafter(margin, math.inf)
    used: set[int] = {plan.start_cell}
    for seg in segs.segments:
        used.update(int(c) for c in seg.certificate.region)
        h = segs.handover(seg.index)
        used.update(h.entry)
        used.add(h.target)
    cells = sorted(used)
    point_ids = np.unique(part.simplices[cells])
    local = {int(p): i for i, p in enumerate(point_ids)}
    planes = part.facet_planes()
    robust = problem.robust.atoms
    route_cells = sorted(
        {int(c) for seg in segs.segments for c in seg.route}
        | {int(c) for seg in segs.segments for c, _ in seg.certificate.feeders}
    )
    witnesses = []
    for atom, info in robust.items():
        region = problem.regions[info.region]
        if info.kind is not AtomKind.EXPANDED or isinstance(region, Ball):
            continue
        for c in route_cells:
            if atom in part.labels[c]:
                continue
            V = part.points[part.simplices[c]]
            y = separation_witness(V, region.A, region.b)
            witnesses.append({"cell": c, "atom": atom, "multipliers": y})

    def segment(seg: Any) -> dict[str, Any]:
        cert = seg.certificate
        h = segs.handover(seg.index)
        last = seg.route[-1]
        toward = np.flatnonzero(part.neighbours[last] == h.target)
        j = int(toward[0]) if not h.after_stay and toward.size else -1
        normal = planes.normals[last, j].tolist() if j >= 0 else [0.0] * part.n
        offset = float(planes.offsets[last, j]) if j >= 0 else 0.0
        verts = np.unique(part.simplices[cert.region])
        return {
            "index": seg.index,
            "part": "cycle" if seg.in_cycle else "prefix",
            "first_step": seg.first_step,
            "cells": list(seg.cells),
            "exits": list(seg.exits),
            "overlap": list(seg.overlap),
            "overlap_exits": list(cert.exits[len(seg.cells) :]),
            "lead": seg.lead,
            "end": seg.end.value,
            "feeders": [list(f) for f in cert.feeders],
            "feeder_entries": list(cert.feeder_entries),
            "feeder_time_bounds": _finite(cert.feeder_time_bounds),
            "time_bounds": _finite(cert.time_bounds),
            "exit_speeds": _finite(cert.exit_speeds),
            "region": [int(c) for c in cert.region],
            "local_log_norms": [float(v) for v in cert.local_log_norms],
            "law_points": [local[int(v)] for v in verts],
            "law_inputs": cert.law.vertex_inputs[verts].tolist(),
            "handover": {
                "shared": list(h.shared),
                "entry": list(h.entry),
                "target": int(h.target),
                "after_stay": bool(h.after_stay),
                "facet": j,
                "normal": normal,
                "offset": offset,
            },
        }

    def step(s: Step) -> dict[str, int]:
        return {
            "cell": s.cell,
            "next_cell": s.next_cell,
            "exit": _exit(part, s),
            "aut_state": s.aut_state,
            "next_aut_state": s.next_aut_state,
        }

    flow = flow_dynamics(problem.dyn, polygon_sides=RouteOptions(halo_radius=0.0).polygon_sides)
    bounds = flow.input_bounds
    assert bounds is not None  # route laws are certified with input bounds
    flow_c = flow.c if flow.c is not None else np.zeros(flow.n)
    source = problem.source
    model_hash = None
    if source is not None and Path(source).is_file():
        model_hash = _sha256(Path(source).read_bytes())
    gain = DynamicDeltaTrigger.gain  # the dynamic trigger's κ (route_trigger keeps the default)
    return {
        "format": FORMAT,
        "version": VERSION,
        "model": {"name": problem.name, "source": source, "sha256": model_hash},
        "formula": {
            "text": problem.formula.text,
            "robust": problem.robust.text,
            "sha256": _sha256(problem.formula.text.encode()),
            "robust_sha256": _sha256(problem.robust.text.encode()),
        },
        "epsilon": float(problem.eps),
        "tube_coordinates": "lookahead" if problem.lookahead else "state",
        "label_margin": margin,
        "dynamics": _dynamics(problem.dyn),
        "flow": {
            "A": flow.A.tolist(),
            "B": flow.B.tolist(),
            "c": flow_c.tolist(),
            "input_H": bounds.H.tolist(),
            "input_h": bounds.h.tolist(),
        },
        "workspace": _region(problem.workspace),
        "regions": {name: _region(r) for name, r in problem.regions.items()},
        "atoms": {
            atom: {
                "region": info.region,
                "kind": "in" if info.kind is AtomKind.CONTRACTED else "near",
            }
            for atom, info in robust.items()
        },
        "points": part.points[point_ids].tolist(),
        "cells": [
            {
                "id": c,
                "vertices": [local[int(v)] for v in part.simplices[c]],
                "labels": sorted(part.labels[c]),
            }
            for c in cells
        ],
        "separations": witnesses,
        "automaton": {"hoa": solution.aut.hoa, "atoms": list(solution.aut.atoms)},
        "plan": {
            "start_cell": plan.start_cell,
            "start_aut_state": plan.start_aut_state,
            "prefix": [step(s) for s in plan.prefix],
            "cycle": [step(s) for s in plan.cycle],
        },
        "segments": [segment(s) for s in segs.segments],
        "order": {
            "prefix": [s.index for s in segs.prefix],
            "cycle": [s.index for s in segs.cycle],
        },
        "trigger": {
            "kind": design.kind.value,
            "safety": SAFETY,
            "gain": float(gain),
            "period": design.period,
            "rule": _rule(design.kind.value),
        },
        "stay_time": opts.self_loop_time,
        "x0": np.asarray(problem.x0, dtype=float).tolist(),
        "laps": problem.simulation.laps,
    }


def _rule(kind: str) -> str:
    return {
        "delta": "sample when ||delta|| >= eps1 = max(B/T, lambda eps') (docs/route_laws.md §5)",
        "dynamic_delta": (
            "sample when ||delta|| >= theta(eta, I, t), eta' = M(x_e) eta + ||delta|| "
            "(docs/route_laws.md §6)"
        ),
        "periodic": "sample every period",
    }.get(kind, kind)


def controller_json(solution: Solution) -> str | None:
    """``controller.json`` as text (None: see :func:`why_no_bundle`)."""
    data = controller_bundle(solution)
    if data is None:
        return None
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


def model_mismatches(raw: Any, problem: Any, aut: Any) -> list[str]:
    """Where a bundle's specification differs from the model's (empty: it is the model's).

    ``certify`` checks a bundle against the specification written in it; this ties
    that specification to the model file: its hash, the formula and robust formula,
    ε and the label margin, the regions, the robust atoms, the plant and the
    certified flow, and the automaton (``aut``: the model's robust automaton).
    """
    out = []
    info = raw.get("model", {}) if isinstance(raw, dict) else {}
    source = problem.source
    if info.get("sha256") and source is not None and Path(source).is_file():
        if _sha256(Path(source).read_bytes()) != info["sha256"]:
            out.append("model.sha256: the model file is not the one the bundle was made from")
    exact = Fraction(problem.eps) * (1 - Fraction(SAFETY)) + Fraction(problem.lookahead)
    flow = flow_dynamics(problem.dyn, polygon_sides=RouteOptions(halo_radius=0.0).polygon_sides)
    bounds = flow.input_bounds
    expected: dict[str, Any] = {
        "formula.text": problem.formula.text,
        "formula.robust": problem.robust.text,
        "epsilon": float(problem.eps),
        "dynamics": _dynamics(problem.dyn),
        "workspace": _region(problem.workspace),
        "regions": {name: _region(r) for name, r in problem.regions.items()},
        "atoms": {
            a: {"region": i.region, "kind": "in" if i.kind is AtomKind.CONTRACTED else "near"}
            for a, i in problem.robust.atoms.items()
        },
        "flow.A": flow.A.tolist(),
        "flow.B": flow.B.tolist(),
        "flow.input_H": bounds.H.tolist() if bounds is not None else None,
        "flow.input_h": bounds.h.tolist() if bounds is not None else None,
        "automaton.hoa": aut.hoa,
    }
    for key, want in expected.items():
        have: Any = raw
        for part in key.split("."):
            have = have.get(part) if isinstance(have, dict) else None
        if have != want:
            out.append(f"{key}: the bundle's differs from the model's")
    margin = raw.get("label_margin")
    if not isinstance(margin, float | int) or Fraction(margin) < exact:
        out.append("label_margin: below the model's (1 - safety) eps plus look-ahead")
    return out
