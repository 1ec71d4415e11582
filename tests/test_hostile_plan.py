"""Hostile launches refused in one line before anything runs: path escapes, silent surprises
of the planner, values that would hang or diverge."""

import json
import os
from pathlib import Path

import pytest

from ablate_rl.launch.study import plan
from ablate_rl.run.config import ConfigError
from ablate_rl.tools.cost import plan_cost
from helpers import TINY, cli


def refused(overrides, multirun=True) -> str:
    with pytest.raises(ConfigError) as e:
        plan(overrides, multirun=multirun)
    assert "\n" not in str(e.value)
    return str(e.value)


@pytest.mark.parametrize("study", ["../../escaped", "/tmp/abs", "a/b", "..", ".hidden"])
def test_a_study_name_that_is_a_path_is_refused(study):
    assert "not allowed" in refused([f"study={study}"], multirun=False)


def test_an_override_value_that_would_make_a_nested_folder_is_refused():
    assert "may not hold '/'" in refused(["+sweep_info.note=a/../../b"], multirun=False)


def test_the_cli_never_writes_outside_run_root(tmp_path):
    cwd = tmp_path / "a" / "b"
    cwd.mkdir(parents=True)
    proc = cli(["study=../../escaped", *TINY], cwd, check=False)
    assert proc.returncode == 2 and "study='../../escaped' is not allowed" in proc.stderr
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


def test_study_json_goes_where_the_runs_go(tmp_path):
    launch = plan(["seed=0,1", f"run_root={tmp_path / 'A'}", f"hydra.sweep.dir={tmp_path / 'B'}"], multirun=True)
    assert launch.root == tmp_path / "B" and all(j.dir.parent == tmp_path / "B" for j in launch.jobs)
    assert launch.write_study_json() == tmp_path / "B" / "study.json"
    assert not (tmp_path / "A").exists()


@pytest.mark.parametrize(
    "overrides,words",
    [
        (["study=a,b"], ["study cannot be swept"]),
        (["hydra.sweep.subdir=x"], ["hydra.sweep.subdir cannot be changed"]),
    ],
)
def test_a_study_cannot_be_split_over_folders(overrides, words):
    msg = refused(overrides)
    assert all(w in msg for w in words), msg


def test_delete_overrides_are_pre_validated():
    from ablate_rl.__main__ import is_plain

    assert is_plain(["-m", "~checkpoint.every", "algo.gamma=0.9,1.5"])
    assert "env=None is not allowed" in refused(["~env"], multirun=False)
    assert "algo.gamma=1.5 is not allowed" in refused(["~checkpoint.every", "algo.gamma=0.9,1.5"])
    # an algorithm's keys are its dataclass's: none can be deleted, and the refusal names the override
    assert refused(["~algo.weight_decay"], multirun=False) == (
        "Error merging override ~algo.weight_decay: PPOConfig (DictConfig) does not support deletion"
    )


def test_the_cli_refuses_a_bad_job_behind_a_delete_override_before_any_job(tmp_path):
    proc = cli(["-m", "~checkpoint.every", "algo.gamma=0.9,1.5", *TINY], tmp_path, check=False)
    assert proc.returncode == 2
    assert [ln for ln in proc.stderr.splitlines() if ln.strip()] == [
        "error: algo.gamma=1.5 is not allowed: a number in (0, 1]"
    ]
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(
    "overrides,multirun,words",
    [
        (["seed=range(0)"], True, ["expands to no job"]),
        (["seed=0,0,1"], True, ["compute the same run"]),
        (["adaptive=[lrs,an],[an,lrs]"], True, ["compute the same run"]),
        (["adaptive=[lrs,lrs]"], True, ["lists lrs twice"]),
        (["seed=0,-1"], True, ["seed=-1"]),
        (["seed=0,18446744073709551616"], True, ["seed=18446744073709551616", "4294967295"]),
    ],
)
def test_silent_surprises_are_refused(overrides, multirun, words):
    msg = refused(overrides, multirun)
    assert all(w in msg for w in words), msg


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_a_key_given_twice_is_a_warning_naming_the_one_used(tmp_path):
    assert plan(["seed=1", "seed=2"], multirun=False).warnings == [
        "seed is given twice (seed=1, then seed=2): the last one, seed=2, is used"
    ]
    proc = cli([*TINY, "steps=1024", "eval.every=1024"], tmp_path)
    assert (
        "warning: steps is given twice (steps=2048, then steps=1024): the last one, steps=1024, is used" in proc.stderr
    )


