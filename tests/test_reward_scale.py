"""Reward scaling against its reference, Stable-Baselines3's own ``VecNormalize`` (reward
normalisation only), fed the same reward stream through a ``DummyVecEnv``; its first step, its
place in the off-policy agents (raw rewards stored, sampled batches scaled), its config, resume."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from ablate_rl.algos.registry import agent_class
from ablate_rl.build import make_techniques
from ablate_rl.launch.study import compose_run
from ablate_rl.loop import Run
from ablate_rl.run.config import ConfigError
from ablate_rl.techniques.reward_scale import RewardScale
from test_hostile_runs import same_logs, status, stopped_after


def reward_stream(steps: int, envs: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rewards of mixed scale with rare large spikes (float32, as envs give them), terminations
    and time-limit truncations at varied times: ``(rewards, terminated, truncated)``, ``(T, N)``."""
    rng = np.random.default_rng(seed)
    rewards = rng.normal(rng.uniform(-1, 3, envs), rng.uniform(0.1, 2, envs), (steps, envs))
    rewards += 50.0 * (rng.random((steps, envs)) < 0.005)
    rewards[0] = 0.98  # the same first reward everywhere: a first batch of zero variance, clipped
    terminated = rng.random((steps, envs)) < 0.004
    limits = rng.integers(40, 300, envs)  # each env's time limit
    t_in_episode = np.zeros(envs, int)
    truncated = np.zeros((steps, envs), bool)
    for t in range(steps):
        t_in_episode += 1
        truncated[t] = (t_in_episode == limits) & ~terminated[t]
        t_in_episode[terminated[t] | truncated[t]] = 0
    return rewards.astype(np.float32), terminated, truncated


