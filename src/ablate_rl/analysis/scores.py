"""From tidy per-step rows to numbers: per-run scores and per-step curve summaries."""

from __future__ import annotations

import warnings
from typing import cast

import numpy as np
import pandas as pd
from scipy import stats as sps

from .load import RunSet
from .stats import CONFIDENCE

#: The train.csv column a run's KL per update is read from: the first that a study's runs log.
#: ``kl`` is the exact KL of the policy before and after the update over the batch (PPO and TRPO
#: log it); PPO's ``approx_kl``, the paper's sample estimate on the same batch, is only the fallback:
#: measured on the very samples the update fitted, it runs low, below zero at times
#: (docs/analysis.md, "Metrics").
KL_COLUMNS = ("kl", "approx_kl")
RUN_KEYS = ["run", "study", "arm", "algo", "env", "seed"]


def select(runset: RunSet, frame: pd.DataFrame | None = None, states=("completed",), study=None) -> pd.DataFrame:
    """Rows of usable runs (complete logs) in `states`, optionally of one study."""
    runs = runset.runs
    keep = runs["usable"] & runs["state"].isin(list(states))
    if study is not None:
        keep &= runs["study"] == study
    frame = runset.evals if frame is None else frame
    return frame[frame["run"].isin(set(runs.loc[keep, "run"]))].reset_index(drop=True)


#: "Final" performance in every study: the mean of the run's last FINAL_LAST_K evaluations.
FINAL_LAST_K = 3


def last_k(n_evals, last_frac: float | None = None, k: int | None = None) -> np.ndarray:
    """Evaluations averaged for final performance: `k`, else the share `last_frac` of them,
    else FINAL_LAST_K; at least 1 and at most the run's evaluations."""
    n = np.asarray(n_evals)
    if k is None and last_frac is None:
        k = FINAL_LAST_K
    chosen = np.full(n.shape, k) if k is not None else np.floor(cast(float, last_frac) * n)
    return np.clip(chosen, 1, np.maximum(n, 1)).astype(int)


def run_scores(
    frame: pd.DataFrame, metric: str = "return_mean", last_frac: float | None = None, k: int | None = None
) -> pd.DataFrame:
    """One row per run: `final` (mean of the last k evaluations, `last_k`), `auc` (trapezoid
    over steps divided by the step span, i.e. the curve's time-average), `initial` (the first
    evaluation), plus `n_evals`."""
    keys = [c for c in RUN_KEYS if c in frame]
    rows = frame.loc[np.isfinite(frame[metric].to_numpy(dtype=float)), [*keys, "step", metric]]
    rows = rows.sort_values(["run", "step"], kind="stable")
    run = rows["run"].astype(str).to_numpy()
    step = rows["step"].to_numpy(dtype=float)
    value = rows[metric].to_numpy(dtype=float)
    starts = np.flatnonzero(np.r_[True, run[1:] != run[:-1]]) if len(run) else np.array([], dtype=int)
    counts = np.diff(np.r_[starts, len(run)])
    ends = starts + counts
    k_per_run = last_k(counts, last_frac, k)
    rank_from_end = np.repeat(ends, counts) - np.arange(len(run)) - 1
    in_tail = rank_from_end < np.repeat(k_per_run, counts)
    final = np.bincount(np.repeat(np.arange(len(starts)), counts), weights=value * in_tail, minlength=len(starts))
    final = final / k_per_run if len(starts) else final
    same_run = np.r_[False, run[1:] == run[:-1]]
    area = np.where(same_run, 0.5 * (value + np.r_[0.0, value[:-1]]) * (step - np.r_[0.0, step[:-1]]), 0.0)
    area = np.add.reduceat(area, starts) if len(starts) else area
    span = step[ends - 1] - step[starts] if len(starts) else step
    auc = np.where(span > 0, area / np.where(span > 0, span, 1), value[starts] if len(starts) else value)
    out = rows.iloc[starts][keys].reset_index(drop=True)
    return out.assign(final=final, auc=auc, initial=value[starts], n_evals=counts)


def curve_summary(
    frame: pd.DataFrame, metric: str, by=("arm", "env"), x: str = "step", confidence: float = CONFIDENCE
) -> pd.DataFrame:
    """Mean across runs at each `x` with a Student-t CI of the mean, per group of `by`.

    Runs missing some steps (still running, stopped short) enter only the steps they
    have; steps with one run get no interval. Columns: *by, x, mean, low, high, n.
    """
    out = []
    data = frame[[*by, "run", x, metric]].copy()
    data[metric] = data[metric].astype(float)
    for key, sub in data.groupby(list(by), observed=True, sort=True):
        matrix = sub.groupby(["run", x], observed=True)[metric].mean().unstack(x)
        values = matrix.to_numpy(dtype=float)
        n = np.isfinite(values).sum(axis=0)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(values, axis=0)
            half = sps.t.ppf(0.5 + confidence / 2, n - 1) * np.nanstd(values, axis=0, ddof=1) / np.sqrt(n)
        half = np.where(n >= 2, half, np.nan)
        key = key if isinstance(key, tuple) else (key,)
        part = pd.DataFrame(
            {x: matrix.columns.to_numpy(), "mean": mean, "low": mean - half, "high": mean + half, "n": n}
        )
        for name, value in zip(by, key):
            part.insert(list(by).index(name), name, value)
        out.append(part)
    columns = [*by, x, "mean", "low", "high", "n"]
    return pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=columns)


def regrid(frame: pd.DataFrame, metric: str, grid, x: str = "step") -> pd.DataFrame:
    """Each run's `metric` linearly interpolated onto the common `grid` (within the run's own
    first and last step, never extrapolated), so that every step averages the same runs."""
    grid = np.asarray(grid, dtype=float)
    parts = []
    for _, sub in frame.sort_values([x]).groupby("run", sort=False):
        steps, values = sub[x].to_numpy(float), sub[metric].to_numpy(float)
        inside = grid[(grid >= steps.min()) & (grid <= steps.max())]
        meta = sub.iloc[[0] * len(inside)].drop(columns=[x, metric]).reset_index(drop=True)
        parts.append(meta.assign(**{x: inside, metric: np.interp(inside, steps, values)}))
    return pd.concat(parts, ignore_index=True) if parts else frame.iloc[:0]
