"""The completeness report: what each study should have, what it has, what is wrong."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .factors import STATES
from .load import RunSet
from .tables import to_markdown

COUNT_COLUMNS = ["expected", *STATES, "missing", "flagged"]


def _study_dir(runset: RunSet, study: str) -> Path:
    """The folder holding the study's study.json, else `<root>/<study>`."""
    path = runset.studies.get(study, {}).get("_path")
    return Path(path).parent if path else runset.root / study


def missing_runs(runset: RunSet) -> pd.DataFrame:
    """Expected jobs with no run folder: study, arm, env, seed, path (where it would be)."""
    missing = runset.expected[runset.expected["run"].isna()].copy()
    missing["path"] = [
        (_study_dir(runset, s) / j).as_posix() if pd.notna(j) else "" for s, j in zip(missing["study"], missing["job"])
    ]
    return missing[["study", "arm", "env", "seed", "path"]].reset_index(drop=True)


def summary(runset: RunSet) -> pd.DataFrame:
    """Per study and arm: expected, completed, running, failed, diverged, interrupted,
    unknown (no status.json), missing, and flagged (runs with at least one issue)."""
    runs = runset.runs
    keys = ["study", "arm"]
    if runs.empty and runset.expected.empty:  # an empty runs folder
        return pd.DataFrame(columns=[*keys, *COUNT_COLUMNS])
    states = pd.crosstab([runs["study"], runs["arm"]], runs["state"]) if len(runs) else pd.DataFrame()
    expected = runset.expected.groupby(keys).size().rename("expected")
    missing = runset.expected[runset.expected["run"].isna()].groupby(keys).size().rename("missing")
    flagged_runs = set(runset.issues["run"])
    flagged = runs[runs["run"].isin(flagged_runs)].groupby(keys).size().rename("flagged")
    table = pd.concat([expected, states, missing, flagged], axis=1).fillna(0)
    for col in COUNT_COLUMNS:
        table[col] = table[col].astype(int) if col in table else 0
    table = table[COUNT_COLUMNS].reset_index()
    table.columns = [*keys, *COUNT_COLUMNS]
    return table.sort_values(keys, kind="stable").reset_index(drop=True)


def data_flags(runset: RunSet) -> pd.DataFrame:
    """Per study and arm, what makes its statistics suspect: fewer than 3 seeds on a task,
    final scores identical across seeds (a seeding bug's signature), mixed eval grids."""
    from .outcomes import flags, run_outcomes  # outcomes builds on this package's loaders

    rows = []
    for study in sorted(set(runset.runs["study"].astype(str))):
        scored = run_outcomes(runset, study)
        evals = runset.evals[runset.evals["run"].isin(set(scored["run"]))]
        for arm, found in flags(scored, "final", evals=evals).items():
            rows += [{"study": study, "arm": arm, "flag": f} for f in found]
    return pd.DataFrame(rows, columns=["study", "arm", "flag"])


def _sections(runset: RunSet, limit: int) -> list[tuple[str, pd.DataFrame, int]]:
    table = summary(runset)
    missing = missing_runs(runset)
    issues = runset.issues[["path", "issue"]]
    flagged = data_flags(runset)
    return [
        ("Runs per study and arm", table, len(table)),
        ("Missing runs", missing.head(limit), len(missing)),
        ("Runs with problems", issues.head(limit), len(issues)),
        ("Arms with suspect statistics", flagged.head(limit), len(flagged)),
    ]


def report_text(runset: RunSet, limit: int = 200) -> str:
    """Plain-text completeness report for the terminal."""
    out = [f"Completeness of {runset.root} ({len(runset.runs)} run folders, {len(runset.studies)} study.json)"]
    for title, frame, total in _sections(runset, limit):
        out.append(f"\n{title} ({total}):")
        if frame.empty:
            out.append("  none")
        else:
            out.append(frame.to_string(index=False))
            if total > len(frame):
                out.append(f"  ... {total - len(frame)} more")
    return "\n".join(out) + "\n"


def report_markdown(runset: RunSet, limit: int = 200) -> str:
    """The same report as Markdown, for report.md."""
    out = [f"Runs folder `{runset.root}`: {len(runset.runs)} run folders, {len(runset.studies)} study.json.\n"]
    for title, frame, total in _sections(runset, limit):
        out.append(f"### {title} ({total})\n")
        out.append(to_markdown(frame) if not frame.empty else "none\n")
        if total > len(frame):
            out.append(f"\n... {total - len(frame)} more (see `completeness.csv` / `issues.csv`)\n")
    return "\n".join(out)
