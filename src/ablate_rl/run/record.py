"""What a run folder records about itself, and whether the records agree (docs/run_contract.md).

A run's identity, its config hash, is recorded in ``status.json``, in ``model.pt`` (a completed
run's weights) and, computably, in ``.hydra/config.yaml`` (read only when neither of the others
records one: validating a config is slow). A run is finished (``completed`` or
``diverged``) only when ``status.json`` says so, every record there agrees, its logs
(``eval.csv``, ``train.csv`` or its ``.gz`` form) are regular files, and a completed run's last
evaluation is at its final step; a logs-only run (no ``model.pt``, as in the results store) is
valid. Anything else that holds a record is
``damaged`` (one line says why) and is never trained over without ``--retrain-damaged``;
a folder whose records name another identity than a job's is that job's ``mismatch``.
"""

from __future__ import annotations

import collections
import os
import pickle
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ablate_rl.config import contract as C
from ablate_rl.config.names import inside
from ablate_rl.logger import is_regular, json_problem, log_path, number, read_json, tail_row

NEW = "new"  # nothing recorded: the job has not run
DAMAGED = "damaged"  # records that are unreadable, disagree, or a finished run without its logs
MISMATCH = "mismatch"  # the folder records another identity than the job's
LOGS = (C.EVAL_LOG, C.TRAIN_LOG)


@dataclass
class Record:
    dir: Path
    status: dict | None = None
    hashes: dict[str, str] = field(default_factory=dict)  # file -> the config hash it records
    problems: list[str] = field(default_factory=list)
    lost_logs: list[str] = field(default_factory=list)  # the logs a finished run lacks

    def state(self, identity: str | None = None) -> str:
        """``new``, a recorded state, ``damaged``, or (given the job's ``identity``) ``mismatch``."""
        if identity is not None and self.mismatch(identity):
            return MISMATCH
        if self.problems:
            return DAMAGED
        return NEW if self.status is None else str(self.status["state"])

    def mismatch(self, identity: str) -> str | None:
        """Why this folder is not the run ``identity`` computes (one line), or ``None``."""
        other = {where: h for where, h in self.hashes.items() if h != identity}
        if not other:
            return None
        where, h = next(iter(other.items()))
        return (
            f"{self.dir} holds a run of another configuration ({where} records config_hash {h}, "
            f"the job's is {identity})"
        )

    @property
    def why(self) -> str:
        return "; ".join(self.problems)


_MODEL_HASHES: dict[tuple, str] = {}  # (path, inode, size, mtime) -> hash: the planner asks often


def model_hash(path: Path) -> str | None:
    """The config hash ``model.pt`` records (``None``: no model.pt); raises ``ValueError`` when unreadable."""
    if not os.path.lexists(path):
        return None
    if not is_regular(path):
        raise ValueError("model.pt is not a regular file")
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_ino, st.st_size, st.st_mtime_ns)
    if key not in _MODEL_HASHES:
        _MODEL_HASHES[key] = _load_model_hash(path)
    return _MODEL_HASHES[key]


class _Left:
    """What a torch or numpy object of a ``torch.save`` pickle becomes in ``_SavedValues``: nothing."""

    def __new__(cls, *args, **kwargs):
        return object.__new__(cls)

    def __init__(self, *args, **kwargs):
        pass

    def __setstate__(self, state):
        pass


class _SavedValues(pickle.Unpickler):
    """The pickle of a ``torch.save`` archive read without torch: plain values (dicts, strings,
    numbers) as they are, every other object (a tensor, its storage) a ``_Left``; it runs no code of
    the file's, as ``torch.load(weights_only=True)``."""

    def find_class(self, module: str, name: str):
        return collections.OrderedDict if (module, name) == ("collections", "OrderedDict") else _Left

    def persistent_load(self, pid):
        return None


def _saved_without_torch(path: Path) -> object | None:
    """What ``torch.save`` wrote to ``path``, its tensors left out, read without importing torch (the
    status view and the planner read every finished run's model.pt); ``None`` where the file is not
    such an archive: ``torch.load`` then says why."""
    try:
        with zipfile.ZipFile(path) as archive:
            pickles = [n for n in archive.namelist() if n.count("/") == 1 and n.endswith("/data.pkl")]
            if len(pickles) != 1:
                return None
            with archive.open(pickles[0]) as f:
                return _SavedValues(f).load()
    except Exception:  # not a zip, a truncated one, a pickle this reader does not follow
        return None


