"""A runs folder's finished runs into the results store: ``python -m ablate_rl.tools.archive SRC [DEST]``
(``make archive RUNS=runs_reduced``; DEST defaults to ``results``).

Writes exactly the store's form (``ablate_rl.launch.results``; docs/run_contract.md):
``DEST/<budget>/<study>/<job>/{status.json, eval.csv, train.csv.gz, .hydra/*.yaml}`` per finished
run (``completed`` or ``diverged``, its records agreeing: ``record.inspect``) and
``DEST/<budget>/<study>/study.json``. No weights, checkpoints or ``run.log``. A shared run
becomes a full copy; a file that links outside ``SRC`` is never read (its run is left out).
Every other run (running, failed, interrupted, damaged, without a status) is left out and
counted. Each file is written through a temporary file and renamed, and a file whose bytes are
already there is not touched, so a second call writes nothing (``train.csv.gz`` is a
deterministic gzip). A write that fails (a full disk, a file where a folder goes) stops the
archive with one line and leaves no temporary file. Nothing in ``DEST`` is deleted.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from ablate_rl.cli import prog_name
from ablate_rl.config import contract as C
from ablate_rl.config.names import inside
from ablate_rl.launch.results import HYDRA_FILES, TRAIN_GZ, budget_of, gzip_bytes
from ablate_rl.logger import atomic_write_bytes, is_regular, log_path, read_log
from ablate_rl.run.record import NEW, inspect

DEFAULT_DEST = Path("results")


class ArchiveError(SystemExit):
    """One line, then exit 1."""

    def __init__(self, message: str):
        super().__init__(f"error: archive: {message}")


@dataclass
class Archived:
    runs: int = 0  # stored (written or unchanged)
    files: int = 0  # written: new or changed
    unchanged: int = 0
    bytes: int = 0
    written: list[str] = field(default_factory=list)  # runs with a file written, relative to DEST
    left_out: list[tuple[str, str]] = field(default_factory=list)  # (run, why)

    def summary(self, src: Path, dest: Path) -> str:
        why = Counter(w.split(":")[0] for _, w in self.left_out)
        left = ", ".join(f"{n} {w}" for w, n in sorted(why.items())) or "none"
        return (
            f"archive: {self.runs} finished runs from {src} into {dest}: {len(self.written)} runs written "
            f"({self.files} files, {self.bytes / 1e6:.2f} MB), {self.runs - len(self.written)} runs unchanged "
            f"({self.unchanged} files); left out: {left}"
        )


def run_files(run: Path, src: Path) -> dict[str, bytes]:
    """The stored form of the finished run ``run``: relative name -> bytes (``ValueError``: why not)."""
    paths = {C.STATUS: run / C.STATUS, C.EVAL_LOG: log_path(run / C.EVAL_LOG), TRAIN_GZ: log_path(run / C.TRAIN_LOG)}
    paths.update({name: run / name for name in HYDRA_FILES if os.path.lexists(run / name)})
    for name, path in paths.items():
        if not inside(path, src):
            raise ValueError(f"links outside: {name} is a link to {os.path.realpath(path)}, outside {src}")
        if not is_regular(path):
            raise ValueError(f"unreadable: {name} is not a regular file")
    try:
        out = {name: path.read_bytes() for name, path in paths.items() if name not in (C.EVAL_LOG, TRAIN_GZ)}
        out[C.EVAL_LOG] = read_log(paths[C.EVAL_LOG])
        out[TRAIN_GZ] = gzip_bytes(read_log(paths[TRAIN_GZ]))
    except OSError as e:
        raise ValueError(f"unreadable: {e.strerror or e}") from None
    return out


def write(path: Path, data: bytes) -> bool:
    """Write ``data`` at ``path`` unless it holds those bytes already; returns whether it wrote."""
    try:
        if is_regular(path) and path.stat().st_size == len(data) and path.read_bytes() == data:
            return False
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, data)
    except OSError as e:
        raise ArchiveError(f"cannot write {path}: {e.strerror or e}; nothing of it was left behind") from None
    return True


def archive(src: Path, dest: Path = DEFAULT_DEST) -> Archived:
    """Store every finished run under ``src`` in ``dest``; returns what was written and left out."""
    from ablate_rl.analysis.load import discover  # deferred: pandas

    src, dest = Path(src), Path(dest)
    if not src.is_dir():
        raise ArchiveError(f"{src} is not a folder")
    if os.path.lexists(dest) and not dest.is_dir():
        raise ArchiveError(f"{dest} is not a folder")
    if dest.resolve().is_relative_to(src.resolve()):
        raise ArchiveError(f"{dest} lies inside {src}")
    refused: list[str] = []
    runs, _ = discover(src, refused)
    out = Archived(left_out=[("", f"links outside: {r}") for r in refused])
    studies: dict[Path, Path] = {}  # dest study folder -> source study.json
    for run in runs:
        record = inspect(run, root=src)
        state = record.state()
        if state not in C.FINAL_STATES:
            out.left_out.append(
                (str(run), "no status" if state == NEW else f"{state}: {record.why}" if record.why else state)
            )
            continue
        try:
            files = run_files(run, src)
        except ValueError as e:
            out.left_out.append((str(run), str(e)))
            continue
        target = dest / budget_of(run) / run.parent.name / run.name
        wrote = [write(target / name, data) for name, data in files.items()]
        out.runs += 1
        out.files += sum(wrote)
        out.unchanged += len(wrote) - sum(wrote)
        out.bytes += sum(len(d) for d, w in zip(files.values(), wrote) if w)
        if any(wrote):
            out.written.append(target.relative_to(dest).as_posix())
        study_json = run.parent / C.STUDY
        if is_regular(study_json) and inside(study_json, src):
            studies[target.parent] = study_json
    for folder, study_json in sorted(studies.items()):
        data = study_json.read_bytes()
        if write(folder / C.STUDY, data):
            out.files += 1
            out.bytes += len(data)
        else:
            out.unchanged += 1
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog=prog_name("tools.archive"), description=__doc__.split("\n\n")[0])
    p.add_argument("src", type=Path, help="a runs folder (runs, runs_reduced), one study of it, or one run")
    p.add_argument("dest", type=Path, nargs="?", default=DEFAULT_DEST, help="the results store (default: results)")
    args = p.parse_args(argv)
    try:
        done = archive(args.src, args.dest)
    except ArchiveError as e:
        print(e.code, file=sys.stderr)
        return 1
    for run in done.written:
        print(f"written: {args.dest / run}")
    for run, why in done.left_out:
        print(f"left out ({why}){': ' + run if run else ''}")
    print(done.summary(args.src, args.dest))
    return 0


if __name__ == "__main__":
    sys.exit(main())
