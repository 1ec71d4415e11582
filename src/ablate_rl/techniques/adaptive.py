"""Adaptive learning techniques of the paper (§3.3); each fills one hook (``techniques.registry``).

* ``LinearLR`` (lrs): ``lr_t = lr_0 (1 - t / t_total)``, ``t`` in env steps at the
  start of the update (without it the learning rate stays ``lr_0``).
* ``AdvantageNorm`` (an): advantages to zero mean, unit std over the batch.
* ``GradClip`` (grad_clip): rescale gradients so their global L2 norm is at most
  ``max_norm`` (the paper's printed rule divides by the squared norm; we use the
  standard global-norm rule of the baselines it cites). Returns the norm *before* clipping
  (without it the agent measures that norm, ``global_grad_norm``, for its logs).
* ``KLStop`` (kl_stop): once the approximate KL of the current policy from the
  data-collecting policy exceeds ``margin * threshold``, the *policy* stops optimising on
  this batch: it leaves every remaining minibatch and epoch. The value network keeps
  training for all its epochs (as in Spinning Up, the paper's source): fitting the
  value does not move the policy. ``scope`` says over which samples the KL is estimated:
  ``batch`` (default) over the whole batch, before every ``check_every``-th policy step, as
  Spinning Up does before each of its full-batch steps; ``minibatch`` over the current
  minibatch before each policy step (a 64-sample estimate, noisy enough to cross 0.01 while
  the policy has barely moved: docs/techniques.md#kl-stopping).
* ``KLCutoff`` (kl_cutoff): adds ``coef * 1[kl > thr] * (kl - thr)^2`` to the loss that
  is minimised (the paper's equation, sign flipped for minimisation). It is zero and
  has zero slope at the threshold, so it is continuous there, and it keeps the
  optimisation going on the same data while pulling the policy back.

The approximate KL is the paper's estimator ``E[log pi_old(a|s) - log pi_new(a|s)]`` over
the samples at hand: for KL-stopping those of its ``scope``, for the cutoff penalty the current
minibatch (differentiated through).
"""

from __future__ import annotations

from collections.abc import Iterable

import torch

from ablate_rl.techniques.configs import (  # noqa: F401  (their configs, re-exported)
    NAMES,
    ANConfig,
    GradClipConfig,
    KLCutoffConfig,
    KLStopConfig,
    LRSConfig,
)


class LinearLR:
    """lrs: linear decay from the algorithm's ``lr`` at progress 0 to ``lr * final_fraction`` at 1."""

    def __init__(self, final_fraction: float = 0.0):
        self.final_fraction = final_fraction

    def learning_rate(self, lr: float, progress: float) -> float:
        p = min(max(progress, 0.0), 1.0)
        return lr * (1.0 - p * (1.0 - self.final_fraction))


class AdvantageNorm:
    def __init__(self, eps: float = 1e-8):
        self.eps = eps

    def advantages(self, adv: torch.Tensor) -> torch.Tensor:
        return (adv - adv.mean()) / (adv.std() + self.eps)


def global_grad_norm(params: Iterable[torch.Tensor]) -> torch.Tensor:
    grads = [p.grad for p in params if p.grad is not None]
    if not grads:
        return torch.zeros(())
    return torch.linalg.vector_norm(torch.stack(torch._foreach_norm(grads)))


class GradClip:
    def __init__(self, max_norm: float = 0.5):
        self.max_norm = max_norm

    def gradients(self, params: Iterable[torch.Tensor]) -> float:
        """Clip in place; the global norm before clipping."""
        return float(torch.nn.utils.clip_grad_norm_(list(params), self.max_norm, foreach=True))


class KLStop:
    SCOPES = ("batch", "minibatch")

    def __init__(self, threshold: float = 0.01, scope: str = "batch", check_every: int = 1, margin: float = 1.0):
        if scope not in self.SCOPES:
            raise ValueError(f"scope={scope!r}: one of {', '.join(self.SCOPES)}")
        self.threshold, self.scope, self.check_every, self.margin = threshold, scope, check_every, margin

    def due(self, policy_steps: int) -> bool:
        """Whether the whole-batch KL is to be checked before policy step ``policy_steps``."""
        # Step 0 is never checked: the policy is still the one that collected the batch.
        return self.scope == "batch" and policy_steps > 0 and policy_steps % self.check_every == 0

    def stops(self, approx_kl: float) -> bool:
        return approx_kl > self.margin * self.threshold


class KLCutoff:
    def __init__(self, threshold: float = 0.01, coef: float = 100.0):
        self.threshold, self.coef = threshold, coef

    def penalty(self, approx_kl: torch.Tensor) -> torch.Tensor:
        excess = torch.clamp(approx_kl - self.threshold, min=0.0)
        return self.coef * excess.pow(2)


def approx_kl(logp_old: torch.Tensor, logp_new: torch.Tensor) -> torch.Tensor:
    """The paper's sample estimate of KL(pi_old || pi_new)."""
    return (logp_old - logp_new).mean()
