"""Tests of abstraction.partition against independent computations.

References: determinants for volumes, a brute-force facet dictionary for
conformity and neighbours, per-cell barycentric solves for point location and
disjoint interiors, and for labels the region's inequalities on every vertex and
centroid, with an LP deciding whether a cell's interior meets a region where no
facet separates them.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from abstraction.exceptions import (
    DimensionError,
    EmptyRegionError,
    GeometryError,
    PartitionLimitError,
)
from abstraction.geometry.polytopes import Polytope, box
from abstraction.geometry.regions import Ball, contract, expand
from abstraction.partition.conformity import check_conforming
from abstraction.partition.construction import build_partition
from abstraction.partition.simplicial import Partition

# --------------------------------------------------------------------------- scenes


def scene_2d() -> tuple[Polytope, dict[str, Polytope]]:
    workspace = contract(box([[0, 10], [0, 10]]), 0.1)
    disc = Ball(center=[7.0, 7.0], radius=1.5)
    hull = Polytope.from_vertices([[2, 5], [4.5, 4], [5, 7], [2.5, 8]])
    regions = {
        "a_in": contract(box([[1, 3], [1, 3]]), 0.1),
        "a_near": expand(box([[1, 3], [1, 3]]), 0.1),
        "b_in": contract(hull, 0.1),
        "b_near": expand(hull, 0.1),
        "c_in": contract(disc, 0.1, sides=12),
        "edge": Polytope.from_vertices([[8, -1], [11, -1], [11, 3], [8.5, 2]]),  # crosses ∂W
        "overlap": box([[2.5, 6], [2.5, 5]]),
    }
    return workspace, regions


def scene_3d() -> tuple[Polytope, dict[str, Polytope]]:
    workspace = box([[0, 3], [0, 3], [0, 3]])
    hull = Polytope.from_vertices(
        [[1, 1, 1], [2.2, 1.1, 0.9], [1.2, 2.3, 1.2], [1.1, 1.2, 2.4], [2, 2, 2]]
    )
    regions = {
        "box_in": box([[0.4, 1.3], [1.7, 2.6], [0.2, 1.1]]),
        "hull_in": contract(hull, 0.05),
        "ball_in": contract(Ball(center=[2.1, 2.1, 0.9], radius=0.6), 0.05, sides=6),
        "box_near": expand(box([[1.9, 2.6], [0.3, 0.9], [1.8, 2.7]]), 0.05, sides=4),
    }
    return workspace, regions


def pentagon() -> Polytope:
    angle = 2 * np.pi * np.arange(5) / 5 + 0.3
    return Polytope.from_vertices(np.stack([5 + 4 * np.cos(angle), 5 + 4 * np.sin(angle)], 1))


# --------------------------------------------------------------------------- references


def cell_volumes(part: Partition) -> np.ndarray:
    corners = part.points[part.simplices]
    return np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1])) / math.factorial(part.n)


def polygon_area(vertices: np.ndarray) -> float:
    centre = vertices.mean(axis=0)
    ordered = vertices[np.argsort(np.arctan2(*(vertices - centre).T[::-1]))]
    x, y = ordered.T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def facet_map(part: Partition) -> dict[tuple[int, ...], list[tuple[int, int]]]:
    faces: dict[tuple[int, ...], list[tuple[int, int]]] = defaultdict(list)
    for c, simplex in enumerate(part.simplices.tolist()):
        for i in range(len(simplex)):
            faces[tuple(sorted(simplex[:i] + simplex[i + 1 :]))].append((c, i))
    return faces


def assert_conforming(part: Partition, workspace: Polytope) -> None:
    """Each facet bounds one cell (then it lies on ∂W) or two cells on opposite sides."""
    tol = 10 * workspace.tol
    for facet, owners in facet_map(part).items():
        verts = part.points[list(facet)]
        assert len(owners) <= 2
        if len(owners) == 1:
            c, i = owners[0]
            assert part.neighbours[c, i] == -1
            on_plane = np.abs(verts @ workspace.A.T - workspace.b) <= tol
            assert on_plane.all(axis=0).any(), f"boundary facet {facet} not on the workspace"
        else:
            (c, i), (e, j) = owners
            assert part.neighbours[c, i] == e and part.neighbours[e, j] == c
            normal = np.linalg.svd(verts[1:] - verts[0])[2][-1]
            side_c = (part.points[part.simplices[c, i]] - verts[0]) @ normal
            side_e = (part.points[part.simplices[e, j]] - verts[0]) @ normal
            assert side_c * side_e < 0, f"cells {c} and {e} fold over facet {facet}"


def barycentric_all(part: Partition, x: np.ndarray) -> np.ndarray:
    """Barycentric coordinates of one point in every cell, shape (C, n+1), by direct solves."""
    corners = part.points[part.simplices]
    system = np.concatenate(
        [np.transpose(corners, (0, 2, 1)), np.ones((part.n_cells, 1, part.n + 1))], axis=1
    )
    rhs = np.broadcast_to(np.append(x, 1.0), (part.n_cells, part.n + 1))
    return np.linalg.solve(system, rhs[..., None])[..., 0]


def interiors_meet(cell: np.ndarray, region: Polytope) -> bool:
    """LP: is there a point with barycentric coordinates >= t inside A x <= b - t, t > 0?"""
    k = len(cell)
    cost = np.zeros(k + 1)
    cost[-1] = -1.0
    a_ub = np.vstack(
        [
            np.hstack([-np.eye(k), np.ones((k, 1))]),
            np.hstack([region.A @ cell.T, np.ones((len(region.A), 1))]),
        ]
    )
    b_ub = np.concatenate([np.zeros(k), region.b])
    res = linprog(
        cost,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=np.append(np.ones(k), 0.0)[None],
        b_eq=[1.0],
        bounds=[(None, None)] * k + [(None, 1.0)],
        method="highs",
    )
    return bool(res.status == 0 and -res.fun > 1e-7)


def assert_labels_exact(
    part: Partition, regions: dict[str, Polytope], tol: float, *, use_lp: bool = True
) -> None:
    corners = part.points[part.simplices]
    centres = corners.mean(axis=1)
    for name, region in regions.items():
        labelled = np.array([name in lab for lab in part.labels], dtype=bool)
        dist = corners @ region.A.T - region.b  # (C, n+1, k)
        vertices_in = (dist <= tol).all(axis=(1, 2))
        np.testing.assert_array_equal(labelled & ~vertices_in, False)
        assert region.contains(centres[labelled], tol=tol).all()
        assert not region.contains(centres[~labelled], tol=-tol).any()
        separated = (dist.min(axis=1) >= -tol).any(axis=1)
        far = (
            (corners.min(axis=1) > region.bbox[:, 1] + tol)
            | (corners.max(axis=1) < region.bbox[:, 0] - tol)
        ).any(axis=1)
        unclear = np.flatnonzero(~labelled & ~separated & ~far)
        if use_lp:
            for c in unclear:
                assert not interiors_meet(corners[c], region), f"cell {c} straddles {name}"
        else:
            assert unclear.size == 0 or all(
                not interiors_meet(corners[c], region) for c in unclear[:20]
            )


def sample_inside(poly: Polytope, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(poly.bbox[:, 0], poly.bbox[:, 1], size=(count * 4, poly.n))
    return pts[poly.contains(pts, tol=0.0)][:count]


# --------------------------------------------------------------------------- fixed scenes

SCENES = {"2d": (scene_2d, 0.6), "3d": (scene_3d, 0.7), "pentagon": (None, 0.8)}


@pytest.fixture(scope="module", params=sorted(SCENES))
def built(request: pytest.FixtureRequest) -> tuple[Partition, Polytope, dict, float]:
    make, size = SCENES[request.param]
    if make is None:
        workspace = pentagon()
        regions = {
            "tri": Polytope.from_vertices([[4, 4], [7, 4.5], [5, 7]]),
            "out": box([[0.0, 2.0], [0.0, 2.0]]),
        }
    else:
        workspace, regions = make()
    return build_partition(workspace, regions, max_cell_size=size), workspace, regions, size


def test_cells_cover_the_workspace_by_volume(built: tuple) -> None:
    part, workspace, _, _ = built
    expected = workspace.volume if workspace.n == 3 else polygon_area(workspace.vertices)
    assert cell_volumes(part).sum() == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(part.volumes, cell_volumes(part), rtol=1e-12)


def test_mesh_is_conforming(built: tuple) -> None:
    part, workspace, _, _ = built
    assert_conforming(part, workspace)
    assert check_conforming(part, workspace).ok


def test_interiors_are_disjoint_and_cover(built: tuple) -> None:
    part, workspace, _, _ = built
    for x in sample_inside(workspace, 150, seed=1):
        lam = barycentric_all(part, x)
        assert (lam.min(axis=1) > 1e-9).sum() <= 1
        assert (lam.min(axis=1) >= -1e-9).sum() >= 1


def test_labels_are_exact(built: tuple) -> None:
    part, workspace, regions, _ = built
    assert_labels_exact(part, regions, 10 * workspace.tol)
    assert part.region_names == tuple(regions)


def test_cells_fit_in_a_cube_of_max_cell_size(built: tuple) -> None:
    part, _, _, size = built
    corners = part.points[part.simplices]
    assert (np.ptp(corners, axis=1) <= size + 1e-12).all()


def test_facet_planes_are_the_outward_facets(built: tuple) -> None:
    part, _, _, _ = built
    planes = part.facet_planes()
    corners = part.points[part.simplices]
    np.testing.assert_allclose(np.linalg.norm(planes.normals, axis=2), 1.0, atol=1e-12)
    for i in range(part.n + 1):
        others = [j for j in range(part.n + 1) if j != i]
        on = np.einsum("cvn,cn->cv", corners[:, others], planes.normals[:, i])
        np.testing.assert_allclose(on, planes.offsets[:, i, None] * np.ones(part.n), atol=1e-9)
        apex = np.einsum("cn,cn->c", corners[:, i], planes.normals[:, i])
        assert (apex < planes.offsets[:, i]).all()
    c = part.n_cells // 2
    np.testing.assert_array_equal(part.facet_vertices(c, 0), corners[c, 1:])


def test_locate_finds_the_lowest_containing_cell(built: tuple) -> None:
    part, workspace, _, _ = built
    pts = sample_inside(workspace, 80, seed=2)
    # points on shared facets: midpoints of some interior facets
    cells, local = np.nonzero(part.neighbours >= 0)
    picks = np.random.default_rng(3).choice(len(cells), size=20, replace=False)
    mids = np.array([part.facet_vertices(int(cells[p]), int(local[p])).mean(axis=0) for p in picks])
    pts = np.vstack([pts, mids, part.points[:10]])
    found = part.locate(pts)
    for x, cell in zip(pts, found, strict=True):
        containing = np.flatnonzero(barycentric_all(part, x).min(axis=1) >= -1e-10)
        assert cell == containing.min()
    assert part.locate(pts[0]) == found[0]
    far = workspace.bbox[:, 1] + 1.0
    assert part.locate(far) == -1
    assert part.locate(np.full(part.n, np.nan)) == -1


def test_cells_with_matches_the_labels(built: tuple) -> None:
    part, _, regions, _ = built
    for name in regions:
        expected = [c for c, lab in enumerate(part.labels) if name in lab]
        assert part.cells_with(name).tolist() == expected
    with pytest.raises(GeometryError, match="no region named 'nowhere'"):
        part.cells_with("nowhere")


def test_partition_is_deterministic(built: tuple) -> None:
    part, workspace, regions, size = built
    again = build_partition(workspace, regions, max_cell_size=size)
    np.testing.assert_array_equal(part.points, again.points)
    np.testing.assert_array_equal(part.simplices, again.simplices)
    assert part.labels == again.labels
    np.testing.assert_array_equal(part.neighbours, again.neighbours)


def test_arrays_are_read_only(built: tuple) -> None:
    part, _, _, _ = built
    for arr in (part.points, part.simplices, part.neighbours, part.volumes, part.centres):
        with pytest.raises(ValueError):
            arr[0] = 0


# --------------------------------------------------------------------------- special layouts


@pytest.mark.parametrize(
    "regions",
    [
        {"grid": box([[2, 4], [2, 6]])},  # facets on grid lines
        {"same": box([[0, 8], [0, 8]])},  # the workspace itself
        {"outside": box([[20, 21], [20, 21]])},
        {"around": box([[-5, 20], [-5, 20]])},
        {"x": box([[1, 5], [1, 5]]), "y": box([[1, 5], [1, 5]])},  # identical regions
        {"near": box([[1 + 1e-10, 3], [1, 3 - 1e-11]])},  # facets within tol of grid lines
        {"tiny": box([[3.3, 3.31], [4.1, 4.1002]])},
    ],
)
def test_special_region_layouts(regions: dict[str, Polytope]) -> None:
    workspace = box([[0, 8], [0, 8]])
    part = build_partition(workspace, regions, max_cell_size=1.0)
    assert cell_volumes(part).sum() == pytest.approx(64.0, rel=1e-9)
    assert_conforming(part, workspace)
    assert_labels_exact(part, regions, 10 * workspace.tol)
    for name, region in regions.items():
        inside = region.contains(part.centres, tol=0.0)
        got = part.volumes[part.cells_with(name)].sum()
        clipped = np.prod(np.clip(region.bbox[:, 1], 0, 8) - np.clip(region.bbox[:, 0], 0, 8))
        assert got == pytest.approx(clipped, rel=1e-9, abs=1e-12)
        assert inside.sum() == len(part.cells_with(name))


def test_four_dimensional_boxes() -> None:
    workspace = box([[0, 2]] * 4)
    regions = {"r": box([[0.3, 1.2], [0.5, 2.0], [0.0, 0.7], [1.1, 1.9]])}
    part = build_partition(workspace, regions, max_cell_size=1.0)
    assert cell_volumes(part).sum() == pytest.approx(16.0, rel=1e-9)
    assert_conforming(part, workspace)
    assert part.volumes[part.cells_with("r")].sum() == pytest.approx(
        0.9 * 1.5 * 0.7 * 0.8, rel=1e-9
    )


# --------------------------------------------------------------------------- random instances


def random_region(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> Polytope:
    """The hull of a few normal points around a point near the box ``[lo, hi]``."""
    n = lo.size
    centre = rng.uniform(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
    spread = rng.uniform(0.1, 0.4) * (hi - lo).min()
    return Polytope.from_vertices(
        centre + spread * rng.normal(size=(int(rng.integers(n + 1, 10)), n))
    )


@settings(max_examples=150)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([2, 2, 3]), fraction=st.floats(0.15, 0.45))
def test_random_instances(seed: int, n: int, fraction: float) -> None:
    rng = np.random.default_rng(seed)
    if rng.uniform() < 0.5:
        workspace = box([[0, float(rng.uniform(2, 6))] for _ in range(n)])
    else:
        workspace = random_region(rng, np.zeros(n), np.full(n, 12.0))
        assume(workspace.chebyshev_radius > 0.3)
    lo, hi = workspace.bbox[:, 0], workspace.bbox[:, 1]
    regions = {}
    for k in range(int(rng.integers(1, 4 if n == 2 else 3))):
        region = random_region(rng, lo, hi)
        assume(region.chebyshev_radius > 0.02 * (hi - lo).min())
        regions[f"r{k}"] = region
    size = fraction * float((hi - lo).min())
    part = build_partition(workspace, regions, max_cell_size=size, max_cells=200_000)
    expected = workspace.volume if n == 3 else polygon_area(workspace.vertices)
    assert cell_volumes(part).sum() == pytest.approx(expected, rel=1e-9)
    assert_conforming(part, workspace)
    assert_labels_exact(part, regions, 10 * workspace.tol, use_lp=n == 2)
    assert (np.ptp(part.points[part.simplices], axis=1) <= size + 1e-12).all()
    for name, region in regions.items():  # label volume = volume of region ∩ workspace
        clipped = (
            Polytope(
                A=np.vstack([region.A, workspace.A]), b=np.concatenate([region.b, workspace.b])
            )
            if _meet(region, workspace)
            else None
        )
        got = part.volumes[part.cells_with(name)].sum()
        assert got == pytest.approx(0.0 if clipped is None else clipped.volume, rel=1e-8, abs=1e-9)


def test_tiny_features_give_a_clear_error_or_a_valid_mesh() -> None:
    # a 3-D hull with two vertices 1e-5 apart, far below the cell size
    pts = np.array(
        [
            [1, 1, 1],
            [2, 1.1, 0.9],
            [1.2, 2, 1.1],
            [1.1, 1.2, 2],
            [2, 2, 2],
            [2, 2 + 1e-5, 2 - 1e-5],
            [1.5, 0.8, 1.6],
        ]
    )
    region = Polytope.from_vertices(pts)
    workspace = box([[0, 3]] * 3)
    try:
        part = build_partition(workspace, {"r": region}, max_cell_size=0.8)
    except GeometryError as exc:
        assert "numerically flat cell" in str(exc) and "max_cell_size" in str(exc)
    else:
        assert cell_volumes(part).sum() == pytest.approx(27.0, rel=1e-9)
        assert_conforming(part, workspace)
        assert part.volumes[part.cells_with("r")].sum() == pytest.approx(region.volume, rel=1e-8)


def _meet(a: Polytope, b: Polytope) -> bool:
    try:
        Polytope(A=np.vstack([a.A, b.A]), b=np.concatenate([a.b, b.b]))
    except EmptyRegionError:
        return False
    return True


# --------------------------------------------------------------------------- errors


def test_cell_limit_names_the_parameters() -> None:
    with pytest.raises(PartitionLimitError, match=r"max_cells=100.*max_cell_size \(now 0\.1\)"):
        build_partition(box([[0, 10], [0, 10]]), {}, max_cell_size=0.1, max_cells=100)
    grid_only = build_partition(box([[0, 4], [0, 4]]), {}, max_cell_size=0.5).n_cells
    with pytest.raises(PartitionLimitError, match=f"region 'r' gave .* max_cells={grid_only}"):
        build_partition(
            box([[0, 4], [0, 4]]),
            {"r": expand(Ball(center=[2, 2], radius=1), 0.1)},
            max_cell_size=0.5,
            max_cells=grid_only,
        )


@pytest.mark.parametrize(
    ("workspace", "regions", "kwargs", "error", "match"),
    [
        (box([[0, 1], [0, 1]]), {"r": box([[0, 1]] * 3)}, {}, DimensionError, "'r' is 3-D"),
        (
            box([[0, 1], [0, 1]]),
            {"r": Ball(center=[0.5, 0.5], radius=0.2)},
            {},
            GeometryError,
            "is a Ball",
        ),
        (box([[0, 1], [0, 1]]), [box([[0, 1], [0, 1]])], {}, GeometryError, "mapping"),
        (box([[0, 1], [0, 1]]), {3: box([[0, 1], [0, 1]])}, {}, GeometryError, "not a string"),
        (Ball(center=[0, 0], radius=1), {}, {}, GeometryError, "workspace is a Ball"),
        (box([[0, 1], [0, 1]]), {}, {"max_cell_size": 0.0}, GeometryError, "max_cell_size=0"),
        (box([[0, 1], [0, 1]]), {}, {"max_cell_size": np.nan}, GeometryError, "max_cell_size"),
        (box([[0, 1], [0, 1]]), {}, {"max_cell_size": "x"}, GeometryError, "not a number"),
        (box([[0, 1], [0, 1]]), {}, {"max_cells": 0}, GeometryError, "max_cells=0"),
        (box([[0, 1], [0, 1]]), {}, {"max_cells": True}, GeometryError, "max_cells=True"),
    ],
)
def test_bad_partition_input(
    workspace: object, regions: object, kwargs: dict, error: type, match: str
) -> None:
    options = {"max_cell_size": 0.5, **kwargs}
    with pytest.raises(error, match=match):
        build_partition(workspace, regions, **options)


SQUARE = {
    "points": [[0, 0], [1, 0], [0, 1], [1, 1]],
    "simplices": [[0, 1, 2], [1, 3, 2]],
    "labels": [set(), set()],
    "region_names": [],
}


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"points": [[0, 0], [1, 0], [0, np.nan], [1, 1]]}, GeometryError, "NaN or inf"),
        ({"points": [[0], [1], [2], [3]], "simplices": [[0, 1]] * 2}, DimensionError, "n >= 2"),
        ({"simplices": [[0, 1, 2, 3]]}, DimensionError, "give \\(C, 3\\)"),
        ({"simplices": [[0, 1, 7], [1, 3, 2]]}, GeometryError, "outside 0..3"),
        ({"simplices": [[0.5, 1, 2], [1, 3, 2]]}, GeometryError, "integer"),
        ({"points": [[0, 0], [1, 0], [2, 0], [1, 1]]}, GeometryError, "cell 0 .* degenerate"),
        (
            {"simplices": [[0, 1, 2], [1, 3, 2], [2, 1, 3]], "labels": [set()] * 3},
            GeometryError,
            "share the facet",
        ),
        ({"labels": [{"a"}, set()]}, GeometryError, "names \\['a'\\]"),
        ({"labels": [set()]}, GeometryError, "1 labels for 2 cells"),
        ({"region_names": ["a", "a"]}, GeometryError, "distinct"),
    ],
)
def test_bad_partition_data(changes: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        Partition(**{**SQUARE, **changes})


def test_check_conforming_reports_hanging_vertices_and_folds() -> None:
    # the unit square: one triangle on the left, two on the right meeting at (0.5, 0.5),
    # a vertex hanging on the left triangle's hypotenuse
    hanging = Partition(
        points=[[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]],
        simplices=[[0, 1, 2], [1, 3, 4], [4, 3, 2]],
        labels=[set()] * 3,
        region_names=[],
    )
    report = check_conforming(hanging, box([[0, 1], [0, 1]]))
    assert not report.ok and len(report.stray_boundary_facets) == 3
    assert report.volume_gap == pytest.approx(0.0, abs=1e-12)
    folded = Partition(
        points=[[0, 0], [1, 0], [0, 1], [0.8, 0.8]],
        simplices=[[0, 1, 2], [1, 2, 3]],
        labels=[set()] * 2,
        region_names=[],
    )
    assert folded.neighbours.tolist() == [[1, -1, -1], [-1, -1, 0]]
    folded_on_itself = Partition(
        points=[[0, 0], [1, 0], [0, 1], [0.2, 0.2]],
        simplices=[[0, 1, 2], [1, 2, 3]],
        labels=[set()] * 2,
        region_names=[],
    )
    assert len(check_conforming(folded_on_itself).folded_facets) == 2
    assert check_conforming(folded).folded_facets.size == 0


def test_region_names_keep_mapping_order_and_labels_are_shared_sets() -> None:
    workspace, regions = scene_2d()
    part = build_partition(workspace, dict(reversed(list(regions.items()))), max_cell_size=1.5)
    assert part.region_names == tuple(reversed(list(regions)))
    by_value = {}
    for lab in part.labels:
        by_value.setdefault(lab, lab)
        assert by_value[lab] is lab  # one frozenset object per distinct label
    assert all(isinstance(lab, frozenset) for lab in part.labels)
    assert set(itertools.chain.from_iterable(part.labels)) <= set(regions)
