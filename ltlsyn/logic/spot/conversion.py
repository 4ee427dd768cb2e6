"""Spot automata ↔ ltlsyn's :class:`~ltlsyn.logic.automaton.BuchiAutomaton`, and HOA text.

* a Spot automaton → :class:`BuchiAutomaton` with state-based Büchi acceptance
  and DNF guards (:func:`from_spot`; Spot converts other acceptance conditions);
* HOA text → automaton (:func:`load_hoa`; text only, never a file name or a shell
  command);
* our automaton → a Spot automaton built from OUR states, edges and guards
  (:func:`to_spot`), so that a decision by Spot checks our conversion too.

The conversion is bounded: at most :data:`MAX_AUTOMATON_EDGES` edges and
:data:`MAX_GUARD_CUBES` cubes per guard.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
import spot
from spot import buddy

from ltlsyn.exceptions import AutomatonError, FormulaTooLargeError, LtlsynError
from ltlsyn.logic.automaton import BuchiAutomaton, Cube, Guard
from ltlsyn.logic.spot._common import BDD_DICT, shown, spot_errors

__all__ = [
    "MAX_AUTOMATON_EDGES",
    "MAX_GUARD_CUBES",
    "from_spot",
    "parse_hoa",
    "load_hoa",
    "to_spot",
    "automaton_svg",
]


#: Most edges of an automaton converted to a :class:`BuchiAutomaton`.
MAX_AUTOMATON_EDGES = 1_000_000
#: Most cubes of one edge guard in sum-of-products form.
MAX_GUARD_CUBES = 4096


def _cube_of_term(term: Any, guard: Any) -> Cube:
    """A conjunction of literals (one cube of Spot's ISOP) → :class:`Cube`."""
    lits = list(term) if term.kindstr() == "And" else [term]
    pos: set[str] = set()
    neg: set[str] = set()
    for lit in lits:
        if lit.kindstr() == "ap":
            pos.add(lit.ap_name())
        elif lit.kindstr() == "Not" and lit[0].kindstr() == "ap":
            neg.add(lit[0].ap_name())
        elif lit.kindstr() != "tt":
            raise AutomatonError(f"edge guard '{guard}' is not a sum of products of literals")
    return Cube(pos=frozenset(pos), neg=frozenset(neg))


def _guard_of_bdd(cond: Any, bdict: Any, too_large: type[LtlsynError]) -> Guard:
    """An edge condition → :class:`Guard`, cube by cube of its irredundant sum of products.

    The cubes are enumerated one at a time (Minato's ISOP), so a condition with
    exponentially many cubes (``(a0 | b0) & (a1 | b1) & …``) stops at
    :data:`MAX_GUARD_CUBES` with ``too_large`` instead of filling the memory.
    """
    isop = spot.minato_isop(cond)
    cubes: list[Cube] = []
    while (cube := isop.next()) != buddy.bddfalse:
        if len(cubes) == MAX_GUARD_CUBES:
            raise too_large(
                f"an edge guard of the automaton has more than {MAX_GUARD_CUBES} cubes in "
                "sum-of-products form (a Boolean combination of many independent choices, "
                "such as '(a0 | b0) & (a1 | b1) & …'); merge regions or split the specification"
            )
        cubes.append(_cube_of_term(spot.bdd_to_formula(cube, bdict), cond))
    return Guard(cubes=tuple(cubes))


def _as_sba(aut: Any) -> Any:
    """The automaton itself if it is state-based Büchi, else Spot's conversion."""
    if not aut.is_existential():
        raise AutomatonError(
            "the automaton has universal (alternating) edges; give a nondeterministic one"
        )
    if aut.acc().is_buchi() and aut.prop_state_acc().is_true():
        return aut
    return spot.postprocess(aut, "Buchi", "sbacc", "any", "low")


def from_spot(aut: Any, *, formula: str = "") -> BuchiAutomaton:
    """Spot automaton → our :class:`BuchiAutomaton` (state-based Büchi)."""
    too_large = FormulaTooLargeError if formula else AutomatonError
    with spot_errors("reading the automaton Spot produced"):
        aut = _as_sba(aut)
        if aut.num_edges() > MAX_AUTOMATON_EDGES:
            what = f"of the formula '{shown(formula)}' " if formula else ""
            raise too_large(
                f"the automaton {what}has {aut.num_edges()} edges, more than the limit of "
                f"{MAX_AUTOMATON_EDGES}; simplify or split the specification"
            )
        bdict = aut.get_dict()
        guards: dict[int, Guard] = {}
        sources, targets, edge_guards = [], [], []
        for s in range(aut.num_states()):
            for e in aut.out(s):
                if e.cond == buddy.bddfalse:
                    continue
                key = e.cond.id()
                if key not in guards:
                    guards[key] = _guard_of_bdd(e.cond, bdict, too_large)
                sources.append(s)
                targets.append(e.dst)
                edge_guards.append(guards[key])
        accepting = frozenset(s for s in range(aut.num_states()) if aut.state_is_accepting(s))
        return BuchiAutomaton(
            atoms=tuple(p.ap_name() for p in aut.ap()),
            n_states=aut.num_states(),
            initial=aut.get_init_state_number(),
            accepting=accepting,
            sources=np.array(sources, dtype=np.int64),
            targets=np.array(targets, dtype=np.int64),
            guards=tuple(edge_guards),
            hoa=aut.to_str("hoa"),
            formula=formula,
        )


def parse_hoa(text: Any) -> Any:
    """Parse HOA text (never a file name or a shell command, unlike ``spot.automaton``)."""
    if not isinstance(text, str):
        raise AutomatonError(f"HOA text must be a string, not {type(text).__name__}")
    if not text.lstrip().startswith("HOA:"):
        raise AutomatonError(
            f"not HOA text (it should start with 'HOA: v1'): {text.strip()[:40]!r}"
        )
    options = spot.automaton_parser_options()
    options.raise_errors = True
    with spot_errors("parsing HOA text"):
        parser = spot.automaton_stream_parser(text, "<hoa>", options)
        first = parser.parse(BDD_DICT).aut
        if first is None:
            raise AutomatonError("the HOA text holds no automaton")
        if parser.parse(BDD_DICT).aut is not None:
            raise AutomatonError("the HOA text holds more than one automaton; give one")
    return first


def load_hoa(text: str) -> BuchiAutomaton:
    """Read an automaton back from HOA text.

    An automaton with another acceptance condition is converted by Spot to state-based
    Büchi (same language); alternating automata are rejected.  ``formula`` is empty.

    Examples
    --------
    >>> from ltlsyn.logic.spot import translate
    >>> aut = load_hoa(translate("G F a").hoa)
    >>> aut.atoms, aut.accepts_lasso([], [{"a"}, set()]), aut.accepts_lasso([{"a"}], [set()])
    (('a',), True, False)
    """
    return from_spot(parse_hoa(text))


_SPOT_OF_OURS: weakref.WeakKeyDictionary[BuchiAutomaton, Any] = weakref.WeakKeyDictionary()


def _bdd_of_guard(guard: Guard, aut: Any) -> Any:
    cond = buddy.bddfalse
    for cube in guard.cubes:
        term = buddy.bddtrue
        for a in cube.pos:
            term &= buddy.bdd_ithvar(aut.register_ap(a))
        for a in cube.neg:
            term &= buddy.bdd_nithvar(aut.register_ap(a))
        cond |= term
    return cond


def to_spot(aut: BuchiAutomaton) -> Any:
    """Our automaton → a Spot automaton built from OUR data (states, edges, guards)."""
    hit = _SPOT_OF_OURS.get(aut)
    if hit is not None:
        return hit
    with spot_errors("building a Spot automaton from a BuchiAutomaton"):
        out = spot.make_twa_graph(BDD_DICT)
        for a in aut.atoms:
            out.register_ap(a)
        out.new_states(aut.n_states)
        out.set_init_state(aut.initial)
        out.set_buchi()
        out.prop_state_acc(True)
        for src, dst, guard in zip(aut.sources, aut.targets, aut.guards, strict=True):
            mark = [0] if int(src) in aut.accepting else []
            out.new_edge(int(src), int(dst), _bdd_of_guard(guard, out), mark)
    _SPOT_OF_OURS[aut] = out
    return out


def automaton_svg(aut: BuchiAutomaton) -> str | None:
    """Spot's drawing of ``aut`` (our states and edges) as SVG; None without Graphviz ``dot``.

    Examples
    --------
    >>> import shutil
    >>> from ltlsyn.logic.spot.translation import translate
    >>> svg = automaton_svg(translate("F a"))
    >>> svg is None or svg.lstrip().startswith("<?xml")
    True
    """
    import shutil

    if shutil.which("dot") is None:
        return None
    return str(to_spot(aut)._repr_svg_())
