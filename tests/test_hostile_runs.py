"""Torn state: lost logs and checkpoints, kills inside the last steps, signals, a real full disk,
resumes under other code. Nothing lost may pass as completed."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from ablate_rl import checkpoint, loop
from ablate_rl.loop import Run
from ablate_rl.study import compose_run
from helpers import cli, eval_frame, run_dirs
from test_faults import RESUMABLE


class Killed(BaseException):
    """Stands for SIGKILL inside one process: no handler of the run sees it as an error."""


@pytest.fixture(scope="module")
def cfg():
    return compose_run(RESUMABLE)


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cfg):
    run_dir = tmp_path_factory.mktemp("ref") / "run"
    assert Run(cfg, run_dir).execute() == "completed"
    return run_dir


def stopped_after(cfg, run_dir: Path, saves: int = 2) -> Path:
    """A run stopped by SIGTERM once it has written ``saves`` checkpoints."""
    real, count = checkpoint.save, []

    def save(*a, **k):
        real(*a, **k)
        count.append(1)
        if len(count) == saves:  # the loop's handler turns it into a stop at this checkpoint
            os.kill(os.getpid(), signal.SIGTERM)

    checkpoint.save = save
    try:
        assert Run(cfg, run_dir).execute() == "interrupted"
    finally:
        checkpoint.save = real
    return run_dir


def status(run_dir: Path) -> dict:
    return json.loads((run_dir / "status.json").read_text())


def same_logs(run_dir: Path, reference: Path) -> None:
    pd.testing.assert_frame_equal(eval_frame(run_dir), eval_frame(reference))
    pd.testing.assert_frame_equal(
        pd.read_csv(run_dir / "train.csv").drop(columns="wall_time"),
        pd.read_csv(reference / "train.csv").drop(columns="wall_time"),
    )


# -- lost logs -------------------------------------------------------------------------


@pytest.mark.parametrize("log", ["eval.csv", "train.csv"])
def test_a_deleted_log_is_refused_in_one_line_never_completed(tmp_path, cfg, log):
    run_dir = stopped_after(cfg, tmp_path / "run")
    (run_dir / log).unlink()
    with pytest.raises(RuntimeError) as e:  # checkpoint.Unusable
        Run(cfg, run_dir).execute()
    msg = str(e.value)
    assert "\n" not in msg and f"{log} is missing" in msg and "to train it anew" in msg
    assert status(run_dir)["state"] == "failed" and f"{log} is missing" in status(run_dir)["error"]
    with pytest.raises(RuntimeError):  # and so on every relaunch
        Run(cfg, run_dir).execute()


@pytest.mark.slow
def test_a_torn_row_inside_the_checkpointed_rows_resumes_from_the_previous_checkpoint(tmp_path, cfg, reference, capsys):
    run_dir = stopped_after(cfg, tmp_path / "run")
    latest = torch_load(run_dir / "checkpoint.pt")
    previous = torch_load(run_dir / "checkpoint.prev.pt")
    assert previous["loop"]["eval_rows"] < latest["loop"]["eval_rows"]
    with open(run_dir / "eval.csv", "r+b") as f:  # `truncate -s -10 eval.csv`
        f.truncate(os.path.getsize(run_dir / "eval.csv") - 10)
    assert Run(cfg, run_dir).execute() == "completed"
    assert status(run_dir)["resumed_from"] == previous["loop"]["step"]
    assert "checkpoint.pt cannot be used (eval.csv has" in capsys.readouterr().err
    same_logs(run_dir, reference)


def torch_load(path: Path) -> dict:
    import torch

    return torch.load(path, weights_only=True)


# -- dropped checkpoints -----------------------------------------------------------------


@pytest.mark.slow
def test_a_kill_right_after_the_rotation_resumes_from_the_previous_checkpoint(tmp_path, cfg, reference, capsys):
    run_dir = stopped_after(cfg, tmp_path / "run")
    expected_step = torch_load(run_dir / "checkpoint.pt")["loop"]["step"]
    real = os.replace

    def replace(src, dst):  # the kill comes right after checkpoint.pt -> checkpoint.prev.pt
        real(src, dst)
        if str(dst).endswith("checkpoint.prev.pt"):
            raise Killed

    checkpoint.os.replace = replace
    try:
        with pytest.raises(Killed):
            Run(cfg, run_dir).execute()
    finally:
        checkpoint.os.replace = real
    assert not (run_dir / "checkpoint.pt").exists()
    assert Run(cfg, run_dir).execute() == "completed"
    assert status(run_dir)["resumed_from"] == expected_step
    assert "resuming from checkpoint.prev.pt" in capsys.readouterr().err
    same_logs(run_dir, reference)


@pytest.mark.slow
def test_losing_every_checkpoint_is_said_and_recorded(tmp_path, cfg, capsys):
    run_dir = stopped_after(cfg, tmp_path / "run")
    for name in ("checkpoint.pt", "checkpoint.prev.pt"):
        with open(run_dir / name, "r+b") as f:
            f.truncate(100)
    assert Run(cfg, run_dir).execute() == "completed"
    err = capsys.readouterr().err
    assert "no intact checkpoint is left: training again from step 0" in err
    last = status(run_dir)["history"][-1]
    assert last["from_step"] == 0 and any("training again from step 0" in n for n in last["notes"])


# -- the last steps ----------------------------------------------------------------------


@pytest.mark.parametrize("when", ["after", "before"])
@pytest.mark.slow
def test_a_kill_around_the_checkpoint_removal_still_leaves_a_completed_run(tmp_path, cfg, when):
    run_dir = tmp_path / "run"
    real = checkpoint.remove

    def remove(d):
        if when == "after":
            real(d)
        raise Killed

    loop.checkpoint.remove = remove
    try:
        with pytest.raises(Killed):
            Run(cfg, run_dir).execute()
    finally:
        loop.checkpoint.remove = real
    assert status(run_dir)["state"] == "completed" and (run_dir / "model.pt").exists()
    assert Run(cfg, run_dir).execute() == "skipped"
    assert not checkpoint.exists(run_dir)  # what the kill left behind is cleaned up


# -- history of the code -----------------------------------------------------------------


@pytest.mark.slow
def test_a_resume_under_other_code_keeps_the_history_and_the_analysis_flags_it(tmp_path, cfg):
    from ablate_rl.analysis import load

    run_dir = stopped_after(cfg, tmp_path / "runs" / "adhoc" / "run")
    first = status(run_dir)
    (run_dir / "status.json").write_text(
        json.dumps(
            {
                **first,
                "git_rev": "0ld0ld0",
                "version": "0.0.1",
                "history": [{**first["history"][0], "git_rev": "0ld0ld0", "version": "0.0.1"}],
            }
        )
    )
    assert Run(cfg, run_dir).execute() == "completed"
    final = status(run_dir)
    assert final["git_rev"] == loop.git_rev() and final["attempts"] == 2  # top-level keys: this code
    old, new = final["history"]
    assert (old["git_rev"], old["version"], old["from_step"], old["to_step"]) == ("0ld0ld0", "0.0.1", 0, first["step"])
    assert (new["git_rev"], new["from_step"], new["to_step"], new["state"]) == (
        final["git_rev"],
        first["step"],
        final["step"],
        "completed",
    )
    issues = load.load_runs(tmp_path / "runs", use_cache=False).issues["issue"]
    assert any("resumed under other code" in i and "0ld0ld0" in i for i in issues), list(issues)


# -- signals (in a child process: the default actions would end pytest) --------------------


def drive(cwd: Path, patch: str, args: list[str]) -> subprocess.CompletedProcess:
    """``python -m ablate_rl args`` with ``patch`` run first (it may wrap ablate_rl functions)."""
    code = (
        f"import os, signal, sys\n{patch}\nfrom ablate_rl.__main__ import main\n"
        f"sys.argv = ['ablate_rl', *{args!r}]\nmain()\n"
    )
    env = {**os.environ, "MUJOCO_GL": "disable", "HYDRA_FULL_ERROR": "0"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


SELF_SIGNAL_AFTER_FIRST_SAVE = """
import ablate_rl.checkpoint as c
real = c.save
def save(*a, **k):
    real(*a, **k)
    for _ in range({times}):
        os.kill(os.getpid(), signal.{sig})
