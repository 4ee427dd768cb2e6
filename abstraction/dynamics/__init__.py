"""Input-affine dynamics ``ẋ = f0(t, x) + Σ f_i(t, x) u_i`` and feedback laws on them.

* the :class:`Dynamics` protocol and the catalogue: :class:`InputAffine`
  (general), :class:`Affine` (``ẋ = Ax + Bu + c``), :func:`single_integrator`,
  :class:`Unicycle` (through its look-ahead point), :func:`paper_example1`;
* :class:`InputBounds` (polytopic input sets) and :class:`LipschitzBounds`;
* the :class:`Law` protocol and the laws: :class:`AffineLaw` (a certified
  transition's ``u = Kx + k``), :class:`UnicycleLaw`, :class:`FunctionLaw` (a
  given global feedback such as :func:`paper_example1_law`), and
  :class:`PiecewiseAffineLaw` (inputs at mesh vertices, interpolated in each
  simplex: a route law).

Examples
--------
>>> from abstraction.dynamics import AffineLaw, single_integrator
>>> dyn = single_integrator(2, 1.0)
>>> law = AffineLaw(K=[[-1.0, 0.0], [0.0, -1.0]], k=[0.0, 0.0])
>>> dyn.rhs(0.0, [1.0, 2.0], law([1.0, 2.0])).tolist()
[-1.0, -2.0]
"""

from abstraction.dynamics.bounds import InputBounds, LipschitzBounds
from abstraction.dynamics.function_law import FunctionLaw, paper_example1_law
from abstraction.dynamics.laws import (
    AffineCoefficients,
    AffineLaw,
    Law,
    UnicycleLaw,
    affine_laws,
    interpolation_coefficients,
    unicycle_laws,
)
from abstraction.dynamics.piecewise import Mesh, PiecewiseAffineLaw, project_onto_polytope
from abstraction.dynamics.systems import (
    Affine,
    Dynamics,
    InputAffine,
    Unicycle,
    paper_example1,
    single_integrator,
)

__all__ = [
    "Dynamics",
    "InputAffine",
    "Affine",
    "Unicycle",
    "single_integrator",
    "paper_example1",
    "InputBounds",
    "LipschitzBounds",
    "Law",
    "AffineLaw",
    "AffineCoefficients",
    "UnicycleLaw",
    "FunctionLaw",
    "affine_laws",
    "unicycle_laws",
    "interpolation_coefficients",
    "paper_example1_law",
    "PiecewiseAffineLaw",
    "Mesh",
    "project_onto_polytope",
]
