"""Random designs in study files (ablate_rl.launch.design): the draw, validation drops, bad input, the launch."""

import json

import pytest

from ablate_rl.launch.design import Choice, Design
from ablate_rl.launch.study import plan
from ablate_rl.run.config import ConfigError
from helpers import assert_plan_refused, cli, run_dirs

HEAD = """# @package _global_
defaults:
  - override /algo: ppo
study: {name}
steps: 16384
eval: {{every: 2048, episodes: 2}}
"""
GRID = "hydra:\n  sweeper:\n    params:\n      env: cartpole_balance\n"


def design(configs=6, seed=0) -> Design:
    choices = [
        Choice("init", "group", ("default", "naive", "xavier"), "default"),
        Choice("adaptive.lrs", "switch", ("off", "on"), "off"),
        Choice("algo.lr", "log_uniform", (1e-4, 1e-3), 3e-4),
        Choice("algo.batch_size", "log_uniform", (256.0, 4096.0), 2048, whole=True),
    ]
    return Design("random", configs, 2, seed, choices)


def test_the_draw_is_deterministic_in_its_seed_and_a_prefix_of_a_larger_one():
    first, again, other = design(seed=3).draw(), design(seed=3).draw(), design(seed=4).draw()
    assert first == again and first != other
    assert design(configs=12, seed=3).draw()[:6] == first
    assert all(1e-4 <= c["algo.lr"] <= 1e-3 and isinstance(c["algo.batch_size"], int) for c in first)
    assert all(f"{c['algo.lr']:.3g}" == str(c["algo.lr"]) for c in first)  # 3 significant digits


def test_the_draw_repeats_no_configuration_and_refuses_more_than_the_choices_allow():
    small = Design(
        "random",
        6,
        1,
        0,
        [
            Choice("init", "group", ("default", "naive", "xavier"), "default"),
            Choice("adaptive.an", "switch", ("off", "on"), "off"),
        ],
    )
    drawn = small.draw()
    assert len({tuple(c.values()) for c in drawn}) == 6  # every one of the 3 x 2
    small.configs = 7
    with pytest.raises(ConfigError, match=r"design.configs=7 is not allowed: at most the 6 distinct"):
        small.draw()


def test_a_configuration_is_overrides_with_one_adaptive_list():
    d = Design(
        "random",
        1,
        1,
        0,
        [
            Choice("adaptive.lrs", "switch", ("off", "on"), "off"),
            Choice("adaptive.an", "switch", ("off", "on"), "off"),
            Choice("init", "group", ("default", "xavier"), "default"),
        ],
        ("kl_stop",),
    )
    assert d.overrides({"adaptive.lrs": "on", "adaptive.an": "off", "init": "xavier"}) == [
        "init=xavier",
        "adaptive=[kl_stop,lrs]",
    ]


def test_a_design_fans_out_over_tasks_and_seeds_and_drops_what_validation_refuses(scratch_sweep):
    """steps=4096 with algo.batch_size=8192 never updates (config.check_updates): that combination
    is dropped; each value alone is valid."""
    text = (
        HEAD.format(name="_scratch_design")
        + (
            "design: {kind: random, configs: 4, seeds: 2, seed: 1}\n"
            "choices:\n  steps: [16384, 4096]\n  algo.batch_size: [1024, 8192]\n"
        )
        + GRID.replace("cartpole_balance", "cartpole_balance,cartpole_swingup")
    )
    name = scratch_sweep("_scratch_design", text)
    launch = plan([f"sweep={name}"], multirun=True)
    assert launch.design["kept"] == 3 and sum(launch.design["dropped"].values()) == 1
    (why,) = launch.design["dropped"]
    assert "algo.batch_size" in why and "never update" in why
    assert len([w for w in launch.warnings if w.startswith("design: dropped 1 of the 4")]) == 1
    assert len(launch.jobs) == 3 * 2 * 2  # configurations x tasks x seeds
    assert len({j.dir for j in launch.jobs}) == len(launch.jobs)
    assert {j.run.seed for j in launch.jobs} == {0, 1} and {j.run.env for j in launch.jobs} == {
        "cartpole_balance",
        "cartpole_swingup",
    }
    assert not any(j.run.steps == 4096 and j.run.algo.batch_size == 8192 for j in launch.jobs)
    assert launch.launched_jobs() == [[o for o in j.overrides if not o.startswith("hydra")] for j in launch.jobs]
    assert "design: 4 configurations drawn (design.seed=1), 3 kept, 1 dropped" in launch.summary()
    again = plan([f"sweep={name}"], multirun=True)
    assert [j.dir for j in again.jobs] == [j.dir for j in launch.jobs]  # the same plan: resumable
    narrowed = plan([f"sweep={name}", "seed=5", "env=cartpole_balance"], multirun=True)
    assert {j.run.seed for j in narrowed.jobs} == {5} and len(narrowed.jobs) == 3
    study_json = json.loads(launch.write_study_json().read_text())
    assert study_json["design"]["choices"][0] == {
        "key": "steps",
        "kind": "values",
        "values": [16384, 4096],
        "reference": 16384,
    }


