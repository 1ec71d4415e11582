"""Before/after speed of a change, robust to a noisy machine: REV's code and the working tree's
alternated process by process, each measurement normalised by the raw simulator measured in
the same process a moment earlier.

    python benchmarks/ab_speed.py --rev 3793065 --algos ppo --tasks cartpole_swingup walker_run
    python benchmarks/ab_speed.py --rev HEAD --algos cgp --set cgp:algo.cem_precision=float32

On a shared VM the core's speed drifts by tens of percent between minutes, which swamps a
10% change measured minutes apart. Here every round starts one process per side (old,
new, old, new, ...); each process times raw dm_control random-action steps and then the
algorithm (``bench_speed.ours``: rollout and update split), so a round's ratios
(rollout / raw, total / raw) are measured within seconds. Printed: the median over rounds
of each side's env-steps/s and rollout share of raw, and new/old.

``--set ALGO:KEY=VALUE`` applies only to the *new* side (e.g. to compare two settings of
the same code: ``--rev HEAD --set ppo:algo.num_envs=8``).

``--runs CASE ...`` times whole runs through the CLI instead (the loop's bookkeeping,
evaluation, logging and checkpoints included, which the agent driver leaves out): the short
cases of ``same_results.py``, each ``--run-steps`` long, their ``wall_time`` normalised by the
raw simulator timed in a child just before; it works against revisions older than the
algorithm registry, which the agent driver (``bench_speed``) needs::

    python benchmarks/ab_speed.py --rev 890b011 --runs ppo td3 --run-steps 30000 5000
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from same_results import RUNS, export
from same_results import run as cli_run

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
CHILD = """
import json, sys, torch
torch.set_num_threads(1)
import bench_speed as b
algo, task, extra = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
sizes = b.replace(b.FULL, overrides={algo: tuple(extra)} if extra else {})
raw = b.raw_env(task, sizes.env_steps)
ours = b.ours(algo, task, sizes)
print(json.dumps({"raw": raw["steps"] / raw["total_s"], "total": ours["steps"] / ours["total_s"],
                  "rollout": ours["steps"] / ours["rollout_s"]}))
"""


def measure(src: Path, algo: str, task: str, extra: list[str]) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=f"{src}{os.pathsep}{HERE}", MUJOCO_GL="disable", OMP_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", CHILD, algo, task, json.dumps(extra)],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


RAW = """
import json, sys
import bench_speed as b
raw = b.raw_env(sys.argv[1], 10000)
print(json.dumps(raw["steps"] / raw["total_s"]))
"""


def measure_run(tree: Path, case: str, steps: int, out: Path) -> dict[str, float]:
    """One whole CLI run of ``case`` with ``tree``'s code: env-steps/s over its ``wall_time``,
    and the raw simulator's steps/s timed just before (the same dm_control on both sides, so
    this tree's ``bench_speed`` times it: older trees lack what it imports)."""
    env = dict(os.environ, PYTHONPATH=f"{ROOT / 'src'}{os.pathsep}{HERE}", MUJOCO_GL="disable", OMP_NUM_THREADS="1")
    task = next(o.partition("=")[2] for o in RUNS[case] if o.startswith("env="))
    raw = subprocess.run([sys.executable, "-c", RAW, task], env=env, check=True, capture_output=True, text=True)
    folder = cli_run(tree, case, out, extra=[f"steps={steps}"])
    wall = json.loads((folder / "status.json").read_text())["wall_time"]
    return {"raw": float(raw.stdout.strip().splitlines()[-1]), "total": steps / wall}


