"""Fixtures for the analysis tests: synthetic run trees written per docs/run_contract.md."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

try:
    import ablate_rl  # noqa: F401
except ImportError:  # not installed: test the checkout
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))

import synthetic  # noqa: E402

INIT_ARMS = {"lecun": {"init": "lecun"}, "orthogonal": {"init": "orthogonal"}}


def run_dir(study_dir: Path, init: str, env: str, seed: int) -> Path:
    return study_dir / synthetic.job_dirname({"algo": "td3", "init": init, "env": env, "seed": seed})


def set_state(path: Path, state: str) -> None:
    status = json.loads((path / "status.json").read_text())
    status["state"] = state
    (path / "status.json").write_text(json.dumps(status))


@pytest.fixture
def broken_tree(tmp_path) -> dict:
    """Two studies with one of each defect the completeness report must name.

    `init_a` (with study.json): 2 arms x 2 envs x 3 seeds, then a truncated eval.csv, an
    empty eval.csv, a failed run, a deleted run (missing seed), a run without .hydra/, a
    diverged run and an eval.csv with an older header. `norm_b` has no study.json and one
    seed missing from one arm.
    """
    root = tmp_path / "runs"
    study = synthetic.make_study(
        root, "init_a", INIT_ARMS, {"lecun": 400.0, "orthogonal": 700.0}, algo="td3", baseline={"init": "orthogonal"}
    )
    env1, env2 = "cartpole_balance", "cartpole_swingup"
    paths = {
        "truncated": run_dir(study, "lecun", env1, 0),
        "empty": run_dir(study, "lecun", env1, 1),
        "failed": run_dir(study, "lecun", env2, 0),
        "deleted": run_dir(study, "lecun", env2, 2),
        "no_hydra": run_dir(study, "orthogonal", env1, 0),
        "diverged": run_dir(study, "orthogonal", env1, 1),
        "old_columns": run_dir(study, "orthogonal", env2, 0),
    }
    data = (paths["truncated"] / "eval.csv").read_bytes()
    (paths["truncated"] / "eval.csv").write_bytes(data[:-4])
    (paths["empty"] / "eval.csv").write_text("")
    set_state(paths["failed"], "failed")
    shutil.rmtree(paths["deleted"])
    shutil.rmtree(paths["no_hydra"] / ".hydra")
    set_state(paths["diverged"], "diverged")
    text = (paths["old_columns"] / "eval.csv").read_text().replace("return_mean", "return", 1)
    (paths["old_columns"] / "eval.csv").write_text(text)

    norm = synthetic.make_study(
        root,
        "norm_b",
        {"none": {"normalization": "none"}, "obs": {"normalization": "obs"}},
        {"none": 300.0, "obs": 500.0},
        envs=(env1,),
        study_json=False,
    )
    gone = norm / synthetic.job_dirname({"algo": "ppo", "normalization": "obs", "env": env1, "seed": 2})
    shutil.rmtree(gone)
    return {"root": root, **paths, "norm_missing": gone}
