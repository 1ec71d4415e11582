"""Build one recipe into its files: a figure (PNG + PDF) or a table (CSV, Markdown, LaTeX)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
import pandas as pd
import yaml

from ablate_rl.logger import atomic_write_text

from . import aggregate, outcomes, plots, scores
from .contrast import ALPHA
from .effects import effect_table, resolve_baseline
from .factors import lookup
from .load import RunSet, load_train
from .load import _Loader as YAML_LOADER
from .recipes import Recipe
from .scores import KL_COLUMNS
from .tables import to_markdown, write_table

EFFECT_SHOWN = [
    "env",
    "score",
    "arm",
    "n",
    "n_base",
    "mean",
    "mean_base",
    "diff",
    "ci_low",
    "ci_high",
    "hedges_g",
    "two_sd_sig",
    "p_welch_holm",
    "p_mw_holm",
    "seeds_needed",
    "diverged",
    "diverged_base",
    "failed",
    "failed_base",
    "flags",
]


#: eval.csv columns that lie in the task's return range (the recipe's `score_range`), and their
#: names on an axis
RETURN_METRICS = {
    "return_mean": "evaluation return",
    "return_min": "lowest evaluation return",
    "return_max": "highest evaluation return",
}
#: train.csv's KL columns (`scores.KL_COLUMNS`) in words, and the range each can take: the exact
#: KL is never negative; the sample estimate `approx_kl` can be
KL_WORDS = {"kl": ("KL", (0.0, None)), "approx_kl": ("approximate KL", None)}
#: The KL limits a run trains under, read from its config: the adaptive techniques with a KL hook
#: (`adaptive.<name>.threshold`; tests check the names against the technique registry, which the
#: analysis does not import: it imports torch), and TRPO's trust region (`algo.max_kl`).
KL_TECHNIQUES = {"kl_stop": "KL-stopping threshold", "kl_cutoff": "KL-cutoff threshold"}
ALGO_KL_LIMITS = {"max_kl": "trust region (max KL)"}


class MissingData(Exception):
    """The recipe's study or data file is not there (reported, never fatal)."""


@dataclass
class Context:
    runset: RunSet
    out_dir: Path
    states: tuple = ("completed",)
    base_dir: Path = Path(".")  # where relative `data` paths are also looked up
    n_resamples: int = 2000
    use_cache: bool = True


@dataclass
class Artefact:
    recipe: Recipe
    files: list[Path] = field(default_factory=list)
    markdown: str = ""  # table shown in report.md
    notes: list[str] = field(default_factory=list)
    failed: bool = False  # its builder raised (the notes say what); the CLI exits non-zero


def arm_order(ctx: Context, recipe: Recipe, present) -> list[str]:
    """Arms of the recipe (its `arms`, else study.json's job order, else sorted)."""
    present = [str(a) for a in dict.fromkeys(present)]
    if recipe.arms:
        return [str(a) for a in recipe.arms if str(a) in present]
    if recipe.hue != "arm":
        return sorted(present)
    expected = ctx.runset.expected
    known = expected.loc[expected["study"] == recipe.study, "arm"].astype(str)
    order = [a for a in dict.fromkeys(known) if a in present]
    return order + sorted(set(present) - set(order))


def study_rows(ctx: Context, recipe: Recipe, frame: pd.DataFrame | None = None) -> tuple[pd.DataFrame, list[str]]:
    """Rows of the recipe's study (usable runs in the chosen states) and the arm order."""
    runs = ctx.runset.runs
    n_folders = int((runs["study"] == recipe.study).sum())
    if recipe.study not in set(runs["study"]) and recipe.study not in ctx.runset.studies:
        raise MissingData(f"study `{recipe.study}`: no runs found")
    rows = scores.select(ctx.runset, frame, ctx.states, recipe.study)
    if recipe.arms and recipe.hue == "arm":
        expected = ctx.runset.expected
        known = {*expected.loc[expected["study"] == recipe.study, "arm"].astype(str), *rows[recipe.hue].astype(str)}
        unknown = [str(a) for a in recipe.arms if str(a) not in known]
        if unknown and known:
            raise MissingData(
                f"study `{recipe.study}`: the recipe's arm(s) {unknown} are not arms of the study "
                f"(its arms: {sorted(known)}); name them in the recipe's `arms` as the study does"
            )
    if recipe.arms and not rows.empty:
        present = sorted(rows[recipe.hue].astype(str).unique())
        rows = rows[rows[recipe.hue].astype(str).isin([str(a) for a in recipe.arms])]
        if rows.empty:
            raise MissingData(
                f"study `{recipe.study}`: none of the arms {list(recipe.arms)} found; "
                f"its {recipe.hue} values are {present}"
            )
    if rows.empty:
        raise MissingData(
            f"study `{recipe.study}`: no usable runs in states {list(ctx.states)} "
            f"({n_folders} run folders; see the completeness report)"
        )
    return rows, arm_order(ctx, recipe, rows[recipe.hue].astype(str))


