"""The learning benchmark: does each algorithm learn as well as published code?

    python benchmarks/learning.py --steps 1000000            # run (CPU-hours), archive, then plot
    python benchmarks/learning.py --plot-only                # every section from the results store
    python benchmarks/learning.py --algos ppo --envs all --eval-every 50000   # the six paper tasks
    python benchmarks/learning.py --steps 2000 --seeds 2 --eval-every 1000 --eval-episodes 2 \
        --study learning_smoke --docs /tmp/smoke_docs --results /tmp/smoke_results --workers 1  # a smoke test

Runs every algorithm on cartpole_swingup, and PPO and TRPO also on cartpole_balance (or on
``--envs``, ``all`` for the six tasks of the paper), for
``--seeds`` seeds at ``--steps`` env steps through the CLI multirun (``hydra/launcher=local``
when that preset exists, else Hydra's basic launcher) into ``runs/<study>/``. Finished runs
are skipped on relaunch, and those the results store holds are restored instead of trained,
so an interrupted benchmark resumes, on any machine. After the launch (also one that failed or
was interrupted) the finished runs are archived into the results store,
``<results>/paper/<study>/`` (``ablate_rl.tools.archive``; docs/run_contract.md), and every
section is drawn from there alone, so the committed logs regenerate it on a fresh clone.

A section per budget (``--steps``) of ``<docs>/learning.md``, between markers, holds every run
of the store at that budget, whatever ``--algos`` and ``--envs`` launched: where its runs come
from (runs, commits, CPUs, dates, library versions: ``analysis.provenance``), the final
returns next to published references, and learning curves (mean over seeds, 95% bootstrap CI
over seeds; one figure per task, one colour per algorithm) in
``<docs>/figures/learning_<task>_<k>k.png``. A budget the store holds no runs of gets a section
that says so, and its figures are deleted. ``--plot-only`` without ``--steps`` redraws every
section of the doc and every budget of the store.

The off-policy algorithms cost far more per env step than the on-policy ones, CGP most
(its two CEM searches per gradient step; the costs are in docs/learning.md): run CGP on
its own with ``--algos cgp --steps ...``; ``--dry-run`` prints each launch's plan and cost.

Only overrides that define the job are passed (``eval.every`` only when given; the
off-policy runs add ``log.train_every=1000``, which is not part of a run's identity), so
the run folders match those of a plain ``python -m ablate_rl -m study=learning algo=... env=...
seed=... steps=...`` launch, and such runs are reused.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from ablate_rl.algos import registry
from ablate_rl.analysis.load import RunSet, load_runs
from ablate_rl.analysis.provenance import study_provenance
from ablate_rl.launch.results import DEFAULT_BUDGET
from ablate_rl.launch.study import results_root
from ablate_rl.tools.archive import archive

ROOT = Path(__file__).resolve().parents[1]
ALGOS = tuple(registry.names())
OFF_POLICY = set(registry.names("off-policy"))
#: each family's tasks (--envs overrides them)
FAMILY_TASKS = {"on-policy": ("cartpole_balance", "cartpole_swingup"), "off-policy": ("cartpole_swingup",)}
PAPER_TASKS = ("cartpole_balance", "cartpole_swingup", "acrobot_swingup", "cheetah_run", "hopper_hop", "walker_run")
#: Published returns: (task, algo) -> [(source, {env steps: "mean ± std over seeds"}), ...]. The
#: sources, their commits and their protocols: docs/learning.md, "Public references".
CLEANRL, LI = "CleanRL", "Spinning Up, Li 2021"
REFERENCES: dict[tuple[str, str], list[tuple[str, dict[int, str]]]] = {
    ("cartpole_balance", "ppo"): [(CLEANRL, {1_000_000: "855 ± 22"})],
    ("cartpole_swingup", "ppo"): [
        (CLEANRL, {1_000_000: "641 ± 11"}),
        (
            LI,
            {20_000: "115 ± 76", 52_000: "217 ± 76", 100_000: "349 ± 111", 500_000: "804 ± 187", 1_000_000: "855 ± 32"},
        ),
    ],
    ("acrobot_swingup", "ppo"): [
        (CLEANRL, {1_000_000: "28 ± 9"}),
        (LI, {100_000: "15 ± 19", 500_000: "22 ± 32", 1_000_000: "31 ± 36"}),
    ],
    ("cheetah_run", "ppo"): [
        (CLEANRL, {1_000_000: "433 ± 83"}),
        (LI, {100_000: "106 ± 39", 500_000: "204 ± 71", 1_000_000: "296 ± 91"}),
    ],
    ("hopper_hop", "ppo"): [
        (CLEANRL, {1_000_000: "0.5 ± 0.5"}),
        (LI, {100_000: "0.2 ± 0.3", 500_000: "1.1 ± 2.6", 1_000_000: "6.9 ± 18.0"}),
    ],
    ("walker_run", "ppo"): [
        (CLEANRL, {1_000_000: "126 ± 10"}),
        (LI, {100_000: "38 ± 11", 500_000: "60 ± 17", 1_000_000: "75 ± 13"}),
    ],
    ("cartpole_swingup", "td3"): [
        (
            LI,
            {20_000: "171 ± 36", 52_000: "519 ± 221", 100_000: "783 ± 99", 500_000: "854 ± 16", 1_000_000: "832 ± 50"},
        )
    ],
    ("acrobot_swingup", "td3"): [(LI, {100_000: "4 ± 5", 1_000_000: "3 ± 3"})],
    ("cheetah_run", "td3"): [
        (
            LI,
            {
                20_000: "27 ± 24",
                52_000: "106 ± 101",
                100_000: "191 ± 158",
                500_000: "542 ± 352",
                1_000_000: "596 ± 388",
            },
        )
    ],
    ("hopper_hop", "td3"): [(LI, {100_000: "0.8 ± 1.7", 1_000_000: "17 ± 47"})],
    ("walker_run", "td3"): [
        (
            LI,
            {20_000: "42 ± 16", 52_000: "93 ± 57", 100_000: "204 ± 134", 500_000: "486 ± 273", 1_000_000: "531 ± 280"},
        )
    ],
    ("cartpole_swingup", "sac"): [
        (
            LI,
            {20_000: "250 ± 68", 52_000: "761 ± 43", 100_000: "814 ± 22", 500_000: "815 ± 25", 1_000_000: "807 ± 23"},
        )
    ],
}


def reference(task: str, algo: str, steps: int) -> str:
    """Each source's published return at its budget nearest ``steps``, as "value at N steps
    (source)", joined by "; "; "—" where none is known."""
    found = []
    for source, values in REFERENCES.get((task, algo), []):
        at = min(values, key=lambda s: (abs(s - steps), s))
        budget = f"{at // 1_000_000}M" if at % 1_000_000 == 0 else f"{at // 1000}k"
        found.append(f"{values[at]} at {budget} steps ({source})")
    return "; ".join(found) or "—"


