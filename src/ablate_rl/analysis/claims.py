"""The paper's claims as data (`analysis/claims.yaml`) and their verdicts on whatever runs exist.

A claim is a contrast of arm `a` against arm `b` (any two arms of a study, or a constant)
on one metric over a set of tasks, with an expected direction (`greater`, `less`), an
equivalence (`equivalent` within ±min_effect) or a non-inferiority (`not_less`). A claim
with `all_of` holds when every listed claim holds (intersection-union). Verdicts:
supported, contradicted, not significant (with the seeds a decision needs), not run.
The rules are in docs/analysis.md.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import cast

import numpy as np
import pandas as pd
import yaml

from . import contrast as ct
from .effects import resolve_baseline
from .load import RunSet, load_train
from .outcomes import divergence, flags, run_outcomes
from .scores import KL_COLUMNS
from .stats import holm

RETURN_METRICS = ("final", "auc", "auc_spread")
KL_METRICS = ("kl_mean", "kl_above", "kl_peak")
INITDIST_METRICS = ("action_sd", "mass_at_limits", "mean_action_sd")
METRICS = (*RETURN_METRICS, *KL_METRICS, *INITDIST_METRICS)
VERDICTS = ("supported", "contradicted", "not significant", "not run")
DEFAULT_MIN_EFFECT = {
    "final": 50.0,
    "auc": 50.0,
    "auc_spread": 25.0,
    "kl_mean": 0.005,
    "kl_above": 0.1,
    "kl_peak": 0.05,
    "action_sd": 0.0,
    "mass_at_limits": 0.0,
}


class ClaimError(ValueError):
    """A claims file that cannot be used (bad key, value or type)."""


@dataclass(frozen=True)
class Claim:
    id: str
    quote: str
    section: str
    study: str | None = None
    a: object = None  # arm label or {factor: value}
    b: object = None  # arm label, {factor: value}, or a number
    metric: str = "final"
    expect: str = "greater"
    tasks: tuple | None = None  # None: every task both arms have
    min_effect: float | None = None  # minimum effect of interest; equivalence margin
    algo: str | None = None  # initdist metrics: which algorithm's CSV
    all_of: tuple = ()  # composite claim: every listed claim holds
    figure: str | None = None  # recipe name of the figure (default <study>_curves / _kl)
    note: str | None = None


@dataclass
class Settings:
    alpha: float = ct.ALPHA
    power: float = ct.POWER
    kl_threshold: float = 0.01
    min_effect: dict = field(default_factory=lambda: dict(DEFAULT_MIN_EFFECT))
    initdist: str = "data/initdist_{algo}.csv"  # relative to the output folder, then the repository


_CLAIM_FIELDS = {f.name for f in fields(Claim)}


def _claim(entry, where: str) -> Claim:
    if not isinstance(entry, Mapping):
        raise ClaimError(f"{where}: expected a mapping, got {type(entry).__name__}")
    unknown = set(entry) - _CLAIM_FIELDS
    if unknown:
        raise ClaimError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_CLAIM_FIELDS)}")
    for key in ("id", "quote", "section"):
        if not entry.get(key):
            raise ClaimError(f"{where}: `{key}` is required")
    values = dict(entry)
    values["tasks"] = tuple(values["tasks"]) if values.get("tasks") not in (None, "all") else None
    values["all_of"] = tuple(values.get("all_of") or ())
    claim = Claim(**values)
    name = f"{where} ({claim.id})"
    if not claim.all_of:
        if claim.metric not in METRICS:
            raise ClaimError(f"{name}: metric={claim.metric!r}; allowed: {list(METRICS)}")
        if claim.expect not in ct.EXPECTATIONS:
            raise ClaimError(f"{name}: expect={claim.expect!r}; allowed: {list(ct.EXPECTATIONS)}")
        if claim.a is None or claim.b is None:
            raise ClaimError(f"{name}: `a` and `b` are required (arms, or a number for `b`)")
        if claim.metric in INITDIST_METRICS and not claim.algo:
            raise ClaimError(f"{name}: metric={claim.metric} needs `algo`")
        if claim.metric not in INITDIST_METRICS and not claim.study:
            raise ClaimError(f"{name}: metric={claim.metric} needs a `study`")
    return claim


def parse_claims(data, where: str = "claims") -> tuple[list[Claim], Settings]:
    """Claims and settings of a parsed claims document (`{defaults: {...}, claims: [...]}`)."""
    if not isinstance(data, Mapping) or not isinstance(data.get("claims"), list):
        raise ClaimError(f"{where}: expected a mapping with a `claims:` list")
    defaults = dict(data.get("defaults") or {})
    unknown = set(defaults) - {f.name for f in fields(Settings)}
    if unknown:
        raise ClaimError(f"{where}: unknown default(s) {sorted(unknown)}")
    settings = Settings(**{**defaults, "min_effect": {**DEFAULT_MIN_EFFECT, **defaults.get("min_effect", {})}})
    claims = [_claim(entry, f"{where}: claims[{i}]") for i, entry in enumerate(data["claims"])]
    ids = [c.id for c in claims]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ClaimError(f"{where}: duplicate claim ids {duplicates}")
    for c in claims:
        missing = [i for i in c.all_of if i not in ids]
        if missing:
            raise ClaimError(f"{where} ({c.id}): all_of names unknown claim(s) {missing}")
    return claims, settings


def load_claims(path) -> tuple[list[Claim], Settings]:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ClaimError(f"claims file {path}: {error}") from error
    return parse_claims(data, str(path))


# --- per-run values of a metric ---------------------------------------------------------------


def _kl_values(runset: RunSet, study: str, runs: pd.DataFrame, threshold: float, use_cache: bool) -> pd.DataFrame:
    train, _ = load_train(runset, [study], columns=list(KL_COLUMNS), use_cache=use_cache)
    train = train[train["run"].isin(set(runs["run"]))]
    column = next((c for c in KL_COLUMNS if c in train and train[c].notna().any()), None)
    if column is None:
        return pd.DataFrame(columns=["run", "arm", "env"])
    kl = train[["run", "arm", "env", column]].dropna()
    grouped = kl.groupby(["run", "arm", "env"], sort=False)[column]
    return pd.DataFrame(
        {
            "kl_mean": grouped.mean(),
            "kl_above": grouped.apply(lambda s: float((s > threshold).mean())),
            "kl_peak": grouped.max(),
        }
    ).reset_index()


def metric_values(
    runset: RunSet,
    study: str,
    metric: str,
    rule: str = "floor",
    threshold: float = 0.01,
    use_cache: bool = True,
    memo: dict | None = None,
) -> pd.DataFrame:
    """One row per run entering the statistics: `run, arm, env, value`, and `state`.

    `memo` (a dict) keeps each study's per-run table between calls: the return metrics come
    from one `run_outcomes`, the KL metrics from one read of the study's train.csv files.
    """
    family = "return" if metric in RETURN_METRICS else "kl"
    key = (study, family, rule, threshold)
    table = None if memo is None else memo.get(key)
    if table is None:
        scored = run_outcomes(runset, study, rule=rule)
        if family == "return":  # auc_spread: Brown-Forsythe's absolute deviation from the arm-task median
            median = scored.groupby(["arm", "env"])["auc"].transform("median")
            table = scored.assign(auc_spread=(scored["auc"] - median).abs())
        else:
            table = _kl_values(runset, study, scored, threshold, use_cache)
            table["state"] = table["run"].map(dict(zip(scored["run"], scored["state"])))
        if memo is not None:
            memo[key] = table
    if metric not in table:
        return pd.DataFrame(columns=["run", "arm", "env", "value", "state"])
    return table.assign(value=table[metric])[["run", "arm", "env", "value", "state"]]


def _arm(runs: pd.DataFrame, spec, arms: list[str]) -> str | None:
    return resolve_baseline(runs, spec, arms) if spec is not None else None


def _fmt_arm(spec) -> str:
    if isinstance(spec, Mapping):
        return ", ".join(f"{k}={v}" for k, v in spec.items())
    return str(spec)


# --- one claim ----------------------------------------------------------------------------------


def _empty_row(claim: Claim, reason: str) -> dict:
    return {
        "id": claim.id,
        "section": claim.section,
        "study": claim.study or (claim.algo and f"initdist_{claim.algo}"),
        "a": _fmt_arm(claim.a) if claim.a is not None else "",
        "b": _fmt_arm(claim.b) if claim.b is not None else "",
        "metric": claim.metric if not claim.all_of else "",
        "expect": claim.expect if not claim.all_of else "all_of",
        "verdict": "not run",
        "reason": reason,
        "quote": claim.quote,
    }


def evaluate_contrast(values: pd.DataFrame, a: str, b, tasks) -> tuple[ct.Contrast, list[str]]:
    """The contrast of arm `a` against arm `b` (or the number `b`) over `tasks`."""
    a_tasks = [values.loc[(values["arm"] == a) & (values["env"] == t), "value"].to_numpy(float) for t in tasks]
    if isinstance(b, (int, float)) and not isinstance(b, bool):
        used = [t for t, x in zip(tasks, a_tasks) if np.isfinite(x).sum() >= 2]
        return ct.contrast(a_tasks, constant=float(b)), used
    b_tasks = [values.loc[(values["arm"] == b) & (values["env"] == t), "value"].to_numpy(float) for t in tasks]
    used = [t for t, x, y in zip(tasks, a_tasks, b_tasks) if np.isfinite(x).sum() >= 2 and np.isfinite(y).sum() >= 2]
    return ct.contrast(a_tasks, b_tasks), used


def _initdist_row(claim: Claim, settings: Settings, search: list[Path]) -> dict:
    row = _empty_row(claim, "")
    path = next(
        (
            d / settings.initdist.format(algo=claim.algo)
            for d in search
            if (d / settings.initdist.format(algo=claim.algo)).is_file()
        ),
        None,
    )
    if path is None:
        row["reason"] = f"no {settings.initdist.format(algo=claim.algo)} (make figures writes it)"
        return row
    frame = pd.read_csv(path)
    value = {}
    for scheme, sub in frame.groupby(frame["scheme"].astype(str)):
        width = np.diff(sub["bin_center"].to_numpy(float)).mean() if len(sub) > 1 else 1.0
        p = sub["density"].to_numpy(float) * width
        p = p / p.sum() if p.sum() > 0 else p
        x = sub["bin_center"].to_numpy(float)
        mean = float(np.sum(p * x))
        value[scheme] = {
            "action_sd": float(np.sqrt(max(np.sum(p * x**2) - mean**2, 0.0))),
            "mass_at_limits": float(sub["mass_at_limits"].iloc[0]) if "mass_at_limits" in sub else np.nan,
            "mean_action_sd": float(sub["mean_action_std"].iloc[0]) if "mean_action_std" in sub else np.nan,
        }
    a, b = str(claim.a), str(claim.b)
    if a not in value or b not in value:
        row["reason"] = f"scheme {a if a not in value else b!r} not in {path.name} (has {sorted(value)})"
        return row
    diff = value[a][claim.metric] - value[b][claim.metric]
    holds = diff > 0 if claim.expect in ("greater", "not_less") else diff < 0 if claim.expect == "less" else diff == 0
    row.update(
        verdict="supported" if holds else "contradicted",
        reason="",
        diff=diff,
        mean_a=value[a][claim.metric],
        mean_b=value[b][claim.metric],
        tasks="cartpole_swingup shapes",
        test="computed (no sampling test: averaged over the policies in the CSV)",
        data=path.as_posix(),
    )
    return row


def evaluate_one(
    runset: RunSet,
    claim: Claim,
    settings: Settings,
    rule: str = "floor",
    use_cache: bool = True,
    memo: dict | None = None,
) -> dict:
    """The row of one non-composite, non-initdist claim before the Holm adjustment."""
    row = _empty_row(claim, "")
    runs = runset.runs[runset.runs["study"] == claim.study]
    if runs.empty:
        row["reason"] = f"study `{claim.study}`: no runs"
        return row
    arms = list(dict.fromkeys(runs["arm"].astype(str)))
    a = _arm(runs, claim.a, arms)
    b = claim.b if isinstance(claim.b, (int, float)) and not isinstance(claim.b, bool) else _arm(runs, claim.b, arms)
    if a is None or b is None:
        which = claim.a if a is None else claim.b
        row["reason"] = f"arm {_fmt_arm(which)!r} not in study `{claim.study}` (arms: {arms})"
        return row
    study = cast(str, claim.study)  # a claim without a study has no runs (returned above)
    values = metric_values(runset, study, claim.metric, rule, settings.kl_threshold, use_cache, memo)
    present = sorted(values["env"].astype(str).unique())
    tasks = [t for t in (claim.tasks or present) if t in present]
    margin = claim.min_effect if claim.min_effect is not None else settings.min_effect.get(claim.metric, 0.0)
    c, used = evaluate_contrast(values, a, b, tasks)
    row.update(a=a, b=b if isinstance(b, str) else f"{b:g}", min_effect=margin)
    if c.tasks == 0:
        row["reason"] = (
            f"no task with >= 2 runs in both arms (tasks asked: {list(claim.tasks or present)}, with data: {present})"
        )
        return row
    low, high = c.ci(1 - settings.alpha)
    b_arm = None if c.one_sample else cast(str, b)  # b is a number exactly when the contrast is one-sample
    arms_used = [a] if b_arm is None else [a, b_arm]
    sub = values[values["arm"].isin(arms_used) & values["env"].isin(used)]
    arm_flags = flags(sub, "value", evals=runset.evals[runset.evals["run"].isin(set(sub["run"]))])
    row.update(
        verdict="",
        reason="",
        diff=c.diff,
        ci_low=low,
        ci_high=high,
        se=c.se,
        df=c.df,
        two_sd=("" if c.one_sample else f"{c.two_sd}/{c.tasks}"),
        p=ct.test_p(c, claim.expect, margin),
        p_against=ct.against_p(c, claim.expect, margin),
        n_a=c.n_a,
        n_b=c.n_b,
        tasks=",".join(used),
        n_tasks=c.tasks,
        sd=c.sd,
        mean_a=_task_mean(values, a, used),
        mean_b=float(b) if b_arm is None else _task_mean(values, b_arm, used),
        flags="; ".join(
            [
                *(f"{arm}: {f}" for arm in arms_used for f in arm_flags.get(arm, [])),
                *_failed_flags(runs[runs["env"].isin(used)], arms_used),
            ]
        ),
        _contrast=c,
    )
    row.update(divergence(runs[runs["env"].isin(used)], a, b_arm))
    return row


def _failed_flags(runs: pd.DataFrame, arms: list[str]) -> list[str]:
    """A failed run is scored by the survivorship rule like a diverged one (docs/analysis.md),
    but it may be the machine's fault, not the arm's: say so where it enters a claim."""
    out = []
    for arm in arms:
        k = int(((runs["arm"].astype(str) == arm) & (runs["state"] == "failed")).sum())
        if k:
            out.append(f"{arm}: {k} failed run(s) scored at the floor (a relaunch retries them)")
    return out


def _task_mean(values: pd.DataFrame, arm: str, tasks) -> float:
    """The arm's mean over tasks of its per-task mean."""
    return float(np.mean([values.loc[(values["arm"] == arm) & (values["env"] == t), "value"].mean() for t in tasks]))


