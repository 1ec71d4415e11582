"""A SLURM job's own logs show its run's progress lines and its final evaluation (ablate_rl.run.progress)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ablate_rl.run.progress import final_evaluation
from helpers import TINY as HELPERS_TINY
from slurm_helpers import Launch, job_logs, job_name, run_dirs, status, unique_study

#: the tests' tiny PPO budget with ``progress`` at its default: a SLURM job has no TTY, so it writes lines
TINY = [o for o in HELPERS_TINY if o != "progress=false"] + ["log.progress_fraction=0.5"]


def logs_of(study_dir: Path, suffix: str) -> str:
    return "".join(p.read_text(errors="replace") for p in (study_dir / ".submitit").rglob(f"*_log.{suffix}"))


@pytest.mark.slurm
def test_the_job_log_holds_progress_lines_and_the_final_evaluation(tmp_path):
    study = unique_study("progress")
    launch = Launch(["-m", "hydra/launcher=slurm", "hydra.launcher.partition=debug", f"study={study}", *TINY], tmp_path)
    try:
        launch.wait(timeout=240)
    finally:
        launch.stop([job_name(study)])
    study_dir = tmp_path / "runs" / study
    (run,) = run_dirs(study_dir)
    assert status(run)["state"] == "completed", job_logs(study_dir)
    err = [ln for ln in logs_of(study_dir, "err").splitlines() if "[ablate_rl.progress]" in ln]
    assert len(err) == 2, job_logs(study_dir)  # at 50% and at the end
    assert "step 1,024/2,048 (50%)" in err[0] and "steps/s, ETA" in err[0]
    assert "step 2,048/2,048 (100%)" in err[1] and err[1].endswith(f"last evaluation {final_evaluation(run)}")
    in_run_log = [ln for ln in (run / "run.log").read_text().splitlines() if "[ablate_rl.progress]" in ln]
    assert in_run_log == err
    assert f"[completed] {run.resolve()}: final evaluation {final_evaluation(run)}" in logs_of(study_dir, "out")
