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
from scipy import stats as sps

from . import contrast as ct
from .effects import resolve_baseline
from .load import RunSet, load_train
from .outcomes import ENDED_BADLY, divergence, flags, left_out, run_outcomes
from .scores import KL_COLUMNS
from .stats import benjamini_hochberg, finite, holm

RETURN_METRICS = ("final", "auc", "auc_spread")
KL_METRICS = ("kl_mean", "kl_above", "kl_peak")
INITDIST_METRICS = ("action_sd", "edge_mass", "mass_at_limits", "mean_action_sd")
METRICS = (*RETURN_METRICS, *KL_METRICS, *INITDIST_METRICS)
VERDICTS = ("supported", "contradicted", "too small", "not significant", "not informative", "not run")
ORIGINS = ("paper", "project")
#: Minimum effects of the metrics whose unit is not derived from the score range or the KL target
#: (docs/analysis.md, "Minimum effects and margins").
FIXED_MIN_EFFECT = {
    "kl_above": 0.1,  # share of updates above the threshold: 10 percentage points
    "action_sd": 0.04,  # one histogram bin (50 bins over [-1, 1]): a smaller gap is not visible
    "mean_action_sd": 0.04,
    "edge_mass": 0.05,  # half what a uniform distribution puts in the edge band |a| > 0.9
    "mass_at_limits": 0.05,
}
DERIVED = {"final", "auc", "auc_spread", "kl_mean", "kl_peak"}
#: Metrics whose one-sample claims (against a constant) test the runs' geometric mean.
LOG_SCALE = ("kl_mean", "kl_peak")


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
    scope: str = "mean"  # each | some | mean (claims files must state it)
    scope_words: str | None = None  # the words of the quote that decide the scope
    min_effect: float | None = None  # minimum effect of interest; equivalence margin
    algo: str | None = None  # initdist metrics: which algorithm's CSV
    all_of: tuple = ()  # composite claim: every listed claim holds
    two_sd_of: str | None = None  # `paper`: the paper's "all effects > 2 SD" over its supported claims
    origin: str = "paper"  # paper | project (the project's own claims are counted apart)
    revised_after_results: str | None = None  # "<date>: what changed, why" (pre-registration)
    figure: str | None = None  # recipe name of the figure (default <study>_curves / _kl)
    note: str | None = None


@dataclass
class Settings:
    alpha: float = ct.ALPHA
    power: float = ct.POWER
    kl_threshold: float = 0.01
    score_range: tuple = (0.0, 1000.0)  # dm_control's returns
    return_fraction: float = 0.05  # final, auc: this share of the score range (auc_spread: half)
    kl_fraction: dict = field(default_factory=lambda: {"kl_mean": 0.25, "kl_peak": 1.0})  # of kl_threshold
    min_effect: dict = field(default_factory=lambda: dict(FIXED_MIN_EFFECT))
    initdist: str = "data/initdist_{algo}_policies.csv"  # relative to the output folder, then the repository
    resamples: int = 10_000  # initdist bootstrap

    def effect(self, metric: str) -> float:
        """The metric's minimum effect of interest (and equivalence margin), fixed before data."""
        span = float(self.score_range[1]) - float(self.score_range[0])
        if metric in ("final", "auc"):
            return self.return_fraction * span
        if metric == "auc_spread":  # a deviation: runs split Δ apart deviate Δ/2 from their median
            return self.return_fraction * span / 2
        if metric in self.kl_fraction:
            return self.kl_fraction[metric] * self.kl_threshold
        return float(self.min_effect.get(metric, 0.0))

    def margin(self, claim: Claim) -> float:
        return float(claim.min_effect) if claim.min_effect is not None else self.effect(claim.metric)


_CLAIM_FIELDS = {f.name for f in fields(Claim)}


