"""Task names -> environments: any dm_control suite task, or ``gym:<id>`` for Gymnasium.

A task is one string, ``RunConfig.env``: ``<domain>_<task>`` of dm_control's suite (the six
study tasks among them, unchanged) or ``gym:<id>`` of a Gymnasium continuous-control task. In
a config, ``env.name`` is the task's name in its suite and ``env.suite`` says which suite
(``task_of``); the study's tasks name none, so their configs and hashes stay as they were.
"""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from ablate_rl.config.checks import check
from ablate_rl.envs.dmc import TASKS, DMCEnv, VecEnv, suite_tasks
from ablate_rl.envs.gym import PREFIX as GYM_PREFIX
from ablate_rl.envs.gym import GymEnv
from ablate_rl.envs.gym import problem as gym_problem


def problem(name: object) -> str | None:
    """What is allowed instead of task ``name`` (one line), or None when it is a task."""
    if isinstance(name, str) and name.startswith(GYM_PREFIX):
        try:
            return gym_problem(name.removeprefix(GYM_PREFIX))
        except ValueError as e:  # Gymnasium is not installed
            return str(e)
    if isinstance(name, str) and (name in TASKS or name in suite_tasks()):  # the study's: no dm_control import
        return None
    return (
        f"a dm_control suite task, one of {', '.join(suite_tasks())}; "
        f"or a Gymnasium continuous-control task: env=gym env.name=<id>"
    )


def make_env(name: str, seed: int, stream: int = 0, index: int = 0):
    """One env of task ``name`` (a ``DMCEnv`` or a ``GymEnv``, with the same interface)."""
    why = problem(name)
    if why is not None:
        raise ValueError(f"env.name={name!r} is not allowed: {why}")
    if name.startswith(GYM_PREFIX):
        return GymEnv(name.removeprefix(GYM_PREFIX), seed, stream, index)
    return DMCEnv(*suite_tasks()[name], seed, stream, index)


def make_vec_env(name: str, num_envs: int, seed: int, stream: int) -> VecEnv:
    """``num_envs`` copies of task ``name``; ``stream`` separates training from evaluation."""
    return VecEnv([make_env(name, seed, stream, i) for i in range(num_envs)])


ENV_KEYS = {"name", "suite"}
SUITES = ("dmc", "gym")  # conf/env/dmc.yaml, conf/env/gym.yaml; the study's tasks name no suite: dmc


def task_of(env: object) -> str:
    """The task a composed ``env`` node names (``RunConfig.env``), or a one-line ``ConfigError``.

    ``{name: finger_spin}`` and ``{suite: dmc, name: finger_spin}`` are ``finger_spin``;
    ``{suite: gym, name: Pendulum-v1}`` is ``gym:Pendulum-v1``.
    """
    if not isinstance(env, DictConfig):  # the message lists dm_control's tasks: imported only here
        check(False, "env", None, f"a task: {problem(None)}")
    assert isinstance(env, DictConfig)  # for the type checker: check raised otherwise
    unknown = sorted({str(key) for key in env.keys()} - ENV_KEYS)
    check(
        not unknown,
        f"env.{unknown[0]}" if unknown else "",
        "(new key)",
        f"not a key of env; allowed: {', '.join(sorted(ENV_KEYS))}",
    )
    suite = env.get("suite", "dmc")
    check(suite in SUITES, "env.suite", suite, f"one of {', '.join(SUITES)}")
    gym = suite == "gym"
    if OmegaConf.is_missing(env, "name"):
        allowed = "a Gymnasium environment id, e.g. env=gym env.name=Pendulum-v1" if gym else f"a task: {problem(None)}"
        check(False, "env.name", "???", allowed)
    name = env.name
    check(
        gym or not str(name).startswith(GYM_PREFIX),
        "env.name",
        name,
        f"a dm_control task; a Gymnasium one is env=gym env.name={str(name).removeprefix(GYM_PREFIX)}",
    )
    task = f"{GYM_PREFIX}{name}" if gym else name
    why = problem(task)
    check(why is None, "env.name", name, why or "")
    return task