def compare_runs(rev: str, old_tree: Path, cases: list[str], steps: list[int], rounds: int, tmp: Path) -> None:
    """``--runs``: old and new alternated run by run, ``rounds`` times per case. Printed per
    case: the median env-steps/s of each side, and new / old as the median and range of the
    per-round ratios, raw and normalised by the simulator timed before each run (when the two
    disagree, the machine drifted: take more rounds)."""
    print("| case | steps | old env-steps/s | new env-steps/s | new / old | new / old, per raw env |")
    print("|---|---:|---:|---:|---:|---:|")
    for case, n in zip(cases, steps, strict=True):
        rows: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
        for i in range(rounds):
            for side, tree in (("old", old_tree), ("new", ROOT)):
                rows[side].append(measure_run(tree, case, n, tmp / f"{case}_{side}_{i}"))
        pairs = list(zip(rows["old"], rows["new"]))
        plain = [b["total"] / a["total"] for a, b in pairs]
        normed = [b["total"] / b["raw"] / (a["total"] / a["raw"]) for a, b in pairs]
        speed = {side: np.median([r["total"] for r in rs]) for side, rs in rows.items()}

        def spread(x: list[float]) -> str:
            return f"**{np.median(x):.2f}x** [{min(x):.2f}, {max(x):.2f}]"

        label = f"{case} ({rev} → working tree, {rounds} rounds)"
        print(
            f"| {label} | {n} | {speed['old']:,.0f} | {speed['new']:,.0f} | {spread(plain)} | {spread(normed)} |",
            flush=True,
        )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rev", default="HEAD")
    p.add_argument("--algos", nargs="+", default=["ppo"])
    p.add_argument("--tasks", nargs="+", default=["cartpole_swingup"])
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--set", nargs="*", default=[], metavar="ALGO:KEY=VALUE", help="new side only")
    p.add_argument("--runs", nargs="+", choices=sorted(RUNS), help="whole CLI runs of these same_results cases")
    p.add_argument("--run-steps", nargs="+", type=int, default=[], help="with --runs: steps per case (one each)")
    args = p.parse_args(argv)
    if args.runs:
        if len(args.run_steps) != len(args.runs):
            p.error(f"--run-steps needs one number per --runs case ({len(args.runs)}), got {len(args.run_steps)}")
        with tempfile.TemporaryDirectory(prefix="ab_speed_") as tmp:
            compare_runs(args.rev, export(args.rev, Path(tmp)), args.runs, args.run_steps, args.rounds, Path(tmp))
        return
    extra: dict[str, list[str]] = {}
    for item in args.set:
        algo, _, override = item.partition(":")
        extra.setdefault(algo, []).append(override)
    with tempfile.TemporaryDirectory(prefix="ab_speed_") as tmp:
        old_src = export(args.rev, Path(tmp)) / "src"
        print(
            "| algo | task | side | env-steps/s | rollout / raw | total / raw | raw steps/s |\n"
            "|---|---|---|---:|---:|---:|---:|"
        )
        for algo in args.algos:
            for task in args.tasks:
                rows = {"old": [], "new": []}
                for _ in range(args.rounds):
                    rows["old"].append(measure(old_src, algo, task, []))
                    rows["new"].append(measure(ROOT / "src", algo, task, extra.get(algo, [])))
                med = {
                    side: {
                        k: float(np.median([r[k] / (r["raw"] if k != "raw" else 1) for r in rs]))
                        for k in ("total", "rollout", "raw")
                    }
                    | {"steps": float(np.median([r["total"] for r in rs]))}
                    for side, rs in rows.items()
                }
                for side in ("old", "new"):
                    m = med[side]
                    label = (
                        f"{args.rev}"
                        if side == "old"
                        else "working tree" + (f" ({' '.join(extra[algo])})" if algo in extra else "")
                    )
                    print(
                        f"| {algo} | {task} | {label} | {m['steps']:,.0f} | {m['rollout']:.2f} | "
                        f"{m['total']:.3f} | {m['raw']:,.0f} |"
                    )
                ratio = np.median(
                    [n["total"] / n["raw"] / (o["total"] / o["raw"]) for o, n in zip(rows["old"], rows["new"])]
                )
                print(
                    f"| {algo} | {task} | **new / old** | **{ratio:.2f}x** (median of per-round ratios, "
                    f"each normalised by its raw env) | | | |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
