"""Exports: product DOT (rendered by Graphviz, lasso highlighted, size cap), FTS DOT with a
plan, and the FTS as HOA, whose language is checked against a brute-force run search."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError, ResourceLimitError
from ltlsyn.io.export import fts_plan_to_dot, fts_to_hoa, product_to_dot
from ltlsyn.logic.spot.conversion import load_hoa
from ltlsyn.logic.spot.translation import translate
from ltlsyn.planning.construction import build_product
from ltlsyn.planning.lasso import Lasso, find_lasso
from ltlsyn.planning.plans import plan_from_lasso
from tests.ltlsyn.planning.random_fts import brute_product, fts_systems
from tests.reference.ltl import Lasso as Word
from tests.reference.ltl import formulas, lassos, to_spot

DOT = shutil.which("dot")
NODE = re.compile(r'^  (s\d+) \[label="c(\d+) q(\d+)\\n\{([^}]*)\}"(.*)\];$')
# with cell centres: small nodes at their places, the atoms as a tooltip
PLACED = re.compile(r'^  (s\d+) \[label="c(\d+)\\nq(\d+)", tooltip="\{([^}]*)\}"(.*)\];$')
# drawing a case translates a formula and searches a product: slow, sometimes rejected
SLOW_DRAWS = [HealthCheck.too_slow, HealthCheck.filter_too_much]
EDGE = re.compile(r"^  (s\d+) -> (s\d+)(?: \[(.*)\])?;$")


def parse(text: str) -> tuple[dict, list]:
    """Nodes {name: (cell, q, label, attrs)} and edges [(u, v, attrs)] of our DOT text."""
    nodes, edges = {}, []
    for line in text.splitlines():
        if m := NODE.match(line) or PLACED.match(line):
            nodes[m[1]] = (int(m[2]), int(m[3]), m[4], m[5])
        elif m := EDGE.match(line):
            edges.append((m[1], m[2], m[3] or ""))
    return nodes, edges


def render(text: str) -> str:
    done = subprocess.run([DOT, "-Tsvg"], input=text, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout


@st.composite
def lasso_cases(draw: st.DrawFn) -> tuple[FTS, object, Lasso]:
    fts = draw(fts_systems(max_cells=5))
    aut = translate(to_spot(draw(formulas())))
    cell0 = draw(st.integers(0, fts.n_cells - 1))
    mode = draw(st.sampled_from(["fast", "optimal"]))
    lasso = find_lasso(build_product(fts, aut, cell0), mode=mode)
    assume(isinstance(lasso, Lasso))
    return fts, aut, lasso


@settings(max_examples=60, suppress_health_check=SLOW_DRAWS)
@given(lasso_cases())
def test_product_dot_names_states_and_highlights_exactly_the_lasso(case):
    fts, aut, lasso = case
    prod = lasso.prod
    text = product_to_dot(prod, highlight=lasso)
    nodes, edges = parse(text)
    assert len(nodes) == prod.n_states and len(edges) == prod.n_edges
    for name, (cell, q, label, attrs) in nodes.items():
        s = int(name[1:])
        assert (cell, q) == (prod.cells[s], prod.aut_states[s])
        assert label == ", ".join(sorted(fts.labels[cell] & set(aut.atoms)))
        assert ("peripheries=2" in attrs) == bool(prod.accepting[s])
    filled = {int(n[1:]) for n, v in nodes.items() if "filled" in v[3]}
    assert filled == set(lasso.states().tolist())
    marked = {}
    for u, v, attrs in edges:
        if "penwidth" in attrs:
            marked.setdefault((int(u[1:]), int(v[1:])), set()).update(
                re.search(r'xlabel="([^"]*)"', attrs)[1].split()
            )
    expected = {}
    for tag, part in (("p", lasso.prefix_edges), ("c", lasso.cycle_edges)):
        for i, k in enumerate(part.tolist(), start=1):
            expected.setdefault((int(prod.sources[k]), int(prod.targets[k])), set()).add(
                f"{tag}{i}"
            )
    assert marked == expected
    # a plan highlights the same way as its lasso
    assert product_to_dot(prod, highlight=plan_from_lasso(lasso)) == text


@pytest.mark.skipif(DOT is None, reason="Graphviz 'dot' is not installed")
@settings(max_examples=15, suppress_health_check=SLOW_DRAWS)
@given(lasso_cases())
def test_graphviz_renders_the_product_and_the_fts(case):
    fts, _, lasso = case
    assert "<svg" in render(product_to_dot(lasso.prod, highlight=lasso))
    assert "<svg" in render(fts_plan_to_dot(fts, plan_from_lasso(lasso)))


@pytest.mark.skipif(DOT is None, reason="Graphviz 'dot' is not installed")
def test_graphviz_renders_awkward_graph_names():
    fts = FTS.from_edges([{"p", "q_near"}, set()], [(0, 1), (1, 0)])
    prod = build_product(fts, translate("GF p"), 0)
    assert "<svg" in render(product_to_dot(prod, name='my "product" \\ 1'))
    assert "<svg" in render(fts_plan_to_dot(fts, name='a "b"'))


def test_fts_dot_fills_the_cells_of_the_plan():
    fts = FTS.from_edges([set(), set(), {"a"}, set()], [(0, 1), (1, 2), (2, 1), (3, 0)])
    p = plan_from_lasso(find_lasso(build_product(fts, translate("GF a"), 0)))
    filled = {
        int(m[1]) for m in re.finditer(r"^  c(\d+) \[.*filled", fts_plan_to_dot(fts, p), re.M)
    }
    assert filled == {0, 1, 2}


def test_reachable_part_only_by_default_and_a_size_cap():
    edges = [(i, i + 1) for i in range(9)] + [(9, 9)]
    fts = FTS.from_edges([set()] * 10, edges)
    aut = translate("G F true")
    dense = build_product(fts, aut, 5, reachable_only=False)
    nodes, _ = parse(product_to_dot(dense))
    reach = brute_product(fts, aut, 5, [1.0] * fts.n_transitions).reachable()
    assert {(c, q) for c, q, _, _ in nodes.values()} == reach
    assert len(parse(product_to_dot(dense, reachable_only=False))[0]) == dense.n_states
    with pytest.raises(
        ResourceLimitError,
        match=r"5 reachable states, more than max_states=4.*"
        r"Pass max_states=5",
    ):
        product_to_dot(dense, max_states=4)


def test_highlight_from_elsewhere_is_rejected():
    fts = FTS.from_edges([{"a"}, {"a"}], [(0, 1), (1, 0), (1, 1)])
    aut = translate("G a")
    lasso = find_lasso(build_product(fts, aut, 0))
    other = build_product(fts, aut, 1)
    with pytest.raises(ProductError, match="belongs to another product"):
        product_to_dot(other, highlight=lasso)
    p = plan_from_lasso(lasso)
    shifted = FTS.from_edges([{"a"}, {"a"}], [(1, 0), (0, 1), (1, 1)])
    with pytest.raises(ProductError, match="is not an edge of this product"):
        product_to_dot(build_product(shifted, aut, 0), highlight=p)
    with pytest.raises(ProductError, match="must be a Plan or a Lasso"):
        product_to_dot(other, highlight="lasso")
    with pytest.raises(ProductError, match="expected a Product"):
        product_to_dot(fts)


def runs_read(fts: FTS, cell0: int, atoms: frozenset[str], word: Word) -> bool:
    """Brute force: does some infinite FTS run from cell0 read ``word`` (labels ∩ atoms)?"""

    def fits(cell: int, i: int) -> bool:
        return fts.labels[cell] & atoms == word.letter(i) & atoms

    if not fits(cell0, 0):
        return False
    succ = {}
    stack, seen = [(cell0, 0)], {(cell0, 0)}
    while stack:
        c, i = stack.pop()
        j = word.succ(i)
        succ[(c, i)] = [(d, j) for d in fts.successors(c).tolist() if fits(d, j)]
        for nxt in succ[(c, i)]:
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    for start in seen:  # an infinite run exists iff a reachable state lies on a cycle
        todo, back = list(succ[start]), set()
        while todo:
            s = todo.pop()
            if s == start:
                return True
            if s not in back:
                back.add(s)
                todo.extend(succ[s])
    return False


@given(fts_systems(), st.lists(lassos(), min_size=1, max_size=6), st.data())
def test_fts_hoa_accepts_exactly_the_label_words_of_the_runs(fts, words, data):
    cell0 = data.draw(st.integers(0, fts.n_cells - 1))
    atoms = data.draw(st.sampled_from([("a", "b", "c"), ("a",), ("b", "a"), ()]))
    kripke = load_hoa(fts_to_hoa(fts, cell0, atoms))
    for word in words:
        expected = runs_read(fts, cell0, frozenset(atoms), word)
        assert kripke.accepts_lasso(list(word.prefix), list(word.cycle)) == expected, word


def test_fts_hoa_rejects_a_cell_that_is_not_there():
    with pytest.raises(ProductError, match="not a cell"):
        fts_to_hoa(FTS.from_edges([set()], [(0, 0)]), 3, ["a"])


NEATO = shutil.which("neato")


@pytest.mark.skipif(NEATO is None, reason="Graphviz 'neato' is not installed")
@pytest.mark.parametrize("name", ["paper_example2", "patrol_rooms"])
def test_the_fts_dot_of_a_shipped_model_renders_at_its_cell_positions(name):
    """``neato -n2`` draws fts.dot at the given positions: the nodes sit where the cells are."""
    import ltlsyn
    from abstraction.certify.fts import fts_to_dot

    fts = ltlsyn.abstract(ltlsyn.load_problem(f"models/{name}.toml")).fts
    text = fts_to_dot(fts)
    done = subprocess.run(
        [NEATO, "-n2", "-Tplain"], input=text, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    placed = {
        int(parts[1][1:]): (float(parts[2]), float(parts[3]))
        for parts in (line.split() for line in done.stdout.splitlines())
        if parts[0] == "node"
    }
    assert len(placed) == fts.n_cells
    # the drawing is the cells' centres up to one scale and shift
    xy = np.array([placed[c] for c in range(fts.n_cells)])
    ref = np.asarray(fts.centres)[:, :2]
    scale = np.ptp(xy[:, 0]) / np.ptp(ref[:, 0])
    assert np.allclose((xy - xy.min(0)) / scale, ref - ref.min(0), atol=0.05 * np.ptp(ref))


SHIPPED = ["reach_avoid_affine", "paper_example2", "patrol_rooms", "single_integrator_3d"]


@pytest.mark.slow
@pytest.mark.skipif(NEATO is None, reason="Graphviz 'neato' is not installed")
@pytest.mark.parametrize("name", SHIPPED)
def test_the_dot_files_of_a_shipped_model_render_with_the_documented_command(name, tmp_path):
    """README: ``neato -n2 -Tsvg fts.dot`` and ``… product.dot``, each within 10 s.

    The product's lasso is drawn over the workspace: each drawn state sits at (twice)
    its cell's drawing position, within the 20-point ring of the automaton states.
    """
    import ltlsyn
    from abstraction.certify.fts import cell_positions, fts_to_dot
    from ltlsyn.io.export import planning_files

    problem = ltlsyn.load_problem(f"models/{name}.toml")
    fts = ltlsyn.abstract(problem).fts
    planning = ltlsyn.plan_problem(problem, fts, ltlsyn.robust_automaton(problem))
    texts = {"fts": fts_to_dot(fts, highlight=planning.plan_cells())}
    texts["product"] = planning_files(planning)["product.dot"]
    placed = {}
    for kind, text in texts.items():
        assert "neato -n2 -Tsvg" in "".join(text.splitlines()[:2])
        svg = subprocess.run(
            [NEATO, "-n2", "-Tsvg"], input=text, capture_output=True, text=True, timeout=10
        )
        assert svg.returncode == 0 and "<svg" in svg.stdout, svg.stderr
        plain = subprocess.run(
            [NEATO, "-n2", "-Tplain"], input=text, capture_output=True, text=True, timeout=10
        )
        placed[kind] = {
            parts[1]: (float(parts[2]), float(parts[3]))
            for parts in (line.split() for line in plain.stdout.splitlines())
            if parts[0] == "node" and not parts[1].startswith("init")
        }
    product = planning.product
    cells = cell_positions(fts)
    states = [int(s[1:]) for s in placed["product"]]
    assert states and len(states) <= 400
    drawn = np.array([placed["product"][f"s{s}"] for s in states]) * 72.0  # inches → points
    expected = 2.0 * cells[product.cells[states]]
    offset = drawn - expected
    # one common shift (the drawing starts at 0), then each within the ring's radius
    offset -= np.median(offset, axis=0)
    assert np.all(np.linalg.norm(offset, axis=1) <= 2 * 20.0 + 1.0)
