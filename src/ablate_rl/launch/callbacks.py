"""Hydra callbacks: a study prints how many of its runs are done as it goes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode

from ablate_rl.config import contract as C
from ablate_rl.run.record import inspect
from ablate_rl.run.status import study_jobs


def study_counts(study_dir: Path) -> dict[str, int]:
    """States of the runs ``study.json`` expects (``record.inspect``: ``new`` where a run has not
    started, ``damaged`` where its records cannot be trusted, so never "finished")."""
    names = study_jobs(study_dir) or [p.parent.name for p in study_dir.glob(f"*/{C.STATUS}")]
    counts: dict[str, int] = {}
    for name in names:
        state = inspect(study_dir / name, root=study_dir.parent).state()
        counts[state] = counts.get(state, 0) + 1
    return counts


def progress_line(study_dir: Path) -> str:
    """``[study x] 4/6 finished (3 completed, 1 diverged); 1 failed; 1 running``."""
    c = study_counts(study_dir)
    total = sum(c.values())
    done = sum(c.get(s, 0) for s in C.FINAL_STATES)
    finished = ", ".join(f"{c[k]} {k}" for k in C.FINAL_STATES if c.get(k))
    others = "; ".join(f"{v} {k}" for k, v in sorted(c.items()) if k not in C.FINAL_STATES)
    return (
        f"[study {study_dir.name}] {done}/{total} finished"
        + (f" ({finished})" if finished else "")
        + (f"; {others}" if others else "")
    )


class StudyProgress(Callback):
    def _report(self) -> None:
        hc = HydraConfig.get()
        if hc.mode == RunMode.MULTIRUN:
            print(progress_line(Path(hc.sweep.dir)), flush=True)

    def on_job_end(self, config: Any, job_return: Any, **kwargs: Any) -> None:
        self._report()

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        print(progress_line(Path(config.hydra.sweep.dir)), flush=True)