def _words(text: str) -> str:
    return " ".join(text.replace("[...]", " ").lower().split())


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
    if claim.origin not in ORIGINS:
        raise ClaimError(f"{name}: origin={claim.origin!r}; allowed: {list(ORIGINS)}")
    if claim.scope not in ct.SCOPES:
        raise ClaimError(f"{name}: scope={claim.scope!r}; allowed: {list(ct.SCOPES)}")
    if claim.scope_words and _words(claim.scope_words) not in _words(claim.quote):
        raise ClaimError(f"{name}: scope_words={claim.scope_words!r} are not words of its quote")
    if claim.min_effect is not None and not (_is_number(claim.min_effect) and claim.min_effect > 0):
        raise ClaimError(f"{name}: min_effect={claim.min_effect!r}; allowed: a number > 0")
    if claim.two_sd_of not in (None, "paper"):
        raise ClaimError(f"{name}: two_sd_of={claim.two_sd_of!r}; allowed: ['paper']")
    if not claim.all_of and not claim.two_sd_of:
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


def _check_margins(claims: list[Claim], settings: Settings, where: str) -> None:
    """An equivalence or non-inferiority margin never exceeds the smallest minimum effect that a
    directional claim of the same study and metric calls a difference."""
    tested = [c for c in claims if not c.all_of and not c.two_sd_of]
    for c in tested:
        if c.expect not in ("equivalent", "not_less"):
            continue
        group = c.study or c.algo
        effects = [
            settings.margin(d)
            for d in tested
            if (d.study or d.algo) == group and d.metric == c.metric and d.expect in ct.DIRECTIONAL
        ]
        if effects and settings.margin(c) > min(effects):
            raise ClaimError(
                f"{where} ({c.id}): margin {settings.margin(c):g} exceeds the smallest minimum effect "
                f"{min(effects):g} of a directional {c.metric} claim of {group}"
            )


def parse_claims(data, where: str = "claims") -> tuple[list[Claim], Settings]:
    """Claims and settings of a parsed claims document (`{defaults: {...}, claims: [...]}`)."""
    if not isinstance(data, Mapping) or not isinstance(data.get("claims"), list):
        raise ClaimError(f"{where}: expected a mapping with a `claims:` list")
    defaults = dict(data.get("defaults") or {})
    unknown = set(defaults) - {f.name for f in fields(Settings)}
    if unknown:
        raise ClaimError(f"{where}: unknown default(s) {sorted(unknown)}")
    derived = sorted(set(defaults.get("min_effect") or {}) & DERIVED)
    if derived:
        raise ClaimError(
            f"{where}: min_effect of {derived} is derived (score_range x return_fraction, "
            "kl_threshold x kl_fraction); set those instead"
        )
    if "score_range" in defaults:
        defaults["score_range"] = tuple(defaults["score_range"])
    defaults["kl_fraction"] = {**Settings().kl_fraction, **(defaults.get("kl_fraction") or {})}
    settings = Settings(**{**defaults, "min_effect": {**FIXED_MIN_EFFECT, **(defaults.get("min_effect") or {})}})
    claims = [_claim(entry, f"{where}: claims[{i}]") for i, entry in enumerate(data["claims"])]
    ids = [c.id for c in claims]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ClaimError(f"{where}: duplicate claim ids {duplicates}")
    for c in claims:
        missing = [i for i in c.all_of if i not in ids]
        if missing:
            raise ClaimError(f"{where} ({c.id}): all_of names unknown claim(s) {missing}")
    _check_margins(claims, settings, where)
    return claims, settings


