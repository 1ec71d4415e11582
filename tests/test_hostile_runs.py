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

import numpy as np
import pandas as pd
import pytest

from ablate_rl import loop
from ablate_rl.launch.study import compose_run
from ablate_rl.loop import Run
from ablate_rl.run import checkpoint, provenance, stopping
from ablate_rl.tools import evaluate
from helpers import TINY, cli, eval_frame, run_dirs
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
    assert final["git_rev"] == provenance.git_rev() and final["attempts"] == 2  # top-level keys: this code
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
import ablate_rl.run.checkpoint as c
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


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_a_double_sigint_is_an_interruption_in_one_line(tmp_path):
    proc = drive(tmp_path, SELF_SIGNAL_AFTER_FIRST_SAVE.format(sig="SIGINT", times=2), RESUMABLE)
    assert proc.returncode == 130
    assert "Traceback" not in proc.stderr
    assert [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")] == [
        ln for ln in proc.stderr.splitlines() if ln.strip()
    ]
    (run_dir,) = run_dirs(tmp_path)
    assert status(run_dir)["state"] == "interrupted" and "second SIGINT" in status(run_dir)["error"]


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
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


# -- runs that never update, absurd updates ---------------------------


@pytest.mark.parametrize(
    "overrides,key",
    [
        (["algo=ppo", "algo.batch_size=4096", "steps=2048", "eval.every=1024"], "algo.batch_size=4096"),
        (["algo=trpo", "steps=4000", "eval.every=1000"], "algo.batch_size=5000"),
        (["algo=td3", "algo.learning_starts=3000", "steps=2048", "eval.every=1024"], "algo.learning_starts=3000"),
        (["algo=sac", "algo.warmup_steps=3000", "steps=2048", "eval.every=1024"], "algo.warmup_steps=3000"),
        (["algo=cgp", "algo.learning_starts=2047", "algo.update_every=7", "steps=2048", "eval.every=1024"], "2051"),
    ],
)
def test_a_run_that_would_never_update_is_refused_in_one_line(overrides, key):
    from ablate_rl.run.config import ConfigError

    with pytest.raises(ConfigError) as e:
        compose_run(overrides)
    msg = str(e.value)
    assert "\n" not in msg and key in msg and "would never update" in msg and "steps=" in msg


def test_the_first_update_comes_at_the_step_validation_computes():
    """``config.first_update`` against the agents' own ``ready()``, for every algorithm."""
    from ablate_rl.algos import registry
    from ablate_rl.build import build
    from ablate_rl.run.config import first_update

    small = {
        "ppo": ["algo.batch_size=96", "algo.num_envs=4", "algo.minibatch_size=32"],
        "trpo": ["algo.batch_size=100", "algo.num_envs=5"],
        "td3": ["algo.learning_starts=33", "algo.update_every=7", "algo.buffer_size=1000"],
        "sac": ["algo.warmup_steps=41", "algo.learning_starts=12", "algo.buffer_size=1000"],
        "cgp": ["algo.learning_starts=20", "algo.update_every=6", "algo.buffer_size=1000", "algo.cem_samples=8"],
    }
    assert sorted(small) == registry.names()
    for algo, overrides in small.items():
        run = compose_run([f"algo={algo}", "algo.hidden=[8]", "steps=1000", "eval.every=1000", *overrides])
        built = build(run)
        envs, agent = built.envs, built.agent
        obs, step = envs.reset(), 0
        while not agent.ready():
            actions = agent.act(obs, explore=True)
            next_obs = envs.step(actions)
            agent.observe(obs, actions, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated)
            obs, step = next_obs, step + envs.num_envs
        assert step == first_update(run.algo, registry.load()[algo].family)[0], algo


