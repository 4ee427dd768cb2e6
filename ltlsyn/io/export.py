"""Exports of the discrete layer: the product as DOT, the FTS as DOT and as HOA.

Users read and debug plans through the product, so :func:`product_to_dot` draws
it with readable node names (``c<cell> q<state>`` and the cell's label), the
initial states marked by an arrow, accepting states double-circled, and the
lasso of a plan highlighted: prefix edges blue, cycle edges red, each numbered
in the order the plan takes them.  The FTS drawing is
:func:`abstraction.certify.fts_to_dot`, with a plan's cells filled
(:func:`fts_plan_to_dot`).  A plan goes to JSON by :meth:`ltlsyn.planning.Plan.to_json`.

:func:`fts_to_hoa` writes the FTS as a Kripke-like automaton (atoms on states)
for Spot, so that Spot can decide on its own whether the FTS has a run the
formula's automaton accepts — the independent check of the lasso search.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from abstraction.certify.fts import FTS, cell_positions, fts_to_dot
from ltlsyn.exceptions import ProductError, ResourceLimitError
from ltlsyn.planning.lasso import Lasso
from ltlsyn.planning.plans import Plan, Step
from ltlsyn.planning.product import Product
from ltlsyn.planning.stage import Planning

__all__ = [
    "planning_dot",
    "planning_files",
    "DEFAULT_MAX_STATES",
    "product_to_dot",
    "fts_plan_to_dot",
    "fts_to_hoa",
]

#: Above this many states a product drawing is unreadable; see ``max_states``.
DEFAULT_MAX_STATES = 400

_PREFIX_COLOUR = "#1f5fbf"
_CYCLE_COLOUR = "#c0392b"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _lasso_edges(prod: Product, highlight: Plan | Lasso) -> tuple[list[int], list[int]]:
    """Product edges of the prefix and of the cycle of a plan or lasso."""
    if isinstance(highlight, Lasso):
        if highlight.prod is not prod:
            raise ProductError("product_to_dot: the lasso belongs to another product")
        return highlight.prefix_edges.tolist(), highlight.cycle_edges.tolist()
    if not isinstance(highlight, Plan):
        raise ProductError(
            f"product_to_dot: highlight must be a Plan or a Lasso, not {type(highlight).__name__}"
        )

    def edge(step: Step, where: str) -> int:
        src = prod.state(step.cell, step.aut_state)
        dst = prod.state(step.next_cell, step.next_aut_state)
        if src >= 0 and dst >= 0:
            for k in prod.out_edges(src):
                if prod.targets[k] == dst and prod.transitions[k] == step.transition:
                    return k
        raise ProductError(
            f"product_to_dot: {where} step (c{step.cell} q{step.aut_state} -> "
            f"c{step.next_cell} q{step.next_aut_state}) is not an edge of this product; "
            "was the plan made from it?"
        )

    return (
        [edge(s, "prefix") for s in highlight.prefix],
        [edge(s, "cycle") for s in highlight.cycle],
    )


def product_to_dot(
    prod: Product,
    *,
    highlight: Plan | Lasso | None = None,
    reachable_only: bool = True,
    max_states: int = DEFAULT_MAX_STATES,
    name: str = "product",
    lasso_only: bool = False,
) -> str:
    """DOT text of the product, with a plan's lasso highlighted.

    Parameters
    ----------
    prod : Product
        The product (:func:`ltlsyn.planning.build_product`).
    highlight : Plan or Lasso, optional
        Drawn on top: states of the lasso filled, prefix edges blue and cycle
        edges red, numbered ``p1, p2, …`` and ``c1, c2, …`` in plan order.
    reachable_only : bool
        Draw only the states reachable from the initial states (default).
    max_states : int
        Refuse (with :class:`~ltlsyn.exceptions.ResourceLimitError`) to draw
        more states than this: such a drawing is unreadable.
    name : str
        Graph name.
    lasso_only : bool
        Draw only the states of the highlighted lasso and the edges among them
        (a readable view of a product too large to draw whole).

    Returns
    -------
    str
        DOT text (``dot -Tsvg`` renders it).

    Examples
    --------
    >>> from ltlsyn.logic import BuchiAutomaton, Cube, Guard
    >>> from ltlsyn.planning import find_lasso
    >>> from ltlsyn.planning import build_product
    >>> aut = BuchiAutomaton(atoms=("a",), n_states=1, initial=0, accepting=frozenset({0}),
    ...     sources=[0], targets=[0], guards=(Guard(cubes=(Cube(pos=frozenset({"a"})),)),))
    >>> prod = build_product(FTS.from_edges([{"a"}], [(0, 0)]), aut, 0)
    >>> text = product_to_dot(prod, highlight=find_lasso(prod))
    >>> "c0 q0" in text, 'xlabel="c1"' in text
    (True, True)
    """
    if not isinstance(prod, Product):
        raise ProductError(f"product_to_dot: expected a Product, not {type(prod).__name__}")
    keep = np.ones(prod.n_states, dtype=bool)
    if reachable_only:
        keep[:] = False
        for root in prod.initial.tolist():
            keep[breadth_first_order(prod.graph(), root, return_predecessors=False)] = True
    if lasso_only:
        if highlight is None:
            raise ProductError("product_to_dot: lasso_only needs a highlight (a plan or lasso)")
        p_edges, c_edges = _lasso_edges(prod, highlight)
        keep[:] = False
        keep[prod.sources[p_edges + c_edges]] = True
        keep[prod.targets[p_edges + c_edges]] = True
    n_drawn = int(keep.sum())
    if n_drawn > max_states:
        raise ResourceLimitError(
            f"product_to_dot: the product has {n_drawn} "
            f"{'reachable ' if reachable_only else ''}states, more than max_states="
            f"{max_states}; a drawing that large is unreadable. Pass max_states={n_drawn} to "
            "draw it anyway, or look at the plan on the FTS (fts_plan_to_dot) or as JSON"
        )
    prefix, cycle = _lasso_edges(prod, highlight) if highlight is not None else ([], [])
    marks: dict[int, list[str]] = {}
    for tag, edges in (("p", prefix), ("c", cycle)):
        for i, k in enumerate(edges, start=1):
            marks.setdefault(k, []).append(f"{tag}{i}")
    on_lasso = {int(prod.sources[k]) for k in prefix + cycle} | {
        int(prod.targets[k]) for k in prefix + cycle
    }
    pos = _state_positions(prod)
    lines = [
        f"digraph {_quote(name)} {{",
        "  rankdir=LR;",
        "  node [shape=circle, fontname=Helvetica, fontsize=10];",
        "  edge [fontname=Helvetica, fontsize=9];",
    ]
    if pos is not None:  # small nodes at the cells' places; the atoms as tooltips
        lines.insert(0, "// render over the workspace: neato -n2 -Tsvg product.dot -o product.svg")
        lines[3] = (
            "  node [shape=circle, fixedsize=true, width=0.42, fontname=Helvetica, fontsize=7];"
        )
    atoms = frozenset(prod.aut.atoms)
    accepting = prod.accepting
    for s in np.flatnonzero(keep).tolist():
        cell, q = int(prod.cells[s]), int(prod.aut_states[s])
        label = "{" + ", ".join(sorted(prod.fts.labels[cell] & atoms)) + "}"
        if pos is None:
            attrs = [f"label={_quote(f'c{cell} q{q}' + chr(10) + label)}"]
        else:
            attrs = [f"label={_quote(f'c{cell}' + chr(10) + f'q{q}')}", f"tooltip={_quote(label)}"]
            attrs.append(f'pos="{pos[s][0]:.1f},{pos[s][1]:.1f}"')
        if accepting[s]:
            attrs.append("peripheries=2")
        if s in on_lasso:
            attrs.append('style=filled, fillcolor="#ffe08a"')
        lines.append(f"  s{s} [{', '.join(attrs)}];")
    for i, s in enumerate(prod.initial.tolist()):
        if keep[s]:
            at = "" if pos is None else f', pos="{pos[s][0] - 30.0:.1f},{pos[s][1]:.1f}"'
            lines.append(f'  init{i} [shape=point, label=""{at}];')
            lines.append(f"  init{i} -> s{s};")
    for k in np.flatnonzero(keep[prod.sources] & keep[prod.targets]).tolist():
        attrs = []
        if k in marks:
            colour = _CYCLE_COLOUR if any(m.startswith("c") for m in marks[k]) else _PREFIX_COLOUR
            attrs = [f'color="{colour}"', "penwidth=2.5", f"xlabel={_quote(' '.join(marks[k]))}"]
        suffix = f" [{', '.join(attrs)}]" if attrs else ""
        lines.append(f"  s{int(prod.sources[k])} -> s{int(prod.targets[k])}{suffix};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _state_positions(prod: Product) -> np.ndarray | None:
    """Drawing positions of the product's states in points (None without cell centres).

    A state ``(c, q)`` sits at twice its cell's position (:func:`cell_positions`),
    moved by 20 points in the direction ``2π q / |Q|``: the copies of one cell for the
    automaton's states stand in a small ring around it, and a plan's lasso is drawn
    over the workspace, where it goes.
    """
    cells = cell_positions(prod.fts)
    if cells is None or prod.n_states == 0:
        return None
    angle = 2.0 * np.pi * prod.aut_states / max(prod.aut.n_states, 1)
    ring = 20.0 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    out = 2.0 * cells[prod.cells] + ring  # twice the FTS drawing's spacing: room for the ring
    return out - out.min(axis=0)


def fts_plan_to_dot(fts: FTS, plan: Plan | None = None, *, name: str = "fts") -> str:
    """DOT text of the FTS (:func:`abstraction.certify.fts_to_dot`), a plan's cells filled.

    Examples
    --------
    >>> print(fts_plan_to_dot(FTS.from_edges([{"a"}], [(0, 0)])).splitlines()[0])
    digraph "fts" {
    """
    cells: Iterable[int] = ()
    if plan is not None:
        cells = {plan.start_cell} | {s.next_cell for s in plan.unroll(1)}
    return fts_to_dot(fts, name=name, highlight=cells)


def fts_to_hoa(fts: FTS, cell0: int, atoms: Iterable[str]) -> str:
    """The FTS from ``cell0`` as a Spot automaton in HOA: atoms on states, all runs accepted.

    State ``c`` carries the full cube of ``label(c)`` over ``atoms`` (each atom
    true or false), and a run ``c0 c1 c2 …`` reads ``label(c0) label(c1) …`` —
    the same word the product reads (:mod:`ltlsyn.planning.product`).  Its intersection
    with a formula's automaton is non-empty exactly when the product has an
    accepting lasso.

    Examples
    --------
    >>> text = fts_to_hoa(FTS.from_edges([{"a"}, set()], [(0, 1), (1, 1)]), 0, ["a"])
    >>> print(text[text.index("--BODY--"):], end="")
    --BODY--
    State: [0] 0
    1
    State: [!0] 1
    1
    --END--
    """
    atoms = list(atoms)
    if not 0 <= cell0 < fts.n_cells:
        raise ProductError(f"fts_to_hoa: cell0 = {cell0} is not a cell (0..{fts.n_cells - 1})")
    cube_of: dict[frozenset[str], str] = {}

    def cube(label: frozenset[str]) -> str:
        hit = cube_of.get(label)
        if hit is None:
            lits = [str(i) if a in label else f"!{i}" for i, a in enumerate(atoms)]
            hit = cube_of[label] = "&".join(lits) if lits else "t"
        return hit

    indptr, order = fts.csr
    targets = fts.targets[order].astype(str).tolist()
    bounds = indptr.tolist()
    lines = [
        "HOA: v1",
        f"States: {fts.n_cells}",
        f"Start: {cell0}",
        f"AP: {len(atoms)}" + "".join(" " + _quote(a) for a in atoms),
        "acc-name: all",
        "Acceptance: 0 t",
        "properties: state-labels explicit-labels",
        "--BODY--",
    ]
    for c, label in enumerate(fts.labels):
        lines.append(f"State: [{cube(label)}] {c}")
        lines.extend(targets[bounds[c] : bounds[c + 1]])
    lines.append("--END--")
    return "\n".join(lines) + "\n"


def planning_dot(planning: Planning, *, max_states: int = DEFAULT_MAX_STATES) -> str:
    """DOT of a planning stage's reachable product with the lasso highlighted.

    A product with more than ``max_states`` reachable states is unreadable as a
    drawing: then only the lasso's states and the edges among them are drawn,
    and a comment at the top of the DOT text says so.
    """
    product, lasso = planning.product, planning.lasso
    if product.n_states <= max_states or lasso is None:
        try:
            return product_to_dot(product, highlight=lasso, max_states=max_states)
        except ResourceLimitError as exc:
            if lasso is None:
                return f"// {exc}\ndigraph product {{}}\n"
    assert lasso is not None
    n_lasso = lasso.prefix_edges.size + lasso.cycle_edges.size + 1
    text = product_to_dot(product, highlight=lasso, lasso_only=True, max_states=n_lasso)
    note = (
        f"// the reachable product has {product.n_states} states, more than "
        f"{max_states}: only the lasso's states and the edges among them are drawn\n"
    )
    return note + text


def planning_files(planning: Planning) -> dict[str, str]:
    """The files of a planning stage, by name: ``product.dot`` and (with a plan) ``plan.json``."""
    files = {"product.dot": planning_dot(planning)}
    if planning.plan is not None:
        files["plan.json"] = planning.plan.to_json() + "\n"
    return files
