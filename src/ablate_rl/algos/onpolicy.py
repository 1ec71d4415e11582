"""Shared mechanics of the Gaussian policy-gradient methods (PPO, TRPO).

Acting samples from an unbounded diagonal Gaussian (the env clips to the action
limits, as in the paper). Observations pass the ``observations`` pipeline (normalisation) when
acted upon and are stored as the policy saw them, so the update sees exactly that. Values are
computed once per batch, in one forward pass, after the rollout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ablate_rl.algos.base import Agent
from ablate_rl.algos.configs import OnPolicy, OnPolicyConfig  # noqa: F401  (its config, re-exported)
from ablate_rl.buffers import RolloutBuffer, gae
from ablate_rl.nets import MLP, GaussianPolicy


@dataclass
class Batch:
    obs: torch.Tensor
    actions: torch.Tensor
    logp: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    values: torch.Tensor


class OnPolicyAgent(OnPolicy, Agent):
    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        if cfg.batch_size % num_envs:
            raise ValueError(f"algo.batch_size={cfg.batch_size} must be a multiple of algo.num_envs={num_envs}")
        self.policy = GaussianPolicy(obs_dim, act_dim, cfg.hidden, cfg.activation, cfg.init_std)
        self.value = MLP(obs_dim, cfg.hidden, 1, cfg.activation)
        self.initialized(self.policy.mean, "policy")
        self.initialized(self.value, "value")
        self.advantage_pipeline = techniques.pipeline("advantages")
        self.buffer = RolloutBuffer(cfg.batch_size // num_envs, num_envs, obs_dim, act_dim)
        for technique in self.reward_pipeline:
            technique.discount(cfg.gamma)
        self._pending: tuple[np.ndarray, np.ndarray] | None = None  # act's inputs and actions, for observe

    @torch.inference_mode()
    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        """The mean (evaluation) or a sample; log-probs are computed once per batch in ``batch``."""
        x = self.observations(self.on_device(obs))
        mean = self.policy.mean(x)
        if not explore:
            return mean.cpu().numpy()
        actions = torch.addcmul(mean, self.policy.log_std.exp(), self.noise(mean.shape)).cpu().numpy()
        self._pending = (x.cpu().numpy(), actions)
        return actions

    @torch.inference_mode()
    def observe(self, obs, actions, rewards, next_obs, terminated, truncated) -> None:
        assert self._pending is not None, "observe follows act"
        x, a = self._pending
        if self.reward_pipeline:
            rewards = self.train_rewards(rewards, terminated, truncated)
        next_x = self.observations(self.on_device(next_obs)).cpu().numpy()
        self.buffer.add(x, a, rewards, next_x, terminated, truncated)
        if self.observation_pipeline:
            self.learn_observations(self.on_device(obs))

    def ready(self) -> bool:
        return self.buffer.full

    @torch.no_grad()
    def batch(self) -> Batch:
        """Flatten the rollout (on the agent's device) and attach GAE advantages and value targets."""
        b, cfg = self.buffer, self.cfg
        obs, actions, rewards, next_obs, terminated, truncated = (self.on_device(getattr(b, f)) for f in b.FIELDS)
        values = self.value(obs).squeeze(-1)
        next_values = self.value(next_obs).squeeze(-1)
        adv, ret = gae(rewards, values, next_values, terminated, truncated, cfg.gamma, cfg.lam)
        logp, _ = self.policy.log_prob(obs, actions)  # the policy has not changed since acting
        flat = lambda t: t.reshape(-1, *t.shape[2:])  # noqa: E731
        return Batch(flat(obs), flat(actions), flat(logp), flat(adv), flat(ret), flat(values))

    def advantages(self, adv: torch.Tensor) -> torch.Tensor:
        """The batch's advantages through the ``advantages`` pipeline (normalised under ``an``)."""
        for technique in self.advantage_pipeline:
            adv = technique.advantages(adv)
        return adv

    def extra_state(self) -> dict:
        return {"buffer": self.buffer.state_dict()}

    def load_extra_state(self, state: dict) -> None:
        self.buffer.load_state_dict(state["buffer"])


def explained_variance(pred: torch.Tensor, target: torch.Tensor) -> float:
    var = target.var()
    return float(1.0 - (target - pred).var() / var) if var > 0 else float("nan")
