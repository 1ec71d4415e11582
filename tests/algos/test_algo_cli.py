"""A short real run of each algorithm through the CLI, twice: valid records, same numbers.

Both runs are jobs of one multirun (Hydra's basic launcher runs them one after the other
in the same process, as a joblib worker would), so nothing may leak from one run into the
next. They differ only in ``checkpoint.every``, which changes the run folder and nothing
that is computed before the first checkpoint (none is taken in 600 steps).
"""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

TINY = {
    "trpo": ["algo.batch_size=200", "algo.num_envs=2", "algo.value_epochs=5"],
    "td3": ["algo.batch_size=16", "algo.learning_starts=200", "algo.warmup_steps=100"],
    "sac": ["algo.batch_size=16", "algo.learning_starts=200", "algo.warmup_steps=100"],
    "cgp": ["algo.batch_size=16", "algo.learning_starts=200", "algo.cem_samples=16", "algo.cem_elites=4"],
}
COMMON = [
    "env=cartpole_swingup",
    "steps=600",
    "eval.every=300",
    "eval.episodes=2",
    "algo.hidden=[32,32]",
    "study=cli",
    "progress=false",
]


def run_twice(algo: str, cwd: Path) -> list[Path]:
    env = {**os.environ, "MUJOCO_GL": "disable"}
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "ablate_rl",
            "-m",
            f"algo={algo}",
            *COMMON,
            *TINY[algo],
            "checkpoint.every=100000,100001",
        ],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return sorted(p for p in (cwd / "runs" / "cli").iterdir() if p.is_dir())


def read(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def without_wall_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


@pytest.mark.parametrize("algo", sorted(TINY))
@pytest.mark.slow
def test_cli_run_is_valid_and_deterministic(algo, tmp_path):
    first, second = run_twice(algo, tmp_path)
    status = json.loads((first / "status.json").read_text())
    assert status["state"] == "completed" and status["step"] == 600
    evals = read(first / "eval.csv")
    assert [int(r["step"]) for r in evals] == [0, 300, 600]
    assert all(math.isfinite(float(r["return_mean"])) for r in evals)
    train = read(first / "train.csv")
    assert train and all(int(r["step"]) <= 600 for r in train)
    assert json.loads((second / "status.json").read_text())["state"] == "completed"
    assert without_wall_time(read(second / "eval.csv")) == without_wall_time(evals)
    assert without_wall_time(read(second / "train.csv")) == without_wall_time(train)
