"""Coverage and false-positive rate of the analysis' intervals, by simulation.

Planted null, +1 SD and +3 SD effects on 3 tasks, n seeds per arm and task, normal and
skewed (standardised lognormal) noise. For each cell: the coverage of the 95% interval of
the claim contrast (Welch t over tasks, `contrast.contrast`) and of the probability of
improvement (Wilson score at the DeLong effective n, `aggregate.improvement_interval`),
and how often each excludes the null value when the effect is null (false positives);
plus the coverage of a curve band (Student-t interval of one arm's mean at one step).

    python benchmarks/calibration.py [--reps 10000] [--out FILE.md]   # the table: docs/analysis.md, "Calibration"

Exit status 1 when a difference or probability interval misses its target
(coverage >= 94%, false-positive rate <= 5.5%).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy import stats

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from ablate_rl.analysis.aggregate import improvement_interval  # noqa: E402

COVERAGE_MIN = 0.94
FALSE_POSITIVE_MAX = 0.055
LOGNORMAL_MEAN, LOGNORMAL_SD = np.exp(0.5), np.sqrt((np.e - 1) * np.e)


def noise(kind: str, rng: np.random.Generator, shape) -> np.ndarray:
    """Unit-variance, zero-mean noise: `normal`, or `lognormal` (exp(N(0, 1)), standardised)."""
    z = rng.standard_normal(shape)
    return z if kind == "normal" else (np.exp(z) - LOGNORMAL_MEAN) / LOGNORMAL_SD


def true_improvement(kind: str, effect: float, rng: np.random.Generator, draws: int = 4_000_000) -> float:
    """P(X + effect > Y) for independent X, Y of the noise (closed form for normal noise)."""
    if kind == "normal":
        return float(stats.norm.cdf(effect / np.sqrt(2)))
    return float(np.mean(noise(kind, rng, draws) + effect > noise(kind, rng, draws)))


def welch_contrast(a: np.ndarray, b: np.ndarray, confidence: float = 0.95):
    """Vectorised `contrast.contrast` over the leading axis: arrays `[reps, tasks, n]`."""
    tasks = a.shape[1]
    va = a.var(axis=-1, ddof=1) / a.shape[-1] / tasks**2
    vb = b.var(axis=-1, ddof=1) / b.shape[-1] / tasks**2
    diff = (a.mean(axis=-1) - b.mean(axis=-1)).mean(axis=1)
    var = va.sum(axis=1) + vb.sum(axis=1)
    df = var**2 / ((va**2).sum(axis=1) / (a.shape[-1] - 1) + (vb**2).sum(axis=1) / (b.shape[-1] - 1))
    half = stats.t.ppf(0.5 + confidence / 2, df) * np.sqrt(var)
    return diff - half, diff + half


def mean_band(a: np.ndarray, confidence: float = 0.95):
    """Student-t interval of one arm's mean (the curve band at one step): `[reps, n]`."""
    n = a.shape[-1]
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * a.std(axis=-1, ddof=1) / np.sqrt(n)
    return a.mean(axis=-1) - half, a.mean(axis=-1) + half


def cell(kind: str, n: int, effect: float, reps: int, tasks: int, rng: np.random.Generator) -> dict:
    a = noise(kind, rng, (reps, tasks, n)) + effect
    b = noise(kind, rng, (reps, tasks, n))
    low, high = welch_contrast(a, b)
    p_true = true_improvement(kind, effect, rng)
    _, p_low, p_high = improvement_interval([a[:, t] for t in range(tasks)], [b[:, t] for t in range(tasks)])
    m_low, m_high = mean_band(a[:, 0])
    row = {
        "noise": kind,
        "n": n,
        "effect (SD)": effect,
        "diff coverage": float(np.mean((low <= effect) & (effect <= high))),
        "P(improvement)": p_true,
        "P coverage": float(np.mean((p_low <= p_true) & (p_true <= p_high))),
        "band coverage": float(np.mean((m_low <= effect) & (effect <= m_high))),
    }
    if effect == 0:
        row["diff false positives"] = float(np.mean((low > 0) | (high < 0)))
        row["P false positives"] = float(np.mean((p_low > 0.5) | (p_high < 0.5)))
    return row


def calibrate(reps: int = 10_000, tasks: int = 3, seeds=(5, 10), effects=(0.0, 1.0, 3.0), seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [
        cell(kind, n, effect, reps, tasks, rng) for kind in ("normal", "lognormal") for n in seeds for effect in effects
    ]


def failures(rows: list[dict]) -> list[str]:
    """Cells where a difference or probability interval misses its target."""
    out = []
    for r in rows:
        where = f"{r['noise']} n={r['n']} effect={r['effect (SD)']:g}"
        for key in ("diff coverage", "P coverage"):
            if r[key] < COVERAGE_MIN:
                out.append(f"{where}: {key} {r[key]:.3f} < {COVERAGE_MIN}")
        for key in ("diff false positives", "P false positives"):
            if key in r and r[key] > FALSE_POSITIVE_MAX:
                out.append(f"{where}: {key} {r[key]:.3f} > {FALSE_POSITIVE_MAX}")
    return out


def markdown(rows: list[dict], reps: int, tasks: int) -> str:
    cols = [
        "noise",
        "n",
        "effect (SD)",
        "diff coverage",
        "diff false positives",
        "P(improvement)",
        "P coverage",
        "P false positives",
        "band coverage",
    ]
    lines = [
        f"{reps} replications per row, {tasks} tasks, n seeds per arm and task, 95% intervals.",
        "",
        "| " + " | ".join(cols) + " |",
        "|" + "|".join(["---"] + ["---:"] * (len(cols) - 1)) + "|",
    ]
    for r in rows:
        cells = [r["noise"], str(r["n"]), f"{r['effect (SD)']:g}"]
        cells += [f"{r[c]:.3f}" if c in r else "" for c in cols[3:]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=10_000)
    p.add_argument("--tasks", type=int, default=3)
    p.add_argument("--out", type=Path, default=None, help="also write the Markdown table here")
    args = p.parse_args(argv)
    rows = calibrate(args.reps, args.tasks)
    table = markdown(rows, args.reps, args.tasks)
    print(table)
    if args.out:
        args.out.write_text(table)
    bad = failures(rows)
    for line in bad:
        print("MISSED", line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
