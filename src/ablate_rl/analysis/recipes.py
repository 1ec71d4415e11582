"""Figure and table recipes: one short declarative entry per paper figure or table.

A recipes file (`analysis/recipes.yaml`) holds `defaults:` (merged into every entry) and
`recipes:`, a list of entries. An entry whose `kind` is a list expands into one recipe per
kind, named `<name>_<kind>`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import yaml

from ablate_rl.config.names import unsafe

from .aggregate import DMC_RANGE

KINDS = ("curves", "kl", "initdist", "effects", "aggregate")
FIGURE_KINDS = ("curves", "kl", "initdist")
TABLE_KINDS = ("effects", "aggregate")


class RecipeError(ValueError):
    """A recipes file that cannot be used (bad key, value or type)."""


@dataclass(frozen=True)
class Recipe:
    """One figure or table. Only `name` and `kind` are required (`study` except for initdist)."""

    name: str
    kind: str
    study: str | None = None
    title: str | None = None
    metric: str | None = None  # default: return_mean; kl: scores.KL_COLUMNS
    hue: str = "arm"  # column giving one colour / one arm
    facets: str = "env"  # column giving one panel / one task
    baseline: object = None  # arm label or {factor: value}; default: study.json
    arms: tuple | None = None  # arms to show, in order (default: all)
    labels: dict = field(default_factory=dict)  # display names of arms
    kl_target: float = 0.01
    yscale: str | None = None
    data: tuple = ()  # initdist: CSV files (columns scheme, bin_center, density)
    last_frac: float | None = None  # final performance: mean of this share of the last evaluations
    last_k: int | None = None  # ... or of exactly k (neither: scores.FINAL_LAST_K, 3)
    score_range: tuple = DMC_RANGE  # the task's return range: band limits, the floor, normalisation
    caption: str | None = None

    @property
    def display_title(self) -> str:
        return self.title or self.name.replace("_", " ")


_FIELDS = {f.name for f in fields(Recipe)}


def _tuple(value):
    if value is None:
        return None
    return tuple(value) if isinstance(value, (list, tuple)) else (value,)


def make_recipe(entry: dict, where: str = "recipe") -> list[Recipe]:
    """Validated recipes from one entry (several when `kind` is a list)."""
    if not isinstance(entry, dict):
        raise RecipeError(f"{where}: expected a mapping, got {type(entry).__name__}")
    unknown = set(entry) - _FIELDS
    if unknown:
        raise RecipeError(f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_FIELDS)}")
    if "name" not in entry or "kind" not in entry:
        raise RecipeError(f"{where}: `name` and `kind` are required")
    problem = unsafe(str(entry["name"]))
    if problem:  # the name becomes the output files' names
        raise RecipeError(f"{where}: name {problem}")
    kinds = _tuple(entry["kind"])
    for kind in kinds:
        if kind not in KINDS:
            raise RecipeError(f"{where} ({entry['name']}): kind={kind!r}; allowed: {list(KINDS)}")
        if kind != "initdist" and not entry.get("study"):
            raise RecipeError(f"{where} ({entry['name']}): kind={kind} needs a `study`")
        if kind == "initdist" and not entry.get("data"):
            raise RecipeError(f"{where} ({entry['name']}): kind=initdist needs `data` (CSV path or list)")
    values = dict(entry)
    values["arms"] = _tuple(values.get("arms"))
    values["data"] = _tuple(values.get("data")) or ()
    values["score_range"] = tuple(values.get("score_range", DMC_RANGE))
    values["labels"] = dict(values.get("labels") or {})
    base = Recipe(**{**values, "kind": kinds[0]})
    if len(kinds) == 1:
        return [base]
    return [replace(base, kind=k, name=f"{base.name}_{k}") for k in kinds]


def parse_recipes(data: dict, where: str = "recipes") -> list[Recipe]:
    """Recipes from a parsed recipes document (`{defaults: {...}, recipes: [...]}`)."""
    if not isinstance(data, dict) or not isinstance(data.get("recipes"), list):
        raise RecipeError(f"{where}: expected a mapping with a `recipes:` list")
    defaults = data.get("defaults") or {}
    recipes = []
    for i, entry in enumerate(data["recipes"]):
        merged = (
            {**defaults, **study_says(entry, f"{where}: recipes[{i}]"), **entry} if isinstance(entry, dict) else entry
        )
        recipes.extend(make_recipe(merged, f"{where}: recipes[{i}]"))
    names = [r.name for r in recipes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise RecipeError(f"{where}: duplicate recipe names {duplicates}")
    return recipes


def study_says(entry: dict, where: str) -> dict:
    """The title and baseline of the study an entry names, from its study file (``ablate_rl.config.catalog``):
    the entry's own, when it states them, win."""
    from ablate_rl.config import catalog
    from ablate_rl.config.checks import ConfigError

    name = entry.get("study")
    try:
        study = catalog.find(name) if isinstance(name, str) and not unsafe(name) else None
    except ConfigError as e:
        raise RecipeError(f"{where} ({entry.get('name')}): {e}") from None
    if study is None:
        return {}
    return {k: v for k, v in (("title", study.title), ("baseline", study.baseline or None)) if v is not None}


def load_recipes(path) -> list[Recipe]:
    """Recipes of a YAML file; raises RecipeError naming the file and the bad entry."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise RecipeError(f"cannot read recipes file {path}: {error}") from error
    except yaml.YAMLError as error:
        raise RecipeError(f"recipes file {path} is not valid YAML: {error}") from error
    return parse_recipes(data, str(path))


def default_recipes(study: str, kl: bool = False) -> list[Recipe]:
    """Curves, effects and aggregate (and KL when asked) for a study that has no recipe."""
    kinds = ["curves", *(["kl"] if kl else []), "effects", "aggregate"]
    return make_recipe({"name": study, "kind": kinds, "study": study, "title": f"{study} (automatic)"})
