"""Fault injection: a full disk, a failing job inside a study, a locked folder."""

import json
import resource
import signal
import subprocess
import sys

import pytest
from filelock import FileLock

from helpers import TINY, cli, run_dirs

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


def _small_disk(limit_bytes: int):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past the limit fail with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return apply


@pytest.mark.slow
def test_full_disk_fails_clearly_and_keeps_logs_and_last_checkpoint(tmp_path):
    root = tmp_path / "full"
    root.mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "ablate_rl", *RESUMABLE],
        cwd=root,
        capture_output=True,
        text=True,
        preexec_fn=_small_disk(60_000),
        timeout=300,
    )
    assert proc.returncode == 1
    err = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "disk full or file-size limit" in err[0], proc.stderr
    (run,) = run_dirs(root)
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "failed" and "checkpoint" in status["error"]
    assert not (run / "checkpoint.pt.tmp").exists()
    rows = (run / "eval.csv").read_text().splitlines()
    assert rows[0].startswith("step,") and all(r.count(",") == rows[0].count(",") for r in rows)
    # with the disk freed, the same command resumes and completes
    cli(RESUMABLE, root)
    assert json.loads((run / "status.json").read_text())["state"] == "completed"


@pytest.mark.slow
def test_a_locked_run_in_a_study_is_skipped_and_the_rest_runs(tmp_path):
    tiny = [a for a in TINY if not a.startswith("seed")]
    cli([*tiny, "seed=0"], tmp_path)  # creates the folder layout for seed 0 ...
    (done,) = run_dirs(tmp_path)
    (done / "status.json").unlink()  # ... and makes it look unstarted (model.pt alone would be damaged)
    (done / "model.pt").unlink()
    with FileLock(done / "run.lock"):
        proc = cli([*tiny, "-m", "seed=range(2)"], tmp_path, check=False)
    assert "is being written by another process" in proc.stderr
    assert proc.returncode == 1 and "1 refused" in proc.stderr  # a refused job: the launch did not succeed
    (other,) = run_dirs(tmp_path)  # seed 1 ran; the locked folder was left untouched
    assert "seed=1" in other.name and not (done / "status.json").exists()


@pytest.mark.slow
def test_killing_a_local_multirun_stops_its_workers_at_a_checkpoint(tmp_path):
    """SIGKILL of the launcher: its loky workers notice, checkpoint, say interrupted, exit.

    (Two workers: joblib runs a single worker's jobs in the launcher's own process.)"""
    import os
    import time

    args = [
        sys.executable,
        "-m",
        "ablate_rl",
        "-m",
        "hydra/launcher=local",
        "seed=0,1",
        "steps=400000",
        "eval.every=200000",
        "eval.episodes=1",
        "progress=false",
    ]
    env = {**os.environ, "MUJOCO_GL": "disable", "ABLATE_RL_WORKERS": "2"}
    launcher = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: dict = {}
    try:
        deadline = time.monotonic() + 240  # generous: a loaded 2-core machine
        while len(workers) < 2:
            assert time.monotonic() < deadline and launcher.poll() is None, "the jobs never started"
            for run in run_dirs(tmp_path):  # a worker counts once it has updated (so its step is > 0)
                train = run / "train.csv"
                if train.exists() and len(train.read_text().splitlines()) > 1:
                    workers[run / "status.json"] = json.loads((run / "status.json").read_text())["pid"]
            time.sleep(0.2)
        assert launcher.pid not in workers.values()
        launcher.kill()
        launcher.wait()
        deadline = time.monotonic() + 120
        for path, worker in workers.items():
            while json.loads(path.read_text())["state"] != "interrupted":
                assert time.monotonic() < deadline, path.read_text()
                time.sleep(0.2)
            status = json.loads(path.read_text())
            assert "SIGTERM" in status["error"] and status["checkpoint_step"] == status["step"] > 0
            for _ in range(100):  # and the worker really exits
                try:
                    os.kill(worker, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.1)
            else:
                raise AssertionError(f"worker {worker} still runs after its launcher died")
    finally:
        launcher.kill()
        for worker in workers.values():
            try:
                os.kill(worker, signal.SIGKILL)
            except ProcessLookupError:
                pass
