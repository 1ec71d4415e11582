"""Shared mechanics of the replay-buffer methods (TD3, SAC, CGP).

The agent owns a ``ReplayBuffer`` of *raw* observations and rewards (passed through the
``observations`` pipeline and scaled at sampling time with the current statistics; the
observation stages' and the ``rewards`` techniques' statistics are updated in ``observe`` from
training transitions only, as SB3's ``ReplayBuffer`` under ``VecNormalize``), twin critics
evaluated as one ensemble (``TwinQ``) with a target copy, and the update cadence:

* the first ``warmup_steps`` env steps act uniformly at random in [-1, 1]^A (Fujimoto
  et al.'s replay warm start, paper §4; default 0, the paper's baseline has none);
* updates begin once ``max(learning_starts, warmup_steps)`` env steps are stored, so a
  warm start really fills the buffer before the first gradient step;
* then every ``update_every`` env steps the loop calls ``update``, which performs
  ``gradient_steps`` gradient steps on independent minibatches of ``batch_size``
  (sampled in one draw of ``gradient_steps * batch_size`` indices, i.i.d. with
  replacement, which is the same distribution as separate draws).

TD targets bootstrap unless ``terminated``: a time-limit truncation stores the true
final observation as ``next_obs`` and bootstraps from it (``td_target``).

Subclasses implement ``policy_action(x, explore)`` and ``gradient_step(batch)``, which
returns a dict of the metrics it computed; ``update`` averages them over the round and
reports NaN for a metric of ``METRICS`` that no step of the round computed (e.g. a
delayed actor loss). ``lrs`` scales every optimiser's learning rate by env-step progress;
``grad_clip`` clips each network's gradient separately (without it the agent measures the norm
that is logged).
"""

from __future__ import annotations

import copy
import math
from typing import ClassVar

import numpy as np
import torch
from torch import nn

from ablate_rl.algos.base import Agent
from ablate_rl.algos.configs import TRAIN_LOG, OffPolicy, OffPolicyConfig  # noqa: F401  (re-exported)
from ablate_rl.algos.precision import compute_dtype, require_native
from ablate_rl.buffers import ReplayBuffer
from ablate_rl.nets import MLP, TwinQ
from ablate_rl.optim import adam

# -- pure functions -------------------------------------------------------------------------


def td_target(rewards: torch.Tensor, terminated: torch.Tensor, next_value: torch.Tensor, gamma: float) -> torch.Tensor:
    """``r + gamma * (1 - terminated) * V(s')``.

    Only a termination stops bootstrapping; a truncated transition (DMC's time limit)
    bootstraps from its true final observation, so ``truncated`` is deliberately absent.
    """
    return rewards + gamma * (1.0 - terminated) * next_value


def twin_min(q: torch.Tensor) -> torch.Tensor:
    """Clipped double Q: the minimum over the ensemble dimension ``(members, B) -> (B,)``."""
    return q.min(0).values


