r"""The ε-robust formula φ^ε (paper, Section "Construction of ε-Robust Formula").

In the negation normal form of φ,

1. each atom ``p`` not preceded by a negation is replaced by ``p_in``, the atom of
   the ε-contracted region ``X_p^ε = {x : B_x(ε) ⊆ X_p}``;
2. each negated atom ``!p`` is replaced by ``!p_near``, where ``p_near`` is the atom
   of the ε-expanded region ``X_p^-ε`` (points within ε of ``X_p``).

The paper's ``π_j^-ε ≅ X_j^-ε ∪ (X \ X^ε)`` reduces to ``X_j^-ε`` because the
workspace itself is contracted (docs/architecture.md: a plan never comes within ε of its
boundary).  Proposition "robust": a trajectory satisfying φ^ε satisfies φ when
perturbed by at most ε.  Names follow docs/conventions.md; a region name equal to
another region's robust name (regions ``a`` and ``a_in``) is rejected, since the
robust atoms and the region names must not be confused.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any

from ltlsyn.exceptions import AtomNameCollisionError, FormulaError, FormulaTypeError
from ltlsyn.logic.formula import Formula
from ltlsyn.logic.spot.parsing import substitute_literals

__all__ = ["AtomKind", "RobustAtom", "RobustFormula", "robust_atom_name", "robustify"]


class AtomKind(Enum):
    """Which robust version of a region a robust atom stands for."""

    CONTRACTED = "contracted"
    """``X_p^ε``: the ε-contraction, used where ``p`` occurs positively (``p_in``)."""
    EXPANDED = "expanded"
    """``X_p^-ε``: the ε-expansion, used under a negation (``p_near``)."""


_SUFFIX = {AtomKind.CONTRACTED: "_in", AtomKind.EXPANDED: "_near"}


def robust_atom_name(region: str, kind: AtomKind) -> str:
    """The robust atom of ``region``: ``region_in`` (contracted) or ``region_near`` (expanded).

    Examples
    --------
    >>> robust_atom_name("r1", AtomKind.CONTRACTED), robust_atom_name("r1", AtomKind.EXPANDED)
    ('r1_in', 'r1_near')
    """
    if not isinstance(kind, AtomKind):
        raise FormulaTypeError(f"kind must be an AtomKind, not {kind!r}")
    return region + _SUFFIX[kind]


@dataclass(frozen=True, kw_only=True)
class RobustAtom:
    """An atom of φ^ε: a region and which robust version of it.

    Parameters
    ----------
    name : str
        The atom, ``robust_atom_name(region, kind)``.
    region : str
        The region's name (an atom of the original formula).
    kind : AtomKind
        CONTRACTED (``X_p^ε``) or EXPANDED (``X_p^-ε``).
    """

    name: str
    region: str
    kind: AtomKind

    def __post_init__(self) -> None:
        if not isinstance(self.region, str) or not isinstance(self.kind, AtomKind):
            raise FormulaTypeError(
                f"RobustAtom needs a region name and an AtomKind, got {self.region!r}, "
                f"{self.kind!r}"
            )
        expected = robust_atom_name(self.region, self.kind)
        if self.name != expected:
            raise FormulaError(
                f"RobustAtom: the {self.kind.value} atom of region {self.region!r} is named "
                f"{expected!r}, not {self.name!r}"
            )


@dataclass(frozen=True, kw_only=True)
class RobustFormula:
    """The ε-robust formula φ^ε of a formula (made by :func:`robustify`).

    Parameters
    ----------
    original : Formula
        φ.
    text : str
        φ^ε in Spot syntax (canonical, in negation normal form).
    atoms : Mapping[str, RobustAtom]
        Every atom of φ^ε with its region and kind.

    Notes
    -----
    Equality and hashing use ``original`` and ``text``.
    """

    original: Formula
    text: str
    atoms: Mapping[str, RobustAtom] = field(compare=False)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle support: the read-only ``atoms`` view is stored as a plain dict."""
        state = dict(self.__dict__)
        state["atoms"] = dict(state["atoms"])
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Pickle support: restore the read-only ``atoms`` view."""
        state = dict(state)
        state["atoms"] = MappingProxyType(state["atoms"])
        self.__dict__.update(state)

    def __post_init__(self) -> None:
        if not isinstance(self.original, Formula) or not isinstance(self.text, str):
            raise FormulaTypeError("RobustFormula needs a Formula and a text; use robustify()")
        atoms = dict(self.atoms)
        for name, atom in atoms.items():
            if not isinstance(atom, RobustAtom) or atom.name != name:
                raise FormulaError(
                    f"RobustFormula: atoms[{name!r}] must be the RobustAtom named {name!r}"
                )
            if atom.region not in self.original.atoms:
                raise FormulaError(
                    f"RobustFormula: atom {name!r} is for region {atom.region!r}, which the "
                    f"formula {self.original.text!r} does not mention"
                )
        object.__setattr__(self, "atoms", MappingProxyType(dict(sorted(atoms.items()))))

    @property
    def contracted(self) -> frozenset[str]:
        """Regions whose ε-contraction ``X_p^ε`` is used (positive occurrences)."""
        return frozenset(a.region for a in self.atoms.values() if a.kind is AtomKind.CONTRACTED)

    @property
    def expanded(self) -> frozenset[str]:
        """Regions whose ε-expansion ``X_p^-ε`` is used (negated occurrences)."""
        return frozenset(a.region for a in self.atoms.values() if a.kind is AtomKind.EXPANDED)

    def __str__(self) -> str:
        return self.text


def _check_collisions(formula: Formula) -> None:
    """Reject a region (or atom) name that is another region's robust atom name."""
    names = formula.atoms | (formula.regions or frozenset())
    for region in sorted(names):
        for kind in AtomKind:
            robust = robust_atom_name(region, kind)
            if robust in names:
                raise AtomNameCollisionError(
                    f"region name {robust!r} collides with the robust atom {robust!r} of "
                    f"region {region!r} (its {kind.value} version); rename region {robust!r}: "
                    "no region may be named like another region plus '_in' or '_near'"
                )


