"""Figures of a solved problem, drawn headless with matplotlib (no pyplot state).

The paper's figures, for any model:

- :func:`plot_workspace` — the workspace with the original regions (solid) and
  their robust versions (dashed: contracted where a region must be entered,
  expanded where it must be avoided), the reference and the event-triggered
  trajectories, and the ε-tube around the reference (Figures 3 and 4);
- :func:`plot_events` — the triggering instants over time, with the time since
  the previous sample (Figure 5);
- :func:`plot_errors` — the components of the error between the reference and
  the event-triggered trajectory over time, events marked (Figure 2).

Each returns a :class:`matplotlib.figure.Figure`; :func:`save_figures` writes them
as PNG files through anything with ``write_with(name, writer)`` (a
:class:`FileSink`, e.g. :class:`ltlsyn.io.OutputDir`, which writes atomically).
Plotting is kept out of the algorithms: these functions only read a problem and a
run.  This module is the only one that imports matplotlib.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import shapely
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, PathPatch, Polygon
from matplotlib.path import Path as MplPath
from shapely.geometry import LineString, Point
from shapely.geometry.polygon import orient

from abstraction.geometry.regions import Ball
from ltlsyn.execution.runs import Run
from ltlsyn.execution.tube import coordinates_for
from ltlsyn.problem import Problem

__all__ = [
    "plot_workspace",
    "plot_events",
    "plot_errors",
    "plot_reachability",
    "save_figures",
    "save_reachability",
    "tube_patches",
    "projected_outline",
    "FIGURES",
    "FileSink",
    "PAPER_STYLE",
    "paper_style",
]


class FileSink(Protocol):
    """Where figures are written: ``write_with(name, writer)`` calls ``writer(path)``."""

    def write_with(self, name: str, writer: Callable[[Any], None]) -> Any: ...  # noqa: D102


#: The files :func:`save_figures` writes.
FIGURES = ("workspace.png", "events.png", "errors.png")

_REF, _ET, _TUBE = "#1f5fbf", "#d62728", "#2ca02c"


#: Settings that make the figures look like a paper's (serif text, sizes for a
#: one-column figure, thin lines, vector-friendly output); see :func:`paper_style`.
PAPER_STYLE: dict[str, Any] = {
    "font.family": "serif",
    "font.serif": ["DejaVu Serif", "Times New Roman", "Times"],
    "mathtext.fontset": "dejavuserif",
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "legend.fontsize": 7.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "lines.linewidth": 0.9,
    "axes.linewidth": 0.6,
    "savefig.dpi": 300,
    "pdf.fonttype": 42,  # TrueType in PDFs: editable text, accepted by publishers
    "ps.fonttype": 42,
}


def paper_style() -> Any:
    """A context in which new figures take :data:`PAPER_STYLE` (``matplotlib.rc_context``).

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/paper_example2.toml")
    >>> with paper_style():
    ...     fig = plot_workspace(problem)
    >>> fig.axes[0].xaxis.label.get_fontsize(), fig.axes[0].xaxis.label.get_family()
    (8.0, ['serif'])
    """
    import matplotlib

    style: Any = PAPER_STYLE  # (matplotlib types its keys as literals)
    return matplotlib.rc_context(style)


def _legs(times: np.ndarray) -> list[slice]:
    """Index ranges between the repeated times that mark a law switch (reference restart)."""
    cuts = np.flatnonzero(np.diff(times) <= 0) + 1
    edges = [0, *cuts.tolist(), times.size]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b - a >= 1]


def projected_outline(vertices: Any) -> np.ndarray:
    """The outline of a polytope's projection on ``x₁, x₂``: the hull of its projected vertices.

    In 2-D that is the polygon itself; in 3-D drawing the vertices in their order
    would draw a box as a bow-tie, so the convex hull (counter-clockwise) is taken.

    Examples
    --------
    >>> from abstraction.geometry import box
    >>> projected_outline(box([[0, 1], [0, 2], [0, 3]]).vertices).tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]]
    """
    pts = np.unique(np.round(np.asarray(vertices, dtype=float)[:, :2], 12), axis=0)
    if len(pts) < 3:
        return pts
    hull = shapely.MultiPoint([tuple(p) for p in pts]).convex_hull
    if hull.geom_type != "Polygon":
        return pts
    ring = np.asarray(orient(hull, sign=1.0).exterior.coords)[:-1]
    start = int(np.lexsort((ring[:, 1], ring[:, 0]))[0])  # from the lowest-left vertex
    return np.roll(ring, -start, axis=0)


def _draw_polytope(ax: Any, region: Any, **style: Any) -> None:
    verts = projected_outline(region.vertices)
    if verts.shape[0] >= 3:
        ax.add_patch(Polygon(verts, closed=True, **style))


def _draw_region(ax: Any, region: Any, **style: Any) -> None:
    if isinstance(region, Ball):
        cx, cy = np.asarray(region.center, dtype=float)[:2]
        ax.add_patch(Circle((float(cx), float(cy)), region.radius, **style))
    else:
        _draw_polytope(ax, region, **style)


def _figure_and_axes(ax: Any, size: tuple[float, float]) -> tuple[Any, Any]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def _draw_partition(ax: Any, partition: Any, cells: Any, colour: str = "#ffe08a") -> None:
    """The partition's cell edges (light), and ``cells`` filled (a 2-D partition only)."""
    from matplotlib.collections import LineCollection, PolyCollection

    if partition.n != 2:
        return
    corners = partition.points[partition.simplices]  # (C, 3, 2)
    edges = np.concatenate([corners[:, [0, 1]], corners[:, [1, 2]], corners[:, [2, 0]]])
    ax.add_collection(LineCollection(list(edges), colors="#b0b0b0", linewidths=0.3, zorder=0))
    chosen = np.asarray(list(cells), dtype=np.int64)
    if chosen.size:
        ax.add_collection(
            PolyCollection(corners[chosen], facecolors=colour, edgecolors="none", zorder=0)
        )


