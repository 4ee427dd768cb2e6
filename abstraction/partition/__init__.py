"""The ε-robust, proposition-preserving, conforming simplicial partition.

* :class:`Partition` — cells (simplices), adjacency, facet planes, exact labels,
  point location; plain data that can also be built from arrays;
* :func:`build_partition` — a Kuhn triangulation of the workspace cut by every
  region facet, so that every cell lies inside or outside each region;
* :func:`check_conforming` — an independent conformity diagnostic.

The mesh algorithms are private (``_cutting``, ``_mesh``).

Examples
--------
>>> from abstraction.geometry import box
>>> from abstraction.partition import build_partition, check_conforming
>>> part = build_partition(box([[0, 2], [0, 2]]), {"a": box([[0, 1], [0, 1]])},
...                        max_cell_size=1.0)
>>> part.n_cells, len(part.cells_with("a")), check_conforming(part, box([[0, 2], [0, 2]])).ok
(30, 10, True)
"""

from abstraction.partition.conformity import ConformityReport, check_conforming
from abstraction.partition.construction import build_partition
from abstraction.partition.simplicial import FacetPlanes, Partition

__all__ = ["Partition", "FacetPlanes", "build_partition", "ConformityReport", "check_conforming"]
