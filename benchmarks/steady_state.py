"""Off-policy update speed *in a trained state*: denormals flushed or not, and against SB3.

    python benchmarks/steady_state.py --algos td3 sac --train-steps 30000 --rounds 3 [--sb3]

``make bench`` times updates in the first ~2k env steps of a run. Later, Adam's moments of
dead ReLU units decay into denormal floats (below 1.2e-38), which x86 cores compute with a
microcode assist of ~100 cycles each, and a run's update slows down by up to ~2x. This
benchmark trains each algorithm for ``--train-steps`` env steps in IEEE mode (no flushing,
what every torch program does by default), saves that state, and then times ``--updates``
update rounds from it in fresh processes, alternated round by round:

* ``ours ieee``: the saved state, denormals kept (this project before it flushed them);
* ``ours ftz``:  the same state with ``torch.set_flush_denormal(True)``, as ``build`` sets;
* ``sb3`` (``--sb3``): Stable-Baselines3 trained for the same env steps with the same
  hyper-parameters (its own state, IEEE mode as shipped), timing ``model.train``;
* ``sb3 ftz`` (``--sb3``): the same SB3 state with denormals flushed: how much of the
  difference is the flag alone (SB3 users can set it too);
* ``ours bf16`` (``--bf16``): the same state, flushed, updated at ``algo.precision=bfloat16``
  (the cost issue's target: >= 2.5x ``ours ftz``; needs a CPU with native bfloat16).

Printed: the denormal share of each Adam state, the median ms per gradient step of each side,
and the ratios. The training jobs run two at a time (they are not timed); the timed
processes run one at a time. Needs the ``bench`` extra for ``--sb3``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

COMMON = """
import json, sys, time, torch
torch.set_num_threads(1)
from ablate_rl.launch.study import compose_run
algo, task, path, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
run = compose_run([f"algo={algo}", f"env={task}"])
TINY = 1.17549435e-38

def denormal_share(optimizers):
    tiny = total = 0
    for opt in optimizers:
        for state in opt.state.values():
            for k in ("exp_avg", "exp_avg_sq"):
                v = state[k].abs()
                tiny += int(((v > 0) & (v < TINY)).sum()); total += v.numel()
    return tiny / max(total, 1)
"""

TRAIN_OURS = (
    COMMON
    + """
from ablate_rl.build import build
from bench_speed import Driver
from bench_timing import Clock
built = build(run)
torch.set_flush_denormal(False)  # train as an unflushed run would
Driver(built.agent, built.envs).run(n, Clock())
torch.save(built.agent.checkpoint_state(), path)
print(json.dumps({"denormal_share": denormal_share(built.agent.optimizers().values())}))
"""
)

TIME_OURS = (
    COMMON
    + """
from ablate_rl.build import build
if sys.argv[5] == "bf16":  # the float32 state, updated with bfloat16 hidden layers
    run = compose_run([f"algo={algo}", f"env={task}", "algo.precision=bfloat16"])
built = build(run)
agent = built.agent
agent.load_checkpoint_state(torch.load(path, weights_only=False))
torch.set_flush_denormal(sys.argv[5] != "ieee")
step = int(agent.env_steps)
agent.update(step)  # warm-up: allocations, first-call paths
t = time.perf_counter()
for _ in range(n):
    agent.update(step)
dt = time.perf_counter() - t
print(json.dumps({"ms_per_gradient_step": dt / (n * run.algo.gradient_steps) * 1e3}))
"""
)

TRAIN_SB3 = (
    COMMON
    + """
from sb3_dmc import make_model
model = make_model(run)
model.learn(total_timesteps=n)
model.save(path)
model.save_replay_buffer(path + ".buffer")
opts = [model.actor.optimizer, model.critic.optimizer]
if getattr(model, "ent_coef_optimizer", None) is not None:  # SAC's temperature
    opts.append(model.ent_coef_optimizer)
print(json.dumps({"denormal_share": denormal_share(opts)}))
"""
)

TIME_SB3 = (
    COMMON
    + """
import stable_baselines3 as sb3
from sb3_dmc import SB3_ALGOS, DMCGym
from stable_baselines3.common.env_util import make_vec_env
env = make_vec_env(lambda: DMCGym(run.env, run.seed), n_envs=1, seed=run.seed)
model = getattr(sb3, SB3_ALGOS[algo]).load(path, env=env, device="cpu")
model.load_replay_buffer(path + ".buffer")
from stable_baselines3.common.logger import Logger
model.set_logger(Logger(folder=None, output_formats=[]))
torch.set_num_threads(1)
torch.set_flush_denormal(sys.argv[5] == "ftz")
g, b = run.algo.gradient_steps, run.algo.batch_size
model.train(gradient_steps=g, batch_size=b)
t = time.perf_counter()
for _ in range(n):
    model.train(gradient_steps=g, batch_size=b)
