"""The run's record of truth: flushed CSV logs and an atomic ``status.json``."""

from __future__ import annotations

import csv
import errno
import gzip
import json
import logging
import math
import os
import stat
import sys
import tempfile
import zlib
from pathlib import Path
from typing import Any


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so readers see the old or the new file, never a torn one."""
    atomic_write_bytes(path, text.encode())


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """``atomic_write_text`` for bytes: a temporary file beside ``path``, fsync, rename; on any
    failure (a full disk) the temporary file is removed and ``path`` is as it was."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


NO_SPACE = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def write_json(path: Path, data: dict) -> None:
    """Atomically; on a full disk, in place over the old file (its blocks are already there)."""
    text = json.dumps(data, indent=2, sort_keys=True, default=str) + "\n"
    try:
        atomic_write_text(path, text)
    except OSError as e:
        if e.errno not in NO_SPACE or not path.exists():
            raise
        with open(path, "r+") as f:
            f.write(text)
            f.truncate()
            f.flush()
            os.fsync(f.fileno())


class RunLogHandler(logging.FileHandler):
    """``run.log``: a record that cannot be written (disk full) costs one line on stderr, once,
    instead of logging's traceback for every record."""

    def handleError(self, record):
        if not getattr(self, "_failed", False):
            self._failed = True
            error = sys.exc_info()[1]
            print(
                f"warning: cannot write {self.baseFilename} ({getattr(error, 'strerror', None) or error}); "
                f"its records are dropped",
                file=sys.stderr,
                flush=True,
            )


def complete_rows(path: Path) -> int | None:
    """Complete data rows (header excluded) of a CSV log, ``None`` when it is missing."""
    try:
        with open(path, "rb") as f:
            lines = f.read().count(b"\n")
    except FileNotFoundError:
        return None
    return max(lines - 1, 0)


