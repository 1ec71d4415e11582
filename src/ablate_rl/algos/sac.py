"""Soft Actor-Critic (Haarnoja et al. 2018) with twin critics and automatic entropy tuning.

The policy is a tanh-squashed Gaussian with a state-dependent mean and log-std:
``a = tanh(u)``, ``u ~ N(mu(s), sigma(s)^2)``, whose log-density is evaluated at the
pre-tanh sample (``nets.tanh_gaussian_log_prob``). The init scheme sets the mean; sigma
starts at ``init_std`` in every state under every scheme (``nets.TanhGaussianActor``).
Per gradient step:

* critics onto ``y = r + gamma (1 - terminated) (min_i Q'_i(s', a') - alpha log pi(a'|s'))``,
  ``a' ~ pi(.|s')``;
* actor on ``E[alpha log pi(a|s) - min_i Q_i(s, a)]``, ``a ~ pi(.|s)`` (reparameterised);
* with ``autotune``, ``log alpha`` on ``-log alpha * (log pi(a|s) + target_entropy)``,
  ``target_entropy = -|A|``; otherwise ``alpha`` stays fixed;
* target critics by Polyak averaging (``tau``).

Evaluation acts with ``tanh(mu(s))``. Defaults and their sources: docs/algorithms.md.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from ablate_rl.algos.configs import SACConfig, SACSpec  # noqa: F401  (its config, re-exported)
from ablate_rl.algos.offpolicy import OffPolicyAgent, td_target, twin_min
from ablate_rl.nets import TanhGaussianActor
from ablate_rl.optim import adam


class SAC(SACSpec, OffPolicyAgent):
    METRICS = (
        "critic_loss",
        "actor_loss",
        "alpha",
        "alpha_loss",
        "entropy",
        "q_mean",
        "target_mean",
        "critic_grad_norm",
        "actor_grad_norm",
    )
    MUST_BE_FINITE = frozenset(
        {
            "critic_loss",
            "actor_loss",
            "alpha",
            "entropy",
            "q_mean",
            "target_mean",
            "critic_grad_norm",
            "actor_grad_norm",
        }
    )

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        self.actor = TanhGaussianActor(obs_dim, act_dim, cfg.hidden, cfg.activation, cfg.init_std)
        self.initialized(self.actor, "policy")
        self.at_precision(self.actor)
        self.actor_params = list(self.actor.parameters())
        self.actor_opt = adam(self.actor_params, cfg.lr)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(cfg.alpha)), requires_grad=cfg.autotune)
        self.target_entropy = -float(act_dim)
        if cfg.autotune:
            self.alpha_opt = adam([self.log_alpha], cfg.lr)

    def policy_action(self, x: torch.Tensor, explore: bool) -> torch.Tensor:
        if not explore:
            return torch.tanh(self.actor(x)[0])
        return self.actor.sample(x, self.noise((x.shape[0], self.act_dim)))[0]

    def gradient_step(self, b: dict[str, torch.Tensor]) -> dict:
        cfg, shape = self.cfg, b["actions"].shape
        alpha = self.log_alpha.detach().exp()
        with torch.no_grad():
            next_a, next_logp = self.actor.sample(b["next_obs"], self.noise(shape))
            next_v = twin_min(self.critic_target(b["next_obs"], next_a)) - alpha * next_logp
            y = td_target(b["rewards"], b["terminated"], next_v, cfg.gamma)
        out = self.critic_step(b["obs"], b["actions"], y)

        a, logp = self.actor.sample(b["obs"], self.noise(shape))
        actor_loss = (alpha * logp - twin_min(self.critic(b["obs"], a))).mean()
        out.update(
            actor_loss=actor_loss.detach(),
            alpha=alpha,
            entropy=-logp.detach().mean(),
            actor_grad_norm=self.optimize(self.actor_opt, actor_loss, self.actor_params),
        )
        if cfg.autotune:
            alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
            out["alpha_loss"] = alpha_loss.detach()
        self.update_critic_target()
        return out
