"""Proximal Policy Optimisation (Schulman et al. 2017) with the paper's appendix defaults.

Per batch of ``batch_size`` env steps: ``epochs`` passes over shuffled minibatches; on
each minibatch one step on ``value MSE + (-L_clip - ent_coef * H + KL-cutoff penalty)``.
Policy and value nets share no parameters, so this is one regression step of the value
net and one policy step; once KL-stopping fires the policy term is dropped and only the
value net keeps training (see ``techniques.adaptive``; with its default ``scope=batch`` the KL
is checked over the whole batch before every ``check_every``-th policy step). Advantages are normalised (when ``an``
is selected) once over the whole batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import torch

from ablate_rl.algos.configs import PPOConfig, PPOSpec  # noqa: F401  (its config, re-exported)
from ablate_rl.algos.onpolicy import OnPolicyAgent, explained_variance
from ablate_rl.nets import gaussian_kl
from ablate_rl.optim import adam
from ablate_rl.techniques.adaptive import approx_kl


def clipped_surrogate(
    logp: torch.Tensor, logp_old: torch.Tensor, adv: torch.Tensor, clip: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """PPO's ``L_clip`` (to maximise) and the fraction of clipped ratios."""
    ratio = torch.exp(logp - logp_old)
    surrogate = torch.min(ratio * adv, torch.clamp(ratio, 1.0 - clip, 1.0 + clip) * adv).mean()
    with torch.no_grad():
        clipped = ((ratio - 1.0).abs() > clip).float().mean()
    return surrogate, clipped


@dataclass
class UpdateLog:
    """One update's record: whether the policy still trains on this batch, the steps taken, and the
    sums of the minibatch metrics (0-d tensors on the agent's device: no sync per minibatch)."""

    policy_loss: torch.Tensor
    entropy: torch.Tensor
    clip_fraction: torch.Tensor
    grad_norm: torch.Tensor  # the policy's, before clipping
    value_loss: torch.Tensor
    kl_cutoff_active: torch.Tensor  # minibatches whose KL was above a penalty's threshold
    policy_active: bool = True  # False once KL-stopping fired: only the value net trains on
    policy_steps: int = 0
    value_steps: int = 0
    kl_stop_value: float = math.nan  # the KL that stopped the policy
    value_grad_norm: float = 0.0  # the last minibatch's, before clipping

    @classmethod
    def zeros(cls, device: torch.device) -> UpdateLog:
        def zero() -> torch.Tensor:
            return torch.zeros((), device=device)

        return cls(zero(), zero(), zero(), zero(), zero(), zero())

    def stop_policy(self, kl: float) -> None:
        self.policy_active, self.kl_stop_value = False, kl


@dataclass
class Minibatch:
    obs: torch.Tensor
    actions: torch.Tensor
    logp_old: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    old_values: torch.Tensor | None  # read only by a value_loss technique


