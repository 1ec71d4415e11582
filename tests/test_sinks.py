"""Live sinks: fed from the CSV rows, bookkeeping only, each point exactly once after kill + resume."""

from __future__ import annotations

import csv
import importlib.util
import json
import signal
import subprocess
import sys
import time
import types

import pytest

from ablate_rl.config.contract import config_hash
from ablate_rl.launch.study import plan
from ablate_rl.run import sinks
from helpers import TINY, cli, compose_run, run_dirs

RESUMABLE = [
    "steps=8192",
    "eval.every=1024",
    "eval.episodes=1",
    "algo.num_envs=2",
    "algo.batch_size=512",
    "algo.minibatch_size=128",
    "algo.epochs=1",
    "checkpoint.every=2000",
    "progress=false",
]


def test_sink_keys_are_bookkeeping(tmp_runs):
    base = compose_run(TINY)
    live = compose_run([*TINY, "log.tensorboard=true"])
    assert live.log.tensorboard and config_hash(live) == config_hash(base)
    assert plan([*TINY, "log.tensorboard=true"], False).jobs[0].dir == plan(TINY, False).jobs[0].dir


@pytest.mark.skipif(importlib.util.find_spec("wandb") is not None, reason="wandb is installed here")
def test_selected_but_missing_sink_is_one_line_before_training(tmp_path):
    proc = cli([*TINY, "log.wandb=true"], tmp_path, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "error: log.wandb=true needs the wandb package, which is not installed: "
        "pip install -e '.[wandb]' (or set log.wandb=false)"
    )
    assert not (tmp_path / "runs").exists()


@pytest.mark.skipif(importlib.util.find_spec("wandb") is not None, reason="wandb is installed here")
def test_a_missing_sink_is_refused_at_launch_not_when_a_config_is_read(tmp_path):
    assert compose_run([*TINY, "log.wandb=true"]).log.wandb  # a finished run's config reads without it
    proc = cli([*TINY, "log.wandb=true", "seed=0,1", "-m"], tmp_path, check=False)  # every job before any starts
    assert proc.returncode == 2 and proc.stderr.strip().startswith("error: log.wandb=true needs the wandb package")
    assert not (tmp_path / "runs").exists()
    proc = cli(["--config-name", "config", *TINY, "log.wandb=true"], tmp_path, check=False)  # Hydra's own launch
    assert proc.returncode == 2 and proc.stderr.strip().startswith("error: log.wandb=true needs the wandb package")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def tb_scalars(log_dir) -> dict[str, list[tuple[int, float]]]:
    """Every scalar record in the event files, as TensorBoard's own loader reads them."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
    from tensorboard.util import tensor_util

    out: dict[str, list] = {}
    for path in sorted(log_dir.glob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for v in event.summary.value:
                value = float(tensor_util.make_ndarray(v.tensor)) if v.HasField("tensor") else v.simple_value
                out.setdefault(v.tag, []).append((event.step, value))
    return out


@pytest.mark.skipif(importlib.util.find_spec("tensorboard") is None, reason="tensorboard is not installed")
@pytest.mark.slow
def test_tensorboard_holds_each_point_once_after_kill_and_resume(tmp_path):
    import os

    args = [*RESUMABLE, "log.tensorboard=true"]
    env = {**os.environ, "MUJOCO_GL": "disable"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ablate_rl", *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 400
        while True:  # kill once rows past the checkpoint exist: they will be written again
            assert time.monotonic() < deadline and proc.poll() is None, "no checkpoint before the end"
            runs = run_dirs(tmp_path)
            if runs and (runs[0] / "checkpoint.json").exists() and (runs[0] / "eval.csv").exists():
                ckpt = json.loads((runs[0] / "checkpoint.json").read_text())["step"]
                rows = read_csv(runs[0] / "eval.csv")
                if rows and int(rows[-1]["step"]) > ckpt:
                    break
            time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    (run,) = run_dirs(tmp_path)
    assert json.loads((run / "status.json").read_text())["state"] == "running"  # killed, not stopped
    cli(args, tmp_path)
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "completed" and status["attempts"] == 2
    got = tb_scalars(run / "tensorboard")
    evals = read_csv(run / "eval.csv")
    assert [int(r["step"]) for r in evals] == list(range(0, 8193, 1024))
    assert got["eval/return_mean"] == [
        (int(r["step"]), pytest.approx(float(r["return_mean"]), rel=1e-6)) for r in evals
    ]
    train = read_csv(run / "train.csv")
    loss = [(int(r["step"]), float(r["value_loss"])) for r in train if r["value_loss"] != "nan"]
    assert got["train/value_loss"] == [(s, pytest.approx(v, rel=1e-6, abs=1e-9)) for s, v in loss]
    assert "eval/step" not in got and "eval/train_return" in got  # NaN rows are skipped, not zeros
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tensorboard"))
    acc.Reload()
    assert [e.step for e in acc.Scalars("eval/return_mean")] == [int(r["step"]) for r in evals]


class FakeWandb(types.ModuleType):
    """Records what the sink hands to ``wandb`` (the package is an optional extra)."""

    def __init__(self):
        super().__init__("wandb")
        self.runs = []

    def init(self, **kw):
        run = types.SimpleNamespace(kw=kw, logged=[], finished=False, metrics={})
        run.log = run.logged.append
        run.define_metric = lambda name, step_metric: run.metrics.__setitem__(name, step_metric)
        run.finish = lambda: setattr(run, "finished", True)
        self.runs.append(run)
        return run


def test_wandb_offline_grouped_tagged_and_replayed_on_resume(tmp_path, monkeypatch):
    from ablate_rl.logger import CSVLog

    fake = FakeWandb()
    monkeypatch.setitem(sys.modules, "wandb", fake)
    cfg = compose_run([*TINY, "study=st", "seed=3", "adaptive=[lrs]"])
    cfg.log.wandb = True
    run_dir = tmp_path / "adaptive=[lrs],seed=3"
    run_dir.mkdir()
    eval_log, train_log = CSVLog(run_dir / "eval.csv"), CSVLog(run_dir / "train.csv")
    out = sinks.open_sinks(cfg, run_dir, eval_log, train_log)
    for step in (0, 1024, 2048):
        eval_log.write({"step": step, "return_mean": step / 10, "train_return": float("nan")})
    out.close()
    first = fake.runs[0]
    assert first.kw["mode"] == "offline" and first.kw["group"] == "st" and first.finished
    assert first.kw["tags"] == ["adaptive=[lrs]", "seed=3"] and first.kw["id"] == config_hash(cfg)
    assert first.metrics == {"eval/*": "eval/step", "train/*": "train/step"}
    assert first.logged == [{"eval/return_mean": s / 10, "eval/step": s} for s in (0, 1024, 2048)]
    # a resume whose checkpoint had seen two rows: the kept rows, replayed, then the new ones
    eval_log.close()
    (run_dir / "wandb").mkdir()
    eval_log = CSVLog(run_dir / "eval.csv", resume_rows=2)
    sinks.open_sinks(cfg, run_dir, eval_log, CSVLog(run_dir / "train.csv", resume_rows=0))
    eval_log.write({"step": 2048, "return_mean": 204.8, "train_return": 1.0})
    assert not (run_dir / "wandb").exists()  # the offline run is rewritten, not appended to
    assert fake.runs[1].logged == [
        {"eval/return_mean": 0.0, "eval/step": 0},
        {"eval/return_mean": 102.4, "eval/step": 1024},
        {"eval/return_mean": 204.8, "eval/train_return": 1.0, "eval/step": 2048},
    ]
