"""The benchmark's child-process measurements: study throughput, per-job memory and start-up.

* ``study(workers, ...)``: one multirun of short PPO runs through the real CLI and
  ``hydra/launcher=local`` with ``ABLATE_RL_WORKERS=workers``; wall time of the whole
  launch (pool start-up included), so runs per minute is what a user gets; ``fixed_s`` is
  what is left after the runs' loops, shared among the workers (start-ups, pool, teardown).
* ``job(algo, ...)``: one real run (``python -m ablate_rl``) of a few steps past the first
  update; peak RSS (``bench_timing.run_child``), start-up from ``status.json``'s ``started`` stamp.
* ``filled(algo, ...)``: a child that builds the agent, writes ``fill`` transitions into
  its replay buffer (``np.zeros`` pages are only resident once written) and runs one
  update; its peak RSS, and its own RSS after each stage.

    python benchmarks/bench_jobs.py fill td3 walker_run 1000000 [overrides...]   # the child
"""

from __future__ import annotations

import csv
import json
import os
import re
import statistics
import sys
import tempfile
from pathlib import Path

from bench_timing import run_child

ROOT = Path(__file__).resolve().parents[1]
ONE_THREAD = {k: "1" for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
MIB = 2.0**20


def child_env(**extra: str) -> dict[str, str]:
    return {**os.environ, **ONE_THREAD, **extra}


def cli(*overrides: str) -> list[str]:
    return [sys.executable, "-m", "ablate_rl", *overrides]


def statuses(study_dir: Path) -> dict[Path, dict]:
    """Run folder -> its ``status.json``."""
    return {p.parent: json.loads(p.read_text()) for p in sorted(study_dir.glob("*/status.json"))}


def completed(study_dir: Path, expected: int, what: str) -> dict[Path, dict]:
    found = statuses(study_dir)
    states = [s["state"] for s in found.values()]
    if len(found) != expected or set(states) != {"completed"}:
        raise RuntimeError(f"{what}: expected {expected} completed runs in {study_dir}, found {states}")
    return found


def study(workers: int, runs: int, steps: int, task: str, overrides: list[str]) -> dict[str, float]:
    """Runs per minute of ``runs`` PPO runs (seeds 0..runs-1) launched as one multirun."""
    with tempfile.TemporaryDirectory(prefix="bench_study_") as root:
        cmd = cli(
            "-m",
            "algo=ppo",
            f"env={task}",
            f"seed={','.join(map(str, range(runs)))}",
            f"steps={steps}",
            "study=bench_workers",
            f"run_root={root}",
            "hydra/launcher=local",
            "progress=false",
            *overrides,
        )
        child = run_child(cmd, child_env(ABLATE_RL_WORKERS=str(workers)), ROOT).check(f"study ({workers} workers)")
        found = completed(Path(root) / "bench_workers", runs, f"study ({workers} workers)")
    launched = re.search(r"Joblib\.Parallel\(n_jobs=(-?\d+)", child.output)  # the launcher's own log line
    if not launched or int(launched.group(1)) != workers:
        raise RuntimeError(
            f"ABLATE_RL_WORKERS={workers} did not reach the launcher: "
            f"{launched.group(0) if launched else 'no Joblib.Parallel line'}"
        )
    loop = statistics.fmean(s["wall_time"] for s in found.values())
    return {
        "runs": runs,
        "workers": workers,
        "total_s": child.wall_s,
        "runs_per_min": 60.0 * runs / child.wall_s,
        "loop_s_mean": loop,
        "fixed_s": child.wall_s - runs * loop / workers,
    }


def first_eval_s(run_dir: Path) -> float:
    """Loop seconds at the first ``eval.csv`` row (the step-0 evaluation, before any training step)."""
    with open(run_dir / "eval.csv", newline="") as f:
        return float(next(csv.DictReader(f))["wall_time"])


def job(algo: str, task: str, steps: int, overrides: list[str]) -> dict[str, float]:
    """One real run of ``steps`` env steps, evaluated at step 0 and at the end."""
    with tempfile.TemporaryDirectory(prefix="bench_job_") as root:
        cmd = cli(
            f"algo={algo}",
            f"env={task}",
            f"steps={steps}",
            f"eval.every={steps}",
            "study=bench_job",
            f"run_root={root}",
            "progress=false",
            *overrides,
        )
        child = run_child(cmd, child_env(), ROOT).check(f"job {algo}")
        ((run_dir, status),) = completed(Path(root) / "bench_job", 1, f"job {algo}").items()
        startup = status["started"] - child.spawned
        return {
            "steps": steps,
            "peak_rss_mib": child.maxrss_mib,
            "startup_s": startup,
            "first_step_s": startup + first_eval_s(run_dir),
            "teardown_s": child.wall_s - startup - status["wall_time"],
            "wall_s": child.wall_s,
            "loop_s": status["wall_time"],
        }


def filled(algo: str, task: str, fill: int, overrides: list[str]) -> dict[str, float]:
    """Peak RSS of an agent whose replay buffer holds ``fill`` transitions (see ``fill_main``)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "fill", algo, task, str(fill), *overrides]
    child = run_child(cmd, child_env(), ROOT).check(f"fill {algo}")
    report = json.loads(child.output.strip().splitlines()[-1])
    return {"peak_rss_mib": child.maxrss_mib, **report}


# -- the child ----------------------------------------------------------------------------


def rss_mib() -> float:
    """This process's resident set now (``VmRSS``), MiB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def write_transitions(buffer, n: int, chunk: int = 10_000) -> None:
    """Fill ``n`` slots of a ``ReplayBuffer`` with one reused random chunk (pages get written)."""
    import numpy as np

    rng = np.random.default_rng(0)
    obs_dim, act_dim = buffer.obs.shape[1], buffer.actions.shape[1]
    c = min(chunk, n)
    obs = rng.standard_normal((c, obs_dim), dtype=np.float32)
    actions = rng.uniform(-1, 1, (c, act_dim)).astype(np.float32)
    rewards, flags = rng.random(c, dtype=np.float32), np.zeros(c, np.float32)
    for start in range(0, n, c):
        k = min(c, n - start)
        buffer.add(obs[:k], actions[:k], rewards[:k], obs[:k], flags[:k], flags[:k])


def fill_main(algo: str, task: str, fill: int, overrides: list[str]) -> None:
    import torch

    from ablate_rl.build import build
    from ablate_rl.launch.study import compose_run

    torch.set_num_threads(1)
    run = compose_run([f"algo={algo}", f"env={task}", *overrides])
    agent = build(run).agent
    buffer = agent.buffer
    alloc = sum(getattr(buffer, f).nbytes for f in buffer.FIELDS) / MIB
    out = {
        "capacity": buffer.capacity,
        "fill": fill,
        "alloc_mib": alloc,
        "touched_mib": alloc * min(fill, buffer.capacity) / buffer.capacity,
        "rss_built_mib": rss_mib(),
    }
    write_transitions(buffer, fill)
    out["rss_filled_mib"] = rss_mib()
    agent.update(fill)  # optimiser state and autograd buffers of one update round
    out["rss_updated_mib"] = rss_mib()
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 5 or sys.argv[1] != "fill":
        sys.exit(__doc__)
    fill_main(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:])