def load_claims(path) -> tuple[list[Claim], Settings]:
    """A claims file's claims. Each tested claim of a file states its scope and the words of
    its quote that decide it (the command line's one-off contrasts need not)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ClaimError(f"claims file {path}: {error}") from error
    if isinstance(data, Mapping) and isinstance(data.get("claims"), list):
        for i, entry in enumerate(data["claims"]):
            if isinstance(entry, Mapping) and entry.get("study") and not entry.get("all_of"):
                if "scope" not in entry or not entry.get("scope_words"):
                    raise ClaimError(f"{path}: claims[{i}] ({entry.get('id')}): `scope` and `scope_words` are required")
    return parse_claims(data, str(path))


# --- per-run values of a metric ---------------------------------------------------------------


def _kl_values(
    runset: RunSet, study: str, runs: pd.DataFrame, threshold: float, use_cache: bool, rule: str = "floor"
) -> pd.DataFrame:
    """Each run's mean, share above `threshold` and peak of its KL per update.

    The survivorship rule as for returns (docs/analysis.md): under `floor`, a diverged or failed
    run's non-finite KL values, and a run of those that ended before its first update, take the
    study's largest finite KL per update (the worst value seen), so that an arm that blows up
    early never looks calmer."""
    train, _ = load_train(runset, [study], columns=list(KL_COLUMNS), use_cache=use_cache)
    train = train[train["run"].isin(set(runs["run"]))]
    column = next((c for c in KL_COLUMNS if c in train and train[c].notna().any()), None)
    if column is None:
        return pd.DataFrame(columns=["run", "arm", "env"])
    kl = train[["run", "arm", "env", column]].copy()
    kl[column] = kl[column].astype(float)
    bad = set(runs.loc[runs["state"].isin(ENDED_BADLY), "run"]) if rule == "floor" else set()
    finite = np.isfinite(kl[column].to_numpy())
    worst = float(kl.loc[finite, column].max()) if finite.any() else np.nan
    is_bad = kl["run"].isin(bad).to_numpy()
    kl.loc[is_bad & ~finite, column] = worst
    kl = kl[np.isfinite(kl[column].to_numpy()) | is_bad]
    never = runs[runs["run"].isin(bad - set(kl["run"]))]
    if len(never):
        kl = pd.concat([kl, never[["run", "arm", "env"]].assign(**{column: worst})], ignore_index=True)
    kl = kl.dropna(subset=[column])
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
    """One row per run entering the statistics: `run, arm, env, value`, `state`, and (return
    metrics) `improvement`, the run's final score minus its first evaluation (the floor test).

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
            table = scored.assign(
                auc_spread=(scored["auc"] - median).abs(), improvement=scored["final"] - scored["initial"]
            )
        else:
            table = _kl_values(runset, study, scored, threshold, use_cache, rule)
            table["state"] = table["run"].map(dict(zip(scored["run"], scored["state"])))
            table["improvement"] = np.nan
        if memo is not None:
            memo[key] = table
    if metric not in table:
        return pd.DataFrame(columns=["run", "arm", "env", "value", "state", "improvement"])
    return table.assign(value=table[metric])[["run", "arm", "env", "value", "state", "improvement"]]


def _arm(runs: pd.DataFrame, spec, arms: list[str]) -> str | None:
    return resolve_baseline(runs, spec, arms) if spec is not None else None


def _fmt_arm(spec) -> str:
    if isinstance(spec, Mapping):
        return ", ".join(f"{k}={v}" for k, v in spec.items())
    return str(spec)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


# --- one claim ----------------------------------------------------------------------------------


def _empty_row(claim: Claim, reason: str) -> dict:
    composite = bool(claim.all_of or claim.two_sd_of)
    return {
        "id": claim.id,
        "origin": claim.origin,
        "section": claim.section,
        "study": claim.study or (claim.algo and f"initdist_{claim.algo}"),
        "a": _fmt_arm(claim.a) if claim.a is not None else "",
        "b": _fmt_arm(claim.b) if claim.b is not None else "",
        "metric": claim.metric if not composite else "",
        "expect": claim.expect if not composite else ("all_of" if claim.all_of else "two_sd"),
        "scope": claim.scope if not (composite or claim.algo) else "",  # initdist: no tasks
        "verdict": "not run",
        "reason": reason,
        "revised_after_results": claim.revised_after_results or "",
        "quote": claim.quote,
    }


def _samples(values: pd.DataFrame, arm: str, task: str, column: str = "value") -> np.ndarray:
    return values.loc[(values["arm"] == arm) & (values["env"] == task), column].to_numpy(float)


def task_contrasts(values: pd.DataFrame, a: str, b, tasks, log: bool = False) -> dict:
    """The contrast of arm `a` against arm `b` (or the number `b`) on each task where both have
    at least two runs; with `log`, a one-sample contrast is the geometric mean's (`RatioContrast`)
    wherever the values are positive."""
    out: dict = {}
    for t in tasks:
        x = _samples(values, a, t)
        if np.isfinite(x).sum() < 2:
            continue
        if _is_number(b):
            ratio = ct.log_contrast([x], float(b)) if log else None
            out[t] = ratio if ratio is not None else ct.contrast([x], constant=float(b))
            continue
        y = _samples(values, b, t)
        if np.isfinite(y).sum() >= 2:
            out[t] = ct.contrast([x], [y])
    return out


