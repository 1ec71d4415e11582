"""The marginal analysis of a random design (``ablate_rl.launch.design``; docs/designs.md).

Per task, each configuration scores the mean over its seeds of its runs' final performance (the
survivorship rule of ``outcomes.run_outcomes``). From those configuration scores:

* per choice and value, the distribution over the configurations that use the value: its mean and
  its ``PERCENTILE``-th percentile (numpy's linear interpolation), each with a 95% percentile
  bootstrap CI that resamples configurations and, within each, its seeds;
* main effects: the least-squares regression of configuration scores on every choice at once
  (one-hot columns, reference level = the study's default; a number drawn on a scale enters as one
  column scaled to its range, so its coefficient is the change across the range), t CIs per
  coefficient and one F-test per choice, Holm-adjusted over the choices;
* two-way interactions: each pair's product columns added to the main-effects model on its own,
  where that model is estimable (full rank, at least ``MIN_DF`` residual degrees of freedom), with
  its F-test (Holm over the estimable pairs) and the design's power to find an interaction of the
  minimum effect of interest (``claims.Settings.effect("final")``) in its least precise column.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import cast

import numpy as np
import pandas as pd
from scipy import stats as sps

from . import outcomes, plots
from .claims import Settings
from .contrast import ALPHA
from .factors import adaptive_label, normalize_value
from .stats import CONFIDENCE, holm
from .tables import to_markdown, write_table

PERCENTILE = 90  # What Matters reads a high percentile: with tens of configurations, the 90th
MIN_DF = 3  # residual degrees of freedom a fitted model needs for its variance
SCALES = ("log_uniform", "uniform")
BINS = 4  # a number drawn on a scale is shown in this many quantile bins
KINDS = ("group", "switch", "values", *SCALES)


class DesignError(ValueError):
    """study.json's ``design`` cannot be read (the report says why)."""


@dataclass(frozen=True)
class Choice:
    key: str
    kind: str
    values: tuple
    reference: object

    @property
    def scale(self) -> bool:
        return self.kind in SCALES

    @property
    def levels(self) -> list[str]:
        return [str(v) for v in self.values]

    def position(self, value: float) -> float:
        """A scale choice's column value: where ``value`` lies across the range, the reference at 0."""
        low, high = (float(v) for v in self.values)
        f = np.log10 if self.kind == "log_uniform" else (lambda x: x)
        return float((f(value) - f(float(cast(float, self.reference)))) / (f(high) - f(low)))


def read_design(study_json: dict) -> list[Choice]:
    """The choices of study.json's ``design`` (``design.Design.as_json``), or ``DesignError``."""
    design = study_json.get("design")
    if not isinstance(design, dict) or design.get("kind") != "random":
        raise DesignError("study.json has no random design")
    choices = design.get("choices")
    if not isinstance(choices, list) or not choices:
        raise DesignError("study.json: design.choices is not a non-empty list")
    out = []
    for i, c in enumerate(choices):
        ok = isinstance(c, dict) and isinstance(c.get("key"), str) and c.get("kind") in KINDS
        ok = ok and isinstance(c.get("values"), list) and len(c["values"]) >= 1
        if ok and c["kind"] in SCALES:
            ok = len(c["values"]) == 2 and all(isinstance(v, (int, float)) for v in [*c["values"], c.get("reference")])
        if not ok:
            raise DesignError(f"study.json: design.choices[{i}] is not {{key, kind, values, reference}}")
        out.append(Choice(c["key"], c["kind"], tuple(c["values"]), c.get("reference")))
    return out


# -- per-run and per-configuration scores ----------------------------------------------------------
def _values(runs: pd.DataFrame, choice: Choice) -> pd.Series:
    """Each run's value of ``choice`` (a string; a float for a scale; NaN/None where not readable)."""
    if choice.kind == "switch":
        name = choice.key.split(".", 1)[1]
        column = runs["adaptive"] if "adaptive" in runs else pd.Series("none", index=runs.index)
        return column.map(lambda v: "on" if name in adaptive_label(v).split("+") else "off")
    if choice.key not in runs:
        return pd.Series(None, index=runs.index, dtype=object)
    if choice.scale:
        return pd.to_numeric(runs[choice.key], errors="coerce")
    return runs[choice.key].map(lambda v: normalize_value(choice.key, v))


