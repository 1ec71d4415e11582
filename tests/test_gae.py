"""GAE against a direct reference, including time-limit truncation."""

import numpy as np
import pytest
import torch

from ablate_rl.buffers import gae


def reference(rewards, values, next_values, term, trunc, gamma, lam):
    """A_t = sum_l (gamma lam)^l delta_{t+l} within the episode, written from the definition."""
    T = len(rewards)
    deltas = [rewards[t] + gamma * (0.0 if term[t] else next_values[t]) - values[t] for t in range(T)]
    adv = np.zeros(T)
    for t in range(T):
        total, coef = 0.0, 1.0
        for u in range(t, T):
            total += coef * deltas[u]
            if term[u] or trunc[u]:
                break
            coef *= gamma * lam
        adv[t] = total
    return adv


@pytest.mark.parametrize("seed", range(3))
def test_gae_matches_reference_with_terminations_and_truncations(seed):
    rng = np.random.default_rng(seed)
    T = 37
    r, v, nv = rng.normal(size=T), rng.normal(size=T), rng.normal(size=T)
    term = rng.random(T) < 0.1
    trunc = (~term) & (rng.random(T) < 0.1)
    adv, ret = gae(
        *(torch.tensor(x)[:, None] for x in (r, v, nv)),
        torch.tensor(term)[:, None],
        torch.tensor(trunc)[:, None],
        0.99,
        0.95,
    )
    expected = reference(r, v, nv, term, trunc, 0.99, 0.95)
    np.testing.assert_allclose(adv[:, 0].numpy(), expected, rtol=1e-10)
    np.testing.assert_allclose(ret[:, 0].numpy(), expected + v, rtol=1e-10)


def test_known_answers_on_a_toy_chain():
    """Reward 1 per step, V = 0 everywhere except the bootstrap value 10 after truncation."""
    r = torch.ones(3, 1, dtype=torch.float64)
    v = torch.zeros(3, 1, dtype=torch.float64)
    nv = torch.tensor([[0.0], [0.0], [10.0]], dtype=torch.float64)
    no = torch.zeros(3, 1, dtype=torch.bool)
    end = torch.tensor([[False], [False], [True]])
    g, lam = 0.5, 1.0
    adv_trunc, _ = gae(r, v, nv, no, end, g, lam)
    # truncated: the last step bootstraps 10: deltas 1, 1, 1 + 0.5*10 = 6
    np.testing.assert_allclose(adv_trunc[:, 0], [1 + 0.5 + 0.25 * 6, 1 + 0.5 * 6, 6])
    adv_term, _ = gae(r, v, nv, end, no, g, lam)
    # terminated: no bootstrap: deltas 1, 1, 1
    np.testing.assert_allclose(adv_term[:, 0], [1.75, 1.5, 1.0])


def test_envs_are_independent_columns():
    rng = np.random.default_rng(1)
    r, v, nv = (torch.tensor(rng.normal(size=(10, 3))) for _ in range(3))
    f = torch.zeros(10, 3, dtype=torch.bool)
    adv, _ = gae(r, v, nv, f, f, 0.9, 0.8)
    for i in range(3):
        a1, _ = gae(r[:, i : i + 1], v[:, i : i + 1], nv[:, i : i + 1], f[:, :1], f[:, :1], 0.9, 0.8)
        np.testing.assert_allclose(adv[:, i], a1[:, 0])
