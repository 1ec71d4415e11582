"""Effect-size tables: every arm against the study's baseline arm, per task and score
(any other pair: `claims` and the `contrast` command)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from . import contrast as ct
from . import stats
from .factors import normalize_value

SCORES = ("final", "auc")
COLUMNS = [
    "env",
    "score",
    "arm",
    "baseline",
    "n",
    "n_base",
    "mean",
    "mean_base",
    "diff",
    "ci_low",
    "ci_high",
    "hedges_g",
    "paper_sd",
    "two_sd",
    "p_welch",
    "p_welch_holm",
    "p_mw",
    "p_mw_holm",
    "seeds_needed",
]


def resolve_baseline(runs: pd.DataFrame, spec, arms: list[str]) -> str | None:
    """The arm named by `spec`: an arm label, or a `{factor: value}` mapping matched against
    the runs' factor columns (when several arms match, the most common one is chosen)."""
    if spec is None or (isinstance(spec, Mapping) and not spec):
        return None
    if not isinstance(spec, Mapping):
        return str(spec) if str(spec) in arms else None
    keep = pd.Series(True, index=runs.index)
    for key, value in spec.items():
        if key not in runs:
            return None
        keep &= runs[key].astype(str) == normalize_value(key, value)
    matching = runs.loc[keep, "arm"].astype(str)
    matching = matching[matching.isin(arms)]
    return matching.value_counts().index[0] if len(matching) else None


def compare(x, y, *, confidence=stats.CONFIDENCE, alpha=0.05, power=0.8, min_effect=50.0) -> dict:
    """All two-sample numbers for arm sample `x` against baseline sample `y`.

    The CI is Welch's t interval (it excludes 0 exactly when `p_welch` < 1 - confidence);
    `seeds_needed` is a priori: runs per arm for power `power` at `alpha` when the true
    difference is `min_effect` and the SD is the two arms' pooled SD.
    """
    x, y = stats.finite(x), stats.finite(y)
    c = ct.contrast([x], [y])
    low, high = c.ci(confidence)
    g = stats.hedges_g(x, y)
    sd = stats.paper_pooled_std(np.std(x, ddof=1), np.std(y, ddof=1)) if min(len(x), len(y)) > 1 else np.nan
    return {
        "n": len(x),
        "n_base": len(y),
        "mean": x.mean() if len(x) else np.nan,
        "mean_base": y.mean() if len(y) else np.nan,
        "diff": x.mean() - y.mean() if len(x) and len(y) else np.nan,
        "ci_low": float(low),
        "ci_high": float(high),
        "hedges_g": g,
        "paper_sd": sd,
        "two_sd": stats.two_sd_effect(x, y),
        "p_welch": stats.welch_p(x, y),
        "p_mw": stats.mann_whitney_p(x, y),
        "seeds_needed": ct.seeds_needed(1, min_effect, stats.pooled_std(x, y), "greater", alpha, power),
    }


def effect_table(
    scores: pd.DataFrame,
    baseline: str,
    arms: list[str] | None = None,
    task: str = "env",
    arm: str = "arm",
    score_columns=SCORES,
    **kw,
) -> pd.DataFrame:
    """One row per (task, score, arm != baseline) from a per-run score frame.

    Holm's correction runs over the rows of one score (final, auc: each a family of its own,
    since the two are near-duplicates), separately for Welch and for Mann-Whitney.
    """
    arms = arms or sorted(scores[arm].astype(str).unique())
    rows = []
    for env in sorted(scores[task].astype(str).unique()):
        sub = scores[scores[task].astype(str) == env]
        base = sub[sub[arm].astype(str) == baseline]
        for score in score_columns:
            for name in arms:
                if name == baseline:
                    continue
                other = sub[sub[arm].astype(str) == name]
                rows.append(
                    {
                        "env": env,
                        "score": score,
                        "arm": name,
                        "baseline": baseline,
                        **compare(other[score], base[score], **kw),
                    }
                )
    table = pd.DataFrame(rows, columns=COLUMNS)
    for score in score_columns:
        family = table["score"] == score
        table.loc[family, "p_welch_holm"] = stats.holm(table.loc[family, "p_welch"])
        table.loc[family, "p_mw_holm"] = stats.holm(table.loc[family, "p_mw"])
    return table.rename(columns={"env": task}) if task != "env" else table
