"""How a run is asked to stop: termination signals become a request the loop polls, and a worker
of a local multirun stops when its launcher dies.

SIGTERM/SIGINT/SIGHUP/SIGUSR1 ask the loop to stop at the next episode boundary after a checkpoint
(state ``interrupted``; also when they come while the run is being built); when no boundary comes
within ``STOP_GRACE_S`` the run stops where it is, inside an update or an evaluation too (still
``interrupted``: the last checkpoint resumes); a second SIGINT stops at once; SIGUSR2 (SLURM time
limit or preemption, via submitit) does the same with ``USR2_GRACE_S``, then hands over to
submitit's requeue.
"""

from __future__ import annotations

import os
import signal
import threading
import time

LAUNCHER_PID = "ABLATE_RL_LAUNCHER_PID"  # set by ``python -m ablate_rl -m`` for its workers


orphaned = threading.Event()


def follow_launcher(poll_s: float = 1.0) -> bool:
    """In a worker process of a local multirun: stop when the launcher that started it dies.

    Killing the launcher of a joblib multirun (``kill``, ``timeout``, a job manager) leaves
    its loky workers training on, holding their run locks. A daemon thread polls the
    parent pid and, once the launcher is gone, sends this process SIGTERM: the run
    checkpoints at its next episode boundary and says ``interrupted``, and relaunching
    the study resumes it. Only a direct child of the launcher watches (not the launcher
    itself under the basic launcher, not SLURM jobs). Returns whether it watches; once
    the launcher is gone ``orphaned`` is set, and the task exits the worker after its run.
    """
    launcher = os.environ.get(LAUNCHER_PID)
    if not launcher or os.getppid() != int(launcher):
        return False
    if any(t.name == "follow-launcher" for t in threading.enumerate()):
        return True  # a reused worker already watches

    def watch():
        while os.getppid() == int(launcher):
            time.sleep(poll_s)
        orphaned.set()
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="follow-launcher", daemon=True).start()
    return True


STOP_GRACE_S = 20.0  # after a signal: the wait for an episode boundary before stopping where the run is
USR2_GRACE_S = 60.0  # the same after submitit's SIGUSR2 (SLURM's time-limit warning comes earlier)


class StopRequest:
    """Turns termination signals into a flag the loop polls.

    SIGTERM, SIGINT, SIGHUP (the terminal closed) and SIGUSR1 stop the run at the next
    episode boundary, after a checkpoint; once ``grace_s`` seconds pass without one the stop is
    ``overdue`` and the run stops where it is (an update or evaluation polls it too); a second
    SIGINT stops at once. Entering it again while it is installed (the loop inside
    ``Run.execute``) keeps the first installation. SIGUSR2 is how submitit announces a SLURM
    time limit or preemption: its own handler (requeue, then exit) is kept and called after the
    boundary checkpoint, or once ``usr2_grace_s`` seconds pass without one.
    """

    SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGUSR1, signal.SIGUSR2)

    def __init__(self, grace_s: float | None = None, usr2_grace_s: float | None = None):
        self.requested: str | None = None
        self.grace_s = STOP_GRACE_S if grace_s is None else grace_s
        self.usr2_grace_s = USR2_GRACE_S if usr2_grace_s is None else usr2_grace_s
        self._previous: dict = {}
        self._deferred = None
        self._since = 0.0
        self._depth = 0

    def __enter__(self):
        self._depth += 1
        if self._depth > 1:
            return self
        for sig in self.SIGNALS:
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (e.g. a joblib thread backend)
                pass
        return self

    def _handle(self, signum, frame):
        if self.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        previous = self._previous.get(signum)
        if signum == signal.SIGUSR2 and callable(previous):
            self._deferred = (previous, signum, frame)
        self.requested, self._since = signal.Signals(signum).name, time.monotonic()

    @property
    def grace(self) -> float:
        return self.usr2_grace_s if self.requested == "SIGUSR2" else self.grace_s

    @property
    def overdue(self) -> bool:
        """A stop was asked for and no episode boundary came within its grace."""
        return self.requested is not None and time.monotonic() - self._since > self.grace

    def hand_over(self) -> None:
        """Run the deferred handler (submitit: requeue this job, then exit)."""
        if self._deferred is not None:
            handler, signum, frame = self._deferred
            self._deferred = None
            handler(signum, frame)

    def __exit__(self, *exc):
        self._depth -= 1
        if self._depth:
            return
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}
