"""Taking over a run folder: the lock that makes it this launch's, the refusal of a folder that
another configuration or other library versions wrote, and the checkpoint a resume starts from
(the newest one whose rows the CSV logs still hold).
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from filelock import FileLock, Timeout

from ablate_rl.config import contract as C
from ablate_rl.config.versions import differences, library_versions
from ablate_rl.logger import complete_rows
from ablate_rl.run import checkpoint


class RunLocked(RuntimeError):
    """The folder is not this launch's to write (held by another process, or another config)."""


class VersionMismatch(RunLocked):
    """The run's checkpoint was written under other library versions: resuming would mix them."""


@contextmanager
def locked(run_dir: Path) -> Iterator[None]:
    """Hold the folder's lock, made here if need be; refused at once while another process holds it."""
    run_dir.mkdir(parents=True, exist_ok=True)
    lock = FileLock(run_dir / C.RUN_LOCK)
    try:
        lock.acquire(timeout=0)
    except Timeout:
        raise RunLocked(
            f"{run_dir} is being written by another process (lock {run_dir / C.RUN_LOCK} is held)"
        ) from None
    try:
        yield
    finally:
        lock.release()


def refuse_other_config(run_dir: Path, config_hash: str, previous: dict | None) -> None:
    """Refuse a folder whose ``status.json`` (``previous``) names another configuration."""
    if previous and previous.get("config_hash") not in (None, config_hash):
        raise RunLocked(
            f"{run_dir} holds a run of a different configuration "
            f"(config_hash {previous.get('config_hash')} != {config_hash}); "
            f"choose another study name or remove the folder"
        )


def refuse_other_versions(run_dir: Path, previous: dict | None) -> None:
    """Refuse to resume a checkpoint trained under other library versions than these."""
    changed = differences(previous.get("versions"), library_versions()) if previous else []
    if changed and checkpoint.exists(run_dir):
        raise VersionMismatch(
            f"{run_dir} was trained up to step {(previous or {}).get('step')} under other "
            f"library versions ({', '.join(changed)}); resume it with those "
            f"versions, or remove the folder to train it anew"
        )


def resume_state(run_dir: Path, config_hash: str, notes: list[str]) -> dict | None:
    """The newest checkpoint whose rows the logs still hold (None: none to resume); what was
    skipped is said on stderr and appended to ``notes``; a checkpoint of another configuration
    is refused."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            state = checkpoint.load(run_dir, accept=lambda state: logs_hold(run_dir, state))
        except checkpoint.Unusable as e:
            raise checkpoint.Unusable(
                f"{e}; the logs lost rows the run had written, so it cannot resume: remove {run_dir} to train it anew"
            ) from None
    for w in caught:
        notes.append(str(w.message))
        print(f"warning: {w.message}", file=sys.stderr, flush=True)
    if state is not None and state["config_hash"] != config_hash:
        raise RunLocked(f"{run_dir / C.CHECKPOINT} belongs to another configuration")
    return state


def logs_hold(run_dir: Path, state: dict) -> str | None:
    """Why the CSV logs cannot continue from ``state`` (fewer complete rows than it saw)."""
    for name, key in ((C.EVAL_LOG, "eval_rows"), (C.TRAIN_LOG, "train_rows")):
        expected = state["loop"][key]
        rows = complete_rows(run_dir / name)
        if expected and rows is None:
            return f"{name} is missing, it had {expected} rows at step {state['loop']['step']}"
        if expected and rows < expected:
            return f"{name} has {rows} complete rows, it had {expected} at step {state['loop']['step']}"
    return None
