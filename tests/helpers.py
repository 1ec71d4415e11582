"""Shared test helpers: compose configs like the CLI does, run the CLI for real."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from ablate_rl.launch.study import CONF_DIR, load_stored
from ablate_rl.run.config import RunConfig, validate

#: A budget that makes a real PPO run take about a second.
TINY = [
    "steps=2048",
    "eval.every=1024",
    "eval.episodes=2",
    "algo.batch_size=512",
    "algo.minibatch_size=128",
    "algo.epochs=2",
    "progress=false",
]


def compose_run(overrides: list[str]) -> RunConfig:
    return validate(composed(overrides))


def composed(overrides: list[str]):
    load_stored()  # the algorithms' and techniques' config entries (ConfigStore), as the command line stores them first
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose("config", overrides=overrides)


def cli(args: list[str], cwd: Path, check: bool = True, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "disable", "HYDRA_FULL_ERROR": "0"}
    proc = subprocess.run(
        [sys.executable, "-m", "ablate_rl", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300, **kw
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
    return proc


def run_dirs(root: Path) -> list[Path]:
    return sorted(p.parent for p in Path(root).rglob("status.json"))


def eval_frame(run_dir: Path) -> pd.DataFrame:
    return pd.read_csv(run_dir / "eval.csv").drop(columns=["wall_time"])


def to_yaml(cfg) -> str:
    return OmegaConf.to_yaml(cfg)


def assert_plan_refused(sweep: str, words) -> None:
    """Planning study ``sweep`` fails in one line holding every one of ``words``."""
    import pytest

    from ablate_rl.launch.study import plan
    from ablate_rl.run.config import ConfigError

    with pytest.raises(ConfigError) as e:
        plan([f"sweep={sweep}"], multirun=True)
    assert "\n" not in str(e.value)
    for w in words:
        assert w in str(e.value), str(e.value)
