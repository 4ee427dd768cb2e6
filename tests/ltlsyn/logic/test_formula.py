"""Parsing formulas: NNF, polarity, region checks and the error messages."""

from __future__ import annotations

import re

import pytest
from hypothesis import given

from ltlsyn.exceptions import (
    FormulaError,
    FormulaSyntaxError,
    FormulaTooLargeError,
    FormulaTypeError,
    UnknownAtomError,
    UnsupportedOperatorError,
)
from ltlsyn.logic.formula import Formula, Polarity, parse
from ltlsyn.logic.spot.decisions import accepts_word, are_equivalent
from ltlsyn.logic.spot.parsing import MAX_FORMULA_CHARS, MAX_FORMULA_NODES
from tests.reference.ltl import atoms_of, formulas, lassos, to_spot

REGIONS = ("r1", "r2", "r3")


def literals_in(nnf: str) -> tuple[set[str], set[str]]:
    """Atoms (single letters a, b, c) read off NNF text: after '!' or not."""
    positive, negative = set(), set()
    for bang, atom in re.findall(r"(!?)([abc])\b", nnf):
        (negative if bang else positive).add(atom)
    return positive, negative


@given(formulas())
def test_nnf_has_negations_on_atoms_only_and_keeps_the_language(formula):
    f = parse(to_spot(formula))
    assert not re.search(r"->|<->|xor|\bX", f.nnf)
    assert not re.search(r"!\s*[^abc\s]", f.nnf), f.nnf  # '!' is followed by an atom
    assert are_equivalent(f.nnf, to_spot(formula))


@given(formulas())
def test_polarity_is_what_the_nnf_text_shows(formula):
    f = parse(to_spot(formula))
    positive, negative = literals_in(f.nnf)
    assert f.atoms == positive | negative
    assert f.atoms <= atoms_of(formula)  # Spot may fold some occurrences away
    for atom, polarity in f.polarity.items():
        expected = {
            (True, True): Polarity.BOTH,
            (True, False): Polarity.POSITIVE,
            (False, True): Polarity.NEGATIVE,
        }[(atom in positive, atom in negative)]
        assert polarity is expected
    assert f.positive_atoms == positive and f.negative_atoms == negative


@given(formulas(), lassos())
def test_parsing_keeps_the_meaning(formula, word):
    """The canonical text and the NNF accept the same words as the input."""
    f = parse(to_spot(formula))
    expected = accepts_word(to_spot(formula), word.prefix, word.cycle)
    assert accepts_word(f, word.prefix, word.cycle) is expected
    assert accepts_word(f.nnf, word.prefix, word.cycle) is expected


@given(formulas())
def test_parsing_is_idempotent(formula):
    # Spot prints the operands of commutative operators in the order of its internal
    # term ids, which depend on what the process created before; so re-parsing keeps
    # the meaning, atoms and polarity, not necessarily the exact text
    from ltlsyn.logic.spot.decisions import are_equivalent

    f = parse(to_spot(formula))
    again = parse(f.text)
    assert are_equivalent(again.text, f.text) and are_equivalent(again.nnf, f.nnf)
    assert (again.atoms, dict(again.polarity)) == (f.atoms, dict(f.polarity))
    if again.text == f.text:
        assert again == f and hash(again) == hash(f)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("p <-> q", {"p": Polarity.BOTH, "q": Polarity.BOTH}),
        ("p -> F q", {"p": Polarity.NEGATIVE, "q": Polarity.POSITIVE}),
        ("!(p U q)", {"p": Polarity.NEGATIVE, "q": Polarity.NEGATIVE}),
        ("!!p", {"p": Polarity.POSITIVE}),
        ("p xor q", {"p": Polarity.BOTH, "q": Polarity.BOTH}),
        (
            "F r2 & (!r2 U r1) & G !r3",
            {"r1": Polarity.POSITIVE, "r2": Polarity.BOTH, "r3": Polarity.NEGATIVE},
        ),
        ("true", {}),
        ("false", {}),
    ],
)
def test_polarity_by_hand(text, expected):
    assert dict(parse(text).polarity) == expected


@pytest.mark.parametrize(("text", "nnf"), [("true", "1"), ("false", "0"), ("!true", "0")])
def test_constants_are_valid_formulas(text, nnf):
    f = parse(text, regions=[])
    assert (f.nnf, f.atoms) == (nnf, frozenset())


def test_atoms_are_checked_against_regions():
    f = parse("F r2 & (!r2 U r1) & G !r3", regions=REGIONS)
    assert f.atoms == frozenset({"r1", "r2", "r3"}) and f.regions == frozenset(REGIONS)
    assert parse("F r1", regions=REGIONS).regions == frozenset(REGIONS)