def _verdict(row: dict, expect: str, alpha: float, family: int) -> str:
    sign = np.sign(row["diff"])
    if expect in ("greater", "less"):
        if row["p_holm"] < alpha:
            return "supported" if sign == (1 if expect == "greater" else -1) else "contradicted"
        return "not significant"
    if row["p_holm"] < alpha:
        return "supported"
    if min(1.0, row["p_against"] * family) < alpha:
        return "contradicted"
    return "not significant"


def adjust(rows: list[dict], claims: dict[str, Claim], settings: Settings) -> None:
    """Holm over the tested claims of each study; family-level CI, verdict, seeds needed."""
    by_study: dict[str, list[dict]] = {}
    for row in rows:
        if "_contrast" in row:
            by_study.setdefault(row["study"], []).append(row)
    for family in by_study.values():
        m = len(family)
        adjusted = holm([r["p"] for r in family])
        for row, p_holm in zip(family, adjusted):
            claim, c = claims[row["id"]], row.pop("_contrast")
            row["p_holm"], row["family"] = float(p_holm), m
            row["ci_fam_low"], row["ci_fam_high"] = c.ci(1 - settings.alpha / m)
            row["verdict"] = _verdict(row, claim.expect, settings.alpha, m)
            row["seeds_needed"] = ct.seeds_needed(
                c.tasks, row["min_effect"], c.sd, claim.expect, settings.alpha / m, settings.power, c.one_sample
            )
            t = "one-sample t" if c.one_sample else "Welch t"
            row["test"] = {
                "greater": f"{t} (two-sided)",
                "less": f"{t} (two-sided)",
                "equivalent": f"TOST ±{row['min_effect']:g}",
                "not_less": f"non-inferiority (margin {row['min_effect']:g})",
            }[claim.expect]


