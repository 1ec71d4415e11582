"""Across-task metrics in rliable's dict-in/dict-out shape, on scipy/numpy only.

A score dict maps an arm to a `[n_runs, n_tasks]` array of normalised scores (NaN where a
run is missing). Intervals come from a stratified bootstrap: runs are resampled within each
task, which is `scipy.stats.bootstrap` with one independent sample per task column.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import pandas as pd
from scipy import stats as sps

from .stats import CONFIDENCE, bootstrap_ci

#: dm_control's returns: rewards in [0, 1] over 1000 steps. The one source of the analysis's
#: default score range (recipes' `score_range`: band limits, the survivorship floor, normalisation).
DMC_RANGE = (0.0, 1000.0)


def normalize(scores, low: float = DMC_RANGE[0], high: float = DMC_RANGE[1]):
    """Min-max normalised scores (DMC returns lie in [0, 1000])."""
    return (np.asarray(scores, dtype=float) - low) / (high - low)


def normalised_label(score_range=DMC_RANGE, what: str = "return") -> str:
    """How a normalised score is made, in words: `normalised score (return / 1000)`."""
    low, high = (float(v) for v in score_range)
    shifted = what if low == 0 else f"({what} {'-' if low > 0 else '+'} {abs(low):g})"
    return f"normalised score ({shifted} / {high - low:g})"


def score_dict(
    frame: pd.DataFrame, value: str, arm: str = "arm", task: str = "env", score_range=DMC_RANGE, arms=None
) -> tuple[dict[str, np.ndarray], list[str]]:
    """`{arm: [n_runs, n_tasks]}` of normalised `value` (one row per run), and the task order."""
    tasks = sorted(frame[task].astype(str).unique())
    out = {}
    for name in arms if arms is not None else sorted(frame[arm].astype(str).unique()):
        sub = frame[frame[arm].astype(str) == name]
        columns = [normalize(sub.loc[sub[task].astype(str) == t, value], *score_range) for t in tasks]
        matrix = np.full((max((len(c) for c in columns), default=0), len(tasks)), np.nan)
        for j, col in enumerate(columns):
            matrix[: len(col), j] = col
        out[name] = matrix
    return out, tasks


def _columns(matrix) -> list[np.ndarray]:
    """The finite runs of each task of a `[n_runs, n_tasks]` matrix."""
    matrix = np.asarray(matrix, dtype=float)
    return [c[np.isfinite(c)] for c in matrix.T]


def iqm(scores, axis=None) -> float:
    """Interquartile mean: the mean of the middle 50% (`trim_mean(..., 0.25)`) of all scores."""
    return sps.trim_mean(scores, 0.25, axis=axis)


def _stratified(statistic: Callable) -> Callable:
    """Turn a statistic of pooled scores into one of per-task samples (batched on axis -1)."""

    def pooled(*columns, axis=-1):
        return statistic(np.concatenate(columns, axis=-1), axis=-1)

    return pooled


AGGREGATES = {
    "iqm": lambda x, axis=-1: iqm(x, axis=axis),
    "mean": lambda x, axis=-1: np.mean(x, axis=axis),
    "median": lambda x, axis=-1: np.median(x, axis=axis),
}


def interval_estimates(
    scores: Mapping[str, np.ndarray], aggregate="iqm", *, confidence=CONFIDENCE, n_resamples=2000, seed=0
) -> tuple[dict[str, float], dict[str, tuple[float, float]]]:
    """Point estimates and stratified-bootstrap percentile CIs of an aggregate per arm.

    `aggregate` is a name in `AGGREGATES` or a function `f(pooled_scores, axis)`.
    """
    statistic = _stratified(AGGREGATES[aggregate] if isinstance(aggregate, str) else aggregate)
    point, interval = {}, {}
    for arm, matrix in scores.items():
        columns = [c for c in _columns(matrix) if len(c)]
        if not columns:
            point[arm], interval[arm] = np.nan, (np.nan, np.nan)
            continue
        point[arm] = float(statistic(*columns))
        low, high = bootstrap_ci(
            tuple(columns),
            statistic,
            confidence=confidence,
            n_resamples=n_resamples,
            method="percentile",
            seed=seed,
            axis=-1,
        )
        interval[arm] = (float(low), float(high))
    return point, interval


def _improvement(x_columns, y_columns, axis=-1):
    """P(X > Y) per task (ties 1/2), averaged over tasks; works on batched samples."""
    per_task = []
    for x, y in zip(x_columns, y_columns):
        diff = x[..., :, None] - y[..., None, :]
        per_task.append(np.mean((diff > 0) + 0.5 * (diff == 0), axis=(-2, -1)))
    return np.mean(per_task, axis=0)


def probability_of_improvement(x, y) -> float:
    """P(X > Y) between two `[n_runs, n_tasks]` matrices: Mann-Whitney-style per task, ties
    counting 1/2, averaged over the tasks both arms have."""
    xs, ys = _columns(x), _columns(y)
    pairs = [(a, b) for a, b in zip(xs, ys) if len(a) and len(b)]
    return float(_improvement([a for a, _ in pairs], [b for _, b in pairs])) if pairs else np.nan


def improvement_interval(x_columns, y_columns, confidence=CONFIDENCE) -> tuple[float, float, float]:
    """P(X > Y) over tasks with a Wilson score interval at an effective sample size.

    Per task the variance of the Mann-Whitney estimate is DeLong's (placement values); the
    task average's variance V gives n_eff = p(1 - p) / V, capped by the number of pairs and
    (when V = 0 or p is 0 or 1) set to the tasks' mean group size times the tasks. The
    Wilson interval at n_eff stays inside [0, 1] and keeps its coverage near the bounds
    (benchmarks/calibration.py). Works on batched samples (leading axes).
    """
    p_tasks, v_tasks, n_tasks = [], [], []
    for x, y in zip(x_columns, y_columns):
        diff = x[..., :, None] - y[..., None, :]
        psi = (diff > 0) + 0.5 * (diff == 0)
        n, m = x.shape[-1], y.shape[-1]
        v10, v01 = psi.mean(axis=-1), psi.mean(axis=-2)
        var = (np.var(v10, axis=-1, ddof=1) / n if n > 1 else 0.0) + (
            np.var(v01, axis=-1, ddof=1) / m if m > 1 else 0.0
        )
        p_tasks.append(psi.mean(axis=(-2, -1)))
        v_tasks.append(var)
        n_tasks.append((n, m))
    k = len(p_tasks)
    p = np.mean(p_tasks, axis=0)
    v = np.sum(v_tasks, axis=0) / k**2
    pairs = sum(n * m for n, m in n_tasks)
    fallback = sum((n + m) / 2 for n, m in n_tasks)
    with np.errstate(divide="ignore", invalid="ignore"):
        n_eff = np.where((v > 0) & (p > 0) & (p < 1), p * (1 - p) / v, fallback)
    n_eff = np.minimum(n_eff, pairs)
    z = sps.norm.ppf(0.5 + confidence / 2)
    centre = (p + z**2 / (2 * n_eff)) / (1 + z**2 / n_eff)
    half = z / (1 + z**2 / n_eff) * np.sqrt(p * (1 - p) / n_eff + z**2 / (4 * n_eff**2))
    # The Wilson interval contains p; at p = 0 or 1 rounding can put a bound ~1e-17 past it.
    return p, np.clip(np.minimum(centre - half, p), 0, 1), np.clip(np.maximum(centre + half, p), 0, 1)


def improvement_estimates(
    scores: Mapping[str, np.ndarray], pairs, *, confidence=CONFIDENCE
) -> tuple[dict[tuple, float], dict[tuple, tuple[float, float]]]:
    """P(X > Y) with Wilson score intervals (`improvement_interval`) for each `(x, y)` arm pair."""
    point, interval = {}, {}
    for x, y in pairs:
        cols = [(a, b) for a, b in zip(_columns(scores[x]), _columns(scores[y])) if len(a) and len(b)]
        if not cols:
            point[(x, y)], interval[(x, y)] = np.nan, (np.nan, np.nan)
            continue
        p, low, high = improvement_interval([a for a, _ in cols], [b for _, b in cols], confidence)
        point[(x, y)], interval[(x, y)] = float(p), (float(low), float(high))
    return point, interval


def _profile(taus):
    taus = np.asarray(taus, dtype=float)

    def statistic(*columns, axis=-1):
        fractions = [np.mean(c[..., None, :] > taus[:, None], axis=-1) for c in columns]
        return np.moveaxis(np.mean(fractions, axis=0), -1, 0)  # outputs (taus) first

    return statistic


def performance_profiles(
    scores: Mapping[str, np.ndarray], taus, *, confidence=CONFIDENCE, n_resamples=2000, seed=0
) -> tuple[dict[str, np.ndarray], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Fraction of runs with score > τ (per task, averaged over tasks) for each τ, with
    stratified-bootstrap CIs: `({arm: array[len(taus)]}, {arm: (low, high)})`."""
    statistic = _profile(taus)
    point, interval = {}, {}
    for arm, matrix in scores.items():
        columns = [c for c in _columns(matrix) if len(c)]
        nan = np.full(len(taus), np.nan)
        if not columns:
            point[arm], interval[arm] = nan, (nan, nan)
            continue
        point[arm] = np.asarray(statistic(*columns), dtype=float).reshape(len(taus))
        low, high = bootstrap_ci(
            tuple(columns),
            statistic,
            confidence=confidence,
            n_resamples=n_resamples,
            method="percentile",
            seed=seed,
            axis=-1,
        )
        interval[arm] = (np.asarray(low, dtype=float), np.asarray(high, dtype=float))
    return point, interval
