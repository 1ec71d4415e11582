"""Speed benchmark: this project against raw dm_control and Stable-Baselines3 (docs/performance.md).

One process, one torch thread, one run: every selected variant is measured once per round,
round-robin (order rotated each round), for ``--rounds`` rounds; the tables give medians,
ratios and the speed targets (``bench_report.TARGETS``) as pass/miss. Sections (``--only``):

* ``env``    raw ``dm_control`` steps/s with random actions (all six tasks), and through this
             project's ``VecEnv`` and through SB3's gymnasium wrapper (``--tasks``);
* ``algos``  PPO, TRPO, TD3, SAC, CGP with the appendix defaults, driven like ``loop.py`` does
             (act, step, observe, update), split into rollout and update time; off-policy
             algorithms are timed after ``learning_starts`` (and a short warm-up), so updates
             are included;
* ``sb3``    SB3's PPO, TD3 and SAC with the same hyper-parameters (``sb3_dmc.py``), timed
             over a ``learn`` call that continues an untimed one that passed ``learning_starts``;
* ``flops``  this core's matmul GFLOP/s, for each algorithm's physical floor (``bench_flops.py``);
* ``study``  runs/min of a small PPO multirun with 1 and 2 local workers (``bench_jobs.py``);
* ``jobs``   per-run peak RSS and start-up time of real CLI runs, and peak RSS with the replay
             buffer filled.

    python benchmarks/bench_speed.py                      # the real run (a quiet machine; docs/performance_method.md)
    python benchmarks/bench_speed.py --quick              # smoke: tiny sizes, one round
    python benchmarks/bench_speed.py --only algos sb3 flops --tasks walker_run --rounds 5

How each number is measured and why: docs/performance_method.md.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):  # before numpy/torch load
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MUJOCO_GL", "disable")  # no renderer: dm_control skips probing for a display

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import asdict, dataclass, field, replace  # noqa: E402
from functools import partial  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

import bench_flops  # noqa: E402
import bench_jobs  # noqa: E402
import bench_report  # noqa: E402
from ablate_rl.algos import registry  # noqa: E402
from ablate_rl.envs import TASKS  # noqa: E402
from bench_timing import Clock, Variant, machine, medians, round_robin  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = ("env", "algos", "sb3", "flops", "study", "jobs")
ALGOS = tuple(registry.names())
OFF_POLICY = tuple(registry.names("off-policy"))
ALL_TASKS = tuple(TASKS)


@dataclass(frozen=True)
class Sizes:
    """How much each measurement does; ``QUICK`` shrinks everything for a smoke run."""

    rounds: int = 3
    env_steps: int = 10_000  # random-action steps per env measurement
    batches: int = 2  # on-policy: whole batches timed
    offpolicy_steps: dict = field(default_factory=lambda: {"td3": 1000, "sac": 1000, "cgp": 50})
    offpolicy_warmup: dict = field(default_factory=lambda: {"td3": 100, "sac": 100, "cgp": 5})
    matmul_repeats: int = 2000
    study_runs: int = 4
    study_steps: int = 20_000
    study_task: str = "cartpole_swingup"
    study_overrides: tuple = ()
    job_task: str = "walker_run"
    job_extra_steps: dict = field(default_factory=lambda: {"td3": 100, "sac": 100, "cgp": 10})
    job_fill: int = 1_000_000  # replay transitions written in the fill child
    job_overrides: tuple = ()  # the runs keep eval.episodes=10: 10 eval envs are resident
    overrides: dict = field(default_factory=dict)  # algo -> config overrides (QUICK only)

    def algo_overrides(self, algo: str) -> list[str]:
        return list(self.overrides.get(algo, ()))

    @staticmethod
    def of(table: dict, algo: str) -> int:
        """``algo``'s entry of a per-algorithm table; an algorithm not in it gets the smallest."""
        return table.get(algo, min(table.values()))


