"""Per-run scores under the survivorship rule, divergence rates, and data-quality flags.

The rule (docs/analysis.md, "No survivorship"): a run that ended `diverged` or `failed`
keeps the evaluations it made; every evaluation of the study's grid after its last one
scores the task's minimum (`floor`, 0 for dm_control). A run that ended before its first
evaluation therefore scores the floor throughout. `rule="drop"` (completed runs only) is
kept to show what the rule changes, never as the default.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats as sps

from .load import RunSet
from .quality import LEFT_OUT
from .scores import run_scores

RULES = ("floor", "drop")
ENDED_BADLY = ("diverged", "failed")
MIN_SEEDS = 3


def study_grid(evals: pd.DataFrame) -> np.ndarray:
    """The study's evaluation grid: the steps of its most common per-run grid."""
    if evals.empty:
        return np.array([], dtype=float)
    grids = evals.groupby("run", sort=False)["step"].apply(lambda s: tuple(np.sort(s.to_numpy(dtype=float))))
    return np.asarray(grids.value_counts().index[0], dtype=float)


def _padding(runs: pd.DataFrame, evals: pd.DataFrame, grid: np.ndarray, metric: str, floor: float) -> pd.DataFrame:
    """Floor-valued rows for the grid steps after the last evaluation of each run in `runs`."""
    # a plain mapping: looking a run up in a categorical index of few codes can overflow them
    last = {str(k): v for k, v in evals.groupby("run", observed=True)["step"].max().items()}
    rows = []
    for run in runs.itertuples(index=False):
        after = grid[grid > last.get(str(run.run), -np.inf)]
        if len(after) == 0 and str(run.run) not in last:
            after = np.array([0.0])
        rows.append(
            pd.DataFrame(
                {
                    "run": run.run,
                    "study": run.study,
                    "arm": run.arm,
                    "algo": run.algo,
                    "env": run.env,
                    "seed": run.seed,
                    "step": after,
                    metric: floor,
                }
            )
        )
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def left_out(runset: RunSet) -> set[str]:
    """Runs the loader leaves out of the statistics for a reason other than the non-finite
    returns a divergence writes (another budget, other evaluation steps, repeated steps): they
    stay out, diverged or not, rather than entering at the floor."""
    issues = runset.issues
    if issues.empty:
        return set()
    text = issues["issue"].astype(str)
    out = text.str.endswith(LEFT_OUT) & ~text.str.contains("non-finite return_mean")
    return set(issues.loc[out, "run"].astype(str))


def run_outcomes(
    runset: RunSet,
    study: str,
    metric: str = "return_mean",
    rule: str = "floor",
    floor: float = 0.0,
    last_frac: float | None = None,
    last_k: int | None = None,
    states=("completed",),
) -> pd.DataFrame:
    """One row per run of `study` that enters the statistics: `final`, `auc`, `state`, and
    `imputed` (how many grid evaluations the rule filled in)."""
    if rule not in RULES:
        raise ValueError(f"rule={rule!r}; allowed: {list(RULES)}")
    runs = runset.runs[runset.runs["study"] == study]
    good = runs[runs["usable"] & runs["state"].isin(list(states))]
    bad = (
        runs[runs["state"].isin(ENDED_BADLY) & ~runs["run"].isin(left_out(runset))]
        if rule == "floor"
        else runs.iloc[:0]
    )
    evals = runset.evals[runset.evals["run"].isin(set(good["run"]) | set(bad["run"]))]
    keep = ["run", "study", "arm", "algo", "env", "seed", "step", metric]
    evals = evals[[c for c in keep if c in evals]]
    grid = study_grid(evals[evals["run"].isin(set(good["run"]))]) if len(good) else study_grid(evals)
    pad = _padding(bad, evals, grid, metric, floor)
    frame = pd.concat([evals, pad], ignore_index=True) if len(pad) else evals
    if frame.empty:
        return pd.DataFrame(
            columns=["run", "arm", "env", "seed", "final", "auc", "initial", "n_evals", "state", "imputed"]
        )
    scored = run_scores(frame, metric, last_frac, last_k)
    scored["state"] = scored["run"].map(dict(zip(runs["run"], runs["state"])))
    imputed = pad.groupby("run").size() if len(pad) else pd.Series(dtype=int)
    scored["imputed"] = scored["run"].map(imputed).fillna(0).astype(int)
    return scored