@pytest.mark.parametrize(
    "overrides,key",
    [
        (["algo=ppo", "algo.epochs=1000000000"], "algo.epochs=1000000000"),
        (["algo=ppo", "algo.batch_size=20000000", "algo.epochs=1", "steps=20000000"], "algo.batch_size=20000000"),
        (["algo=trpo", "algo.cg_iters=100000"], "algo.cg_iters=100000"),
        (["algo=trpo", "algo.value_epochs=100000"], "algo.value_epochs=100000"),
        (["algo=td3", "algo.gradient_steps=1000000"], "algo.gradient_steps=1000000"),
        (["algo=sac", "algo.batch_size=100000000"], "algo.batch_size=100000000"),
        (["algo=cgp", "algo.cem_samples=100000", "algo.cem_elites=6"], "algo.cem_samples=100000"),
        (["algo=cgp", "algo.cem_iters=100000"], "algo.cem_iters=100000"),
    ],
)
def test_an_absurd_update_is_refused_in_one_line(overrides, key):
    from ablate_rl.config.checks import UPDATE_SAMPLES_MAX
    from ablate_rl.run.config import ConfigError

    with pytest.raises(ConfigError) as e:
        compose_run(overrides)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(key) and f"at most {UPDATE_SAMPLES_MAX:,}" in msg


def test_a_huge_epochs_count_is_refused_by_the_cli_before_anything_is_made(tmp_path):
    proc = cli(["algo.epochs=1000000000"], tmp_path, check=False)
    assert proc.returncode == 2 and proc.stderr.startswith("error: algo.epochs=1000000000 is not allowed")
    assert not list(tmp_path.iterdir())


# -- a stop inside an update ---------------------------------------------


@pytest.fixture
def short_grace(monkeypatch):
    monkeypatch.setattr(stopping, "STOP_GRACE_S", 0.3)
    return 0.3


def test_a_sigterm_inside_a_long_update_stops_the_run_within_seconds(tmp_path, short_grace, monkeypatch):
    from ablate_rl.algos import ppo

    cfg = compose_run([*RESUMABLE, "algo.epochs=4000"])  # an update of 16000 minibatch steps
    real, sent = ppo.PPO.update, []

    def update(self, step):
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGTERM)  # at the start of the first update
        return real(self, step)

    monkeypatch.setattr(ppo.PPO, "update", update)
    run_dir = tmp_path / "run"
    assert Run(cfg, run_dir).execute() == "interrupted"
    assert time.monotonic() - sent[0] < short_grace + 5 and len(sent) == 1
    s = status(run_dir)
    assert "stopped by SIGTERM where it was" in s["error"] and "resume from the last checkpoint (step 0)" in s["error"]


def test_a_run_stopped_inside_an_update_resumes_to_the_same_results(tmp_path, cfg, reference, short_grace, monkeypatch):
    from ablate_rl.algos import ppo

    real_save, real_update, saved, sent = checkpoint.save, ppo.PPO.update, [], []

    def save(*a, **k):
        real_save(*a, **k)
        saved.append(1)

    def update(self, step):
        if saved and not sent:  # the first update after the first checkpoint: a SIGTERM, no boundary in time
            sent.append(step)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(short_grace + 0.1)
        return real_update(self, step)

    monkeypatch.setattr(checkpoint, "save", save)
    monkeypatch.setattr(ppo.PPO, "update", update)
    run_dir = tmp_path / "run"
    assert Run(cfg, run_dir).execute() == "interrupted"
    s = status(run_dir)
    assert s["step"] == sent[0] and "where it was" in s["error"] and f"(step {s['checkpoint_step']})" in s["error"]
    monkeypatch.undo()
    assert Run(cfg, run_dir).execute() == "completed"
    assert status(run_dir)["resumed_from"] == s["checkpoint_step"]
    same_logs(run_dir, reference)


@pytest.mark.parametrize("algo", ["trpo", "cgp"])
def test_the_searches_inside_an_update_and_evaluations_stop_once_the_stop_is_due(algo):
    """TRPO's conjugate gradient and line search, CGP's CEM, every evaluation episode and every
    optimiser step poll the stop (``Agent.stop_point``)."""
    import torch

    from ablate_rl.algos.base import StopNow
    from ablate_rl.build import build

    run = compose_run([f"algo={algo}", "algo.hidden=[8]", "steps=5000", "eval.every=1000", "eval.episodes=1"])
    built = build(run)
    agent, obs = built.agent, torch.zeros(4, built.envs.obs_dim)
    due = []
    agent.watch_stop(lambda: bool(due))
    due.append(1)
    with pytest.raises(StopNow):
        loop.evaluate(agent, built.eval_envs, 0)
    with pytest.raises(StopNow):
        if algo == "trpo":
            agent.policy_step(obs, torch.zeros(4, built.envs.act_dim), torch.ones(4))
        else:
            agent.search(agent.search_q(agent.critic, 0), obs)
    opt = next(iter(agent.optimizers().values()))
    with pytest.raises(StopNow):
        opt.step()
    due.clear()
    opt.step()  # no stop due: nothing happens