FULL = Sizes()
QUICK = Sizes(
    rounds=1,
    env_steps=300,
    batches=1,
    offpolicy_steps={"td3": 20, "sac": 20, "cgp": 5},
    offpolicy_warmup={"td3": 5, "sac": 5, "cgp": 1},
    matmul_repeats=50,
    study_runs=2,
    study_steps=1024,
    study_overrides=("eval.episodes=1", "eval.every=1024"),
    job_extra_steps={"td3": 10, "sac": 10, "cgp": 2},
    job_fill=10_000,
    job_overrides=("eval.episodes=1",),
    overrides={
        "ppo": ("algo.batch_size=512",),
        "trpo": ("algo.batch_size=1000",),
        **{a: ("algo.learning_starts=100",) for a in OFF_POLICY},
    },
)


# -- configs ------------------------------------------------------------------------------


def compose(algo: str, task: str, sizes: Sizes):
    from ablate_rl.launch.study import compose_run

    return compose_run([f"algo={algo}", f"env={task}", *sizes.algo_overrides(algo)])


def round_up(n: int, multiple: int) -> int:
    return -(-n // multiple) * multiple


def warmup_steps(run, sizes: Sizes) -> int:
    """Untimed env steps first: off-policy, up to the first update and a few update rounds past it."""
    a = run.algo
    if a.name not in OFF_POLICY:
        return 0
    return round_up(max(a.learning_starts, a.warmup_steps) + sizes.of(sizes.offpolicy_warmup, a.name), a.update_every)


def timed_steps(run, sizes: Sizes) -> int:
    """Env steps timed: whole on-policy batches, or whole off-policy update rounds."""
    a = run.algo
    if a.name in OFF_POLICY:
        return round_up(sizes.of(sizes.offpolicy_steps, a.name), a.update_every)
    return sizes.batches * a.batch_size


def job_steps(run, sizes: Sizes) -> int:
    """A real run's budget for the jobs section: one batch, or a few update rounds past learning_starts."""
    a = run.algo
    if a.name in OFF_POLICY:
        return round_up(a.learning_starts + sizes.of(sizes.job_extra_steps, a.name), a.update_every)
    return a.batch_size


# -- env section --------------------------------------------------------------------------


def random_actions(low, high, steps: int, shape) -> np.ndarray:
    return np.random.default_rng(0).uniform(low, high, size=(steps, *shape)).astype(np.float32)


def timed_loop(step: Callable[[np.ndarray], object], actions: np.ndarray) -> dict[str, float]:
    clock = Clock()
    with clock.span("total"):
        for a in actions:
            step(a)
    return {"steps": len(actions), "total_s": clock.seconds["total"]}


def raw_env(task: str, steps: int) -> dict[str, float]:
    """``dm_control`` itself: ``suite.load`` defaults (dict observations), reset at the time limit."""
    from dm_control import suite

    torch.set_flush_denormal(False)  # as shipped (``ours`` turns flushing on: variants share a process)

    from ablate_rl.envs import TASKS

    env = suite.load(*TASKS[task], task_kwargs={"random": 0})
    spec = env.action_spec()
    env.reset()

    def step(a):
        if env.step(a).last():
            env.reset()

    return timed_loop(step, random_actions(spec.minimum, spec.maximum, steps, spec.shape))


def vec_env(task: str, steps: int) -> dict[str, float]:
    """This project's ``VecEnv`` of one env (flat float32 obs, clipping, auto-reset, returns)."""
    from ablate_rl.envs import make_vec_env

    torch.set_flush_denormal(True)  # as in a run (``build``)

    envs = make_vec_env(task, 1, 0, 0)
    envs.reset()
    return timed_loop(envs.step, random_actions(-1, 1, steps, (1, envs.act_dim)))


def gym_env(task: str, steps: int) -> dict[str, float]:
    """``sb3_dmc.DMCGym``, reset by the caller as SB3's ``DummyVecEnv`` does."""
    from sb3_dmc import DMCGym

    torch.set_flush_denormal(False)

    env = DMCGym(task)
    env.reset(seed=0)

    def step(a):
        if any(env.step(a)[2:4]):
            env.reset()

    space = env.action_space
    return timed_loop(step, random_actions(space.low, space.high, steps, space.shape))


# -- algos and sb3 sections ---------------------------------------------------------------


class Driver:
    """The loop's act/step/observe/update cycle (``loop.Run._steps`` without its bookkeeping:
    evaluation, logging, finiteness checks, checkpoints)."""

    def __init__(self, agent, envs):
        self.agent, self.envs = agent, envs
        self.obs, self.step = envs.reset(), 0

    def run(self, steps: int, clock: Clock) -> None:
        agent, envs, end = self.agent, self.envs, self.step + steps
        clock.switch("rollout")
        while self.step < end:
            actions = agent.act(self.obs, explore=True)
            next_obs = envs.step(actions)
            agent.observe(
                self.obs, actions, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated
            )
            self.obs = next_obs
            self.step += envs.num_envs
            if agent.ready():
                clock.switch("update")
                agent.update(self.step)
                clock.switch("rollout")
        clock.stop()


def phases(steps: int, clock: Clock) -> dict[str, float]:
    s = clock.seconds
    return {"steps": steps, "total_s": s["total"], "rollout_s": s["rollout"], "update_s": s["update"]}


def ours(algo: str, task: str, sizes: Sizes) -> dict[str, float]:
    from ablate_rl.build import build

    run = compose(algo, task, sizes)
    built = build(run)
    driver = Driver(built.agent, built.envs)
    driver.run(warmup_steps(run, sizes), Clock())
    clock, steps = Clock(), timed_steps(run, sizes)
    with clock.span("total"):
        driver.run(steps, clock)
    return phases(steps, clock)


def sb3(algo: str, task: str, sizes: Sizes, n_envs: int = 1) -> dict[str, float]:
    from sb3_dmc import PhaseCallback, make_model

    torch.set_flush_denormal(False)  # SB3 as shipped
    run = compose(algo, task, sizes)
    model = make_model(run, n_envs)
    warm = warmup_steps(run, sizes)
    if warm:
        model.learn(total_timesteps=warm)
    clock, steps = Clock(), timed_steps(run, sizes)
    with clock.span("total"):
        model.learn(total_timesteps=steps, reset_num_timesteps=False, callback=PhaseCallback(clock))
    if torch.get_num_threads() != 1:
        raise RuntimeError(f"SB3 changed torch's thread count to {torch.get_num_threads()}")
    return phases(steps, clock)


# -- assembling the variants --------------------------------------------------------------


def env_variants(tasks, sizes: Sizes, with_gym: bool) -> list[Variant]:
    out = [(f"env/raw/{t}", partial(raw_env, t, sizes.env_steps)) for t in ALL_TASKS]
    for t in tasks:
        out.append((f"env/vecenv/{t}", partial(vec_env, t, sizes.env_steps)))
        if with_gym:
            out.append((f"env/gym/{t}", partial(gym_env, t, sizes.env_steps)))
    return out


def job_variants(algos, sizes: Sizes) -> list[Variant]:
    out = []
    for algo in algos:
        run = compose(algo, sizes.job_task, sizes)
        extra = sizes.algo_overrides(algo) + list(sizes.job_overrides)
        out.append((f"jobs/run/{algo}", partial(bench_jobs.job, algo, sizes.job_task, job_steps(run, sizes), extra)))
        if algo in OFF_POLICY:
            out.append((f"jobs/filled/{algo}", partial(bench_jobs.filled, algo, sizes.job_task, sizes.job_fill, extra)))
    return out


def variants(only, tasks, algos, sizes: Sizes, sb3_ppo_envs: int) -> list[Variant]:
    out: list[Variant] = []
    if "env" in only:
        out += env_variants(tasks, sizes, with_gym="sb3" in only)
    if "algos" in only:
        out += [(f"algos/{a}/{t}", partial(ours, a, t, sizes)) for t in tasks for a in algos]
    if "sb3" in only:
        out += [
            (f"sb3/{a}/{t}", partial(sb3, a, t, sizes, sb3_ppo_envs if a == "ppo" else 1))
            for t in tasks
            for a in algos
            if a in ("ppo", "td3", "sac")
        ]
    if "flops" in only:
        out.append(("flops/matmul", partial(bench_flops.matmul_gflops, sizes.matmul_repeats)))
        out.append(
            (
                "flops/matmul_bf16",
                partial(bench_flops.matmul_gflops, max(1, sizes.matmul_repeats // 10), 1024, 400, 300, torch.bfloat16),
            )
        )
    if "study" in only:
        study = partial(
            bench_jobs.study,
            runs=sizes.study_runs,
            steps=sizes.study_steps,
            task=sizes.study_task,
            overrides=list(sizes.study_overrides) + sizes.algo_overrides("ppo"),
        )
        out += [(f"study/{w}", partial(study, w)) for w in (1, 2)]
    if "jobs" in only:
        out += job_variants(algos, sizes)
    return out


# -- main ---------------------------------------------------------------------------------


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="tiny sizes and one round: a smoke run, not results")
    p.add_argument("--rounds", type=int, help="rounds of the round-robin (default 3; --quick: 1)")
    p.add_argument("--study-steps", type=int, help="env steps of each run of the study section (default 20000)")
    p.add_argument(
        "--only",
        nargs="+",
        choices=SECTIONS,
        default=list(SECTIONS),
        metavar="SECTION",
        help=f"sections to run, of: {' '.join(SECTIONS)}",
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        choices=ALL_TASKS,
        default=["cartpole_swingup", "walker_run"],
        metavar="TASK",
        help="tasks of the algos/sb3 sections (raw dm_control: all six)",
    )
    p.add_argument(
        "--algos",
        nargs="+",
        choices=ALGOS,
        default=list(ALGOS),
        metavar="ALGO",
        help=f"of: {' '.join(ALGOS)} (SB3 has ppo, td3, sac)",
    )
    p.add_argument(
        "--sb3-ppo-envs",
        type=int,
        default=1,
        metavar="N",
        help="envs of SB3's PPO (n_steps = batch / N; default 1: n_steps 2048); ours: algo.num_envs=4",
    )
    p.add_argument(
        "--set",
        nargs="+",
        default=[],
        metavar="ALGO:KEY=VALUE",
        help="extra config overrides of one algorithm, ours and SB3's alike (e.g. ppo:algo.num_envs=8)",
    )
    p.add_argument(
        "--json",
        type=Path,
        default=ROOT / "benchmarks/results/speed.json",
        metavar="PATH",
        help="every round's numbers, medians, targets, machine (default: %(default)s)",
    )
    p.add_argument(
        "--markdown",
        type=Path,
        default=ROOT / "benchmarks/results/speed.md",
        metavar="PATH",
        help="the tables for docs/performance.md (default: %(default)s)",
    )
    return p.parse_args(argv)


def main(argv=None) -> None:
    args = parse_args(argv)
    torch.set_num_threads(1)
    sizes = QUICK if args.quick else FULL
    if args.rounds:
        sizes = replace(sizes, rounds=args.rounds)
    if args.study_steps:
        sizes = replace(sizes, study_steps=args.study_steps)
    if args.set:
        extra = {a: list(o) for a, o in sizes.overrides.items()}
        for item in args.set:
            algo, sep, override = item.partition(":")
            if algo not in ALGOS or not sep or "=" not in override:
                sys.exit(f"--set {item!r}: expected ALGO:KEY=VALUE with ALGO one of {', '.join(ALGOS)}")
            extra.setdefault(algo, []).append(override)
        sizes = replace(sizes, overrides={a: tuple(o) for a, o in extra.items()})
    measured = variants(args.only, args.tasks, args.algos, sizes, args.sb3_ppo_envs)
    info = {"machine": machine(), "quick": args.quick, "sizes": asdict(sizes), "argv": vars(args)}
    print(
        f"{len(measured)} variants x {sizes.rounds} rounds; {info['machine']['cpu']}, "
        f"torch {torch.__version__}, {torch.get_num_threads()} thread",
        flush=True,
    )
    results = round_robin(
        measured,
        sizes.rounds,
        lambda r, name, m: print(f"round {r + 1}/{sizes.rounds} {bench_report.line(name, m)}", flush=True),
    )
    med = medians(results)
    report = bench_report.Report(
        med,
        info,
        {t: bench_report.env_dims(t) for t in args.tasks},
        {(a, t): compose(a, t, sizes).algo for a in args.algos for t in args.tasks},
    )
    text = report.markdown()
    print("\n" + text)
    for path in (args.json, args.markdown):
        path.parent.mkdir(parents=True, exist_ok=True)
    args.markdown.write_text(text)
    args.json.write_text(
        json.dumps(
            {**info, "rounds": results, "median": report.derived(), "targets": report.targets()}, indent=2, default=str
        )
        + "\n"
    )
    print(f"wrote {args.json} and {args.markdown}")


if __name__ == "__main__":
    main()
