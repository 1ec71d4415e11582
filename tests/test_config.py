"""Every config option composes; bad overrides fail in one line before anything runs."""

from pathlib import Path

import pytest

from ablate_rl.algos import registry as algos
from ablate_rl.config.contract import config_hash
from ablate_rl.launch import study
from ablate_rl.launch.study import CONF_DIR, plan
from ablate_rl.run.config import ConfigError
from helpers import cli, compose_run, run_dirs

GROUPS = ["algo", "env", "init", "normalization"]


def options(group: str) -> list[str]:
    return study.group_options(group)


#: env options that select any task by name: the override they need, the task it names
ANY_TASK = {"dmc": ("env.name=finger_spin", "finger_spin"), "gym": ("env.name=Pendulum-v1", "gym:Pendulum-v1")}


@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in options(g)])
def test_every_group_option_composes_and_validates(group, option):
    overrides = [f"{group}={option}"]
    if group == "normalization":  # every algorithm of the registry must accept both options
        overrides.append("algo=ppo")
    if group == "env" and option in ANY_TASK:
        overrides.append(ANY_TASK[option][0])
    run = compose_run(overrides)
    name = run.env if group == "env" else getattr(run, group).name
    assert name == (ANY_TASK[option][1] if group == "env" and option in ANY_TASK else option)


def test_a_study_tasks_config_keeps_its_hash_and_folder_from_before_any_task():
    """Values at 890b011, when only the six study tasks existed."""
    overrides = ["algo=td3", "env=cheetah_run", "seed=3"]
    assert config_hash(study.compose_run(overrides)) == "d439769c6bfc97f8"
    assert plan(overrides, multirun=False).jobs[0].dir.name == "algo=td3,env=cheetah_run,seed=3"
    assert config_hash(study.compose_run(["algo=ppo", "adaptive=[lrs,an]", "env=hopper_hop"])) == "549d4069df520d3a"


def test_any_suite_task_by_name_is_the_same_run_whichever_option_names_it():
    by_dmc = study.compose_run(["env=dmc", "env.name=finger_spin"])
    by_name = study.compose_run(["env.name=finger_spin"])
    assert by_dmc.env == by_name.env == "finger_spin" and config_hash(by_dmc) == config_hash(by_name)


def honouring(option: str) -> str:
    """The first algorithm that honours technique ``option``."""
    from ablate_rl.techniques import registry

    return next(n for n, a in algos.load().items() if option in registry.supported(a.agent.HOOKS))


@pytest.mark.parametrize("option", study.group_options("adaptive"))
def test_every_adaptive_option_composes_alone_and_in_lists(option):
    algo = f"algo={honouring(option)}"
    assert list(compose_run([f"adaptive={option}", algo]).adaptive) == [option]
    assert list(compose_run([f"adaptive=[lrs,{option}]", algo]).adaptive)[-1] == option


def test_adaptive_list_forms():
    assert list(compose_run(["adaptive=[lrs,an,kl_cutoff]"]).adaptive) == ["lrs", "an", "kl_cutoff"]
    assert list(compose_run(["adaptive=kl_cutoff"]).adaptive) == ["kl_cutoff"]
    assert compose_run(["adaptive=[]"]).adaptive == {}
    assert compose_run(["adaptive=[kl_cutoff]", "adaptive.kl_cutoff.coef=5"]).adaptive["kl_cutoff"].coef == 5


def test_ppo_defaults_follow_the_paper_table():
    run = compose_run([])
    a = run.algo
    assert (a.name, a.hidden, a.activation, a.lr, a.gamma, a.lam) == ("ppo", [64, 64], "tanh", 3e-4, 0.99, 0.95)
    assert (a.batch_size, a.minibatch_size, a.epochs, a.clip, a.weight_decay) == (2048, 64, 10, 0.2, 0.0)
    assert list(run.adaptive) == ["lrs", "an", "kl_cutoff"]  # the paper's recommendation
    assert run.adaptive["kl_cutoff"].coef == 100 and run.adaptive["kl_cutoff"].threshold == 0.01
    assert run.init.name == "default" and run.normalization.name == "none"
    assert (run.eval.episodes, run.steps) == (10, 1_000_000)


def test_sweep_over_adaptive_lists_expands():
    launch = plan(["adaptive=[],[lrs,an],[lrs,an,kl_cutoff]", "seed=range(2)"], multirun=True)
    assert len(launch.jobs) == 6
    assert len({j.dir for j in launch.jobs}) == 6


def test_same_overrides_give_the_same_folder_in_run_and_multirun():
    single = plan(["algo=ppo", "adaptive=kl_cutoff", "seed=3"], multirun=False).jobs[0].dir
    swept = {j.dir for j in plan(["algo=ppo", "adaptive=kl_cutoff", "seed=range(5)"], multirun=True).jobs}
    assert single in swept


