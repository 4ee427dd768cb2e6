"""Certified transitions: Habets–van Schuppen vertex conditions and the FTS they give.

* :func:`build_fts` — the :class:`FTS` of a partition under affine or unicycle
  dynamics, every transition certified by an affine law on its cell
  (:func:`certify_transitions` gives the raw arrays);
* :func:`vertex_conditions` — the independent check of the conditions;
* :func:`solve_small_lps` — the batched tiny LPs behind the vertex inputs;
* :class:`FTS` — cells, labels, transitions, laws and time bounds, as data;
* :func:`certify_route` — one continuous piecewise-affine law over a route of
  cells, certified by one LP (:class:`RouteCertificate`; :func:`halo_cells` the
  cells around a route its extension covers).

Examples
--------
>>> from abstraction.certify import build_fts
>>> from abstraction.dynamics import single_integrator
>>> from abstraction.geometry import box
>>> from abstraction.partition import build_partition
>>> part = build_partition(box([[0, 2], [0, 2]]), {}, max_cell_size=1.0)
>>> fts = build_fts(part, single_integrator(2, 1.0))
>>> fts.n_cells, bool((fts.sources != fts.targets).any())
(18, True)
"""

from abstraction.certify.conditions import (
    SimplexGeometry,
    VertexConditions,
    simplex_geometry,
    vertex_conditions,
)
from abstraction.certify.fts import FTS, fts_to_dot
from abstraction.certify.route_geometry import exit_time_bounds, halo_cells
from abstraction.certify.routes import (
    RouteCertificate,
    RouteOptions,
    certify_route,
)
from abstraction.certify.transitions import (
    CertifiedTransitions,
    build_fts,
    certify_transitions,
    fts_from_certificates,
)
from abstraction.certify.vertex_lp import SmallLPSolution, solve_small_lps

__all__ = [
    "FTS",
    "fts_to_dot",
    "build_fts",
    "certify_transitions",
    "fts_from_certificates",
    "CertifiedTransitions",
    "SimplexGeometry",
    "VertexConditions",
    "simplex_geometry",
    "vertex_conditions",
    "SmallLPSolution",
    "solve_small_lps",
    "certify_route",
    "RouteCertificate",
    "RouteOptions",
    "halo_cells",
    "exit_time_bounds",
]
