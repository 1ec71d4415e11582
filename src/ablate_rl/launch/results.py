"""The results store: the logs of finished runs, kept where they outlive the machine that trained
them (committed to the repository; format and size in docs/run_contract.md).

``<results_root>/<budget>/<study>/<job>/`` holds, per finished run (``completed`` or
``diverged``), ``status.json``, ``eval.csv``, ``train.csv.gz`` (deterministic gzip: a rewrite is
byte-identical) and ``.hydra/{config,overrides,hydra}.yaml``; per study ``study.json``. No
weights. ``<budget>`` is the run's Hydra budget choice (``paper`` when it has none).
``python -m ablate_rl.tools.archive`` writes it. A launch resumes from it: a new job whose config hash
is that of a finished run stored under its budget (its own study first, then any other) is
*restored* into the runs folder as a logs-only finished run, and not trained again; ``study.json``
lists it under ``"restored"``. So the runs folder stays the one place a study is read from, and
archiving it again rewrites nothing.
"""

from __future__ import annotations

import gzip
import io
import os
import shutil
from pathlib import Path
from typing import Any

import yaml

from ablate_rl.config import contract as C
from ablate_rl.logger import atomic_write_bytes, is_regular, read_log
from ablate_rl.run.record import NEW, inspect

TRAIN_GZ = C.TRAIN_LOG + ".gz"
HYDRA_FILES = (".hydra/config.yaml", ".hydra/overrides.yaml", ".hydra/hydra.yaml")
RUN_FILES = (C.STATUS, C.EVAL_LOG, TRAIN_GZ, *HYDRA_FILES)  # what a stored run holds, exactly
DEFAULT_BUDGET = "paper"
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def gzip_bytes(data: bytes) -> bytes:
    """``data`` gzip-compressed with no file name and mtime 0: the same bytes on every call."""
    buffer = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, compresslevel=9, mtime=0) as f:
        f.write(data)
    return buffer.getvalue()


def budget_of(run_dir: Path) -> str:
    """The run's Hydra budget choice (``.hydra/hydra.yaml``: ``hydra.runtime.choices.budget``)."""
    path = Path(run_dir) / ".hydra" / "hydra.yaml"
    try:
        data: Any = yaml.load(path.read_text(), Loader=_Loader) if is_regular(path) else None
        budget = data["hydra"]["runtime"]["choices"].get("budget")
    except Exception:  # missing, unreadable or another shape: the run has no budget choice
        return DEFAULT_BUDGET
    return str(budget) if isinstance(budget, str) and budget and "/" not in budget else DEFAULT_BUDGET


def stored_runs(results: Path, budget: str, study: str) -> dict[str, Path]:
    """config_hash -> stored finished run under ``results/<budget>/``, ``study``'s own first."""
    base = Path(results) / budget
    index: dict[str, Path] = {}
    if not base.is_dir():
        return index
    folders = sorted(base.glob(f"*/*/{C.STATUS}"), key=lambda p: (p.parent.parent.name != study, str(p)))
    for status_path in folders:
        run = status_path.parent
        rec = inspect(run, root=results)
        if rec.state() in C.FINAL_STATES and C.STATUS in rec.hashes:
            index.setdefault(rec.hashes[C.STATUS], run)
    return index


def restore_run(job, source: Path) -> None:
    """Make ``job.dir`` the logs-only finished run ``source`` (its status.json last, so a kill
    in between leaves a job that is new)."""
    job.dir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source / C.EVAL_LOG, job.dir / f".{C.EVAL_LOG}.tmp")
    os.replace(job.dir / f".{C.EVAL_LOG}.tmp", job.dir / C.EVAL_LOG)
    atomic_write_bytes(job.dir / C.TRAIN_LOG, read_log(source / C.TRAIN_LOG))
    if source.parent.name == job.dir.parent.name and source.name == job.dir.name:
        (job.dir / ".hydra").mkdir(exist_ok=True)
        for name in HYDRA_FILES:
            if is_regular(source / name):
                atomic_write_bytes(job.dir / name, (source / name).read_bytes())
    else:  # another study's run: this study's factors
        job.write_hydra_files()
    atomic_write_bytes(job.dir / C.STATUS, (source / C.STATUS).read_bytes())


def restore(jobs, launch, dry_run: bool = False, also_new=frozenset()) -> dict[str, str]:
    """Restore every new job of ``jobs`` (and those in ``also_new``) that a finished run of the
    results store computed (``dry_run``: only say which). Returns ``{job: source relative to the
    results root}``."""
    pending = [j for j in jobs if j.run is not None and (j.dir.name in also_new or j.state == NEW)]
    if not pending:
        return {}
    index = stored_runs(launch.results, launch.budget, launch.study)
    restored = {}
    for job in pending:
        source = index.get(job.identity)
        if source is not None:
            if not dry_run:
                restore_run(job, source)
            restored[job.dir.name] = source.relative_to(launch.results).as_posix()
    return restored
