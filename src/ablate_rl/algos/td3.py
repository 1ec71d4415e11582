"""Twin Delayed DDPG (Fujimoto et al. 2018) with the paper's appendix defaults.

Per gradient step: critic regression of both twins onto
``y = r + gamma (1 - terminated) min_i Q'_i(s', clamp(mu'(s') + clip(eps, -c, c), -1, 1))``,
``eps ~ N(0, policy_noise^2)``; every ``policy_delay``-th gradient step, the actor ascends
``Q_1(s, mu(s))`` and both target networks move by Polyak averaging (``tau``).
Exploration: ``clamp(mu(s) + N(0, exploration_noise^2), -1, 1)``; evaluation: ``mu(s)``.

"Update steps 5" (the table) is read as: every 5 env steps, 5 gradient steps on
minibatches of 100 (one gradient step per env step, as in Fujimoto et al. and Spinning
Up). See docs/algorithms.md for this and the other choices.
"""

from __future__ import annotations

import torch

from ablate_rl.algos.configs import TD3Config, TD3Spec  # noqa: F401  (its config, re-exported)
from ablate_rl.algos.offpolicy import (
    OffPolicyAgent,
    frozen_copy,
    soft_update,
    td_target,
    twin_min,
)
from ablate_rl.nets import DeterministicActor
from ablate_rl.optim import adam


def smoothed_target_action(mu_next: torch.Tensor, noise: torch.Tensor, noise_clip: float) -> torch.Tensor:
    """Target policy smoothing: ``clamp(mu'(s') + clamp(noise, -c, c), -1, 1)``."""
    return (mu_next + noise.clamp(-noise_clip, noise_clip)).clamp(-1.0, 1.0)


class TD3(TD3Spec, OffPolicyAgent):
    METRICS = ("critic_loss", "actor_loss", "q_mean", "target_mean", "critic_grad_norm", "actor_grad_norm")
    MUST_BE_FINITE = frozenset({"critic_loss", "q_mean", "target_mean", "critic_grad_norm"})

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        self.actor = DeterministicActor(obs_dim, act_dim, cfg.hidden, cfg.activation)
        self.initialized(self.actor, "policy")
        self.actor_target = frozen_copy(self.at_precision(self.actor))
        self.actor_params = list(self.actor.parameters())
        self.actor_target_params = list(self.actor_target.parameters())
        self.actor_opt = adam(self.actor_params, cfg.lr)

    def policy_action(self, x: torch.Tensor, explore: bool) -> torch.Tensor:
        a = self.actor(x)
        if explore:
            a = (a + self.cfg.exploration_noise * self.noise(a.shape)).clamp_(-1.0, 1.0)
        return a

    @torch.no_grad()
    def target(
        self, next_obs: torch.Tensor, rewards: torch.Tensor, terminated: torch.Tensor, noise: torch.Tensor
    ) -> torch.Tensor:
        """The TD target for (normalised) ``next_obs``; ``noise`` is already scaled by policy_noise."""
        next_a = smoothed_target_action(self.actor_target(next_obs), noise, self.cfg.noise_clip)
        return td_target(rewards, terminated, twin_min(self.critic_target(next_obs, next_a)), self.cfg.gamma)

    def gradient_step(self, b: dict[str, torch.Tensor]) -> dict:
        cfg = self.cfg
        y = self.target(b["next_obs"], b["rewards"], b["terminated"], cfg.policy_noise * self.noise(b["actions"].shape))
        out = self.critic_step(b["obs"], b["actions"], y)
        if self.updates % cfg.policy_delay == 0:
            actor_loss = -self.critic.q1(b["obs"], self.actor(b["obs"])).mean()
            out["actor_grad_norm"] = self.optimize(self.actor_opt, actor_loss, self.actor_params)
            out["actor_loss"] = actor_loss.detach()
            soft_update(self.actor_target_params, self.actor_params, cfg.tau)
            self.update_critic_target()
        return out