SECTION = re.compile(r"<!-- learning:(\d+):begin -->")


def markers(steps: int) -> tuple[str, str]:
    """The lines that open and close the section of budget ``steps``."""
    return f"<!-- learning:{steps}:begin -->", f"<!-- learning:{steps}:end -->"


def launcher() -> str:
    return "local" if (ROOT / "conf" / "hydra" / "launcher" / "local.yaml").exists() else "basic"


def launch(args) -> None:
    """One multirun per group of algorithms sharing their task list."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for algo in args.algos:
        tasks = tuple(args.envs) if args.envs else FAMILY_TASKS[registry.load()[algo].family]
        groups.setdefault(tasks, []).append(algo)
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "disable"))
    if args.workers:
        env["ABLATE_RL_WORKERS"] = str(args.workers)
    for tasks, algos in groups.items():
        cmd = [
            sys.executable,
            "-m",
            "ablate_rl",
            "-m",
            f"study={args.study}",
            f"algo={','.join(algos)}",
            f"env={','.join(tasks)}",
            f"seed=range({args.seeds})",
            f"steps={args.steps}",
            f"hydra/launcher={launcher()}",
        ]
        if args.runs.resolve() != (ROOT / "runs").resolve():
            cmd.append(f"run_root={args.runs.resolve()}")
        if args.results.resolve() != results_root(None, str(args.runs.resolve())).resolve():
            cmd.append(f"results_root={args.results.resolve()}")  # restore from the store it archives into
        if set(algos) <= OFF_POLICY:  # one update per 5 env steps: log means over 1000 steps
            cmd.append("log.train_every=1000")
        if args.eval_every:
            cmd.append(f"eval.every={args.eval_every}")
        if args.eval_episodes:
            cmd.append(f"eval.episodes={args.eval_episodes}")
        if args.dry_run:
            cmd.append("--dry-run")
        print("+", " ".join(cmd), flush=True)
        subprocess.run(cmd, cwd=ROOT, env=env, check=True)


def keep(runs: Path, results: Path) -> None:
    """Archive the finished runs of the study folder ``runs`` into the results store."""
    if not runs.is_dir():
        return
    done = archive(runs, results)
    for run, why in done.left_out:
        print(f"left out of {results} ({why}){': ' + run if run else ''}")
    print(done.summary(runs, results), flush=True)


def shown(path: Path) -> str:
    """``path`` relative to the repository where it lies inside it (no machine paths in docs)."""
    path = path.resolve()
    return path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else path.as_posix()


def read_store(study_dir: Path) -> RunSet | None:
    """Every run of the store's study folder (``None``: no such folder); each problem the
    loader finds in a file is flagged on stderr, one line each."""
    if not study_dir.is_dir():
        return None
    runset = load_runs(study_dir, use_cache=False)  # no cache files in the committed store
    for issue in runset.issues.itertuples(index=False):
        print(f"warning: {issue.path}: {issue.issue}", file=sys.stderr)
    return runset


def store_budgets(runset: RunSet | None) -> set[int]:
    return set() if runset is None else {int(s) for s in runset.runs["steps"].dropna()}


def at_budget(runset: RunSet, steps: int) -> RunSet:
    """The runs of ``runset`` trained for ``steps`` env steps, and their evaluations."""
    runs = runset.runs[runset.runs["steps"] == steps]
    return dataclasses.replace(runset, runs=runs, evals=runset.evals[runset.evals["run"].isin(runs["run"])])


def eval_rows(runset: RunSet) -> pd.DataFrame:
    """Every evaluation with a return, as ``task, algo, seed, step, return_mean``."""
    e = runset.evals.dropna(subset=["step", "return_mean", "seed"])
    return pd.DataFrame(
        {
            "task": e["env"].astype(str).to_numpy(),
            "algo": e["algo"].astype(str).to_numpy(),
            "seed": e["seed"].astype(int).to_numpy(),
            "step": e["step"].astype(int).to_numpy(),
            "return_mean": e["return_mean"].astype(float).to_numpy(),
        }
    )


def provenance(runset: RunSet, where: str) -> str:
    """Where the section's numbers come from: its runs, tasks, seeds, commits, CPUs, dates and
    library versions, as the runs' ``status.json`` record them."""
    lines = []
    for r in study_provenance(runset).to_dict("records"):
        first, last = r["first_start"], r["last_update"]
        dates = "unrecorded" if first is None else first if first == last else f"{first} to {last}"
        unrecorded = f"; {r['unrecorded']} without a readable status.json" if r["unrecorded"] else ""
        lines.append(
            f"From the logs in `{where}`: {r['runs']} runs ({r['finished']} finished) on {r['tasks']}, "
            f"seeds {r['seeds']}; commits {r['commits']}; CPUs {r['cpus']}; dates {dates}; "
            f"library versions {r['versions']}{unrecorded}."
        )
    return "\n\n".join(lines)