dt = time.perf_counter() - t
print(json.dumps({"ms_per_gradient_step": dt / (n * g) * 1e3}))
"""
)


def child(code: str, *args) -> dict:
    env = dict(os.environ, PYTHONPATH=f"{ROOT / 'src'}{os.pathsep}{HERE}", MUJOCO_GL="disable", OMP_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", code, *map(str, args)], env=env, check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algos", nargs="+", default=["td3", "sac"], choices=["td3", "sac", "cgp"])
    p.add_argument("--task", default="cartpole_swingup")
    p.add_argument("--train-steps", type=int, default=30_000)
    p.add_argument("--updates", type=int, default=40, help="update rounds timed per process")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--sb3", action="store_true", help="also Stable-Baselines3 (TD3, SAC)")
    p.add_argument("--keep", type=Path, help="keep the trained states here and reuse them on the next call")
    p.add_argument("--bf16", action="store_true", help="also our update at algo.precision=bfloat16 (native bf16 only)")
    args = p.parse_args(argv)
    if args.bf16:
        sys.path.insert(0, str(ROOT / "src"))
        from ablate_rl.algos.precision import native_bfloat16

        if not native_bfloat16():
            p.error("--bf16 needs a CPU with native bfloat16 (AVX512-BF16 or AMX); this one has none")
    sb3_algos = [a for a in args.algos if args.sb3 and a in ("td3", "sac")]

    with tempfile.TemporaryDirectory(prefix="steady_state_") as tmp:
        where = args.keep or Path(tmp)
        where.mkdir(parents=True, exist_ok=True)
        tag = f"{args.task}_{args.train_steps}"
        ckpt = {a: f"{where}/{a}_{tag}.pt" for a in args.algos}
        sb3_path = {a: f"{where}/{a}_{tag}_sb3" for a in sb3_algos}
        jobs = [("ours", a, TRAIN_OURS, ckpt[a]) for a in args.algos]
        jobs += [("sb3", a, TRAIN_SB3, sb3_path[a]) for a in sb3_algos]
        todo = [j for j in jobs if not Path(j[3] + ".json").exists()]
        print(f"training {len(todo)} job(s) for {args.train_steps} env steps, two at a time ...", flush=True)

        def train(job):
            _, algo, code, path = job
            result = child(code, algo, args.task, path, args.train_steps)
            Path(path + ".json").write_text(json.dumps(result))

        with ThreadPoolExecutor(2) as pool:
            list(pool.map(train, todo))
        share = {(side, a): json.loads(Path(p + ".json").read_text())["denormal_share"] for side, a, _, p in jobs}

        sides = [
            ("ours ieee", TIME_OURS, "ieee"),
            ("ours ftz", TIME_OURS, "ftz"),
            ("sb3", TIME_SB3, "ieee"),
            ("sb3 ftz", TIME_SB3, "ftz"),
            *([("ours bf16", TIME_OURS, "bf16")] if args.bf16 else []),
        ]
        times: dict[tuple[str, str], list[float]] = {}
        for r in range(args.rounds):
            for algo in args.algos:
                order = sides[r % len(sides) :] + sides[: r % len(sides)]
                for name, code, mode in order:
                    if name.startswith("sb3") and algo not in sb3_algos:
                        continue
                    path = sb3_path[algo] if name.startswith("sb3") else ckpt[algo]
                    ms = child(code, algo, args.task, path, args.updates, mode)["ms_per_gradient_step"]
                    times.setdefault((name, algo), []).append(ms)
                    print(f"round {r + 1} {algo} {name}: {ms:.3f} ms per gradient step", flush=True)

    print(
        f"\n{args.task}, after {args.train_steps} env steps of training; median of {args.rounds} "
        f"round(s), {args.updates} update rounds each\n"
    )
    print(
        "| algo | side | Adam state denormal | ms per gradient step | ieee / ftz | sb3 / ours ftz | ours ftz / side |"
    )
    print("|---|---|---:|---:|---:|---:|---:|")
    for algo in args.algos:
        med = {name: statistics.median(times[(name, algo)]) for name, _, _ in sides if (name, algo) in times}
        for name in med:
            d = share.get(("sb3" if name.startswith("sb3") else "ours", algo))
            ieee = {"ours ieee": "ours ftz", "sb3": "sb3 ftz"}.get(name)
            ratio = f"{med[name] / med[ieee]:.2f}x" if ieee in med else ""
            vs = f"{med[name] / med['ours ftz']:.2f}x" if name.startswith("sb3") else ""
            speedup = f"{med['ours ftz'] / med[name]:.2f}x" if name == "ours bf16" else ""
            print(f"| {algo} | {name} | {d:.1%} | {med[name]:.3f} | {ratio} | {vs} | {speedup} |")
    print(json.dumps({f"{n}/{a}": v for (n, a), v in times.items()}))


if __name__ == "__main__":
    main()
