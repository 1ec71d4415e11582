"""``DMCEnv.step`` with ``envs.fast_tasks`` and without it, alternated round by round in one process.

    python benchmarks/env_kernels.py                 # the study's six tasks, 5 rounds of 4000 steps
    python benchmarks/env_kernels.py --rounds 3 --steps 2000

Each round times both sides on the same random actions, a fresh env each, episodes reset as a
run resets them; printed: the median µs per step of each side and their ratio. Run it on an
otherwise idle machine (docs/performance_method.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ablate_rl.envs import fast_tasks
from ablate_rl.envs.dmc import TASKS, DMCEnv


def us_per_step(domain: str, task: str, fast: bool, steps: int) -> float:
    domains = set(fast_tasks.DOMAINS)
    if not fast:
        fast_tasks.DOMAINS.clear()
    try:
        env = DMCEnv(domain, task, seed=0)
    finally:
        fast_tasks.DOMAINS.update(domains)
    assert env.fast is fast
    env.reset()
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (steps, env.act_dim))
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated = env.step(a)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / steps * 1e6


def main(argv: list[str] | None = None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--steps", type=int, default=4000)
    args = p.parse_args(argv)
    rows = []
    print("| task | dm_control µs/step | fast_tasks µs/step | speed-up |\n|---|---:|---:|---:|")
    for domain, task in TASKS.values():
        times = np.array(
            [[us_per_step(domain, task, fast, args.steps) for fast in (False, True)] for _ in range(args.rounds)]
        )
        slow, fast = np.median(times, axis=0)
        rows.append({"task": f"{domain}_{task}", "slow_us": slow, "fast_us": fast})
        print(f"| {domain}_{task} | {slow:.1f} | {fast:.1f} | {slow / fast:.2f}x |", flush=True)
    print(f"(median of {args.rounds} alternated rounds of {args.steps} steps each)")
    return rows


if __name__ == "__main__":
    main()