# -- evaluate, cost and tune on bad input ------------------------


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("trained")
    cli(TINY, root)
    (run_dir,) = run_dirs(root)
    return run_dir


def copied(run_dir: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "run"
    shutil.copytree(run_dir, dst)
    return dst


def only_error(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error: ") and "Traceback" not in err[0], err
    return err[0]


@pytest.fixture
def never_scored(monkeypatch):
    """Fails the test if ``evaluate`` scores an episode."""

    def refuse(*a, **k):
        raise AssertionError("episodes were scored")

    monkeypatch.setattr(evaluate, "episode_returns", refuse)


def test_evaluate_caps_its_episodes_like_training_and_scores_one_without_a_ci(trained, tmp_path, capsys):
    with pytest.raises(SystemExit):
        evaluate.main([str(trained), "--episodes", "100000"])
    assert "--episodes=100000 is not allowed: a whole number in [1, 1000]" in capsys.readouterr().err
    assert evaluate.main([str(trained), "--episodes", "1", "--out", str(tmp_path / "o")]) == 0
    assert "no CI (one episode)" in capsys.readouterr().out
    summary = json.loads((tmp_path / "o" / "evaluate.json").read_text())
    assert summary["episodes"] == 1 and summary["ci_low"] != summary["ci_low"]  # NaN
    assert len(pd.read_csv(tmp_path / "o" / "evaluate.csv")) == 1


@pytest.mark.parametrize(
    "damage,said",
    [
        (lambda run: __import__("torch").save(__import__("torch").zeros(3), run / "model.pt"), "holds no agent"),
        (lambda run: (run / ".hydra" / "config.yaml").write_bytes(b"algo: [\xff\n  : :"), "not a readable config"),
        (lambda run: (run / ".hydra" / "config.yaml").write_text("- 1\n- 2\n"), "not a mapping"),
        (lambda run: (run / ".hydra" / "config.yaml").write_text("algo: 3\n"), "algo"),
    ],
    ids=["bare-tensor-model", "garbled-config", "config-a-list", "algo-a-number"],
)
def test_evaluate_refuses_a_damaged_run_in_one_line(trained, tmp_path, capsys, never_scored, damage, said):
    run = copied(trained, tmp_path)
    damage(run)
    assert evaluate.main([str(run), "--episodes", "2", "--out", str(tmp_path / "o")]) == 1
    assert said in only_error(capsys)


def test_evaluate_checks_its_out_before_scoring(trained, tmp_path, capsys, never_scored):
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file", tmp_path / "file" / "below"):
        assert evaluate.main([str(trained), "--episodes", "2", "--out", str(out)]) == 1
        assert "--out" in only_error(capsys) or "cannot create" in only_error(capsys)
    assert (tmp_path / "file").read_text() == "x"


def test_evaluate_on_a_full_disk_keeps_the_earlier_results(trained, tmp_path, capsys, monkeypatch):
    import errno

    out = tmp_path / "o"
    assert evaluate.main([str(trained), "--episodes", "2", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()

    class Full:
        def __init__(self, fd, mode):
            os.close(fd)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(evaluate.os, "fdopen", Full)  # logger.atomic_write_bytes writes through it
    assert evaluate.main([str(trained), "--episodes", "3", "--out", str(out)]) == 1
    assert "No space left on device" in only_error(capsys)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # intact, no .tmp left


def test_cost_check_flags_wrong_typed_status_fields_and_reports_the_rest(trained, tmp_path, capsys):
    from ablate_rl.tools import cost

    study = tmp_path / "study"
    shutil.copytree(trained, study / "good")
    bad = {"wall_time": "abc", "started": [1], "cpu": "x86", "attempts": 1.5, "state": 3}
    for key, value in bad.items():
        shutil.copytree(trained, study / f"bad_{key}")
        s = status(study / f"bad_{key}")
        (study / f"bad_{key}" / "status.json").write_text(json.dumps({**s, key: value}))
    (study / "bad_inf").mkdir()
    (study / "bad_inf" / "status.json").write_text('{"state": "completed", "wall_time": Infinity}')
    assert cost.main(["--check", str(study)]) == 0
    out = capsys.readouterr().out
    assert "| good |" in out and "1 runs compared, 6 left out" in out
    for key in [*bad, "wall_time is inf"]:
        assert any(ln.startswith("- bad_") and key in ln for ln in out.splitlines()), (key, out)


@pytest.mark.parametrize(
    "space,said",
    [
        ("algo.activation=choice:,", "no empty choice"),
        ("algo.lr=log:1e-5:inf", "finite"),
        ("algo.epochs=int:1.5:3", "whole numbers"),
        ("algo.epochs=int:1e30:1e31", "algo.epochs=1000000000000000019884624838656 is not allowed"),
        ("algo.epochs=int:1:1e30", "--param algo.epochs: the value 1000000000000000019884624838656"),
        ("algo.activation=choice:tanh,sigmoid", "--param algo.activation: the value 'sigmoid'"),
    ],
)
def test_tune_refuses_a_space_no_trial_could_run_before_any_trial(tmp_runs, capsys, space, said):
    from ablate_rl.tools import tune

    assert tune.main(["t", "--param", space]) == 2
    assert said in only_error(capsys)
    assert not (tmp_runs / "runs").exists()


def test_tune_checks_its_out_before_any_trial(tmp_runs, capsys):
    from ablate_rl.tools import tune

    (tmp_runs / "folder").mkdir()
    (tmp_runs / "file").write_text("x")
    for out, said in (("folder", "is not a regular file"), ("file/best.yaml", "is in the way")):
        assert tune.main(["t", "--param", "algo.lr=log:1e-4:1e-3", "--out", out]) == 2
        assert said in only_error(capsys)
    assert not (tmp_runs / "runs").exists()


def test_tune_reads_a_bad_eval_csv_as_no_score(tmp_path):
    from ablate_rl.tools import tune

    run = tmp_path / "run"
    run.mkdir()
    for data in (b"step,return_mean\n0,1.0\n1000,\xff\n", b"step,return_mean\ninf,1.0\n", b"\xff\xfe", b""):
        (run / "eval.csv").write_bytes(data)
        column = tune.eval_column(run)
        assert column is None or not np.isfinite(column.iloc[-1])
    (run / "eval.csv").unlink()
    os.mkfifo(run / "eval.csv")  # never opened
    assert tune.eval_column(run) is None


@pytest.mark.slow
def test_a_killed_tuner_takes_a_trial_inside_a_long_update_with_it(tmp_path):
    """SIGKILL of the tuner while its trial's run is inside a long update: the launcher gets SIGTERM
    (PR_SET_PDEATHSIG), the run stops where it is once ``stopping.STOP_GRACE_S`` passes, and exits."""
    cmd = [sys.executable, "-m", "ablate_rl.tools.tune", "k", "--param", "algo.epochs=int:3000:4000", "--seeds", "1"]
    cmd += ["--launcher", "local", "--", *[a for a in TINY if not a.startswith("algo.epochs")]]
    with open(tmp_path / "tune.log", "w") as log:
        proc = subprocess.Popen(cmd, cwd=tmp_path, env={**os.environ, "MUJOCO_GL": "disable"}, stdout=log, stderr=log)
    try:
        deadline = time.monotonic() + 300
        trains = lambda: [r for r in run_dirs(tmp_path / "runs") if len(read(r / "train.csv").splitlines()) > 1]  # noqa: E731
        while not trains():  # its first update is done: it is in the next rollout or update
            assert time.monotonic() < deadline and proc.poll() is None, (tmp_path / "tune.log").read_text()
            time.sleep(0.2)
        (run_dir,) = trains()
        pid = status(run_dir)["pid"]
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + stopping.STOP_GRACE_S + 60
        while status(run_dir)["state"] == "running" or alive(pid):
            assert time.monotonic() < deadline, status(run_dir)
            time.sleep(0.5)
        assert status(run_dir)["state"] == "interrupted" and "SIGTERM" in status(run_dir)["error"]
    finally:
        proc.kill()


def read(path: Path) -> str:
    return path.read_text() if path.is_file() else ""


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True
