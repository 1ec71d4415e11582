"""TRPO: conjugate gradient, the trust-region step and its line search."""

import numpy as np
import torch

from ablate_rl.algos.base import Techniques
from ablate_rl.algos.trpo import TRPO, TRPOConfig, conjugate_gradient, line_search, max_step
from ablate_rl.nets import gaussian_kl, gaussian_log_prob


def test_conjugate_gradient_matches_numpy_solve():
    rng = np.random.default_rng(0)
    m = rng.standard_normal((12, 12))
    a = m @ m.T + 12 * np.eye(12)  # SPD, well conditioned
    b = rng.standard_normal(12)
    at, bt = torch.from_numpy(a), torch.from_numpy(b)
    x = conjugate_gradient(lambda v: at @ v, bt, iters=12, residual_tol=1e-20)
    np.testing.assert_allclose(x.numpy(), np.linalg.solve(a, b), rtol=1e-6, atol=1e-8)


def test_max_step_meets_the_quadratic_kl_model():
    f = torch.diag(torch.tensor([1.0, 4.0, 9.0], dtype=torch.float64))
    x = torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64)
    s = max_step(x, f @ x, 0.01)
    torch.testing.assert_close(0.5 * s @ f @ s, torch.tensor(0.01, dtype=torch.float64))


def test_line_search_backtracks_and_rejects():
    theta, step = torch.zeros(2), torch.tensor([1.0, 0.0])
    # improvement always, KL = |theta|^2 -> accepted where 0.8^j <= 0.1, i.e. j = 11 > 10 tries
    j, t, *_ = line_search(lambda th: (1.0, float(th.pow(2).sum())), theta, step, 0.0, 0.01, 0.8, 10)
    assert j == -1 and torch.equal(t, theta)
    j, t, *_ = line_search(lambda th: (1.0, float(th.pow(2).sum())), theta, step, 0.0, 0.5, 0.8, 10)
    assert j == 2 and torch.allclose(t, torch.tensor([0.64, 0.0]))  # 0.8^2 = 0.64 -> KL 0.41
    j, *_ = line_search(lambda th: (-1.0, 0.0), theta, step, 0.0, 0.5, 0.8, 10)  # never improves
    assert j == -1


def make_trpo(max_kl=0.01):
    torch.manual_seed(0)
    cfg = TRPOConfig(hidden=[16, 16], batch_size=64, num_envs=1, max_kl=max_kl)
    tech = Techniques.of()
    return TRPO(3, 2, cfg, tech, total_steps=1000, num_envs=1, seed=0)


def test_trpo_step_keeps_kl_bound_and_improves_surrogate():
    agent = make_trpo()
    g = torch.Generator().manual_seed(1)
    obs = torch.randn(256, 3, generator=g)
    with torch.no_grad():
        mean, log_std = agent.policy(obs)
    actions = mean + log_std.exp() * torch.randn(256, 2, generator=g)
    adv = (actions - mean).sum(-1) + 0.1 * torch.randn(256, generator=g)  # learnable signal
    before = [p.detach().clone() for p in agent.policy.parameters()]
    m = agent.policy_step(obs, actions, adv)
    with torch.no_grad():
        new_mean, new_log_std = agent.policy(obs)
        kl = gaussian_kl(mean, log_std, new_mean, new_log_std).mean()
        ratio = torch.exp(gaussian_log_prob(new_mean, new_log_std, actions) - gaussian_log_prob(mean, log_std, actions))
        gain = float((ratio * adv).mean() - adv.mean())
    assert m["backtrack"] >= 0  # this easy problem must accept a step
    assert float(kl) <= 0.01 + 1e-6 and abs(float(kl) - m["kl"]) < 1e-6
    assert gain > 0 and abs(gain - m["surrogate_gain"]) < 1e-5
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.policy.parameters()))


def test_trpo_rejected_step_leaves_policy_unchanged():
    agent = make_trpo()
    obs, actions = torch.randn(64, 3), torch.randn(64, 2)
    adv = torch.zeros(64)  # nothing to improve: the surrogate cannot increase
    before = [p.detach().clone() for p in agent.policy.parameters()]
    m = agent.policy_step(obs, actions, adv)
    assert m["backtrack"] == -1 and m["kl"] == 0.0 and m["surrogate_gain"] == 0.0
    assert all(torch.equal(a, b) for a, b in zip(before, agent.policy.parameters()))