def _composite(claim: Claim, done: dict[str, dict]) -> dict:
    row = _empty_row(claim, "")
    parts = [done[i] for i in claim.all_of]
    verdicts = [p["verdict"] for p in parts]
    if "contradicted" in verdicts:
        verdict = "contradicted"
    elif all(v == "supported" for v in verdicts):
        verdict = "supported"
    elif "not run" in verdicts:
        verdict = "not run"
    else:
        verdict = "not significant"
    studies = list(dict.fromkeys(str(p["study"]) for p in parts))
    row.update(
        study=",".join(studies),
        verdict=verdict,
        test=f"all of {len(parts)} claims (intersection-union)",
        reason="; ".join(f"{p['id']}: {p['verdict']}" for p in parts),
        seeds_needed=max(
            (p.get("seeds_needed", np.nan) for p in parts if p["verdict"] == "not significant"), default=np.nan
        ),
    )
    return row


def evaluate(
    runset: RunSet,
    claims: list[Claim],
    settings: Settings,
    *,
    rule: str = "floor",
    search: Sequence[Path] = (),
    use_cache: bool = True,
) -> pd.DataFrame:
    """One row per claim, in file order (composites after their parts are known)."""
    by_id = {c.id: c for c in claims}
    rows: list[dict | None] = []
    memo: dict = {}
    for claim in claims:
        if claim.all_of:
            rows.append(None)
        elif claim.metric in INITDIST_METRICS:
            rows.append(_initdist_row(claim, settings, list(search)))
        else:
            rows.append(evaluate_one(runset, claim, settings, rule, use_cache, memo))
    adjust([r for r in rows if r is not None], by_id, settings)
    done = {r["id"]: r for r in rows if r is not None}
    for i, claim in enumerate(claims):
        if claim.all_of:
            rows[i] = done[claim.id] = _composite(claim, done)
    frame = pd.DataFrame(rows)
    columns = [
        "id",
        "section",
        "study",
        "a",
        "b",
        "metric",
        "expect",
        "verdict",
        "diff",
        "ci_low",
        "ci_high",
        "ci_fam_low",
        "ci_fam_high",
        "two_sd",
        "test",
        "p",
        "p_holm",
        "family",
        "p_against",
        "seeds_needed",
        "min_effect",
        "n_a",
        "n_b",
        "n_tasks",
        "tasks",
        "div_a",
        "ended_a",
        "div_b",
        "ended_b",
        "p_div",
        "flags",
        "reason",
        "mean_a",
        "mean_b",
        "se",
        "df",
        "sd",
        "quote",
        "data",
    ]
    for col in columns:
        if col not in frame:
            frame[col] = np.nan
    return frame[columns]
