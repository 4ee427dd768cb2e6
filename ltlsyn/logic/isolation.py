"""Run a computation that may not finish in a child process, under a time and memory budget.

Spot's translator is C++ code: a Python signal (``SIGALRM``, Ctrl-C) is handled
only once it returns, so a formula whose translation stalls (Spot's
simulation-based reductions on a conjunction of four fairness conditions
``GF p -> GF q`` run for minutes) would hang the caller and defeat
``ltlsyn solve --time-limit``.  :func:`run_isolated` runs such a computation in
a forked child process and waits for its answer at most ``seconds``; the
parent waits in Python, so signals (the CLI's time limit, Ctrl-C) reach it, and
the child is killed on every way out.  The child's address space is capped at
its size at the fork plus ``memory_bytes``, so a runaway computation fails in
the child instead of exhausting the machine.

The child hands back bytes through a pipe (never pickled objects), writes
nothing to stdout or stderr, and ends with ``os._exit``, so it flushes no
buffer of the parent's and runs none of its exit handlers.
Where ``os.fork`` does not exist (Windows), :func:`can_isolate` is false and
callers run the computation in process.
"""

from __future__ import annotations

import faulthandler
import os
import select
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from ltlsyn.exceptions import LtlsynError

__all__ = ["Status", "Outcome", "can_isolate", "run_isolated"]

_DONE = b"D"
_FAILED = b"F"
_CHUNK = 1 << 16


class Status(Enum):
    """How an isolated computation ended."""

    DONE = "done"
    TIMEOUT = "timeout"
    FAILED = "failed"


@dataclass(frozen=True, kw_only=True)
class Outcome:
    """The result of :func:`run_isolated`.

    Parameters
    ----------
    status : Status
        ``DONE`` (``data`` holds the answer), ``TIMEOUT`` (killed after the
        budget) or ``FAILED`` (it raised, or the child died; see ``detail``).
    data : bytes
        What the computation returned (``DONE`` only).
    detail : str
        Why it failed: the exception's type and message, ``"out of memory"``,
        or how the child process ended.
    seconds : float
        Wall time from the fork to the answer (or to the kill).
    """

    status: Status
    data: bytes = b""
    detail: str = ""
    seconds: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.status, Status) or not isinstance(self.data, bytes):
            raise LtlsynError(
                f"Outcome needs a Status and bytes, got {self.status!r}, {type(self.data).__name__}"
            )
        if self.data and self.status is not Status.DONE:
            raise LtlsynError(f"an Outcome with status {self.status.value} carries no data")


def can_isolate() -> bool:
    """Whether computations can run in a child process here (``os.fork`` exists)."""
    return hasattr(os, "fork")


def _cap_address_space(extra_bytes: int) -> None:
    """In the child: allow the current address space plus ``extra_bytes`` (Linux)."""
    try:
        import resource

        with open("/proc/self/statm") as fh:
            current = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        limit = current + extra_bytes
        if hard != resource.RLIM_INFINITY:
            limit = min(limit, hard)
        if soft == resource.RLIM_INFINITY or limit < soft:
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    except (ImportError, OSError, ValueError):
        pass  # no /proc or no rlimits: run without the cap


def _silence() -> None:
    """In the child: send stdout and stderr to the null device.

    The answer goes through the pipe; a dying C++ library ("terminate called
    after throwing std::bad_alloc") must not add lines to the caller's stderr.
    """
    faulthandler.disable()  # it writes to a file descriptor of its own (pytest enables it)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    os.close(null)
    sys.stdout = sys.stderr = open(os.devnull, "w")  # noqa: SIM115 - lives until os._exit


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _child(work: Callable[[], bytes], write_fd: int, memory_bytes: int | None) -> None:
    """The child's whole life: compute, write the answer, leave without cleanup."""
    try:
        _silence()
        if memory_bytes is not None:
            _cap_address_space(memory_bytes)
        try:
            payload = _DONE + work()
        except MemoryError:
            payload = _FAILED + b"out of memory"
        except BaseException as exc:  # everything goes back to the parent as text
            payload = _FAILED + f"{type(exc).__name__}: {exc}".encode(errors="replace")
        _write_all(write_fd, payload)
    finally:
        os._exit(0)


def _ended(status: int) -> str:
    if os.WIFSIGNALED(status):
        return f"the child process was killed by signal {os.WTERMSIG(status)}"
    return f"the child process exited with status {os.waitstatus_to_exitcode(status)}"


def run_isolated(
    work: Callable[[], bytes], *, seconds: float, memory_bytes: int | None = None
) -> Outcome:
    """Run ``work()`` in a forked child; its bytes, or why there are none.

    Parameters
    ----------
    work : callable
        Returns the answer as bytes.  It runs in a copy of this process, so it
        sees every object the parent had at the call.
    seconds : float
        Wall-time budget; the child is killed (SIGKILL) when it is spent.
    memory_bytes : int, optional
        Address space the child may add to what it had at the fork.

    Returns
    -------
    Outcome

    Raises
    ------
    LtlsynError
        ``os.fork`` is not available (see :func:`can_isolate`) or the budget is
        not a positive number.

    Examples
    --------
    >>> run_isolated(lambda: b"4" * 2, seconds=10).data
    b'44'
    >>> run_isolated(lambda: 1 / 0, seconds=10).detail
    'ZeroDivisionError: division by zero'
    """
    if not can_isolate():
        raise LtlsynError("run_isolated needs os.fork; run the computation in process instead")
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not seconds > 0:
        raise LtlsynError(f"run_isolated: seconds = {seconds!r}; give a time budget > 0")
    start = time.monotonic()
    deadline = start + float(seconds)
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child never returns
        os.close(read_fd)
        _child(work, write_fd, memory_bytes)
    os.close(write_fd)
    chunks: list[bytes] = []
    reaped = False
    try:
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return Outcome(status=Status.TIMEOUT, seconds=time.monotonic() - start)
            ready, _, _ = select.select([read_fd], [], [], remaining)
            if not ready:
                continue
            chunk = os.read(read_fd, _CHUNK)
            if not chunk:
                break
            chunks.append(chunk)
        _, status = os.waitpid(pid, 0)
        reaped = True
    finally:
        os.close(read_fd)
        if not reaped:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
    elapsed = time.monotonic() - start
    data = b"".join(chunks)
    if data[:1] == _DONE:
        return Outcome(status=Status.DONE, data=data[1:], seconds=elapsed)
    if data[:1] == _FAILED:
        return Outcome(
            status=Status.FAILED, detail=data[1:].decode(errors="replace"), seconds=elapsed
        )
    return Outcome(status=Status.FAILED, detail=_ended(status), seconds=elapsed)
