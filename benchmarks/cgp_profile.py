"""Where CGP's time goes: the shares of its phases and ops over update rounds in a trained-shape state.

    python benchmarks/cgp_profile.py                 # walker_run, one update round (5 env steps)
    python benchmarks/cgp_profile.py --rounds 2 --by-shape --set algo.cem_iters=3

Builds the default CGP agent (plus ``--set`` overrides), fills the replay buffer to
``learning_starts`` with its own exploration, runs one untimed update round, then
``--rounds`` rounds (``update_every`` env steps of act, step, observe, then an update)
under ``torch.profiler``. Printed: each phase's share of the wall time (the exploration
search, the TD target's and the policy target's searches, the rest of the gradient step),
each op's share of the ops' self time, and the matmul FLOPs per env step by part
(``bench_flops.cgp_parts``). Shares, not timings: they stay meaningful on a loaded machine.

Also printed: floor / measured, the matmul floor (those FLOPs at the rate of
``bench_flops.matmul_gflops``' 100x400x300 float32 matmul) over the time of as many
unprofiled env steps just before, both in this process's CPU seconds
(``time.process_time``, blind to time spent preempted), the rate measured right before
and after those steps. A ratio of two measurements seconds apart moves less with the load
than either; quiet-machine timings are ``ab_speed.py``'s and ``bench_speed.py``'s.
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
from ablate_rl.launch.study import compose_run  # noqa: E402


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


def measure(task: str = "walker_run", rounds: int = 1, overrides: list[str] = (), by_shape: bool = False) -> dict:
    """Phase shares of the wall time, op shares of the ops' time (descending), FLOPs and floor / measured."""
    torch.set_num_threads(1)
    run, envs, agent, env_step = warm_agent(task, list(overrides))
    steps = rounds * run.algo.update_every
    for _ in range(run.algo.update_every):  # one untimed round: first-call costs out of the profile
        env_step()
    flops = bench_flops.per_env_step("cgp", envs.obs_dim, envs.act_dim, run.algo)
    rate = cpu_matmul_gflops()
    t0 = time.process_time()
    for _ in range(steps):
        env_step()
    measured = (time.process_time() - t0) / steps
    rate = (rate + cpu_matmul_gflops()) / 2
    label_phases(agent)
    with profile(activities=[ProfilerActivity.CPU], record_shapes=by_shape) as prof:
        t0 = time.perf_counter()
        for _ in range(steps):
            env_step()
        wall_us = 1e6 * (time.perf_counter() - t0)
    events = prof.key_averages(group_by_input_shape=by_shape)
    inclusive = {e.key: e.cpu_time_total for e in events if e.key in PHASES}
    ops = sorted((e for e in events if e.key not in PHASES), key=lambda e: -e.self_cpu_time_total)
    ops_us = sum(e.self_cpu_time_total for e in ops)
    phases = {k: inclusive.get(k, 0.0) / wall_us for k in PHASES[:3]}
    phases["rest of the gradient step"] = inclusive.get(PHASES[3], 0.0) / wall_us - sum(phases[k] for k in PHASES[1:3])
    return {
        "task": task,
        "steps": steps,
        "phases": phases,
        "ops_of_wall": ops_us / wall_us,
        "ops": [
            (e.key + (f" {e.input_shapes}" if by_shape else ""), e.count, e.self_cpu_time_total / ops_us) for e in ops
        ],
        "flops": flops,
        "parts": bench_flops.cgp_parts(envs.obs_dim, envs.act_dim, run.algo),
        "floor_of_measured": flops / (rate * 1e9) / measured,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="walker_run")
    p.add_argument("--rounds", type=int, default=1, help="update rounds profiled (and as many timed before)")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config overrides, e.g. algo.cem_iters=3")
    p.add_argument("--by-shape", action="store_true", help="split each op by its input shapes")
    p.add_argument("--rows", type=int, default=25, help="ops listed")
    args = p.parse_args(argv)
    r = measure(args.task, args.rounds, args.set, args.by_shape)
    print(
        f"{r['task']}, {r['steps']} env steps; share of the wall time per phase: "
        + ", ".join(f"{k} {100 * v:.1f}%" for k, v in r["phases"].items())
    )
    print(
        f"share of the ops' self time per op (the ops are {100 * r['ops_of_wall']:.1f}% of the wall time; "
        "the rest: Python between ops, the simulator, the profiler):"
    )
    for key, count, share in r["ops"][: args.rows]:
        print(f"  {100 * share:5.1f}%  {count:7d} calls  {key}")
    flops = r["flops"]
    print(
        f"matmul FLOPs per env step: {flops / 1e9:.3f} G; "
        + ", ".join(f"{k} {100 * v / flops:.1f}%" for k, v in r["parts"].items())
    )
    print(f"floor / measured (CPU time, this process): {100 * r['floor_of_measured']:.0f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
