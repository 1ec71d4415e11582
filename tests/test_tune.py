"""``python -m ablate_rl.tools.tune``: a small real tuning run, killed and resumed, whose override file a study uses."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid

import numpy as np
import pytest
import yaml

pytest.importorskip("optuna")

from ablate_rl.tools import tune  # noqa: E402
from helpers import TINY, cli, run_dirs  # noqa: E402


def test_param_spaces_parse_and_reject_in_one_line():
    assert tune.parse_param("algo.lr=log:1e-5:1e-3") == tune.Param("algo.lr", "log", 1e-5, 1e-3)
    assert tune.parse_param("algo.epochs=int:1:10").kind == "int"
    assert tune.parse_param("algo.activation=choice:tanh,relu").choices == ("tanh", "relu")
    for bad in ("algo.lr=1e-4", "algo.lr=log:0:1", "algo.lr=float:3:1", "algo.lr=uniform:1:2", "=float:1:2"):
        with pytest.raises(tune.TuneError):
            tune.parse_param(bad)


def test_objective_is_mean_or_iqm_over_seeds():
    t = tune.Tuner("x", [], [], 5, "iqm", "basic", tune.tuned_path("x"))
    scores = [0.0, 10.0, 20.0, 30.0, 1000.0]
    assert t.aggregate(scores) == pytest.approx(
        np.mean([10.0, 20.0, 30.0])
    )  # trim_mean(., 0.25) of 5 drops 1 each side
    t.objective = "mean"
    assert t.aggregate(scores) == pytest.approx(212.0)


def test_interrupted_trials_are_queued_again_once_and_do_not_count():
    import optuna

    study = optuna.create_study(direction="maximize")
    done = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)})
    study.tell(done, 1.0)
    stopped = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)})  # the tuner got SIGTERM
    stopped.set_user_attr("interrupted", True)
    study.tell(stopped, state=optuna.trial.TrialState.FAIL)
    broken = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)})  # a run failed by itself
    study.tell(broken, state=optuna.trial.TrialState.FAIL)
    killed = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)})  # the tuner got SIGKILL: RUNNING
    assert tune.finished(study) == 2
    assert tune.requeue_unfinished(study) == 2 and tune.requeue_unfinished(study) == 0
    waiting = [t for t in study.trials if t.state == optuna.trial.TrialState.WAITING]
    assert [t.system_attrs["fixed_params"]["x"] for t in waiting] == [stopped.params["x"], killed.params["x"]]
    assert study.trials[killed.number].state == optuna.trial.TrialState.FAIL and tune.finished(study) == 2


def test_bad_arm_fails_before_any_trial(tmp_runs, capsys):
    code = tune.main(["bad", "--param", "algo.lr=log:1e-4:1e-3", "--", "algo.clip=-1"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "algo.clip" in err[0]
    assert not (tmp_runs / "runs").exists()


def tuner(name: str, cwd, out):
    cmd = [
        sys.executable,
        "-m",
        "ablate_rl.tools.tune",
        name,
        "--param",
        "algo.lr=log:1e-4:3e-3",
        "--trials",
        "3",
        "--seeds",
        "2",
        "--objective",
        "mean",
        "--launcher",
        "local",
        "--",
        *TINY,
        "hydra.launcher.n_jobs=1",
    ]
    env = {**os.environ, "MUJOCO_GL": "disable"}
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT)


def pids_alive(study_dir) -> list[int]:
    alive = []
    for run in run_dirs(study_dir):
        pid = json.loads((run / "status.json").read_text()).get("pid")
        try:
            os.kill(pid, 0)
            alive.append(pid)
        except ProcessLookupError:
            pass
    return alive


@pytest.mark.slow
def test_tuning_killed_and_resumed_writes_an_override_file_a_study_uses(tmp_path):
    import optuna

    name = f"test_{uuid.uuid4().hex[:8]}"
    override = tmp_path / "user_conf" / "tuned" / f"{name}.yaml"  # the user's config folder of the cwd
    study_dir = tmp_path / "runs" / f"tune_{name}"
    try:
        with open(tmp_path / "first.log", "w") as out:
            proc = tuner(name, tmp_path, out)
            deadline = time.monotonic() + 500
            while not (override.exists() and len(run_dirs(study_dir)) > 2):  # trial 0 done, trial 1 started
                assert time.monotonic() < deadline and proc.poll() is None, (tmp_path / "first.log").read_text()
                time.sleep(0.2)
            proc.send_signal(signal.SIGKILL)  # the hard way: no cleanup in the tuner itself
            proc.wait()
        deadline = time.monotonic() + 300
        while pids_alive(study_dir):  # its trial's launcher follows it (PR_SET_PDEATHSIG)
            assert time.monotonic() < deadline, "the killed tuner's runs never stopped"
            time.sleep(0.5)
        storage = f"sqlite:///{study_dir / 'optuna.db'}"
        killed = optuna.load_study(study_name=f"tune_{name}", storage=storage)
        assert [t.state.name for t in killed.trials] == ["COMPLETE", "RUNNING"]
        with open(tmp_path / "second.log", "w") as out:
            proc = tuner(name, tmp_path, out)
            assert proc.wait(timeout=900) == 0, (tmp_path / "second.log").read_text()
        log = (tmp_path / "second.log").read_text()
        assert "1/3 trials finished, 1 requeued" in log
        study = optuna.load_study(study_name=f"tune_{name}", storage=storage)
        states = [t.state.name for t in study.trials]
        assert states[:2] == ["COMPLETE", "FAIL"] and states.count("COMPLETE") + states.count("PRUNED") == 3
        assert study.trials[2].params == study.trials[1].params  # the killed trial ran again
        best = study.best_trial
        scores = best.user_attrs["scores"]
        assert len(scores) == 2 and best.value == pytest.approx(np.mean(scores))
        text = override.read_text()
        assert text.startswith("# @package _global_\n")
        assert yaml.safe_load(text) == {"algo": {"lr": best.params["algo.lr"]}}
        # a study uses the file for its arm
        cli([*TINY, "study=tuned", "+tuned=" + name], tmp_path)
        (run,) = run_dirs(tmp_path / "runs" / "tuned")
        assert f"+tuned={name}" in run.name
        config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        assert config["algo"]["lr"] == best.params["algo.lr"]
    finally:
        override.unlink(missing_ok=True)
