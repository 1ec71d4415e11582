"""``envs.fast_tasks``: rewards and observations bit for bit those of dm_control's own task
methods, on every step of many episodes and on states far from them, for every task it
replaces; other tasks untouched."""

from __future__ import annotations

import numpy as np
import pytest

from ablate_rl.envs import fast_tasks
from ablate_rl.envs.dmc import DMCEnv

REPLACED = [
    ("cartpole", "swingup", fast_tasks.Cartpole),
    ("cartpole", "balance", fast_tasks.Cartpole),
    ("acrobot", "swingup", fast_tasks.AcrobotSwingup),
    ("cheetah", "run", fast_tasks.CheetahRun),
    ("hopper", "hop", fast_tasks.HopperHop),
    ("walker", "run", fast_tasks.Walker),
    ("walker", "walk", fast_tasks.Walker),
    ("walker", "stand", fast_tasks.Walker),
]


def actions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random controls with the values the rewards branch on: exactly 0, the limits, and beyond."""
    a = rng.uniform(-1.2, 1.2, n)
    a[::37], a[5::41], a[9::43] = 0.0, 1.0, -1.0
    a[11::47] = rng.normal(0.0, 0.01, a[11::47].shape)  # near 0
    return a


def dm_control_own(env):
    """The task's class methods: what dm_control computes without the replacement."""
    task = env.task
    return (lambda p: type(task).get_reward(task, p)), (lambda p: type(task).get_observation(task, p))


def same(mine, theirs) -> bool:
    """Equal bit for bit and of the same type (NaN equal to NaN)."""
    if type(mine) is not type(theirs):
        return False
    if isinstance(theirs, dict):
        return list(mine) == list(theirs) and all(same(mine[k], theirs[k]) for k in theirs)
    mine, theirs = np.asarray(mine), np.asarray(theirs)
    return mine.dtype == theirs.dtype and np.array_equal(mine, theirs, equal_nan=True)


TOLERANCES = [  # every tolerance a replaced task computes on a scalar, as its task calls it
    {},
    {"margin": 2},
    {"bounds": (0, 0.2), "margin": 1},
    {"bounds": (0.6, 2)},
    {"bounds": (1.2, float("inf")), "margin": 0.6},
    {"bounds": (10, float("inf")), "margin": 10, "value_at_margin": 0, "sigmoid": "linear"},
    {"bounds": (2, float("inf")), "margin": 1, "value_at_margin": 0.5, "sigmoid": "linear"},
    {"bounds": (8, float("inf")), "margin": 4, "value_at_margin": 0.5, "sigmoid": "linear"},
]


@pytest.mark.parametrize("kw", TOLERANCES, ids=str)
def test_each_scalar_tolerance_equals_dm_controls_bit_for_bit(kw):
    """The terms before they are combined: a one-ulp difference would often round away in a
    product, so each is compared alone."""
    from dm_control.utils import rewards

    rng = np.random.default_rng(4)
    lower, upper = kw.get("bounds", (0.0, 0.0))
    edges = [lower, upper, np.nextafter(lower, -np.inf), np.nextafter(upper, np.inf), 0.0, -0.0, np.inf, -np.inf]
    xs = [*rng.normal(lower, 2.0 + abs(lower), 8000), *rng.normal(lower, 1e-3, 500), *edges, np.nan]
    mine = fast_tasks.Tolerance(**kw)
    with np.errstate(invalid="ignore"):  # dm_control's inf - inf
        for x in map(np.float64, xs):
            assert same(mine(x), rewards.tolerance(x, **kw)), x


def test_the_array_tolerance_equals_dm_controls():
    from dm_control.utils import rewards

    rng = np.random.default_rng(5)
    for x in [*rng.normal(0.0, 5.0, 8000), 0.0, -0.0, 1e-300]:
        v = np.array([x])
        assert same(fast_tasks._gaussian_array(v, 5), rewards.tolerance(v, margin=5)), x