c.save = save
"""


@pytest.mark.slow
def test_sighup_is_treated_like_sigterm(tmp_path):
    proc = drive(tmp_path, SELF_SIGNAL_AFTER_FIRST_SAVE.format(sig="SIGHUP", times=1), RESUMABLE)
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(tmp_path)
    assert status(run_dir)["state"] == "interrupted" and "SIGHUP" in status(run_dir)["error"]
    cli(RESUMABLE, tmp_path)
    assert status(run_dir)["state"] == "completed" and status(run_dir)["resumed_from"]


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (docs/development.md)
def test_a_double_sigint_is_an_interruption_in_one_line(tmp_path):
    proc = drive(tmp_path, SELF_SIGNAL_AFTER_FIRST_SAVE.format(sig="SIGINT", times=2), RESUMABLE)
    assert proc.returncode == 130
    assert "Traceback" not in proc.stderr
    assert [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")] == [
        ln for ln in proc.stderr.splitlines() if ln.strip()
    ]
    (run_dir,) = run_dirs(tmp_path)
    assert status(run_dir)["state"] == "interrupted" and "second SIGINT" in status(run_dir)["error"]


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (docs/development.md)
def test_a_sigterm_while_the_run_is_built_stops_it_with_a_status(tmp_path):
    patch = """
