"""TD3: target computation on a hand-made batch, target networks as true copies."""

import torch
from torch import nn

from ablate_rl.algos.base import Techniques
from ablate_rl.algos.td3 import TD3, TD3Config, smoothed_target_action
from ablate_rl.techniques.init import InitScheme


def make_td3(**kw):
    torch.manual_seed(0)
    cfg = TD3Config(hidden=[8, 8], buffer_size=100, batch_size=4, **kw)
    tech = Techniques.of(InitScheme("orthogonal"))
    return TD3(2, 2, cfg, tech, total_steps=1000, num_envs=1, seed=0)


class IdentityActor(nn.Module):
    def forward(self, obs):
        return obs


class FixedTwins(nn.Module):
    """Q1 = sum(a) + 1, Q2 = 2 sum(a): Q2 is the smaller one unless sum(a) > 1."""

    def forward(self, obs, act):
        s = act.sum(-1)
        return torch.stack([s + 1.0, 2.0 * s])


def test_td3_target_on_a_hand_made_batch():
    agent = make_td3(noise_clip=0.5, gamma=0.99)
    agent.actor_target, agent.critic_target = IdentityActor(), FixedTwins()
    next_obs = torch.tensor([[0.9, 0.0], [-0.2, 0.3], [0.0, 0.0], [0.8, 0.7]])
    noise = torch.tensor([[0.6, -0.1], [-2.0, 0.2], [0.0, 0.0], [0.0, 0.0]])
    rewards = torch.ones(4)
    terminated = torch.tensor([0.0, 1.0, 0.0, 0.0])  # row 0 is a truncation: it bootstraps
    # row 0: noise clipped to (0.5, -0.1), action (1.4 -> 1.0, -0.1), sum 0.9 -> min(1.9, 1.8)
    # row 1: terminated -> no bootstrap (its clipped action would be (-0.7, 0.5))
    # row 2: sum 0 -> min(1, 0) = 0
    # row 3: sum 1.5 -> min(2.5, 3.0) = 2.5 (Q1 is the minimum here)
    expected = torch.tensor([1 + 0.99 * 1.8, 1.0, 1.0, 1 + 0.99 * 2.5])
    torch.testing.assert_close(agent.target(next_obs, rewards, terminated, noise), expected)


def test_smoothed_target_action_clips_noise_then_clamps():
    mu = torch.tensor([[0.9, -0.9, 0.0]])
    noise = torch.tensor([[0.6, -0.3, -5.0]])
    torch.testing.assert_close(smoothed_target_action(mu, noise, 0.5), torch.tensor([[1.0, -1.0, -0.5]]))


def test_targets_are_independent_copies_member_by_member():
    agent = make_td3()
    for src, tgt in zip(agent.critic.linear_layers(), agent.critic_target.linear_layers()):
        assert torch.equal(src.weight[1], tgt.weight[1]) and torch.equal(src.bias[1], tgt.bias[1])
        assert not torch.equal(src.weight[0], src.weight[1])  # the twins differ
    for src, tgt in zip(agent.actor.parameters(), agent.actor_target.parameters()):
        assert torch.equal(src, tgt) and src.data_ptr() != tgt.data_ptr()
    assert not any(p.requires_grad for p in agent.critic_target.parameters())


def test_soft_update_moves_targets_by_tau():
    agent = make_td3(tau=0.25, policy_delay=1)
    before = [p.clone() for p in agent.critic_target.parameters()]
    with torch.no_grad():
        for p in agent.critic.parameters():
            p.add_(1.0)
    agent.update_critic_target()
    for b, src, tgt in zip(before, agent.critic.parameters(), agent.critic_target.parameters()):
        torch.testing.assert_close(tgt, b + 0.25 * (src - b))
