"""When the training loop does each periodic job: schedule predicates over env steps.

The loop's step moves by ``num_envs`` per iteration, and a job may have to wait (a checkpoint for
an episode boundary, a train-log row for an update), so ``Every`` is not ``step % every == 0``:
it is due once ``step`` has reached ``next``, and the job says when it is done.
"""

from __future__ import annotations

from dataclasses import dataclass


def next_multiple(step: int, every: int) -> int:
    """The first multiple of ``every`` after ``step``."""
    return (step // every + 1) * every


@dataclass
class Every:
    """Due once the step reaches ``next``; ``next`` is a multiple of ``every``."""

    every: int
    next: int

    @classmethod
    def after(cls, step: int, every: int) -> Every:
        """First due at the first multiple of ``every`` after ``step``."""
        return cls(every, next_multiple(step, every))

    def __call__(self, step: int) -> bool:
        return step >= self.next

    def passed(self, step: int) -> None:
        """Done at ``step``: next due at the first multiple after it (intervals jumped over are skipped)."""
        self.next = next_multiple(step, self.every)

    def advance(self) -> None:
        """Done once: next due one interval on, even if the step is already past it (each interval is
        done once, late ones at the next chance)."""
        self.next += self.every


@dataclass(frozen=True)
class Until:
    """True while the step is below ``until``."""

    until: int

    def __call__(self, step: int) -> bool:
        return step < self.until