@pytest.mark.parametrize("domain, task, kernel", REPLACED)
def test_every_reward_and_observation_equals_dm_controls(domain, task, kernel):
    env = DMCEnv(domain, task, seed=3)._env
    reward, observe = dm_control_own(env)
    assert type(env.task.get_reward.__self__) is kernel
    n = env.action_spec().shape[0]
    rng = np.random.default_rng(0)
    for episode in range(3 if domain == "cartpole" else 1):
        env.task.random.seed(episode)
        ts = env.reset()
        assert same(ts.observation, observe(env.physics))
        for a in actions(rng, 1000 * n).reshape(1000, n):
            ts = env.step(a)
            assert same(ts.reward, reward(env.physics)), (episode, a)
            assert same(ts.observation, observe(env.physics)), (episode, a)
        assert ts.last()


@pytest.mark.parametrize("domain, task, kernel", REPLACED)
def test_states_far_from_an_episode_match_too(domain, task, kernel):
    """Random states across the state space: limbs anywhere, fast spins, bodies far out."""
    env = DMCEnv(domain, task, seed=0)._env
    reward, observe = dm_control_own(env)
    physics = env.physics
    rng = np.random.default_rng(1)
    for _ in range(300 if domain == "cartpole" else 100):
        with physics.reset_context():
            physics.data.qpos[:] = rng.normal(0.0, 2.0, physics.model.nq)
            physics.data.qvel[:] = rng.normal(0.0, 10.0, physics.model.nv) * (rng.random(physics.model.nv) < 0.9)
            physics.data.ctrl[:] = actions(rng, physics.model.nu)
        physics.step()  # contacts and sensors of that state
        assert same(env.task.get_reward(physics), reward(physics))
        assert same(env.task.get_observation(physics), observe(physics))


def test_the_speed_sensors_on_both_sides_of_each_bound_match():
    """The speed sensor set directly: below, at and above each task's target, beyond the margin, NaN."""
    for domain, task in [("cheetah", "run"), ("hopper", "hop"), ("walker", "run")]:
        env = DMCEnv(domain, task, seed=0)._env
        reward, _ = dm_control_own(env)
        physics = env.physics
        adr = env.task.get_reward.__self__.speed
        rng = np.random.default_rng(5)
        for x in [*rng.uniform(-15.0, 25.0, 3000), 10.0, 8.0, 2.0, 4.0, 1.0, 0.0, np.inf, np.nan]:
            physics.data.sensordata[adr] = x
            with np.errstate(invalid="ignore"):
                assert same(env.task.get_reward(physics), reward(physics)), (domain, x)


def test_a_reloaded_physics_is_read_from_its_new_arrays():
    from dm_control.suite import cartpole

    env = DMCEnv("cartpole", "swingup", seed=0)._env
    reward, observe = dm_control_own(env)
    env.reset()
    old = env.physics.data
    env.physics.reload_from_xml_string(*cartpole.get_model_and_assets())  # new mjData: the old arrays are stale
    assert env.physics.data is not old
    env.physics.data.qpos[:] = [0.5, 0.3]
    env.physics.forward()
    assert same(env.task.get_reward(env.physics), reward(env.physics))
    assert same(env.task.get_observation(env.physics), observe(env.physics))


@pytest.mark.parametrize(
    "domain, task, replaced",
    [
        *[(d, t, True) for d, t, _ in REPLACED],
        ("cartpole", "swingup_sparse", False),
        ("cartpole", "balance_sparse", False),
        ("cartpole", "two_poles", False),
        ("acrobot", "swingup_sparse", False),
        ("hopper", "stand", False),
        ("reacher", "easy", False),
    ],
)
def test_only_the_tasks_it_reproduces_are_replaced(domain, task, replaced):
    env = DMCEnv(domain, task, seed=0)
    assert env.fast is replaced
    assert ("get_reward" in vars(env._env.task)) is replaced


def test_the_env_steps_as_without_it(monkeypatch):
    """The wrapper's rows and rewards, with the replacement and without it."""

    def run() -> tuple[list, list]:
        env = DMCEnv("cartpole", "swingup", seed=7)
        rng = np.random.default_rng(2)
        rows, rewards = [env.reset()], []
        for a in actions(rng, 2500):
            obs, r, term, trunc = env.step(np.array([a]))
            rows.append(obs)
            rewards.append(r)
            if term or trunc:
                rows.append(env.reset())
        return rows, rewards

    fast_rows, fast_rewards = run()
    monkeypatch.setattr(fast_tasks, "DOMAINS", set())
    rows, rewards = run()
    assert rewards == fast_rewards and all(np.array_equal(a, b) for a, b in zip(rows, fast_rows))
    assert len(rows) == len(fast_rows) == 2503
