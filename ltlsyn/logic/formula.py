"""LTL formulas over region names: parsing, negation normal form, atom polarity.

The paper's logic (Section "Preliminaries", Definition "def1") is LTL over
continuous time, in negation normal form; its atoms are the regions ``X_i`` of
the workspace.  :func:`parse` reads a formula in Spot's syntax
(``F G U R W M ! & | -> <-> xor true false``), rejects the next operator ``X``
(there is no "next instant" in continuous time: the formula must be
stutter-invariant), checks that every atom names a region, and records the NNF
and, for each atom, whether it occurs positively, negatively or both, which is
what the ε-robust formula (:mod:`ltlsyn.logic.robust`) needs.

Spot does the parsing (:func:`ltlsyn.logic.spot.parse_ltl`); the size limit is
:data:`MAX_FORMULA_NODES` nodes of the NNF syntax tree.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any

from ltlsyn.exceptions import (
    FormulaError,
    FormulaTypeError,
    UnknownAtomError,
    UnsupportedOperatorError,
)
from ltlsyn.logic.spot.parsing import parse_ltl

__all__ = ["Polarity", "Formula", "parse"]


class Polarity(Enum):
    """How an atom occurs in the negation normal form of a formula."""

    POSITIVE = "positive"
    """Only outside a negation: the region must be reached or stayed in."""
    NEGATIVE = "negative"
    """Only directly under ``!``: the region must be avoided."""
    BOTH = "both"
    """Both ways (e.g. ``p <-> q``)."""


@dataclass(frozen=True, kw_only=True)
class Formula:
    """A parsed LTL formula (made by :func:`parse`).

    Parameters
    ----------
    text : str
        Spot's canonical text of the formula.
    atoms : frozenset of str
        Its atomic propositions (region names).
    nnf : str
        Its negation normal form in Spot syntax: ``!`` on atoms only, and the
        operators ``& | U R W M F G`` and ``true``/``false``; Spot expands
        ``-> <-> xor`` and keeps ``F G W M`` (it does not rewrite them into
        ``U``/``R``).
    polarity : Mapping[str, Polarity]
        For each atom, how it occurs in ``nnf``.
    regions : frozenset of str or None
        The region names the formula was checked against (``None``: unchecked).
    n_nodes : int
        Size of the syntax tree (see :data:`MAX_FORMULA_NODES`).

    Notes
    -----
    Equality and hashing use ``text`` and ``regions``; the other fields derive
    from ``text``.
    """

    text: str
    atoms: frozenset[str] = field(compare=False)
    nnf: str = field(compare=False)
    polarity: Mapping[str, Polarity] = field(compare=False)
    regions: frozenset[str] | None = None
    n_nodes: int = field(default=1, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support: the read-only ``polarity`` view is stored as a plain dict."""
        state = dict(self.__dict__)
        state["polarity"] = dict(state["polarity"])
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Pickle support: restore the read-only ``polarity`` view."""
        state = dict(state)
        state["polarity"] = MappingProxyType(state["polarity"])
        self.__dict__.update(state)

    def __post_init__(self) -> None:
        if not isinstance(self.text, str) or not isinstance(self.nnf, str):
            raise FormulaTypeError("Formula: text and nnf must be strings; build it with parse()")
        atoms = frozenset(self.atoms)
        polarity = dict(self.polarity)
        if set(polarity) != atoms or not all(isinstance(p, Polarity) for p in polarity.values()):
            raise FormulaError(
                f"Formula {self.text!r}: polarity must give one Polarity per atom of "
                f"{sorted(atoms)}; build it with parse()"
            )
        regions = None if self.regions is None else frozenset(self.regions)
        if regions is not None and not atoms <= regions:
            raise UnknownAtomError(
                f"Formula {self.text!r}: atoms {sorted(atoms - regions)} are not regions"
            )
        object.__setattr__(self, "atoms", atoms)
        object.__setattr__(self, "polarity", MappingProxyType(dict(sorted(polarity.items()))))
        object.__setattr__(self, "regions", regions)

    @property
    def positive_atoms(self) -> frozenset[str]:
        """Atoms with a positive occurrence (polarity POSITIVE or BOTH)."""
        return frozenset(a for a, p in self.polarity.items() if p is not Polarity.NEGATIVE)

    @property
    def negative_atoms(self) -> frozenset[str]:
        """Atoms with a negated occurrence (polarity NEGATIVE or BOTH)."""
        return frozenset(a for a, p in self.polarity.items() if p is not Polarity.POSITIVE)

    def __str__(self) -> str:
        return self.text


def _region_names(regions: Iterable[str] | None) -> frozenset[str] | None:
    """Check the region names given to :func:`parse`."""
    if regions is None:
        return None
    if isinstance(regions, str):
        raise FormulaTypeError(
            f"regions must be a collection of names such as ['r1', 'r2'], not the single "
            f"string {regions!r} (split it first)"
        )
    try:
        names = list(regions)
    except TypeError:
        raise FormulaTypeError(
            f"regions must be a collection of names such as ['r1', 'r2'], not "
            f"{type(regions).__name__}"
        ) from None
    for name in names:
        if not isinstance(name, str) or not name.strip():
            raise FormulaTypeError(
                f"region names must be non-empty strings; got {name!r} in regions {names!r}"
            )
    return frozenset(names)


def _unknown_atoms_message(unknown: list[str], regions: frozenset[str], text: str) -> str:
    """Name the unknown atoms, the known regions, and likely intended names."""
    listed = ", ".join(repr(a) for a in unknown)
    known = ", ".join(sorted(regions)) if regions else "none (no regions are defined)"
    which = "atom" if len(unknown) == 1 else "atoms"
    verb = "names" if len(unknown) == 1 else "name"
    hints = []
    for atom in unknown:
        same_case = [r for r in sorted(regions) if r.lower() == atom.lower()]
        if same_case:
            hints.append(
                f"{atom!r} differs only in case from region {same_case[0]!r} "
                "(region names are case-sensitive)"
            )
            continue
        close = difflib.get_close_matches(atom, sorted(regions), n=1)
        if close:
            hints.append(f"did you mean {close[0]!r} for {atom!r}?")
    hint = ("; " + "; ".join(hints)) if hints else ""
    return (
        f"{which} {listed} in formula {text!r} {verb} no region; known regions: {known}"
        f"{hint}. Atoms must be region names"
    )


_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _check_case_split(text: str, regions: frozenset[str] | None, atoms: frozenset[str]) -> None:
    """Name a word that differs only in case from a region and that Spot did not read as it.

    Spot reads an upper-case ``F``, ``G`` or ``X`` that starts a word as an
    operator: ``Goal`` is ``G oal`` and ``Xray`` is ``X ray``.  Called only once
    the formula is already wrong (an unknown atom, ``X``), so valid formulas
    such as ``GFa`` are never affected.
    """
    if not regions:
        return
    lower = {r.lower(): r for r in sorted(regions)}
    for word in dict.fromkeys(_WORD.findall(text)):
        region = lower.get(word.lower())
        if region is None or word in regions or word in atoms:
            continue
        raise UnknownAtomError(
            f"{word!r} in formula {text!r} differs only in case from region {region!r}: "
            f"region names are case-sensitive, and Spot reads {word!r} as "
            f"'{word[0]} {word[1:]}' ({word[0]} is an operator); write {region!r}"
        )


def parse(text: str, *, regions: Iterable[str] | None = None) -> Formula:
    """Parse an LTL formula over region names and put it in negation normal form.

    Parameters
    ----------
    text : str
        The formula in Spot's syntax: ``F G U R W M ! & | -> <-> xor true false``,
        atoms are region names.  ``X`` is rejected.
    regions : iterable of str, optional
        The names of the problem's regions; every atom must be one of them.
        ``None`` skips the check.

    Returns
    -------
    Formula
        Canonical text, atoms, NNF and the polarity of each atom.

    Raises
    ------
    FormulaTypeError
        ``text`` is not a string, or ``regions`` is not a collection of names.
    FormulaSyntaxError
        Empty text or a syntax error (``.position`` gives the offending offset).
    UnsupportedOperatorError
        ``X`` (the logic is over continuous time) or a PSL/SERE construct.
    UnknownAtomError
        An atom names no region.
    FormulaTooLargeError
        More than :data:`MAX_FORMULA_NODES` nodes or :data:`MAX_FORMULA_CHARS` characters.

    Examples
    --------
    >>> f = parse("F r2 & (!r2 U r1) & G !r3", regions=["r1", "r2", "r3"])
    >>> f.nnf
    'Fr2 & (!r2 U r1) & G!r3'
    >>> {a: p.value for a, p in f.polarity.items()}
    {'r1': 'positive', 'r2': 'both', 'r3': 'negative'}
    """
    known = _region_names(regions)
    try:
        parsed = parse_ltl(text)
    except UnsupportedOperatorError:
        _check_case_split(text, known, frozenset())
        raise
    if known is not None:
        unknown = sorted(parsed.atoms - known)
        if unknown:
            _check_case_split(text, known, parsed.atoms)
            raise UnknownAtomError(_unknown_atoms_message(unknown, known, text))
    polarity = {
        atom: (
            Polarity.BOTH
            if atom in parsed.positive and atom in parsed.negative
            else Polarity.POSITIVE
            if atom in parsed.positive
            else Polarity.NEGATIVE
        )
        for atom in parsed.atoms
    }
    return Formula(
        text=parsed.text,
        atoms=parsed.atoms,
        nnf=parsed.nnf,
        polarity=polarity,
        regions=known,
        n_nodes=parsed.n_nodes,
    )
