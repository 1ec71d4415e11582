"""Observation clipping (``adaptive=[obs_clip]``) against numpy: raw observations are clipped to
[-clip, clip] before normalisation, in what the networks see and in what the normaliser learns."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from ablate_rl.algos.registry import agent_class
from ablate_rl.build import make_techniques
from ablate_rl.launch.study import compose_run
from ablate_rl.run.config import ConfigError

CLIP = 2.0


def td3_agent(*overrides: str):
    run = compose_run(["algo=td3", "adaptive=[obs_clip]", f"adaptive.obs_clip.clip={CLIP}", *overrides])
    return agent_class("td3")(3, 1, run.algo, make_techniques(run), 1000, 1, 0)


def observations(rng) -> np.ndarray:
    obs = rng.normal(0.0, 3.0, (60, 3))
    obs[::7] *= 100.0  # outliers far beyond the clip
    return obs.astype(np.float32)


def test_clipped_before_the_normaliser_learns_and_applies_them():
    agent, rng = td3_agent("normalization=obs"), np.random.default_rng(0)
    seen = observations(rng)
    act, no = np.zeros((1, 1), np.float32), np.zeros(1, bool)
    for x in seen:
        agent.observe(x[None], act, np.zeros(1, np.float32), x[None], no, no)
    clipped = np.clip(seen.astype(np.float64), -CLIP, CLIP)
    np.testing.assert_allclose(agent.normalizer.mean.numpy(), clipped.mean(0), rtol=1e-12)
    np.testing.assert_allclose(agent.normalizer.var.numpy(), clipped.var(0), rtol=1e-10)

    x = observations(rng)[:10]
    reference = np.clip((np.clip(x, -CLIP, CLIP) - clipped.mean(0)) / np.sqrt(clipped.var(0) + 1e-8), -10, 10)
    np.testing.assert_allclose(agent.observations(torch.from_numpy(x)).numpy(), reference, rtol=1e-5, atol=1e-6)
    with torch.no_grad():  # evaluation acts on the same
        expected = agent.actor(torch.tensor(reference, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(agent.act(x, explore=False), expected, rtol=1e-5, atol=1e-6)


def test_without_normalisation_the_networks_see_the_clipped_observations():
    x = observations(np.random.default_rng(1))
    np.testing.assert_array_equal(td3_agent().observations(torch.from_numpy(x)).numpy(), np.clip(x, -CLIP, CLIP))


@pytest.mark.parametrize("value", ["0", "-1", "inf"])
def test_a_bad_clip_fails_in_one_line_naming_key_value_and_allowed(value):
    with pytest.raises(ConfigError) as e:
        compose_run(["algo=td3", "adaptive=[obs_clip]", f"adaptive.obs_clip.clip={value}"])
    message = str(e.value)
    assert message.startswith(f"adaptive.obs_clip.clip={float(value)} is not allowed: a ") and "number > 0" in message
    assert "\n" not in message
