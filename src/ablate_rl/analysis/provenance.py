"""Where each study's numbers come from and at what budget: its arms, tasks, seeds and training
steps, and the code revisions, CPUs, dates and library versions that its runs record in
``status.json``, one row per study (``provenance.csv`` and ``provenance.md`` of a report). A run
whose ``status.json`` is missing or malformed counts under ``unrecorded``.
"""

from __future__ import annotations

import datetime as dt
import json
from collections import Counter
from pathlib import Path

import pandas as pd

from ablate_rl.logger import atomic_write_text

from .load import versions_label

COLUMNS = (
    "study",
    "runs",
    "finished",
    "arms",
    "tasks",
    "seeds",
    "steps",
    "commits",
    "cpus",
    "first_start",
    "last_update",
    "versions",
    "unrecorded",
)
FINISHED = ("completed", "diverged")


def _status(path: Path) -> dict | None:
    """A run's status.json as a mapping, or None when it is absent, not a regular file or not a JSON object."""
    try:
        if not path.is_file():
            return None
        status = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return status if isinstance(status, dict) else None


def _date(stamp) -> str | None:
    """A ``started``/``updated`` stamp (Unix seconds or ISO text) as a UTC date, ``YYYY-MM-DD``."""
    if isinstance(stamp, bool):
        return None
    if isinstance(stamp, int | float):
        try:
            return dt.datetime.fromtimestamp(stamp, dt.timezone.utc).date().isoformat()
        except (OverflowError, OSError, ValueError):
            return None
    if isinstance(stamp, str):
        try:
            return dt.datetime.fromisoformat(stamp).date().isoformat()
        except ValueError:
            return None
    return None


def _counted(counter: Counter) -> str:
    """``'a (3), b (1)'``: most frequent first, then by name."""
    return ", ".join(f"{k} ({n})" for k, n in sorted(counter.items(), key=lambda kv: (-kv[1], kv[0])))


def _distinct(values) -> str:
    """``'a, b'``: the distinct values, sorted, missing ones left out."""
    return ", ".join(sorted({str(v) for v in values if pd.notna(v)}))


def _budget(runs: pd.DataFrame) -> dict:
    """A study's arms, tasks, seeds and steps, as its runs record them."""
    seeds = sorted({int(s) for s in runs["seed"] if pd.notna(s)})
    seed_label = f"{len(seeds)} ({seeds[0]}-{seeds[-1]})" if seeds else ""
    steps = _distinct(int(s) for s in runs["steps"] if pd.notna(s))
    return {"arms": runs["arm"].nunique(), "tasks": _distinct(runs["env"]), "seeds": seed_label, "steps": steps}


def study_provenance(runset) -> pd.DataFrame:
    """One row per study of ``runset`` (an ``analysis.load.RunSet``), in ``COLUMNS``."""
    per_study: dict[str, dict[str, Counter]] = {}
    dates: dict[str, list[str]] = {}
    for run, study, state in runset.runs[["run", "study", "state"]].itertuples(index=False):
        acc = per_study.setdefault(str(study), {k: Counter() for k in ("runs", "commits", "cpus", "versions")})
        acc["runs"]["all"] += 1
        acc["runs"]["finished"] += state in FINISHED
        status = _status(Path(runset.root) / str(run) / "status.json")
        if status is None:
            acc["runs"]["unrecorded"] += 1
            continue
        cpu = status.get("cpu")
        model = cpu.get("model") if isinstance(cpu, dict) else None
        acc["commits"][str(status.get("git_rev") or "unrecorded")] += 1
        acc["cpus"][str(model or "unrecorded")] += 1
        acc["versions"][versions_label(status.get("versions")) or "unrecorded"] += 1
        dates.setdefault(str(study), []).extend(
            d for d in (_date(status.get("started")), _date(status.get("updated"))) if d
        )
    rows = []
    for study in sorted(per_study):
        acc, seen = per_study[study], sorted(dates.get(study, []))
        rows.append(
            {
                "study": study,
                "runs": acc["runs"]["all"],
                "finished": acc["runs"]["finished"],
                **_budget(runset.runs[runset.runs["study"].astype(str) == study]),
                "commits": _counted(acc["commits"]),
                "cpus": _counted(acc["cpus"]),
                "first_start": seen[0] if seen else None,
                "last_update": seen[-1] if seen else None,
                "versions": _counted(acc["versions"]),
                "unrecorded": acc["runs"]["unrecorded"],
            }
        )
    return pd.DataFrame(rows, columns=list(COLUMNS))


def write_provenance(runset, out: Path) -> list[Path]:
    """``provenance.csv`` and ``provenance.md`` in ``out``; returns their paths."""
    frame = study_provenance(runset)
    out.mkdir(parents=True, exist_ok=True)
    csv, md = out / "provenance.csv", out / "provenance.md"
    atomic_write_text(csv, frame.to_csv(index=False))
    lines = [
        "| study | runs (finished) | arms | tasks | seeds | steps | commits (runs) | CPUs (runs) | dates "
        "| library versions (runs) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in frame.to_dict("records"):
        first, last = r["first_start"], r["last_update"]
        span = first if first == last else f"{first} to {last}"
        cells = [r["study"], f"{r['runs']} ({r['finished']})", r["arms"], r["tasks"], r["seeds"], r["steps"]]
        lines.append("| " + " | ".join(str(c) for c in [*cells, r["commits"], r["cpus"], span, r["versions"]]) + " |")
    atomic_write_text(md, "\n".join(lines) + "\n")
    return [csv, md]
