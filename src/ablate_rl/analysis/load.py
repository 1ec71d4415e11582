"""Walk a runs folder into tidy frames (see docs/run_contract.md for the folder format).

`load_runs(root)` returns a `RunSet`: one row per run folder (`runs`), one row per
(run, evaluation) (`evals`), the problems found (`issues`, one row each, with the run's
path) and each study's expected grid (`expected`). Nothing is dropped silently: a run with
broken logs stays in `runs` with its issues (the checks that find them: `quality`), and only the
analysis chooses what to use.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ablate_rl.config.names import inside, slug, unsafe
from ablate_rl.logger import log_path

from . import cache, grid, quality
from .csvlog import RUN, read_logs
from .factors import GROUP_KEYS, STATES, config_value, is_factor_key, override_values, split_top_level

RUN_MARKERS = (".hydra", "eval.csv", "status.json")
EVAL_COLUMNS = ("step", "return_mean", "return_std", "return_min", "return_max", "episodes", "wall_time")
META_FILES = ("eval.csv", "status.json", ".hydra/config.yaml", ".hydra/overrides.yaml")
CACHE_DIR = ".analysis_cache"
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass
class RunSet:
    """Everything the analysis knows about a runs folder."""

    root: Path
    runs: pd.DataFrame
    evals: pd.DataFrame
    issues: pd.DataFrame
    expected: pd.DataFrame
    studies: dict[str, dict] = field(default_factory=dict)
    arm_keys: dict[str, list[str]] = field(default_factory=dict)

    @property
    def factor_columns(self) -> list[str]:
        """Factor columns present in `runs` (group keys first, then other overridden keys)."""
        fixed = {"run", "study", "job", "arm", "seed", "state", "steps", "n_evals", "last_step", "usable"}
        return [c for c in self.runs.columns if c not in fixed]


def discover(root: Path, refused: list[str] | None = None) -> tuple[list[Path], list[Path]]:
    """Run folders (holding `.hydra/`, `eval.csv` or `status.json`) and `study.json` files.

    Symbolic links are followed while they stay inside `root`; links that leave it are
    not, and get one line each in `refused`; a folder reached twice is read once.
    """
    run_dirs, study_files = [], []
    seen = {os.path.realpath(root)}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=True):
        kept = []
        visible = [d for d in dirnames if not d.startswith(".")]
        for d in sorted(visible, key=lambda d: (os.path.islink(os.path.join(dirpath, d)), d)):
            path = os.path.join(dirpath, d)
            real = os.path.realpath(path)
            if os.path.islink(path) and not inside(real, root):
                if refused is not None:
                    refused.append(f"{path}: symbolic link to {real}, outside the runs folder (not followed)")
                continue
            if real in seen:
                continue
            seen.add(real)
            kept.append(d)
        dirnames[:] = sorted(kept)
        names = set(filenames)
        if "study.json" in names:
            study_files.append(Path(dirpath) / "study.json")
        if names & set(RUN_MARKERS) or os.path.isdir(os.path.join(dirpath, ".hydra")):
            run_dirs.append(Path(dirpath))
            dirnames[:] = []
    return run_dirs, study_files


def link_out(path: Path, root: Path) -> str | None:
    """Why ``path`` is not read: a symbolic link (or a link in its folders) leaving ``root``; else ``None``."""
    if os.path.lexists(path) and not inside(path, root):
        return f"symbolic link to {os.path.realpath(path)}, outside the runs folder (not read)"
    return None


def _read_text(path: Path, issues: list[str], what: str, root: Path | None = None) -> str | None:
    try:
        outside = link_out(path, root) if root is not None else None
        if outside:
            issues.append(f"{what}: {outside}")
            return None
        if path.exists() and not path.is_file():  # a folder, a FIFO (which would block), a device
            issues.append(f"{what}: not a regular file")
            return None
        return path.read_text()
    except FileNotFoundError:
        issues.append(f"{what}: missing")
    except OSError as error:
        issues.append(f"{what}: unreadable ({error})")
    return None


def _parse(text: str | None, parse, issues: list[str], what: str):
    if text is None:
        return None
    try:
        return parse(text)
    except Exception as error:  # a corrupt file is reported, not fatal
        issues.append(f"{what}: unparseable ({type(error).__name__})")
        return None


def _json(kind: type):
    """A parser of JSON text that must hold a `kind`."""

    def parse(text: str):
        data = json.loads(text)
        if not isinstance(data, kind):
            raise TypeError(f"expected a JSON {kind.__name__}, got {type(data).__name__}")
        return data

    return parse


def _yaml(kind: type):
    """A parser of YAML text that must hold a `kind` (dict or list)."""

    def parse(text: str):
        data = yaml.load(text, Loader=_Loader)
        if data is None:
            return kind()
        if not isinstance(data, kind):
            raise TypeError(f"expected a {kind.__name__}")
        return data

    return parse


def _hydra_choices(run_dir: Path) -> dict:
    """`hydra.runtime.choices` of `.hydra/hydra.yaml` (only read when config.yaml lacks a group)."""
    try:
        data = _yaml(dict)((run_dir / ".hydra" / "hydra.yaml").read_text())
        return dict(data["hydra"]["runtime"]["choices"])
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return {}


def read_run(run_dir: Path, root: Path) -> dict:
    """The metadata of one run folder, as a grid entity plus `state`, `steps`, `issues`."""
    issues: list[str] = []
    status = (
        _parse(_read_text(run_dir / "status.json", issues, "status.json", root), _json(dict), issues, "status.json")
        or {}
    )
    cfg, overrides = None, None
    if (run_dir / ".hydra").is_dir():
        cfg = _parse(
            _read_text(run_dir / ".hydra/config.yaml", issues, ".hydra/config.yaml", root),
            _yaml(dict),
            issues,
            ".hydra/config.yaml",
        )
        overrides = _parse(
            _read_text(run_dir / ".hydra/overrides.yaml", issues, ".hydra/overrides.yaml", root),
            _yaml(list),
            issues,
            ".hydra/overrides.yaml",
        )
    else:
        issues.append("missing .hydra/ (factors read from the folder name)")
    if overrides is None:
        overrides = split_top_level(run_dir.name) if "=" in run_dir.name else []
    given = override_values(overrides)
    values = {k: v for k, v in given.items() if is_factor_key(k)}
    if cfg is not None:
        resolved = {k: config_value(cfg, k) for k in GROUP_KEYS}
        values.update({k: v for k, v in resolved.items() if v is not None})
        missing = [k for k in GROUP_KEYS if k not in values]
        if missing:
            choices = _hydra_choices(run_dir)
            values.update({k: str(choices[k]) for k in missing if k in choices})
    quality.resumed_under_other_code(status.get("history"), issues)
    state = status.get("state", "unknown")
    if state not in STATES:
        issues.append(f"status.json: unknown state {state!r}")
        state = "unknown"
    cfg_or_empty = cfg or {}
    return {
        "run": run_dir.relative_to(root).as_posix() if run_dir != root else ".",
        "study": safe_study(cfg_or_empty.get("study") or status.get("study") or run_dir.parent.name, issues),
        "job": run_dir.name,
        "values": values,
        "overridden": {k for k in given if is_factor_key(k)},
        "cfg": cfg,
        "seed": grid._int_or_none(cfg_or_empty.get("seed", given.get("seed"))),
        "state": state,
        "steps": grid._int_or_none(status.get("steps", cfg_or_empty.get("steps"))),
        "versions": versions_label(status.get("versions")),
        "precision": _precision_label(status.get("precision"), cfg),
        "issues": issues,
    }


def versions_label(versions) -> str | None:
    """``'dm_control=1.0.53 mujoco=4.1.0 ...'`` from status.json (runs before it was recorded: None)."""
    if not isinstance(versions, dict):
        return None
    return " ".join(f"{k}={versions[k]}" for k in sorted(versions))


def _precision_label(recorded, cfg) -> str | None:
    """``'networks=bfloat16 search=float32'``: the arithmetic status.json records
    (``ablate_rl.algos.precision``); for a run from before it was recorded, what its config asked for
    (float32 where the config predates the key: ``algo.precision``, and CGP's ``algo.cem_precision``,
    whose search was float32 before the key existed); None without either."""
    if not isinstance(recorded, dict):
        algo = (cfg or {}).get("algo")
        if not isinstance(algo, dict):
            return None
        recorded = {"networks": algo.get("precision", "float32")}
        if algo.get("name") == "cgp":
            recorded["search"] = algo.get("cem_precision", "float32")
    return " ".join(f"{k}={recorded[k]}" for k in sorted(recorded))


def safe_study(name, issues: list[str]) -> str:
    """The study name, made safe to become a file name of the analysis' output (flagged if changed)."""
    name = str(name)
    problem = unsafe(name)
    if problem:
        issues.append(f"study name {problem}; read as {slug(name)!r}")
        return slug(name)
    return name


