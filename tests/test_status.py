"""``python -m ablate_rl.run.status``: true counts from what runs write, mid-study and after."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from ablate_rl.launch.study import plan
from ablate_rl.run import status
from helpers import TINY, run_dirs

HOST = socket.gethostname()


def dead_pid() -> int:
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def write_run(study, name, **fields):
    (study / name).mkdir(parents=True)
    (study / name / "status.json").write_text(json.dumps(fields))
    if fields.get("state") in ("completed", "diverged"):  # a finished run has its logs
        (study / name / "eval.csv").write_text(f"step,return_mean,wall_time\n0,1.0,0.1\n{fields['step']},2.0,0.2\n")
        (study / name / "train.csv").write_text("step,update,wall_time\n")


@pytest.fixture
def synthetic(tmp_path):
    """Two arms: a = completed, live running, stale running, queued; b = failed, diverged, queued."""
    study = tmp_path / "st"
    jobs = [("a", s) for s in range(4)] + [("b", s) for s in range(3)]
    study.mkdir()
    (study / "study.json").write_text(
        json.dumps(
            {
                "study": "st",
                "jobs": [
                    {"dir": f"algo={arm},seed={s}", "overrides": {"algo": arm, "seed": str(s)}} for arm, s in jobs
                ],
            }
        )
    )
    write_run(study, "algo=a,seed=0", state="completed", step=1000, steps=1000, wall_time=10.0)
    write_run(study, "algo=a,seed=1", state="running", step=500, steps=1000, wall_time=5.0, pid=os.getpid(), host=HOST)
    (study / "algo=a,seed=1" / "eval.csv").write_text(
        "step,return_mean,wall_time\n0,1.0,0.5\n600,2.0,4.0\n700,3.0,9"
    )  # last line torn: ignored
    write_run(study, "algo=a,seed=2", state="running", step=200, steps=1000, wall_time=2.0, pid=dead_pid(), host=HOST)
    write_run(
        study,
        "algo=b,seed=0",
        state="failed",
        step=300,
        steps=1000,
        wall_time=3.0,
        error="RuntimeError: boom\n  second line",
    )
    write_run(
        study, "algo=b,seed=1", state="diverged", step=400, steps=1000, wall_time=4.0, error="loss is inf at step 400"
    )
    return study


def test_counts_steps_rate_and_eta_by_hand(synthetic):
    views = status.collect(synthetic, squeue=None)
    arms, total = status.summarize(views)
    a, b = arms["algo=a"].counts, arms["algo=b"].counts
    assert a == {"completed": 1, "running": 1, "queued": 1, "interrupted": 1, "failed": 0, "diverged": 0, "damaged": 0}
    assert b == {"completed": 0, "running": 0, "queued": 1, "interrupted": 0, "failed": 1, "diverged": 1, "damaged": 0}
    # steps done: 1000 + 600 (eval.csv is newer than status.json) + 200 | 300 + 400
    assert arms["algo=a"].step == 1800 and arms["algo=b"].step == 700
    # to do: finished runs count what they did; the others their budget (queued: the median, 1000)
    assert arms["algo=a"].steps == 1000 + 1000 + 1000 + 1000 and arms["algo=b"].steps == 300 + 400 + 1000
    assert total["rate"] == pytest.approx(600 / 4.0)  # only the live run counts
    assert total["eta_s"] == pytest.approx((5700 - 2500) / 150.0)
    assert total["assumed_budget"] == 1000


def test_screen_lists_failed_diverged_and_stale_runs_with_their_first_error_line(synthetic, capsys):
    assert status.main([str(synthetic)]) == 0
    out = capsys.readouterr().out
    assert f"failed: {synthetic / 'algo=b,seed=0'}\n    RuntimeError: boom\n" in out
    assert "second line" not in out
    assert f"diverged: {synthetic / 'algo=b,seed=1'}\n    loss is inf at step 400" in out
    assert f"stale: its process is gone, relaunch to resume: {synthetic / 'algo=a,seed=2'}" in out
    assert "ETA 0m 21s" in out  # 3200 steps at 150/s
    assert [ln.split()[:3] for ln in out.splitlines()[2:5]] == [
        ["algo=a", "1", "1"],
        ["algo=b", "0", "0"],
        ["all", "1", "1"],
    ]
    assert status.main([str(synthetic), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["total"]["failed"] == 1 and data["total"]["queued"] == 2


def test_squeue_decides_for_slurm_runs(synthetic):
    write_run(
        synthetic,
        "algo=b,seed=2",
        state="running",
        step=10,
        steps=1000,
        wall_time=1.0,
        pid=dead_pid(),
        host="node7",
        slurm_job_id="4242",
    )
    by_dir = lambda views: {v.dir: v.state for v in views}  # noqa: E731
    assert by_dir(status.collect(synthetic, squeue={"4242", "17_3"}))["algo=b,seed=2"] == "running"
    assert by_dir(status.collect(synthetic, squeue={"17_3"}))["algo=b,seed=2"] == "interrupted"
    assert by_dir(status.collect(synthetic, squeue=None))["algo=b,seed=2"] == "running"  # another host: unknown


def test_not_a_study_is_one_line(tmp_path, capsys):
    assert status.main([str(tmp_path / "nope")]) == 1
    assert status.main([str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("error: ") for e in err)


@pytest.mark.slow
def test_a_real_study_mid_run_with_a_failing_run(tmp_path, monkeypatch):
    """Four sequential runs; seed 1 cannot write its first checkpoint (a directory sits where
    its temporary file goes) and fails. While seed 2 runs, status shows 1 completed, 1 failed,
    1 running, 1 queued; after the launcher is killed, seed 2 is stale, counted interrupted."""
    args = [*TINY, "algo.num_envs=2", "checkpoint.every=1000", "study=st", "seed=0,1,2,3"]  # a checkpoint at 2000
    monkeypatch.chdir(tmp_path)
    launch = plan(args, multirun=True)
    failing = launch.jobs[1].dir
    assert "seed=1" in failing.name
    (failing / "checkpoint.pt.tmp").mkdir(parents=True)
    env = {**os.environ, "MUJOCO_GL": "disable"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ablate_rl", "-m", *args],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    study = tmp_path / "runs" / "st"
    try:
        deadline = time.monotonic() + 400
        third = launch.jobs[2].dir / "status.json"
        while not (
            third.exists()
            and json.loads(third.read_text())["state"] == "running"
            and (launch.jobs[2].dir / "eval.csv").exists()
        ):
            assert time.monotonic() < deadline and proc.poll() is None, "the third run never started"
            time.sleep(0.2)
        views = status.collect(study)
        arms, total = status.summarize(views)
        assert (total["completed"], total["failed"], total["running"], total["queued"]) == (1, 1, 1, 1)
        failed = next(v for v in views if v.state == "failed")
        assert (
            failed.dir == failing.name
            and failed.error.startswith("IsADirectoryError")
            and "checkpoint.pt.tmp" in failed.error
        )
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    views = {v.dir: v for v in status.collect(study)}
    stale = views[launch.jobs[2].dir.name]
    assert stale.state == "interrupted" and stale.stale and "is gone" in stale.error
    assert len(run_dirs(study)) == 3


def test_arm_of_a_folder_name_keeps_list_values_whole():
    assert status.split_dirname("adaptive=[lrs,an],algo=ppo,seed=3") == ["adaptive=[lrs,an]", "algo=ppo", "seed=3"]
    assert status.arm_from_dirname("adaptive=[lrs,an],seed=3") == "adaptive=[lrs,an]"
    assert status.arm_from_dirname("seed=0") == "default" and status.split_dirname("") == []


HOSTILE = {  # what a file of one run holds -> the state status shows for that run
    "status.json is a JSON list": ("status.json", b"[1, 2]", "damaged"),
    "status.json is an int": ("status.json", b"7", "damaged"),
    "status.json is not UTF-8": ("status.json", b'{"state": "\xff"}', "damaged"),
    "status.json is {}": ("status.json", b"{}", "damaged"),
    "status.json has wrong types": (
        "status.json",
        b'{"state": "running", "step": "abc", "steps": [1], "wall_time": {}, "pid": "x", "host": 1, "error": 5}',
        "running",
    ),
    "status.json has a non-finite step": (
        "status.json",
        b'{"state": "running", "step": 1e999, "steps": "inf"}',
        "running",
    ),
    "eval.csv is not UTF-8": ("eval.csv", b"step,wall_time\n\xff,\xfe\n", "running"),
    "eval.csv has inf in a step cell": ("eval.csv", b"step,wall_time\ninf,1.0\n1e999,2\n", "running"),
    "completed without eval.csv": ("eval.csv", None, "damaged"),
    "completed, eval.csv cut short": ("eval.csv", b"step,return_mean,wall_time\n0,1.0,0.1\n", "damaged"),
}


@pytest.mark.parametrize("what", HOSTILE)
def test_a_malformed_file_is_one_flagged_run_never_a_crash(synthetic, what, capsys):
    name, data, state = HOSTILE[what]
    run = synthetic / ("algo=a,seed=0" if data is None or what.startswith("completed") else "algo=a,seed=1")
    if data is None:
        (run / name).unlink()
    else:
        (run / name).write_bytes(data)
    views = {v.dir: v for v in status.collect(synthetic, squeue=None)}
    assert views[run.name].state == state
    assert status.main([str(synthetic)]) == 0 and "progress" in capsys.readouterr().out


@pytest.mark.parametrize(
    "study_json",
    [
        b"[]",
        b'{"jobs": 3}',
        b'{"jobs": [1, {"dir": 2}, {"dir": "../../etc"}, {"dir": ".."}, {"nodir": 1}]}',
        b"\xff\xfe",
    ],
)
def test_a_malformed_study_json_leaves_the_runs_on_disk(synthetic, study_json):
    (synthetic / "study.json").write_bytes(study_json)
    views = status.collect(synthetic, squeue=None)
    assert len(views) == 5 and not any(".." in v.dir for v in views)  # the queued ones are study.json's


def test_a_log_linking_outside_the_runs_folder_is_not_read(synthetic, tmp_path):
    outside = tmp_path.parent / f"{tmp_path.name}_secret.csv"
    outside.write_text("step,wall_time\n999999,1.0\n")
    run = synthetic / "algo=a,seed=1"
    (run / "eval.csv").unlink()
    (run / "eval.csv").symlink_to(outside)
    view = {v.dir: v for v in status.collect(synthetic, squeue=None)}["algo=a,seed=1"]
    assert view.state == "damaged" and "outside" in view.error and view.step != 999999


def test_study_json_job_names_with_lists_are_kept(synthetic):
    (synthetic / "study.json").write_text(json.dumps({"jobs": [{"dir": "adaptive=[lrs,an],seed=0"}]}))
    views = status.collect(synthetic, squeue=None)
    assert "adaptive=[lrs,an],seed=0" in {v.dir for v in views}


def test_fifos_and_folders_are_never_opened(synthetic):
    os.mkfifo(synthetic / "algo=a,seed=1" / "train.csv")  # would block a reader forever
    (synthetic / "algo=b,seed=0" / "status.json").unlink()
    os.mkfifo(synthetic / "algo=b,seed=0" / "status.json")
    (synthetic / "algo=b,seed=1" / "eval.csv").unlink()
    (synthetic / "algo=b,seed=1" / "eval.csv").mkdir()
    views = {v.dir: v for v in status.collect(synthetic, squeue=None)}
    assert views["algo=a,seed=1"].state == "running"
    assert views["algo=b,seed=0"].state == "damaged" and "not a regular file" in views["algo=b,seed=0"].error
    assert (
        views["algo=b,seed=1"].state == "damaged" and "eval.csv is not a regular file" in views["algo=b,seed=1"].error
    )
