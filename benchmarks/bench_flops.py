"""Matmul FLOPs per env step of each algorithm, and this core's measured matmul rate.

A lower bound on the time of an env step: the dense layers' multiply-adds only (no
activations, losses, optimiser steps, env physics or Python), at the rate this core
reaches on a 100x400x300 float32 matmul (TD3's hidden layer on a minibatch of 100); CGP's
bfloat16 searches at the rate of a 1024x400x300 bfloat16 matmul (one CEM block).

Counting, per linear layer of ``i`` inputs and ``o`` outputs on ``B`` rows: forward
``2 B i o``; backward ``2 B i o`` for the weight gradient plus ``2 B i o`` for the input
gradient. A *trained* net skips its first layer's input gradient (its input is data);
a net a loss only passes *through* (TD3's and SAC's actor losses through the critic,
whose weights get no gradient: ``OffPolicyAgent.optimize`` differentiates w.r.t. the
actor only) costs forward plus input gradients. Biases and elementwise work are ignored.
Walker TD3: ~298 MFLOP per gradient step (the issue's ~294 counts slightly differently).
"""

from __future__ import annotations

import torch

from bench_timing import Clock

Layers = list[tuple[int, int]]


def layers(in_dim: int, hidden, out_dim: int) -> Layers:
    sizes = [in_dim, *hidden, out_dim]
    return list(zip(sizes[:-1], sizes[1:]))


def forward(net: Layers, rows: float) -> float:
    return sum(2.0 * rows * i * o for i, o in net)


def trained(net: Layers, rows: float) -> float:
    """Forward, weight gradients of every layer, input gradients of all but the first."""
    return 3.0 * forward(net, rows) - forward(net[:1], rows)


def through(net: Layers, rows: float) -> float:
    """Forward and input gradients only (the weights take no gradient)."""
    return 2.0 * forward(net, rows)


def td3(obs: int, act: int, cfg) -> float:
    """One gradient step: target (actor' + twin critic'), twin critic fit, delayed actor."""
    actor, critic, b = layers(obs, cfg.hidden, act), layers(obs + act, cfg.hidden, 1), cfg.batch_size
    target = forward(actor, b) + 2 * forward(critic, b)
    actor_step = trained(actor, b) + through(critic, b)  # Q_1 only
    return target + 2 * trained(critic, b) + actor_step / cfg.policy_delay


def sac(obs: int, act: int, cfg) -> float:
    """One gradient step: target (actor + twin critic'), twin critic fit, actor through both twins."""
    actor, critic, b = layers(obs, cfg.hidden, 2 * act), layers(obs + act, cfg.hidden, 1), cfg.batch_size
    target = forward(actor, b) + 2 * forward(critic, b)
    return target + 2 * trained(critic, b) + trained(actor, b) + 2 * through(critic, b)


def cgp_search(obs: int, act: int, cfg) -> float:
    """CGP's training searches per gradient step (TD target over twins, policy target over Q_1)."""
    critic, searched = layers(obs + act, cfg.hidden, 1), cfg.cem_iters * cfg.cem_samples * cfg.batch_size
    return 2 * forward(critic, searched) + forward(critic, searched) / cfg.policy_delay


def cgp(obs: int, act: int, cfg) -> float:
    actor, critic, b = layers(obs, cfg.hidden, act), layers(obs + act, cfg.hidden, 1), cfg.batch_size
    return cgp_search(obs, act, cfg) + 2 * trained(critic, b) + trained(actor, b) / cfg.policy_delay


def cgp_parts(obs: int, act_dim: int, cfg) -> dict[str, float]:
    """CGP's matmul FLOPs per env step, by part: the exploration search (one state, over
    ``Q_1``), and per gradient step (``gradient_steps / update_every`` of them) the TD
    target's search (over both target twins), the policy target's search (over ``Q_1``,
    every ``policy_delay``-th step), the twin critic fit and the policy's regression.
    Their sum is ``per_env_step("cgp", ...)``."""
    actor, critic, b = layers(obs, cfg.hidden, act_dim), layers(obs + act_dim, cfg.hidden, 1), cfg.batch_size
    searched, per_update = cfg.cem_iters * cfg.cem_samples * b, cfg.gradient_steps / cfg.update_every
    return {
        "exploration search": act("cgp", obs, act_dim, cfg),
        "TD-target search": per_update * 2 * forward(critic, searched),
        "policy-target search": per_update * forward(critic, searched) / cfg.policy_delay,
        "critic fit": per_update * 2 * trained(critic, b),
        "policy fit": per_update * trained(actor, b) / cfg.policy_delay,
    }