def run_table(runset, study: str, choices: list[Choice], states=("completed",)) -> tuple[pd.DataFrame, list[str]]:
    """One row per run that enters the statistics: env, seed, final, and one column per choice;
    runs whose values lie outside the design are left out (a note says how many)."""
    scored = outcomes.run_outcomes(runset, study, "return_mean", "floor", 0.0, None, None, states)
    runs = runset.runs.set_index("run").loc[scored["run"]].reset_index() if len(scored) else runset.runs.iloc[:0]
    table = scored[["run", "env", "seed", "final"]].reset_index(drop=True)
    inside = pd.Series(True, index=table.index)
    for c in choices:
        values = _values(runs, c).reset_index(drop=True)
        table[c.key] = values
        if c.scale:
            low, high = (float(v) for v in c.values)
            inside &= values.between(low * (1 - 1e-9), high * (1 + 1e-9))
        else:
            inside &= values.astype(str).isin(c.levels)
    notes = []
    if (~inside).any():
        notes.append(f"{int((~inside).sum())} run(s) whose values lie outside the design's choices: left out")
    return table[inside].reset_index(drop=True), notes


def config_table(runs: pd.DataFrame, choices: list[Choice]) -> pd.DataFrame:
    """One row per (env, configuration): its choice values, ``score`` (mean over seeds), ``seeds``
    and ``scores`` (the seeds' finals, for the bootstrap)."""
    keys = [c.key for c in choices]
    grouped = runs.groupby(["env", *keys], sort=True, dropna=False)["final"]
    frame = grouped.agg(score="mean", seeds="size").reset_index()
    frame["scores"] = pd.Series([np.asarray(g, dtype=float) for _, g in grouped], dtype=object)
    return frame


# -- the marginal distributions --------------------------------------------------------------------
def resample(scores: list[np.ndarray], n_resamples: int, rng: np.random.Generator) -> np.ndarray:
    """``[n_resamples, configurations]`` configuration means: configurations drawn with replacement,
    then within each its seeds drawn with replacement."""
    n = np.array([len(s) for s in scores])
    matrix = np.full((len(scores), n.max()), np.nan)
    for i, s in enumerate(scores):
        matrix[i, : len(s)] = s
    pick = rng.integers(len(scores), size=(n_resamples, len(scores)))
    counts = n[pick]
    seeds = (rng.random((*pick.shape, n.max())) * counts[..., None]).astype(int)
    drawn = matrix[pick[..., None], seeds]
    used = np.arange(n.max()) < counts[..., None]
    return np.where(used, drawn, 0.0).sum(axis=-1) / counts


def _ci(boot: np.ndarray) -> tuple[float, float]:
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(boot, [tail, 100 - tail])
    return float(low), float(high)


def _levels(configs: pd.DataFrame, choice: Choice) -> list[tuple[str, pd.Series]]:
    """(label, mask) per value of ``choice``; a scale's values in ``BINS`` quantile bins."""
    values = configs[choice.key]
    if not choice.scale:
        return [(level, values.astype(str) == level) for level in choice.levels]
    edges = np.unique(np.quantile(values.to_numpy(dtype=float), np.linspace(0, 1, BINS + 1)))
    bins = np.clip(np.searchsorted(edges, values.to_numpy(dtype=float), side="right") - 1, 0, len(edges) - 2)
    return [
        (f"{edges[b]:.3g}–{edges[b + 1]:.3g}", pd.Series(bins == b, index=values.index)) for b in range(len(edges) - 1)
    ]


