"""Plans: the projection of an accepting lasso of the product on cells.

A :class:`Plan` is what the execution layer follows: a prefix and a cycle of
:class:`Step`, each one FTS transition ``cell → next_cell`` (so
``fts.laws[step.transition]`` is the local feedback law that drives it) with the
automaton states before and after it and its cost.  The word a plan reads is
``label(start_cell)``, then the label of every ``next_cell`` in turn (the product
reads the label of the cell being entered, :mod:`ltlsyn.planning.product`); the
prefix is run once and the cycle forever (the paper's Problem "P:1" solved on the
abstraction).  Plans are plain data: they go to and come back from JSON.

When there is no accepting lasso, the search returns an
:class:`~ltlsyn.planning.unrealizable.Unrealizable` result (not an exception) that
says why.  :func:`find_plan` runs the whole discrete pipeline: product, lasso,
plan.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import PlanError
from ltlsyn.logic.automaton import BuchiAutomaton
from ltlsyn.options import SEARCH_MODES
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.lasso import Lasso, find_lasso
from ltlsyn.planning.unrealizable import Unrealizable

__all__ = [
    "Step",
    "Plan",
    "find_plan",
    "plan_from_lasso",
]

_FORMAT = "ltlsyn-plan"
_VERSION = 1
_STEP_KEYS = ("cell", "next_cell", "transition", "aut_state", "next_aut_state", "cost")


def _index(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise PlanError(f"{name} must be a non-negative integer, not {value!r}")
    return value


@dataclass(frozen=True, kw_only=True)
class Step:
    """One FTS transition of a plan, with the automaton move it makes.

    Parameters
    ----------
    cell, next_cell : int
        The transition goes from ``cell`` to ``next_cell`` (equal for a stay).
    transition : int
        Its index in the FTS: ``fts.laws[transition]`` is its law.
    aut_state, next_aut_state : int
        Automaton state before the step and after reading ``label(next_cell)``.
    cost : float
        What the lasso search charged for it (finite, >= 0).
    """

    cell: int
    next_cell: int
    transition: int
    aut_state: int
    next_aut_state: int
    cost: float

    def __post_init__(self) -> None:
        for name in _STEP_KEYS[:-1]:
            _index(getattr(self, name), f"Step.{name}")
        if isinstance(self.cost, bool) or not isinstance(self.cost, int | float):
            raise PlanError(f"Step.cost must be a number, not {self.cost!r}")
        if not (math.isfinite(self.cost) and self.cost >= 0):
            raise PlanError(f"Step.cost must be finite and >= 0, not {self.cost}")
        object.__setattr__(self, "cost", float(self.cost))

    @property
    def is_stay(self) -> bool:
        """Whether the step is a self-loop (the invariance law of its cell)."""
        return self.cell == self.next_cell


@dataclass(frozen=True, kw_only=True)
class Plan:
    """A lasso-shaped plan over the cells of an FTS.

    Parameters
    ----------
    start_cell : int
        The initial cell (the one containing x0).
    start_aut_state : int
        The automaton state after reading ``label(start_cell)``.
    prefix : tuple of Step
        Run once, from ``start_cell``; may be empty.
    cycle : tuple of Step
        Run forever after the prefix; not empty; ends where it begins.  The
        automaton state at its start is accepting.
    mode : str
        The search that produced it (``"fast"`` or ``"optimal"``).
    formula : str
        The formula of the automaton, for the record.

    Examples
    --------
    >>> stay = Step(cell=1, next_cell=1, transition=2, aut_state=1, next_aut_state=1, cost=0.0)
    >>> go = Step(cell=0, next_cell=1, transition=0, aut_state=0, next_aut_state=1, cost=1.0)
    >>> p = Plan(start_cell=0, start_aut_state=0, prefix=(go,), cycle=(stay,))
    >>> p.cells_prefix, p.cells_cycle, p.cost
    ((0,), (1,), 1.0)
    >>> [s.next_cell for s in p.unroll(2)]
    [1, 1, 1]
    >>> Plan.from_json(p.to_json()) == p
    True
    """

    start_cell: int
    start_aut_state: int
    prefix: tuple[Step, ...]
    cycle: tuple[Step, ...]
    mode: str = "fast"
    formula: str = ""

    def _repr_html_(self) -> str:
        """Jupyter: the lasso as a table (the first 40 steps of each part)."""
        import html

        rows = []
        for part, steps in (("prefix", self.prefix), ("cycle", self.cycle)):
            for i, s in enumerate(steps[:40]):
                rows.append(
                    f"<tr><td>{part}</td><td>{i}</td><td>{s.cell} → {s.next_cell}</td>"
                    f"<td>{s.aut_state} → {s.next_aut_state}</td><td>{s.cost:.4g}</td></tr>"
                )
            if len(steps) > 40:
                rows.append(f"<tr><td>{part}</td><td colspan=4>… {len(steps) - 40} more</td></tr>")
        head = (
            f"<p>plan for <code>{html.escape(self.formula)}</code>: {len(self.prefix)} prefix + "
            f"{len(self.cycle)} cycle steps, cost {self.cost:.4g} ({html.escape(self.mode)})</p>"
        )
        return (
            head + "<table><tr><th>part</th><th>step</th><th>cell</th><th>automaton</th>"
            "<th>cost</th></tr>" + "".join(rows) + "</table>"
        )

    def __repr__(self) -> str:
        return (
            f"Plan(start_cell={self.start_cell}, {len(self.prefix)} prefix + {len(self.cycle)} "
            f"cycle steps, cost {self.cost:.4g}, mode={self.mode!r})"
        )

    def to_networkx(self) -> Any:
        """The plan's lasso as a ``networkx.MultiDiGraph``: its prefix leads into its cycle.

        Nodes are ``(cell, aut_state)`` with ``part`` (``"prefix"`` or ``"cycle"``)
        and ``start``; edges the plan's steps (key ``(part, i)``; ``step``,
        ``transition``, ``cost``).
        """
        import networkx as nx  # type: ignore[import-untyped]

        g = nx.MultiDiGraph(name="plan", formula=self.formula, mode=self.mode)
        g.add_node((self.start_cell, self.start_aut_state), part="prefix", start=True)
        for part, steps in (("prefix", self.prefix), ("cycle", self.cycle)):
            for i, s in enumerate(steps):
                src, dst = (s.cell, s.aut_state), (s.next_cell, s.next_aut_state)
                for node in (src, dst):
                    if node not in g:
                        g.add_node(node, part=part, start=False)
                if part == "cycle":
                    g.nodes[src]["part"] = "cycle"
                g.add_edge(src, dst, key=(part, i), step=i, transition=s.transition, cost=s.cost)
        return g

    def __post_init__(self) -> None:
        _index(self.start_cell, "Plan.start_cell")
        _index(self.start_aut_state, "Plan.start_aut_state")
        prefix, cycle = tuple(self.prefix), tuple(self.cycle)
        object.__setattr__(self, "prefix", prefix)
        object.__setattr__(self, "cycle", cycle)
        if not all(isinstance(s, Step) for s in prefix + cycle):
            raise PlanError("Plan: prefix and cycle must hold Step objects")
        if not cycle:
            raise PlanError("Plan: the cycle is empty; a plan must repeat at least one step")
        if self.mode not in SEARCH_MODES:
            raise PlanError(f"Plan: mode {self.mode!r} is not one of {SEARCH_MODES}")
        at = (self.start_cell, self.start_aut_state)
        for where, i, step in [("prefix", i, s) for i, s in enumerate(prefix)] + [
            ("cycle", i, s) for i, s in enumerate(cycle)
        ]:
            if (step.cell, step.aut_state) != at:
                raise PlanError(
                    f"Plan: {where} step {i} starts at (cell, automaton state) "
                    f"{(step.cell, step.aut_state)} but the plan is at {at}"
                )
            at = (step.next_cell, step.next_aut_state)
        if at != (cycle[0].cell, cycle[0].aut_state):
            raise PlanError(
                f"Plan: the cycle ends at {at}, not where it starts "
                f"{(cycle[0].cell, cycle[0].aut_state)}"
            )

    @property
    def cells_prefix(self) -> tuple[int, ...]:
        """Cells of the prefix positions (the cell each prefix step leaves)."""
        return tuple(s.cell for s in self.prefix)

    @property
    def cells_cycle(self) -> tuple[int, ...]:
        """Cells of one round of the cycle; the word is ``cells_prefix · cells_cycle^ω``."""
        return tuple(s.cell for s in self.cycle)

    @property
    def prefix_cost(self) -> float:
        """Sum of the prefix step costs."""
        return math.fsum(s.cost for s in self.prefix)

    @property
    def cycle_cost(self) -> float:
        """Sum of the cycle step costs (one round)."""
        return math.fsum(s.cost for s in self.cycle)

    @property
    def cost(self) -> float:
        """Prefix cost + cycle cost."""
        return self.prefix_cost + self.cycle_cost

    def unroll(self, k: int) -> tuple[Step, ...]:
        """The prefix followed by ``k`` rounds of the cycle."""
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise PlanError(f"Plan.unroll: k must be a non-negative integer, not {k!r}")
        return self.prefix + self.cycle * k

    def to_json(self) -> str:
        """The plan as JSON text (costs are written so that they read back exactly)."""
        return json.dumps(
            {
                "format": _FORMAT,
                "version": _VERSION,
                "mode": self.mode,
                "formula": self.formula,
                "start_cell": self.start_cell,
                "start_aut_state": self.start_aut_state,
                "cost": self.cost,
                "prefix_cost": self.prefix_cost,
                "cycle_cost": self.cycle_cost,
                "prefix": [_step_dict(s) for s in self.prefix],
                "cycle": [_step_dict(s) for s in self.cycle],
            },
            indent=1,
        )

    @classmethod
    def from_json(cls, text: str) -> Plan:
        """Read a plan back from :meth:`to_json` text.

        Raises
        ------
        PlanError
            The text is not JSON, not a plan, or names a malformed step.
        """
        try:
            data = json.loads(text)
        except (TypeError, json.JSONDecodeError) as err:
            raise PlanError(f"Plan.from_json: not JSON text ({err})") from None
        if not isinstance(data, dict) or data.get("format") != _FORMAT:
            raise PlanError(f'Plan.from_json: not a plan (expected "format": "{_FORMAT}")')
        if data.get("version") != _VERSION:
            raise PlanError(
                f"Plan.from_json: plan format version {data.get('version')!r}; this ltlsyn "
                f"reads version {_VERSION}"
            )
        missing = [k for k in ("start_cell", "start_aut_state", "prefix", "cycle") if k not in data]
        if missing:
            raise PlanError(f"Plan.from_json: missing key(s) {missing}")
        steps = {}
        for part in ("prefix", "cycle"):
            if not isinstance(data[part], list):
                raise PlanError(f"Plan.from_json: {part!r} must be a list of steps")
            steps[part] = tuple(
                _step_of(entry, f"{part}[{i}]") for i, entry in enumerate(data[part])
            )
        return cls(
            start_cell=data["start_cell"],
            start_aut_state=data["start_aut_state"],
            prefix=steps["prefix"],
            cycle=steps["cycle"],
            mode=data.get("mode", "fast"),
            formula=str(data.get("formula", "")),
        )

    def check(self, fts: FTS, aut: BuchiAutomaton) -> None:
        """Check the plan against an FTS and an automaton; raise :class:`PlanError` if it fails.

        Every step must be its FTS transition and an automaton edge whose guard
        holds on the label of ``next_cell``; the start must follow an initial
        edge read on ``label(start_cell)``; an accepting state must lie on the
        cycle.  Use it on a plan read from JSON before executing it.
        """
        if self.start_cell >= fts.n_cells:
            raise PlanError(
                f"Plan.check: start cell {self.start_cell} is not a cell of the FTS "
                f"(0..{fts.n_cells - 1})"
            )
        starts = aut.successors(aut.initial, fts.labels[self.start_cell]).tolist()
        if self.start_aut_state not in starts:
            raise PlanError(
                f"Plan.check: automaton state {self.start_aut_state} does not follow from the "
                f"initial state on the label of cell {self.start_cell}"
            )
        for i, step in enumerate(self.unroll(1)):
            if not (0 <= step.transition < fts.n_transitions) or (
                int(fts.sources[step.transition]),
                int(fts.targets[step.transition]),
            ) != (step.cell, step.next_cell):
                raise PlanError(
                    f"Plan.check: step {i} names FTS transition {step.transition}, which is not "
                    f"{step.cell} -> {step.next_cell}"
                )
            moves = aut.successors(step.aut_state, fts.labels[step.next_cell]).tolist()
            if step.next_aut_state not in moves:
                raise PlanError(
                    f"Plan.check: step {i}: the automaton cannot go {step.aut_state} -> "
                    f"{step.next_aut_state} reading the label of cell {step.next_cell}"
                )
        if not any(s.aut_state in aut.accepting for s in self.cycle):
            raise PlanError("Plan.check: no accepting automaton state lies on the cycle")


def _step_dict(step: Step) -> dict[str, Any]:
    return {key: getattr(step, key) for key in _STEP_KEYS}


def _step_of(entry: Any, where: str) -> Step:
    if not isinstance(entry, dict) or set(entry) != set(_STEP_KEYS):
        raise PlanError(
            f"Plan.from_json: {where} must be an object with exactly the keys {list(_STEP_KEYS)}"
        )
    try:
        return Step(**entry)
    except PlanError as err:
        raise PlanError(f"Plan.from_json: {where}: {err}") from None


def plan_from_lasso(lasso: Lasso) -> Plan:
    """Project a lasso of the product on cells: its steps, laws, automaton moves and costs.

    Examples
    --------
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> from ltlsyn.planning import find_lasso
    >>> from ltlsyn.planning import build_product
    >>> fts = FTS.from_edges([{"a"}], [(0, 0)])
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos=frozenset({"a"})),)),))
    >>> p = plan_from_lasso(find_lasso(build_product(fts, aut, 0)))
    >>> p.cells_prefix, p.cells_cycle, p.cycle[0].is_stay
    ((), (0,), True)
    """
    prod = lasso.prod

    def steps(edges: Any) -> tuple[Step, ...]:
        out = []
        for k in edges.tolist():
            src, dst = int(prod.sources[k]), int(prod.targets[k])
            out.append(
                Step(
                    cell=int(prod.cells[src]),
                    next_cell=int(prod.cells[dst]),
                    transition=int(prod.transitions[k]),
                    aut_state=int(prod.aut_states[src]),
                    next_aut_state=int(prod.aut_states[dst]),
                    cost=float(lasso.edge_costs[k]),
                )
            )
        return tuple(out)

    return Plan(
        start_cell=int(prod.cells[lasso.start]),
        start_aut_state=int(prod.aut_states[lasso.start]),
        prefix=steps(lasso.prefix_edges),
        cycle=steps(lasso.cycle_edges),
        mode=lasso.mode,
        formula=prod.aut.formula,
    )


def find_plan(
    fts: FTS, aut: BuchiAutomaton, cell0: int, *, mode: str = "fast", cost: Any = None
) -> Plan | Unrealizable:
    """Plan from the initial cell: build the product, find an accepting lasso, project it.

    Parameters
    ----------
    fts : FTS
        The abstraction (labels over the robust atoms).
    aut : BuchiAutomaton
        The automaton of φ^ε.
    cell0 : int
        The cell containing x0.
    mode : {"fast", "optimal"}
        Any accepting lasso, or one of minimum prefix + cycle cost, in the
        reachable product (see :func:`ltlsyn.planning.find_lasso`).
    cost : {"distance", "steps"} or array_like, optional
        Cost per FTS transition (:func:`ltlsyn.planning.transition_costs`).

    Returns
    -------
    Plan or Unrealizable

    Examples
    --------
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> fts = FTS.from_edges([set(), {"a"}], [(0, 1), (1, 1)], centres=[[0, 0], [2, 0]])
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos=frozenset({"a"})),)),))
    >>> str(find_plan(fts, aut, 0).reason.value), find_plan(fts, aut, 1, mode="optimal").cost
    ('no_initial_state', 0.0)
    """
    found = find_lasso(build_product(fts, aut, cell0), mode=mode, cost=cost)
    if isinstance(found, Unrealizable):
        return found
    return plan_from_lasso(found)