def _read_studies(study_files: list[Path]) -> dict[str, dict]:
    studies = {}
    for path in study_files:
        problems: list[str] = []
        text = _read_text(path, problems, "study.json")
        data = _parse(text, json.loads, problems, "study.json")
        data = _sane_study(data, problems)
        name = safe_study(data.get("study") or path.parent.name, problems)
        if problems:
            data["_error"] = "; ".join(problems)
        data["_path"] = path.as_posix()
        studies[name] = data
    return studies


def _sane_study(data, problems: list[str]) -> dict:
    """study.json's fields with the types the grid needs; anything else is dropped and reported."""
    if data is None:
        return {}
    if not isinstance(data, dict):
        problems.append(f"study.json: expected a JSON object, got {type(data).__name__} (ignored)")
        return {}
    jobs = data.get("jobs", [])
    if not isinstance(jobs, list):
        problems.append(f"study.json: `jobs` is a {type(jobs).__name__}, not a list (ignored)")
        jobs = []
    good = [
        j
        for j in jobs
        if isinstance(j, dict) and isinstance(j.get("dir", ""), str) and isinstance(j.get("overrides") or {}, dict)
    ]
    if len(good) < len(jobs):
        problems.append(
            f"study.json: {len(jobs) - len(good)} job(s) that are not {{dir: str, overrides: {{key: value}}}} (ignored)"
        )
    factors = data.get("factors", {})
    if not isinstance(factors, dict) or not all(isinstance(v, list) for v in factors.values()):
        problems.append("study.json: `factors` is not a mapping of lists (ignored)")
        factors = {}
    baseline = data.get("baseline")
    if baseline is not None and not isinstance(baseline, (dict, str)):
        problems.append("study.json: `baseline` is neither an arm label nor a mapping (ignored)")
        baseline = None
    study = data.get("study")
    if study is not None and not isinstance(study, str):
        problems.append("study.json: `study` is not a string (the folder name is used)")
        study = None
    return {**data, "jobs": good, "factors": factors, "baseline": baseline, "study": study}


