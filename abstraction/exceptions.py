"""Exceptions of the :mod:`abstraction` package.

Every error this package raises on bad input derives from
:class:`AbstractionError`, and where it fits also from a builtin
(``ValueError`` for wrong values, ``RuntimeError`` for resource limits), so
callers can catch either.  Messages name what is wrong, where, and the fix.

Examples
--------
>>> from abstraction.geometry import Polytope
>>> try:
...     Polytope(A=[[1.0, 0.0]], b=[1.0])
... except GeometryError as exc:
...     isinstance(exc, ValueError), type(exc).__name__
(True, 'UnboundedRegionError')
"""

from __future__ import annotations

__all__ = [
    "AbstractionError",
    "GeometryError",
    "DimensionError",
    "EmptyRegionError",
    "UnboundedRegionError",
    "DynamicsError",
    "LawError",
    "PartitionLimitError",
]


class AbstractionError(Exception):
    """Base class of every error raised by :mod:`abstraction`."""


class GeometryError(AbstractionError, ValueError):
    """A region, workspace or cell is malformed (wrong shape, NaN, degenerate)."""


class DimensionError(GeometryError):
    """Objects of different dimensions were combined, or a dimension is unsupported."""


class EmptyRegionError(GeometryError):
    """A region is empty, possibly only after ε-contraction."""


class UnboundedRegionError(GeometryError):
    """A polytope given in H-representation is unbounded."""


class DynamicsError(AbstractionError, ValueError):
    """A dynamics object is malformed: wrong shapes or non-finite values."""


class LawError(AbstractionError, ValueError):
    """A feedback law is malformed or does not fit the dynamics."""


class PartitionLimitError(AbstractionError, RuntimeError):
    """The partition would exceed the configured maximum number of cells."""