STUDY = (
    "# @package _global_\nstudy: scratch\nsweep_info:\n  baseline: {BASE}\n"
    "hydra:\n  sweeper:\n    params:\n      init: lecun,orthogonal\n      seed: range(2)\n"
)


@pytest.mark.parametrize(
    "baseline,words",
    [
        ("{init: orthogonl}", ["init='orthogonl'", "lecun, orthogonal"]),
        ("{inti: orthogonal}", ["baseline.inti", "not a factor"]),
    ],
)
def test_a_baseline_typo_in_a_study_file_is_refused(scratch_sweep, baseline, words):
    name = scratch_sweep("_scratch_baseline", STUDY.replace("{BASE}", baseline))
    msg = refused([f"sweep={name}"])
    assert all(w in msg for w in words), msg
    good = scratch_sweep("_scratch_baseline_ok", STUDY.replace("{BASE}", "{init: orthogonal}"))
    assert len(plan([f"sweep={good}", "init=lecun"], multirun=True).jobs) == 2  # narrowed: still fine


@pytest.mark.parametrize("defaults", ["defaults:\n", "defaults: []\n"])
def test_a_study_file_with_an_empty_defaults_list(scratch_sweep, defaults):
    name = scratch_sweep("_scratch_defaults", f"# @package _global_\n{defaults}study: scratch\n")
    if defaults == "defaults:\n":
        assert "defaults must be a list" in refused([f"sweep={name}"])
    else:
        assert plan([f"sweep={name}"], multirun=True).study == "scratch"


@pytest.mark.parametrize(
    "overrides,words",
    [
        (["algo.lr=inf"], ["algo.lr=inf", "a finite number > 0"]),
        (["algo.lr=nan"], ["algo.lr=nan", "finite"]),
        (["algo.ent_coef=inf"], ["algo.ent_coef=inf", "finite"]),
        (["algo=td3", "algo.policy_noise=inf"], ["algo.policy_noise=inf"]),
        (["eval.episodes=100000"], ["eval.episodes=100000", "at most 1000"]),
        (["threads=100000"], ["threads=100000", f"at most the {len(os.sched_getaffinity(0))} cores"]),
        (["seed=18446744073709551616"], ["seed=18446744073709551616", "[0, 4294967295]"]),
    ],
)
def test_values_that_would_diverge_hang_or_fail_the_build_are_refused(overrides, words):
    msg = refused(overrides, multirun=False)
    assert all(w in msg for w in words), msg


@pytest.mark.slow
def test_the_largest_seed_builds(tmp_path):
    cli(["seed=4294967295", *TINY], tmp_path)
    (status,) = Path(tmp_path).rglob("status.json")
    assert json.loads(status.read_text())["state"] == "completed"


# -- the run store: no relaunch writes over a finished or foreign run -------------------


def _planned(tmp_path, monkeypatch, *extra):
    monkeypatch.chdir(tmp_path)
    return plan([*TINY, "study=s", "seed=0,1", *extra], multirun=True)


def _finish(job, config_hash=None, logs=True, **status):
    """Make ``job``'s folder look like a run that completed (its logs, model.pt and status.json)."""
    import torch

    job.dir.mkdir(parents=True, exist_ok=True)
    config_hash = config_hash or job.identity
    if logs:
        (job.dir / "eval.csv").write_text("step,return_mean\n0,1.0\n")
        (job.dir / "train.csv").write_text("step,update\n")
    torch.save({"agent": {}, "config_hash": config_hash}, job.dir / "model.pt")
    (job.dir / "status.json").write_text(json.dumps({"state": "completed", "config_hash": config_hash, **status}))


def _main(args) -> int:
    from ablate_rl.__main__ import main

    with pytest.raises(SystemExit) as e:
        main(args)
    return int(e.value.code or 0)


