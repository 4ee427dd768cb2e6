"""The verdict of a solve: :class:`Status`.

A string enum, so ``Status.SATISFIED == "satisfied"`` and ``report.json`` holds
the plain string.

Examples
--------
>>> Status.SATISFIED == "satisfied", Status("unrealizable") is Status.UNREALIZABLE
(True, True)
"""

from __future__ import annotations

import enum

__all__ = ["Status"]


class Status(enum.StrEnum):
    """What :func:`ltlsyn.solve` found (docs/verdicts.md).

    ``SATISFIED``: the event-triggered trajectory provably satisfies the formula on
    the original regions (its monitored prefix, and what is proven about the time
    after the run) and the tube held; ``VIOLATED``: it provably does not, the tube
    broke, the state left the workspace, or the execution failed (a step missed its
    deadline); ``INCONCLUSIVE``: neither could be proven (the reason is reported);
    ``UNREALIZABLE``: no plan exists on this abstraction; ``ERROR``: the solve
    stopped on an error (``report.json`` names the stage and the message).
    """

    SATISFIED = "satisfied"
    VIOLATED = "violated"
    INCONCLUSIVE = "inconclusive"
    UNREALIZABLE = "unrealizable"
    ERROR = "error"
