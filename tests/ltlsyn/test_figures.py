from ltlsyn.io.model import model_from_dict

"""Figures: what is drawn, checked on the rendered pixels."""


def test_the_tube_of_a_loop_leaves_its_inside_unpainted():
    """Rendered, not asserted on the geometry: the pixel at the loop's centre stays white."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ltlsyn.figures import tube_patches

    t = np.linspace(0, 2 * np.pi, 400)
    loop = np.c_[np.cos(t), np.sin(t)]
    fig = Figure(figsize=(2, 2), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-1.5, 1.5)
    ax.axis("off")
    for patch in tube_patches([loop], 0.2, facecolor="black"):
        ax.add_patch(patch)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[:, :, :3]
    centre = image[100, 100]
    on_the_loop = image[100, 100 + int(100 / 1.5)]  # x = 1
    assert centre.min() > 250 and on_the_loop.max() < 5


def test_a_3d_workspace_projects_to_simple_polygons():
    """No bow-ties: every drawn polygon of the 3-D model is simple and is its region's shadow."""
    import numpy as np
    import shapely
    from matplotlib.patches import Polygon

    import ltlsyn
    from ltlsyn.figures import plot_workspace

    problem = ltlsyn.load_problem("models/single_integrator_3d.toml")
    fig = plot_workspace(problem)
    polygons = [p for p in fig.axes[0].patches if isinstance(p, Polygon)]
    assert polygons
    drawn = [
        problem.workspace,
        problem.contracted_workspace(),
        *problem.regions.values(),
        *problem.robust_regions().values(),
    ]
    shadows = [
        shapely.MultiPoint([tuple(v) for v in np.asarray(r.vertices)[:, :2]]).convex_hull
        for r in drawn
        if hasattr(r, "vertices")
    ]
    for patch in polygons:
        shape = shapely.Polygon(patch.get_xy())
        assert shape.is_valid  # a bow-tie is not
        assert any(shape.symmetric_difference(s).area < 1e-9 for s in shadows)


def test_the_plots_draw_into_given_axes_with_the_partition_layer():
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure

    import ltlsyn
    from ltlsyn.figures import plot_events, plot_workspace

    sol = ltlsyn.solve(ltlsyn.load_problem("models/reach_avoid_affine.toml"), baseline=False)
    fig = Figure()
    left, right = fig.subplots(1, 2)
    part = sol.abstraction.partition
    cells = sol.planning.plan_cells()
    assert plot_workspace(sol.problem, sol.run, ax=left, partition=part, cells=cells) is fig
    assert plot_events(sol.run, ax=right) is fig
    (mesh,) = [c for c in left.collections if isinstance(c, LineCollection)]
    assert len(mesh.get_segments()) == 3 * part.n_cells
    (filled,) = [c for c in left.collections if isinstance(c, PolyCollection)]
    assert len(filled.get_paths()) == len(cells)
    assert len(fig.axes) == 2


def test_the_axes_carry_the_models_state_names():
    import copy

    from ltlsyn.figures import plot_workspace
    from ltlsyn.io.convert import problem_from_model
    from tests.ltlsyn.io.test_model import BASE

    data = copy.deepcopy(BASE)
    data["dynamics"]["state_names"] = ["position", "velocity"]
    named = problem_from_model(model_from_dict(data))
    plain = problem_from_model(model_from_dict(BASE))
    ax = plot_workspace(named).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("position", "velocity")
    ax = plot_workspace(plain).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("$x_{1}$", "$x_{2}$")
    assert plain.axis_names == ("x1", "x2") and named.state_names == ("position", "velocity")
