"""The cross-entropy method over actions, batched over states, for any action dimension.

``cem`` maximises ``q_fn(state, action)`` over actions in [-1, 1]^A, independently for
each of ``B`` states: sample ``n`` pre-tanh actions per state from ``N(mu, sigma^2)``,
squash them with tanh, keep the ``k`` with the highest Q, refit ``mu``, ``sigma`` on
those elites (in pre-tanh space, so the search stays inside the box without clipping),
and repeat ``iters`` times. It returns the best sample seen over all iterations (the
argmax of Q, DESIGN §6: not ``argpartition(...)[0]``, which is an arbitrary elite).

The search starts at ``mu = 0``, ``sigma = init_std = 1``: ``tanh(N(0, 1))`` is close to
uniform on [-1, 1] (its density stays within 0.4-0.7 of the uniform 0.5), so the first
population covers the whole action box.

Q is evaluated in blocks of ``block`` rows: with 400-300 critics a block of 1024 keeps the
activations in a core's cache, 1.4-2x faster than one ``B * n``-row pass, and every
row's value is bit-identical either way (rows are independent in the matmuls). CGP on a GPU
passes ``block=None``, one pass: the cache argument does not hold there, and each block is a
kernel launch of its own.

The search runs on ``states``' device; its samples are drawn from ``generator`` (a CPU
generator) and copied there, so a search on a GPU ranks the same samples as on the CPU.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

QFn = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]  # (M, O), (M, A) -> (M,)


def q_block(q_fn: QFn, states, actions, i: int, block: int, stop_point) -> torch.Tensor:
    if stop_point is not None:
        stop_point()
    return q_fn(states[i : i + block], actions[i : i + block])


def cem(
    q_fn: QFn,
    states: torch.Tensor,
    act_dim: int,
    n: int = 64,
    k: int = 6,
    iters: int = 2,
    generator: torch.Generator | None = None,
    init_std: float = 1.0,
    min_std: float = 1e-3,
    return_values: bool = False,
    block: int | None = 1024,
    stop_point: Callable[[], None] | None = None,
):
    """Approximate ``argmax_a q_fn(s, a)`` for each row of ``states`` ``(B, O)``.

    Returns actions ``(B, act_dim)`` in [-1, 1], and their Q values ``(B,)`` when
    ``return_values`` (the best Q found, so callers need not evaluate it again). ``stop_point``
    is called before each block (it may raise to cut a long search short).
    """
    if not 1 <= k <= n:
        raise ValueError(f"cem: k={k} must be in [1, n={n}]")
    if iters < 1:
        raise ValueError(f"cem: iters={iters} must be >= 1")
    b = states.shape[0]
    block = block or max(b * n, 1)
    rep = states.repeat_interleave(n, 0)  # (B*n, O): state i for samples i*n .. i*n+n-1
    mu = states.new_zeros(b, 1, act_dim)
    std = states.new_full((b, 1, act_dim), init_std)
    best_q = states.new_full((b,), -torch.inf)
    best_a = states.new_zeros(b, act_dim)
    rows = torch.arange(b, device=states.device)
    for it in range(iters):
        u = mu + std * torch.randn(b, n, act_dim, generator=generator).to(states.device)  # drawn in host memory
        a = torch.tanh(u)
        flat = a.reshape(b * n, act_dim)
        q = torch.cat([q_block(q_fn, rep, flat, i, block, stop_point) for i in range(0, b * n, block)]).reshape(b, n)
        top_q, top_i = q.topk(k, dim=1)  # sorted: column 0 is this iteration's argmax
        better = top_q[:, 0] > best_q
        best_q = torch.where(better, top_q[:, 0], best_q)
        best_a = torch.where(better[:, None], a[rows, top_i[:, 0]], best_a)
        if it + 1 < iters:  # the last refit would be unused
            elites = u.gather(1, top_i[..., None].expand(b, k, act_dim))
            mu = elites.mean(1, keepdim=True)
            std = elites.std(1, unbiased=False, keepdim=True).clamp_min(min_std)
    return (best_a, best_q) if return_values else best_a