def _load_model_hash(path: Path) -> str:
    saved = _saved_without_torch(path)
    if saved is None:
        import torch  # deferred: only for a model.pt the torch-free reader cannot read

        try:
            saved = torch.load(path, weights_only=True, map_location="cpu", mmap=True)
        except Exception as e:  # torch raises many kinds on a foreign or truncated file
            raise ValueError(f"model.pt is unreadable ({type(e).__name__})") from None
    value = saved.get("config_hash") if isinstance(saved, dict) else None
    if not isinstance(value, str):
        raise ValueError("model.pt records no config_hash")
    return value


def hydra_hash(run_dir: Path) -> str | None:
    """The config hash of ``.hydra/config.yaml`` (``None`` when absent or not a valid run config)."""
    path = run_dir / ".hydra" / "config.yaml"
    if not is_regular(path):
        return None
    from omegaconf import DictConfig, OmegaConf

    from ablate_rl.run.config import validate  # deferred: validating loads the algorithms (torch)

    try:
        cfg = OmegaConf.load(path)
        return C.config_hash(validate(cfg)) if isinstance(cfg, DictConfig) else None
    except Exception:  # an older or hand-edited config: not a record this code can read
        return None


def last_evaluation_problem(run_dir: Path, status: dict) -> str | None:
    """Why ``eval.csv`` disagrees with a completed ``status.json`` (the loop evaluates at the
    final step, so its last complete row is at ``status["step"]``), or ``None``."""
    step = number(status.get("step"), int)
    row = tail_row(run_dir / C.EVAL_LOG)
    last = number((row or {}).get("step"), int)
    if row is None:
        return f"completed, but {C.EVAL_LOG} holds no complete evaluation row"
    if step is not None and last != step:
        return f"completed at step {step}, but the last evaluation of {C.EVAL_LOG} is at step {row.get('step')}"
    return None


#: every file ``inspect`` may read
READ = (C.STATUS, C.MODEL, C.EVAL_LOG, C.TRAIN_LOG, C.TRAIN_LOG + ".gz", ".hydra/config.yaml")


def inspect(run_dir: Path, root: Path | None = None) -> Record:
    """Read what ``run_dir`` records; never raises on a malformed file. With ``root``, a file
    linking outside it is not read: the run is damaged."""
    run_dir = Path(run_dir)
    rec = Record(run_dir)
    if not os.path.lexists(run_dir):
        return rec
    if root is not None:
        out = [name for name in READ if os.path.lexists(run_dir / name) and not inside(run_dir / name, root)]
        if out:
            rec.problems.append(f"{out[0]} links to {os.path.realpath(run_dir / out[0])}, outside {root} (not read)")
            return rec
    status_path = run_dir / C.STATUS
    problem = json_problem(status_path)
    status = read_json(status_path)
    if problem:
        rec.problems.append(problem)
    elif status is not None:
        if status.get("state") not in C.RECORDED_STATES:
            rec.problems.append(f"{C.STATUS} records no known state ({str(status.get('state'))[:40]!r})")
        else:
            rec.status = status
        if isinstance(status.get("config_hash"), str):
            rec.hashes[C.STATUS] = status["config_hash"]
    try:
        model = model_hash(run_dir / C.MODEL)
    except ValueError as e:
        rec.problems.append(str(e))
        model = None
    if model is not None:
        rec.hashes[C.MODEL] = model
    elif not rec.hashes and os.path.lexists(run_dir / ".hydra"):  # the only record left (validating is slow)
        hydra = hydra_hash(run_dir)
        if hydra is not None:
            rec.hashes[".hydra/config.yaml"] = hydra
    if len(set(rec.hashes.values())) > 1:
        rec.problems.append(
            "its records disagree: " + ", ".join(f"{where} says config_hash {h}" for where, h in rec.hashes.items())
        )
    state = (rec.status or {}).get("state")
    if state in C.FINAL_STATES:
        for name in LOGS:
            path = log_path(run_dir / name)
            if not is_regular(path):
                what = (
                    "a dangling link" if os.path.islink(path) else "not a regular file" if path.exists() else "missing"
                )
                rec.problems.append(f"{state}, but {name} is {what}")
                rec.lost_logs.append(name)
        if state == C.COMPLETED and not rec.lost_logs:
            problem = last_evaluation_problem(run_dir, rec.status or {})
            if problem:
                rec.problems.append(problem)
    elif rec.status is None and not rec.problems and model is not None:
        rec.problems.append(f"{C.MODEL} is there but {C.STATUS} is missing")
    return rec
