"""Runs shared across studies: a job that computes exactly what a finished run of another study
computed is not trained again.

A run's identity is its config hash (``contract.config_hash``: the whole config minus bookkeeping
keys, the study name among them). Before a multirun starts, each of its jobs that has not run
yet is looked up among the finished runs (``completed`` or ``diverged``, their records agreeing:
``record.inspect``) of the other studies under the same run root. A match becomes a *shared* run
folder: its own ``status.json`` (the source's, with ``shared_from`` naming the source folder,
relative), hard links to the source's ``eval.csv``, ``train.csv`` and ``model.pt`` (copies where
the filesystem has no hard links), so deleting the source study loses nothing, and its own
``.hydra/`` (``study.Job.write_hydra_files``: this study's factors). The analysis reads it like any
run, so it counts as a member of both studies; relaunching skips it like any finished run. A
share made by an earlier version (symbolic links) whose source is gone is set aside and shared
or trained anew (``study.prepare``).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ablate_rl.config import contract as C
from ablate_rl.logger import log_path, read_json, write_json
from ablate_rl.run.record import NEW, inspect

LINKED = (C.EVAL_LOG, C.TRAIN_LOG, C.MODEL)


def finished_runs(run_root: Path, exclude_study: str) -> dict[str, Path]:
    """config_hash -> folder of every finished, unshared run under ``run_root`` outside one study."""
    index: dict[str, Path] = {}
    for status_path in sorted(Path(run_root).glob(f"*/*/{C.STATUS}")):
        run = status_path.parent
        if run.parent.name == exclude_study or run.is_symlink() or run.parent.is_symlink():
            continue
        rec = inspect(run, root=run_root)
        if rec.state() not in C.FINAL_STATES or (rec.status or {}).get("shared_from"):
            continue
        if C.STATUS in rec.hashes:
            index.setdefault(rec.hashes[C.STATUS], run)
    return index


def link_or_copy(source: Path, target: Path) -> None:
    """``target`` becomes a hard link to ``source`` (a copy across filesystems), replacing what is there."""
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.unlink(missing_ok=True)
    try:
        os.link(source, tmp)
    except OSError:
        shutil.copy2(source, tmp)
    os.replace(tmp, target)


def materialize(job_dir: Path, source: Path) -> None:
    """Make ``job_dir`` a shared copy of the finished run ``source`` (hard links); its status.json last."""
    job_dir.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        target = log_path(source / name)
        if target.is_file():
            link_or_copy(target, job_dir / target.name)
    status = dict(read_json(source / C.STATUS) or {})
    status["shared_from"] = os.path.relpath(source, job_dir)
    write_json(job_dir / C.STATUS, status)


def share(jobs, run_root: Path, study: str, dry_run: bool = False, also_new=frozenset()) -> dict[str, str]:
    """Materialize every not-yet-run job of ``jobs`` (and those in ``also_new``: set aside) that a
    finished run elsewhere already computed (``dry_run``: only say which). Returns
    ``{job folder name: source folder relative to the run root}``.
    """
    pending = [j for j in jobs if j.run is not None and (j.dir.name in also_new or j.state == NEW)]
    if not pending:
        return {}
    index = finished_runs(run_root, study)
    shared = {}
    for job in pending:
        source = index.get(job.identity)
        if source is not None:
            if not dry_run:
                job.write_hydra_files()  # before the status: a kill in between leaves a job that is new
                materialize(job.dir, source)
            shared[job.dir.name] = source.relative_to(run_root).as_posix()
    return shared
