"""Reuse a study's figures and tables when nothing they are drawn from has changed.

A recipe of one study is a function of that study's rows (runs, evaluations, expected jobs,
issues, ``study.json``), the sizes and mtimes of its training logs and configs, the recipe itself, the report's
settings and the analysis code. Their hash is the recipe's key. A built artefact is recorded under
its key with the hash of every file it wrote; a later report with the same key, whose files are
still there byte for byte, takes the artefact without drawing it. Anything else — another key, a
file edited or gone, a record that does not parse — builds the recipe again. Recipes without a
study, or reading data files of their own, are always built.

The records live beside the loader's cache (``<runs>/.analysis_cache/artefacts/``), one folder per
output folder.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
from pathlib import Path

import matplotlib
import pandas as pd

from ablate_rl.config import layout

from .artefacts import Artefact, Context
from .load import CACHE_DIR
from .recipes import Recipe

RECORD_VERSION = "1"


@functools.cache
def _code() -> str:
    """The analysis code's contents (an edit changes every key) and the plotting library's version."""
    digest = hashlib.sha1(matplotlib.__version__.encode())
    here = Path(__file__).parent
    for path in sorted([*here.glob("*.py"), *layout.ANALYSIS_DIR.glob("*.yaml")], key=lambda p: p.name):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _frame_hash(frame: pd.DataFrame) -> bytes:
    """The frame's columns and values, hashed column by column (a column of lists or dicts as text)."""
    parts = [",".join(map(str, frame.columns)).encode()]
    for name in frame.columns:
        column = frame[name]
        try:
            values = pd.util.hash_pandas_object(column, index=False)
        except TypeError:  # unhashable cells
            values = pd.util.hash_pandas_object(column.astype(str), index=False)
        parts.append(values.to_numpy().tobytes())
    return b"\0".join(parts)


def _study_digest(rs, study: str) -> bytes:
    """What every recipe of ``study`` is drawn from: its rows, study.json and its runs' logs' stats."""
    runs = rs.runs[rs.runs["study"] == study]
    names = set(runs["run"].astype(str))
    digest = hashlib.sha1()
    digest.update(json.dumps(rs.studies.get(study), sort_keys=True, default=str).encode())
    digest.update(json.dumps(rs.arm_keys.get(study), sort_keys=True, default=str).encode())
    for frame in (
        runs,
        rs.evals[rs.evals["run"].isin(names)],
        rs.expected[rs.expected["study"] == study],
        rs.issues[rs.issues["run"].astype(str).isin(names)] if "run" in rs.issues else rs.issues,
    ):
        digest.update(_frame_hash(frame))
    for name in sorted(names):
        for log in ("train.csv", "train.csv.gz", ".hydra/config.yaml"):  # read by KL figures and threshold lines
            try:
                st = os.stat(rs.root / name / log)
            except OSError:
                continue
            digest.update(f"{name}/{log}\t{st.st_size}\t{st.st_mtime_ns}\n".encode())
    return digest.digest()


def key(ctx: Context, recipe: Recipe, studies: dict[str, bytes] | None = None) -> str | None:
    """The recipe's key, or ``None`` when it is always built (also without the cache: ``--no-cache``);
    ``studies`` keeps each study's digest for the next recipe of the same study."""
    if not ctx.use_cache or recipe.study is None or recipe.data:
        return None
    studies = {} if studies is None else studies
    if recipe.study not in studies:
        studies[recipe.study] = _study_digest(ctx.runset, recipe.study)
    digest = hashlib.sha1(f"{RECORD_VERSION}|{_code()}".encode())
    settings = {"states": list(ctx.states), "n_resamples": ctx.n_resamples, "base_dir": str(ctx.base_dir)}
    digest.update(json.dumps([dataclasses.asdict(recipe), settings], sort_keys=True, default=str).encode())
    digest.update(studies[recipe.study])
    return digest.hexdigest()


def _folder(ctx: Context) -> Path:
    out = hashlib.sha1(str(Path(ctx.out_dir).resolve()).encode()).hexdigest()[:12]
    return ctx.runset.root / CACHE_DIR / "artefacts" / out


def _sha(path: Path) -> str:
    return hashlib.sha1(path.read_bytes()).hexdigest()


def lookup(ctx: Context, recipe: Recipe, recipe_key: str | None) -> Artefact | None:
    """The recorded artefact of ``recipe`` if its key matches and its files are unchanged."""
    if recipe_key is None:
        return None
    try:
        record = json.loads((_folder(ctx) / f"{recipe.name}.json").read_text())
        if record["key"] != recipe_key:
            return None
        files = [Path(ctx.out_dir) / name for name in record["files"]]
        if any(_sha(path) != sha for path, sha in zip(files, record["files"].values())):
            return None
        return Artefact(recipe, files, markdown=record["markdown"], notes=list(record["notes"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def store(ctx: Context, recipe: Recipe, recipe_key: str | None, artefact: Artefact) -> None:
    """Record a freshly built artefact (a failed one, or one whose files left the output folder, is not)."""
    if recipe_key is None or artefact.failed:
        return
    out = Path(ctx.out_dir).resolve()
    try:
        files = {str(Path(p).resolve().relative_to(out)): _sha(Path(p)) for p in artefact.files}
        folder = _folder(ctx)
        folder.mkdir(parents=True, exist_ok=True)
        record = {"key": recipe_key, "files": files, "markdown": artefact.markdown, "notes": artefact.notes}
        tmp = folder / f"{recipe.name}.json.tmp"
        tmp.write_text(json.dumps(record))
        os.replace(tmp, folder / f"{recipe.name}.json")
    except (OSError, ValueError):  # a read-only runs folder, a file outside the output folder: build next time
        return
