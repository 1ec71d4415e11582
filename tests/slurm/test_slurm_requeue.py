"""SLURM time-out and preemption: submitit requeues the job, the run resumes, logs are whole.

On USR2 (``signal_delay_s`` before the time limit, or at preemption on the ``preempt``
partition of .ci/slurm/start.sh, whose slurm.conf has ``preempt_send_user_signal``) the
launcher's ``checkpoint()`` requeues the same job; the relaunched job lands in the same
run folder and resumes from the run's newest checkpoint (taken every ``checkpoint.every``
steps at an episode boundary). These tests check that for real, on the cluster.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from datetime import datetime

import pandas as pd
import pytest
from filelock import FileLock

from slurm_helpers import (
    Launch,
    job_logs,
    job_name,
    node_cpus,
    run_dirs,
    sacct_records,
    slurm_job,
    status,
    unique_study,
    wait_sacct_state,
)

# two envs: episode boundaries (checkpoint opportunities) every 2000 env steps
RESUMABLE = [
    "eval.episodes=2",
    "algo.num_envs=2",
    "algo.batch_size=512",
    "algo.minibatch_size=128",
    "algo.epochs=2",
    "checkpoint.every=2000",
    "progress=false",
]
BATCH = 512


def assert_whole_run(run, steps: int, every: int, logs: str) -> dict:
    """Completed after at least one requeue, resumed from a checkpoint, logs as if uninterrupted."""
    st = status(run)
    assert st["state"] == "completed" and st["step"] == steps, (st, logs)
    assert st["attempts"] >= 2, (f"the run was never requeued: {st}", logs)
    assert st["resumed_from"] and 0 < st["resumed_from"] < steps and st["resumed_from"] % 2000 == 0, st
    ev = pd.read_csv(run / "eval.csv")
    assert ev.step.is_unique and ev.step.tolist() == list(range(0, steps + 1, every)), ev.step.tolist()
    assert ev.return_mean.notna().all()
    tr = pd.read_csv(run / "train.csv")
    assert tr.step.is_unique and tr.step.tolist() == list(range(BATCH, steps + 1, BATCH))
    assert tr["update"].tolist() == list(range(1, len(tr) + 1))
    assert not (run / "checkpoint.pt").exists() and (run / "model.pt").exists()
    with FileLock(run / "run.lock", timeout=0):  # released by every attempt
        pass
    return st


def sacct_time(text: str) -> float:
    return datetime.fromisoformat(text).timestamp()


def sacct_attempts(job: str) -> list[dict]:
    """Every allocation record of ``job`` (one per attempt) with start/end, once the last is COMPLETED."""
    wait_sacct_state(job, "COMPLETED")
    out = subprocess.run(
        ["sacct", "-n", "-X", "-P", "-D", "-j", job, "-o", "State,Start,End,Elapsed,Partition"],
        capture_output=True,
        text=True,
        timeout=20,
    ).stdout
    keys = ("state", "start", "end", "elapsed", "partition")
    return [dict(zip(keys, line.split("|"))) for line in out.strip().splitlines()]


def measure_steps_per_s(cwd) -> float:
    """Training env steps per second of this test's PPO config here and now, from the
    train.csv of a 16k-step local run (evaluations only at its ends, not in the slope)."""
    cwd.mkdir()
    env = {**os.environ, "MUJOCO_GL": "disable"}
    subprocess.run(
        [sys.executable, "-m", "ablate_rl", "study=calib", "steps=16384", "eval.every=16384", *RESUMABLE],
        cwd=cwd,
        env=env,
        check=True,
        capture_output=True,
        timeout=120,
    )
    (run,) = run_dirs(cwd / "runs" / "calib")
    tr = pd.read_csv(run / "train.csv")
    return (tr.step.iloc[-1] - tr.step.iloc[0]) / (tr.wall_time.iloc[-1] - tr.wall_time.iloc[0])


@pytest.mark.slurm
@pytest.mark.timeout(900)
def test_a_run_that_outlives_its_time_limit_is_requeued_and_resumes(tmp_path):
    # timeout_min=3 with signal_delay_s=120: SLURM sends USR2 60-90 s into each attempt (its
    # time-limit check runs every 30 s), of which start-up (imports, build, loading the
    # checkpoint) takes ~10 s on a quiet machine and much more on a loaded one. A budget of
    # ~120 s of training at the calibrated rate cannot finish in one attempt even if the job
    # runs twice as fast as the calibration (a loaded machine makes the calibration slow: seen
    # in CI), and needs 2-3 attempts; max_num_timeout and the deadline leave room for many more.
    rate = measure_steps_per_s(tmp_path / "calibration")
    steps = min(600_000, max(60_000, 20_000 * math.ceil(rate * 120 / 20_000)))
    every = steps // 10
    study = unique_study("timeout")
    launch = Launch(
        [
            "-m",
            "hydra/launcher=slurm",
            "hydra.launcher.partition=debug",
            "hydra.launcher.timeout_min=3",
            "hydra.launcher.signal_delay_s=120",
            "hydra.launcher.max_num_timeout=30",
            f"study={study}",
            "seed=0",
            f"steps={steps}",
            f"eval.every={every}",
            *RESUMABLE,
        ],
        tmp_path,
    )
    seen = set()  # every state status.json shows while the job is requeued and resumed
    try:
        deadline = time.time() + 720
        while launch.proc.poll() is None and time.time() < deadline:
            for path in (tmp_path / "runs" / study).glob("*/status.json"):
                seen.add(json.loads(path.read_text())["state"])
            time.sleep(0.2)
        launch.wait(timeout=max(1.0, deadline - time.time()))
    finally:
        launch.stop([job_name(study)])
    study_dir = tmp_path / "runs" / study
    (run,) = run_dirs(study_dir)
    logs = f"{rate:.0f} steps/s, steps={steps}\n" + job_logs(study_dir)
    st = assert_whole_run(run, steps, every, logs)
    # a requeued run reads "interrupted" (checkpointed at the signal), never "failed"
    assert "failed" not in seen and "interrupted" in seen, (seen, logs)
    attempts = sacct_attempts(slurm_job(st))
    states = [a["state"] for a in attempts]
    # an attempt signalled while still starting up (before the run counts itself) is requeued
    # too, so SLURM may record more attempts than status.json
    assert len(attempts) >= st["attempts"] and states[-1] == "COMPLETED", (attempts, logs)
    assert all(s == "REQUEUED" for s in states[:-1]), (attempts, logs)
    for a in attempts[:-1]:  # each requeue came from the time-limit signal, before the limit
        h, m, s = map(int, a["elapsed"].split(":"))
        assert 3600 * h + 60 * m + s <= 180 - 60, (attempts, logs)
    assert "Caught signal SIGUSR2" in logs and "timed-out" in logs


@pytest.mark.slurm
def test_a_preempted_run_is_requeued_and_resumes(tmp_path):
    study = unique_study("preempt")
    preemptor = f"{study}-preemptor"
    steps, every = 40_000, 10_000
    # a long time limit: the only USR2 is the preemption's
    launch = Launch(
        [
            "-m",
            "hydra/launcher=slurm",
            "hydra.launcher.partition=debug",
            "hydra.launcher.timeout_min=10",
            f"study={study}",
            "seed=0",
            f"steps={steps}",
            f"eval.every={every}",
            *RESUMABLE,
        ],
        tmp_path,
    )
    study_dir = tmp_path / "runs" / study
    try:
        deadline = time.time() + 120
        while not [p for p in study_dir.rglob("checkpoint.json") if ".submitit" not in p.parts]:
            assert launch.proc.poll() is None, launch.output()
            assert time.time() < deadline, "no checkpoint after 120 s\n" + launch.output() + job_logs(study_dir)
            time.sleep(0.2)
        # a job on the higher-tier partition that needs every CPU of the node: SLURM preempts ours
        submitted = time.time()
        sub = subprocess.run(
            [
                "sbatch",
                "--parsable",
                "--partition=preempt",
                f"--cpus-per-task={node_cpus()}",
                "--mem=100M",
                "--time=2",
                f"--job-name={preemptor}",
                f"--output={tmp_path}/preemptor.out",
                "--wrap",
                "sleep 5",
            ],
            capture_output=True,
            text=True,
            timeout=20,
        )
        assert sub.returncode == 0, sub.stderr
        preemptor_id = sub.stdout.strip().split(";")[0]
        launch.wait(timeout=240)
    finally:
        launch.stop([job_name(study), preemptor])
    (run,) = run_dirs(study_dir)
    logs = job_logs(study_dir)
    st = assert_whole_run(run, steps, every, logs)
    attempts = sacct_attempts(slurm_job(st))
    (pre,) = sacct_records(preemptor_id)
    assert pre["state"] == "COMPLETED" and pre["partition"] == "preempt", pre
    (pre_times,) = sacct_attempts(preemptor_id)
    assert [a["state"] for a in attempts][-1] == "COMPLETED" and len(attempts) >= 2, attempts
    first, last = attempts[0], attempts[-1]
    assert first["state"] in ("REQUEUED", "PREEMPTED"), attempts
    # the first attempt ended when the preemptor came, the preemptor ran while ours waited
    assert -2 < sacct_time(first["end"]) - submitted < 15, (attempts, submitted)
    assert sacct_time(first["end"]) <= sacct_time(pre_times["start"]) + 1, (attempts, pre_times)
    assert sacct_time(pre_times["end"]) <= sacct_time(last["start"]), (attempts, pre_times)
    assert "Caught signal SIGUSR2" in logs, logs
