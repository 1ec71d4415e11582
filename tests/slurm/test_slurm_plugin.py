"""A plugin's study over ``hydra/launcher=slurm``: each SLURM job is a fresh process that unpickles
the task and validates its run, so it must find the plugin's technique itself (``ablate_rl.config.plugins``,
loaded by the registries). The plugin of tests/plugin_pkg, in a fresh venv (tests/test_plugins.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from slurm_helpers import cancel_and_wait, job_logs, job_name, run_dirs, status, unique_study

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_plugins import PLUGIN, UV, venv_with  # noqa: E402


@pytest.mark.slurm
@pytest.mark.skipif(UV is None, reason="needs uv (the dev extra)")
def test_a_plugins_study_runs_as_slurm_jobs(tmp_path):
    python = venv_with(tmp_path, PLUGIN)
    study = unique_study("plugin")
    work = tmp_path / "work"
    work.mkdir()
    args = ["sweep=reward_center", "debug=smoke", "steps=2048", "-m", "seed=0", f"study={study}"]
    args += ["hydra/launcher=slurm", "hydra.launcher.partition=debug"]
    env = {**os.environ, "MUJOCO_GL": "disable"}
    env.pop("PYTHONPATH", None)
    try:
        proc = subprocess.run(
            [str(python), "-m", "ablate_rl", *args], cwd=work, env=env, capture_output=True, text=True, timeout=400
        )
    finally:
        cancel_and_wait([job_name(study)], grace=30)
    study_dir = work / "runs_smoke" / study
    assert proc.returncode == 0, f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}\n{job_logs(study_dir)[-3000:]}"
    runs = run_dirs(study_dir)
    assert [r.name for r in runs] == [f"adaptive=[lrs,an{a}],seed=0,steps=2048" for a in (",reward_center", "")]
    for run in runs:
        st = status(run)
        assert st["state"] == "completed" and st["step"] == 2048 and st["slurm_job_id"], (st, job_logs(study_dir))
    assert "reward_center" in (runs[0] / ".hydra" / "config.yaml").read_text()
