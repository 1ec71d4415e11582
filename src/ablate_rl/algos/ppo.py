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


class PPO(PPOSpec, OnPolicyAgent):
    MUST_BE_FINITE = frozenset({"policy_loss", "value_loss", "entropy", "approx_kl", "grad_norm"})

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        # One Adam over both nets: Adam is per-parameter, so this equals two optimisers, and one
        # backward of (value loss + policy loss) gives each net exactly its own gradient.
        self.opt = adam([*self.policy.parameters(), *self.value.parameters()], cfg.lr, cfg.weight_decay)
        self.lr_schedule = techniques.lrs(cfg.lr)
        self.value_loss_fn = next(iter(techniques.pipeline("value_loss")), None)  # None: plain MSE
        # The selected techniques of three hooks, each list empty when none is selected: the update
        # skips the work an absent one would waste (a minibatch KL, per-minibatch value norms).
        self.kl_penalties = techniques.pipeline("policy_kl_penalty")
        self.kl_stops = techniques.pipeline("policy_kl_stop")
        self.gradient_clips = techniques.pipeline("gradients")

    @torch.no_grad()
    def batch_approx_kl(self, b) -> float:
        """The paper's KL estimate over the whole batch, current policy against the collecting one."""
        logp, _ = self.policy.log_prob(b.obs, b.actions)
        return float(approx_kl(b.logp, logp))

    def update(self, step: int) -> dict[str, float]:
        cfg, tech = self.cfg, self.tech
        progress = (step - self.cfg.batch_size) / self.total_steps  # env steps before this batch
        lr = self.lr_schedule.apply(self.opt, progress)
        b = self.batch()
        adv = tech.an(b.advantages)
        with torch.no_grad():
            old_mean, old_log_std = self.policy(b.obs)

        n, mb = b.obs.shape[0], cfg.minibatch_size
        policy_active, policy_steps, kl_stopped, stop_value = True, 0, 0.0, math.nan
        sums = torch.zeros(5, device=self.device)  # policy_loss, entropy, clip_fraction, value_loss, grad_norm
        value_steps, cutoff_active = 0, torch.zeros((), device=self.device)
        value_params, policy_params = list(self.value.parameters()), list(self.policy.parameters())
        value_grad_norm = 0.0
        stop_on_minibatch = tech.kl_stop.scope == "minibatch"  # the identity's scope is batch
        needs_kl = stop_on_minibatch or bool(self.kl_penalties)
        for _ in range(cfg.epochs):
            # One gather per epoch; the minibatches are then contiguous slices of it (the same
            # rows as indexing each minibatch by its slice of the permutation).
            perm = torch.randperm(n, generator=self.gen).to(self.device)
            obs, actions, logp_old, adv_p, returns = (t[perm] for t in (b.obs, b.actions, b.logp, adv, b.returns))
            old_values = cast(torch.Tensor, b.values[perm] if self.value_loss_fn else None)  # read only then
            for i in range(0, n, mb):
                if policy_active and tech.kl_stop.due(policy_steps):
                    batch_kl = self.batch_approx_kl(b)
                    if tech.kl_stop(batch_kl):
                        policy_active, kl_stopped, stop_value = False, 1.0, batch_kl
                mb_obs, mb_logp_old = obs[i : i + mb], logp_old[i : i + mb]
                if self.value_loss_fn is None:
                    value_loss = (self.value(mb_obs).squeeze(-1) - returns[i : i + mb]).pow(2).mean()
                else:
                    value_loss = self.value_loss_fn.value_loss(
                        self.value(mb_obs).squeeze(-1), old_values[i : i + mb], returns[i : i + mb]
                    )
                loss = value_loss
                if policy_active:
                    logp, entropy = self.policy.log_prob(mb_obs, actions[i : i + mb])
                    kl = cast(torch.Tensor, approx_kl(mb_logp_old, logp) if needs_kl else None)  # read only then
                    if stop_on_minibatch and tech.kl_stop(float(kl.detach())):
                        policy_active, kl_stopped, stop_value = False, 1.0, float(kl.detach())
                    else:
                        surrogate, clip_frac = clipped_surrogate(logp, mb_logp_old, adv_p[i : i + mb], cfg.clip)
                        policy_loss = -surrogate  # terms that are off are left out of the graph
                        if cfg.ent_coef:
                            policy_loss = policy_loss - cfg.ent_coef * entropy.mean()
                        for penalty in self.kl_penalties:
                            policy_loss = policy_loss + penalty(kl)
                            cutoff_active += kl.detach() > penalty.threshold
                        loss = loss + policy_loss
                self.opt.zero_grad(set_to_none=True)
                loss.backward()  # policy params keep grad None after KL-stopping: Adam skips them
                for clip in self.gradient_clips:  # the norm before clipping
                    value_grad_norm = clip(value_params)
                if policy_active:
                    sums[4] += tech.grad_clip(policy_params)
                    sums[:3] += torch.stack([policy_loss.detach(), entropy.detach().mean(), clip_frac])
                    policy_steps += 1
                self.opt.step()
                sums[3] += value_loss.detach()
                value_steps += 1
        if not self.gradient_clips:  # only the last minibatch's norm is logged: measure it once
            value_grad_norm = tech.grad_clip(value_params)
        self.buffer.clear()
        self.updates += 1

        with torch.no_grad():
            new_mean, new_log_std = self.policy(b.obs)
            logp_new, _ = self.policy.log_prob(b.obs, b.actions)
            kl_exact = gaussian_kl(old_mean, old_log_std, new_mean, new_log_std).mean()
        p = max(policy_steps, 1)
        steps_per_epoch = -(-n // cfg.minibatch_size)
        return {
            "policy_loss": float(sums[0] / p),
            "value_loss": float(sums[3] / max(value_steps, 1)),
            "entropy": float(sums[1] / p),
            "approx_kl": float(approx_kl(b.logp, logp_new)),
            "kl": float(kl_exact),
            "clip_fraction": float(sums[2] / p),
            "grad_norm": float(sums[4] / p),
            "value_grad_norm": float(value_grad_norm),
            "lr": lr,
            "epochs": policy_steps / steps_per_epoch,
            "kl_stopped": kl_stopped,
            **({"kl_stop_value": stop_value} if self.kl_stops else {}),
            **({"kl_cutoff_active": float(cutoff_active) / p} if self.kl_penalties else {}),
            "explained_variance": explained_variance(b.values, b.returns),
            "std": float(self.policy.log_std.detach().exp().mean()),
            "advantage_mean": float(b.advantages.mean()),
        }