def divergence(runs: pd.DataFrame, a: str, b: str | None = None) -> dict:
    """Share of ended runs (completed, diverged, failed) of arms `a` and `b` that diverged or
    failed, pooled over tasks, with the two-sided Fisher exact test between them."""
    ended = runs[runs["state"].isin(("completed", *ENDED_BADLY))]
    counts = {}
    for arm in (a, b):
        if arm is not None:
            sub = ended[ended["arm"].astype(str) == arm]
            counts[arm] = (int(sub["state"].isin(ENDED_BADLY).sum()), len(sub))
    out: dict[str, float] = {"div_a": counts[a][0], "ended_a": counts[a][1]}
    if b is not None:
        out.update(div_b=counts[b][0], ended_b=counts[b][1])
        (x, n), (y, m) = counts[a], counts[b]
        out["p_div"] = float(sps.fisher_exact([[x, n - x], [y, m - y]]).pvalue) if n and m else np.nan
    return out


def mixed_grids(evals: pd.DataFrame) -> list[str]:
    """Arms whose runs were evaluated at different steps (a shorter run's steps must be a
    prefix of the others')."""
    if evals.empty:
        return []
    grids = evals.groupby(["arm", "run"], sort=False)["step"].apply(lambda s: tuple(np.sort(s.to_numpy())))
    out = []
    for arm, arm_grids in grids.groupby(level=0):
        shortest = min(map(len, arm_grids))
        if len({g[:shortest] for g in arm_grids}) > 1:
            out.append(str(arm))
    return sorted(out)


def _curve_keys(evals: pd.DataFrame, runs, metric: str = "return_mean") -> dict[str, bytes]:
    """Each run's whole evaluation curve (steps and `metric`), as bytes to compare."""
    sub = evals[evals["run"].isin(set(runs))].sort_values(["run", "step"], kind="stable")
    return {
        str(run): curve.to_numpy(dtype=float).tobytes()
        for run, curve in sub.groupby("run", sort=False, observed=True)[["step", metric]]
    }


def _curves_identical(runs: pd.Series, keys: dict[str, bytes]) -> bool:
    """Whether these runs wrote the same evaluation curve, step for step (`keys`: `_curve_keys`)."""
    curves = [keys[r] for r in runs.astype(str) if r in keys]
    return len(curves) > 1 and len(set(curves)) == 1


def flags(
    per_run: pd.DataFrame, value: str, evals: pd.DataFrame | None = None, task: str = "env"
) -> dict[str, list[str]]:
    """`{arm: [flag, ...]}`: runs identical across seeds (a seeding bug's signature), fewer
    than MIN_SEEDS runs on a task, and runs of one arm on different evaluation grids.

    With `evals`, "identical" means the same whole evaluation curve: a score at its ceiling
    (1000 on cartpole_balance) or a KL never above its threshold is the same for every seed
    without any bug. Without them it falls back to the value itself."""
    out: dict[str, list[str]] = {}
    keys = _curve_keys(evals, per_run["run"]) if evals is not None else {}
    for (arm, env), sub in per_run.groupby(["arm", task], sort=True):
        x = sub[value].to_numpy(dtype=float)
        x = x[np.isfinite(x)]
        if len(x) < MIN_SEEDS:
            out.setdefault(str(arm), []).append(f"{len(x)} seed(s) on {env}")
            continue
        identical = _curves_identical(sub["run"], keys) if evals is not None else np.ptp(x) == 0
        if identical:
            out.setdefault(str(arm), []).append(f"identical across seeds on {env}")
    for arm in mixed_grids(evals) if evals is not None else []:
        out.setdefault(arm, []).append("mixed eval grids")
    return out
