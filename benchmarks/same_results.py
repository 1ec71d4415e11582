"""Does a speed change leave results unchanged? The same short runs on two revisions, compared.

    python benchmarks/same_results.py                  # working tree against HEAD
    python benchmarks/same_results.py --rev v0.1 --algos ppo td3
    python benchmarks/same_results.py --rev . --old-python OTHER_VENV/bin/python   # two installs


Exports ``--rev`` with ``git archive`` into a temporary folder, then runs each algorithm's
short configuration (below) once with that revision's ``src/`` and once with the working
tree's (``--rev .``: the working tree on both sides), same seed, same machine, one torch thread,
with this interpreter or, for the old side, ``--old-python`` (to compare library versions), and compares every column of
``eval.csv`` and ``train.csv`` except the wall-clock ones. Prints one line per algorithm:
``identical`` (bit for bit), or the first differing column with its largest absolute
difference. Exit status 1 if a run that was expected identical differs.

An optimisation that reorders floating-point work (e.g. a different matmul blocking) can
differ in the last bits and then drift chaotically; such a change must say so and show
that learning is unaffected (``benchmarks/learning.py``). CGP's bfloat16 CEM search is
such a change: pass ``--allow-differ cgp`` when comparing across it.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
#: Short runs that still exercise every phase: acting, updates, evaluation, train logging;
#: the ``*_arms`` cases switch on every technique each algorithm honours (their code paths
#: differ from the defaults': KL terms, clipping, schedules, normalisation).
RUNS = {
    "ppo": ["algo=ppo", "env=cartpole_swingup", "steps=8192", "eval.every=4096"],
    "ppo_arms": [
        "algo=ppo",
        "env=cartpole_swingup",
        "steps=8192",
        "eval.every=4096",
        "adaptive=[lrs,an,grad_clip,kl_cutoff]",
        "normalization=obs",
        "algo.ent_coef=0.01",
    ],
    "ppo_kl_stop": [
        "algo=ppo",
        "env=cartpole_swingup",
        "steps=8192",
        "eval.every=4096",
        "adaptive=[kl_stop]",
        "adaptive.kl_stop.threshold=0.002",
    ],
    "trpo": ["algo=trpo", "env=cartpole_swingup", "steps=10000", "eval.every=5000"],
    "td3": [
        "algo=td3",
        "env=cartpole_swingup",
        "steps=2000",
        "eval.every=1000",
        "algo.learning_starts=500",
        "log.train_every=0",
    ],
    "td3_arms": [
        "algo=td3",
        "env=cartpole_swingup",
        "steps=2000",
        "eval.every=1000",
        "algo.learning_starts=500",
        "log.train_every=0",
        "adaptive=[lrs,grad_clip]",
        "normalization=obs",
    ],
    # long enough for Adam's moments to decay into denormals (~28% of the critic's by 30k steps)
    "td3_long": [
        "algo=td3",
        "env=cartpole_swingup",
        "steps=12000",
        "eval.every=6000",
        "algo.learning_starts=1000",
        "log.train_every=0",
    ],
    "sac": [
        "algo=sac",
        "env=cartpole_swingup",
        "steps=2000",
        "eval.every=1000",
        "algo.learning_starts=500",
        "log.train_every=0",
    ],
    "cgp": [
        "algo=cgp",
        "env=cartpole_swingup",
        "steps=1000",
        "eval.every=500",
        "algo.learning_starts=500",
        "log.train_every=0",
    ],
}
DEFAULT = [case for case in RUNS if "_" not in case]  # each algorithm's defaults
COMMON = ["seed=3", "eval.episodes=2", "hydra.job.chdir=False"]
IGNORED = {"wall_time"}


def export(rev: str, dest: Path) -> Path:
    """The tree of ``rev`` (committed files only) under ``dest``."""
    archive = dest / "rev.tar"
    subprocess.run(["git", "archive", "--format=tar", "-o", str(archive), rev], cwd=ROOT, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest / "tree", filter="data")
    return dest / "tree"


def run(tree: Path, case: str, out: Path, extra: list[str] = (), python: str = sys.executable) -> Path:
    """One run of ``case`` with ``tree``'s code, ``extra`` overrides replacing the case's own
    keys; returns its run folder."""
    keys = {o.partition("=")[0] for o in extra}
    base = [o for o in RUNS[case] if o.partition("=")[0] not in keys]
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MUJOCO_GL="disable", OMP_NUM_THREADS="1")
    code = (
        "import sys, ablate_rl; assert ablate_rl.__file__.startswith(sys.argv[1]), ablate_rl.__file__;"
        "sys.argv = ['ablate_rl'] + sys.argv[2:]; from ablate_rl.__main__ import main; main()"
    )
    cmd = [python, "-c", code, str(tree / "src"), *base, *COMMON, *extra, f"run_root={out}", "study=same_results"]
    subprocess.run(cmd, cwd=tree, env=env, check=True, stdout=subprocess.DEVNULL)
    (folder,) = [p.parent for p in (out / "same_results").glob("*/status.json")]
    return folder


def added_columns(a: Path, b: Path) -> list[str]:
    """Columns the new side logs that the old one did not (new metrics are not a change of results)."""
    return [
        f"{name}:{c}"
        for name in ("eval.csv", "train.csv")
        for c in pd.read_csv(b / name, nrows=0).columns
        if c not in pd.read_csv(a / name, nrows=0).columns
    ]


def compare(a: Path, b: Path) -> str | None:
    """``None`` if every value the old side logged matches bit for bit on the new side, else the
    first difference (a column the new side dropped, a row count, a value)."""
    for name in ("eval.csv", "train.csv"):
        x, y = pd.read_csv(a / name), pd.read_csv(b / name)
        dropped = [c for c in x.columns if c not in y.columns]
        if dropped or len(x) != len(y):
            return f"{name}: columns dropped ({dropped}) or row counts differ ({len(x)} vs {len(y)})"
        for col in x.columns:
            if col in IGNORED:
                continue
            u, v = x[col].to_numpy(), y[col].to_numpy()
            same = (u == v) | (pd.isna(u) & pd.isna(v))
            if not same.all():
                diff = np.nanmax(np.abs(u.astype(float) - v.astype(float)))
                return f"{name}:{col} differs from row {int(np.argmin(same))} (max |diff| {diff:.3g})"
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rev", default="HEAD", help="the revision to compare against (default HEAD; . = working tree)")
    p.add_argument(
        "--old-python",
        default=sys.executable,
        help="interpreter of the old side (another venv: compares library versions)",
    )
    p.add_argument(
        "--algos",
        nargs="+",
        default=DEFAULT,
        choices=[*RUNS, "all"],
        help="cases to run (an algorithm's defaults, or *_arms / ppo_kl_stop); all: every case",
    )
    p.add_argument(
        "--allow-differ",
        nargs="*",
        default=[],
        choices=list(RUNS),
        help="cases whose results this change is known to alter",
    )
    p.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="overrides for both sides (e.g. algo.num_envs=4 across a change of that default)",
    )
    args = p.parse_args(argv)
    failed = False
    with tempfile.TemporaryDirectory(prefix="same_results_") as tmp:
        tmp = Path(tmp)
        old = ROOT if args.rev == "." else export(args.rev, tmp)
        for algo in list(RUNS) if "all" in args.algos else args.algos:
            a = run(old, algo, tmp / "old" / algo, args.set, args.old_python)
            b = run(ROOT, algo, tmp / "new" / algo, args.set)
            diff = compare(a, b)
            expected = algo in args.allow_differ
            failed |= diff is not None and not expected
            added = added_columns(a, b)
            verdict = ("identical" if diff is None else f"DIFFERS: {diff}" + (" (allowed)" if expected else "")) + (
                f" (new columns: {', '.join(added)})" if added else ""
            )
            print(f"{algo:11s} {args.rev} vs working tree: {verdict}", flush=True)
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
