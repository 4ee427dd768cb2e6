"""What the lasso search charges for each FTS transition.

By default the Euclidean distance between cell centres, or 1 per step
(:class:`~ltlsyn.options.PlanCost`), or any array the caller gives.  A self-loop
has distance 0: staying in a cell is free.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from abstraction.certify.fts import FTS
from ltlsyn.exceptions import ProductError
from ltlsyn.options import PlanCost

__all__ = ["transition_costs"]


def transition_costs(
    fts: FTS, cost: str | Any = "distance", *, self_loop_cost: float | None = None
) -> np.ndarray:
    """Cost of each FTS transition, as the lasso search charges it.

    Parameters
    ----------
    fts : FTS
        The transition system.
    cost : {"distance", "steps"} or array_like
        ``"distance"``: Euclidean distance between the centres of the two cells
        (needs ``fts.centres``; self-loops cost 0).  ``"steps"``: 1 per
        transition.  Or one non-negative finite number per transition.
    self_loop_cost : float, optional
        Overrides the cost of every self-loop (staying in a cell).

    Returns
    -------
    numpy.ndarray
        Shape ``(fts.n_transitions,)``, read-only.

    Examples
    --------
    >>> fts = FTS.from_edges([set(), set()], [(0, 1), (1, 1)], centres=[[0, 0], [3, 4]])
    >>> transition_costs(fts).tolist(), transition_costs(fts, "steps").tolist()
    ([5.0, 0.0], [1.0, 1.0])
    """
    if isinstance(cost, str):
        if cost == PlanCost.DISTANCE:
            if fts.centres is None:
                raise ProductError(
                    "cost='distance' needs cell centres, and this FTS has none; build it with "
                    "centres=... or use cost='steps'"
                )
            delta = fts.centres[fts.targets] - fts.centres[fts.sources]
            values = np.sqrt(np.einsum("ij,ij->i", delta, delta))
        elif cost == PlanCost.STEPS:
            values = np.ones(fts.n_transitions)
        elif cost == PlanCost.SAMPLES:
            raise ProductError(
                "cost='samples' depends on the dynamics and ε, which the FTS does not know: "
                "let ltlsyn.plan_problem (or ltlsyn.solve) compute it, or pass "
                "ltlsyn.planning.sample_cost.predicted_samples(fts, dyn, eps=…, contraction=…)"
            )
        else:
            raise ProductError(
                f"cost={cost!r} is not a cost model; use 'distance', 'steps' or one number "
                "per FTS transition"
            )
    else:
        try:
            values = np.array(cost, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ProductError(
                f"cost must be 'distance', 'steps' or numbers, not {type(cost).__name__}"
            ) from None
        if values.size != fts.n_transitions:
            raise ProductError(
                f"cost has {values.size} entries for {fts.n_transitions} FTS transitions; "
                "give one per transition"
            )
    if self_loop_cost is not None:
        values = values.copy()
        values[fts.sources == fts.targets] = float(self_loop_cost)
    bad = np.flatnonzero(~np.isfinite(values) | (values < 0))
    if bad.size:
        raise ProductError(
            f"cost of FTS transition {int(bad[0])} is {values[bad[0]]}; costs must be finite "
            "and >= 0"
        )
    values.flags.writeable = False
    return values
