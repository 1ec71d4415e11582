"""What the KL-driven techniques do per update, from the train.csv/eval.csv of PPO runs.

    python benchmarks/kl_stop.py RUNS_DIR/STUDY [--out docs/figures/kl_stop] [--threshold 0.01]

One row per arm (adaptive techniques, plus ``scope`` for kl_stop) in a Markdown table on
stdout: seeds, updates, share of updates stopped, policy epochs done (of ``algo.epochs``), the
exact KL after each update (mean, median, 90th percentile), the KL estimate that fired the stop
and the exact KL of the updates that stopped,
for kl_cutoff the share of minibatches with a non-zero penalty (overall, and in updates whose
exact KL after the update stayed below the threshold), and the final evaluation return. With
``--out``, ``kl_stop.png``/``.pdf``: policy epochs and exact KL per update, mean over seeds.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from ablate_rl.analysis.tables import to_markdown  # noqa: E402
from ablate_rl.logger import log_path  # noqa: E402


def arm(run: Path) -> str:
    cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    adaptive = cfg.get("adaptive") or {}
    label = "+".join(adaptive) or "none"
    if "kl_stop" in adaptive:
        label += f" (scope={adaptive['kl_stop'].get('scope', 'minibatch')})"
    return label


def load(study: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    train, evals = [], []
    for run in sorted(p.parent for p in study.glob("*/status.json")):
        status = yaml.safe_load((run / "status.json").read_text())
        if status.get("state") != "completed":
            continue
        seed = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())["seed"]
        for frame, name in ((train, "train.csv"), (evals, "eval.csv")):
            frame.append(pd.read_csv(log_path(run / name)).assign(arm=arm(run), seed=seed))  # or .gz
    return pd.concat(train, ignore_index=True), pd.concat(evals, ignore_index=True)


def summary(train: pd.DataFrame, evals: pd.DataFrame, threshold: float) -> pd.DataFrame:
    rows = []
    for name, t in train.groupby("arm", sort=False):
        final = evals[evals.arm == name].sort_values("step").groupby("seed").return_mean.last()
        row = {
            "arm": name,
            "seeds": t.seed.nunique(),
            "updates": len(t),
            "stopped": t.kl_stopped.mean(),
            "epochs mean": t.epochs.mean(),
            "epochs median": t.epochs.median(),
            "KL mean": t.kl.mean(),
            "KL median": t.kl.median(),
            "KL p90": t.kl.quantile(0.9),
        }
        row["estimate at stop"] = t.kl_stop_value.mean() if "kl_stop_value" in t else float("nan")
        row["KL in stopped updates"] = t.kl[t.kl_stopped == 1].mean()
        if "kl_cutoff_active" in t:
            row["penalty on"] = t.kl_cutoff_active.mean()
            row["penalty on, KL < thr"] = t.kl_cutoff_active[t.kl < threshold].mean()
        row["final return"] = f"{final.mean():.0f} ± {final.std(ddof=1) if len(final) > 1 else 0:.0f}"
        rows.append(row)
    return pd.DataFrame(rows)


def plot(train: pd.DataFrame, out: Path, threshold: float) -> None:
    out.mkdir(parents=True, exist_ok=True)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for name, t in train.groupby("arm", sort=False):
        mean = t.groupby("step")[["epochs", "kl"]].mean()
        top.plot(mean.index, mean.epochs, label=name, lw=1)
        bottom.plot(mean.index, mean.kl, label=name, lw=1)
    bottom.axhline(threshold, ls="--", c="k", lw=0.8, label=f"threshold {threshold}")
    top.set_ylabel("policy epochs per update")
    bottom.set_ylabel("exact KL after update")
    bottom.set_xlabel("env steps")
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(out / f"kl_stop.{ext}", dpi=120)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("study", type=Path, help="a study folder: RUN_ROOT/STUDY")
    p.add_argument("--out", type=Path, help="folder for the figure")
    p.add_argument("--threshold", type=float, default=0.01)
    args = p.parse_args(argv)
    train, evals = load(args.study)
    print(to_markdown(summary(train, evals, args.threshold)), end="")
    if args.out:
        plot(train, args.out, args.threshold)


if __name__ == "__main__":
    main()