def tube_patches(paths: list[np.ndarray], eps: float, **style: Any) -> list[PathPatch]:
    """The ε-neighbourhood of the reference's paths, as patches that keep their holes.

    All pieces are buffered and united at once (``shapely.union_all``); each
    polygon becomes one compound path, exterior and interiors, so the area a loop
    encloses stays unpainted.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 200)
    >>> loop = np.c_[np.cos(t), np.sin(t)]
    >>> (patch,) = tube_patches([loop], 0.1)
    >>> len(patch.get_path().to_polygons())  # the outer ring and the hole
    2
    """
    pieces = [
        (LineString(p) if len(p) > 1 else Point(p[0])).buffer(eps, quad_segs=16)
        for p in paths
        if len(p)
    ]
    if not pieces:
        return []
    tube = shapely.union_all(pieces)
    patches = []
    for part in getattr(tube, "geoms", [tube]):
        poly = orient(part, sign=1.0)  # holes wound against the exterior: the fill skips them
        rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
        path = MplPath.make_compound_path(*(MplPath(r, closed=True) for r in rings))
        patches.append(PathPatch(path, edgecolor="none", **style))
    return patches


def plot_workspace(
    problem: Problem,
    run: Run | None = None,
    *,
    ax: Any = None,
    partition: Any = None,
    cells: Any = (),
) -> Figure:
    """The workspace, regions (original solid, robust dashed), trajectories and ε-tube.

    For a 3-D workspace the projection on the first two coordinates is drawn.
    For the unicycle the tube is about the look-ahead point (where the paper's
    bound holds); the robot's centre is drawn too.

    Parameters
    ----------
    problem : Problem
    run : Run, optional
    ax : matplotlib Axes, optional
        Draw into these axes (of the caller's figure) instead of a new figure.
    partition : Partition, optional
        Draw its cells' edges as a light layer (a 2-D partition; the cells of
        ``cells`` filled), e.g. ``solution.abstraction.partition``.
    cells : iterable of int
        Cells to fill, e.g. ``solution.planning.plan_cells()``.

    Examples
    --------
    >>> from ltlsyn.io import load_model
    >>> from ltlsyn.io import problem_from_model
    >>> fig = plot_workspace(problem_from_model(load_model("models/paper_example2.toml")))
    >>> len(fig.axes)
    1
    """
    fig, ax = _figure_and_axes(ax, (7.5, 6.0))
    lo, hi = problem.workspace.bbox.T
    if partition is not None:
        _draw_partition(ax, partition, cells)
    _draw_polytope(ax, problem.workspace, fill=False, edgecolor="black", linewidth=1.2)
    _draw_polytope(
        ax,
        problem.contracted_workspace(),
        fill=False,
        edgecolor="grey",
        linestyle=":",
        linewidth=0.8,
    )
    colours = {}
    palette = ["#8c564b", "#9467bd", "#e377c2", "#17becf", "#bcbd22", "#ff7f0e", "#7f7f7f"]
    for k, (name, region) in enumerate(sorted(problem.regions.items())):
        colours[name] = palette[k % len(palette)]
        _draw_region(ax, region, facecolor=colours[name], alpha=0.25, edgecolor=colours[name])
        centre = np.asarray(region.center) if isinstance(region, Ball) else region.chebyshev_centre
        xy = (float(centre[0]), float(centre[1]))
        ax.annotate(name, xy, ha="center", va="center", fontsize=10, weight="bold")
    for atom, poly in sorted(problem.robust_regions().items()):
        name = problem.robust.atoms[atom].region
        _draw_polytope(ax, poly, fill=False, edgecolor=colours[name], linestyle="--", linewidth=1.0)
    if run is not None:
        coords = coordinates_for(problem.dyn)
        ref_tube = np.asarray(coords.map(run.reference))[:, :2]
        et_tube = np.asarray(coords.map(run.states))[:, :2]
        eps = float(problem.eps)
        for patch in tube_patches(
            [ref_tube[leg] for leg in _legs(run.times)], eps, facecolor=_TUBE, alpha=0.25
        ):
            ax.add_patch(patch)
        label_ref, label_et = "reference (continuous feedback)", "event-triggered"
        if coords.name != "state":
            label_ref += f", {coords.name}"
            label_et += f", {coords.name}"
        for i, leg in enumerate(_legs(run.times)):
            ax.plot(*ref_tube[leg].T, color=_REF, lw=1.2, label=label_ref if i == 0 else None)
        ax.plot(*et_tube.T, color=_ET, lw=1.0, ls="--", label=label_et)
        if coords.name != "state":
            ax.plot(
                *np.asarray(run.states)[:, :2].T,
                color="black",
                lw=0.6,
                alpha=0.6,
                label="robot centre (event-triggered)",
            )
        samples = np.asarray(coords.map(run.sample_states))[:, :2]
        ax.plot(*samples.T, "o", ms=2.5, color=_ET, label=f"samples ({run.n_samples})")
        ax.plot(*np.asarray(problem.position(problem.x0))[:2], "k^", ms=7, label="start")
        ax.plot([], [], color=_TUBE, alpha=0.4, lw=6, label=f"ε-tube, ε = {eps:g}")
        # outside the axes: never over the workspace, and no costly "best" placement search
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    ax.set_xlim(lo[0] - 0.02 * (hi[0] - lo[0]), hi[0] + 0.02 * (hi[0] - lo[0]))
    ax.set_ylim(lo[1] - 0.02 * (hi[1] - lo[1]), hi[1] + 0.02 * (hi[1] - lo[1]))
    ax.set_aspect("equal")
    first, second = (_axis_label(name) for name in problem.axis_names[:2])
    ax.set_xlabel(first)
    ax.set_ylabel(second)
    title = f"{problem.name}: {problem.formula.text}"
    if problem.workspace.n > 2:
        title += f"  (projection on {first}, {second})"
    ax.set_title(title, fontsize=10)
    return fig