def _labels(recipe: Recipe) -> dict:
    return {str(k): str(v) for k, v in recipe.labels.items()}


def _seed_range(counts) -> str:
    counts = [int(c) for c in counts if c > 0]
    if not counts:
        return "0"
    return f"{min(counts)}" if min(counts) == max(counts) else f"{min(counts)}–{max(counts)}"


def _range_text(limits) -> str:
    low, high = limits
    if high is None:
        return f"at {low:g}"
    return f"to [{low:g}, {high:g}]"


def band_caption(
    summary: pd.DataFrame, hue: str, facet: str, what: str = "the mean over seeds", limits: tuple | None = None
) -> str:
    """What the lines and bands of a curve figure are, and how many seeds they cover."""
    seeds = summary.groupby([hue, facet], observed=True)["n"].max()
    clipped = f", clipped {_range_text(limits)}" if limits is not None else ""
    few = (
        f" Arms with fewer than {plots.MIN_BAND_RUNS} seeds on a task: no band, their runs drawn as thin lines."
        if (seeds < plots.MIN_BAND_RUNS).any()
        else ""
    )
    return (
        f"Lines: {what}; bands: 95% Student-t CI of that mean{clipped} (none where fewer than "
        f"{plots.MIN_BAND_RUNS} runs).{few} Seeds per arm and task: {_seed_range(seeds)}."
    )


def _run_lines(rows: pd.DataFrame, recipe: Recipe, metric: str, x: str = "step") -> pd.DataFrame:
    """Each run's own curve (`plots.plot_curves`'s `runs`)."""
    return rows[[recipe.hue, recipe.facets, "run", x, metric]].rename(columns={metric: "value"})


def build_curves(ctx: Context, recipe: Recipe) -> Artefact:
    metric = recipe.metric or "return_mean"
    rows, order = study_rows(ctx, recipe)
    notes = []
    mixed = outcomes.mixed_grids(rows)
    if mixed:
        rows = scores.regrid(rows, metric, outcomes.study_grid(rows))
        notes.append(f"mixed eval grids in {mixed}: runs interpolated onto the study's common grid")
    summary = scores.curve_summary(rows, metric, by=(recipe.hue, recipe.facets))
    limits = tuple(recipe.score_range) if metric in RETURN_METRICS else None
    caption = band_caption(summary, recipe.hue, recipe.facets, limits=limits)
    fig = plots.plot_curves(
        summary,
        hue=recipe.hue,
        facet=recipe.facets,
        hue_order=order,
        labels=_labels(recipe),
        title=recipe.display_title,
        ylabel=RETURN_METRICS.get(metric, metric.replace("_", " ")),
        limits=limits,
        runs=_run_lines(rows, recipe, metric),
        yscale=recipe.yscale,
        caption=caption,
    )
    notes.insert(0, caption)
    files = plots.save_figure(fig, ctx.out_dir, recipe.name)
    atomic_write_text(ctx.out_dir / f"{recipe.name}.data.csv", summary.to_csv(index=False))
    return Artefact(recipe, [*files, ctx.out_dir / f"{recipe.name}.data.csv"], notes=notes)


def _config(ctx: Context, run: str) -> dict | None:
    """A run's resolved config (None when unreadable: the completeness report names it)."""
    try:
        cfg = yaml.load((ctx.runset.root / run / ".hydra" / "config.yaml").read_text(), Loader=YAML_LOADER)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    return cfg if isinstance(cfg, dict) else None