import ablate_rl.loop as l
real = l.build
def build(cfg):
    os.kill(os.getpid(), signal.SIGTERM)
    return real(cfg)
l.build = build
"""
    proc = drive(tmp_path, patch, RESUMABLE)
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = run_dirs(tmp_path)
    assert status(run_dir)["state"] == "interrupted" and status(run_dir)["step"] == 0


# -- a real full disk ------------------------------------------------------------------


@pytest.fixture
def small_tmpfs(tmp_path):
    mount = tmp_path / "disk"
    mount.mkdir()
    if shutil.which("mount") is None or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mount)], capture_output=True, text=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


@pytest.mark.slow
def test_a_real_full_disk_fails_in_one_line_and_resumes_once_freed(small_tmpfs):
    args = [a for a in RESUMABLE if not a.startswith(("steps=", "eval.every="))] + ["steps=40000", "eval.every=2000"]
    env = {**os.environ, "MUJOCO_GL": "disable"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ablate_rl", *args],
        cwd=small_tmpfs,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 240
    while not list(small_tmpfs.rglob("checkpoint.json")):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    fill = small_tmpfs / "fill"
    subprocess.run(["dd", "if=/dev/zero", f"of={fill}", "bs=64k"], capture_output=True)  # until ENOSPC
    out, err = proc.communicate(timeout=240)
    assert proc.returncode == 1, (out, err)
    assert "Logging error" not in err and "Traceback" not in err, err
    assert len([ln for ln in err.splitlines() if ln.strip()]) <= 2, err  # the error, maybe one for run.log
    assert any(ln.startswith("error:") and "No space left on device" in ln for ln in err.splitlines()), err
    (run_dir,) = run_dirs(small_tmpfs)
    assert status(run_dir)["state"] == "failed" and "No space left" in status(run_dir)["error"]
    fill.unlink()
    cli(args, small_tmpfs)
    assert status(run_dir)["state"] == "completed" and status(run_dir)["resumed_from"]