def plot_reachability(problem: Problem, partition: Any, planning: Any, *, ax: Any = None) -> Figure:
    """Why there is no plan: the partition, the cells the search reaches, where it accepts.

    The cells of the product states reachable from the initial cell, and among them
    those where the automaton could accept.  Drawn for an unrealizable solve
    (``reachability.png``).  In 3-D the reached cells' centres are drawn, projected
    on the first two coordinates.

    Examples
    --------
    >>> import ltlsyn
    >>> problem = ltlsyn.load_problem("models/reach_avoid_affine.toml")
    >>> a = ltlsyn.abstract(problem)
    >>> planning = ltlsyn.plan_problem(problem, a.fts, ltlsyn.robust_automaton(problem))
    >>> len(plot_reachability(problem, a.partition, planning).axes)
    1
    """
    reach, accepting = planning.reachable_cells()
    fig = plot_workspace(problem, ax=ax, partition=partition, cells=reach)
    ax = fig.axes[0] if ax is None else ax
    centres = partition.points[partition.simplices].mean(axis=1)[:, :2]
    if partition.n == 2:
        _draw_partition(ax, partition, accepting, colour="#f28e2b")
    else:
        ax.plot(*centres[list(reach)].T, ".", ms=2, color="#e0b000")
        ax.plot(*centres[list(accepting)].T, ".", ms=3, color="#f28e2b")
    ax.plot(*centres[planning.cell0], "k^", ms=7)
    ax.plot([], [], "s", color="#ffe08a", label=f"reached cells ({len(reach)})")
    ax.plot([], [], "s", color="#f28e2b", label=f"where it could accept ({len(accepting)})")
    ax.plot([], [], "k^", label="initial cell")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    why = planning.unrealizable.reason.value if planning.unrealizable is not None else "planned"
    ax.set_title(f"{problem.name}: no plan ({why})", fontsize=10)
    return fig


