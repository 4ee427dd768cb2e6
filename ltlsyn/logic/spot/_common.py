"""What the Spot modules share: one BDD dictionary, and Spot's errors turned into ours.

All Spot objects of ltlsyn share :data:`BDD_DICT`; :func:`spot_errors` re-raises
anything Spot throws as an :mod:`ltlsyn.exceptions` class, so Spot's exceptions
never escape.

Examples
--------
>>> from ltlsyn.exceptions import AutomatonError
>>> try:
...     with spot_errors("dividing"):
...         1 / 0
... except AutomatonError as exc:
...     print(exc)
Spot failed while dividing: division by zero
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import spot

from ltlsyn.exceptions import AutomatonError, LtlsynError

__all__ = ["BDD_DICT", "spot_errors", "shown"]

#: The BDD dictionary every Spot automaton and word of ltlsyn uses.
BDD_DICT = spot.make_bdd_dict()


@contextmanager
def spot_errors(what: str, error: type[LtlsynError] = AutomatonError) -> Iterator[None]:
    """Re-raise anything Spot throws while doing ``what`` as ``error``."""
    try:
        yield
    except LtlsynError:
        raise
    except Exception as exc:  # Spot raises RuntimeError, SyntaxError, ValueError, ...
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise error(f"Spot failed while {what}: {detail}") from exc


def shown(text: str) -> str:
    """``text`` cut to 80 characters for a message."""
    return text if len(text) <= 80 else text[:77] + "..."