@pytest.mark.parametrize("status", ["{}", "[1, 2]", '{"state": "completed"}'])
def test_a_folder_whose_model_records_another_configuration_refuses_the_launch_in_one_line(
    tmp_path, monkeypatch, capsys, status
):
    """Case 1: the study file changed (here: the model's hash) and status.json was emptied."""
    launch = _planned(tmp_path, monkeypatch)
    _finish(launch.jobs[0], config_hash="0123456789abcdef")
    (launch.jobs[0].dir / "status.json").write_text(status)
    assert launch.jobs[0].state == "mismatch"
    with pytest.raises(ConfigError, match="model.pt records config_hash 0123456789abcdef"):
        launch.check_folders()
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    for dry in ([], ["--dry-run"]):  # case 2: refused, so never "finished" and never exit 0
        assert _main(["-m", *TINY, "study=s", "seed=0,1", *dry]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "hold a run of another configuration" in err[0]
    assert before == {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}  # study.json not written


def test_a_completed_run_without_its_logs_is_damaged_and_retrained_only_on_request(tmp_path, monkeypatch):
    """Case 3: eval.csv and model.pt deleted from a completed run."""
    from ablate_rl.launch.study import prepare

    launch = _planned(tmp_path, monkeypatch)
    _finish(launch.jobs[0])
    _finish(launch.jobs[1])
    (launch.jobs[0].dir / "eval.csv").unlink()
    (launch.jobs[0].dir / "model.pt").unlink()
    assert launch.jobs[0].state == "damaged" and launch.jobs[1].state == "completed"
    assert "completed, but eval.csv is missing" in launch.jobs[0].record().why
    assert "1 done" in launch.summary() and "1 damaged" in launch.summary()
    kept = prepare(launch)
    assert [j.dir for j, _ in kept.damaged] == [launch.jobs[0].dir] and launch.jobs[0].dir.exists()
    assert not kept.launches(launch.jobs[0].overrides) and not kept.launches(launch.jobs[1].overrides)
    again = prepare(launch, retrain_damaged=True)
    ((job, where),) = again.set_aside
    assert job is launch.jobs[0] and where.parent.name == ".damaged" and (where / "train.csv").exists()
    assert launch.jobs[0].state == "new" and again.launches(launch.jobs[0].overrides)


def test_the_planner_survives_malformed_status_files(tmp_path, monkeypatch):
    """Case 12: a status.json that is a list, not UTF-8, a FIFO, or a folder."""
    launch = _planned(tmp_path, monkeypatch, "seed=0,1,2,3")
    paths = [job.dir / "status.json" for job in launch.jobs]
    for path in paths:
        path.parent.mkdir(parents=True)
    paths[0].write_text("[1]")
    paths[1].write_bytes(b"\xff{")
    os.mkfifo(paths[2])  # would block a reader forever
    paths[3].mkdir()
    assert [j.state for j in launch.jobs] == ["damaged"] * 4
    assert "4 damaged" in launch.summary()
    fields = {"state": "running", "checkpoint_step": "abc", "config_hash": launch.jobs[0].identity}
    paths[0].write_text(json.dumps(fields))  # a wrong-typed field of a readable status
    assert launch.jobs[0].state == "running" and plan_cost(launch).text("basic", 1).startswith("cost: 4 runs to train")


def test_n_jobs_beyond_the_cores_is_capped_and_costed_as_capped(tmp_path, monkeypatch):
    """Case 10."""
    cores = len(os.sched_getaffinity(0))
    launch = _planned(tmp_path, monkeypatch, "hydra/launcher=local", "hydra.launcher.n_jobs=200")
    assert launch.workers == cores and launch.hydra_overrides == [f"hydra.launcher.n_jobs={cores}"]
    assert any("n_jobs=200" in w and f"capped at {cores}" in w for w in launch.warnings)
    assert f"on {cores} local worker" in plan_cost(launch).text(launch.launcher, launch.workers)


def test_names_too_long_for_the_filesystem_and_files_in_the_way_are_refused_when_planning(tmp_path, monkeypatch):
    """Case 14: before study.json is written, and the same way with --dry-run."""
    monkeypatch.chdir(tmp_path)
    long_value = "+sweep_info.note=" + "x" * 300
    assert "bytes: at most" in refused([*TINY, long_value])
    assert "choose a shorter study=" in refused([*TINY, "study=" + "a" * 300])
    assert _main(["-m", *TINY, "study=" + "a" * 300, "--dry-run"]) == 2
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "s").write_text("a file")
    assert "is in the way" in refused([*TINY, "study=s"])
    assert not list(tmp_path.rglob("study.json"))


@pytest.mark.slow
def test_a_relaunch_with_bookkeeping_keys_rewrites_no_file_of_a_finished_run(tmp_path):
    """Case 5: .hydra/overrides.yaml (and every other file) stay as the run left them."""
    cli(["-m", *TINY, "seed=0", "study=s"], tmp_path)

    def files():
        runs = (tmp_path / "runs").rglob("*")
        skip = ("study.json", "multirun.yaml")
        return {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in runs if p.is_file() and p.name not in skip}

    before = files()
    again = cli(["-m", *TINY, "seed=0", "study=s", "threads=1", "log.train_every=0"], tmp_path)
    assert "1 done" in again.stdout and again.stdout.count("[skipped]") == 1
    single = cli([*TINY, "seed=0", "study=s", "progress=false"], tmp_path)
    assert "[skipped]" in single.stdout and "completed already" in single.stdout
    assert files() == before
