"""PPO's KL-driven techniques on a scripted batch, against a scipy reference for the KL estimate.

The batch: 2048 states, actions drawn from the initial policy, and advantages that are pure
noise (the policy barely moves: true batch KL stays well below 0.01) or that reward the action's
deviation from the mean (the policy moves fast: the batch KL crosses 0.01 within two epochs).
"""

import numpy as np
import pytest
import torch
from scipy.stats import norm

from ablate_rl.algos.base import Techniques
from ablate_rl.algos.onpolicy import Batch
from ablate_rl.algos.ppo import PPO, PPOConfig
from ablate_rl.nets import gaussian_kl
from ablate_rl.techniques import adaptive

THRESHOLD = 0.01


def scripted_ppo(kl_stop=None, kl_cutoff=None, signal=0.0):
    """A PPO agent whose next update runs on a fixed batch; returns it and its check log.

    Each check of the whole-batch KL appends ``(policy steps done, the agent's estimate, the
    scipy estimate, the exact mean Gaussian KL over the batch)``.
    """
    torch.manual_seed(0)
    cfg = PPOConfig(hidden=[16, 16], num_envs=1)
    selected = {k: v for k, v in (("kl_stop", kl_stop), ("kl_cutoff", kl_cutoff)) if v is not None}
    tech = Techniques.of(adaptive=selected)  # the others absent
    agent = PPO(3, 1, cfg, tech, total_steps=10**6, num_envs=1, seed=0)
    g = torch.Generator().manual_seed(1)
    n = cfg.batch_size
    obs = torch.randn(n, 3, generator=g)
    with torch.no_grad():
        mean, log_std = (t.detach() for t in agent.policy(obs))
        actions = mean + log_std.exp() * torch.randn(n, 1, generator=g)
        logp, _ = agent.policy.log_prob(obs, actions)
    adv = signal * (actions - mean).sum(-1) + torch.randn(n, generator=g)
    batch = Batch(obs, actions, logp, adv, torch.zeros(n), torch.zeros(n))
    agent.batch = lambda: batch
    checks, estimate, steps = [], agent.batch_approx_kl, [0]
    # a gradient reaching the policy is a policy step
    next(agent.policy.parameters()).register_hook(lambda grad: steps.__setitem__(0, steps[0] + 1))

    def logged(b):
        value = estimate(b)
        with torch.no_grad():
            new_mean, new_log_std = (t.detach() for t in agent.policy(b.obs))
        mu, sigma = new_mean.double().numpy(), np.exp(new_log_std.double().numpy())
        new_logp = norm.logpdf(b.actions.double().numpy(), mu, sigma).sum(-1)
        reference = float(np.mean(b.logp.numpy().astype(np.float64) - new_logp))
        exact = float(gaussian_kl(mean, log_std, new_mean, new_log_std).mean())
        checks.append((steps[0], value, reference, exact))
        return value

    agent.batch_approx_kl = logged
    return agent, checks


def policy_steps(metrics) -> int:
    return round(metrics["epochs"] * 2048 / 64)


def test_batch_scope_does_not_stop_on_minibatch_noise():
    agent, checks = scripted_ppo(adaptive.KLStopConfig(THRESHOLD, "batch"))
    m = agent.update(2048)
    assert len(checks) == 10 * 32 - 1  # before every policy step but the first
    for _, value, reference, _ in checks:
        assert value == pytest.approx(reference, abs=2e-6)
    assert max(exact for *_, exact in checks) < 0.5 * THRESHOLD  # the policy never moves by 0.01
    assert m["kl_stopped"] == 0.0 and m["epochs"] == 10.0 and np.isnan(m["kl_stop_value"])
    # the checks change nothing: the same policy as without KL-stopping
    plain, _ = scripted_ppo()
    plain.update(2048)
    for a, b in zip(agent.policy.parameters(), plain.policy.parameters()):
        assert torch.equal(a, b)


def test_minibatch_scope_stops_on_noise():
    """The former rule: one 64-sample estimate crosses 0.01 while the policy has barely moved."""
    agent, checks = scripted_ppo(adaptive.KLStopConfig(THRESHOLD, "minibatch"))
    m = agent.update(2048)
    assert checks == []  # never looks at the whole batch
    assert m["kl_stopped"] == 1.0 and m["epochs"] < 5 and m["kl_stop_value"] > THRESHOLD
    assert m["kl"] < 0.2 * THRESHOLD  # exact KL after the update (no policy step after the stop)


@pytest.mark.parametrize("check_every", [1, 4, 7])
def test_batch_scope_stops_within_its_check_interval_once_the_batch_kl_crosses(check_every):
    every_step, checks = scripted_ppo(adaptive.KLStopConfig(THRESHOLD, "batch"), signal=1.0)
    first = policy_steps(every_step.update(2048))  # the estimate exceeds 0.01 after `first` steps
    assert checks[-1][0] == first and checks[-1][1] > THRESHOLD >= checks[-2][1]
    assert 0.5 * THRESHOLD < checks[-1][3] < 2 * THRESHOLD  # the policy really moved by ~0.01
    agent, sparse = scripted_ppo(adaptive.KLStopConfig(THRESHOLD, "batch", check_every), signal=1.0)
    m = agent.update(2048)
    done = policy_steps(m)
    assert first <= done < first + check_every and done % check_every == 0
    assert [c[0] for c in sparse] == list(range(check_every, done + 1, check_every))
    assert m["kl_stopped"] == 1.0 and m["kl_stop_value"] == sparse[-1][1] > THRESHOLD


def test_margin_scales_the_threshold():
    agent, checks = scripted_ppo(adaptive.KLStopConfig(THRESHOLD, "batch", margin=1.5), signal=1.0)
    agent.update(2048)
    assert checks[-1][1] > 1.5 * THRESHOLD >= checks[-2][1]


def test_kl_cutoff_logs_the_share_of_minibatches_with_a_penalty():
    agent, _ = scripted_ppo(kl_cutoff=adaptive.KLCutoffConfig(THRESHOLD, 100.0))
    seen, penalty = [], adaptive.KLCutoff.penalty
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(
            adaptive.KLCutoff, "penalty", lambda self, kl: (seen.append(float(kl.detach())), penalty(self, kl))[1]
        )
        m = agent.update(2048)
    assert len(seen) == 320
    assert m["kl_cutoff_active"] == pytest.approx(np.mean(np.array(seen) > THRESHOLD))
    assert 0 < m["kl_cutoff_active"] and m["kl"] < THRESHOLD  # active on noise alone