@pytest.mark.parametrize(
    ("text", "regions", "fragments"),
    [
        ("F r4", REGIONS, ["'r4'", "names no region", "known regions: r1, r2, r3"]),
        ("F R2", REGIONS, ["'R2'", "differs only in case from region 'r2'"]),
        ("F goal", ["goal1", "obstacle"], ["'goal'", "did you mean 'goal1'"]),
        ("F x & G y", REGIONS, ["atoms 'x', 'y'", "name no region"]),
        ("F r1", [], ["no regions are defined"]),
    ],
)
def test_unknown_atoms_are_named_with_the_known_regions(text, regions, fragments):
    with pytest.raises(UnknownAtomError) as info:
        parse(text, regions=regions)
    for fragment in fragments:
        assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("regions", "fragment"),
    [
        ("r1,r2", "not the single string 'r1,r2'"),
        (5, "not int"),
        (["r1", ""], "non-empty strings"),
        (["r1", 7], "non-empty strings; got 7"),
    ],
)
def test_bad_region_lists(regions, fragment):
    with pytest.raises(FormulaTypeError, match=re.escape(fragment)):
        parse("F r1", regions=regions)


@pytest.mark.parametrize(
    ("text", "position", "fragments"),
    [
        ("a U", 3, ["at the end", "missing right operand", "until"]),
        ("G (a & (b | ))", 12, ["near ')'", "missing right operand", "or operator"]),
        ("(a", 0, ["missing closing parenthesis"]),
        ("a @ b", 2, ["near '@'"]),
        ("a b", 2, ["near 'b'"]),
        ("F r1 &\n G r2 )", 13, ["near ')'"]),
    ],
)
def test_syntax_errors_give_position_and_offending_text(text, position, fragments):
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text)
    err = info.value
    assert err.position == position
    assert err.text == text
    assert repr(text) in str(err)
    assert all(fragment in str(err) for fragment in fragments), str(err)
    assert text[position : position + 1] in str(err)


def test_lbt_prefix_syntax_is_not_silently_accepted():
    # Spot's convenience parser would read '& p0 p1' as p0 & p1 (LBT prefix syntax).
    with pytest.raises(FormulaSyntaxError):
        parse("& p0 p1")


@pytest.mark.parametrize("text", ["", "   ", "\n\t"])
def test_empty_formula(text):
    with pytest.raises(FormulaSyntaxError, match="formula is empty") as info:
        parse(text)
    assert info.value.position == 0


@pytest.mark.parametrize("bad", [None, 42, b"F a", ["F a"]])
def test_non_string_formula(bad):
    with pytest.raises(FormulaTypeError, match="must be a string") as info:
        parse(bad)
    assert isinstance(info.value, TypeError) and isinstance(info.value, FormulaError)


@pytest.mark.parametrize("text", ["X a", "G (a -> X b)", "F[1..3] a", "X[!] a", "a U X b"])
def test_next_is_rejected_with_the_reason(text):
    with pytest.raises(UnsupportedOperatorError) as info:
        parse(text)
    message = str(info.value)
    for fragment in ["next operator X", "continuous time", "stutter-invariant", "F a", "b U a"]:
        assert fragment in message


@pytest.mark.parametrize("text", ["{a;b}[]-> c", "{a*}", "{a[*2]} <>-> b", "a & {b;c}!"])
def test_psl_and_sere_are_rejected(text):
    with pytest.raises(UnsupportedOperatorError, match="PSL/SERE"):
        parse(text)


def chain(n: int) -> str:
    """An until chain with n atoms: 2n - 1 nodes."""
    return " U ".join(f"p{i % 4}" for i in range(n))


def test_size_limit_on_nodes():
    n = (MAX_FORMULA_NODES + 1) // 2  # 2n - 1 = MAX_FORMULA_NODES nodes: allowed
    assert parse(chain(n)).n_nodes == 2 * n - 1
    with pytest.raises(FormulaTooLargeError, match=f"limit of {MAX_FORMULA_NODES}"):
        parse(chain(n + 1))


def test_size_limit_counts_the_nnf():
    """Nested <-> doubles at each level in NNF: the limit applies after rewriting."""
    text = "a0"
    for i in range(1, 12):
        text = f"({text} <-> a{i})"
    assert len(text) < 200
    with pytest.raises(FormulaTooLargeError, match="negation normal form"):
        parse(text)


def test_size_limit_on_characters():
    with pytest.raises(FormulaTooLargeError, match=f"limit of {MAX_FORMULA_CHARS}"):
        parse("a" * (MAX_FORMULA_CHARS + 1))


def test_formula_rejects_inconsistent_fields():
    with pytest.raises(FormulaError, match="one Polarity per atom"):
        Formula(text="F a", atoms=frozenset({"a"}), nnf="Fa", polarity={})
    with pytest.raises(UnknownAtomError, match="not regions"):
        Formula(
            text="F a",
            atoms=frozenset({"a"}),
            nnf="Fa",
            polarity={"a": Polarity.POSITIVE},
            regions=frozenset({"b"}),
        )