def batch(obs: int, act: int, cfg) -> float:
    """``OnPolicyAgent.batch``: values of obs and next_obs, the acting policy's log-probs."""
    policy, value, n = layers(obs, cfg.hidden, act), layers(obs, cfg.hidden, 1), cfg.batch_size
    return 2 * forward(value, n) + forward(policy, n)


def ppo_batch(obs: int, act: int, cfg) -> float:
    """One update on ``batch_size`` rows: the batch, old policy, epochs, final KL and log-probs."""
    policy, value, n = layers(obs, cfg.hidden, act), layers(obs, cfg.hidden, 1), cfg.batch_size
    return (
        batch(obs, act, cfg)
        + forward(policy, n)
        + cfg.epochs * (trained(policy, n) + trained(value, n))
        + 2 * forward(policy, n)
    )


def trpo_batch(obs: int, act: int, cfg) -> float:
    """One update (approximate): surrogate and KL gradients, CG Fisher-vector products
    (a double backward ~ two backward passes), one line-search forward, the value fit."""
    policy, value, n = layers(obs, cfg.hidden, act), layers(obs, cfg.hidden, 1), cfg.batch_size
    backward = trained(policy, n) - forward(policy, n)
    policy_cost = 3 * forward(policy, n) + 2 * backward + (cfg.cg_iters + 1) * 2 * backward
    return batch(obs, act, cfg) + policy_cost + cfg.value_epochs * trained(value, n)


def act(algo: str, obs: int, act_dim: int, cfg) -> float:
    """One env step's action: a policy forward, or CGP's CEM search over Q_1."""
    if algo == "cgp":
        return cfg.cem_iters * forward(layers(obs + act_dim, cfg.hidden, 1), cfg.cem_samples)
    out = 2 * act_dim if algo == "sac" else act_dim
    return forward(layers(obs, cfg.hidden, out), 1)


GRADIENT_STEP = {"td3": td3, "sac": sac, "cgp": cgp}
BATCH = {"ppo": ppo_batch, "trpo": trpo_batch}


def per_env_step(algo: str, obs: int, act_dim: int, cfg) -> float:
    """Matmul FLOPs per env step once updates run (acting plus the amortised update)."""
    if algo in GRADIENT_STEP:
        update = GRADIENT_STEP[algo](obs, act_dim, cfg) * cfg.gradient_steps / cfg.update_every
    else:
        update = BATCH[algo](obs, act_dim, cfg) / cfg.batch_size
    return act(algo, obs, act_dim, cfg) + update


def low_precision_per_env_step(algo: str, obs: int, act_dim: int, cfg) -> float:
    """The part of ``per_env_step`` computed in bfloat16: CGP's training searches."""
    if algo != "cgp" or getattr(cfg, "cem_precision", "float32") != "bfloat16":
        return 0.0
    return cgp_search(obs, act_dim, cfg) * cfg.gradient_steps / cfg.update_every


def matmul_gflops(
    repeats: int, m: int = 100, k: int = 400, n: int = 300, dtype: torch.dtype = torch.float32
) -> dict[str, float]:
    """This core's rate on an ``(m, k) @ (k, n)`` matmul in ``dtype``, one torch thread."""
    a, b, out = (torch.randn(*shape).to(dtype) for shape in ((m, k), (k, n), (m, n)))
    for _ in range(10):
        torch.mm(a, b, out=out)
    clock = Clock()
    with clock.span("total"):
        for _ in range(repeats):
            torch.mm(a, b, out=out)
    return {"gflops": 2.0 * m * k * n * repeats / clock.seconds["total"] / 1e9, "total_s": clock.seconds["total"]}