def _kl_limits_of(cfg: dict, fallback: float) -> tuple[dict[str, float], list[str]]:
    """`{what: value}` of the KL limits a config trains under; names of selected KL techniques
    whose config records no threshold (drawn at `fallback`)."""
    limits, unrecorded = {}, []
    adaptive = cfg.get("adaptive")
    for name, what in KL_TECHNIQUES.items():
        if isinstance(adaptive, dict) and name in adaptive:
            value = lookup(adaptive, f"{name}.threshold")
            if value is None:
                unrecorded.append(name)
            limits[what] = float(fallback if value is None else value)
    for key, what in ALGO_KL_LIMITS.items():
        value = lookup(cfg, f"algo.{key}")
        if value is not None:
            limits[what] = float(value)
    return limits, unrecorded


def kl_limits(ctx: Context, recipe: Recipe, rows: pd.DataFrame) -> tuple[dict[str, dict[str, float]], list[str]]:
    """`{arm: {what: value}}`: the KL limits each arm's runs train under, read from their configs
    (an arm that selects no KL technique has none), and notes on configs that record no threshold."""
    limits: dict[str, dict[str, float]] = {}
    unrecorded: dict[str, set[str]] = {}
    for run, arm in rows[["run", recipe.hue]].drop_duplicates("run").itertuples(index=False):
        cfg = _config(ctx, str(run))
        if cfg is None:
            continue
        found, missing = _kl_limits_of(cfg, recipe.kl_target)
        limits.setdefault(str(arm), {}).update(found)
        unrecorded.setdefault(str(arm), set()).update(missing)
    notes = [
        f"arm `{arm}`: its config selects {', '.join(sorted(names))} but records no threshold; "
        f"drawn at the recipe's kl_target {recipe.kl_target:g}"
        for arm, names in unrecorded.items()
        if names
    ]
    return {arm: found for arm, found in limits.items() if found}, notes


def build_kl(ctx: Context, recipe: Recipe) -> Artefact:
    study_rows(ctx, recipe)  # raises MissingData when the study has no usable runs
    wanted = [recipe.metric] if recipe.metric else list(KL_COLUMNS)
    train, issues = load_train(ctx.runset, [recipe.study], columns=wanted, use_cache=ctx.use_cache)
    rows, order = study_rows(ctx, recipe, train)
    metric = next((c for c in wanted if c in rows and rows[c].notna().any()), None)
    if metric is None:
        raise MissingData(f"study `{recipe.study}`: no train.csv column {wanted} in the usable runs")
    rows = rows[rows[metric].notna()]
    summary = scores.curve_summary(rows, metric, by=(recipe.hue, recipe.facets))
    word, limits = KL_WORDS.get(metric, (metric.replace("_", " "), None))
    what = f"the mean {word} per update over seeds"
    if metric == "kl" and not recipe.metric:  # the paper plots approx_kl; docs/analysis.md, "Metrics"
        what += " (the exact KL, chosen after results over the paper's approx_kl, estimated on the batch just fitted)"
    caption = band_caption(summary, recipe.hue, recipe.facets, what, limits)
    yscale = recipe.yscale or ("log" if metric == "kl" else None)  # a positive quantity spanning decades
    if yscale == "log":
        caption += " Log axis: a band reaching 0 stops a decade below the panel's smallest mean."
    thresholds, notes = kl_limits(ctx, recipe, rows)
    fig = plots.plot_kl(
        summary,
        thresholds=thresholds,
        hue=recipe.hue,
        facet=recipe.facets,
        hue_order=order,
        labels=_labels(recipe),
        title=recipe.display_title,
        yscale=yscale,
        ylabel=f"mean {word} per update",
        limits=limits,
        runs=_run_lines(rows, recipe, metric),
        caption=caption,
    )
    files = plots.save_figure(fig, ctx.out_dir, recipe.name)
    notes = [caption, *notes, *[f"`{p}`: {i}" for p, i in zip(issues["path"], issues["issue"])][:20]]
    return Artefact(recipe, files, notes=notes)


def _data_path(ctx: Context, name: str) -> Path | None:
    """A recipe's data file: relative to the output folder (where `make figures` writes it), the
    working folder, then the recipes' base folder (as the claims' initdist files)."""
    for candidate in (ctx.out_dir / name, Path(name), ctx.base_dir / name):
        if candidate.is_file():
            return candidate
    return None


