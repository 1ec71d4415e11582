"""Build recipes from whatever runs exist and write `report.md` with every figure and table."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ablate_rl.logger import atomic_write_text, read_log

from . import completeness, marginal
from .artefacts import KL_COLUMNS, Artefact, Context
from .load import RunSet
from .pool import RecipeBuilds
from .provenance import write_provenance
from .recipes import FIGURE_KINDS, KINDS, Recipe, default_recipes
from .verdicts import evaluate_claims, write_claims


def logs_kl(runset: RunSet, study: str) -> bool:
    """Whether a run of ``study`` logs a policy KL (a column of ``KL_COLUMNS`` in its train.csv: the
    on-policy algorithms')."""
    for run in runset.runs.loc[runset.runs["study"] == study, "run"]:
        try:
            header = read_log(runset.root / run / "train.csv").partition(b"\n")[0].decode(errors="replace")
        except OSError:
            continue
        if set(header.strip().split(",")) & set(KL_COLUMNS):
            return True
    return False


def auto_recipes(runset: RunSet, recipes: list[Recipe]) -> list[Recipe]:
    """Default recipes for each study found that no recipe mentions."""
    covered = {r.study for r in recipes} | set(marginal.design_studies(runset))  # a design: marginal.build
    found = sorted(set(runset.runs["study"].astype(str)) | set(runset.studies))
    return [r for study in found if study not in covered for r in default_recipes(study, kl=logs_kl(runset, study))]


def claims_concern(runset: RunSet, claims: list) -> bool:
    """Whether ``claims`` are about this runs folder: one is about a study found there, or the folder
    holds no study at all (the paper's reproduction before its first run). A folder of other studies
    gets no claims section, claims.csv or claims.md."""
    found = set(runset.runs["study"].astype(str)) | set(runset.studies)
    return bool(claims) and (not found or any(c.study in found for c in claims))


def select_recipes(recipes: list[Recipe], kinds=KINDS, studies=None) -> list[Recipe]:
    """Recipes of the given kinds (and studies; study-less initdist only without a filter)."""
    return [r for r in recipes if r.kind in kinds and (not studies or r.study in studies)]


@dataclass
class Report:
    artefacts: list[Artefact]
    path: Path | None = None

    @property
    def built(self) -> list[Artefact]:
        return [a for a in self.artefacts if a.files]

    @property
    def not_built(self) -> list[Artefact]:
        return [a for a in self.artefacts if not a.files]

    @property
    def failed(self) -> list[Artefact]:
        return [a for a in self.artefacts if a.failed]


def _link(path: Path, out_dir: Path) -> str:
    return Path(os.path.relpath(path, out_dir)).as_posix()


def _section(artefact: Artefact, out_dir: Path) -> str:
    recipe = artefact.recipe
    lines = [f"### {recipe.kind}: `{recipe.name}`" + (f" (study `{recipe.study}`)" if recipe.study else ""), ""]
    if recipe.caption:
        lines += [recipe.caption, ""]
    pngs = [p for p in artefact.files if p.suffix == ".png"]
    for png in pngs:
        lines += [f"![{recipe.display_title}]({_link(png, out_dir)})", ""]
    if artefact.markdown:
        lines += [artefact.markdown, ""]
    others = [p for p in artefact.files if p.suffix != ".png"]
    if others:
        lines += ["Files: " + ", ".join(f"[{p.name}]({_link(p, out_dir)})" for p in others), ""]
    lines += [f"- {note}" for note in artefact.notes]
    return "\n".join(lines).rstrip() + "\n"


def write_report_md(runset: RunSet, artefacts: list[Artefact], out_dir: Path, claims_md: str = "") -> Path:
    """`report.md`: the claims table first, then completeness, what could not be built, and
    every artefact."""
    parts = ["# ablate_rl analysis report", "", f"Built from `{runset.root.as_posix()}`.", ""]
    if claims_md:
        parts += [
            "## The paper's claims",
            "",
            "Details and the paper's wording: [claims.md](claims.md), all numbers: [claims.csv](claims.csv).",
            "",
            claims_md,
            "",
        ]
    parts += ["## Completeness", "", completeness.report_markdown(runset)]
    provenance = Path(out_dir) / "provenance.md"
    if provenance.is_file():
        parts += ["## Provenance", "", "Each study's budget and where its runs were made.", "", provenance.read_text()]
    reasons: dict[str, list[str]] = {}
    for a in artefacts:
        if not a.files:
            reasons.setdefault("; ".join(a.notes), []).append(f"`{a.recipe.name}`")
    if reasons:
        parts += ["## Not built", ""] + [f"- {why}: {', '.join(names)}" for why, names in reasons.items()] + [""]
    title = None
    for a in artefacts:
        if a.files:
            if a.recipe.display_title != title:
                title = a.recipe.display_title
                parts += [f"## {title}", ""]
            parts.append(_section(a, out_dir))
    path = Path(out_dir) / "report.md"
    atomic_write_text(path, "\n".join(parts))  # a full disk leaves the previous report whole
    return path


def write_completeness(runset: RunSet, out_dir: Path) -> list[Path]:
    """completeness.csv, missing.csv and issues.csv next to the report."""
    out_dir.mkdir(parents=True, exist_ok=True)
    frames = {
        "completeness": completeness.summary(runset),
        "missing": completeness.missing_runs(runset),
        "issues": runset.issues,
    }
    paths = []
    for name, frame in frames.items():
        atomic_write_text(out_dir / f"{name}.csv", frame.to_csv(index=False))
        paths.append(out_dir / f"{name}.csv")
    return paths


def build_all(
    runset: RunSet,
    recipes: list[Recipe],
    out_dir: Path,
    *,
    kinds=KINDS,
    studies=None,
    states=("completed",),
    auto: bool = True,
    base_dir: Path = Path("."),
    write_md: bool = True,
    use_cache: bool = True,
    n_resamples: int = 2000,
    verbose: bool = False,
    claims: tuple | None = None,
    jobs: int = 1,
) -> Report:
    """Build the selected recipes (plus automatic ones for uncovered studies) into `out_dir`;
    with `claims` (`(claims, settings)` of `claims.load_claims`), also claims.csv and claims.md;
    `jobs` worker processes build the recipes (1: in this process)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    recipes = list(recipes) + (auto_recipes(runset, recipes) if auto else [])
    ctx = Context(runset, out_dir, tuple(states), Path(base_dir), n_resamples, use_cache)
    chosen_recipes = [
        r
        for r in select_recipes(recipes, kinds, studies)
        if not (studies and r.kind in FIGURE_KINDS and r.study is None)
    ]
    with RecipeBuilds(ctx, chosen_recipes, jobs) as builds:  # workers draw while the claims are computed
        write_completeness(runset, out_dir)
        write_provenance(runset, out_dir)
        claims_md, verdicts = "", None
        if claims is not None:
            chosen = [c for c in claims[0] if not studies or c.study in studies]
            ids = {c.id for c in chosen}
            chosen += [c for c in claims[0] if c.all_of and c.id not in ids and set(c.all_of) <= ids]
            chosen = [c for c in claims[0] if c in chosen]  # file order
            if claims_concern(runset, chosen):
                verdicts = evaluate_claims(runset, chosen, claims[1], out_dir, [Path(base_dir)], use_cache)
        artefacts = builds.results(verbose)
    if claims is not None and verdicts is not None:  # written once the figures it links to exist
        _, claims_md = write_claims(runset, chosen, claims[1], out_dir, [Path(base_dir)], use_cache, frame=verdicts)
    artefacts += marginal.build_all(ctx, studies)  # each random design's own analysis (docs/designs.md)
    path = write_report_md(runset, artefacts, out_dir, claims_md) if write_md else None
    return Report(artefacts, path)