def marginals(configs: pd.DataFrame, choices: list[Choice], n_resamples: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Per env, choice and value: configurations, runs, mean and ``PERCENTILE``-th percentile of the
    configuration scores, each with its bootstrap CI (``resample``)."""
    rows = []
    rng = np.random.default_rng(seed)
    for env, part in configs.groupby("env", sort=True):
        for c in choices:
            for level, mask in _levels(part, c):
                sub = part[mask.to_numpy()]
                score = sub["score"].to_numpy(dtype=float)
                row = {"env": env, "choice": c.key, "value": level, "reference": level == str(c.reference)}
                row |= {"configs": len(sub), "runs": int(sub["seeds"].sum())}
                row |= {"mean": np.mean(score) if len(score) else np.nan, "mean_low": np.nan, "mean_high": np.nan}
                row |= {f"p{PERCENTILE}": np.percentile(score, PERCENTILE) if len(score) else np.nan}
                row |= {f"p{PERCENTILE}_low": np.nan, f"p{PERCENTILE}_high": np.nan}
                if len(sub) >= 2:
                    boot = resample(list(sub["scores"]), n_resamples, rng)
                    row["mean_low"], row["mean_high"] = _ci(boot.mean(axis=1))
                    row[f"p{PERCENTILE}_low"], row[f"p{PERCENTILE}_high"] = _ci(np.percentile(boot, PERCENTILE, axis=1))
                rows.append(row)
    return pd.DataFrame(rows)


# -- the regression --------------------------------------------------------------------------------
@dataclass
class Fit:
    beta: np.ndarray
    cov: np.ndarray  # sigma² (X'X)^-1
    df: int  # residual degrees of freedom
    sigma2: float
    rank_ok: bool


def columns_of(configs: pd.DataFrame, choice: Choice) -> tuple[np.ndarray, list[str]]:
    """The design-matrix columns of one choice and their labels (the value each contrasts with the
    reference; a scale's one column: its range)."""
    if choice.scale:
        x = configs[choice.key].to_numpy(dtype=float)
        return np.array([choice.position(v) for v in x])[:, None], [f"{choice.values[0]:g}→{choice.values[1]:g}"]
    others = [level for level in choice.levels if level != str(choice.reference)]
    values = configs[choice.key].astype(str).to_numpy()
    return np.stack([values == level for level in others], axis=1).astype(float), others


def design_matrix(configs: pd.DataFrame, choices: list[Choice]) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Intercept, then each choice's columns; labels ``(choice, value)``."""
    blocks, labels = [np.ones((len(configs), 1))], [("(intercept)", "")]
    for c in choices:
        x, names = columns_of(configs, c)
        blocks.append(x)
        labels += [(c.key, n) for n in names]
    return np.hstack(blocks), labels


def ols(x: np.ndarray, y: np.ndarray) -> Fit:
    """Least squares (``numpy.linalg.lstsq``) with the classical covariance of the coefficients."""
    beta, _, rank, _ = np.linalg.lstsq(x, y, rcond=None)
    df = len(y) - x.shape[1]
    rank_ok = rank == x.shape[1] and df >= MIN_DF
    residual = y - x @ beta
    sigma2 = float(residual @ residual / df) if df > 0 else np.nan
    cov = sigma2 * np.linalg.pinv(x.T @ x)
    return Fit(beta, cov, df, sigma2, bool(rank_ok))


def wald_f(fit: Fit, idx: list[int]) -> tuple[float, float]:
    """F statistic and p-value of the hypothesis that the coefficients ``idx`` are all 0."""
    b = fit.beta[idx]
    f = float(b @ np.linalg.solve(fit.cov[np.ix_(idx, idx)], b) / len(idx))
    return f, float(sps.f.sf(f, len(idx), fit.df))


def t_power(effect: float, se: float, df: int, alpha: float = ALPHA) -> float:
    """Power of a two-sided t-test at ``alpha`` of one coefficient whose true value is ``effect``."""
    crit = sps.t.ppf(1 - alpha / 2, df)
    nc = abs(effect) / se
    return float(sps.nct.sf(crit, df, nc) + sps.nct.cdf(-crit, df, nc))


def _block(labels: list[tuple[str, str]], key: str) -> list[int]:
    return [i for i, (k, _) in enumerate(labels) if k == key]


def main_effects(
    configs: pd.DataFrame, choices: list[Choice], min_effect: float
) -> tuple[pd.DataFrame, pd.DataFrame, Fit | None]:
    """(coefficients, ranking, fit) of one task's configurations; empty frames when the model is not
    estimable (fewer configurations than coefficients plus ``MIN_DF``, or collinear values)."""
    x, labels = design_matrix(configs, choices)
    y = configs["score"].to_numpy(dtype=float)
    fit = ols(x, y)
    if not fit.rank_ok:
        return pd.DataFrame(), pd.DataFrame(), None
    se = np.sqrt(np.diag(fit.cov))
    t = sps.t.ppf(0.5 + CONFIDENCE / 2, fit.df)
    coef = pd.DataFrame(
        {
            "choice": [k for k, _ in labels],
            "value": [v for _, v in labels],
            "coef": fit.beta,
            "se": se,
            "ci_low": fit.beta - t * se,
            "ci_high": fit.beta + t * se,
            "p": 2 * sps.t.sf(np.abs(fit.beta / se), fit.df),
        }
    )
    rows = []
    for c in choices:
        idx = _block(labels, c.key)
        f, p = wald_f(fit, idx)
        effects = np.r_[0.0, fit.beta[idx]]  # the reference level, then each other value
        names = [str(c.reference) if not c.scale else f"{c.values[0]:g}", *[labels[i][1] for i in idx]]
        best, worst = int(np.argmax(effects)), int(np.argmin(effects))
        contrast = np.zeros(len(fit.beta))
        if best:
            contrast[idx[best - 1]] += 1
        if worst:
            contrast[idx[worst - 1]] -= 1
        signed = len(idx) == 1
        effect = float(fit.beta[idx[0]]) if signed else float(effects[best] - effects[worst])
        half = t * float(np.sqrt(contrast @ fit.cov @ contrast))
        rows.append(
            {
                "choice": c.key,
                "values": len(c.values) if not c.scale else "range",
                "reference": c.reference,
                "best": names[best].split("→")[-1] if c.scale and best else names[best],
                "effect": effect,
                "ci_low": effect - half,
                "ci_high": effect + half,
                "F": f,
                "df": f"{len(idx)}, {fit.df}",
                "p": p,
                "power": min(t_power(min_effect, s, fit.df) for s in se[idx]),
            }
        )
    ranking = pd.DataFrame(rows)
    ranking["p_holm"] = holm(ranking["p"])
    ranking["significant"] = ranking["p_holm"] <= ALPHA
    ranking = ranking.reindex(ranking["effect"].abs().sort_values(ascending=False, kind="stable").index)
    ranking.insert(0, "rank", range(1, len(ranking) + 1))
    return coef, ranking.reset_index(drop=True), fit


def interactions(configs: pd.DataFrame, choices: list[Choice], main: Fit | None, min_effect: float) -> pd.DataFrame:
    """Each pair of choices: whether its interaction is estimable here, its F-test (Holm over the
    estimable pairs) and the power to find an interaction of ``min_effect`` in its least precise
    column, at the main-effects model's residual variance."""
    x, _ = design_matrix(configs, choices)
    y = configs["score"].to_numpy(dtype=float)
    rows = []
    for a, b in itertools.combinations(choices, 2):
        xa, _ = columns_of(configs, a)
        xb, _ = columns_of(configs, b)
        product = np.stack([xa[:, i] * xb[:, j] for i in range(xa.shape[1]) for j in range(xb.shape[1])], axis=1)
        keep = product.any(axis=0)
        product = product[:, keep]
        row = {"pair": f"{a.key} × {b.key}", "columns": int(product.shape[1]), "estimable": False}
        full = np.hstack([x, product]) if product.size else x
        fit = ols(full, y) if product.size else None
        if main is None or fit is None or not fit.rank_ok or not keep.all():
            why = "the main-effects model is not estimable" if main is None else "too few configurations or collinear"
            why = why if fit is None or keep.all() else "a combination of values is never drawn"
            rows.append(row | {"why_not": why})
            continue
        idx = list(range(x.shape[1], full.shape[1]))
        f, p = wald_f(fit, idx)
        unit = np.sqrt(np.diag(np.linalg.pinv(full.T @ full))[idx])
        power = min(t_power(min_effect, float(np.sqrt(main.sigma2) * u), fit.df) for u in unit)
        rows.append(row | {"estimable": True, "F": f, "df": f"{len(idx)}, {fit.df}", "p": p, "power": power})
    frame = pd.DataFrame(rows)
    if frame.empty:
        return frame
    for column in ("F", "df", "p", "power", "why_not"):
        if column not in frame:
            frame[column] = np.nan
    frame["p_holm"] = holm(frame["p"].to_numpy(dtype=float))
    frame["significant"] = frame["p_holm"] <= ALPHA
    order = frame.sort_values(["estimable", "p"], ascending=[False, True], kind="stable").index
    return frame.loc[
        order, ["pair", "estimable", "columns", "F", "df", "p", "p_holm", "significant", "power", "why_not"]
    ]


# -- the figure ------------------------------------------------------------------------------------
def plot_marginals(
    table: pd.DataFrame, configs: pd.DataFrame, choices: list[Choice], ranking: pd.DataFrame, title: str, caption: str
):
    """What-Matters-style panels, one per choice: each configuration's score (dots), the mean
    (circles) and the high percentile (diamonds) of each value, with their CIs."""
    fig, axes = plots.facet_axes(len(choices), ncols=4, size=(3.4, 3.0))
    p_holm = dict(zip(ranking["choice"], ranking["p_holm"])) if len(ranking) else {}
    rng = np.random.default_rng(0)
    handles: dict[str, object] = {}
    for ax, c in zip(axes, choices):
        rows = table[table["choice"] == c.key].reset_index(drop=True)
        for i, (level, mask) in enumerate(_levels(configs, c)):
            score = configs.loc[mask.to_numpy(), "score"].to_numpy(dtype=float)
            dots = ax.scatter(i + rng.uniform(-0.18, 0.18, len(score)), score, s=9, color="0.6", alpha=0.7, lw=0)
            handles.setdefault("configuration (mean over seeds)", dots)
            row = rows[rows["value"] == level]
            if row.empty:
                continue
            for offset, stat, colour, marker, name in (
                (-0.12, "mean", plots.COLOURS[0], "o", "mean over configurations"),
                (0.12, f"p{PERCENTILE}", plots.COLOURS[1], "D", f"{PERCENTILE}th percentile"),
            ):
                point, low, high = (float(row[k].iloc[0]) for k in (stat, f"{stat}_low", f"{stat}_high"))
                err = [[point - low], [high - point]] if np.isfinite(low) and np.isfinite(high) else None
                h = ax.errorbar(i + offset, point, yerr=err, fmt=marker, color=colour, capsize=3, ms=5, lw=1.4)
                handles.setdefault(name, h)
        labels = [lv + (" (ref)" if lv == str(c.reference) else "") for lv, _ in _levels(configs, c)]
        ax.set_xticks(
            range(len(labels)),
            labels,
            rotation=30 if len(labels) > 2 else 0,
            ha="right" if len(labels) > 2 else "center",
            fontsize=8,
        )
        p = p_holm.get(c.key)
        mark = "" if p is None or not np.isfinite(p) else f"\np_holm={p:.2g}" + (" *" if p <= ALPHA else "")
        ax.set_title(c.key + mark, fontsize=9)
        ax.set_ylabel("final return")
        ax.grid(alpha=0.3, axis="y")
    return plots._finish(fig, axes, (list(handles.values()), list(handles)), title, caption)


# -- against the one-factor studies -----------------------------------------------------------------
def _arm_values(runs: pd.DataFrame) -> pd.DataFrame:
    """Per run: algo, init, normalization and the set of adaptive techniques."""
    out = pd.DataFrame({"run": runs["run"], "study": runs["study"], "arm": runs["arm"].astype(str)})
    for key in ("algo", "init", "normalization"):
        out[key] = runs[key].astype(str) if key in runs else "?"
    techniques = runs["adaptive"] if "adaptive" in runs else pd.Series("none", index=runs.index)
    out["techniques"] = techniques.map(lambda v: frozenset(adaptive_label(v).split("+")) - {"none"})
    return out


def _pairs(arms: pd.DataFrame, choice: Choice) -> list[tuple[str, str, str]]:
    """(value, arm with it, arm without it) for the arms of one study that differ in ``choice`` alone:
    a technique added to an otherwise equal arm, or a group option against the choice's reference."""
    found = []
    rows = arms.drop_duplicates("arm").to_dict("records")
    for a, b in itertools.permutations(rows, 2):
        same = a["algo"] == b["algo"]
        if choice.kind == "switch":
            name = choice.key.split(".", 1)[1]
            same = same and a["init"] == b["init"] and a["normalization"] == b["normalization"]
            if same and a["techniques"] == b["techniques"] | {name} and name not in b["techniques"]:
                found.append(("on", a["arm"], b["arm"]))
        elif choice.kind == "group" and choice.key in ("init", "normalization"):
            other = "normalization" if choice.key == "init" else "init"
            same = same and a[other] == b[other] and a["techniques"] == b["techniques"]
            if same and a[choice.key] in choice.levels and b[choice.key] == str(choice.reference) != a[choice.key]:
                found.append((a[choice.key], a["arm"], b["arm"]))
    return found


def one_factor(runset, study: str, choices: list[Choice], coef: pd.DataFrame, env: str, states) -> pd.DataFrame:
    """The design's main effect of each value next to the same contrast in every other study of the
    runs folder that varies that choice alone on ``env`` with the design's algorithm (its arm with the
    value against its arm without, Welch 95% CI): where they agree and where they do not. The design's
    effect is averaged over the other choices' draws; a one-factor contrast holds them at one setting."""
    runs = runset.runs
    mine = runs[runs["study"] == study]
    algos = set(mine["algo"].astype(str)) if "algo" in mine else set()
    rows = []
    for other in sorted(set(runs["study"].astype(str)) - {study} - set(design_studies(runset))):
        arms = _arm_values(runs[runs["study"] == other])
        arms = arms[arms["algo"].isin(algos)]
        if arms.empty:
            continue
        scored = None
        for c in choices:
            for value, with_it, without in _pairs(arms, c):
                if scored is None:
                    scored = outcomes.run_outcomes(runset, other, "return_mean", "floor", 0.0, None, None, states)
                    scored = scored[scored["env"].astype(str) == env]
                x = scored.loc[scored["arm"].astype(str) == with_it, "final"]
                y = scored.loc[scored["arm"].astype(str) == without, "final"]
                if len(x) < 2 or len(y) < 2:
                    continue
                d = coef[(coef["choice"] == c.key) & (coef["value"] == value)]
                test = sps.ttest_ind(x, y, equal_var=False)
                low, high = test.confidence_interval(CONFIDENCE)
                design = d.iloc[0] if len(d) else None
                rows.append(
                    {
                        "env": env,
                        "choice": c.key,
                        "value": value,
                        "study": other,
                        "arm": with_it,
                        "vs": without,
                        "n": f"{len(x)}, {len(y)}",
                        "diff": float(x.mean() - y.mean()),
                        "ci_low": float(low),
                        "ci_high": float(high),
                        "design_effect": design["coef"] if design is not None else np.nan,
                        "design_low": design["ci_low"] if design is not None else np.nan,
                        "design_high": design["ci_high"] if design is not None else np.nan,
                    }
                )
    frame = pd.DataFrame(rows)
    if frame.empty:
        return frame
    overlap = (frame["ci_low"] <= frame["design_high"]) & (frame["design_low"] <= frame["ci_high"])
    sign = lambda lo, hi: np.sign(lo.clip(lower=0)) + np.sign(hi.clip(upper=0))  # noqa: E731  (0: CI spans 0)
    frame["same_verdict"] = sign(frame["ci_low"], frame["ci_high"]) == sign(frame["design_low"], frame["design_high"])
    frame["cis_overlap"] = overlap
    return frame


# -- the artefact ----------------------------------------------------------------------------------
def is_design(runset, study: str) -> bool:
    return isinstance((runset.studies.get(study) or {}).get("design"), dict)


def design_studies(runset) -> list[str]:
    return sorted(s for s in runset.studies if is_design(runset, s))


CAPTION = (
    "Dots: each configuration's final return (mean over its seeds); circles: the mean over the "
    "configurations with that value, diamonds: their {p}th percentile; bars: 95% percentile-bootstrap "
    "CIs (configurations, then seeds within each, resampled). p_holm: the choice's F-test in the "
    "regression of configuration scores on every choice, Holm-adjusted over the choices; * at {alpha}."
)


def analyse(runset, study: str, out_dir, n_resamples: int = 2000, states=("completed",)):
    """Every file of one design study's marginal analysis; returns (files, markdown, notes)."""
    from pathlib import Path

    out_dir = Path(out_dir)
    choices = read_design(runset.studies[study])
    runs, notes = run_table(runset, study, choices, states)
    if runs.empty:
        return [], "", notes + [f"study `{study}`: no usable runs in states {list(states)}"]
    configs = config_table(runs, choices)
    min_effect = Settings().effect("final")
    table = marginals(configs, choices, n_resamples)
    files, parts, coefs, ranks, pairs, versus = [], [], [], [], [], []
    caption = CAPTION.format(p=PERCENTILE, alpha=ALPHA)
    for env, part in configs.groupby("env", sort=True):
        part = part.reset_index(drop=True)
        coef, ranking, fit = main_effects(part, choices, min_effect)
        inter = interactions(part, choices, fit, min_effect)
        if fit is None:
            notes.append(
                f"{env}: {len(part)} configurations: too few for the regression on every choice "
                f"(its {design_matrix(part, choices)[0].shape[1]} coefficients + {MIN_DF}); marginals only"
            )
        if len(coef):
            versus.append(one_factor(runset, study, choices, coef, str(env), states))
        coefs.append(coef.assign(env=env))
        ranks.append(ranking.assign(env=env))
        pairs.append(inter.assign(env=env))
        title = f"{study}: what matters on {env} ({len(part)} configurations, {int(part['seeds'].sum())} runs)"
        fig = plot_marginals(table[table["env"] == env], part, choices, ranking, title, caption)
        files += plots.save_figure(fig, out_dir, f"{study}_marginal_{env}")
        if len(ranking):
            shown = ranking
            parts.append(
                f"**{env}**: choices ranked by effect size (final return; Holm over choices)\n\n" + to_markdown(shown)
            )
        estimable = inter[inter["estimable"]] if len(inter) else inter
        parts.append(
            f"**{env}**: {len(estimable)} of {len(inter)} two-way interactions estimable"
            + (
                f"; significant after Holm: {', '.join(estimable.loc[estimable['significant'], 'pair']) or 'none'}"
                if len(estimable)
                else ""
            )
        )
    name = f"{study}_marginal"
    files += write_table(table, out_dir, name, caption=f"{study}: marginal distributions per choice and value")
    compared = [f for f in versus if len(f)]
    if compared:
        table_vs = pd.concat(compared, ignore_index=True)
        parts.append(
            "Against the one-factor studies of the runs folder (same_verdict: both CIs exclude 0 on the same "
            "side, or both include it)\n\n" + to_markdown(table_vs)
        )
    for suffix, frames in (
        ("effects", coefs),
        ("ranking", ranks),
        ("interactions", pairs),
        ("vs_one_factor", versus),
    ):
        frame = (
            pd.concat([f for f in frames if len(f)], ignore_index=True)
            if any(len(f) for f in frames)
            else pd.DataFrame()
        )
        if len(frame):
            files += write_table(frame, out_dir, f"{name}_{suffix}", caption=f"{study}: {suffix}")
    notes += [
        caption,
        f"effect: the coefficient (a choice of two values, or a scale across its range) or the spread "
        f"best minus worst value (more values; its CI is not adjusted for choosing that pair), in final "
        f"return; power: of the t-test at {ALPHA} for an effect of {min_effect:g} in the choice's least "
        f"precise column; interactions: Holm over the estimable pairs",
    ]
    return files, "\n\n".join(parts), notes


def build(ctx, study: str):
    """The marginal analysis of one design study as a report artefact (``artefacts.Artefact``); a
    study.json whose design cannot be read gives a note, not an error."""
    from .artefacts import Artefact
    from .recipes import Recipe

    recipe = Recipe(
        name=f"{study}_marginal",
        kind="marginal",
        study=study,
        title=f"{study}: marginal analysis of a random design",
        caption="Per choice and value, across the configurations drawn (docs/designs.md).",
    )
    try:
        files, markdown, notes = analyse(ctx.runset, study, ctx.out_dir, ctx.n_resamples, ctx.states)
    except DesignError as error:
        return Artefact(recipe, notes=[f"study `{study}`: {error}"])
    return Artefact(recipe, files, markdown=markdown, notes=notes)


def build_all(ctx, studies=None) -> list:
    """``build`` of every design study of the runs folder (of ``studies`` only, when given); one that
    raises becomes a failed artefact, as a failed recipe does."""
    import sys
    import traceback

    from .artefacts import Artefact

    out = []
    for study in design_studies(ctx.runset):
        if studies and study not in studies:
            continue
        try:
            out.append(build(ctx, study))
        except Exception as error:  # one broken analysis must not cost the report
            print(f"error: the marginal analysis of {study} failed:", file=sys.stderr)
            traceback.print_exc()
            from .recipes import Recipe

            recipe = Recipe(name=f"{study}_marginal", kind="marginal", study=study)
            out.append(Artefact(recipe, notes=[f"failed: {type(error).__name__}: {error}"], failed=True))
    return out