class Scripted(gym.Env):
    """Replays column ``i`` of a reward stream, one row per step, whatever the actions and resets."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, stream: tuple[np.ndarray, np.ndarray, np.ndarray], i: int):
        self.stream, self.i, self.t = stream, i, 0

    def reset(self, *, seed=None, options=None):
        return np.zeros(1, np.float32), {}

    def step(self, action):
        rewards, terminated, truncated = self.stream
        t, i = self.t, self.i
        self.t += 1
        return np.zeros(1, np.float32), float(rewards[t, i]), bool(terminated[t, i]), bool(truncated[t, i]), {}


def sb3_reference(stream, gamma: float) -> VecNormalize:
    """SB3's ``VecNormalize`` (training, rewards only) over ``DummyVecEnv``s replaying ``stream``:
    its ``step_wait`` updates the return, its ``RunningMeanStd``, and resets the return at ``dones``
    (``DummyVecEnv``: terminated or truncated)."""
    envs = stream[0].shape[1]
    venv = VecNormalize(
        DummyVecEnv([lambda i=i: Scripted(stream, i) for i in range(envs)]), norm_obs=False, gamma=gamma
    )
    venv.reset()
    return venv


def step(venv: VecNormalize) -> np.ndarray:
    venv.step_async(np.zeros((venv.num_envs, 1), np.float32))
    return venv.step_wait()[1]


@pytest.mark.parametrize("gamma", [0.99, 0.9])
def test_scaled_rewards_equal_sb3_vecnormalize_on_the_same_stream(gamma):
    stream = reward_stream(2000, 8, seed=0)
    rewards, terminated, truncated = stream
    assert terminated.sum() > 20 and truncated.sum() > 20  # both kinds of episode end occur
    reference = sb3_reference(stream, gamma)
    ours = RewardScale()  # every default is the reference's
    ours.discount(gamma)
    sb3_scaled = np.zeros_like(rewards)
    for t in range(len(rewards)):
        sb3_scaled[t] = expected = step(reference)
        got = ours.rewards(rewards[t], terminated[t], truncated[t])
        assert got.dtype == expected.dtype == np.float32
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6, err_msg=f"step {t}")
    assert ours.var == pytest.approx(float(reference.ret_rms.var), rel=1e-12)
    assert ours.count == pytest.approx(reference.ret_rms.count, rel=1e-12)
    np.testing.assert_allclose(ours.ret, reference.returns, rtol=1e-12)
    clipped = np.abs(sb3_scaled) == reference.clip_reward
    assert clipped[0].all() and not clipped[100:].any()  # the clip acts on the first step only


@pytest.mark.parametrize(
    ("first", "clip"),
    [(np.full(8, 0.98, np.float32), 10.0), (np.array([0.5], np.float32), 10.0), (np.full(4, -2.0, np.float32), 3.0)],
)
def test_the_first_scaled_rewards_are_bounded_by_the_clip(first, clip):
    no = np.zeros(len(first), bool)
    scale, unclipped = RewardScale(0.99, clip=clip), RewardScale(0.99, clip=1e30)
    got = scale.rewards(first, no, no)
    assert (np.abs(got) <= clip).all()
    assert (np.abs(unclipped.rewards(first, no, no)) > clip).all()  # the bound is the clip's doing
    assert (np.sign(got) == np.sign(first)).all()


def off_policy_agent(algo: str, overrides=()):
    run = compose_run(
        [f"algo={algo}", "adaptive=[reward_scale]", "steps=1000", "eval.every=1000", "algo.hidden=[16,16]", *overrides]
    )
    return agent_class(algo)(3, 1, run.algo, make_techniques(run), 1000, 1, 0)


@pytest.mark.parametrize("algo", ["td3", "sac", "cgp"])
def test_the_off_policy_buffer_holds_raw_rewards_and_a_sampled_batch_is_scaled_by_current_statistics(algo):
    agent = off_policy_agent(algo, ["algo.gamma=0.95", "algo.batch_size=16", "algo.learning_starts=300"])
    stream = reward_stream(300, 1, seed=1)
    rewards, terminated, truncated = stream
    reference = sb3_reference(stream, gamma=0.95)  # the algorithm's gamma is the default
    obs, act = np.zeros((1, 3), np.float32), np.zeros((1, 1), np.float32)
    for t in range(len(rewards)):
        agent.observe(obs, act, rewards[t], obs, terminated[t], truncated[t])
        step(reference)
    np.testing.assert_array_equal(agent.buffer.rewards[:300], rewards[:, 0])  # raw, bit for bit
    assert agent.tech.selected["reward_scale"].var == pytest.approx(float(reference.ret_rms.var), rel=1e-12)

    sampled, batches = [], []
    real_sample = agent.buffer.sample
    agent.buffer.sample = lambda n: sampled.append(d := real_sample(n)) or {k: v.clone() for k, v in d.items()}
    agent.gradient_step = lambda batch: batches.append(batch["rewards"]) or {}
    assert agent.ready()
    agent.update(300)
    (raw,) = sampled
    got = torch.cat(batches).numpy()
    # SB3's ReplayBuffer._normalize_reward: VecNormalize.normalize_reward on the sampled raw rewards
    np.testing.assert_allclose(got, reference.normalize_reward(raw["rewards"].numpy()), rtol=0, atol=1e-6)
    assert not np.array_equal(got, raw["rewards"].numpy())


def test_gamma_is_the_algorithms_unless_set():
    assert off_policy_agent("td3", ["algo.gamma=0.97"]).tech.selected["reward_scale"].gamma == 0.97
    set_apart = off_policy_agent("td3", ["algo.gamma=0.97", "adaptive.reward_scale.gamma=0.9"])
    assert set_apart.tech.selected["reward_scale"].gamma == 0.9
    run = compose_run(["algo=ppo", "adaptive=[reward_scale]", "algo.gamma=0.98"])
    agent = agent_class("ppo")(3, 1, run.algo, make_techniques(run), 2048, run.algo.num_envs, 0)
    assert agent.tech.selected["reward_scale"].gamma == 0.98
    with pytest.raises(RuntimeError, match="discount"):
        RewardScale().rewards(np.ones(1, np.float32), np.zeros(1, bool), np.zeros(1, bool))


@pytest.mark.parametrize(
    ("override", "allowed"),
    [
        ("clip=0", "a number > 0"),
        ("clip=inf", "a finite number > 0"),
        ("prior_count=-1", "a number >= 0"),
        ("prior_var=-0.5", "a number >= 0"),
        ("gamma=1.5", r"a number in \(0, 1\]"),
        ("eps=0", "a number > 0"),
    ],
)
def test_a_bad_parameter_fails_in_one_line_naming_the_key(override, allowed):
    key, value = override.split("=")
    with pytest.raises(ConfigError, match=rf"^adaptive\.reward_scale\.{key}=.* is not allowed: {allowed}$"):
        compose_run(["algo=ppo", "adaptive=[reward_scale]", f"adaptive.reward_scale.{override}"])


def test_the_config_holds_the_references_defaults():
    cfg = compose_run(["algo=td3", "adaptive=[reward_scale]"]).adaptive["reward_scale"]
    reference = VecNormalize(DummyVecEnv([lambda: Scripted(reward_stream(1, 1, 0), 0)]), norm_obs=False)
    assert (cfg.clip, cfg.eps) == (reference.clip_reward, reference.epsilon)
    assert (cfg.prior_var, cfg.prior_count) == (float(reference.ret_rms.var), reference.ret_rms.count)
    assert cfg.gamma is None


RESUME = {
    "ppo": ["algo.num_envs=2", "algo.batch_size=512", "algo.minibatch_size=128", "algo.epochs=1", "steps=6144"],
    "td3": ["algo=td3", "algo.hidden=[32,32]", "algo.learning_starts=500", "steps=3000", "log.train_every=500"],
}


@pytest.mark.slow
@pytest.mark.parametrize("algo", sorted(RESUME))
def test_a_resumed_run_equals_an_uninterrupted_one(tmp_path, algo):
    cfg = compose_run(
        [
            *RESUME[algo],
            "adaptive=[reward_scale]",
            "eval.every=1000",
            "eval.episodes=1",
            "checkpoint.every=1000",
            "progress=false",
        ]
    )
    reference = tmp_path / "reference"
    assert Run(cfg, reference).execute() == "completed"
    run_dir = stopped_after(cfg, tmp_path / "run", saves=1)
    assert Run(cfg, run_dir).execute() == "completed"
    assert status(run_dir)["resumed_from"] > 0
    same_logs(run_dir, reference)
