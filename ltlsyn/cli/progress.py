"""The solve's progress on a terminal: each stage as it runs, then its time.

:class:`Progress` writes to standard error, and only when that is a terminal
(nothing in a pipe, a log file or a notebook's captured output; ``--quiet``
silences it too).  A stage shows as ``  laws …`` while it runs and becomes
``  laws  1.42 s`` when the next one starts.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TextIO

__all__ = ["Progress"]


@dataclass(kw_only=True)
class Progress:
    r"""Show stages and their times on ``stream`` (default standard error) if it is a terminal.

    Examples
    --------
    >>> import io
    >>> class Terminal(io.StringIO):
    ...     def isatty(self):
    ...         return True
    >>> term = Terminal()
    >>> show = Progress(stream=term, clock=iter([0.0, 1.5, 1.5, 2.0]).__next__)
    >>> show.start("abstraction"); show.start("planning"); show.done()
    >>> print(term.getvalue().replace("\r", "|"))
      abstraction …|  abstraction  1.50 s
      planning …|  planning  0.50 s
    <BLANKLINE>
    >>> quiet = io.StringIO()  # not a terminal: nothing is shown
    >>> Progress(stream=quiet).start("abstraction"); quiet.getvalue()
    ''
    """

    quiet: bool = False
    stream: TextIO | None = None
    clock: Callable[[], float] = field(default=time.perf_counter, repr=False)
    _stage: str | None = field(default=None, init=False)
    _since: float = field(default=0.0, init=False)

    @property
    def active(self) -> bool:
        """Whether anything is shown (a terminal, and not quiet)."""
        out = self.stream if self.stream is not None else sys.stderr
        return not self.quiet and bool(getattr(out, "isatty", lambda: False)())

    def _write(self, text: str) -> None:
        out = self.stream if self.stream is not None else sys.stderr
        out.write(text)
        out.flush()

    def start(self, stage: str) -> None:
        """End the current stage (with its time) and show ``stage`` as running."""
        self.done()
        if not self.active:
            return
        self._stage, self._since = stage, self._now()
        self._write(f"  {stage} …")

    def done(self) -> None:
        """End the current stage, showing its time."""
        if self._stage is None:
            return
        seconds = self._now() - self._since
        self._write(f"\r  {self._stage}  {seconds:.2f} s\n")
        self._stage = None

    def _now(self) -> float:
        return float(self.clock())
