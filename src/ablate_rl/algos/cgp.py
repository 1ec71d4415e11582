"""Cross-Entropy Guided Policies (Simmons-Edler et al. 2019).

Q-learning where the maximisation over actions is done by the cross-entropy method
(``algos.cem.cem``), and a deterministic policy network imitates CEM so that the
trained agent acts with one forward pass. Per gradient step:

* twin critics onto ``y = r + gamma (1 - terminated) max_a min_i Q'_i(s', a)``, the max
  approximated by CEM over the target twins' minimum;
* every ``policy_delay``-th gradient step, the policy ``pi(s)`` (400-300 ReLU, tanh
  output) regresses (MSE) onto ``CEM(Q_1, s)`` for the batch's states;
* target critics by Polyak averaging (``tau``).

Exploration acts with ``clamp(CEM(Q_1, s) + N(0, exploration_noise^2), -1, 1)``;
evaluation with ``pi(s)``. CEM runs under ``no_grad`` everywhere, so neither the critic
nor the policy receives gradients through the search.

CEM's 2 x 64 Q evaluations per state are ~95% of CGP's compute. ``cem_precision``
(default float32, the exact search) can run the critics' hidden layers of the *search* in
bfloat16, which is fast only where the CPU multiplies bfloat16 in hardware (AVX512-BF16 or
AMX; its speed on such a CPU is in docs/performance.md). The scalar head stays float32 and the
TD target is the float32 value of the action CEM chose, so only the ranking of samples sees
bfloat16 rounding (~0.4% per activation; its measured cost is in docs/algorithms.md).
Gradients and targets are float32 throughout; ``algo.precision`` (``ablate_rl.algos.precision``) sets
the critic's fit and the policy, never the searches. bfloat16 is a choice of computation,
asked for explicitly: on a CPU without native bfloat16 the run fails at build in one line
(emulated, it is many times slower than float32). The exploration search (one state, 64 rows)
always runs in float32: there the weight casts would cost more than they save.

``cem_precision=float32_fused`` keeps float32 everywhere but runs every search's hidden layers
as oneDNN kernels that fuse the matmul, bias and activation (``TwinQ.fused_evaluator``): no
separate passes over the activations for the bias and the ReLU. oneDNN sums in another order
than MKL, so Q values differ in the last bits and CEM may rank near-ties differently: a change
of computation (results are not bit-identical to ``float32``), asked for explicitly; not with
a ``critic_net`` technique. Its speed and what it was measured against: docs/performance.md.
"""

from __future__ import annotations

import torch

from ablate_rl.algos.cem import cem
from ablate_rl.algos.configs import CGPConfig, CGPSpec  # noqa: F401  (its config, re-exported)
from ablate_rl.algos.offpolicy import OffPolicyAgent, td_target, twin_min
from ablate_rl.algos.precision import compute_dtype, require_native
from ablate_rl.config.checks import ConfigError, check
from ablate_rl.nets import DeterministicActor
from ablate_rl.optim import adam


class CGP(CGPSpec, OffPolicyAgent):
    METRICS = ("critic_loss", "policy_loss", "q_mean", "target_mean", "critic_grad_norm", "policy_grad_norm")
    MUST_BE_FINITE = frozenset({"critic_loss", "q_mean", "target_mean", "critic_grad_norm"})

    def __init__(self, obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed):
        super().__init__(obs_dim, act_dim, cfg, techniques, total_steps, num_envs, seed)
        self.policy = DeterministicActor(obs_dim, act_dim, cfg.hidden, cfg.activation)
        self.initialized(self.policy, "policy")
        self.at_precision(self.policy)
        self.policy_params = list(self.policy.parameters())
        self.policy_opt = adam(self.policy_params, cfg.lr)
        # the search's arithmetic: the dtype of its hidden layers (None: the weights' own), and whether
        # each hidden layer's matmul, bias and activation run as one oneDNN kernel (``TwinQ.fused_evaluator``)
        self.cem_dtype, self.cem_fused = compute_dtype(cfg.cem_precision), cfg.cem_precision == "float32_fused"
        require_native("algo.cem_precision", cfg.cem_precision)
        if self.cem_fused:  # one probe row: a critic_net technique, or a torch without oneDNN, fails here
            try:
                self.critic.fused_evaluator(0)(torch.zeros(1, obs_dim), torch.zeros(1, act_dim))
            except (TypeError, RuntimeError, AttributeError, NotImplementedError) as e:
                raise ConfigError(f"algo.cem_precision=float32_fused is not available: {e}; use float32") from None

    def place(self, device: torch.device) -> None:
        device = torch.device(device)
        check(
            not (self.cem_fused and device.type != "cpu"),
            "algo.cem_precision",
            self.cfg.cem_precision,
            f"float32 or bfloat16 on device={device.type} (float32_fused runs oneDNN's CPU kernels)",
        )
        super().place(device)

    def precision(self) -> dict[str, str]:
        return {**super().precision(), "search": self.cfg.cem_precision}

    def search(self, q_fn, states: torch.Tensor, return_values: bool = False):
        """CEM's action for each state (and the value CEM found) under ``q_fn``."""
        cfg = self.cfg
        return cem(
            q_fn,
            states,
            self.act_dim,
            cfg.cem_samples,
            cfg.cem_elites,
            cfg.cem_iters,
            self.gen,
            return_values=return_values,
            block=1024 if self.device.type == "cpu" else None,  # the cache-sized blocks are the cpu's
            stop_point=self.stop_point,
        )

    def search_q(self, critic, member: int | None = None, dtype: torch.dtype | None = None):
        """``critic``'s ``evaluator(member, dtype)``, or its ``fused_evaluator(member)`` at
        ``cem_precision=float32_fused``: the Q that CEM ranks samples by."""
        return critic.fused_evaluator(member) if self.cem_fused else critic.evaluator(member, dtype)

    def target_q(self, dtype: torch.dtype | None = None):
        """``(obs, act) -> min_i Q'_i`` at ``dtype``, with the target weights as they are now."""
        q = self.search_q(self.critic_target, dtype=dtype)
        return lambda obs, act: twin_min(q(obs, act))

    def policy_action(self, x: torch.Tensor, explore: bool) -> torch.Tensor:
        if not explore:
            return self.policy(x)
        a = self.search(self.search_q(self.critic, 0), x)
        return (a + self.cfg.exploration_noise * self.noise(a.shape)).clamp_(-1.0, 1.0)

    def gradient_step(self, b: dict[str, torch.Tensor]) -> dict:
        cfg = self.cfg
        with torch.no_grad():
            next_a, next_q = self.search(self.target_q(self.cem_dtype), b["next_obs"], return_values=True)
            if self.cem_dtype is not None:  # ranked at low precision, valued at full
                next_q = self.target_q()(b["next_obs"], next_a)
            y = td_target(b["rewards"], b["terminated"], next_q, cfg.gamma)
        out = self.critic_step(b["obs"], b["actions"], y)
        if self.updates % cfg.policy_delay == 0:
            with torch.no_grad():
                a_star = self.search(self.search_q(self.critic, 0, self.cem_dtype), b["obs"])
            policy_loss = (self.policy(b["obs"]) - a_star).pow(2).mean()
            out["policy_grad_norm"] = self.optimize(self.policy_opt, policy_loss, self.policy_params)
            out["policy_loss"] = policy_loss.detach()
        self.update_critic_target()
        return out
