"""The Gymnasium adapter against Gymnasium itself: the contract of the DMC wrapper."""

import sys

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from ablate_rl.envs import gym as gym_env  # noqa: E402
from ablate_rl.envs import make_env, make_vec_env  # noqa: E402
from ablate_rl.envs.dmc import episode_seed  # noqa: E402


def raw_env(env_id, seed):
    env = gymnasium.make(env_id)
    obs, _ = env.reset(seed=seed)
    return env, obs


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "InvertedPendulum-v5", "HalfCheetah-v5"])
def test_obs_rewards_and_flags_match_gymnasium_with_rescaled_actions(env_id):
    """Pendulum's limits are [-2, 2], InvertedPendulum's [-3, 3] (it terminates under random actions)."""
    ours = make_env(f"gym:{env_id}", seed=7)
    raw, raw_obs = raw_env(env_id, episode_seed(7, 0, 0, 0))
    obs = ours.reset()
    assert obs.dtype == np.float32 and obs.shape == (ours.obs_dim,) == (raw_obs.size,)
    np.testing.assert_array_equal(obs, raw_obs.astype(np.float32))
    low, high = raw.action_space.low, raw.action_space.high
    rng = np.random.default_rng(0)
    for _ in range(60):
        a = rng.uniform(-1, 1, ours.act_dim)
        o, r, term, trunc = ours.step(a)
        raw_obs, raw_r, raw_term, raw_trunc, _ = raw.step((low + (a + 1) / 2 * (high - low)).astype(np.float32))
        np.testing.assert_allclose(o, raw_obs.astype(np.float32), rtol=1e-6, atol=1e-6)
        assert r == pytest.approx(raw_r, rel=1e-6, abs=1e-6) and (term, trunc) == (raw_term, raw_trunc)
        if term or trunc:
            break
    if env_id == "InvertedPendulum-v5":
        assert term and not trunc  # the pole fell: a termination, as Gymnasium says


class EndsAtStep(gymnasium.Env):
    """Terminates on its 3rd step, where its TimeLimit truncates too; Dict observations."""

    def __init__(self, low=-1.0):
        self.action_space = gymnasium.spaces.Box(low, 1.0, (2,), np.float32)
        self.observation_space = gymnasium.spaces.Dict(
            {"a": gymnasium.spaces.Box(-5, 5, (2, 2), np.float64), "b": gymnasium.spaces.Box(-5, 5, (1,))}
        )
        self.t = 0

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self.observation_space.sample(), {}

    def step(self, action):
        self.t += 1
        obs = {"a": np.full((2, 2), self.t, np.float64), "b": np.asarray(action[:1], np.float32)}
        return obs, float(self.t), self.t == 3, False, {}


ENDS = "ablate_rl_test/EndsAtLimit-v0"
UNBOUNDED = "ablate_rl_test/Unbounded-v0"
if ENDS not in gymnasium.envs.registry:
    gymnasium.register(ENDS, entry_point=EndsAtStep, max_episode_steps=3)
    gymnasium.register(UNBOUNDED, entry_point=EndsAtStep, kwargs={"low": -np.inf})


def test_time_limit_is_a_truncation_and_a_termination_on_the_last_step_stays_one():
    env = make_env("gym:Pendulum-v1", 0)
    env.reset()
    flags = [env.step(np.zeros(1))[2:] for _ in range(200)]
    assert all(f == (False, False) for f in flags[:-1]) and flags[-1] == (False, True)
    ends = make_env(f"gym:{ENDS}", 0)
    ends.reset()
    assert [ends.step(np.zeros(2))[2:] for _ in range(3)] == [(False, False), (False, False), (True, False)]


def test_dict_observations_are_flattened_in_gymnasiums_order():
    env = make_env(f"gym:{ENDS}", 0)
    env.reset()
    obs, reward, *_ = env.step(np.array([0.5, 0.0]))
    assert env.obs_dim == 5 and obs.dtype == np.float32 and reward == 1.0
    np.testing.assert_array_equal(obs, [1, 1, 1, 1, 0.5])


def test_vec_env_reseeds_each_episode_from_its_counters():
    envs = make_vec_env("gym:Pendulum-v1", 2, seed=3, stream=0)
    first = envs.reset().copy()
    assert not np.allclose(first[0], first[1])
    for _ in range(200):
        obs = envs.step(np.zeros((2, 1), np.float32))
    assert envs.truncated.all() and not envs.terminated.any() and envs.at_episode_start
    assert not np.allclose(obs, envs.final_obs)
    again = make_vec_env("gym:Pendulum-v1", 2, seed=3, stream=0)
    np.testing.assert_array_equal(again.load_state_dict(envs.state_dict()), obs)
    other_stream = make_vec_env("gym:Pendulum-v1", 2, seed=3, stream=1).reset()
    assert not np.allclose(other_stream, first)


@pytest.mark.parametrize(
    "name,words",
    [
        ("gym:CartPole-v1", ["gym:CartPole-v1", "Box action space", "Discrete"]),
        ("gym:NoSuchTask-v0", ["gym:NoSuchTask-v0", "Gymnasium environment id"]),
        (f"gym:{UNBOUNDED}", ["finite action limits"]),
    ],
)
def test_tasks_that_break_the_contract_fail_in_one_line(name, words):
    with pytest.raises(ValueError) as e:
        make_env(name, 0)
    assert "\n" not in str(e.value) and all(w in str(e.value) for w in words), str(e.value)


def test_without_gymnasium_a_gym_task_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    gym_env.problem.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"pip install 'ablate_rl\[gymnasium\]'"):
            make_env("gym:Pendulum-v1", 0)
    finally:
        gym_env.problem.cache_clear()


def test_evaluate_video_refuses_a_gymnasium_task_in_one_line(tmp_path):
    from types import SimpleNamespace

    from ablate_rl.tools.evaluate import EvaluateError, record

    policy = SimpleNamespace(run=SimpleNamespace(env="gym:Pendulum-v1"), agent=None)
    with pytest.raises(EvaluateError, match="dm_control tasks only, not env=gym:Pendulum-v1"):
        record(policy, tmp_path / "v.gif", seed=0, every=1)
    assert not (tmp_path / "v.gif").exists()
