"""run_isolated: answers, failures, the time and memory budget, and signals in the parent.

Each budget is checked by its effect, not by a clock: a child past its budget
is killed, so a file it would write later never appears.
"""

from __future__ import annotations

import os
import signal
import sys
import time

import pytest

from ltlsyn.cli.deadline import deadline
from ltlsyn.exceptions import LtlsynError
from ltlsyn.logic.isolation import Outcome, Status, can_isolate, run_isolated

pytestmark = pytest.mark.skipif(not can_isolate(), reason="needs os.fork")


class Interrupted(Exception):
    """Raised by a test's SIGALRM handler."""


def late_writer(path, delay):
    """Work that writes ``path`` after ``delay`` seconds (so a killed child never does)."""

    def work() -> bytes:
        time.sleep(delay)
        path.write_text("the child was not killed")
        return b"late"

    return work


def test_the_answer_comes_back_whole():
    payload = bytes(range(256)) * 4096  # 1 MiB: more than a pipe buffer
    outcome = run_isolated(lambda: payload, seconds=60)
    assert outcome.status is Status.DONE and outcome.data == payload and outcome.detail == ""


def test_the_child_sees_the_parents_objects():
    table = {"x": [1, 2, 3]}
    assert run_isolated(lambda: repr(table).encode(), seconds=60).data == repr(table).encode()


@pytest.mark.parametrize(
    ("work", "detail"),
    [
        (lambda: 1 / 0, "ZeroDivisionError: division by zero"),
        (lambda: sys.exit(3), "SystemExit: 3"),
        (lambda: "not bytes", "TypeError"),
        (lambda: os.kill(os.getpid(), signal.SIGKILL), "killed by signal 9"),
        (lambda: os._exit(7), "exited with status 7"),
    ],
)
def test_failures_are_reported_not_raised(work, detail):
    outcome = run_isolated(work, seconds=60)
    assert outcome.status is Status.FAILED and outcome.data == b""
    assert detail in outcome.detail


def test_the_memory_budget_caps_the_child():
    def work() -> bytes:
        return b"%d" % len(bytes(1 << 27))  # 128 MiB of zeros

    def beyond() -> bytes:
        # more than the whole address space at the fork: no freed block the child
        # inherits (earlier tests in this process leave some) can hold it
        with open("/proc/self/statm") as fh:
            size = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        return b"%d" % len(bytes(size + (1 << 27)))

    outcome = run_isolated(beyond, seconds=60, memory_bytes=1 << 26)
    assert (outcome.status, outcome.detail) == (Status.FAILED, "out of memory")
    # with room for it, the same work succeeds
    assert run_isolated(work, seconds=60, memory_bytes=1 << 28).data == b"134217728"


def test_a_child_past_its_time_budget_is_killed(tmp_path):
    sentinel = tmp_path / "late"
    outcome = run_isolated(late_writer(sentinel, 0.8), seconds=0.2)
    assert outcome.status is Status.TIMEOUT and outcome.data == b""
    time.sleep(1.5)
    assert not sentinel.exists()


def test_a_signal_in_the_parent_interrupts_the_wait_and_kills_the_child(tmp_path):
    """The CLI's --time-limit is a SIGALRM handler that raises: it must get through."""
    sentinel = tmp_path / "late"

    with pytest.raises(Interrupted), deadline(0.2, Interrupted):
        run_isolated(late_writer(sentinel, 0.8), seconds=60)
    time.sleep(1.5)
    assert not sentinel.exists()


def test_the_child_flushes_no_buffer_of_the_parent(tmp_path):
    path = tmp_path / "out.txt"
    with open(path, "w", buffering=1 << 16) as fh:
        fh.write("written once")  # still in the buffer at the fork
        assert run_isolated(lambda: b"ok", seconds=60).data == b"ok"
    assert path.read_text() == "written once"


def test_the_child_prints_nothing(capfd):
    def noisy() -> bytes:
        print("to stdout", flush=True)
        os.write(2, b"to stderr\n")
        return b"quiet"

    assert run_isolated(noisy, seconds=60).data == b"quiet"
    captured = capfd.readouterr()
    assert (captured.out, captured.err) == ("", "")


@pytest.mark.parametrize("seconds", [0, -1, float("nan"), True, "1"])
def test_bad_budgets_are_refused(seconds):
    with pytest.raises(LtlsynError, match="give a time budget > 0"):
        run_isolated(lambda: b"", seconds=seconds)


def test_outcome_validates():
    with pytest.raises(LtlsynError, match="carries no data"):
        Outcome(status=Status.TIMEOUT, data=b"x")
    with pytest.raises(LtlsynError, match="needs a Status"):
        Outcome(status="done")