def evaluate_contrast(values: pd.DataFrame, a: str, b, tasks, log: bool = False) -> tuple:
    """The contrast of the mean over `tasks` of arm `a` against arm `b` (or the number `b`)."""
    used = list(task_contrasts(values, a, b, tasks))
    a_tasks = [_samples(values, a, t) for t in used]
    if _is_number(b):
        ratio = ct.log_contrast(a_tasks, float(b)) if log else None
        return (ratio if ratio is not None else ct.contrast(a_tasks, constant=float(b))), used
    return ct.contrast(a_tasks, [_samples(values, b, t) for t in used]), used


def leaves_initial_return(improvement, margin: float, alpha: float) -> bool:
    """Whether an arm's runs leave their initial return on a task: their mean improvement
    (final score - first evaluation) reaches `margin` and the one-sided t test of a mean
    improvement > 0 rejects at `alpha` (runs that all improve by the same amount count when
    that amount reaches the margin)."""
    x = finite(improvement)
    if len(x) < 2 or x.mean() < margin:
        return False
    if np.ptp(x) == 0:
        return True
    return bool(sps.ttest_1samp(x, 0.0, alternative="greater").pvalue < alpha)


def floor_tasks(values: pd.DataFrame, arms: list[str], tasks, margin: float, alpha: float) -> list[str]:
    """Tasks on which no arm leaves its initial return: they cannot support an equivalence or a
    non-inferiority (any two arms that both stay put are "equivalent")."""
    return [
        t
        for t in tasks
        if not any(leaves_initial_return(_samples(values, arm, t, "improvement"), margin, alpha) for arm in arms)
    ]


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
    b = claim.b if _is_number(claim.b) else _arm(runs, claim.b, arms)
    if a is None or b is None:
        which = claim.a if a is None else claim.b
        row["reason"] = f"arm {_fmt_arm(which)!r} not in study `{claim.study}` (arms: {arms})"
        return row
    study = cast(str, claim.study)  # a claim without a study has no runs (returned above)
    values = metric_values(runset, study, claim.metric, rule, settings.kl_threshold, use_cache, memo)
    present = sorted(values["env"].astype(str).unique())
    asked = [t for t in (claim.tasks or present) if t in present]
    margin = settings.margin(claim)
    row.update(a=a, b=b if isinstance(b, str) else f"{b:g}", min_effect=margin)
    log = claim.metric in LOG_SCALE  # one-sample claims on a positive, right-skewed metric
    contrasts = task_contrasts(values, a, b, asked, log)
    if not contrasts:
        row["reason"] = (
            f"no task with >= 2 runs in both arms (tasks asked: {list(claim.tasks or present)}, with data: {present})"
        )
        return row
    b_arm = None if _is_number(b) else cast(str, b)
    arms_used = [a] if b_arm is None else [a, b_arm]
    floors: list[str] = []
    if claim.expect in ("equivalent", "not_less") and claim.metric in ("final", "auc"):
        floors = floor_tasks(values, arms_used, list(contrasts), margin, settings.alpha)
    informative = [t for t in contrasts if t not in floors]
    used = list(contrasts)
    sub = values[values["arm"].isin(arms_used) & values["env"].isin(used)]
    arm_flags = flags(sub, "value", evals=runset.evals[runset.evals["run"].isin(set(sub["run"]))])
    counted = runs[runs["env"].isin(used) & ~runs["run"].astype(str).isin(left_out(runset))]  # as the statistics
    mean_c, _ = evaluate_contrast(values, a, b, informative or used, log)
    row.update(
        verdict="",
        reason="",
        two_sd=("" if mean_c.one_sample else f"{mean_c.two_sd}/{mean_c.tasks}"),
        n_a=sum(c.n_a for c in contrasts.values()),
        n_b=sum(c.n_b for c in contrasts.values()),
        min_n=min(min(c.n_a, c.n_b) if not c.one_sample else c.n_a for c in contrasts.values()),
        tasks=",".join(used),
        n_tasks=len(used),
        floor_tasks=",".join(floors),
        sd=mean_c.sd,
        mean_a=_task_mean(values, a, used),
        mean_b=float(cast(float, b)) if b_arm is None else _task_mean(values, b_arm, used),
        flags="; ".join(
            [
                *(f"{arm}: {f}" for arm in arms_used for f in arm_flags.get(arm, [])),
                *_failed_flags(counted, arms_used),
            ]
        ),
    )
    row.update(divergence(counted, a, b_arm))
    if claim.expect in ct.DIRECTIONAL and b_arm is not None:
        favoured, other = ("div_a", "div_b") if claim.expect == "greater" else ("div_b", "div_a")
        if row[favoured] > row[other]:  # the arm the claim favours diverged more: ranks too
            tested = informative or used
            a_t = [_samples(values, a, t) for t in tested]
            row["p_against_rank"] = ct.rank_against(
                a_t, [_samples(values, b_arm, t) for t in tested], claim.scope, claim.expect
            )
    if not informative:
        row.update(verdict="not informative", reason=f"no arm leaves its initial return on {', '.join(floors)}")
        return row
    decision = ct.decide({t: contrasts[t] for t in informative}, claim.scope, claim.expect, margin, mean_c)
    _put_decision(row, decision, {t: contrasts[t] for t in informative})
    if floors and claim.scope == "each":
        row["_floor_reason"] = f"no arm leaves its initial return on {', '.join(floors)}"
    elif floors:
        row["flags"] = "; ".join(filter(None, [row["flags"], f"left out (at the floor): {', '.join(floors)}"]))
    return row