def build_initdist(ctx: Context, recipe: Recipe) -> Artefact:
    frames, notes = [], []
    for name in recipe.data:
        path = _data_path(ctx, name)
        if path is None:
            notes.append(f"missing data file `{name}` (written by `python -m ablate_rl.tools.initdist`)")
            continue
        frame = pd.read_csv(path)
        missing = {"scheme", "bin_center", "density"} - set(frame.columns)
        if missing:
            notes.append(f"`{name}` lacks column(s) {sorted(missing)}")
            continue
        if "algo" not in frame:
            frame["algo"] = Path(name).stem.removeprefix("initdist_")
        frames.append(frame)
    if not frames:
        raise MissingData("; ".join(notes) or "no data files")
    fig = plots.plot_initdist(pd.concat(frames, ignore_index=True), facet="algo", title=recipe.display_title)
    return Artefact(recipe, plots.save_figure(fig, ctx.out_dir, recipe.name), notes=notes)


def _baseline(ctx: Context, recipe: Recipe, order: list[str]) -> tuple[str, list[str]]:
    study = cast(str, recipe.study)  # every kind but initdist names a study (recipes.make_recipe)
    spec = recipe.baseline if recipe.baseline is not None else ctx.runset.studies.get(study, {}).get("baseline")
    runs = ctx.runset.runs[ctx.runset.runs["study"] == recipe.study]
    runs = runs.assign(arm=runs[recipe.hue]) if recipe.hue != "arm" else runs
    found = resolve_baseline(runs, spec, order)
    if found is not None:
        return found, []
    return order[0], [f"baseline {spec!r} not found among the arms {order}; using `{order[0]}`"]


def _per_run_scores(ctx: Context, recipe: Recipe) -> tuple[pd.DataFrame, list[str]]:
    """Per-run final and auc of the recipe's arms; diverged and failed runs enter by the
    survivorship rule (`outcomes.run_outcomes`)."""
    rows, order = study_rows(ctx, recipe)
    per_run = outcomes.run_outcomes(
        ctx.runset,
        cast(str, recipe.study),
        recipe.metric or "return_mean",
        "floor",
        recipe.score_range[0],
        recipe.last_frac,
        recipe.last_k,
        ctx.states,
    )
    if recipe.hue != "arm":
        hue = dict(zip(ctx.runset.runs["run"], ctx.runset.runs[recipe.hue].astype(str)))
        per_run["arm"] = per_run["run"].map(hue)
    per_run = per_run[per_run["arm"].astype(str).isin(order)].reset_index(drop=True)
    return per_run, order


def build_effects(ctx: Context, recipe: Recipe) -> Artefact:
    per_run, order = _per_run_scores(ctx, recipe)
    baseline, notes = _baseline(ctx, recipe, order)
    table = effect_table(per_run, baseline, order, task=recipe.facets)
    # the paper's 2-SD mark is shown only beside a significant test: beside p = 0.2 it reads as one
    table["two_sd_sig"] = table["two_sd"].astype(bool) & (table["p_welch_holm"] < ALPHA)
    runs = ctx.runset.runs[ctx.runset.runs["study"] == recipe.study]
    for state in ("diverged", "failed"):  # both enter by the survivorship rule: both are counted
        ended = runs[runs["state"] == state].groupby([recipe.facets, recipe.hue]).size()
        lookup = {(str(t), str(a)): int(n) for (t, a), n in ended.items()}
        table[state] = [lookup.get((str(t), str(a)), 0) for t, a in zip(table[recipe.facets], table["arm"])]
        table[f"{state}_base"] = [lookup.get((str(t), baseline), 0) for t in table[recipe.facets]]
    evals = ctx.runset.evals[ctx.runset.evals["run"].isin(set(per_run["run"]))]
    found = outcomes.flags(per_run, "final", evals=evals, task=recipe.facets)
    table["flags"] = [
        "; ".join(
            f"{a}: {f}"
            for a in (arm, baseline)
            for f in found.get(a, [])
            if f == "mixed eval grids" or f.endswith(f" on {t}")
        )
        for t, arm in zip(table[recipe.facets], table["arm"])
    ]
    shown = [c if c != "env" else recipe.facets for c in EFFECT_SHOWN]
    caption = f"{recipe.display_title}: each arm against {baseline}"
    files = write_table(table, ctx.out_dir, recipe.name, caption=caption, columns=shown)
    last = recipe.last_k or (f"{recipe.last_frac:.0%} of" if recipe.last_frac else scores.FINAL_LAST_K)
    notes.append(
        f"baseline `{baseline}`; final = mean of the last {last} evaluations; diverged and failed runs score the "
        "floor after their last evaluation; CI: Welch t, unadjusted; p_*_holm: Holm over the rows of one "
        "score (final, auc); seeds_needed: a priori for a 50-point difference; two_sd_sig: ✓ where the paper's "
        f"criterion |diff| > 2 pooled SD holds and p_welch_holm < {ALPHA:g} (the CSV's two_sd: the criterion alone)"
    )
    return Artefact(recipe, files, markdown=to_markdown(table[shown]), notes=notes)