def robustify(formula: Formula) -> RobustFormula:
    """The ε-robust formula φ^ε: contract positive atoms, expand negated ones.

    Parameters
    ----------
    formula : Formula
        φ, from :func:`ltlsyn.logic.parse`.

    Returns
    -------
    RobustFormula
        φ^ε with the mapping from its atoms back to regions.

    Raises
    ------
    AtomNameCollisionError
        A region is named like another region's robust atom (``a`` and ``a_in``).

    Examples
    --------
    >>> from ltlsyn.logic import parse
    >>> r = robustify(parse("F r2 & (!r2 U r1) & G !r3"))
    >>> r.text
    'Fr2_in & (!r2_near U r1_in) & G!r3_near'
    >>> {n: (a.region, a.kind.value) for n, a in r.atoms.items()}["r3_near"]
    ('r3', 'expanded')
    >>> sorted(r.contracted), sorted(r.expanded)
    (['r1', 'r2'], ['r2', 'r3'])
    """
    if not isinstance(formula, Formula):
        raise FormulaTypeError(
            f"robustify needs a Formula (ltlsyn.formula.parse), not {type(formula).__name__}"
        )
    _check_collisions(formula)
    atoms = [
        RobustAtom(name=robust_atom_name(p, kind), region=p, kind=kind)
        for kind, regions in (
            (AtomKind.CONTRACTED, formula.positive_atoms),
            (AtomKind.EXPANDED, formula.negative_atoms),
        )
        for p in regions
    ]
    positive = {a.region: a.name for a in atoms if a.kind is AtomKind.CONTRACTED}
    negative = {a.region: a.name for a in atoms if a.kind is AtomKind.EXPANDED}
    text = substitute_literals(formula.nnf, positive, negative)
    return RobustFormula(original=formula, text=text, atoms={a.name: a for a in atoms})
