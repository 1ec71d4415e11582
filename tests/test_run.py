"""Real PPO runs: the run contract, determinism, resume after kills, faults."""

import json
import math
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from filelock import FileLock

from ablate_rl.algos.ppo import PPO
from ablate_rl.loop import Run
from ablate_rl.run.runfolder import RunLocked
from helpers import TINY, cli, compose_run, eval_frame, run_dirs

# Two envs: episode boundaries (where checkpoints are taken) every 2000 env steps.
RESUMABLE = [
    "steps=8192",
    "eval.every=1024",
    "eval.episodes=2",
    "algo.num_envs=2",
    "algo.batch_size=512",
    "algo.minibatch_size=128",
    "algo.epochs=2",
    "checkpoint.every=2000",
    "progress=false",
]


def test_short_run_writes_the_run_contract(tmp_path):
    cli(TINY, tmp_path)
    (run,) = run_dirs(tmp_path / "runs" / "adhoc")
    ev = pd.read_csv(run / "eval.csv")
    assert list(ev.columns[:4]) == ["step", "return_mean", "return_std", "wall_time"][:3] + ["return_min"]
    assert {"step", "return_mean", "return_std", "wall_time", "episodes"} <= set(ev.columns)
    assert ev.step.tolist() == [0, 1024, 2048] and (ev.episodes == 2).all()
    assert ev.return_mean.between(0, 1000).all()
    tr = pd.read_csv(run / "train.csv")
    for col in (
        "step",
        "policy_loss",
        "value_loss",
        "approx_kl",
        "kl",
        "entropy",
        "clip_fraction",
        "grad_norm",
        "lr",
        "epochs",
        "kl_stopped",
    ):
        assert col in tr.columns
    assert tr.step.tolist() == [512, 1024, 1536, 2048]
    assert tr.lr.is_monotonic_decreasing  # lrs is in PPO's default adaptive set
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "completed" and status["step"] == 2048 and status["steps"] == 2048
    for key in ("wall_time", "version", "git_rev", "host", "error"):
        assert key in status
    assert status["precision"] == {"networks": "float32"}
    assert (run / ".hydra" / "config.yaml").exists() and (run / ".hydra" / "overrides.yaml").exists()
    assert not (run / "checkpoint.pt").exists() and (run / "model.pt").exists()


@pytest.mark.slow
def test_same_config_and_seed_give_identical_logs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    cli([*TINY, "seed=5"], a)
    cli([*TINY, "seed=5"], b)
    (ra,), (rb,) = run_dirs(a), run_dirs(b)
    pd.testing.assert_frame_equal(eval_frame(ra), eval_frame(rb))
    ta, tb = (pd.read_csv(r / "train.csv").drop(columns="wall_time") for r in (ra, rb))
    pd.testing.assert_frame_equal(ta, tb)
    c = tmp_path / "c"
    c.mkdir()
    cli([*TINY, "seed=6"], c)
    assert not eval_frame(run_dirs(c)[0]).equals(eval_frame(ra))


def _launch(cwd, extra=()):
    return subprocess.Popen(
        [sys.executable, "-m", "ablate_rl", *RESUMABLE, *extra],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    root = tmp_path_factory.mktemp("ref")
    cli(RESUMABLE, root)
    (run,) = run_dirs(root)
    return run


def _wait_for_checkpoint(root, proc, name="checkpoint.json"):
    while not (list((root / "runs").rglob(name)) if (root / "runs").exists() else []):
        assert proc.poll() is None, proc.stdout.read()
        time.sleep(0.05)


# One of each family: on-policy (rollout buffer) and replay-based (replay buffer, targets).
FAMILIES = {
    "ppo": RESUMABLE,
    "td3": [
        "algo=td3",
        "algo.hidden=[32,32]",
        "algo.learning_starts=500",
        "steps=4000",
        "eval.every=1000",
        "eval.episodes=1",
        "checkpoint.every=1000",
        "log.train_every=500",
        "progress=false",
    ],
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.slow
def test_sigkill_then_relaunch_resumes_and_equals_an_uninterrupted_run(tmp_path, family):
    args = FAMILIES[family]
    ref_root = tmp_path / "ref"
    ref_root.mkdir()
    cli(args, ref_root)
    (reference,) = run_dirs(ref_root)
    proc = subprocess.Popen(
        [sys.executable, "-m", "ablate_rl", *args],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    _wait_for_checkpoint(tmp_path, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    (run,) = [d for d in run_dirs(tmp_path) if d != reference]
    assert json.loads((run / "status.json").read_text())["state"] == "running"  # killed: no chance to say
    out = cli(args, tmp_path)
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "completed" and status["resumed_from"] >= 1000, out.stdout
    ev = eval_frame(run)
    assert ev.step.is_unique and ev.step.tolist() == eval_frame(reference).step.tolist()
    pd.testing.assert_frame_equal(ev, eval_frame(reference))
    pd.testing.assert_frame_equal(
        pd.read_csv(run / "train.csv").drop(columns="wall_time"),
        pd.read_csv(reference / "train.csv").drop(columns="wall_time"),
    )


@pytest.mark.slow
def test_sigterm_checkpoints_then_a_corrupt_checkpoint_falls_back_to_the_previous(tmp_path, uninterrupted):
    proc = _launch(tmp_path)
    _wait_for_checkpoint(tmp_path, proc, "checkpoint.prev.json")  # two checkpoints exist
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 0
    (run,) = run_dirs(tmp_path)
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "interrupted" and "SIGTERM" in status["error"]
    assert (run / "checkpoint.prev.pt").exists()
    data = (run / "checkpoint.pt").read_bytes()
    (run / "checkpoint.pt").write_bytes(data[: len(data) // 2])  # a torn write
    out = cli(RESUMABLE, tmp_path)
    assert "corrupt" in out.stderr and "checkpoint.prev.pt" in out.stderr
    pd.testing.assert_frame_equal(eval_frame(run), eval_frame(uninterrupted))


def test_a_second_process_cannot_write_the_same_run_folder(tmp_path):
    run_cfg = compose_run(TINY)
    run_dir = tmp_path / "r"
    run_dir.mkdir()
    with FileLock(run_dir / "run.lock"):
        with pytest.raises(RunLocked, match="another process"):
            Run(run_cfg, run_dir).execute()
    assert not (run_dir / "eval.csv").exists()


def test_a_changed_config_in_the_same_folder_is_refused(tmp_path):
    run_dir = tmp_path / "r"
    assert Run(compose_run(TINY), run_dir).execute() == "completed"
    assert Run(compose_run(TINY), run_dir).execute() == "skipped"
    with pytest.raises(RunLocked, match="different configuration"):
        Run(compose_run([*TINY, "algo.lr=1e-3"]), run_dir).execute()


def test_divergence_stops_the_run_with_status_and_valid_logs(tmp_path, monkeypatch):
    real_update = PPO.update
    calls = []

    def update(self, step):
        metrics = real_update(self, step)
        calls.append(step)
        if len(calls) == 2:
            metrics["policy_loss"] = math.nan
        return metrics

    monkeypatch.setattr(PPO, "update", update)
    run_dir = tmp_path / "r"
    assert Run(compose_run(TINY), run_dir).execute() == "diverged"
    status = json.loads((run_dir / "status.json").read_text())
    assert status["state"] == "diverged" and status["diverged_metric"] == "policy_loss"
    assert status["step"] == 1024
    ev = pd.read_csv(run_dir / "eval.csv")
    assert ev.step.tolist() == [0, 1024][: len(ev)] and len(pd.read_csv(run_dir / "train.csv")) == 1
