"""``certify`` on real bundles: what the solver exports holds; tampering is caught and named."""

import copy
import json

import numpy as np
import pytest

import ltlsyn
from ltlsyn.certificate import CheckKind, certify
from ltlsyn.cli import main
from ltlsyn.exceptions import BundleError
from ltlsyn.io.controller_file import controller_bundle


@pytest.fixture(scope="module")
def bundle():
    sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
    data = controller_bundle(sol)
    assert data is not None
    return json.loads(json.dumps(data))  # exactly what the file holds


def _route_cell(data, seg=1, k=1):
    s = data["segments"][seg]
    return s, s["cells"][k], s["exits"][k]


def test_the_exported_certificate_holds(bundle):
    report = certify(bundle)
    assert report.ok, report.summary()
    for kind in CheckKind:
        assert report.passed[kind] > 0, kind


def test_a_flipped_vertex_input_is_named(bundle):
    data = copy.deepcopy(bundle)
    seg, cell, _ = _route_cell(data)
    point = next(c["vertices"][0] for c in data["cells"] if c["id"] == cell)
    row = seg["law_points"].index(point)
    seg["law_inputs"][row] = [-v for v in seg["law_inputs"][row]]
    first = certify(data).first_failure
    assert first is not None and first.kind in (CheckKind.EXIT, CheckKind.INVARIANCE)
    assert f"segment {seg['index']}" in first.where and "vertex" in first.where
    assert first.by > 0


def test_a_moved_vertex_is_caught(bundle):
    data = copy.deepcopy(bundle)
    _, cell, _ = _route_cell(data)
    point = next(c["vertices"][1] for c in data["cells"] if c["id"] == cell)
    data["points"][point] = [v + 0.3 for v in data["points"][point]]
    report = certify(data)
    assert not report.ok
    assert any(f"cell {cell}" in f.where or "cell" in f.where for f in report.failures)


def test_a_dropped_lasso_transition_is_caught(bundle):
    data = copy.deepcopy(bundle)
    del data["plan"]["prefix"][3]
    kinds = {f.kind for f in certify(data).failures}
    assert CheckKind.RUN in kinds and CheckKind.ROUTE in kinds


def test_a_false_label_is_caught(bundle):
    data = copy.deepcopy(bundle)
    _, cell, _ = _route_cell(data, seg=0, k=0)
    entry = next(c for c in data["cells"] if c["id"] == cell)
    entry["labels"] = sorted(set(entry["labels"]) | {"goal_in"})
    first = certify(data).first_failure
    assert first is not None and first.kind is CheckKind.LABEL
    assert first.where == f"cell {cell}, atom goal_in"


def test_a_shortened_time_bound_and_a_lowered_log_norm_are_caught(bundle):
    data = copy.deepcopy(bundle)
    seg = data["segments"][0]
    seg["time_bounds"][0] *= 0.5
    seg["local_log_norms"][0] = -1e3
    kinds = [f.kind for f in certify(data).failures]
    assert CheckKind.TIME_BOUND in kinds and CheckKind.LOG_NORM in kinds


def test_the_command_line_says_which_item_fails(bundle, tmp_path, capsys):
    good = tmp_path / "controller.json"
    good.write_text(json.dumps(bundle))
    assert main(["certify", str(good)]) == 0
    data = copy.deepcopy(bundle)
    data["segments"][0]["time_bounds"][0] *= 0.5
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(data))
    assert main(["certify", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "certificate FAILS" in out and "time_bound: segment 0" in out


def test_a_file_of_another_format_is_bad_input(tmp_path):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"format": "ltlsyn-plan", "version": 1}))
    with pytest.raises(BundleError, match="format is 'ltlsyn-plan'"):
        certify(path)
    assert main(["certify", str(path)]) == 2


def test_the_witness_multipliers_prove_the_polytope_distance(bundle):
    """Independent check of one witness: the cell's distance to the obstacle, by sampling."""
    data = bundle
    obstacle = data["regions"]["obstacle"]
    A, b = np.array(obstacle["A"]), np.array(obstacle["b"])
    w0 = data["separations"][0]
    cell = next(c for c in data["cells"] if c["id"] == w0["cell"])
    V = np.array([data["points"][v] for v in cell["vertices"]])
    rng = np.random.default_rng(0)
    inside = rng.dirichlet(np.ones(len(V)), 3000) @ V
    grid = np.stack(np.meshgrid(np.linspace(-1, 5, 300), np.linspace(-1, 5, 300)), -1).reshape(
        -1, 2
    )
    region = grid[(grid @ A.T <= b).all(axis=1)]
    gap = np.linalg.norm(inside[:, None] - region[None, ::7], axis=2).min()
    assert gap >= data["label_margin"] - 1e-9


