import signal
import time

import pytest

from ltlsyn.cli.deadline import can_interrupt, deadline

pytestmark = pytest.mark.skipif(not can_interrupt(), reason="needs SIGALRM")


class Late(Exception):
    pass


def test_a_slow_block_is_interrupted_with_the_chosen_error():
    start = time.monotonic()
    with pytest.raises(Late), deadline(0.05, Late):
        time.sleep(2)
    assert time.monotonic() - start < 1.0


def test_a_quick_block_runs_and_the_previous_handler_is_restored():
    before = signal.getsignal(signal.SIGALRM)
    with deadline(5, Late):
        pass
    assert signal.getsignal(signal.SIGALRM) is before
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_no_deadline():
    with deadline(None, Late):
        time.sleep(0.01)
