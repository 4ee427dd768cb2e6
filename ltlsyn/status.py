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
    """What :func:`ltlsyn.solve` found.

    ``SATISFIED``: the monitored event-triggered trajectory satisfies the formula
    on the original regions and the tube held; ``VIOLATED``: it does not, or the
    tube broke; ``UNREALIZABLE``: no plan exists on this abstraction.
    """

    SATISFIED = "satisfied"
    VIOLATED = "violated"
    UNREALIZABLE = "unrealizable"
