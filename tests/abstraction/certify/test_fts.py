import shutil
import subprocess

import pytest
from hypothesis import given
from hypothesis import strategies as st

from abstraction.certify.fts import FTS, fts_to_dot
from abstraction.exceptions import GeometryError


@st.composite
def graphs(draw):
    n = draw(st.integers(1, 8))
    edges = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=25))
    labels = draw(st.lists(st.sets(st.sampled_from("abc")), min_size=n, max_size=n))
    return labels, edges


@given(graphs())
def test_out_edges_match_a_brute_force_scan(graph):
    labels, edges = graph
    fts = FTS.from_edges(labels, edges)
    assert fts.n_cells == len(labels) and fts.n_transitions == len(edges)
    for c in range(fts.n_cells):
        expected = sorted(i for i, (s, _) in enumerate(edges) if s == c)
        assert sorted(fts.out_transitions(c).tolist()) == expected
        assert sorted(fts.successors(c).tolist()) == sorted(t for s, t in edges if s == c)
    for i, (s, t) in enumerate(edges):
        k = fts.transition(s, t)
        assert edges[k] == (s, t)
        assert (k == i) or edges[i] == edges[k]  # first of parallel edges


def test_arrays_are_read_only_and_labels_frozen():
    fts = FTS.from_edges([{"a"}, set()], [(0, 1)])
    with pytest.raises(ValueError):
        fts.sources[0] = 1
    assert fts.labels == (frozenset({"a"}), frozenset())


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"labels": [set()], "sources": [0], "targets": [1]}, "outside 0..0"),
        ({"labels": [set()], "sources": [0, 0], "targets": [0]}, "equal length"),
        ({"labels": [{1}], "sources": [], "targets": []}, "not a region name"),
        ({"labels": [set()], "sources": [0], "targets": [0], "laws": ()}, "one law per transition"),
        ({"labels": [set()], "sources": [], "targets": [], "centres": [[0, 0], [1, 1]]}, "centres"),
    ],
)
def test_malformed_fts_is_rejected_with_a_message(kwargs, fragment):
    with pytest.raises(GeometryError) as info:
        FTS(**kwargs)
    assert fragment in str(info.value)


def test_cell_of_without_partition_says_so():
    with pytest.raises(GeometryError, match="no partition"):
        FTS.from_edges([set()], []).cell_of([0.0, 0.0])


def test_dot_has_every_cell_and_edge_and_renders():
    labels = [{"a", 'odd"name'}, set(), {"b"}]
    edges = [(0, 1), (1, 2), (2, 2)]
    text = fts_to_dot(FTS.from_edges(labels, edges), highlight=[1])
    for c in range(3):
        assert f"  c{c} [label=" in text
    for s, t in edges:
        assert f"  c{s} -> c{t};" in text
    if shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is not installed; the text checks above ran")
    out = subprocess.run(["dot", "-Tsvg"], input=text, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count('<g id="node') == 3
    assert out.stdout.count('<g id="edge') == 3
