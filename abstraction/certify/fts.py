"""The finite transition system (FTS) of an abstraction.

An :class:`FTS` is plain data: cells as integer states ``0 … n_cells-1``, the
label of each cell (the set of robust region names the cell lies in), and
transitions as parallel integer arrays ``sources`` / ``targets``.  A transition
``c → c'`` of an FTS built by :func:`abstraction.certify.build_fts` carries
the local feedback law that realizes it (``laws[e]``) and a bound on the time it
takes (``time_bounds[e]``, ``inf`` for a self-loop, which is an invariance
law).  An FTS may also be built directly from a labelled graph
(:meth:`FTS.from_edges`), which is what the tests and benchmarks of the discrete
layer do.

Algorithms over an FTS are free functions elsewhere; this module only holds the
data, its validation, and DOT export (:func:`fts_to_dot`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abstraction.exceptions import GeometryError
from abstraction.partition.simplicial import Partition

__all__ = ["FTS", "cell_positions", "fts_to_dot"]


def _frozen_array(values: Any, dtype: Any, name: str) -> np.ndarray:
    arr = np.array(values, dtype=dtype, copy=True)
    if arr.dtype.kind == "f" and np.isnan(arr).any():
        raise GeometryError(f"FTS: {name} holds NaN; give numbers")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, kw_only=True, eq=False)
class FTS:
    """A finite transition system over the cells of a partition.

    Parameters
    ----------
    labels : sequence of frozenset of str
        ``labels[c]`` is the set of (robust) region names cell ``c`` lies in.
    sources, targets : array_like of int
        Transition ``e`` goes from ``sources[e]`` to ``targets[e]``.  A
        self-loop (``sources[e] == targets[e]``) means "can stay forever".
    laws : sequence, optional
        ``laws[e]`` is the local feedback law realizing transition ``e``
        (see :mod:`abstraction.dynamics.laws`); ``None`` for a purely discrete FTS.
    time_bounds : array_like of float, optional
        Upper bound on the time transition ``e`` takes (``inf`` for self-loops).
    centres : array_like, shape (n_cells, n), optional
        A representative point of each cell (its centroid), used for costs
        and for drawing.
    partition : object, optional
        The :class:`abstraction.partition.Partition` the cells come from.

    Examples
    --------
    >>> fts = FTS.from_edges([{"a"}, set()], [(0, 1), (1, 1)])
    >>> fts.n_cells, fts.n_transitions
    (2, 2)
    >>> fts.successors(0).tolist()
    [1]
    """

    labels: tuple[frozenset[str], ...]
    sources: np.ndarray
    targets: np.ndarray
    laws: tuple[Any, ...] | None = None
    time_bounds: np.ndarray | None = None
    centres: np.ndarray | None = None
    partition: Partition | None = None
    _csr: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __repr__(self) -> str:
        loops = int((self.sources == self.targets).sum())
        return f"FTS({self.n_cells} cells, {self.n_transitions} transitions, {loops} self-loops)"

    def to_networkx(self) -> Any:
        """The FTS as a ``networkx.MultiDiGraph`` of cells and certified transitions.

        Nodes are cells (``labels``: the robust atoms, sorted; ``center`` with cell
        centres), edges transitions (key: the transition id; ``self_loop``;
        ``time_bound`` when known).

        Examples
        --------
        >>> g = FTS.from_edges([{"a"}, set()], [(0, 1), (1, 1)]).to_networkx()
        >>> sorted(g.edges(keys=True)), g.nodes[0]["labels"]
        ([(0, 1, 0), (1, 1, 1)], ['a'])
        """
        import networkx as nx  # type: ignore[import-untyped]

        g = nx.MultiDiGraph(name="fts")
        centres = self.centres
        for c in range(self.n_cells):
            attrs: dict[str, object] = {"labels": sorted(self.labels[c])}
            if centres is not None:
                attrs["center"] = tuple(float(v) for v in centres[c])
            g.add_node(c, **attrs)
        bounds = self.time_bounds
        pairs = zip(self.sources.tolist(), self.targets.tolist(), strict=True)
        for k, (s, t) in enumerate(pairs):
            edge: dict[str, object] = {"self_loop": s == t}
            if bounds is not None:
                edge["time_bound"] = float(bounds[k])
            g.add_edge(s, t, key=k, **edge)
        return g

    def __post_init__(self) -> None:
        labels = tuple(frozenset(lab) for lab in self.labels)
        for c, lab in enumerate(labels):
            for name in lab:
                if not isinstance(name, str):
                    raise GeometryError(
                        f"FTS: label of cell {c} holds {name!r}, not a region name; "
                        "labels are sets of strings"
                    )
        object.__setattr__(self, "labels", labels)
        n = len(labels)
        src = np.asarray(self.sources)
        dst = np.asarray(self.targets)
        if src.shape != dst.shape or src.ndim != 1:
            raise GeometryError(
                f"FTS: sources {src.shape} and targets {dst.shape} must be 1-D of equal length"
            )
        if src.size and (src.min() < 0 or dst.min() < 0 or src.max() >= n or dst.max() >= n):
            raise GeometryError(
                f"FTS: a transition names a cell outside 0..{n - 1}; check sources/targets"
            )
        object.__setattr__(self, "sources", _frozen_array(src, np.int64, "sources"))
        object.__setattr__(self, "targets", _frozen_array(dst, np.int64, "targets"))
        if self.laws is not None:
            laws = tuple(self.laws)
            if len(laws) != src.size:
                raise GeometryError(
                    f"FTS: {len(laws)} laws for {src.size} transitions; give one law per transition"
                )
            object.__setattr__(self, "laws", laws)
        if self.time_bounds is not None:
            tb = _frozen_array(self.time_bounds, float, "time_bounds")
            if tb.shape != src.shape:
                raise GeometryError("FTS: give one time bound per transition")
            object.__setattr__(self, "time_bounds", tb)
        if self.centres is not None:
            cen = _frozen_array(self.centres, float, "centres")
            if cen.ndim != 2 or cen.shape[0] != n:
                raise GeometryError(
                    f"FTS: centres has shape {cen.shape}; expected ({n}, dimension)"
                )
            object.__setattr__(self, "centres", cen)
        order = np.argsort(self.sources, kind="stable")
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(self.sources, minlength=n), out=indptr[1:])
        order.flags.writeable = False
        indptr.flags.writeable = False
        object.__setattr__(self, "_csr", (indptr, order))

    @classmethod
    def from_edges(
        cls,
        labels: Sequence[Iterable[str]],
        edges: Iterable[tuple[int, int]],
        *,
        centres: Any = None,
    ) -> FTS:
        """Build a discrete FTS (no laws) from labels and ``(source, target)`` pairs."""
        pairs = np.array(list(edges), dtype=np.int64).reshape(-1, 2)
        return cls(
            labels=tuple(frozenset(lab) for lab in labels),
            sources=pairs[:, 0],
            targets=pairs[:, 1],
            centres=centres,
        )

    @property
    def n_cells(self) -> int:
        """Number of cells (states)."""
        return len(self.labels)

    @property
    def n_transitions(self) -> int:
        """Number of transitions, self-loops included."""
        return int(self.sources.size)

    @property
    def csr(self) -> tuple[np.ndarray, np.ndarray]:
        """Out-edges in CSR form: ``order[indptr[c]:indptr[c+1]]`` are the transitions of ``c``."""
        return self._csr

    def out_transitions(self, cell: int) -> np.ndarray:
        """Indices of the transitions leaving ``cell``."""
        indptr, order = self._csr
        return order[indptr[cell] : indptr[cell + 1]]

    def successors(self, cell: int) -> np.ndarray:
        """Target cells of the transitions leaving ``cell``."""
        return self.targets[self.out_transitions(cell)]

    def transition(self, source: int, target: int) -> int:
        """Index of the transition ``source → target``; ``KeyError`` if there is none."""
        out = self.out_transitions(source)
        hit = out[self.targets[out] == target]
        if hit.size == 0:
            raise KeyError(f"no transition {source} -> {target}")
        return int(hit[0])

    def cell_of(self, x: Any) -> int:
        """Index of the cell containing the state ``x`` (needs a partition).

        Raises
        ------
        GeometryError
            When the FTS has no partition, or ``x`` lies in no cell.
        """
        if self.partition is None:
            raise GeometryError("FTS.cell_of: this FTS has no partition to locate states in")
        cell = int(self.partition.locate(x))
        if cell < 0:
            raise GeometryError(
                f"FTS.cell_of: state {np.asarray(x).tolist()} lies in no cell of the partition "
                "(outside the ε-contracted workspace?)"
            )
        return cell


def _dot_id(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def fts_to_dot(fts: FTS, *, name: str = "fts", highlight: Iterable[int] = ()) -> str:
    """DOT text of an FTS: one node per cell (id and label), one edge per transition.

    With cell centres, every node carries its position (``pos``, in points; the
    first two coordinates), so ``neato -n2 -Tsvg fts.dot -o fts.svg`` draws the
    cells where they are without a layout search; ``dot`` still works, slowly.

    Parameters
    ----------
    fts : FTS
        The transition system.
    name : str
        Graph name.
    highlight : iterable of int
        Cells drawn filled (e.g. the cells of a plan).

    Examples
    --------
    >>> print(fts_to_dot(FTS.from_edges([{"a"}, set()], [(0, 1)])))  # doctest: +ELLIPSIS
    digraph "fts" {
    ...
    """
    marked = set(int(c) for c in highlight)
    pos = cell_positions(fts)
    lines = [f"digraph {_dot_id(name)} {{", "  node [shape=box, fontname=Helvetica];"]
    if pos is not None:
        lines.insert(0, "// render at the cells' positions: neato -n2 -Tsvg fts.dot -o fts.svg")
    for c, lab in enumerate(fts.labels):
        text = _dot_id(f"c{c}\n{{{', '.join(sorted(lab))}}}").replace("\n", "\\n")
        style = ', style=filled, fillcolor="#ffe08a"' if c in marked else ""
        where = f', pos="{pos[c][0]:.1f},{pos[c][1]:.1f}"' if pos is not None else ""
        lines.append(f"  c{c} [label={text}{style}{where}];")
    for s, t in zip(fts.sources.tolist(), fts.targets.tolist(), strict=True):
        lines.append(f"  c{s} -> c{t};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def cell_positions(fts: FTS) -> np.ndarray | None:
    """Drawing positions of the cells in points, shape ``(C, 2)`` (None without centres).

    The first two coordinates of the cell centres, shifted to start at 0 and scaled
    so that neighbouring cells sit about 60 points apart (what ``neato -n2`` reads
    from ``pos``).

    Examples
    --------
    >>> fts = FTS.from_edges([set(), set()], [(0, 1)], centres=[[0.0, 0.0], [1.0, 0.0]])
    >>> cell_positions(fts).round(1).tolist()
    [[0.0, 0.0], [84.9, 0.0]]
    """
    if fts.centres is None or fts.n_cells == 0:
        return None
    xy = np.asarray(fts.centres, dtype=float)[:, :2]
    span = np.ptp(xy, axis=0).max()
    spacing = span / max(np.sqrt(fts.n_cells), 1.0)
    scale = 60.0 / spacing if spacing > 0 else 1.0
    return (xy - xy.min(axis=0)) * scale
