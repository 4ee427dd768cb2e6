"""The ε-robust formula φ^ε: atom mapping, and its meaning checked on words."""

from __future__ import annotations

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlsyn.exceptions import AtomNameCollisionError, FormulaError, FormulaTypeError
from ltlsyn.logic.formula import Polarity, parse
from ltlsyn.logic.robust import AtomKind, RobustAtom, RobustFormula, robust_atom_name, robustify
from ltlsyn.logic.spot.decisions import accepts_word
from ltlsyn.logic.spot.translation import translate
from tests.reference.ltl import ATOMS, Lasso, formulas, has_negation, holds, lassos, to_spot


def robust_of(formula):
    return robustify(parse(to_spot(formula)))


@given(formulas())
def test_positive_atoms_are_contracted_and_negated_atoms_expanded(formula):
    f = parse(to_spot(formula))
    r = robustify(f)
    expected = {}
    for atom, polarity in f.polarity.items():
        if polarity in (Polarity.POSITIVE, Polarity.BOTH):
            expected[f"{atom}_in"] = RobustAtom(
                name=f"{atom}_in", region=atom, kind=AtomKind.CONTRACTED
            )
        if polarity in (Polarity.NEGATIVE, Polarity.BOTH):
            expected[f"{atom}_near"] = RobustAtom(
                name=f"{atom}_near", region=atom, kind=AtomKind.EXPANDED
            )
    assert dict(r.atoms) == expected
    # Read off the text: a bare robust atom is a contraction, a negated one an expansion.
    # (Spot writes F(a_in) as 'Fa_in': an atom starts after a non-lowercase character.)
    found = re.findall(r"(!?)(?<![a-z0-9_])[abc]_(in|near)(?![a-z0-9_])", r.text)
    assert len(found) == len(re.findall(r"_in|_near", r.text))
    for bang, suffix in found:
        assert suffix == ("near" if bang else "in"), r.text
    assert not re.search(r"(?<![a-z0-9_])[abc](?![a-z0-9_])", r.text), r.text
    assert r.contracted == f.positive_atoms and r.expanded == f.negative_atoms


@given(formulas(negation=False))
def test_a_formula_without_negation_has_no_expansion(formula):
    assert not has_negation(formula)
    r = robust_of(formula)
    assert r.expanded == frozenset()
    assert all(a.kind is AtomKind.CONTRACTED for a in r.atoms.values())


def test_equivalence_gives_both_polarities():
    r = robustify(parse("p <-> q"))
    assert set(r.atoms) == {"p_in", "p_near", "q_in", "q_near"}
    assert r.contracted == r.expanded == frozenset({"p", "q"})


def collapse(word: Lasso) -> Lasso:
    """The robust word of a zero tolerance: p_in = p_near = p."""

    def letter(w):
        return frozenset(f"{p}_{s}" for p in w for s in ("in", "near"))

    return Lasso(tuple(letter(w) for w in word.prefix), tuple(letter(w) for w in word.cycle))


@given(formulas(), lassos())
def test_with_zero_tolerance_the_robust_formula_means_the_original(formula, word):
    r = robust_of(formula)
    robust_word = collapse(word)
    assert accepts_word(r, robust_word.prefix, robust_word.cycle) is holds(formula, word)


@st.composite
def perturbed(draw, word: Lasso) -> Lasso:
    """A robust labelling consistent with ``word``: p_in ⇒ p ⇒ p_near at every step
    (X_p^ε ⊆ X_p ⊆ X_p^-ε), otherwise arbitrary."""

    def letter(w):
        out = set()
        for p in ATOMS:
            if p in w:
                out.add(f"{p}_near")
                if draw(st.booleans()):
                    out.add(f"{p}_in")
            elif draw(st.booleans()):
                out.add(f"{p}_near")
        return frozenset(out)

    return Lasso(tuple(letter(w) for w in word.prefix), tuple(letter(w) for w in word.cycle))


@given(formulas(), lassos(), st.data())
def test_robust_satisfaction_implies_satisfaction(formula, word, data):
    """Proposition "robust", step by step: if the robust labelling satisfies φ^ε,
    the actual labelling satisfies φ (the reference evaluates φ, Spot φ^ε)."""
    r = robust_of(formula)
    robust_word = data.draw(perturbed(word), label="robust labelling")
    if accepts_word(r, robust_word.prefix, robust_word.cycle):
        assert holds(formula, word)


def test_robust_formula_is_strictly_stronger():
    """Inside X_a but not inside its contraction: φ = F a holds, φ^ε does not."""
    r = robustify(parse("F a"))
    assert accepts_word(r.original, [], [{"a"}])
    assert not accepts_word(r, [], [{"a_near"}])
    # Near X_b without being in it: G !b holds, G !b_near does not.
    r = robustify(parse("G !b"))
    assert accepts_word(r.original, [], [set()])
    assert not accepts_word(r, [], [{"b_near"}])


def test_paper_style_example():
    r = robustify(parse("F r2 & (!r2 U r1) & G !r3", regions=["r1", "r2", "r3"]))
    assert r.contracted == {"r1", "r2"} and r.expanded == {"r2", "r3"}
    aut = translate(r)
    assert set(aut.atoms) <= set(r.atoms)
    # Reach r1 (deep inside), then r2 (deep inside), staying clear of r3's neighbourhood.
    assert aut.accepts_lasso([{"r1_in", "r1_near"}], [{"r2_in", "r2_near"}])
    assert not aut.accepts_lasso([{"r1_in", "r1_near", "r3_near"}], [{"r2_in", "r2_near"}])


@pytest.mark.parametrize(
    ("text", "regions", "collision"),
    [
        ("F a", ["a", "a_in"], "a_in"),
        ("F a", ["a", "a_near"], "a_near"),
        ("F a & G !a_in", None, "a_in"),
        ("G !b", ["a", "b", "b_near"], "b_near"),
    ],
)
def test_region_names_colliding_with_robust_names_are_rejected(text, regions, collision):
    with pytest.raises(AtomNameCollisionError) as info:
        robustify(parse(text, regions=regions))
    message = str(info.value)
    assert f"region name '{collision}' collides" in message
    assert f"rename region '{collision}'" in message


def test_robust_atom_names():
    assert robust_atom_name("r1", AtomKind.CONTRACTED) == "r1_in"
    assert robust_atom_name("r1", AtomKind.EXPANDED) == "r1_near"
    with pytest.raises(FormulaTypeError):
        robust_atom_name("r1", "contracted")


def test_robust_atom_checks_its_name():
    with pytest.raises(FormulaError, match="is named 'r1_in', not 'r1_near'"):
        RobustAtom(name="r1_near", region="r1", kind=AtomKind.CONTRACTED)


def test_robust_formula_checks_its_atoms():
    f = parse("F a")
    with pytest.raises(FormulaError, match="does not mention"):
        RobustFormula(
            original=f,
            text="Fb_in",
            atoms={"b_in": RobustAtom(name="b_in", region="b", kind=AtomKind.CONTRACTED)},
        )


@pytest.mark.parametrize("bad", ["F a", None, 3])
def test_robustify_needs_a_formula(bad):
    with pytest.raises(FormulaTypeError, match="robustify needs a Formula"):
        robustify(bad)


def test_constant_formulas_have_no_robust_atoms():
    for text in ("true", "false"):
        r = robustify(parse(text))
        assert dict(r.atoms) == {} and r.text == parse(text).text
