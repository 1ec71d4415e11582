"""A real sweep through ``hydra/launcher=slurm``: two seeds of a tiny PPO budget."""

from __future__ import annotations

import pandas as pd
import pytest

import ablate_rl.launch.slurm as slurm
from helpers import TINY
from slurm_helpers import Launch, job_logs, job_name, run_dirs, slurm_job, status, unique_study, wait_sacct_state


@pytest.mark.slurm
def test_a_two_seed_sweep_runs_as_a_slurm_array_and_completes(tmp_path):
    study = unique_study("smoke")
    # the time limit is the preset's own, derived from the budget by ${slurm_minutes:}
    launch = Launch(
        ["-m", "hydra/launcher=slurm", "hydra.launcher.partition=debug", f"study={study}", "seed=0,1", *TINY], tmp_path
    )
    try:
        out = launch.wait(timeout=240)
    finally:
        launch.stop([job_name(study)])
    study_dir = tmp_path / "runs" / study
    runs = run_dirs(study_dir)
    assert [r.name for r in runs] == [
        f"algo.batch_size=512,algo.epochs=2,algo.minibatch_size=128,eval.episodes=2,eval.every=1024,seed={s},steps=2048"
        for s in (0, 1)
    ], out
    array_ids = set()
    for run in runs:
        st = status(run)
        assert st["state"] == "completed" and st["step"] == 2048, (st, job_logs(study_dir))
        assert st["attempts"] == 1 and st["slurm_job_id"]
        array_ids.add(st["slurm_array_job_id"])
        assert pd.read_csv(run / "eval.csv").step.tolist() == [0, 1024, 2048]
        rows = wait_sacct_state(slurm_job(st), "COMPLETED")
        assert rows[-1]["name"] == job_name(study) and rows[-1]["partition"] == "debug"
        assert rows[-1]["timelimit"] == f"00:{slurm.slurm_minutes(2048, 'ppo', 1024, 2):02d}:00"
    (array_id,) = array_ids  # one array for the sweep, one task folder per run
    assert {r.name for r in (study_dir / ".submitit").iterdir() if r.is_dir()} >= {f"{array_id}_{t}" for t in (0, 1)}
    assert (study_dir / "study.json").exists()
