"""Every study file composes, validates every job, and expands to its grid."""

import pytest

from ablate_rl.study import CONF_DIR, plan

TASKS, SEEDS = 6, 10
EXPECTED = {  # arms per study
    "td3_init": 3,
    "sac_init": 3,
    "trpo_init": 3,
    "cgp_init": 3,
    "td3_warmstart": 4,
    "trpo_norm": 2,
    "td3_norm": 2,
    "sac_norm": 2,
    "ppo_adaptive": 4,
    "ppo_adaptive_extra": 5,  # with vanilla PPO, shared with ppo_adaptive
    "ppo_new_details": 3,  # beyond the paper: the registry's new techniques
    "td3_layer_norm": 2,
    "precision_td3_sac": 4,  # beyond the paper: algo.precision, TD3 and SAC at float32 and bfloat16
}
STUDIES = sorted(p.stem for p in (CONF_DIR / "sweep").glob("*.yaml"))


def test_every_study_file_is_listed():
    assert set(STUDIES) == set(EXPECTED) | {"demo"}


@pytest.mark.parametrize("study", sorted(EXPECTED))
@pytest.mark.slow
def test_study_expands_to_its_grid_and_every_job_validates(study):
    launch = plan([f"sweep={study}"], multirun=True)
    assert launch.study == study
    assert len(launch.jobs) == EXPECTED[study] * TASKS * SEEDS
    assert len({j.dir for j in launch.jobs}) == len(launch.jobs)
    assert all(j.dir.parent.name == study for j in launch.jobs)
    assert launch.baseline  # every study names the arm the others are compared with


def test_smoke_keeps_the_grid_and_moves_it_to_runs_smoke():
    real = plan(["sweep=td3_norm"], multirun=True)
    smoke = plan(["sweep=td3_norm", "debug=smoke"], multirun=True)
    assert [j.dir.name for j in smoke.jobs] == [j.dir.name for j in real.jobs]
    # beside runs/, not inside it: `make figures` (the analysis of runs/) never reads smoke runs
    assert smoke.root.parts[0] == "runs_smoke" and real.root.parts[0] == "runs"


@pytest.mark.parametrize("study", sorted(EXPECTED))
@pytest.mark.slow
def test_the_reduced_budget_can_still_answer_the_claims(study):
    """5+ seeds per arm, 2+ tasks, a non-cartpole task for the on-policy studies, its own runs folder;
    the treatments kept: the on-policy studies at the paper's steps (LRS anneals over its horizon),
    a warm start at most 20% of its run."""
    launch = plan([f"sweep={study}", "budget=reduced"], multirun=True)
    assert launch.root.parts[0] == "runs_reduced"  # beside runs/: the analysis of runs/ never reads it
    envs = {j.run.env for j in launch.jobs}
    seeds = {o for j in launch.jobs for o in j.overrides if o.startswith("seed=")}
    assert len(seeds) >= 5 and len(envs) >= 2
    assert len(launch.jobs) == EXPECTED[study] * len(envs) * len(seeds)
    if launch.jobs[0].run.algo.name in ("ppo", "trpo"):
        assert any(not e.startswith("cartpole") for e in envs)
    paper = plan([f"sweep={study}"], multirun=True)
    if launch.jobs[0].run.algo.name in ("ppo", "trpo"):
        assert launch.jobs[0].run.steps == paper.jobs[0].run.steps
    else:
        assert launch.jobs[0].run.steps < paper.jobs[0].run.steps
    for job in launch.jobs:
        assert getattr(job.run.algo, "warmup_steps", 0) <= 0.2 * job.run.steps


def test_demo_is_small():
    assert len(plan(["sweep=demo"], multirun=True).jobs) == 6


def test_command_line_narrows_a_study():
    launch = plan(["sweep=td3_init", "env=cartpole_swingup", "seed=range(2)"], multirun=True)
    assert len(launch.jobs) == 3 * 2


@pytest.mark.parametrize(
    "text,words",
    [
        ("# @package _global_\nstudy: [unclosed\n", ["_scratch_bad"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      init: lecun,he\n", ["init", "he", "orthogonal"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      algo.lr: 1e-3,-1\n", ["algo.lr", "-1"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      seed: range(\n", ["seed"]),
    ],
)
def test_malformed_study_files_fail_in_one_line(scratch_sweep, text, words):
    from ablate_rl.config import ConfigError

    name = scratch_sweep("_scratch_bad", text)
    with pytest.raises(ConfigError) as e:
        plan([f"sweep={name}"], multirun=True)
    assert "\n" not in str(e.value)
    for w in words:
        assert w in str(e.value), str(e.value)