def not_rerun(where: str, steps: int) -> str:
    return (
        f"Not rerun yet: no logs in `{where}` at {steps:,} env steps. `make learning` runs them "
        "(resumably) and archives them there."
    )


#: the most seeds whose 95% percentile bootstrap interval of the mean is their range: the
#: resample of n copies of the lowest seed has probability n**-n, above 2.5% up to n = 3
FEW_SEEDS = 3


def bootstrap_ci(
    values: np.ndarray, rng: np.random.Generator, n: int = 2000, level: float = 0.95
) -> tuple[float, float]:
    """Percentile bootstrap CI of the mean over seeds."""
    if len(values) < 2:
        return float(values.mean()), float(values.mean())
    means = rng.choice(values, (n, len(values)), replace=True).mean(1)
    return tuple(np.quantile(means, [(1 - level) / 2, (1 + level) / 2]))


def curves(df: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """Mean and CI over seeds at each (task, algo, step) every seed has reached."""
    rng = np.random.default_rng(seed)
    rows = []
    for (task, algo), g in df.groupby(["task", "algo"]):
        n_seeds = g["seed"].nunique()
        for step, s in g.groupby("step"):
            if s["seed"].nunique() < n_seeds:
                continue  # a step not every seed has reached yet would bias the mean
            v = s["return_mean"].to_numpy()
            lo, hi = bootstrap_ci(v, rng)
            rows.append(
                {"task": task, "algo": algo, "step": step, "mean": v.mean(), "lo": lo, "hi": hi, "seeds": len(v)}
            )
    return pd.DataFrame(rows, columns=["task", "algo", "step", "mean", "lo", "hi", "seeds"])


def figure_name(task: str, steps: int) -> str:
    return f"learning_{task}_{steps // 1000}k.png"


def plot(curve: pd.DataFrame, figures: Path, steps: int) -> list[Path]:
    """One figure per task of ``curve``; the budget's figures of other tasks are deleted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures.mkdir(parents=True, exist_ok=True)
    colours = dict(zip(ALGOS, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    out = []
    for task, g in curve.groupby("task"):
        fig, ax = plt.subplots(figsize=(6, 4))
        for algo, a in g.groupby("algo"):
            a = a.sort_values("step")
            ax.plot(a["step"], a["mean"], color=colours.get(str(algo)), label=f"{algo} (n={a['seeds'].max()})")
            ax.fill_between(a["step"], a["lo"], a["hi"], color=colours.get(str(algo)), alpha=0.2, linewidth=0)
        # DMC returns lie in [0, 1000]: the headroom keeps a plateau at 1000 off the frame
        ax.set(title=task, xlabel="env steps", ylabel="evaluation return", ylim=(0, 1040))
        ax.legend(loc="best")  # the corner the curves and bands cover least
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = figures / figure_name(str(task), steps)
        fig.savefig(path, dpi=120)
        plt.close(fig)
        out.append(path)
    stale = re.compile(rf"learning_.+_{steps // 1000}k\.png")
    for old in figures.iterdir():
        if stale.fullmatch(old.name) and old not in out:
            old.unlink()
    return out


def table(df: pd.DataFrame, curve: pd.DataFrame, steps: int) -> str:
    lines = [
        f"Final evaluation return at {steps:,} env steps (mean ± std over seeds, 95% bootstrap CI "
        "of the mean), next to published numbers.",
        "",
        "| task | algo | seeds | final return | 95% CI | published (source) |",
        "|---|---|---|---|---|---|",
    ]
    if df[df["step"] == steps].groupby(["task", "algo"])["seed"].nunique().between(2, FEW_SEEDS).any():
        lines.insert(1, f"With {FEW_SEEDS} seeds or fewer the interval is the range of the seeds' returns.")
    for (task, algo), g in df.groupby(["task", "algo"]):
        last = g[g["step"] == steps]
        ref = reference(str(task), str(algo), steps)
        if last.empty:
            lines.append(f"| {task} | {algo} | 0 | (not finished) | | {ref} |")
            continue
        c = curve[(curve.task == task) & (curve.algo == algo) & (curve.step == steps)]
        ci = f"[{c['lo'].iloc[0]:.0f}, {c['hi'].iloc[0]:.0f}]" if not c.empty else ""
        v = last["return_mean"]
        std = v.std(ddof=1) if len(v) > 1 else 0.0
        lines.append(f"| {task} | {algo} | {len(v)} | {v.mean():.0f} ± {std:.0f} | {ci} | {ref} |")
    return "\n".join(lines)


def section(runset: RunSet | None, where: str, docs: Path, steps: int) -> str:
    """The budget's section: provenance, table and figures from the store's runs at ``steps``,
    or a line that they are not there (its old figures deleted)."""
    begin, end = markers(steps)
    head = [begin, f"## Learning benchmark at {steps:,} env steps", ""]
    runs = None if runset is None else at_budget(runset, steps)
    df = eval_rows(runs) if runs is not None else pd.DataFrame()
    if runs is None or df.empty:
        plot(curves(pd.DataFrame(columns=["task", "algo", "seed", "step", "return_mean"])), docs / "figures", steps)
        return "\n".join([*head, not_rerun(where, steps), end])
    curve = curves(df)
    figures = plot(curve, docs / "figures", steps)
    rel = [f"![{p.stem}](figures/{p.name})" for p in figures]
    return "\n".join([*head, provenance(runs, where), "", table(df, curve, steps), "", *rel, end])


def write_section(path: Path, text: str, steps: int) -> None:
    """Replace (or append) this budget's marked section of ``path``, leaving the rest alone."""
    begin, end = markers(steps)
    doc = path.read_text() if path.exists() else "# Learning benchmark\n\n"
    if begin in doc and end in doc:
        doc = doc[: doc.index(begin)] + text + doc[doc.index(end) + len(end) :]
    else:
        doc = doc.rstrip("\n") + "\n\n" + text + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(doc)


def doc_budgets(path: Path) -> set[int]:
    return {int(n) for n in SECTION.findall(path.read_text())} if path.exists() else set()


def draw(docs: Path, study_dir: Path, steps: int | None) -> list[int]:
    """Write the section of ``steps`` (``None``: of every budget of the doc and the store) from
    the store's study folder; returns the budgets written."""
    runset = read_store(study_dir)
    budgets = [steps] if steps else sorted(doc_budgets(docs / "learning.md") | store_budgets(runset))
    where = shown(study_dir) + "/"
    for n in budgets:
        write_section(docs / "learning.md", section(runset, where, docs, n), n)
    return budgets


def positive(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{value} is not a positive number of env steps")
    return value


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--steps",
        type=positive,
        default=None,
        help="env steps per run (default 1M); with --plot-only the one section to redraw (default: all)",
    )
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--algos", nargs="+", default=list(ALGOS), choices=ALGOS, help="what to launch")
    p.add_argument(
        "--envs",
        nargs="+",
        default=None,
        help="tasks to launch (default: cartpole, per algorithm); 'all': the six tasks of the paper",
    )
    p.add_argument("--study", default="learning", help="runs land in <runs>/<study>/, then <results>/paper/<study>/")
    p.add_argument("--runs", type=Path, default=ROOT / "runs", help="the runs folder the launch writes (its run_root)")
    p.add_argument(
        "--results",
        type=Path,
        default=ROOT / "results",
        help="the results store: the launch restores from and archives into it, every section is read from it",
    )
    p.add_argument("--eval-every", type=int, default=0, help="default: the config's (10000)")
    p.add_argument("--eval-episodes", type=int, default=0, help="default: the config's (10)")
    p.add_argument("--workers", type=int, default=0, help="parallel runs (default: all cores)")
    p.add_argument("--docs", type=Path, default=ROOT / "docs", help="where figures/ and learning.md go")
    p.add_argument("--plot-only", action="store_true", help="skip running, redraw from the results store")
    p.add_argument("--dry-run", action="store_true", help="print each launch's plan and cost; train nothing")
    args = p.parse_args(argv)
    if args.envs == ["all"]:
        args.envs = list(PAPER_TASKS)
    if not args.plot_only:
        args.steps = args.steps or 1_000_000
        try:
            launch(args)
        except subprocess.CalledProcessError as e:
            failed: int | None = e.returncode
        else:
            failed = None
        finally:  # what finished is kept, also when a run failed or the launch was interrupted
            if not args.dry_run:
                keep(args.runs / args.study, args.results)
        if failed is not None:
            sys.exit(f"error: a launch exited {failed}; its finished runs are archived; sections not redrawn")
        if args.dry_run:
            return
    budgets = draw(args.docs, args.results / DEFAULT_BUDGET / args.study, args.steps)
    print("wrote", args.docs / "learning.md", "sections:", ", ".join(f"{n:,}" for n in budgets))


if __name__ == "__main__":
    main()
