"""The independent final check of a run and its three-valued verdict (docs/verdicts.md).

* :func:`verify` — monitor the event-triggered trajectory on the ORIGINAL regions
  (every crossing located with a proven speed bound) and decide: satisfied,
  violated, or inconclusive, with the reason;
* :func:`plan_continuation` — what a certified plan proves about the word after a
  run;
* :func:`settle` — a proven invariant set a given-feedback closed loop settled in;
* :func:`states_speed`, :func:`reference_speed` — the proven speed bounds.

Examples
--------
>>> import ltlsyn
>>> problem = ltlsyn.load_problem("models/paper_example1.toml")
>>> check = verify(problem, ltlsyn.execute(problem))
>>> str(check.status), check.trajectory.speed.kind.value
('satisfied', 'proven')
"""

from ltlsyn.verification.checks import (
    WORKSPACE_MARGIN,
    TrajectoryVerdict,
    Verification,
    verify,
)
from ltlsyn.verification.plan_words import cell_constraint, plan_continuation
from ltlsyn.verification.settling import NotSettled, Settlement, settle
from ltlsyn.verification.speed import (
    SpeedBound,
    SpeedKind,
    checked_speed,
    reference_speed,
    states_speed,
)

__all__ = [
    "verify",
    "Verification",
    "TrajectoryVerdict",
    "WORKSPACE_MARGIN",
    "plan_continuation",
    "cell_constraint",
    "settle",
    "Settlement",
    "NotSettled",
    "states_speed",
    "reference_speed",
    "checked_speed",
    "SpeedBound",
    "SpeedKind",
]
