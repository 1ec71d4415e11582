"""Trust Region Policy Optimisation (Schulman et al. 2015) with the paper's appendix defaults.

Per batch of ``batch_size`` env steps (GAE advantages, normalised when ``an`` is
selected):

1. ``g = grad L(theta)`` of the surrogate ``L = E[pi_theta(a|s) / pi_old(a|s) * A]``;
2. ``x ~= F^-1 g`` by ``cg_iters`` conjugate-gradient iterations, where ``F v`` is the
   Hessian-vector product of the mean KL(pi_old || pi_theta) (double backprop) plus
   ``cg_damping * v``;
3. the full step ``sqrt(2 delta / x^T F x) * x``, shrunk by ``backtrack_coef^j`` for
   ``j = 0 .. backtrack_iters - 1`` until the surrogate *improves* and the exact mean
   Gaussian KL is ``<= delta``; if no ``j`` qualifies the policy is left unchanged
   (``backtrack = -1``);
4. the value net: ``value_epochs`` full-batch Adam steps (lr ``value_lr``) on the
   squared error to the GAE returns. Full batch, as in Spinning Up's TRPO (the same 80
   iterations at 1e-3): 80 steps on 5000 samples cost a few milliseconds each.

The policy step size is set by ``delta``, not by a learning rate, so ``lrs`` (and
``grad_clip``, ``kl_stop``, ``kl_cutoff``) would change only the value fit or nothing:
TRPO honours ``an`` alone.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from ablate_rl.algos.configs import TRPOConfig, TRPOSpec  # noqa: F401  (its config, re-exported)
from ablate_rl.algos.onpolicy import OnPolicyAgent, explained_variance
from ablate_rl.nets import gaussian_entropy, gaussian_kl, gaussian_log_prob

# -- pure functions -------------------------------------------------------------------------


def conjugate_gradient(
    avp: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int, residual_tol: float = 1e-10
) -> torch.Tensor:
    """Approximately solve ``A x = b`` for symmetric positive-definite ``A`` given ``v -> A v``."""
    x = torch.zeros_like(b)
    r, p = b.clone(), b.clone()
    rr = r.dot(r)
    for _ in range(iters):
        if rr <= residual_tol:
            break
        ap = avp(p)
        alpha = rr / p.dot(ap)
        x += alpha * p
        r -= alpha * ap
        rr_new = r.dot(r)
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def max_step(direction: torch.Tensor, f_direction: torch.Tensor, max_kl: float) -> torch.Tensor:
    """Scale ``direction`` so the quadratic KL model ``0.5 s^T F s`` equals ``max_kl``."""
    shs = direction.dot(f_direction).clamp_min(1e-12)
    return torch.sqrt(2.0 * max_kl / shs) * direction


def line_search(
    evaluate: Callable[[torch.Tensor], tuple[float, float]],
    theta: torch.Tensor,
    full_step: torch.Tensor,
    surrogate_old: float,
    max_kl: float,
    coef: float,
    iters: int,
) -> tuple[int, torch.Tensor, float, float]:
    """Backtracking: the first ``theta + coef^j full_step`` that improves the surrogate within KL.

    ``evaluate(theta) -> (surrogate, kl)``. Returns ``(j, theta_new, surrogate, kl)``,
    with ``j = -1``, ``theta`` and ``(surrogate_old, 0)`` when no step is accepted.
    """
    for j in range(iters):
        candidate = theta + coef**j * full_step
        surrogate, kl = evaluate(candidate)
        if surrogate > surrogate_old and kl <= max_kl:
            return j, candidate, surrogate, kl
    return -1, theta, surrogate_old, 0.0


def flat_grad(y: torch.Tensor, params: list[torch.Tensor], **kw) -> torch.Tensor:
    return torch.cat([g.reshape(-1) for g in torch.autograd.grad(y, params, **kw)])


# -- agent (its config: algos.configs.TRPOConfig) ----------------------------------------------


class TRPO(TRPOSpec, OnPolicyAgent):
    MUST_BE_FINITE = frozenset({"kl", "surrogate_gain", "value_loss", "entropy", "std", "grad_norm"})

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        self.value_opt = torch.optim.Adam(self.value.parameters(), lr=cfg.value_lr, foreach=True)

    def policy_step(self, obs: torch.Tensor, actions: torch.Tensor, adv: torch.Tensor) -> dict:
        """One trust-region step of the policy on a batch; returns its metrics."""
        cfg = self.cfg
        params = list(self.policy.parameters())
        with torch.no_grad():
            old_mean, old_log_std = self.policy(obs)
            logp_old = gaussian_log_prob(old_mean, old_log_std, actions)

        mean, log_std = self.policy(obs)
        surrogate = (torch.exp(gaussian_log_prob(mean, log_std, actions) - logp_old) * adv).mean()
        g = flat_grad(surrogate, params, retain_graph=True)  # the KL shares this forward
        kl = gaussian_kl(old_mean, old_log_std, mean, log_std).mean()
        kl_grad = flat_grad(kl, params, create_graph=True)

        def fvp(v: torch.Tensor) -> torch.Tensor:
            self.stop_point()
            return flat_grad(kl_grad.dot(v), params, retain_graph=True) + cfg.cg_damping * v

        direction = conjugate_gradient(fvp, g, cfg.cg_iters)
        full_step = max_step(direction, fvp(direction), cfg.max_kl)

        @torch.no_grad()
        def evaluate(theta: torch.Tensor) -> tuple[float, float]:
            self.stop_point()
            vector_to_parameters(theta, params)
            m, s = self.policy(obs)
            sur = (torch.exp(gaussian_log_prob(m, s, actions) - logp_old) * adv).mean()
            return float(sur), float(gaussian_kl(old_mean, old_log_std, m, s).mean())

        theta_old = parameters_to_vector(params).detach()
        surrogate_old = float(surrogate.detach())
        j, theta, surrogate_new, kl_new = line_search(
            evaluate, theta_old, full_step, surrogate_old, cfg.max_kl, cfg.backtrack_coef, cfg.backtrack_iters
        )
        with torch.no_grad():
            vector_to_parameters(theta, params)
        return {
            "kl": kl_new,
            "surrogate_gain": surrogate_new - surrogate_old,
            "backtrack": float(j),
            "expected_gain": float(g.dot(full_step)) * (cfg.backtrack_coef**j if j >= 0 else 0.0),
            "grad_norm": float(g.norm()),
            "step_norm": float(full_step.norm()),
        }

    def fit_value(self, obs: torch.Tensor, returns: torch.Tensor) -> torch.Tensor:
        """One regression step of the value net; returns the loss."""
        loss = (self.value(obs).squeeze(-1) - returns).pow(2).mean()
        self.value_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.value_grad_norm = self.clip_gradients(self.value.parameters())
        self.value_opt.step()
        return loss.detach()

    def update(self, step: int) -> dict[str, float]:
        b = self.batch()
        metrics = self.policy_step(b.obs, b.actions, self.advantages(b.advantages))
        value_loss = sum(float(self.fit_value(b.obs, b.returns)) for _ in range(self.cfg.value_epochs))
        self.buffer.clear()
        self.updates += 1
        log_std = self.policy.log_std.detach()
        return {
            **metrics,
            "value_loss": value_loss / self.cfg.value_epochs,
            "value_grad_norm": float(self.value_grad_norm),
            "entropy": float(gaussian_entropy(log_std)),
            "std": float(log_std.exp().mean()),
            "explained_variance": explained_variance(b.values, b.returns),
            "advantage_mean": float(b.advantages.mean()),
        }
