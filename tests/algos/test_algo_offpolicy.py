"""Shared off-policy mechanics: cadence, warm start, metric keys, raw replay, checkpoints."""

import io
import math

import numpy as np
import pytest
import torch

from ablate_rl.algos.base import Techniques
from ablate_rl.algos.offpolicy import td_target, twin_critic_loss
from ablate_rl.algos.registry import agent_class, names
from ablate_rl.techniques.configs import NormalizationConfig

OFF_POLICY = names("off-policy")


def make(algo, seed=0, **kw):
    torch.manual_seed(seed)
    cls = agent_class(algo)
    base = dict(hidden=[16, 16], buffer_size=200, batch_size=8, learning_starts=10, update_every=5, gradient_steps=3)
    if algo == "cgp":
        base.update(cem_samples=8, cem_elites=2)
    cfg = cls.Config(**{**base, **kw})
    techniques = Techniques.of(normalization=NormalizationConfig("obs"))
    return cls(3, 2, cfg, techniques, total_steps=1000, num_envs=1, seed=seed)


def feed(agent, n, rng, offset=0.0):
    for _ in range(n):
        obs = (rng.standard_normal((1, 3)) + offset).astype(np.float32)
        agent.observe(
            obs,
            agent.act(obs, explore=True),
            rng.standard_normal(1).astype(np.float32),
            obs + 0.1,
            np.zeros(1, bool),
            np.zeros(1, bool),
        )


def test_td_target_bootstraps_unless_terminated():
    y = td_target(torch.tensor([1.0, 1.0]), torch.tensor([0.0, 1.0]), torch.tensor([5.0, 5.0]), 0.5)
    torch.testing.assert_close(y, torch.tensor([3.5, 1.0]))
    q = torch.tensor([[1.0, 2.0], [3.0, 2.0]])
    torch.testing.assert_close(twin_critic_loss(q, torch.tensor([1.0, 2.0])), torch.tensor(2.0))


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_cadence_and_metric_keys(algo):
    agent = make(algo, learning_starts=10, warmup_steps=20)
    rng = np.random.default_rng(0)
    ready_at, keys = [], set()
    for step in range(1, 41):
        feed(agent, 1, rng)
        if agent.ready():
            ready_at.append(step)
            m = agent.update(step)
            keys.add(tuple(m))
            assert all(math.isfinite(m[k]) for k in agent.MUST_BE_FINITE)
    assert ready_at == [20, 25, 30, 35, 40]  # updates wait for the warm start to fill the buffer
    assert len(keys) == 1 and set(next(iter(keys))) == {"lr", *agent.METRICS}
    assert agent.updates == 5 * 3


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_warmup_acts_uniformly_then_by_policy(algo):
    agent = make(algo, warmup_steps=5)
    obs = np.zeros((1, 3), np.float32)
    rng_state = agent.rng.bit_generator.state
    a = agent.act(obs, explore=True)
    agent.rng.bit_generator.state = rng_state
    np.testing.assert_array_equal(a, agent.rng.uniform(-1.0, 1.0, (1, 2)).astype(np.float32))
    feed(agent, 5, np.random.default_rng(0))
    assert np.abs(agent.act(obs, explore=True)).max() <= 1.0
    np.testing.assert_array_equal(agent.act(obs, explore=False), agent.act(obs, explore=False))


def test_delayed_actor_loss_is_nan_when_not_computed():
    agent = make("td3", gradient_steps=1, update_every=1, policy_delay=2, learning_starts=1)
    feed(agent, 1, np.random.default_rng(0))
    first, second = agent.update(1), agent.update(2)
    assert math.isnan(first["actor_loss"]) and math.isfinite(second["actor_loss"])


def test_replay_stores_raw_observations_and_normaliser_learns_them():
    agent = make("td3")
    feed(agent, 50, np.random.default_rng(0), offset=100.0)
    assert agent.buffer.obs[:50].mean() > 90  # raw
    assert abs(float(agent.normalizer.mean.mean()) - 100.0) < 1.0


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_checkpoint_round_trip_continues_identically(algo):
    a = make(algo, seed=0)
    feed(a, 30, np.random.default_rng(0))
    a.update(30)
    buf = io.BytesIO()
    torch.save(a.checkpoint_state(), buf)
    buf.seek(0)
    b = make(algo, seed=1)
    b.load_checkpoint_state(torch.load(buf, weights_only=True))
    obs = np.ones((1, 3), np.float32)
    np.testing.assert_array_equal(a.act(obs, True), b.act(obs, True))
    assert a.update(35) == b.update(35)
