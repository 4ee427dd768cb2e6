"""Short reprs everywhere, and what Jupyter displays (the reprs are called, as Jupyter does)."""

import html
import shutil

import pytest

import ltlsyn


@pytest.fixture(scope="module")
def sol():
    return ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)


def test_every_result_object_has_a_short_repr(sol):
    objects = [
        sol,
        sol.problem,
        sol.aut,
        sol.abstraction,
        sol.abstraction.fts,
        sol.abstraction.partition,
        sol.planning,
        sol.planning.product,
        sol.planning.lasso,
        sol.planning.plan,
        sol.segments,
        sol.segments.segments[0],
        sol.segments.segments[0].certificate,
        sol.run,
    ]
    for obj in objects:
        text = repr(obj)
        assert len(text) < 400, (type(obj).__name__, len(text))
        assert text.startswith(type(obj).__name__ + "(")
    assert f"{sol.abstraction.fts.n_cells} cells" in repr(sol.abstraction.fts)


def test_the_solution_and_the_plan_display_as_tables(sol):
    page = sol._repr_html_()
    assert "<table>" in page and html.escape(sol.problem.formula.text) in page
    assert sol.status.value in page and f"{sol.run.n_events} (" in page
    # the workspace figure, inline: a PNG that decodes to an image of some size
    import base64
    import re

    png = base64.b64decode(re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)'", page)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    assert width > 300 and height > 200
    p = sol.planning.plan
    rows = sum(min(len(steps), 40) + (len(steps) > 40) for steps in (p.prefix, p.cycle))
    assert p._repr_html_().count("<tr>") == 1 + rows  # a header, at most 40 steps a part


def test_the_automaton_displays_as_a_table_of_its_edges(sol):
    page = sol.aut._repr_html_()
    assert page.count("<tr>") == 1 + sol.aut.n_edges
    assert html.escape(sol.aut.formula) in page


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz dot draws Spot's SVG")
def test_spot_draws_the_automaton(sol):
    from ltlsyn.logic.spot import automaton_svg

    svg = automaton_svg(sol.aut)
    assert svg is not None and "<svg" in svg
    assert svg.count('class="node"') >= sol.aut.n_states
