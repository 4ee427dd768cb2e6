"""A wall-clock deadline for a block of Python code (SIGALRM).

:func:`deadline` raises the exception its caller chooses once ``seconds`` have
passed.  The signal is handled between Python steps, so a long call inside C++
(Spot, HiGHS) finishes first; :mod:`ltlsyn.logic.isolation` runs such calls in a
child process whose wait a signal does interrupt.  Where SIGALRM does not exist
(Windows) the block runs without a deadline.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["can_interrupt", "deadline"]


def can_interrupt() -> bool:
    """Whether :func:`deadline` can interrupt code here (SIGALRM exists)."""
    return hasattr(signal, "SIGALRM")


@contextmanager
def deadline(seconds: float | None, error: Callable[[], BaseException]) -> Iterator[None]:
    """Raise ``error()`` inside the block once ``seconds`` have passed (``None``: never).

    Examples
    --------
    >>> import time
    >>> try:
    ...     with deadline(0.05, lambda: TimeoutError("too slow")):
    ...         time.sleep(1)
    ... except TimeoutError as exc:
    ...     print(exc)
    too slow
    """
    if seconds is None or not can_interrupt():
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise error()

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