class PPO(PPOSpec, OnPolicyAgent):
    MUST_BE_FINITE = frozenset({"policy_loss", "value_loss", "entropy", "approx_kl", "grad_norm"})

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        # One Adam over both nets: Adam is per-parameter, so this equals two optimisers, and one
        # backward of (value loss + policy loss) gives each net exactly its own gradient.
        self.opt = adam([*self.policy.parameters(), *self.value.parameters()], cfg.lr, cfg.weight_decay)
        self.value_params, self.policy_params = list(self.value.parameters()), list(self.policy.parameters())
        # PPO's own hooks, each list empty when no technique is selected: the update skips the work
        # an absent one would waste (a minibatch KL, per-minibatch value norms).
        self.value_loss_pipeline = techniques.pipeline("value_loss")  # at most one; empty: plain MSE
        self.kl_penalties = techniques.pipeline("policy_kl_penalty")
        self.kl_stops = techniques.pipeline("policy_kl_stop")
        self.minibatch_kl_stops = [t for t in self.kl_stops if t.scope == "minibatch"]

    @torch.no_grad()
    def batch_approx_kl(self, b) -> float:
        """The paper's KL estimate over the whole batch, current policy against the collecting one."""
        logp, _ = self.policy.log_prob(b.obs, b.actions)
        return float(approx_kl(b.logp, logp))

    def update(self, step: int) -> dict[str, float]:
        """``epochs`` passes over shuffled minibatches of the batch, one step on each."""
        progress = (step - self.cfg.batch_size) / self.total_steps  # env steps before this batch
        lr = self.set_learning_rate(self.opt, self.cfg.lr, progress)
        b = self.batch()
        adv = self.advantages(b.advantages)  # once over the whole batch
        with torch.no_grad():
            old_mean, old_log_std = self.policy(b.obs)
        log = UpdateLog.zeros(self.device)
        for _ in range(self.cfg.epochs):
            for mb in self.minibatches(b, adv):
                self.check_batch_kl(b, log)
                self.minibatch_step(mb, log)
        if not self.gradient_pipeline:  # only the last minibatch's norm is logged: measure it once
            log.value_grad_norm = self.clip_gradients(self.value_params)
        self.buffer.clear()
        self.updates += 1
        return self.update_metrics(b, old_mean, old_log_std, log, lr)

    def minibatches(self, b, adv: torch.Tensor):
        """One epoch's minibatches: one gather by a fresh permutation, then contiguous slices of it
        (the same rows as indexing each minibatch by its slice of the permutation)."""
        n, size = b.obs.shape[0], self.cfg.minibatch_size
        perm = torch.randperm(n, generator=self.gen).to(self.device)
        obs, actions, logp_old, adv_p, returns = (t[perm] for t in (b.obs, b.actions, b.logp, adv, b.returns))
        old_values = b.values[perm] if self.value_loss_pipeline else None
        for i in range(0, n, size):
            rows = slice(i, i + size)
            yield Minibatch(
                obs[rows],
                actions[rows],
                logp_old[rows],
                adv_p[rows],
                returns[rows],
                None if old_values is None else old_values[rows],
            )

    def check_batch_kl(self, b, log: UpdateLog) -> None:
        """KL-stopping (``scope=batch``): before a due policy step, stop the policy once the whole
        batch's KL from the collecting policy is too large."""
        due = [t for t in self.kl_stops if log.policy_active and t.due(log.policy_steps)]
        if due:
            kl = self.batch_approx_kl(b)
            if any(t.stops(kl) for t in due):
                log.stop_policy(kl)

    def value_loss(self, mb: Minibatch) -> torch.Tensor:
        pred = self.value(mb.obs).squeeze(-1)
        for technique in self.value_loss_pipeline:  # at most one: it replaces the squared error
            return technique.value_loss(pred, cast(torch.Tensor, mb.old_values), mb.returns)
        return (pred - mb.returns).pow(2).mean()

    def policy_loss(self, mb: Minibatch, log: UpdateLog) -> torch.Tensor | None:
        """``-L_clip - ent_coef * H + KL-cutoff penalty`` on a minibatch, its metrics added to
        ``log``; None once KL-stopping (``scope=minibatch``) stops the policy here."""
        logp, entropy = self.policy.log_prob(mb.obs, mb.actions)
        kl = approx_kl(mb.logp_old, logp) if self.minibatch_kl_stops or self.kl_penalties else None
        if kl is not None and any(t.stops(float(kl.detach())) for t in self.minibatch_kl_stops):
            log.stop_policy(float(kl.detach()))
            return None
        surrogate, clip_fraction = clipped_surrogate(logp, mb.logp_old, mb.advantages, self.cfg.clip)
        loss = -surrogate  # terms that are off are left out of the graph
        if self.cfg.ent_coef:
            loss = loss - self.cfg.ent_coef * entropy.mean()
        for technique in self.kl_penalties:
            kl = cast(torch.Tensor, kl)
            loss = loss + technique.penalty(kl)
            log.kl_cutoff_active += kl.detach() > technique.threshold
        log.policy_loss += loss.detach()
        log.entropy += entropy.detach().mean()
        log.clip_fraction += clip_fraction
        return loss

    def minibatch_step(self, mb: Minibatch, log: UpdateLog) -> None:
        """One Adam step on ``value MSE + policy loss`` (the value loss alone once the policy stopped)."""
        value_loss = self.value_loss(mb)
        policy_loss = self.policy_loss(mb, log) if log.policy_active else None
        loss = value_loss if policy_loss is None else value_loss + policy_loss
        self.opt.zero_grad(set_to_none=True)
        loss.backward()  # policy params keep grad None after KL-stopping: Adam skips them
        if self.gradient_pipeline:
            log.value_grad_norm = self.clip_gradients(self.value_params)
        if policy_loss is not None:
            log.grad_norm += self.clip_gradients(self.policy_params)
            log.policy_steps += 1
        self.opt.step()
        log.value_loss += value_loss.detach()
        log.value_steps += 1

    @torch.no_grad()
    def update_metrics(self, b, old_mean: torch.Tensor, old_log_std: torch.Tensor, log: UpdateLog, lr: float) -> dict:
        """The update's metrics: the minibatch means, and the policy's move over the whole batch."""
        new_mean, new_log_std = self.policy(b.obs)
        logp_new, _ = self.policy.log_prob(b.obs, b.actions)
        kl_exact = gaussian_kl(old_mean, old_log_std, new_mean, new_log_std).mean()
        p = max(log.policy_steps, 1)
        steps_per_epoch = -(-b.obs.shape[0] // self.cfg.minibatch_size)
        return {
            "policy_loss": float(log.policy_loss / p),
            "value_loss": float(log.value_loss / max(log.value_steps, 1)),
            "entropy": float(log.entropy / p),
            "approx_kl": float(approx_kl(b.logp, logp_new)),
            "kl": float(kl_exact),
            "clip_fraction": float(log.clip_fraction / p),
            "grad_norm": float(log.grad_norm / p),
            "value_grad_norm": float(log.value_grad_norm),
            "lr": lr,
            "epochs": log.policy_steps / steps_per_epoch,
            "kl_stopped": 0.0 if log.policy_active else 1.0,
            **({"kl_stop_value": log.kl_stop_value} if self.kl_stops else {}),
            **({"kl_cutoff_active": float(log.kl_cutoff_active) / p} if self.kl_penalties else {}),
            "explained_variance": explained_variance(b.values, b.returns),
            "std": float(self.policy.log_std.detach().exp().mean()),
            "advantage_mean": float(b.advantages.mean()),
        }
