"""Regions of the workspace: polytopes, boxes and balls, and their ε-robust versions.

* :class:`Polytope` (H-representation, with vertices, volume, containment) and
  :func:`box`;
* :class:`Ball`, approximated by an inscribed polygon where it must be entered
  and a circumscribed one where it must be avoided;
* :func:`contract` (``X^ε``: points whose ε-ball lies in X; exact for
  polytopes) and :func:`expand` (``X^-ε``: a sound outer polyhedral
  approximation of the ε-neighbourhood); :func:`chebyshev_radius`.

Examples
--------
>>> from abstraction.geometry import box, contract
>>> contract(box([[0, 4], [0, 2]]), 0.5).bbox.tolist()
[[0.5, 3.5], [0.5, 1.5]]
"""

from abstraction.geometry.polytopes import RELATIVE_TOLERANCE, Polytope, box, simplex_distance
from abstraction.geometry.regions import Ball, chebyshev_radius, contract, expand

__all__ = [
    "Polytope",
    "box",
    "Ball",
    "contract",
    "expand",
    "chebyshev_radius",
    "simplex_distance",
    "RELATIVE_TOLERANCE",
]