def _put_decision(row: dict, decision: ct.Decision, contrasts: dict) -> None:
    shown = decision.shown
    low, high = shown.ci(1 - ct.ALPHA)
    row.update(
        diff=shown.diff,
        ci_low=low,
        ci_high=high,
        se=shown.se,
        df=shown.df,
        p=decision.p,
        p_against=decision.p_against,
        large_enough=decision.large_enough,
        decided_by=decision.decided_by,
        per_task="; ".join(f"{t}: {c.diff:+.4g} (p {decision.per_task[t][0]:.2g})" for t, c in contrasts.items()),
        _contrast=shown,
        _tasks_tested=len(contrasts),
    )


def _policy_values(claim: Claim, settings: Settings, search: list[Path]) -> tuple[dict, Path | None, str]:
    name = settings.initdist.format(algo=claim.algo)
    path = next((d / name for d in search if (d / name).is_file()), None)
    if path is None:
        return {}, None, f"no {name} (make figures writes it: python -m ablate_rl.tools.initdist)"
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as error:  # EmptyDataError is a ValueError
        return {}, path, f"{path.name}: unreadable ({type(error).__name__})"
    missing = [c for c in ("scheme", claim.metric) if c not in frame]
    if missing:
        return {}, path, f"{path.name} has no column {missing[0]!r} (written by an older initdist?)"
    values = pd.to_numeric(frame[claim.metric], errors="coerce")
    groups = values.groupby(frame["scheme"].astype(str))
    out = {s: finite(g.to_numpy(float)) for s, g in groups}
    short = sorted(s for s, v in out.items() if len(v) < 2)
    if short:
        return {}, path, f"{path.name}: fewer than 2 finite {claim.metric} values for {short}"
    return out, path, ""


