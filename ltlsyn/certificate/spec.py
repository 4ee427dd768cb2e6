"""What the bundle says it is about: atoms, automaton, plant, trigger, start.

These tie the certificate's parts to each other (``ltlsyn certify --model`` further
ties them to the model file):

* every robust atom is ``in`` or ``near`` a region the bundle defines, and the
  automaton reads no other atom;
* the certified flow is the plant's (affine: the same ``A``, ``B``, ``c``; the
  unicycle: its look-ahead point, a single integrator; its law's point velocities
  are checked to lie in the disc ``min(v_max, l ω_max)`` with the inputs);
* the robust formula is in negation normal form with ``p_in`` positive and
  ``p_near`` negated (so reading conservative labels is sound);
* the trigger proves a tube: the ``delta`` and ``dynamic_delta`` rules do, periodic
  sampling does not (the bundle can run it, but there is nothing to certify);
* the initial state's tube point lies in the plan's start cell.

Examples
--------
>>> t = Tally()
>>> raw = {"formula": {"robust": "F a_in & G !b_near & F b_near"},
...        "atoms": {"a_in": {"kind": "in"}, "b_near": {"kind": "near"}}}
>>> _polarity(t, raw); print(t.failures[0])
run: formula.robust: uses p_in only positively and p_near only negated (not ['b_near']) fails by 1
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ltlsyn.certificate.hoa import HoaAutomaton
from ltlsyn.certificate.report import CheckKind, Tally
from ltlsyn.runtime.bundle import ControllerBundle, DynamicsKind, RuntimeTrigger
from ltlsyn.runtime.geometry import CellLocator
from ltlsyn.runtime.plant import tube_point

__all__ = ["check_spec"]


def check_spec(t: Tally, b: ControllerBundle, raw: Mapping[str, Any], aut: HoaAutomaton) -> None:
    """The checks of the module docstring."""
    atoms, regions = raw["atoms"], raw["regions"]
    for atom, info in atoms.items():
        t.check(
            info.get("kind") in ("in", "near") and info.get("region") in regions,
            CheckKind.TRIGGER,
            f"atom {atom}",
            "is 'in' or 'near' a region of the bundle",
            1.0,
        )
    unknown = sorted(set(aut.atoms) - set(atoms))
    t.check(
        not unknown,
        CheckKind.RUN,
        "automaton",
        f"reads only the bundle's atoms (not {unknown})",
        len(unknown),
    )
    t.check(
        b.trigger in (RuntimeTrigger.DELTA, RuntimeTrigger.DYNAMIC_DELTA),
        CheckKind.TRIGGER,
        "trigger.kind",
        f"{b.trigger.value} proves a tube (periodic sampling proves none)",
        1.0,
    )
    _flow(t, b, raw)
    _polarity(t, raw)
    first = b.segments[b.prefix_segments[0] if b.prefix_segments else b.cycle_segments[0]]
    index = b.cell_index()
    if b.start_cell in index and first.cells:
        corners = b.points[list(b.cells[index[b.start_cell]].vertices)][None]
        lam = CellLocator(corners).coordinates(tube_point(b.dynamics, b.x0))
        t.check(
            b.start_cell == first.cells[0] and float(lam.min()) >= -1e-9,
            CheckKind.ROUTE,
            "x0",
            f"its tube point lies in the start cell {b.start_cell}, the first segment's first",
            -float(lam.min()),
        )


def _flow(t: Tally, b: ControllerBundle, raw: Mapping[str, Any]) -> None:
    flow, dyn = raw["flow"], raw["dynamics"]
    if b.dynamics.kind is DynamicsKind.AFFINE:
        same = all(np.array_equal(np.asarray(flow[k]), np.asarray(dyn[k])) for k in ("A", "B", "c"))
        t.check(same, CheckKind.EXIT, "flow", "is the plant's A, B, c", 1.0)
        return
    n = 2
    zero = [[0] * n for _ in range(n)]
    eye = [[int(i == j) for j in range(n)] for i in range(n)]
    point = flow["A"] == zero and flow["B"] == eye and flow["c"] == [0] * n
    t.check(point, CheckKind.EXIT, "flow", "is the look-ahead point's single integrator", 1.0)


def _polarity(t: Tally, raw: Mapping[str, Any]) -> None:
    """φ^ε is in negation normal form with ``p_in`` positive and ``p_near`` negated.

    Then the formula is monotone: a word that makes more ``p_in`` true and more
    ``p_near`` false is accepted too, so reading each cell's conservative label
    (``p_in`` only where proven, ``p_near`` wherever possible) is sound.
    """
    text = raw["formula"]["robust"]
    kinds = {a: info.get("kind") for a, info in raw["atoms"].items()}
    names = sorted(kinds, key=len, reverse=True)  # longest first: Spot glues F, G to atoms
    bad, i, negated = [], 0, False
    while i < len(text):
        atom = next((a for a in names if text.startswith(a, i)), None)
        if atom is None:
            if not text[i].isspace():
                negated = text[i] == "!"
            i += 1
            continue
        if negated != (kinds[atom] == "near"):
            bad.append(("!" if negated else "") + atom)
        negated, i = False, i + len(atom)
    t.check(
        not bad,
        CheckKind.RUN,
        "formula.robust",
        f"uses p_in only positively and p_near only negated (not {bad[:3]})",
        len(bad),
    )