BAD = [
    (["algo=nope"], ["algo", "nope", "ppo"]),
    (["env=cartpole_spin"], ["env", "cartpole_spin", "cartpole_balance"]),
    (["env=dmc"], ["env.name", "???", "finger_spin", "env=gym env.name=<id>"]),
    (["env=dmc", "env.name=finger_spinn"], ["env.name", "finger_spinn", "finger_spin", "walker_run"]),
    (["env.name=gym:Pendulum-v1"], ["env.name", "gym:Pendulum-v1", "env=gym env.name=Pendulum-v1"]),
    (["env=gym"], ["env.name", "???", "Gymnasium environment id", "Pendulum-v1"]),
    (["env=gym", "env.name=CartPole-v1"], ["env.name", "CartPole-v1", "Box action space", "Discrete"]),
    (["env=gym", "env.name=NoSuchTask-v0"], ["env.name", "NoSuchTask-v0", "Gymnasium environment id"]),
    (["env.name=[1,2]"], ["env.name", "finger_spin"]),
    (["env=dmc", "env.suite=atari"], ["env.suite", "atari", "dmc, gym"]),
    (["+env.domain=finger"], ["env.domain", "not a key of env", "name, suite"]),
    (["init=he"], ["init", "he", "orthogonal"]),
    (["adaptive=[lrs,bogus]"], ["adaptive", "bogus", "kl_cutoff"]),
    (["algo.lr=-1"], ["algo.lr", "-1", "> 0"]),
    (["algo.lr=fast"], ["algo.lr", "fast"]),
    (["algo.clip=0"], ["algo.clip", "0", "> 0"]),
    (["algo.gamma=1.5"], ["algo.gamma", "1.5", "(0, 1]"]),
    (["algo.lam=0"], ["algo.lam", "0"]),
    (["algo.minibatch_size=4096"], ["algo.minibatch_size", "4096", "2048"]),
    (["algo.num_envs=3"], ["algo.num_envs", "3", "2048"]),
    (["adaptive=kl_cutoff", "adaptive.kl_cutoff.threshold=0"], ["adaptive.kl_cutoff.threshold", "0"]),
    (["adaptive=kl_stop", "adaptive.kl_stop.scope=epoch"], ["adaptive.kl_stop.scope", "epoch", "minibatch"]),
    (["adaptive=kl_stop", "adaptive.kl_stop.check_every=0"], ["adaptive.kl_stop.check_every", "0"]),
    (
        ["adaptive=kl_stop", "adaptive.kl_stop.scope=minibatch", "adaptive.kl_stop.check_every=4"],
        ["adaptive.kl_stop.check_every", "4", "scope=minibatch"],
    ),
    (["adaptive=kl_stop", "adaptive.kl_stop.margin=0"], ["adaptive.kl_stop.margin", "0"]),
    (["steps=0"], ["steps", "0"]),
    (["eval.every=0"], ["eval.every", "0"]),
    (["steps=1000", "eval.every=5000"], ["eval.every", "5000", "steps=1000"]),
    (["eval.episodes=0"], ["eval.episodes", "0"]),
    (["seed=-1"], ["seed", "-1"]),
    (["typo=1"], ["typo"]),
    (["+typo=1"], ["typo", "not a key"]),
    (["algo.lrr=1"], ["lrr"]),
    (["algo=td3", "+algo.lam=0.9"], ["algo.lam", "not a key of algo", "policy_delay"]),
    (["adaptive=kl_stop", "+adaptive.kl_stop.sccope=batch"], ["adaptive.kl_stop.sccope", "not a key", "scope"]),
    (["normalization=obs", "normalization.clip=-2"], ["normalization.clip", "-2"]),
]


@pytest.mark.parametrize("entry", ["cli", "tools"])
@pytest.mark.parametrize("overrides,words", BAD)
def test_bad_overrides_fail_in_one_line_naming_key_value_and_allowed(overrides, words, entry):
    """The CLI's planner and ``study.compose_run`` (benchmarks, tools) say the same line."""
    with pytest.raises(ConfigError) as e:
        plan(overrides, multirun=False) if entry == "cli" else study.compose_run(overrides)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (msg, w)


def test_cli_bad_value_exits_2_with_one_line_and_no_run_folder(tmp_path):
    proc = cli(["algo=ppo", "algo.lr=-3", "-m", "seed=range(2)"], tmp_path, check=False)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == ["error: algo.lr=-3.0 is not allowed: a number > 0"], proc.stderr
    assert not (tmp_path / "runs").exists()


@pytest.mark.slow
def test_cli_documented_form_with_m_after_overrides(tmp_path):
    """`python -m ablate_rl algo=ppo adaptive=kl_cutoff -m 'seed=range(N)'` as typed."""
    tiny = ["steps=1024", "eval.every=1024", "eval.episodes=1", "algo.batch_size=512", "algo.epochs=1"]
    proc = cli(["algo=ppo", "adaptive=kl_cutoff", *tiny, "-m", "seed=range(2)"], tmp_path)
    dirs = run_dirs(tmp_path / "runs" / "adhoc")
    assert len(dirs) == 2, proc.stdout + proc.stderr
    assert {Path(d).name.split("seed=")[1].split(",")[0] for d in dirs} == {"0", "1"}
    assert "2 runs" in proc.stdout
    # relaunching the finished study runs nothing and says so
    again = cli(["algo=ppo", "adaptive=kl_cutoff", *tiny, "-m", "seed=range(2)"], tmp_path)
    assert "2 done" in again.stdout and "0 new" in again.stdout
    assert again.stdout.count("[skipped]") == 2


def test_every_registered_algorithm_is_an_option_of_group_algo():
    assert set(algos.load()) == set(options("algo")) and not (CONF_DIR / "algo").exists()
