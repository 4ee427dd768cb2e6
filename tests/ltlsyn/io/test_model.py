import copy
import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ltlsyn.exceptions import ModelError
from ltlsyn.io.convert import problem_from_model
from ltlsyn.io.model import load_model, model_from_dict
from tests.paths import MALFORMED

CORPUS = MALFORMED

BASE = {
    "name": "reach-avoid",
    "spec": {"formula": "F goal & G !wall", "epsilon": 0.1},
    "workspace": {"box": [[0, 4], [0, 4]]},
    "regions": {
        "goal": {"box": [[3, 4], [3, 4]]},
        "wall": {"ball": {"center": [2, 1], "radius": 0.5}},
        "pad": {"polytope": {"A": [[1, 0], [0, 1], [-1, -1]], "b": [1, 1, -1.5]}},
    },
    "dynamics": {
        "kind": "affine",
        "A": [[-0.1, 0], [0, 0]],
        "B": [[1, 0], [0, 1]],
        "c": [0.05, 0],
        "u_box": [[-1, 1], [-1, 1]],
    },
    "initial": {"state": [0.5, 0.5]},
    "trigger": {"kind": "delta", "constants": {"c1": 1, "c2": 2, "c3": 1, "c4": 4}},
    "simulation": {
        "horizon": 12.5,
        "laps": 3,
        "delay": {"kind": "random", "value": 0.01, "seed": 4},
    },
    "abstraction": {"max_cell_size": 0.25, "ball_sides": 12},
    "planner": {"mode": "fast", "cost": "steps"},
    "limits": {"time_limit": 60},
}


def test_corpus_is_large_enough():
    assert len(CORPUS) >= 20


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_malformed_model_gives_its_message(path):
    first = path.read_bytes().split(b"\n", 1)[0].decode()
    assert first.startswith("# expect: "), (
        f"{path.name} must start with '# expect: <message fragment>'"
    )
    expected = first[len("# expect: ") :]
    with pytest.raises(ModelError) as info:
        problem_from_model(load_model(path))
    message = str(info.value)
    assert expected in message
    assert str(path) in message  # the file is named
    assert "\n" not in message  # one line


def test_full_model_round_trips_every_value():
    m = model_from_dict(copy.deepcopy(BASE), file="x.toml")
    assert m.epsilon == 0.1 and m.dimension == 2
    assert [r.kind for r in m.regions] == ["box", "ball", "polytope"]
    assert m.region("wall").radius == 0.5 and m.region("wall").center == (2.0, 1.0)
    assert m.dynamics.m == 2 and m.dynamics.c == (0.05, 0.0)
    assert m.trigger.constants == (1.0, 2.0, 1.0, 4.0)
    assert m.simulation.delay.kind == "random" and m.simulation.delay.seed == 4
    assert m.simulation.laps == 3 and m.simulation.horizon == 12.5
    assert m.abstraction.ball_sides == 12 and m.planner.mode == "fast"
    assert m.limits.time_limit == 60.0


def test_input_affine_model_parses_expressions():
    data = copy.deepcopy(BASE)
    data["dynamics"] = {
        "kind": "input_affine",
        "f0": ["-sin(x1)", "-x2"],
        "f": [["-x2", "x1"]],
        "feedback": ["-x2"],
    }
    m = model_from_dict(data)
    assert m.dynamics.m == 1 and m.dynamics.n == 2 and len(m.dynamics.feedback) == 1
    assert m.dynamics.text["f0"] == ("-sin(x1)", "-x2")


def test_unicycle_state_is_three_dimensional():
    data = copy.deepcopy(BASE)
    data["dynamics"] = {"kind": "unicycle", "lookahead": 0.2}
    with pytest.raises(ModelError, match="has 2 components.*dimension 3"):
        model_from_dict(data)
    data["initial"]["state"] = [0.5, 0.5, 0.0]
    assert model_from_dict(data).dynamics.lookahead == 0.2


