"""TD3's and CGP's update speed on a GPU against the CPU, side by side in one process.

    python benchmarks/device_speed.py                      # td3 and cgp, walker_run, cuda vs cpu
    python benchmarks/device_speed.py --algos cgp --rounds 5 --updates 3

Builds each algorithm's run (its appendix defaults, ``env``) twice from the same seed, once on the
cpu (``threads`` torch threads, as a run has) and once on ``--device``, fills both replay buffers
with the same synthetic transitions (random observations, actions and rewards: the arithmetic of
an update does not depend on what it learns from), then times, alternated round by round:

* ``update round``: one ``agent.update`` (``algo.gradient_steps`` gradient steps, the loop's call
  every ``algo.update_every`` env steps), its metrics read back as the loop does;
* ``act``: one exploring action of one env (CGP's is a CEM search over one state);
* ``CEM search, 100 states`` (CGP): one search of the TD target's over a minibatch.

Prints the GPU's name and the CPU's model, the median milliseconds of each side and the ratio
cpu / device (above 1: the device is faster). ``--small`` shrinks the networks (a test of this
script, not a measurement).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
import torch

from ablate_rl.build import build
from ablate_rl.config.versions import cpu_info
from ablate_rl.launch.study import compose_run

SMALL = ["algo.hidden=[16,16]", "algo.batch_size=8"]
SMALL_SEARCH = ["algo.cem_samples=8", "algo.cem_elites=2"]


def synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def timed(fn, device: torch.device) -> float:
    """Milliseconds of one ``fn()``, the device's queued work included."""
    synchronize(device)
    start = time.perf_counter()
    fn()
    synchronize(device)
    return 1000 * (time.perf_counter() - start)


def filled(algo: str, env: str, device: torch.device, small: bool):
    """The run's agent on ``device``, its buffer holding ``learning_starts`` synthetic transitions."""
    shrink = [*SMALL, *(SMALL_SEARCH if algo == "cgp" else [])] if small else []
    run = compose_run([f"algo={algo}", f"env={env}", *shrink])
    built = build(run, device)
    agent, rng = built.agent, np.random.default_rng(0)
    n = max(run.algo.learning_starts, run.algo.batch_size)
    obs = rng.standard_normal((n + 1, built.envs.obs_dim)).astype(np.float32)
    actions = rng.uniform(-1, 1, (n, built.envs.act_dim)).astype(np.float32)
    rewards = rng.uniform(0, 1, n).astype(np.float32)
    for i in range(n):
        agent.observe(obs[i : i + 1], actions[i : i + 1], rewards[i : i + 1], obs[i + 1 : i + 2], [False], [False])
    return agent, torch.from_numpy(obs[:100])


def cases(algo: str, agent, states: torch.Tensor) -> dict:
    """What is timed: name -> a call."""
    out = {
        "update round": lambda: agent.update(agent.env_steps),
        "act": lambda: agent.act(states[:1].numpy(), explore=True),
    }
    if algo == "cgp":
        x = agent.on_device(states)
        out["CEM search, 100 states"] = lambda: agent.search(agent.target_q(), x, return_values=True)
    return out


def measure(algo: str, env: str, device: torch.device, rounds: int, updates: int, small: bool) -> dict:
    """name -> {side: median ms}, the two sides alternated round by round."""
    sides = {"cpu": torch.device("cpu"), "device": device}
    agents = {side: filled(algo, env, d, small) for side, d in sides.items()}
    calls = {side: cases(algo, *agents[side]) for side in sides}
    for side in sides:  # warm-up: the first call allocates, compiles kernels, creates Adam's state
        for fn in calls[side].values():
            fn()
    times: dict = {name: {side: [] for side in sides} for name in calls["cpu"]}
    for _ in range(rounds):
        for side, d in sides.items():
            for name, fn in calls[side].items():
                times[name][side] += [timed(fn, d) for _ in range(updates)]
    return {name: {side: statistics.median(v) for side, v in per.items()} for name, per in times.items()}


def describe(device: torch.device, threads: int) -> str:
    gpu = torch.cuda.get_device_name(device) if device.type == "cuda" else f"none ({device} on both sides)"
    return f"GPU: {gpu}; CPU: {cpu_info()['model']} ({threads} torch thread(s)); torch {torch.__version__}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="cuda", help="the side timed against the cpu (default cuda)")
    p.add_argument("--algos", nargs="+", default=["td3", "cgp"], choices=["td3", "sac", "cgp"])
    p.add_argument("--env", default="walker_run")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--updates", type=int, default=5, help="timed calls per side and round")
    p.add_argument("--threads", type=int, default=1, help="the cpu side's torch threads (a run's default: 1)")
    p.add_argument("--small", action="store_true", help="tiny networks: a test of this script")
    args = p.parse_args(argv)
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        print(f"error: --device {args.device}: torch {torch.__version__} sees no CUDA device here", file=sys.stderr)
        return 2
    torch.set_num_threads(args.threads)
    print(describe(device, args.threads))
    print("| algo | what | cpu ms | device ms | cpu / device |")
    print("|---|---|---:|---:|---:|")
    for algo in args.algos:
        for name, ms in measure(algo, args.env, device, args.rounds, args.updates, args.small).items():
            print(f"| {algo} | {name} | {ms['cpu']:.2f} | {ms['device']:.2f} | {ms['cpu'] / ms['device']:.2f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