def _initdist_row(claim: Claim, settings: Settings, search: list[Path]) -> dict:
    """A claim about the initial action distributions: a bootstrap contrast over the sampled
    policies (each policy one value of the metric), decided like any other claim."""
    row = _empty_row(claim, "")
    value, path, problem = _policy_values(claim, settings, search)
    if problem:
        row["reason"] = problem
        return row
    a, b = str(claim.a), claim.b
    missing = [s for s in (a, b) if not _is_number(s) and str(s) not in value]
    if missing:
        row["reason"] = f"scheme {missing[0]!r} not in {cast(Path, path).name} (has {sorted(value)})"
        return row
    margin = settings.margin(claim)
    if _is_number(b):
        c = ct.bootstrap_contrast(value[a], constant=float(cast(float, b)), resamples=settings.resamples)
    else:
        c = ct.bootstrap_contrast(value[a], value[str(b)], resamples=settings.resamples)
    task = "cartpole_swingup shapes"
    decision = ct.decide({task: c}, "each", claim.expect, margin)
    row.update(
        verdict="",
        a=a,
        b=f"{b:g}" if _is_number(b) else str(b),
        min_effect=margin,
        mean_a=float(np.mean(value[a])),
        mean_b=float(cast(float, b)) if _is_number(b) else float(np.mean(value[str(b)])),
        n_a=c.n_a,
        n_b=c.n_b,
        min_n=min(c.n_a, c.n_b) if c.n_b else c.n_a,
        sd=c.sd,
        tasks=task,
        n_tasks=1,
        data=settings.initdist.format(algo=claim.algo),  # as found in the search folders: no machine's path
    )
    _put_decision(row, decision, {task: c})
    row.update(decided_by="", _bootstrap=True)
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


def _verdict(p_adjusted: float, p_against: float, large_enough: bool, alpha: float, family: int) -> str:
    """supported: the claim's test rejects (adjusted) and, for a direction, the effect reaches
    the minimum; contradicted: the test against it rejects (Bonferroni over the family)."""
    if not np.isfinite(p_adjusted):
        return "not informative"
    if p_adjusted < alpha:
        return "supported" if large_enough else "too small"
    if np.isfinite(p_against) and min(1.0, p_against * family) < alpha:
        return "contradicted"
    return "not significant"


def _test_name(row: dict, claim: Claim, bootstrap: bool) -> str:
    if bootstrap:
        t = "bootstrap over policies"
    elif row.get("_ratio"):
        t = "one-sample t of log values (geometric mean; chosen after results)"
    else:
        t = "one-sample t" if _is_number(claim.b) else "Welch t"
    m = row["min_effect"]
    base = {
        "greater": f"{t} (two-sided), minimum effect {m:g}",
        "less": f"{t} (two-sided), minimum effect {m:g}",
        "equivalent": f"TOST ±{m:g} ({t})",
        "not_less": f"non-inferiority, margin {m:g} ({t})",
    }[claim.expect]
    if claim.metric in KL_METRICS:
        base += "; exact KL per update (chosen after results over the paper's in-sample approx_kl; docs/analysis.md)"
    return base


def adjust(rows: list[dict], claims: dict[str, Claim], settings: Settings) -> None:
    """Holm over the tested claims of each study (the verdict); Holm and Benjamini-Hochberg
    over every tested claim of the paper (shown beside it); family CI, verdict, seeds needed."""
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
            row["verdict"] = _verdict(row["p_holm"], row["p_against"], row["large_enough"], settings.alpha, m)
            rank = row.get("p_against_rank", np.nan)
            undecided = row["verdict"] in ("not significant", "too small")
            if undecided and np.isfinite(rank) and min(1.0, rank * m) < settings.alpha:
                row["verdict"] = "contradicted"  # divergence widened Welch's interval; the ranks did not move
                row["flags"] = "; ".join(filter(None, [row["flags"], "contradicted by the rank test (Mann-Whitney)"]))
            floor_reason = row.pop("_floor_reason", "")
            if floor_reason and row["verdict"] in ("supported", "too small", "not significant", "not informative"):
                row["verdict"], row["reason"] = "not informative", floor_reason
            elif row["verdict"] == "not informative":
                row["reason"] = "no variance within either arm on a task: the test is undefined"
            tasks, bootstrap = row.pop("_tasks_tested"), row.pop("_bootstrap", False)
            row["_ratio"] = isinstance(c, ct.RatioContrast)
            row["seeds_needed"] = (
                np.nan
                if bootstrap
                else _seeds_needed(c, claim, tasks, row["min_effect"], settings.alpha / m, settings.power)
            )
            row["test"] = _test_name(row, claim, bootstrap)
            row.pop("_ratio")
    paper = [r for r in rows if r.get("origin") == "paper" and np.isfinite(r.get("p", np.nan))]
    if paper:
        n = len(paper)
        for row, p_all, q_all in zip(paper, holm([r["p"] for r in paper]), benjamini_hochberg([r["p"] for r in paper])):
            row["p_holm_all"], row["q_bh_all"], row["family_all"] = float(p_all), float(q_all), n
            row["verdict_all"] = _verdict(float(p_all), row["p_against"], row["large_enough"], settings.alpha, n)
            if row["verdict"] == "not informative":
                row["verdict_all"] = "not informative"


