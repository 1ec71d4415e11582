"""Hostile launches refused in one line before anything runs: path escapes, silent surprises
of the planner, values that would hang or diverge."""

import json
import os
from pathlib import Path

import pytest

from ablate_rl.config import ConfigError
from ablate_rl.study import plan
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


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (docs/development.md)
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