def _count_evals(records: list[dict], frame: pd.DataFrame) -> None:
    """Each run's number of evaluations (``n_evals``) and its last evaluation's step (``last_step``)."""
    counts = frame.groupby(RUN).size() if len(frame) else pd.Series(dtype=int)
    last = frame.groupby(RUN)["step"].max() if "step" in frame else pd.Series(dtype=float)
    for i, r in enumerate(records):
        r["n_evals"] = int(counts.get(i, 0))
        r["last_step"] = grid._int_or_none(last.get(i)) if r["n_evals"] else None


def _resolve_studies(records: list[dict], studies: dict[str, dict]) -> tuple[dict[str, list[str]], list[dict]]:
    """Arm keys, arm labels and expected grids per study; grid issues go to the runs."""
    by_study: dict[str, list[dict]] = {name: [] for name in studies}
    for r in records:
        by_study.setdefault(r["study"], []).append(r)
    arm_keys, expected_rows = {}, []
    for name, runs in by_study.items():
        study_json = studies.get(name)
        arm_keys[name], expected = grid.resolve_study(runs, study_json)
        matched, unmatched = grid.match(expected, runs)
        for e, i in zip(expected, matched):
            expected_rows.append(
                {
                    "study": name,
                    "job": e["job"],
                    "arm": e["arm"],
                    "env": e["values"].get("env"),
                    "seed": e["seed"],
                    "run": runs[i]["run"] if i is not None else None,
                }
            )
        if study_json and study_json.get("jobs"):
            quality.outside_grid(runs, unmatched)
        quality.mixed_versions(runs)
        quality.mixed_precision(runs, arm_keys[name])
        quality.duplicates(runs)
    return arm_keys, expected_rows