def twin_critic_loss(q: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Sum over the twins of each one's mean squared TD error (Fujimoto et al.)."""
    return (q - target).pow(2).mean(-1).sum()


@torch.no_grad()
def soft_update(target: list[torch.Tensor], source: list[torch.Tensor], tau: float) -> None:
    """Polyak averaging in place: ``target <- target + tau * (source - target)``."""
    torch._foreach_lerp_(target, source, tau)


def frozen_copy(net: nn.Module) -> nn.Module:
    """A deep copy that takes no gradients (a target network starts equal to its source)."""
    return copy.deepcopy(net).requires_grad_(False)


# -- agent ----------------------------------------------------------------------------------


class OffPolicyAgent(OffPolicy, Agent):
    #: Every metric ``gradient_step`` may return, in logging order (NaN when not computed).
    METRICS: ClassVar[tuple[str, ...]] = ()

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        if num_envs != 1:
            raise ValueError(f"num_envs={num_envs}: the off-policy agents step one env")
        require_native("algo.precision", cfg.precision)
        self.buffer = ReplayBuffer(cfg.buffer_size, obs_dim, act_dim, self.rng)
        self.critic = TwinQ(obs_dim, act_dim, cfg.hidden, cfg.activation)
        for technique in techniques.pipeline("critic_net"):
            self.critic = technique.critic_net(self.critic)
        self.initialized(self.critic, "value")
        self.at_precision(self.critic)
        self.critic_target = frozen_copy(self.critic)  # member i of the target copies member i
        self.critic_params = list(self.critic.parameters())
        self.critic_target_params = list(self.critic_target.parameters())
        self.critic_opt = adam(self.critic_params, cfg.lr)
        for technique in self.reward_pipeline:
            technique.discount(cfg.gamma)
        self.env_steps = 0
        self.first_update = max(cfg.learning_starts, cfg.warmup_steps)

    # -- the loop's interface -------------------------------------------------------------
    @torch.inference_mode()
    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        if explore and self.env_steps < self.cfg.warmup_steps:
            return self.rng.uniform(-1.0, 1.0, (obs.shape[0], self.act_dim)).astype(np.float32)
        return self.policy_action(self.observations(self.on_device(obs)), explore).cpu().numpy()

    def observe(self, obs, actions, rewards, next_obs, terminated, truncated) -> None:
        if self.reward_pipeline:  # updates its statistics; the buffer keeps the raw rewards
            self.train_rewards(rewards, terminated, truncated)
        self.buffer.add(obs, actions, rewards, next_obs, terminated, truncated)
        if self.observation_pipeline:
            self.learn_observations(self.on_device(obs))
        self.env_steps += len(rewards)

    def ready(self) -> bool:
        return self.env_steps >= self.first_update and self.env_steps % self.cfg.update_every == 0

    def update(self, step: int) -> dict[str, float]:
        cfg = self.cfg
        lr = math.nan
        for opt in self.optimizers().values():
            lr = self.set_learning_rate(opt, cfg.lr, step / self.total_steps)
        g, b = cfg.gradient_steps, cfg.batch_size
        data = self.buffer.sample(g * b)
        if self.reward_pipeline:  # in host memory, as the techniques' statistics
            data["rewards"] = self.scaled_rewards(data["rewards"])
        data = {k: self.on_device(v) for k, v in data.items()}  # one copy per round (none on the cpu)
        data["obs"] = self.observations(data["obs"])
        data["next_obs"] = self.observations(data["next_obs"])
        sums: dict[str, torch.Tensor | float] = dict.fromkeys(self.METRICS, 0.0)
        counts = dict.fromkeys(self.METRICS, 0)
        for i in range(g):
            self.updates += 1
            out = self.gradient_step({k: v[i * b : (i + 1) * b] for k, v in data.items()})
            for k, v in out.items():
                sums[k] += v
                counts[k] += 1
        return {"lr": lr, **{k: float(sums[k] / counts[k]) if counts[k] else math.nan for k in self.METRICS}}

    def precision(self) -> dict[str, str]:
        return {"networks": self.cfg.precision}

    def scaled_rewards(self, rewards: torch.Tensor) -> torch.Tensor:
        """Sampled raw rewards through each ``rewards`` technique's ``scale`` (current statistics)."""
        r = rewards.numpy()
        for technique in self.reward_pipeline:
            r = technique.scale(r)
        return torch.from_numpy(r)

    # -- for subclasses -------------------------------------------------------------------
    def at_precision(self, net: MLP) -> MLP:
        """``net`` with its hidden layers at ``algo.precision``; call it before taking a target copy."""
        net.compute_dtype = compute_dtype(self.cfg.precision)
        return net

    def policy_action(self, x: torch.Tensor, explore: bool) -> torch.Tensor:
        raise NotImplementedError

    def gradient_step(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor | float]:
        raise NotImplementedError

    def optimize(self, opt: torch.optim.Optimizer, loss: torch.Tensor, params: list[torch.Tensor]) -> float:
        """One optimiser step on ``loss`` w.r.t. ``params`` only; returns the grad norm before clipping.

        ``autograd.grad`` leaves other networks' ``.grad`` untouched (an actor loss that
        goes through the critic neither needs nor accumulates critic gradients).
        """
        for p, grad in zip(params, torch.autograd.grad(loss, params)):
            p.grad = grad
        norm = self.clip_gradients(params)
        opt.step()
        return norm

    def critic_step(self, obs: torch.Tensor, actions: torch.Tensor, y: torch.Tensor) -> dict:
        """One twin-critic regression step onto the TD target ``y``; returns its metrics."""
        q = self.critic(obs, actions)
        loss = twin_critic_loss(q, y)
        return {
            "critic_loss": loss.detach(),
            "q_mean": q.detach().mean(),
            "target_mean": y.mean(),
            "critic_grad_norm": self.optimize(self.critic_opt, loss, self.critic_params),
        }

    def update_critic_target(self) -> None:
        soft_update(self.critic_target_params, self.critic_params, self.cfg.tau)

    # -- checkpointing ----------------------------------------------------------------------
    def extra_state(self) -> dict:
        return {"buffer": self.buffer.state_dict(), "env_steps": self.env_steps}

    def load_extra_state(self, state: dict) -> None:
        self.buffer.load_state_dict(state["buffer"])
        self.env_steps = int(state["env_steps"])
