"""What a certified plan proves about the future: :func:`plan_continuation`.

Every step of a plan is certified from every state of its cell (Habets–van
Schuppen: the law drives the whole cell out through the planned facet within a
proven time, or keeps it invariant for a stay), and a route segment's hand-over
keeps the planned word (docs/route_laws.md).  So the reference visits the plan's
cells in order, forever; and the trigger keeps the event-triggered state within ε
of it (its proof: the constants of Proposition "pr:e" or the route laws' bounds).
The monitored position (the robot's centre for the unicycle) is therefore within
the margin (ε, plus the look-ahead offset) of a cell of the plan at every time.

A cell's robust labels then decide atoms of the ORIGINAL regions for every point
within the margin of it: ``p_in`` in its label means the cell lies in the region
contracted by the margin, so the point is in ``p``; ``p_near`` absent means the
cell misses the region expanded by the margin, so the point is not in ``p``.  The
word after the run is one of the words of :func:`plan_continuation`: per plan
position the atoms its cell decides, in the plan's order, the cycle forever.

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/patrol_rooms.toml")
>>> a = ltlsyn.abstract(problem)
>>> plan = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem)).plan
>>> cont = plan_continuation(problem, a.fts, plan, in_cycle=True)
>>> [c.describe() for c in cont.cycle]
['a & !w1 & !w2', '!w1 & !w2', 'b & !w1 & !w2', '!w1 & !w2']
"""

from __future__ import annotations

from collections.abc import Iterable

from abstraction.certify.fts import FTS
from ltlsyn.logic.continuation import Continuation, LetterConstraint
from ltlsyn.logic.robust import AtomKind
from ltlsyn.planning.plans import Plan
from ltlsyn.problem import Problem

__all__ = ["cell_constraint", "plan_continuation"]


def cell_constraint(problem: Problem, label: Iterable[str]) -> LetterConstraint:
    """The original atoms a cell's robust label decides within the margin of the cell.

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/paper_example2.toml")
    >>> sorted(problem.robust.atoms)
    ['r1_in', 'r2_in', 'r2_near', 'r3_near']
    >>> cell_constraint(problem, {"r1_in", "r2_near"}).describe()
    'r1 & !r3'
    """
    lab = set(label)
    true, false = set(), set()
    for name, atom in problem.robust.atoms.items():
        if atom.kind is AtomKind.CONTRACTED and name in lab:
            true.add(atom.region)
        elif atom.kind is AtomKind.EXPANDED and name not in lab:
            false.add(atom.region)
    return LetterConstraint(true=frozenset(true), false=frozenset(false - true))


def _merged(constraints: list[LetterConstraint], *, cyclic: bool) -> list[LetterConstraint]:
    out: list[LetterConstraint] = []
    for c in constraints:
        if not out or out[-1] != c:
            out.append(c)
    if cyclic and len(out) > 1 and out[0] == out[-1]:
        out.pop()
    return out


def plan_continuation(problem: Problem, fts: FTS, plan: Plan, *, in_cycle: bool) -> Continuation:
    """The words the event-triggered run may show after its end, by the plan's certificates.

    ``in_cycle``: the run has reached the plan's cycle (it may be anywhere in it);
    otherwise it may be anywhere in the plan.
    """
    lead = _merged(
        [cell_constraint(problem, fts.labels[c]) for c in plan.cells_prefix], cyclic=False
    )
    cycle = _merged(
        [cell_constraint(problem, fts.labels[c]) for c in plan.cells_cycle], cyclic=True
    )
    if not cycle:  # a plan without a cycle is not a lasso; nothing is proven
        return Continuation.anything()
    return Continuation.cyclic(
        cycle,
        lead=lead,
        in_cycle=in_cycle,
        reason=(
            "the run follows a certified plan: every step is certified from every state of "
            "its cell and the trigger keeps the state within the margin of the reference, "
            "so each later letter meets the atoms its plan cell decides, in the plan's order"
        ),
    )
