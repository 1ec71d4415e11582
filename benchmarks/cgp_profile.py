"""Where CGP's time goes: op-level shares of a few env steps in a trained-shape state.

    python benchmarks/cgp_profile.py                          # walker_run, 6 env steps after the warm start
    python benchmarks/cgp_profile.py --steps 10 --by-shape --set algo.cem_iters=3

Builds the default CGP agent (plus ``--set`` overrides), fills the replay buffer to
``learning_starts`` with its own exploration, then runs ``--steps`` env steps (act, step,
observe, update) under ``torch.profiler`` and prints each op's *share* of the profiled
self time (shares, not timings: they stay meaningful on a loaded machine), and the matmul
FLOPs per env step with the shares of each search (``bench_flops.cgp_parts``).

It also prints floor / measured: the matmul floor (those FLOPs at the rate of a 100x400x300
float32 matmul, ``bench_flops.matmul_gflops``) over the CPU time of ``--steps`` unprofiled
env steps, both in CPU seconds of this process (``time.process_time``, blind to time spent
preempted) and the rate measured just before and after. It is a ratio of two
measurements seconds apart, so load moves it less than either; the quiet-machine numbers
are ``ab_speed.py``'s and ``bench_speed.py``'s.
"""
from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "disable")

import argparse  # noqa: E402
import time  # noqa: E402

import torch  # noqa: E402
from torch.profiler import ProfilerActivity, profile, record_function  # noqa: E402

import bench_flops  # noqa: E402

from ablate_rl.build import build  # noqa: E402
from ablate_rl.study import compose_run  # noqa: E402


def warm_agent(task: str, overrides: list[str]):
    run = compose_run(["algo=cgp", f"env={task}", "steps=1000000", *overrides])
    built = build(run)
    envs, agent = built.envs, built.agent
    obs, step = envs.reset(), 0

    def env_step():
        nonlocal obs, step
        actions = agent.act(obs, explore=True)
        next_obs = envs.step(actions)
        agent.observe(obs, actions, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated)
        obs = next_obs
        step += envs.num_envs
        if agent.ready():
            agent.update(step)

    while not agent.ready():
        env_step()
    return run, envs, agent, env_step


PHASES = ("exploration search", "TD-target search", "policy-target search", "gradient step")


def label_phases(agent) -> None:
    """Wrap ``agent``'s searches and gradient steps in profiler ranges named after ``PHASES``
    (instance attributes only: the class is untouched). The search of an action is the
    exploration search; a gradient step's first search is the TD target's, its second the
    policy target's."""
    search, gradient_step, policy_action = agent.search, agent.gradient_step, agent.policy_action
    searches = iter(())

    def labelled_search(*args, **kwargs):
        with record_function(next(searches)):
            return search(*args, **kwargs)

    def labelled_step(batch):
        nonlocal searches
        searches = iter(PHASES[1:3])
        with record_function(PHASES[3]):
            return gradient_step(batch)

    def labelled_action(x, explore):
        nonlocal searches
        searches = iter(PHASES[:1])
        return policy_action(x, explore)

    agent.search, agent.gradient_step, agent.policy_action = labelled_search, labelled_step, labelled_action


def cpu_matmul_gflops(seconds: float = 1.0, m: int = 100, k: int = 400, n: int = 300) -> float:
    """``bench_flops.matmul_gflops``'s matmul, timed in this process's CPU seconds."""
    a, b, out = torch.randn(m, k), torch.randn(k, n), torch.empty(m, n)
    for _ in range(10):
        torch.mm(a, b, out=out)
    done, t0 = 0, time.process_time()
    while (elapsed := time.process_time() - t0) < seconds:
        for _ in range(20):
            torch.mm(a, b, out=out)
        done += 20
    return 2.0 * m * k * n * done / elapsed / 1e9


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="walker_run")
    p.add_argument("--steps", type=int, default=6, help="profiled env steps (one gradient step each by default)")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config overrides, e.g. algo.cem_iters=3")
    p.add_argument("--by-shape", action="store_true", help="split each op by its input shapes")
    p.add_argument("--rows", type=int, default=25)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    run, envs, agent, env_step = warm_agent(args.task, args.set)
    for _ in range(run.algo.update_every):  # one untimed round: first-call costs out of the profile
        env_step()
    flops = bench_flops.per_env_step("cgp", envs.obs_dim, envs.act_dim, run.algo)
    rate = cpu_matmul_gflops()
    t0 = time.process_time()
    for _ in range(args.steps):
        env_step()
    measured = (time.process_time() - t0) / args.steps
    rate = (rate + cpu_matmul_gflops()) / 2
    floor = flops / (rate * 1e9)
    label_phases(agent)
    with profile(activities=[ProfilerActivity.CPU], record_shapes=args.by_shape) as prof:
        t0 = time.perf_counter()
        for _ in range(args.steps):
            env_step()
        wall_us = 1e6 * (time.perf_counter() - t0)
    events = prof.key_averages(group_by_input_shape=args.by_shape)
    phases = {e.key: e.cpu_time_total for e in events if e.key in PHASES}
    events = [e for e in events if e.key not in PHASES]
    total = sum(e.self_cpu_time_total for e in events)
    rest = phases.get(PHASES[3], 0.0) - sum(phases.get(k, 0.0) for k in PHASES[1:3])
    print("share of the wall time per phase: " + ", ".join(
        f"{k} {100 * phases.get(k, 0.0) / wall_us:.1f}%" for k in PHASES[:3])
        + f", the gradient step's fits and target update {100 * rest / wall_us:.1f}%")
    print(f"{args.task}, {args.steps} env steps; the ops' self time is {100 * total / wall_us:.1f}% of the "
          "wall time (the rest: Python between ops, the simulator, the profiler); share of the ops' time:")
    for e in sorted(events, key=lambda e: -e.self_cpu_time_total)[:args.rows]:
        shape = f" {e.input_shapes}" if args.by_shape else ""
        print(f"  {100 * e.self_cpu_time_total / total:5.1f}%  {e.count:7d} calls  {e.key}{shape}")
    parts = bench_flops.cgp_parts(envs.obs_dim, envs.act_dim, run.algo)
    print(f"matmul FLOPs per env step: {flops / 1e9:.3f} G; "
          + ", ".join(f"{k} {100 * v / flops:.1f}%" for k, v in parts.items()))
    print(f"floor / measured (CPU time, this process): {100 * floor / measured:.0f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