def _own_log_norms(data):
    """Each region cell's own λ_max(sym(A + B K_c)), by numpy (an independent computation)."""
    points = np.array(data["points"])
    cells = {c["id"]: c["vertices"] for c in data["cells"]}
    A, B = np.array(data["flow"]["A"]), np.array(data["flow"]["B"])
    out = []
    for seg in data["segments"]:
        inputs = dict(zip(seg["law_points"], map(np.array, seg["law_inputs"]), strict=True))
        own = []
        for c in seg["region"]:
            V = points[cells[c]]
            U = np.stack([inputs[v] for v in cells[c]])
            M = np.linalg.solve(np.c_[V, np.ones(len(V))], U)  # rows: [K^T; k]
            J = A + B @ M[:-1].T
            own.append(float(np.linalg.eigvalsh(0.5 * (J + J.T))[-1]))
        out.append(own)
    return out


@pytest.mark.parametrize(
    ("edit", "kind", "where"),
    [
        (
            lambda d: d["trigger"].update(kind="periodic", period=2.0),
            CheckKind.TRIGGER,
            "trigger.kind",
        ),
        (lambda d: d["segments"][0]["handover"].update(offset=10.0), CheckKind.ROUTE, "hand-over"),
        (
            lambda d: d["segments"][0]["handover"].update(
                normal=[-v for v in d["segments"][0]["handover"]["normal"]]
            ),
            CheckKind.ROUTE,
            "hand-over",
        ),
        (lambda d: d["segments"][0]["handover"]["entry"].append(38), CheckKind.ROUTE, "hand-over"),
        (
            lambda d: next(
                s["handover"] for s in d["segments"] if not s["handover"]["after_stay"]
            ).update(after_stay=True),
            CheckKind.ROUTE,
            "hand-over",
        ),
        (lambda d: d["order"].update(prefix=d["order"]["prefix"][::-1]), CheckKind.ROUTE, "order"),
        (lambda d: d["atoms"]["obstacle_near"].update(kind="xyz"), CheckKind.TRIGGER, "atom"),
        (
            lambda d: d["dynamics"].update(B=[[-1.0, 0.0], [0.0, -1.0]]),
            CheckKind.EXIT,
            "flow",
        ),
        (
            lambda d: d["formula"].update(
                robust=d["formula"]["robust"].replace("!obstacle", "obstacle")
            ),
            CheckKind.RUN,
            "formula.robust",
        ),
    ],
)
def test_tampering_the_rest_of_the_bundle_is_caught(bundle, edit, kind, where):
    data = copy.deepcopy(bundle)
    edit(data)
    failures = certify(data).failures
    assert any(f.kind is kind and where in f.where for f in failures), failures[:3]


def test_a_log_norm_bound_must_cover_the_cells_within_eps(bundle):
    """Lowered to each cell's own bound (still valid cell by cell), some must fail."""
    data = copy.deepcopy(bundle)
    for seg, own in zip(data["segments"], _own_log_norms(data), strict=True):
        seg["local_log_norms"] = [v + 1e-9 * (1 + abs(v)) for v in own]
    failures = [f for f in certify(data).failures if f.kind is CheckKind.LOG_NORM]
    assert failures and "of every cell within eps" in failures[0].condition


def test_certify_with_the_model_ties_the_bundle_to_it(bundle, tmp_path, capsys):
    path = tmp_path / "controller.json"
    path.write_text(json.dumps(bundle))
    assert main(["certify", str(path), "--model", "models/reach_avoid_affine.toml"]) == 0
    data = copy.deepcopy(bundle)
    data["regions"]["obstacle"]["b"] = [v - 10 for v in data["regions"]["obstacle"]["b"]]
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(data))
    assert main(["certify", str(moved), "--model", "models/reach_avoid_affine.toml"]) == 1
    assert "regions: the bundle's differs from the model's" in capsys.readouterr().out
