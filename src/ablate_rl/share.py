"""Runs shared across studies: a job that computes exactly what a finished run of another study
computed is not trained again.

A run's identity is its config hash (``loop.config_hash``: the whole config minus bookkeeping
keys, the study name among them), recorded in ``status.json``. Before a multirun starts, each of
its jobs that has not run yet is looked up among the finished runs (``completed`` or
``diverged``) of the other studies under the same run root. A match becomes a *shared* run
folder: its own ``status.json`` (the source's, with ``shared_from`` naming the source folder,
relative) and links to the source's ``eval.csv``, ``train.csv`` and ``model.pt``. Hydra still
writes the job's own ``.hydra/`` there, so the analysis reads this study's factors from it and
the run counts as a member of both studies; relaunching skips it like any finished run.
"""

from __future__ import annotations

import os
from pathlib import Path

from ablate_rl.logger import read_json, write_json

FINISHED = ("completed", "diverged")
LINKED = ("eval.csv", "train.csv", "model.pt")


def finished_runs(run_root: Path, exclude_study: str) -> dict[str, Path]:
    """config_hash -> folder of every finished, unshared run under ``run_root`` outside one study."""
    index: dict[str, Path] = {}
    for status_path in sorted(Path(run_root).glob("*/*/status.json")):
        run = status_path.parent
        if run.parent.name == exclude_study or run.is_symlink():
            continue
        status = read_json(status_path)
        if not isinstance(status, dict) or status.get("state") not in FINISHED or status.get("shared_from"):
            continue
        if status.get("config_hash"):
            index.setdefault(status["config_hash"], run)
    return index


def materialize(job_dir: Path, source: Path) -> None:
    """Make ``job_dir`` a shared copy of the finished run ``source`` (links, not copies)."""
    job_dir.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        target = source / name
        if target.exists():
            link = job_dir / name
            if link.is_symlink() or link.exists():
                link.unlink()
            link.symlink_to(os.path.relpath(target, job_dir))
    status = dict(read_json(source / "status.json") or {})
    status["shared_from"] = os.path.relpath(source, job_dir)
    write_json(job_dir / "status.json", status)


def share(jobs, run_root: Path, study: str, dry_run: bool = False) -> dict[str, str]:
    """Materialize every not-yet-run job of ``jobs`` that a finished run elsewhere already computed
    (``dry_run``: only say which). Returns ``{job folder name: source folder relative to the run root}``.
    """
    pending = [j for j in jobs if j.run is not None and j.state == "new"]
    if not pending:
        return {}
    index = finished_runs(run_root, study)
    shared = {}
    for job in pending:
        source = index.get(job.identity)
        if source is not None:
            if not dry_run:
                materialize(job.dir, source)
            shared[job.dir.name] = source.relative_to(run_root).as_posix()
    return shared