def build_aggregate(ctx: Context, recipe: Recipe) -> Artefact:
    per_run, order = _per_run_scores(ctx, recipe)
    baseline, notes = _baseline(ctx, recipe, order)
    matrix, tasks = aggregate.score_dict(
        per_run, "final", task=recipe.facets, score_range=recipe.score_range, arms=order
    )
    kw = {"n_resamples": ctx.n_resamples}
    iqm_point, iqm_interval = aggregate.interval_estimates(matrix, "iqm", **kw)
    mean_point, mean_interval = aggregate.interval_estimates(matrix, "mean", **kw)
    pairs = [(a, baseline) for a in order if a != baseline]
    improvement = aggregate.improvement_estimates(matrix, pairs) if pairs else None
    taus = np.linspace(0, 1, 51)
    profiles = aggregate.performance_profiles(matrix, taus, **kw)
    table = pd.DataFrame(
        {
            "arm": order,
            "runs": [int(np.isfinite(matrix[a]).sum()) for a in order],
            "tasks": len(tasks),
            "iqm": [iqm_point[a] for a in order],
            "iqm_low": [iqm_interval[a][0] for a in order],
            "iqm_high": [iqm_interval[a][1] for a in order],
            "mean": [mean_point[a] for a in order],
            "mean_low": [mean_interval[a][0] for a in order],
            "mean_high": [mean_interval[a][1] for a in order],
            f"P(> {baseline})": [improvement[0].get((a, baseline), np.nan) if improvement else np.nan for a in order],
            "P_low": [improvement[1].get((a, baseline), (np.nan,) * 2)[0] if improvement else np.nan for a in order],
            "P_high": [improvement[1].get((a, baseline), (np.nan,) * 2)[1] if improvement else np.nan for a in order],
        }
    )
    runs_per_arm = _seed_range([np.isfinite(matrix[a]).sum() for a in order])
    caption = (
        f"IQM and profiles: stratified percentile-bootstrap 95% CIs; P(improvement): Wilson score 95% CIs "
        f"(DeLong effective n). Runs per arm: {runs_per_arm} over {len(tasks)} task(s)."
    )
    fig = plots.plot_aggregate(
        iqm_point,
        iqm_interval,
        profiles,
        improvement,
        taus=taus,
        order=order,
        labels=_labels(recipe),
        title=recipe.display_title,
        score_label=aggregate.normalised_label(recipe.score_range, "final return"),
        caption=caption,
    )
    files = plots.save_figure(fig, ctx.out_dir, recipe.name)
    files += write_table(table, ctx.out_dir, recipe.name, caption=f"{recipe.display_title}: across tasks")
    notes.append(f"final scores / {recipe.score_range[1]:g}, {len(tasks)} tasks. {caption}")
    return Artefact(recipe, files, markdown=to_markdown(table), notes=notes)


BUILDERS = {
    "curves": build_curves,
    "kl": build_kl,
    "initdist": build_initdist,
    "effects": build_effects,
    "aggregate": build_aggregate,
}


def build(ctx: Context, recipe: Recipe) -> Artefact:
    """Build one recipe; missing studies or data become a note, not an error."""
    try:
        return BUILDERS[recipe.kind](ctx, recipe)
    except MissingData as missing:
        return Artefact(recipe, notes=[str(missing)])
