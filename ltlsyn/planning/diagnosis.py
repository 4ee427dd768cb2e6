"""Diagnoses before planning: what ``ltlsyn check`` can tell without building the abstraction.

* :func:`unused_regions` — regions the formula never mentions (a typo, usually);
* :func:`start_warnings` — whether the automaton can take its first step on any
  label the initial cell may get.  The initial cell contains ``x0``'s tube point, so
  it is labelled ``p_near`` whenever ``x0`` lies in ``X_p^-ε``, and never ``p_in``
  when ``x0`` lies outside ``X_p^ε``; if no label between those bounds lets the
  automaton's initial state move, no plan can start (``solve`` would stop with
  ``no_initial_state``).

Examples
--------
>>> import ltlsyn
>>> from ltlsyn.pipeline import robust_automaton
>>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
>>> unused_regions(problem), start_warnings(problem, robust_automaton(problem))
([], [])
"""

from __future__ import annotations

import itertools

from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.logic.robust import AtomKind
from ltlsyn.problem import Problem

__all__ = ["unused_regions", "start_warnings"]

#: Most undecided atoms whose labels are enumerated (2^this labels).
MAX_FREE_ATOMS = 12


def unused_regions(problem: Problem) -> list[str]:
    """Regions defined in the problem that its formula does not mention."""
    used = set(problem.formula.polarity)
    return sorted(name for name in problem.regions if name not in used)


def start_warnings(problem: Problem, aut: BuchiAutomaton) -> list[str]:
    """Why no plan can start at ``x0`` (empty when a start is possible or undecided)."""
    point = problem.tube_position(problem.x0)
    regions = problem.robust_regions()
    atoms = problem.robust.atoms
    true = {
        a
        for a, info in atoms.items()
        if info.kind is AtomKind.EXPANDED and regions[a].contains(point)
    }
    false = {
        a
        for a, info in atoms.items()
        if info.kind is AtomKind.CONTRACTED and not regions[a].contains(point)
    }
    free = sorted(set(atoms) - true - false)
    if len(free) > MAX_FREE_ATOMS:
        return []
    for chosen in itertools.product([False, True], repeat=len(free)):
        label = frozenset(true | {a for a, on in zip(free, chosen, strict=True) if on})
        if aut.successors(aut.initial, label).size:
            return []
    near = sorted(atoms[a].region for a in true)
    far = sorted(atoms[a].region for a in false)
    why = []
    if near:
        why.append(f"x0 is within the margin {problem.margin:g} of {', '.join(near)}")
    if far:
        why.append(f"x0 is not inside {', '.join(far)} contracted by {problem.margin:g}")
    because = "; ".join(why) or "the automaton rejects every label the initial cell may get"
    return [
        f"no plan can start at x0 = {list(map(float, problem.x0))}: {because}; the formula's "
        "first step forbids that, so solve will find no initial state — move the initial state"
    ]
