"""The three techniques added through the registry, each against an independent reference."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch

from ablate_rl.algos.base import Techniques
from ablate_rl.launch.study import compose_run
from ablate_rl.nets import TwinQ
from ablate_rl.techniques.critic_layer_norm import CriticLayerNorm
from ablate_rl.techniques.reward_scale import RewardScale
from ablate_rl.techniques.value_clip import ValueClip

# -- reward scaling ---------------------------------------------------------------------------


def reference_scaled(rewards: np.ndarray, dones: np.ndarray, gamma: float, eps: float) -> np.ndarray:
    """Loop by loop: every env's discounted return, the population std of all returns so far."""
    steps, envs = rewards.shape
    ret, seen, out = np.zeros(envs), [], np.zeros_like(rewards)
    for t in range(steps):
        ret = gamma * ret + rewards[t]
        seen.extend(ret)
        out[t] = rewards[t] / np.sqrt(np.var(seen) + eps)
        ret = np.where(dones[t], 0.0, ret)
    return out


def test_reward_scale_without_prior_or_clip_divides_by_the_population_std_of_every_return():
    """Its reference is SB3's VecNormalize (tests/test_reward_scale.py); with no prior and no
    effective clip, what is left is this plain definition."""
    rng = np.random.default_rng(0)
    rewards = rng.normal(3.0, 2.0, (50, 4)).astype(np.float32)
    dones = rng.random((50, 4)) < 0.1
    scale = RewardScale(gamma=0.9, eps=1e-8, clip=1e30, prior_count=0.0)
    got = np.stack([scale.rewards(r, d, np.zeros_like(d)) for r, d in zip(rewards, dones)])
    np.testing.assert_allclose(got, reference_scaled(rewards.astype(np.float64), dones, 0.9, 1e-8), rtol=1e-5)
    assert got.dtype == np.float32


def test_reward_scale_resumes_from_its_state_exactly():
    rng = np.random.default_rng(1)
    rewards, done = rng.normal(size=(20, 2)).astype(np.float32), np.zeros(2, bool)
    a = RewardScale(0.99)
    for r in rewards[:10]:
        a.rewards(r, done, done)
    b = RewardScale(0.99)
    b.load_state_dict(a.state_dict())
    for r in rewards[10:]:
        assert np.array_equal(a.rewards(r, done, done), b.rewards(r, done, done))


def test_reward_scale_state_is_in_the_agent_checkpoint():
    run = compose_run(["algo=td3", "adaptive=[reward_scale]", "steps=1000", "eval.every=1000"])
    from ablate_rl.algos.registry import agent_class
    from ablate_rl.build import make_techniques

    agent = agent_class("td3")(5, 1, run.algo, make_techniques(run), 1000, 1, 0)
    obs, act = np.zeros((1, 5), np.float32), np.zeros((1, 1), np.float32)
    no = np.zeros(1, bool)
    for r in (1.0, 2.0, -1.0):
        agent.observe(obs, act, np.array([r], np.float32), obs, no, no)
    buffer = io.BytesIO()
    torch.save(agent.checkpoint_state(), buffer)  # as checkpoint.save and load do
    buffer.seek(0)
    state = torch.load(buffer, weights_only=True)
    assert state["techniques"]["reward_scale"]["count"] == 1e-4 + 1 + 1 + 1  # SB3's prior weight, three steps
    fresh = agent_class("td3")(5, 1, run.algo, make_techniques(run), 1000, 1, 0)
    fresh.load_checkpoint_state(state)
    assert fresh.tech.selected["reward_scale"].state_dict() == agent.tech.selected["reward_scale"].state_dict()
    assert agent.buffer.state_dict()["rewards"].tolist() == [1.0, 2.0, -1.0]  # off-policy: raw


def test_an_absent_technique_leaves_no_trace():
    default = compose_run(["algo=ppo"])
    assert not {"reward_scale", "value_clip"} & set(default.adaptive)
    assert Techniques.of().pipeline("rewards") == [] and Techniques.of().state_dict() == {}


# -- PPO value-function clipping -----------------------------------------------------------------


def test_value_clip_is_the_larger_of_the_two_squared_errors():
    pred, old, target = torch.tensor([1.0, 0.0, 2.0]), torch.tensor([0.5, 0.5, 2.0]), torch.tensor([2.0, -1.0, 0.0])
    # by hand: clipped = [0.7, 0.3, 2.0]; errors (1, 1, 4) and (1.69, 1.69, 4) -> max (1.69, 1.69, 4)
    assert float(ValueClip(0.2).value_loss(pred, old, target)) == pytest.approx((1.69 + 1.69 + 4) / 3)
    # within the clip range it is the plain squared error
    assert float(ValueClip(10.0).value_loss(pred, old, target)) == pytest.approx(float((pred - target).pow(2).mean()))


def test_value_clip_only_for_ppo():
    from ablate_rl.run.config import ConfigError

    assert (
        compose_run(["algo=ppo", "adaptive=[value_clip]", "adaptive.value_clip.clip=0.5"]).adaptive["value_clip"].clip
        == 0.5
    )
    with pytest.raises(ConfigError, match="algo=trpo does not use it"):
        compose_run(["algo=trpo", "adaptive=[value_clip]"])
    with pytest.raises(ConfigError, match="adaptive.value_clip.clip"):
        compose_run(["algo=ppo", "adaptive=[value_clip]", "adaptive.value_clip.clip=0"])


# -- layer norm in the critics ----------------------------------------------------------------


def test_critic_layer_norm_matches_torch_modules():
    torch.manual_seed(0)
    critic = CriticLayerNorm().critic_net(TwinQ(3, 2, [8, 6], "relu"))
    with torch.no_grad():
        for g, b in zip(critic.gains, critic.biases):
            g.uniform_(0.5, 1.5), b.uniform_(-0.3, 0.3)
    obs, act = torch.randn(7, 3), torch.randn(7, 2)
    x = torch.cat([obs, act], -1)
    layers = critic.linear_layers()
    for m in range(2):  # each twin by torch.nn modules
        h = x
        for i, layer in enumerate(layers):
            h = h @ layer.weight[m] + layer.bias[m]
            if i < len(layers) - 1:
                ln = torch.nn.LayerNorm(h.shape[-1])
                with torch.no_grad():
                    ln.weight.copy_(critic.gains[i][m, 0]), ln.bias.copy_(critic.biases[i][m, 0])
                h = torch.relu(ln(h))
        torch.testing.assert_close(critic(obs, act)[m], h.squeeze(-1))
        if m == 0:
            torch.testing.assert_close(critic.q1(obs, act), h.squeeze(-1))


@pytest.mark.parametrize("algo", ["td3", "sac", "cgp"])
def test_critic_layer_norm_trains_its_gains(algo):
    from ablate_rl.build import build

    built = build(
        compose_run(
            [
                f"algo={algo}",
                "adaptive=[critic_layer_norm]",
                "steps=1000",
                "eval.every=1000",
                "eval.episodes=1",
                "algo.learning_starts=10",
                "algo.batch_size=8",
            ]
        )
    )
    agent, envs = built.agent, built.envs
    obs = envs.reset()
    gains = [g.detach().clone() for g in agent.critic.gains]
    while not agent.ready() or agent.updates == 0:
        a = agent.act(obs, explore=True)
        nxt = envs.step(a)
        agent.observe(obs, a, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated)
        obs = nxt
        if agent.ready():
            agent.update(10)
    assert any(not torch.equal(g, h) for g, h in zip(gains, agent.critic.gains))
    assert type(agent.critic_target).__name__ == "LayerNormTwinQ"