BAD = [
    ("design: {kind: grid, configs: 2, seeds: 1}", "  init: [default]", ["design.kind='grid'", "random"]),
    ("design: {kind: random, configs: 0, seeds: 1}", "  init: [default]", ["design.configs=0", ">= 1"]),
    ("design: {kind: random, configs: 2, seeds: 1, sed: 1}", "  init: [default]", ["design.sed", "kind, configs"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  init: [default, he]", ["choices.init='he'", "orthogonal"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  adaptive: {lrz: [off, on]}", ["choices.adaptive.lrz", "lrs"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  adaptive: {lrs: [off, maybe]}", ["adaptive.lrs", "[off, on]"]),
    (
        "design: {kind: random, configs: 2, seeds: 1}",
        "  algo.lr: {log_uniform: [0, 1]}",
        ["algo.lr.log_uniform", "0 < low"],
    ),
    ("design: {kind: random, configs: 2, seeds: 1}", "  algo.lr: {normal: [0, 1]}", ["choices.algo.lr", "log_uniform"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  algo.lrr: [0.1, 0.2]", ["choices.algo.lrr", "not a value"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  env: [cartpole_balance]", ["choices.env", "fan-out"]),
    ("design: {kind: random, configs: 2, seeds: 1}", "  algo.lr: []", ["choices.algo.lr=[]", "non-empty"]),
    (
        "design: {kind: random, configs: 2, seeds: 1}",
        "  algo.lr: [-0.1, 0.001]",
        ["choices.algo.lr=-0.1", "on its own"],
    ),
    ("design: {kind: random, configs: 3, seeds: 1}", "  init: [default, naive]", ["design.configs=3", "at most the 2"]),
]


@pytest.mark.parametrize("design_line,choice_line,words", BAD, ids=[b[2][0] for b in BAD])
def test_bad_design_input_fails_before_training_in_one_line(scratch_sweep, design_line, choice_line, words):
    text = HEAD.format(name="_scratch_bad") + f"{design_line}\nchoices:\n{choice_line}\n" + GRID
    assert_plan_refused(scratch_sweep("_scratch_bad", text), words)


@pytest.mark.parametrize(
    "body,overrides,multirun,words",
    [
        ("design: {kind: random, configs: 2, seeds: 1}\n", ["init=xavier"], True, ["the command line also sets init"]),
        ("", [], True, ["choices is not allowed without design"]),
        ("design: {kind: random, configs: 2, seeds: 1}\n", [], False, ["has a design", "-m/--multirun"]),
    ],
)
def test_design_conflicts_fail_in_one_line(scratch_sweep, body, overrides, multirun, words):
    text = HEAD.format(name="_scratch_conflict") + body + "choices:\n  init: [default, naive]\n" + GRID
    name = scratch_sweep("_scratch_conflict", text)
    with pytest.raises(ConfigError) as e:
        plan([f"sweep={name}", *overrides], multirun=multirun)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_seeds_come_from_the_design_not_the_study_grid(scratch_sweep):
    text = (
        HEAD.format(name="_scratch_seeds")
        + ("design: {kind: random, configs: 2, seeds: 1}\nchoices:\n  init: [default, naive]\n")
        + GRID
        + "      seed: range(3)\n"
    )
    with pytest.raises(ConfigError, match="hydra.sweeper.params.seed is not allowed"):
        plan([f"sweep={scratch_sweep('_scratch_seeds', text)}"], multirun=True)


@pytest.mark.slow
def test_ppo_random_at_the_reduced_budget_is_32_configurations_by_2_seeds_on_cartpole_swingup():
    launch = plan(["sweep=ppo_random", "budget=reduced"], multirun=True)
    assert launch.design["kept"] == 32 and len(launch.jobs) == 64
    assert {j.run.env for j in launch.jobs} == {"cartpole_swingup"} and {j.run.seed for j in launch.jobs} == {0, 1}
    assert {(j.run.steps, j.run.eval.every, j.run.eval.episodes) for j in launch.jobs} == {(1_000_000, 50_000, 10)}
    same = plan(["sweep=ppo_random", "budget=reduced"], multirun=True)
    assert [j.dir for j in same.jobs] == [j.dir for j in launch.jobs]
    # at ppo_adaptive's reduced budget: a configuration the two studies share is one run (share.share)
    import dataclasses

    from ablate_rl.config.contract import config_hash

    reduced = plan(["sweep=ppo_adaptive", "budget=reduced", "env=cartpole_swingup", "seed=0"], multirun=True)
    theirs = reduced.jobs[0].run
    mine = next(j.run for j in launch.jobs if j.run.seed == 0)
    same_arm = dataclasses.replace(mine, init=theirs.init, normalization=theirs.normalization, adaptive=theirs.adaptive)
    assert config_hash(same_arm) == config_hash(theirs)


@pytest.mark.slow
def test_a_design_launches_its_jobs_and_a_relaunch_trains_none_again(scratch_sweep, tmp_runs):
    tiny = "steps: 2048\neval: {every: 1024, episodes: 2}\nalgo: {batch_size: 512, minibatch_size: 128, epochs: 2}\n"
    text = (
        "# @package _global_\ndefaults:\n  - override /algo: ppo\nstudy: _scratch_launch\nprogress: false\n"
        + tiny
        + "design: {kind: random, configs: 3, seeds: 1, seed: 0}\n"
        "choices:\n  init: [default, naive, xavier]\n  adaptive: {an: [off, on]}\n" + GRID
    )
    name = scratch_sweep("_scratch_launch", text)
    expected = {j.dir.name for j in plan([f"sweep={name}"], multirun=True).jobs}
    cli([f"sweep={name}", "-m"], tmp_runs)
    made = run_dirs(tmp_runs / "runs" / "_scratch_launch")
    assert {d.name for d in made} == expected and len(expected) == 3
    assert all(json.loads((d / "status.json").read_text())["state"] == "completed" for d in made)
    recorded = json.loads((tmp_runs / "runs" / "_scratch_launch" / "study.json").read_text())
    assert recorded["design"]["kept"] == 3 and len(recorded["jobs"]) == 3
    again = cli([f"sweep={name}", "-m"], tmp_runs)
    assert again.stdout.count("[skipped]") == 3 and "3 done" in again.stdout


def test_a_listed_value_refused_on_its_own_fails_even_when_it_is_never_drawn(scratch_sweep):
    text = (
        HEAD.format(name="_scratch_never")
        + ("design: {kind: random, configs: 1, seeds: 1, seed: 0}\nchoices:\n  algo.clip: [0.2, 0.1, 0.3, -5.0]\n")
        + GRID
    )
    with pytest.raises(ConfigError, match=r"choices.algo.clip=-5.0 is refused on its own: algo.clip"):
        plan([f"sweep={scratch_sweep('_scratch_never', text)}"], multirun=True)
