"""A runs folder's logs without its weights: ``python -m ablate_rl.archive SRC DEST`` (``make archive``).

Run folders live on the machine that trained them, beside checkpoints of up to tens of MB. A
reproduction's results outlive that machine only if their logs are kept elsewhere (generated
files stay out of git: ``results/`` is ignored). This copies, a few MB per study, in
the same layout, every file the analysis and ``benchmarks/learning.py`` read, of every run the
analysis finds (``analysis.load.discover``: symbolic links followed inside ``SRC``): per study
``study.json`` and ``multirun.yaml``, per run ``status.json``, ``eval.csv``, ``train.csv``,
``run.log`` and ``.hydra/*.yaml``. Weights, checkpoints and locks stay behind; linked logs (a
run shared from another study) become copies. So ``make figures RUNS=DEST`` computes what
``RUNS=SRC`` does. A run still training is copied as it stands, its ``status.json`` first (so a
run that finishes during the copy is archived as running, and reported as partial); a later
call brings it up to date. Nothing in ``DEST`` is deleted. Each file is written to a temporary
name and renamed, so an interrupted copy leaves no torn file.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from .analysis.load import discover

STUDY_FILES = ("study.json", "multirun.yaml")
RUN_FILES = ("status.json", "eval.csv", "train.csv", "run.log")  # status first: see above


@dataclass
class Copied:
    runs: int = 0
    files: int = 0  # written: new or changed
    unchanged: int = 0
    bytes: int = 0


def _logs(src: Path) -> tuple[int, list[Path]]:
    """The number of runs the analysis finds under ``src``, and the paths relative to ``src`` of
    their logs and their studies' files."""
    runs, _ = discover(src)
    files = [
        f
        for study in sorted({run.parent for run in runs} | {src})
        if study.is_relative_to(src)
        for f in (study / name for name in STUDY_FILES)
    ]
    for run in runs:
        files += [run / name for name in RUN_FILES] + sorted((run / ".hydra").glob("*.yaml"))
    return len(runs), [f.relative_to(src) for f in files if f.is_file()]


def _same(a: Path, b: Path) -> bool:
    return b.is_file() and a.stat().st_size == b.stat().st_size and a.read_bytes() == b.read_bytes()


def archive(src: Path, dest: Path) -> Copied:
    """Copy the logs of every run under ``src`` into ``dest`` (same relative paths); returns the counts."""
    if not src.is_dir():
        raise SystemExit(f"archive: {src} is not a folder")
    if dest.resolve().is_relative_to(src.resolve()):
        raise SystemExit(f"archive: {dest} lies inside {src}")
    runs, logs = _logs(src)
    out = Copied(runs=runs)
    for rel in logs:
        a, b = src / rel, dest / rel
        if _same(a, b):
            out.unchanged += 1
            continue
        b.parent.mkdir(parents=True, exist_ok=True)
        tmp = b.with_name(f".{b.name}.tmp")
        shutil.copy2(a, tmp)
        os.replace(tmp, b)
        out.files += 1
        out.bytes += a.stat().st_size
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m ablate_rl.archive", description=__doc__.split("\n\n")[0])
    p.add_argument("src", type=Path, help="a runs folder (runs, runs_reduced) or one study of it")
    p.add_argument("dest", type=Path, help="where its logs go, e.g. results/runs_reduced")
    args = p.parse_args(argv)
    c = archive(args.src, args.dest)
    print(
        f"archive: {c.runs} runs from {args.src} into {args.dest}: {c.files} files written "
        f"({c.bytes / 1e6:.1f} MB), {c.unchanged} unchanged",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
