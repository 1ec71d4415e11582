"""The run contract, in one place: run states, the files of a run folder, the keys that are
bookkeeping rather than part of what a run computes, and a run's identity built from them: its
config hash and its folder name (docs/run_contract.md).

Imported by the loop, the study planner, the callbacks, the tools and the analysis; it imports
only the standard library, so any of them can name a run without importing the training code.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any

# -- run states (``status.json`` "state") ------------------------------------------------------
RUNNING = "running"
COMPLETED = "completed"
DIVERGED = "diverged"
FAILED = "failed"
INTERRUPTED = "interrupted"
SKIPPED = "skipped"  # what a launch returns for a run that was already complete (never recorded)
QUEUED = "queued"  # listed in study.json, no status.json yet (the status view's only)
UNKNOWN = "unknown"  # the analysis's label for a run folder without a readable state
#: states a relaunch cannot change: the run trained to its end (or diverged on the way)
FINAL_STATES = (COMPLETED, DIVERGED)
#: every state ``status.json`` may record
RECORDED_STATES = (COMPLETED, RUNNING, FAILED, DIVERGED, INTERRUPTED)

# -- files of a run folder ---------------------------------------------------------------------
STATUS = "status.json"
EVAL_LOG = "eval.csv"
TRAIN_LOG = "train.csv"
CHECKPOINT = "checkpoint.pt"
MODEL = "model.pt"
RUN_LOCK = "run.lock"
STUDY = "study.json"  # the study folder's plan

# -- bookkeeping keys ----------------------------------------------------------------------------
# Three sets, because they answer three questions; tests/test_contract.py checks how they relate.
#: top-level config keys left out of ``config_hash`` (how a run is run, not what it computes)
HASH_EXCLUDED = ("progress", "threads", "run_root", "study", "results_root")
#: ``log.*`` keys left out of ``config_hash``
HASH_EXCLUDED_LOG = ("train_every", "tensorboard", "wandb", "progress_fraction", "progress_minutes")
#: (section, key) -> value: keys added since the identities were pinned (890b011,
#: tests/test_identity_pins.py), left out of ``config_hash`` at the value that computes what every
#: run before them computed, so those runs keep their identity; any other value is hashed
#: (section ``None``: a top-level key). ``device`` is hashed as asked for (``auto``, not what it
#: resolved to): the hash is recomputed wherever a run's records are read, GPU or not.
HASH_NEW_KEYS = {("algo", "precision"): "float32", (None, "device"): "cpu"}


def without_new_keys(cfg: dict) -> dict:
    """``cfg`` (a config as a dict, changed in place) less the ``HASH_NEW_KEYS`` at their value."""
    for (section, key), value in HASH_NEW_KEYS.items():
        node = cfg if section is None else cfg.get(section, {})
        if node.get(key, value) == value:
            node.pop(key, None)
    return cfg


def config_hash(run: Any) -> str:
    """A run's identity: what it computes, i.e. its whole config (a ``config.RunConfig``) less the
    bookkeeping keys above, as 16 hex digits. Equal across studies; pinned by
    tests/test_identity_pins.py."""
    d = dataclasses.asdict(run)
    for k in HASH_EXCLUDED:
        d.pop(k, None)
    for k in HASH_EXCLUDED_LOG:
        d.get("log", {}).pop(k, None)
    without_new_keys(d)
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: overrides left out of a job's folder name (``hydra.job.config.override_dirname.exclude_keys``
#: in conf/config.yaml, which must list exactly these). ``checkpoint.every`` is not among them:
#: runs launched before it could be excluded keep their folder names and hashes.
FOLDER_EXCLUDED = (
    "sweep",
    "budget",
    "study",
    "run_root",
    "progress",
    "threads",
    "debug",
    "hydra.launcher",
    "hydra/launcher",
    "hydra.launcher.n_jobs",
    "hydra.launcher.partition",
    "hydra.launcher.timeout_min",
    "hydra.sweep.dir",
    "hydra.run.dir",
    "log.train_every",
    "log.tensorboard",
    "log.wandb",
    "results_root",
    "log.progress_fraction",
    "log.progress_minutes",
)


def folder_name(override_dirname: str) -> str:
    """A run's folder name in its study folder: ``hydra.job.override_dirname`` (its overrides
    less ``FOLDER_EXCLUDED``, sorted), ``default`` when that is empty. The ``${job_dir:}`` resolver
    of conf/config.yaml and the planner both name folders with it."""
    return override_dirname or "default"


#: overrides that never define an arm of the analysis: bookkeeping, budget and run-time keys
NON_FACTOR_KEYS = frozenset(
    {
        "seed",
        "study",
        "sweep",
        "run_root",
        "results_root",
        "steps",
        "eval.every",
        "eval.episodes",
        "progress",
        "threads",
        "debug",
        "log.train_every",
        "log.progress_fraction",
        "log.progress_minutes",
        "checkpoint.every",
    }
)
