"""Atomic, verified checkpoints that load without unpickling arbitrary objects.

``save`` writes ``checkpoint.pt`` through a temporary file, keeps the previous one as
``checkpoint.prev.pt`` and records size and sha256 in ``checkpoint.json``; each record is
written before its file is moved into place, so a kill at any point leaves at least one
checkpoint that verifies. ``load`` verifies the latest against its record and falls back
to the previous one, with a warning, when it is truncated, corrupt or refused by the
caller (``accept``); discarding every checkpoint is warned about too. Loading uses
``torch.load(weights_only=True)``, every tensor mapped to the cpu: a run on a GPU (``device``)
resumes by copying the state into its agent, on whatever device that agent is, so its
checkpoints load on a machine without one too.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path
from typing import cast

import torch

from ablate_rl.logger import read_json, write_json

LATEST, PREVIOUS = "checkpoint", "checkpoint.prev"


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save(run_dir: Path, state: dict, step: int) -> None:
    run_dir = Path(run_dir)
    tmp = run_dir / f"{LATEST}.pt.tmp"
    try:
        with open(tmp, "wb") as f:
            torch.save(state, f)
            f.flush()
            os.fsync(f.fileno())
    except (OSError, RuntimeError) as e:  # torch reports a short write as RuntimeError
        tmp.unlink(missing_ok=True)
        raise OSError(
            f"could not write a checkpoint in {run_dir} (disk full or file-size limit?): "
            f"{str(e).splitlines()[0]}; the previous checkpoint is intact"
        ) from e
    record = {"file": f"{LATEST}.pt", "size": tmp.stat().st_size, "sha256": _sha256(tmp), "step": step}
    if _verified(run_dir, LATEST) is not None:  # the record first: prev.json always describes prev.pt
        prev = cast(dict, read_json(run_dir / f"{LATEST}.json"))  # not None: _verified just read it
        (run_dir / f"{PREVIOUS}.pt").unlink(missing_ok=True)
        write_json(run_dir / f"{PREVIOUS}.json", {**prev, "file": f"{PREVIOUS}.pt"})
        os.replace(run_dir / f"{LATEST}.pt", run_dir / f"{PREVIOUS}.pt")
    os.replace(tmp, run_dir / f"{LATEST}.pt")
    write_json(run_dir / f"{LATEST}.json", record)


def _verified(run_dir: Path, name: str) -> Path | None:
    record, path = read_json(run_dir / f"{name}.json"), run_dir / f"{name}.pt"
    if record is None or not path.exists():
        return None
    if path.stat().st_size != record.get("size") or _sha256(path) != record.get("sha256"):
        return None
    return path


def exists(run_dir: Path) -> bool:
    """Whether a checkpoint file is there (intact or not: ``load`` decides that)."""
    return any((Path(run_dir) / f"{name}.pt").exists() for name in (LATEST, PREVIOUS))


def load(run_dir: Path, accept=None) -> dict | None:
    """The newest intact checkpoint's state that ``accept(state)`` takes, or ``None``.

    ``accept`` returns ``None`` to take a state, else why not. Skipping the latest is a
    warning; skipping every checkpoint there is is a warning that says the work is lost,
    unless it was ``accept`` that refused them all: then ``Unusable`` says why.
    """
    run_dir = Path(run_dir)
    skipped: list[str] = []
    refusals = 0
    for name in (LATEST, PREVIOUS):
        path = run_dir / f"{name}.pt"
        if not path.exists():
            if (run_dir / f"{name}.json").exists():
                skipped.append(f"{path.name} is missing (its record {name}.json is there)")
            continue
        if _verified(run_dir, name) is None:
            skipped.append(f"{path.name} is truncated or corrupt (size/sha256 mismatch against {name}.json)")
            continue
        state = torch.load(path, weights_only=True, map_location="cpu")
        why = accept(state) if accept else None
        if why is None:
            if skipped:
                warnings.warn(f"{run_dir}: {'; '.join(skipped)}; resuming from {path.name}", stacklevel=2)
            return state
        refusals += 1
        skipped.append(f"{path.name} cannot be used ({why})")
    if refusals:
        raise Unusable(f"{run_dir}: no checkpoint can be resumed: {'; '.join(skipped)}")
    if skipped:
        warnings.warn(
            f"{run_dir}: {'; '.join(skipped)}; no intact checkpoint is left: training again from step 0", stacklevel=2
        )
    return None


class Unusable(RuntimeError):
    """Checkpoints are intact but none can be resumed (its logs lost rows it had seen)."""


def remove(run_dir: Path) -> None:
    for name in (LATEST, PREVIOUS):
        for suffix in (".pt", ".json"):
            (Path(run_dir) / f"{name}{suffix}").unlink(missing_ok=True)