def is_regular(path: Path) -> bool:
    """Whether ``path`` is a regular file (links followed): folders, FIFOs and devices are never opened."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):  # missing, unreadable, a name too long, a NUL byte
        return False


def read_json(path: Path) -> dict | None:
    """A JSON object file, or ``None`` when it is missing, not a regular file, unreadable, not
    UTF-8, not JSON or not an object (every caller reads it with ``.get``)."""
    if not is_regular(path):
        return None
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        return None
    return data if isinstance(data, dict) else None


def json_problem(path: Path) -> str | None:
    """Why ``path`` exists but ``read_json`` cannot use it (one line), or ``None``."""
    if not os.path.lexists(path) or read_json(path) is not None:
        return None
    if not is_regular(path):
        return (
            f"{Path(path).name} is not a regular file"
            if os.path.exists(path)
            else f"{Path(path).name} is a dangling link"
        )
    return f"{Path(path).name} is not a JSON object (unreadable, not UTF-8, malformed or another type)"


GZ = ".gz"


def log_path(path: Path) -> Path:
    """The file holding the log ``path`` (``train.csv``): itself, or its gzip form ``path.gz``
    (the results store's) when only that is there."""
    path = Path(path)
    gz = path.with_name(path.name + GZ)
    return gz if not os.path.lexists(path) and os.path.lexists(gz) else path


def read_log(path: Path) -> bytes:
    """The bytes of a log, plain or gzip-compressed (``log_path``); raises ``FileNotFoundError``
    when neither is there and ``OSError`` when it is not a regular file or a corrupt gzip."""
    path = log_path(path)
    if os.path.exists(path) and not is_regular(path):
        raise OSError(errno.EINVAL, "not a regular file", str(path))
    data = path.read_bytes()
    if path.name.endswith(GZ):
        try:
            return gzip.decompress(data)
        except (EOFError, gzip.BadGzipFile, zlib.error) as e:
            raise OSError(errno.EINVAL, f"corrupt gzip ({e})", str(path)) from None
    return data


def number(value, kind=float):
    """``value`` as a finite ``kind`` (``int``/``float``), or ``None`` (text, NaN, a list...)."""
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return kind(x) if math.isfinite(x) and not isinstance(value, bool) else None


def tail_row(path: Path) -> dict | None:
    """The header and last complete row of a CSV, read from its two ends (a gzip log whole)."""
    path = log_path(path)
    if not is_regular(path):  # a FIFO would block
        return None
    try:
        if path.name.endswith(".gz"):
            text = read_log(path).decode(errors="replace")
            header, lines = text.partition("\n")[0], text.split("\n")
        else:
            with open(path, "rb") as f:
                header = f.readline().decode(errors="replace").rstrip("\n")
                size = f.seek(0, os.SEEK_END)
                f.seek(max(0, size - 65536))
                lines = f.read().decode(errors="replace").split("\n")
    except OSError:
        return None
    complete = [ln for ln in lines[:-1] if ln]  # the text after the last newline may be torn
    if not header or not complete or complete[-1] == header:
        return None
    return dict(zip(header.split(","), complete[-1].split(",")))


class CSVLog:
    """Append-only CSV with columns fixed by the first row; each row is flushed.

    ``resume_rows`` truncates an existing file to its header plus that many rows (the
    count stored in the checkpoint), so rows written after the checkpoint are rewritten
    identically instead of duplicated.
    """

    def __init__(self, path: Path, resume_rows: int | None = None):
        self.path = Path(path)
        self.columns: list[str] | None = None
        self.rows = 0
        self.listeners: list = []  # called with each row after it is written (live sinks)
        if resume_rows and not self.path.exists():
            raise FileNotFoundError(f"{self.path} is missing, the checkpoint expects {resume_rows} rows")
        if resume_rows is not None and self.path.exists():
            self._truncate(resume_rows)
        else:
            self.path.write_text("")
        self._file = open(self.path, "a", newline="")
        self._writer: csv.DictWriter | None = None
        if self.columns:
            self._writer = csv.DictWriter(self._file, self.columns)

    def _truncate(self, rows: int) -> None:
        with open(self.path, newline="") as f:
            lines = f.readlines()
        complete = [ln for ln in lines if ln.endswith("\n")]  # a torn last line is dropped
        if not complete:
            self.path.write_text("")
            return
        if len(complete) - 1 < rows:
            raise RuntimeError(f"{self.path} has {len(complete) - 1} complete rows, the checkpoint expects {rows}")
        keep = complete[: rows + 1]
        atomic_write_text(self.path, "".join(keep))
        self.columns = next(csv.reader(keep[:1]))
        self.rows = rows

    def write(self, row: dict[str, Any]) -> None:
        if self._writer is None:
            self.columns = list(row)
            self._writer = csv.DictWriter(self._file, self.columns)
            self._writer.writeheader()
        extra = set(row) - set(self._writer.fieldnames)  # the header: self.columns
        if extra:
            raise KeyError(f"{self.path.name}: new columns {sorted(extra)} after the header was written")
        self._writer.writerow({k: _fmt(v) for k, v in row.items()})
        self._file.flush()
        self.rows += 1
        for listener in self.listeners:
            listener(row)

    def close(self) -> None:
        self._file.close()


def _fmt(v: Any) -> Any:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return v


class MetricMean:
    """Averages update metrics over a logging interval (NaN entries are skipped)."""

    def __init__(self):
        self.sums: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.updates = 0

    def add(self, metrics: dict[str, float]) -> None:
        self.updates += 1
        for k, v in metrics.items():
            if k not in self.sums:
                self.sums[k], self.counts[k] = 0.0, 0
            if not math.isnan(v):
                self.sums[k] += v
                self.counts[k] += 1

    def pop(self) -> dict[str, float]:
        out = {k: (self.sums[k] / self.counts[k] if self.counts[k] else math.nan) for k in self.sums}
        self.sums, self.counts, self.updates = {}, {}, 0
        return out