def _seeds_needed(c, claim: Claim, tasks: int, effect: float, alpha: float, power: float) -> float:
    """Runs per arm and task for power `power` at `alpha` when the true effect is the stated
    minimum (a priori). each: every task is its own test; some: one task, at alpha / T."""
    if isinstance(c, ct.RatioContrast):  # planned on the log scale it is tested on
        effect, c = c.log_effect(effect), c.log
    if claim.scope == "mean":
        return ct.seeds_needed(c.tasks, effect, c.sd, claim.expect, alpha, power, c.one_sample)
    alpha = alpha / tasks if claim.scope == "some" else alpha
    return ct.seeds_needed(1, effect, c.sd, claim.expect, alpha, power, c.one_sample)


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
    elif "not informative" in verdicts:
        verdict = "not informative"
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


def _two_sd_row(claim: Claim, done: dict[str, dict]) -> dict:
    """The paper's "all observed effects have an effect size larger than two standard
    deviations" over its supported directional claims on runs: each such claim's tasks (under
    `each` every task, under `some` its deciding one, under `mean` every task averaged) must
    meet |diff| > 2 sqrt((s1² + s2²) / 2). Descriptive: a count, no test."""
    row = _empty_row(claim, "")
    held: list[str] = []
    failed: list[str] = []
    for r in done.values():
        if r.get("origin") != "paper" or r["verdict"] != "supported" or r.get("expect") not in ct.DIRECTIONAL:
            continue
        if not isinstance(r.get("two_sd"), str) or not r["two_sd"]:
            continue  # one-sample and initdist claims have no two arms of seeds
        k, n = (int(x) for x in r["two_sd"].split("/"))
        (held if (k >= 1 if r["scope"] == "some" else k == n) else failed).append(f"{r['id']} ({k}/{n})")
    if not held and not failed:
        row["reason"] = "no supported directional claim on runs"
        return row
    row.update(
        verdict="contradicted" if failed else "supported",
        test="count of supported effects meeting the paper's 2 SD criterion (descriptive, no test)",
        two_sd=f"{len(held)}/{len(held) + len(failed)}",
        reason="below 2 SD: " + ", ".join(failed) if failed else f"all {len(held)} meet it",
    )
    return row


COLUMNS = [
    "id",
    "origin",
    "section",
    "study",
    "a",
    "b",
    "metric",
    "expect",
    "scope",
    "verdict",
    "verdict_all",
    "diff",
    "ci_low",
    "ci_high",
    "ci_fam_low",
    "ci_fam_high",
    "decided_by",
    "per_task",
    "two_sd",
    "test",
    "p",
    "p_holm",
    "family",
    "p_holm_all",
    "q_bh_all",
    "family_all",
    "p_against",
    "p_against_rank",
    "large_enough",
    "seeds_needed",
    "min_effect",
    "n_a",
    "n_b",
    "min_n",
    "n_tasks",
    "tasks",
    "floor_tasks",
    "div_a",
    "ended_a",
    "div_b",
    "ended_b",
    "p_div",
    "flags",
    "reason",
    "revised_after_results",
    "mean_a",
    "mean_b",
    "se",
    "df",
    "sd",
    "quote",
    "data",
]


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
        if claim.all_of or claim.two_sd_of:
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
    for i, claim in enumerate(claims):
        if claim.two_sd_of:
            rows[i] = done[claim.id] = _two_sd_row(claim, done)
    frame = pd.DataFrame(rows)
    for col in COLUMNS:
        if col not in frame:
            frame[col] = np.nan
    return frame[COLUMNS]