def _runs_frame(records: list[dict], has_return: list[bool]) -> pd.DataFrame:
    keys = list(dict.fromkeys(k for r in records for k in r["values"]))
    keys = [k for k in GROUP_KEYS if k in keys] + [k for k in keys if k not in GROUP_KEYS]
    rows = []
    for r, ok in zip(records, has_return):
        row = {"run": r["run"], "study": r["study"], "job": r["job"], "arm": r["arm"]}
        row.update({k: r["values"].get(k) for k in keys})
        short = any(s.startswith("stops short") or s.endswith(quality.LEFT_OUT) for s in r["issues"])
        row.update(
            seed=r["seed"],
            state=r["state"],
            steps=r["steps"],
            n_evals=r["n_evals"],
            last_step=r["last_step"],
            usable=bool(ok and r["n_evals"] > 0 and not short),
        )
        rows.append(row)
    columns = ["run", "study", "job", "arm", *keys, "seed", "state", "steps", "n_evals", "last_step", "usable"]
    frame = pd.DataFrame(rows, columns=columns)
    for col in ("seed", "steps", "last_step"):
        frame[col] = frame[col].astype("Int64")
    for col in ["run", "study", "job", "arm", *keys, "state"]:
        frame[col] = frame[col].astype(object).astype("str")
    return frame


def attach_metadata(runs: pd.DataFrame, frame: pd.DataFrame, columns: list[str] | None = None) -> pd.DataFrame:
    """Prefix rows carrying a `_run` index into `runs` with that run's metadata columns."""
    columns = columns or [c for c in runs.columns if c not in ("job", "n_evals", "last_step", "usable")]
    index = frame[RUN].to_numpy()
    meta = {}
    for col in columns:
        values = runs[col]
        if pd.api.types.is_string_dtype(values):
            cat = pd.Categorical(values)
            meta[col] = pd.Categorical.from_codes(cat.codes[index], cat.categories)
        else:
            meta[col] = values.array.take(index)
    rest = frame.drop(columns=[RUN]).reset_index(drop=True)
    return pd.concat([pd.DataFrame(meta), rest], axis=1)


def _tracked_files(run_dirs: list[Path], study_files: list[Path]) -> list[str]:
    files = [os.path.join(d, name) for d in run_dirs for name in META_FILES]
    return [*map(str, run_dirs), *files, *map(str, study_files)]


def _progress(items, enabled: bool, desc: str):
    if enabled and len(items) > 200:
        try:
            from tqdm import tqdm

            return tqdm(items, desc=desc, unit="run", leave=False)
        except ImportError:
            pass
    return items


def build(
    root: Path, run_dirs: list[Path], study_files: list[Path], progress: bool = False, refused: Sequence[str] = ()
) -> RunSet:
    """Read every run folder (no cache); `refused` are lines about folders not read (links out)."""
    records = [read_run(d, root) for d in _progress(run_dirs, progress, "reading runs")]
    studies = _read_studies(study_files)
    logs = [d / "eval.csv" for d in run_dirs]
    outside = [link_out(p, root) for p in logs]
    frame, log_issues, headers = read_logs([None if o else p for p, o in zip(logs, outside)])
    for r, extra, out in zip(records, log_issues, outside):
        r["issues"].extend([f"eval.csv: {out}"] if out else extra)
    frame = quality.whole_steps(frame, records)
    _count_evals(records, frame)
    quality.check_logs(records, frame, headers, EVAL_COLUMNS)
    arm_keys, expected = _resolve_studies(records, studies)  # with the checks of each study's runs
    quality.check_arms(records, frame)
    has_return = ["return_mean" in h for h in headers]
    runs = _runs_frame(records, has_return)
    for col in EVAL_COLUMNS:
        if col not in frame:
            frame[col] = np.nan
    if len(frame):
        frame = frame.sort_values([RUN, "step"], kind="stable")
    evals = attach_metadata(runs, frame)
    rows = [
        {"study": r["study"], "run": r["run"], "path": (root / r["run"]).as_posix(), "issue": text}
        for r in records
        for text in r["issues"]
    ]
    rows += [
        {"study": name, "run": "", "path": data["_path"], "issue": data["_error"]}
        for name, data in studies.items()
        if "_error" in data
    ]
    rows += [
        {"study": "", "run": "", "path": line.split(": ", 1)[0], "issue": line.split(": ", 1)[1]} for line in refused
    ]
    issues = pd.DataFrame(rows, columns=["study", "run", "path", "issue"]).astype("str")
    expected_frame = pd.DataFrame(expected, columns=["study", "job", "arm", "env", "seed", "run"])
    expected_frame = expected_frame.astype(
        {"study": "str", "job": "str", "arm": "str", "env": "str", "seed": "Int64", "run": "str"}
    )
    return RunSet(root, runs, evals, issues, expected_frame, studies, arm_keys)


