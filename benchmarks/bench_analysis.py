"""Time the analysis on a synthetic runs tree the size of the paper's grid.

Builds the paper's grid as run folders x 100 evaluations (the ten studies of the analysis
recipes, six tasks, the paper's 10 seeds) in a temporary folder, then times: loading without
cache, loading and writing the Parquet cache, loading from the cache, the completeness report,
per-step curve summaries, per-run scores, every effect table and every across-task aggregate,
the claims (in this process), then the whole ``analysis report`` as a user runs it (a fresh
process: into a new output folder, then again with nothing changed, when every study's figures
are reused). Prints a Markdown table.

    python benchmarks/bench_analysis.py [--seeds 10] [--evals 100] [--resamples 2000] [--jobs N] [--keep DIR]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the synthetic runs fixture

import synthetic  # noqa: E402
from ablate_rl.analysis import aggregate, claims, completeness, effects, load, scores  # noqa: E402
from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS  # noqa: E402

ENVS = ("cartpole_balance", "cartpole_swingup", "acrobot_swingup", "cheetah_run", "hopper_hop", "walker_run")
INIT3 = ("lecun", "kaiming", "orthogonal")
ADAPTIVE = {"none": [], "lrs": ["lrs"], "an": ["an"], "lrs+an": ["lrs", "an"]}
EXTRA = {
    "lrs+an": ["lrs", "an"],
    "lrs+an+kl_cutoff": ["lrs", "an", "kl_cutoff"],
    "lrs+an+kl_stop": ["lrs", "an", "kl_stop"],
    "lrs+an+grad_clip": ["lrs", "an", "grad_clip"],
}
NORM = {"none": {"normalization": "none"}, "obs": {"normalization": "obs"}}
STUDIES = {  # study: (algo, arms, baseline)
    "td3_init": ("td3", {a: {"init": a} for a in INIT3}, {"init": "orthogonal"}),
    "sac_init": ("sac", {a: {"init": a} for a in INIT3}, {"init": "orthogonal"}),
    "trpo_init": ("trpo", {a: {"init": a} for a in ("lecun", "xavier", "orthogonal")}, {"init": "orthogonal"}),
    "td3_warmstart": (
        "td3",
        {f"{i}{w}": {"init": i, "algo.warmup_steps": w} for i in ("lecun", "orthogonal") for w in (0, 10000)},
        {"init": "orthogonal", "algo.warmup_steps": 0},
    ),
    "trpo_norm": ("trpo", NORM, {"normalization": "none"}),
    "td3_norm": ("td3", NORM, {"normalization": "none"}),
    "sac_norm": ("sac", NORM, {"normalization": "none"}),
    "ppo_adaptive": ("ppo", {k: {"adaptive": v} for k, v in ADAPTIVE.items()}, {"adaptive": "none"}),
    "ppo_adaptive_extra": ("ppo", {k: {"adaptive": v} for k, v in EXTRA.items()}, {"adaptive": "lrs+an"}),
}


def build_tree(root: Path, seeds: int, n_evals: int) -> int:
    for i, (study, (algo, arms, baseline)) in enumerate(STUDIES.items()):
        finals = {arm: 300.0 + 100.0 * j for j, arm in enumerate(arms)}
        kl = {arm: 0.005 * (j + 1) for j, arm in enumerate(arms)} if algo == "ppo" else None
        synthetic.make_study(
            root,
            study,
            arms,
            finals,
            envs=ENVS,
            seeds=range(seeds),
            algo=algo,
            n_evals=n_evals,
            eval_every=10_000,
            baseline=baseline,
            seed=i,
            kl=kl,
        )
    synthetic.make_study(
        root,
        "demo",
        {k: {"adaptive": v} for k, v in list(EXTRA.items())[:2]},
        {"lrs+an": 600.0, "lrs+an+kl_cutoff": 800.0},
        envs=ENVS[:1],
        n_evals=n_evals,
        eval_every=10_000,
        baseline={"adaptive": "lrs+an"},
    )
    return sum(1 for _ in root.glob("*/*/eval.csv"))


def timed(results: list, label: str, fn):
    start = time.perf_counter()
    value = fn()
    results.append((label, time.perf_counter() - start))
    return value


def analyse(runset, resamples: int) -> tuple[int, int]:
    """Curves, per-run scores, effect tables and aggregates of every study (timed by the caller)."""
    rows = 0
    for study in sorted(set(runset.runs["study"])):
        used = scores.select(runset, study=study)
        per_run = scores.run_scores(used)
        runs = runset.runs[runset.runs["study"] == study]
        arms = sorted(set(per_run["arm"]))
        baseline = effects.resolve_baseline(runs, runset.studies[study].get("baseline"), arms) or arms[0]
        rows += len(effects.effect_table(per_run, baseline, arms))
        matrix, _ = aggregate.score_dict(per_run, "final", arms=arms)
        aggregate.interval_estimates(matrix, "iqm", n_resamples=resamples)
        aggregate.improvement_estimates(matrix, [(a, baseline) for a in arms if a != baseline])
    return rows


def run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"{' '.join(command)} exited {done.returncode}:\n{done.stderr[-2000:]}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--evals", type=int, default=100)
    p.add_argument("--resamples", type=int, default=2000)
    p.add_argument("--keep", type=Path, default=None, help="build the tree here and keep it")
    p.add_argument("--jobs", type=int, default=None, help="the report's worker processes (default: its own)")
    args = p.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_analysis_")) if args.keep is None else args.keep
    root = tmp / "runs"
    results: list[tuple[str, float]] = []
    try:
        n_runs = timed(
            results, "write the synthetic tree (not analysis)", lambda: build_tree(root, args.seeds, args.evals)
        )
        timed(results, "load, no cache", lambda: load.load_runs(root, use_cache=False))
        timed(results, "load, cold (build + write Parquet cache)", lambda: load.load_runs(root))
        runset = timed(results, "load, cached", lambda: load.load_runs(root))
        timed(results, "completeness report", lambda: completeness.report_text(runset))
        timed(
            results,
            "curve summaries, all studies (t CI per step)",
            lambda: [
                scores.curve_summary(scores.select(runset, study=s), "return_mean")
                for s in sorted(set(runset.runs["study"]))
            ],
        )
        rows = timed(
            results, "scores + effect tables + aggregates, all studies", lambda: analyse(runset, args.resamples)
        )
        timed(
            results,
            "claims of analysis/claims.yaml (verdicts)",
            lambda: claims.evaluate(runset, *claims.load_claims(DEFAULT_CLAIMS)),
        )
        report = [sys.executable, "-m", "ablate_rl.analysis", "report", str(root), "--out", str(tmp / "report")]
        report += ["--quiet", "--resamples", str(args.resamples)] + (["--jobs", str(args.jobs)] if args.jobs else [])
        timed(results, "analysis report, a new output folder (a fresh process)", lambda: run(report))
        timed(results, "analysis report again, nothing changed (figures reused)", lambda: run(report))
        print(
            f"{n_runs} runs x {args.evals} evaluations = {len(runset.evals)} rows; "
            f"{rows} effect-table rows; {args.resamples} bootstrap resamples\n"
        )
        print("| step | seconds |\n|---|---:|")
        for label, seconds in results:
            print(f"| {label} | {seconds:.2f} |")
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
