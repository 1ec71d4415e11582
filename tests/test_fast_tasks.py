"""``envs.fast_tasks``: cartpole's reward and observation, bit for bit those of dm_control's own
task methods, on every step of many episodes, for the tasks it replaces; other tasks untouched."""

from __future__ import annotations

import numpy as np
import pytest

from ablate_rl.envs import fast_tasks
from ablate_rl.envs.dmc import DMCEnv


def actions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random controls with the values the reward branches on: exactly 0, the limits, and beyond."""
    a = rng.uniform(-1.2, 1.2, n)
    a[::37], a[5::41], a[9::43] = 0.0, 1.0, -1.0
    a[11::47] = rng.normal(0.0, 0.01, a[11::47].shape)  # near 0
    return a


def test_each_tolerance_term_equals_dm_controls_bit_for_bit():
    """The terms before they are combined: one-ulp differences would often round away in the
    product, so each is compared alone, on scalars (the cart) and on arrays (the pole)."""
    from dm_control.utils import rewards

    rng = np.random.default_rng(4)
    xs = np.concatenate([rng.normal(0.0, 2.0, 20000), rng.normal(0.0, 1e-3, 1000), [0.0, -0.0, 1e-300, -2.0, 2.0]])
    for x in xs:
        assert fast_tasks._tolerance_at_zero_scalar(x, 2) == rewards.tolerance(x, margin=2), x
        v = np.array([x * 2.5])
        assert fast_tasks._tolerance_at_zero_array(v, 5).min() == rewards.tolerance(v, margin=5).min(), x


def dm_control_own(env):
    """The task's class methods: what dm_control computes without the replacement."""
    task = env.task
    return (lambda p: type(task).get_reward(task, p)), (lambda p: type(task).get_observation(task, p))


@pytest.mark.parametrize(
    "domain, task, kernel",
    [
        ("cartpole", "swingup", fast_tasks.Cartpole),
        ("cartpole", "balance", fast_tasks.Cartpole),
        ("cheetah", "run", fast_tasks.CheetahRun),
    ],
)
def test_every_reward_and_observation_equals_dm_controls(domain, task, kernel):
    env = DMCEnv(domain, task, seed=3)._env
    reward, observe = dm_control_own(env)
    assert type(env.task.get_reward.__self__) is kernel
    n = env.action_spec().shape[0]
    rng = np.random.default_rng(0)
    for episode in range(4 if domain == "cartpole" else 2):
        env.task.random.seed(episode)
        ts = env.reset()
        for name, value in observe(env.physics).items():
            assert np.array_equal(ts.observation[name], value) and ts.observation[name].dtype == value.dtype
        for a in actions(rng, 1000 * n).reshape(1000, n):
            ts = env.step(a)
            assert ts.reward == reward(env.physics), (episode, a)
            mine, theirs = ts.observation, observe(env.physics)
            assert list(mine) == list(theirs)
            for name in theirs:
                assert mine[name].dtype == theirs[name].dtype and np.array_equal(mine[name], theirs[name])
        assert ts.last()


def test_states_far_from_an_episode_match_too():
    """Random states across the whole state space (poles upside down, fast spins, the cart far out)."""
    env = DMCEnv("cartpole", "swingup", seed=0)._env
    reward, observe = dm_control_own(env)
    rng = np.random.default_rng(1)
    physics = env.physics
    for _ in range(3000):
        with physics.reset_context():
            physics.data.qpos[:] = rng.uniform([-3.0, -10.0], [3.0, 10.0])
            physics.data.qvel[:] = rng.normal(0.0, 10.0, 2) * rng.choice([0.0, 1.0], 2, p=[0.1, 0.9])
            physics.data.ctrl[:] = actions(rng, 1)
        assert env.task.get_reward(physics) == reward(physics)
        theirs = observe(physics)
        assert all(np.array_equal(env.task.get_observation(physics)[k], theirs[k]) for k in theirs)


def test_cheetah_speeds_on_both_sides_of_the_bound_match():
    """The speed sensor set directly: below, at and above 10 m/s, beyond the margin, NaN."""
    env = DMCEnv("cheetah", "run", seed=0)._env
    reward, _ = dm_control_own(env)
    physics = env.physics
    adr = env.task.get_reward.__self__.sensor
    rng = np.random.default_rng(5)
    for x in [*rng.uniform(-15.0, 25.0, 20000), 10.0, np.nextafter(10.0, 0.0), 0.0, -10.0, 20.0, np.inf, np.nan]:
        physics.data.sensordata[adr] = x
        with np.errstate(invalid="ignore"):  # dm_control's inf - inf at x = inf
            mine, theirs = env.task.get_reward(physics), reward(physics)
        assert mine == theirs or (np.isnan(mine) and np.isnan(theirs)), x
        assert type(mine) is float and type(theirs) is float


def test_a_reloaded_physics_is_read_from_its_new_arrays():
    env = DMCEnv("cartpole", "swingup", seed=0)._env
    reward, observe = dm_control_own(env)
    from dm_control.suite import cartpole

    env.reset()
    old = env.physics.data
    env.physics.reload_from_xml_string(*cartpole.get_model_and_assets())  # new mjData: the old arrays are stale
    assert env.physics.data is not old
    env.physics.data.qpos[:] = [0.5, 0.3]
    env.physics.forward()
    assert env.task.get_reward(env.physics) == reward(env.physics)
    assert np.array_equal(env.task.get_observation(env.physics)["position"], observe(env.physics)["position"])


@pytest.mark.parametrize(
    "domain, task, replaced",
    [
        ("cartpole", "swingup", True),
        ("cartpole", "balance", True),
        ("cartpole", "swingup_sparse", False),
        ("cartpole", "balance_sparse", False),
        ("cartpole", "two_poles", False),
        ("cheetah", "run", True),
        ("acrobot", "swingup", False),
    ],
)
def test_only_the_tasks_it_reproduces_are_replaced(domain, task, replaced):
    env = DMCEnv(domain, task, seed=0)
    assert env.fast is replaced
    assert ("get_reward" in vars(env._env.task)) is replaced
    assert ("get_observation" in vars(env._env.task)) is (replaced and domain == "cartpole")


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
    monkeypatch.setattr(fast_tasks, "KERNELS", {})
    rows, rewards = run()
    assert rewards == fast_rewards and all(np.array_equal(a, b) for a, b in zip(rows, fast_rows))
    assert len(rows) == len(fast_rows) == 2503