def load_runs(root, use_cache: bool = True, cache_dir=None, progress: bool = False) -> RunSet:
    """Load a runs folder, from the Parquet cache when no tracked file changed."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"runs folder {root} does not exist")
    refused: list[str] = []
    run_dirs, study_files = discover(root, refused)
    cache_dir = Path(cache_dir) if cache_dir else root / CACHE_DIR
    key = cache.fingerprint(_tracked_files(run_dirs, study_files), extra=f"{root.resolve()}|{refused}", base=root)
    if use_cache:
        hit = cache.read(cache_dir, "runset", key)
        if hit:
            frames, extra = hit
            return RunSet(
                root,
                frames["runs"],
                frames["evals"],
                frames["issues"],
                frames["expected"],
                extra["studies"],
                extra["arm_keys"],
            )
    runset = build(root, run_dirs, study_files, progress, refused)
    if use_cache:
        frames = {"runs": runset.runs, "evals": runset.evals, "issues": runset.issues, "expected": runset.expected}
        cache.write(cache_dir, "runset", key, frames, {"studies": runset.studies, "arm_keys": runset.arm_keys})
    return runset


def load_train(runset: RunSet, studies=None, columns=None, use_cache: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Train metrics (train.csv) of the runs of `studies` (all when None), with run metadata.

    `columns` limits the parsed metrics (step and update are always kept). Returns
    `(frame, issues)`; issues has the same shape as `RunSet.issues`.
    """
    runs = runset.runs if studies is None else runset.runs[runset.runs["study"].isin(list(studies))]
    runs = runs.reset_index(drop=True)
    paths = [log_path(runset.root / run / "train.csv") for run in runs["run"]]  # or train.csv.gz
    usecols = None if columns is None else list(dict.fromkeys(["step", "update", *columns]))
    key = cache.fingerprint(map(str, paths), extra=f"{runset.root.resolve()}|{usecols}", base=runset.root)
    name = "train-" + cache.fingerprint([], extra=f"{sorted(runs['study'].unique())}|{usecols}")[:12]
    cache_dir = runset.root / CACHE_DIR
    if use_cache and (hit := cache.read(cache_dir, name, key)):
        return hit[0]["train"], hit[0]["issues"]
    outside = [link_out(p, runset.root) for p in paths]
    frame, log_issues, _ = read_logs([None if o else p for p, o in zip(paths, outside)], usecols=usecols)
    for found, out, path in zip(log_issues, outside, paths):
        if out:
            found.append(f"{path.name}: {out}")
    if len(frame):
        frame = frame.sort_values([RUN, "step"], kind="stable")
    train = attach_metadata(runs, frame)
    issues = pd.DataFrame(
        [
            {"study": s, "run": run, "path": (runset.root / run).as_posix(), "issue": text}
            for s, run, found in zip(runs["study"], runs["run"], log_issues)
            for text in found
        ],
        columns=["study", "run", "path", "issue"],
    ).astype("str")
    if use_cache:
        cache.write(cache_dir, name, key, {"train": train, "issues": issues}, {})
    return train, issues