@pytest.mark.parametrize(
    ("path", "value", "fragment"),
    [
        (("spec",), "x", "key 'spec': expected a table"),
        (("regions", "goal", "box"), [[3, 4]], "at least 2 dimensions"),
        (("dynamics", "u_box"), [[-1, 1]], "key 'dynamics.u_box': expected 2 rows"),
        (("trigger", "constants"), "lyapunv", "did you mean 'lyapunov'"),
        (
            ("trigger", "constants"),
            {"c1": 1, "c2": 2, "c3": 1},
            "key 'trigger.constants.c4': missing",
        ),
        (("planner", "mode"), "optimum", "did you mean 'optimal'"),
        (("simulation", "delay"), {"kind": "random", "value": -1}, "expected a number ≥ 0"),
        (("abstraction", "ball_sides"), 2, "expected an integer ≥ 3"),
        (("initial", "state"), [0.5, True], "expected a number, got bool"),
    ],
)
def test_wrong_values_are_named(path, value, fragment):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ModelError) as info:
        model_from_dict(data, file="m.toml")
    assert fragment in str(info.value)
    assert info.value.file == "m.toml"


def _paths(tree, prefix=()):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))


PATHS = list(_paths(BASE))
JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


@given(
    st.lists(
        st.tuples(st.sampled_from(PATHS), st.one_of(st.just("<delete>"), JUNK)),
        min_size=1,
        max_size=4,
    )
)
def test_fuzz_mutated_models_end_in_a_model_or_our_error(mutations):
    data = copy.deepcopy(BASE)
    for path, value in mutations:
        node = data
        try:
            for key in path[:-1]:
                node = node[key]
        except (KeyError, TypeError):
            continue
        if not isinstance(node, dict):
            continue
        if value == "<delete>":
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    try:
        model_from_dict(data)
    except ModelError as exc:
        assert str(exc) and "\n" not in str(exc)


@given(st.binary(max_size=200))
def test_fuzz_random_bytes_never_escape(tmp_path_factory, blob):
    path = tmp_path_factory.mktemp("fuzz") / "m.toml"
    path.write_bytes(blob)
    with pytest.raises(ModelError):
        load_model(path)


def test_base_text_loads(tmp_path):
    # the same data written as TOML text and read back gives the same model
    lines = [
        'name = "reach-avoid"',
        "[spec]",
        'formula = "F goal & G !wall"',
        "epsilon = 0.1",
        "[workspace]",
        "box = [[0, 4], [0, 4]]",
        "[regions.goal]",
        "box = [[3, 4], [3, 4]]",
        "[dynamics]",
        'kind = "single_integrator"',
        "[initial]",
        "state = [0.5, 0.5]",
    ]
    p = tmp_path / "ok.toml"
    p.write_text("\n".join(lines))
    m = load_model(p)
    assert m == model_from_dict(tomllib.loads(p.read_text()), file=str(p))


def test_a_ball_center_may_be_spelled_centre():
    data = copy.deepcopy(BASE)
    data["regions"]["wall"]["ball"] = {"centre": [2, 1], "radius": 0.5}
    british = problem_from_model(model_from_dict(data))
    american = problem_from_model(model_from_dict(copy.deepcopy(BASE)))
    assert british.regions["wall"].center.tolist() == american.regions["wall"].center.tolist()
    data["regions"]["wall"]["ball"]["center"] = [2, 1]
    with pytest.raises(ModelError, match=r"regions\.wall\.ball\.centre.*once"):
        model_from_dict(data)


@pytest.mark.parametrize(
    ("names", "fragment"),
    [
        (["p"], "a list of 2 names"),
        (["p", "p"], "distinct"),
        (["p", " "], "non-empty"),
        ("pv", "a list of 2 names"),
        (["p", 3], "expected a string"),
    ],
)
def test_state_names_are_checked(names, fragment):
    data = copy.deepcopy(BASE)
    data["dynamics"]["state_names"] = names
    with pytest.raises(ModelError, match=r"dynamics\.state_names") as info:
        model_from_dict(data)
    assert fragment in str(info.value)
