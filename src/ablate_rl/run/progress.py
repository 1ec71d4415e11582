"""Progress of a run that shows no bar (SLURM, nohup, a pipe, a multirun's workers): a line at a
fixed interval, and the final evaluation when the run ends.

A line is due every ``log.progress_fraction`` of the run's steps or every ``log.progress_minutes``
minutes, whichever comes first; it says the step, the rate and ETA since the previous line, and
the newest evaluation. Lines go to the logger ``ablate_rl.progress``, which the job logging
config (``conf/hydra/job_logging/ablate.yaml``) sends to ``run.log`` and stderr. Reporting only
reads the loop's counters and the clock: it changes nothing a run computes.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ablate_rl.config import contract as C
from ablate_rl.logger import number, tail_row
from ablate_rl.run.status import duration

LOGGER = logging.getLogger("ablate_rl.progress")


def evaluation_text(row: Mapping | None) -> str | None:
    """An ``eval.csv`` row as ``812.3 ± 20.1 (SD of 10 episodes) at step 1,000,000``; ``None`` when
    the row is missing or its return is not a finite number."""
    if row is None:
        return None
    mean, sd = number(row.get("return_mean")), number(row.get("return_std"))
    episodes, step = number(row.get("episodes"), int), number(row.get("step"), int)
    if mean is None:
        return None
    spread = f" ± {sd:.1f}" if sd is not None else ""
    count = f" (SD of {episodes} episodes)" if sd is not None and episodes is not None else ""
    return f"{mean:.1f}{spread}{count}" + (f" at step {step:,}" if step is not None else "")


def final_evaluation(run_dir: Path) -> str | None:
    """The newest evaluation a run folder holds (``eval.csv``'s last complete row), as text."""
    return evaluation_text(tail_row(Path(run_dir) / C.EVAL_LOG))


def evaluation_suffix(run_dir: Path | str, state: str) -> str:
    """What a run's closing line adds after its folder: ``: final evaluation 812.3 ± 20.1 (SD of 10
    episodes) at step 1,000,000`` (``last`` for a run that is not complete)."""
    evaluation = final_evaluation(Path(run_dir))
    which = "final" if state in (C.COMPLETED, C.SKIPPED) else "last"
    return f": {which} evaluation {evaluation}" if evaluation else ": no evaluation yet"


@dataclass
class ProgressLines:
    """Says when a progress line is due and writes it."""

    name: str  # the run, as the line names it
    steps: int  # the run's budget
    step: int  # where this attempt starts
    fraction: float
    minutes: float
    last_eval: str | None = None  # ``evaluation_text`` of the newest evaluation
    clock: Callable[[], float] = time.monotonic
    _since: float = field(init=False)
    _next_step: int = field(init=False)
    _deadline: float = field(init=False)

    def __post_init__(self) -> None:
        self._since = self.clock()
        self._advance(self.step, self._since)

    def _advance(self, step: int, now: float) -> None:
        every = max(1, math.ceil(self.fraction * self.steps))
        self._next_step = (step // every + 1) * every
        self._deadline = now + 60.0 * self.minutes

    def due(self, step: int) -> bool:
        return step >= self._next_step or self.clock() >= self._deadline

    def evaluated(self, row: Mapping) -> None:
        self.last_eval = evaluation_text(row)

    def line(self, step: int, now: float) -> str:
        elapsed = now - self._since
        rate = (step - self.step) / elapsed if elapsed > 0 else math.nan
        left = self.steps - step
        eta = duration(left / rate) if rate > 0 else "unknown"
        return (
            f"{self.name}: step {step:,}/{self.steps:,} ({100 * step / self.steps:.0f}%), "
            f"{rate:,.0f} steps/s, ETA {eta}, last evaluation {self.last_eval or 'none yet'}"
        )

    def report(self, step: int) -> None:
        """Log a line for ``step``; the next is due one interval from here."""
        now = self.clock()
        LOGGER.info(self.line(step, now))
        self.step, self._since = step, now
        self._advance(step, now)
