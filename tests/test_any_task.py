"""A tiny PPO run through the CLI on a suite task outside the study and on a Gymnasium task."""

import json
import math

import pandas as pd
import pytest

from helpers import TINY, cli, run_dirs


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides,task",
    [
        (["env=dmc", "env.name=finger_spin"], "finger_spin"),
        (["env=gym", "env.name=Pendulum-v1"], "Pendulum-v1"),
    ],
)
def test_a_tiny_run_on_any_task_completes(overrides, task, tmp_path):
    if "env=gym" in overrides:
        pytest.importorskip("gymnasium")
    cli(["algo=ppo", *overrides, *TINY, "study=any"], tmp_path)
    (run,) = run_dirs(tmp_path / "runs" / "any")
    assert all(o in run.name.split(",") for o in overrides)
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "completed" and status["step"] == 2048
    evals = pd.read_csv(run / "eval.csv")
    assert list(evals["step"]) == [0, 1024, 2048] and evals["return_mean"].map(math.isfinite).all()
    assert f"name: {task}\n" in (run / ".hydra" / "config.yaml").read_text()  # the analysis's env label


def test_tasks_chosen_by_name_are_the_env_of_expected_jobs_not_an_arm():
    from ablate_rl.analysis.grid import arm_keys, factor_keys, job_entity

    jobs = [
        job_entity(
            {
                "dir": f"env.name={task},env=dmc,init={init},seed=1",
                "overrides": {"env": "dmc", "env.name": task, "init": init, "seed": "1"},
            }
        )
        for task in ("finger_spin", "reacher_easy")
        for init in ("lecun", "orthogonal")
    ]
    assert [j["values"]["env"] for j in jobs] == ["finger_spin"] * 2 + ["reacher_easy"] * 2
    assert arm_keys(jobs, factor_keys(jobs, None), None) == ["init"]
