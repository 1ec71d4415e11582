"""Where a TD3/SAC gradient step's time goes in float32 and in bfloat16: matmuls, casts, the rest.

    python benchmarks/steady_state.py --algos td3 sac --bf16 --keep /tmp/steady   # trains the states
    python benchmarks/precision_profile.py --keep /tmp/steady                      # splits their updates

The bound behind ``steady_state.py --bf16``'s ratio. For each algorithm it loads the state
``steady_state.py --keep`` saved (trained ``--train-steps`` env steps), flushes denormals as
``build`` does, and in one process, one torch thread, for each precision: times ``--updates``
update rounds unprofiled (ms per gradient step), then runs as many under ``torch.profiler``
and sums the ops' self time by class:

* ``matmul``: ``aten::mm``, ``addmm``, ``bmm``, ``baddbmm`` (forward and backward, the kernels);
* ``cast``: ``aten::copy_`` and ``aten::_to_copy`` (bfloat16 copies of weights and activations,
  and their gradients back to float32; also copies float32 makes too, such as ``addmm``'s copy
  of the bias: compare the bfloat16 row with the float32 one);
* ``other``: the unprofiled time minus those two (elementwise ops, Adam, reductions, autograd,
  Python and dispatch). The profiler's own overhead inside the ops lands in the two classes, so
  ``other`` is, if anything, low.

Printed per algorithm, as a Markdown table: each class in ms per gradient step and as a share
of the float32 step, and Amdahl's bound on ``float32 / bfloat16``: the float32 step over its
``other`` and its own casts plus the matmuls at ``--matmul-ratio`` times their float32 speed
(default: the ratio this core measures on a 100x400x300 matmul, ``bench_flops.matmul_gflops``),
and with the matmuls free; neither adds bfloat16's casts. float32 is measured first, then
bfloat16, in one process: on a loaded machine time both on a quiet one (``steady_state.py``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "disable")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import torch  # noqa: E402
from torch.profiler import ProfilerActivity, profile  # noqa: E402

import bench_flops  # noqa: E402
from ablate_rl.build import build  # noqa: E402
from ablate_rl.launch.study import compose_run  # noqa: E402

MATMUL = frozenset({"aten::mm", "aten::addmm", "aten::bmm", "aten::baddbmm"})
CAST = frozenset({"aten::copy_", "aten::_to_copy"})


def split(algo: str, state: Path, precision: str, updates: int, task: str) -> dict[str, float]:
    """ms per gradient step of one precision's update from ``state``: total, matmul, cast, other."""
    run = compose_run([f"algo={algo}", f"env={task}", f"algo.precision={precision}"])
    agent = build(run).agent
    agent.load_checkpoint_state(torch.load(state, weights_only=False))
    torch.set_flush_denormal(True)
    step, per = int(agent.env_steps), updates * run.algo.gradient_steps
    agent.update(step)  # warm-up: allocations, first-call paths
    t = time.perf_counter()
    for _ in range(updates):
        agent.update(step)
    total = (time.perf_counter() - t) / per * 1e3
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(updates):
            agent.update(step)
    by_class = {"matmul": 0.0, "cast": 0.0}
    for event in prof.key_averages():
        cls = "matmul" if event.key in MATMUL else "cast" if event.key in CAST else None
        if cls:
            by_class[cls] += event.self_cpu_time_total / 1e3 / per  # us -> ms per gradient step
    return {"total": total, **by_class, "other": total - by_class["matmul"] - by_class["cast"]}


def bounds(fp32: dict[str, float], matmul_ratio: float) -> dict[str, float]:
    """Amdahl on the float32 step: its matmuls ``matmul_ratio`` times faster, or free; no casts added."""
    rest = fp32["total"] - fp32["matmul"]
    return {"at ratio": fp32["total"] / (rest + fp32["matmul"] / matmul_ratio), "free": fp32["total"] / rest}


def table(rows: dict[str, dict[str, dict[str, float]]], matmul_ratio: float) -> str:
    lines = [
        f"matmul speed-up assumed for the bound: {matmul_ratio:.2f}x (bfloat16 over float32)\n",
        "| algo | precision | ms per gradient step | matmul | cast | other | float32 / this |"
        " bound: matmuls at the ratio | bound: matmuls free |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for algo, by_precision in rows.items():
        fp32 = by_precision["float32"]
        b = bounds(fp32, matmul_ratio)
        for precision, r in by_precision.items():
            share = {k: f"{r[k]:.3f} ({r[k] / fp32['total']:.0%})" for k in ("matmul", "cast", "other")}
            speed = f"{fp32['total'] / r['total']:.2f}x"
            bound = (f"{b['at ratio']:.2f}x", f"{b['free']:.2f}x") if precision == "float32" else ("", "")
            lines.append(
                f"| {algo} | {precision} | {r['total']:.3f} | {share['matmul']} | {share['cast']} | {share['other']} "
                f"| {speed} | {bound[0]} | {bound[1]} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--keep", type=Path, required=True, help="steady_state.py --keep's folder")
    p.add_argument("--algos", nargs="+", default=["td3", "sac"], choices=["td3", "sac"])
    p.add_argument("--task", default="cartpole_swingup")
    p.add_argument("--train-steps", type=int, default=30_000)
    p.add_argument("--updates", type=int, default=40, help="update rounds per measurement")
    p.add_argument("--precisions", nargs="+", default=["float32", "bfloat16"], choices=["float32", "bfloat16"])
    p.add_argument("--matmul-ratio", type=float, default=0.0, help="default: measured here, 100x400x300")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    ratio = args.matmul_ratio or (
        bench_flops.matmul_gflops(200, dtype=torch.bfloat16)["gflops"] / bench_flops.matmul_gflops(200)["gflops"]
    )
    rows = {}
    for algo in args.algos:
        state = args.keep / f"{algo}_{args.task}_{args.train_steps}.pt"
        if not state.exists():
            p.error(f"{state} is missing: run steady_state.py --algos {algo} --keep {args.keep} first")
        rows[algo] = {pr: split(algo, state, pr, args.updates, args.task) for pr in args.precisions}
    print(table(rows, ratio))


if __name__ == "__main__":
    main()
