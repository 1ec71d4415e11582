"""What a run records in ``status.json`` when an attempt starts: where it runs (host, process,
SLURM job, CPU), under what code (package version, git revision, library versions), and the
history of its attempts, the earlier ones kept from the status a resume finds.
"""

from __future__ import annotations

import os
import socket
import subprocess
import time
from pathlib import Path

from ablate_rl import __version__
from ablate_rl.config import contract as C
from ablate_rl.config.versions import cpu_info, library_versions


def git_rev() -> str:
    """The short git revision of this code, ``unknown`` outside a git checkout."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def where_it_runs() -> dict:
    """The code, the libraries and the machine this process trains with."""
    return {
        "version": __version__,
        "git_rev": git_rev(),
        "versions": library_versions(),
        "cpu": cpu_info(),
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "slurm_job_id": os.environ.get("SLURM_JOB_ID"),
        "slurm_array_job_id": os.environ.get("SLURM_ARRAY_JOB_ID"),
        "slurm_array_task_id": os.environ.get("SLURM_ARRAY_TASK_ID"),
    }


def attempt_history(previous: dict | None) -> list[dict]:
    """The attempts recorded in an earlier ``status.json`` (one made up from its top-level
    fields when it predates the history)."""
    if not previous:
        return []
    history = previous.get("history")
    if isinstance(history, list):
        return [h for h in history if isinstance(h, dict)]
    return [
        {
            "attempt": previous.get("attempts", 1),
            "version": previous.get("version"),
            "git_rev": previous.get("git_rev"),
            "versions": previous.get("versions"),
            "from_step": previous.get("resumed_from") or 0,
            "to_step": previous.get("step"),
            "state": previous.get("state"),
            "started": previous.get("started"),
            "host": previous.get("host"),
            "notes": [],
        }
    ]


def starting_status(steps: int, config_hash: str, previous: dict | None, step: int, notes: list[str]) -> dict:
    """``status.json`` of an attempt starting at ``step`` of ``steps``; ``previous``: the status the
    earlier attempts left (or None); ``notes``: what the resume had to fall back on."""
    status = {
        "state": C.RUNNING,
        "step": step,
        "steps": steps,
        "wall_time": 0.0,
        "error": None,
        "diverged_metric": None,
        "config_hash": config_hash,
        **where_it_runs(),
        "started": time.time(),
        "resumed_from": step if step else None,
        "attempts": int((previous or {}).get("attempts", 0)) + 1,
    }
    status["history"] = attempt_history(previous) + [
        {
            "attempt": status["attempts"],
            "version": __version__,
            "git_rev": status["git_rev"],
            "versions": status["versions"],
            "from_step": step,
            "to_step": step,
            "state": C.RUNNING,
            "started": status["started"],
            "host": status["host"],
            "notes": list(notes),
        }
    ]
    return status