def _axis_label(name: str) -> str:
    """``x1`` as ``$x_1$``; a name the model gives, as it is."""
    match = re.fullmatch(r"x(\d+)", name)
    return f"$x_{{{match[1]}}}$" if match else name


def plot_events(run: Run, *, ax: Any = None) -> Figure:
    """Triggering instants over time: each sample at its time, height = time since the last.

    Samples forced by a law switch are drawn apart from triggered ones.  ``ax``: draw
    into the caller's axes.
    """
    fig, ax = _figure_and_axes(ax, (7.5, 3.2))
    times = np.asarray(run.sample_times)
    kinds = np.array(run.sample_kinds)
    gaps = np.diff(times)
    for kind, marker, colour in (("trigger", "o", _ET), ("switch", "s", _REF), ("late", "x", "k")):
        sel = kinds[1:] == kind
        if sel.any():
            ax.vlines(times[1:][sel], 0, gaps[sel], color=colour, lw=0.8)
            ax.plot(
                times[1:][sel],
                gaps[sel],
                marker,
                ms=3,
                color=colour,
                label=f"{kind} ({int(sel.sum())})",
            )
    ax.set_xlabel("time $t$")
    ax.set_ylabel("inter-event time")
    ax.set_title(f"triggering instants: {run.n_events} events ({run.trigger})", fontsize=10)
    if gaps.size:  # outside the axes: no search for the best place, nothing covered
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    return fig


def plot_errors(problem: Problem, run: Run, *, ax: Any = None) -> Figure:
    """Components of ``e = φ(x) − φ(x_e)`` in tube coordinates over time, events marked.

    ``ax``: draw into the caller's axes.
    """
    fig, ax = _figure_and_axes(ax, (7.5, 3.6))
    coords = coordinates_for(problem.dyn)
    err = np.asarray(coords.map(run.reference)) - np.asarray(coords.map(run.states))
    t = np.asarray(run.times)
    for i in range(err.shape[1]):
        ax.plot(t, err[:, i], lw=1.0, label=f"$e_{i + 1}$")
    ax.plot(t, np.asarray(run.tube_errors), color="black", lw=0.8, label=r"$\|e\|$")
    ax.axhline(problem.eps, color=_TUBE, ls="--", lw=1.0, label=f"ε = {problem.eps:g}")
    ax.axhline(-problem.eps, color=_TUBE, ls="--", lw=1.0)
    events = np.asarray(run.event_times)
    if events.size:  # one collection, the full height of the axes
        ax.vlines(events, 0, 1, transform=ax.get_xaxis_transform(), color="grey", lw=0.4, alpha=0.5)
    ax.set_xlabel("time $t$")
    ax.set_ylabel(f"error ({coords.name})")
    ax.set_title(
        f"tube error {run.tube_error:.4g} ≤ ε = {problem.eps:g}; grey: events", fontsize=10
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    return fig


def _png(fig: Figure) -> Any:
    def write(path: Any) -> None:
        FigureCanvasAgg(fig)
        fig.savefig(path, format="png", dpi=130, bbox_inches="tight", pad_inches=0.05)

    return write


def save_figures(problem: Problem, run: Run, out: FileSink) -> list[str]:
    """Write :data:`FIGURES` for a problem and its run into the output directory ``out``."""
    figures = {
        "workspace.png": plot_workspace(problem, run),
        "events.png": plot_events(run),
        "errors.png": plot_errors(problem, run),
    }
    for name, fig in figures.items():
        out.write_with(name, _png(fig))
    return list(figures)


def save_reachability(problem: Problem, partition: Any, planning: Any, out: FileSink) -> list[str]:
    """Write ``reachability.png`` (:func:`plot_reachability`) into ``out``."""
    out.write_with("reachability.png", _png(plot_reachability(problem, partition, planning)))
    return ["reachability.png"]
