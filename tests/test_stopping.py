"""A stop request in this process (``ablate_rl.run.stopping.StopRequest``): submitit's SIGUSR2 handler
is deferred until the loop hands over, with its own grace; nested entries keep the first handlers."""

from __future__ import annotations

import os
import signal

from ablate_rl.run.stopping import StopRequest


def test_sigusr2_defers_the_previous_handler_until_the_hand_over_and_uses_its_own_grace():
    called = []
    previous = signal.signal(signal.SIGUSR2, lambda signum, frame: called.append(signum))
    try:
        stop = StopRequest(grace_s=1.0, usr2_grace_s=7.0)
        with stop:
            assert stop.requested is None and not stop.overdue
            os.kill(os.getpid(), signal.SIGUSR2)
            assert stop.requested == "SIGUSR2" and stop.grace == 7.0 and not stop.overdue
            assert called == []  # submitit's requeue waits for the loop's checkpoint
            stop.hand_over()
            stop.hand_over()  # once only
            assert called == [signal.SIGUSR2]
        assert signal.getsignal(signal.SIGUSR2) is not stop._handle  # the earlier handler is back
    finally:
        signal.signal(signal.SIGUSR2, previous)


def test_sigterm_is_overdue_after_its_grace_and_a_nested_entry_keeps_the_first_installation():
    previous = signal.getsignal(signal.SIGTERM)
    stop = StopRequest(grace_s=0.0)
    with stop:
        with stop:  # Run.execute, then the loop inside it
            pass
        assert signal.getsignal(signal.SIGTERM) == stop._handle  # still installed after the inner exit
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested == "SIGTERM" and stop.grace == 0.0 and stop.overdue
        stop.hand_over()  # nothing deferred: a no-op
    assert signal.getsignal(signal.SIGTERM) == previous
