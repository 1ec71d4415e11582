"""CEM: finds the maximiser of known concave Q functions, returns the argmax it saw."""

import pytest
import torch

from ablate_rl.algos.cem import cem


def quadratic(target):
    """Q(s, a) = -||a - a*(s)||^2 where ``target`` maps states (M, O) to a*(s) (M, A)."""
    return lambda s, a: -(a - target(s)).pow(2).sum(-1)


@pytest.mark.parametrize(
    "seed,obs_dim,act_dim,scale,budget,tol",
    [
        (0, 3, 1, 0.9, dict(n=64, k=6, iters=2), 0.05),  # 1-D, the default budget
        (1, 4, 6, 0.8, dict(n=256, k=16, iters=10), 0.02),  # 6-D, a larger budget
    ],
)
def test_cem_finds_the_maximiser(seed, obs_dim, act_dim, scale, budget, tol):
    g = torch.Generator().manual_seed(seed)
    states = torch.randn(200 if act_dim == 1 else 50, obs_dim, generator=g)
    w = torch.randn(obs_dim, act_dim, generator=g)
    target = lambda s: scale * torch.tanh(s @ w)  # noqa: E731
    a = cem(quadratic(target), states, act_dim, generator=g, **budget)
    assert a.shape == (states.shape[0], act_dim)
    assert (a - target(states)).abs().max() < tol


@pytest.mark.parametrize("act_dim", [1, 3])
def test_cem_returns_the_best_sample_seen(act_dim):
    """The result is the argmax over every evaluated sample of its state (not any elite)."""
    g = torch.Generator().manual_seed(2)
    states = torch.randn(8, 2, generator=g)
    seen = []

    def q_fn(s, a):
        q = torch.sin(3 * a).sum(-1) + s[:, 0] * a[:, 0]  # many local optima
        seen.append((a.reshape(8, -1, act_dim), q.reshape(8, -1)))
        return q

    a, q = cem(q_fn, states, act_dim, n=32, k=4, iters=3, generator=g, return_values=True)
    all_q = torch.cat([qq for _, qq in seen], 1)
    all_a = torch.cat([aa for aa, _ in seen], 1)
    best = all_q.argmax(1)
    torch.testing.assert_close(q, all_q.max(1).values)
    torch.testing.assert_close(a, all_a[torch.arange(8), best])
    assert a.abs().max() <= 1.0


def test_cem_is_reproducible_with_its_generator():
    q = quadratic(lambda s: 0.5 * torch.tanh(s[:, :2]))
    s = torch.randn(5, 3)
    a1 = cem(q, s, 2, generator=torch.Generator().manual_seed(3))
    a2 = cem(q, s, 2, generator=torch.Generator().manual_seed(3))
    assert torch.equal(a1, a2)


def test_cem_blocks_give_bit_identical_searches():
    """Evaluating Q in cache-sized blocks is a speed choice only."""
    from ablate_rl.nets import TwinQ

    torch.manual_seed(0)
    q = TwinQ(4, 2, [32, 16]).requires_grad_(False)
    s = torch.randn(40, 4)
    with torch.no_grad():
        whole = cem(q.q1, s, 2, generator=torch.Generator().manual_seed(1), return_values=True, block=10**6)
        blocks = cem(q.q1, s, 2, generator=torch.Generator().manual_seed(1), return_values=True, block=100)
    assert all(torch.equal(x, y) for x, y in zip(whole, blocks))
