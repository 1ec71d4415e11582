"""Read many small CSV logs fast, and say what was wrong with each.

Logs are flushed row by row, so a killed run may leave a truncated last line, and a run
resumed by an older version may mix columns. Each file is checked with a few byte counts;
files with the same header are then parsed together in one pyarrow call instead of one
pandas call per file (the difference between seconds and minutes on a paper-sized grid).
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
import pandas as pd

from ablate_rl.logger import read_log

RUN = "_run"  # column holding the index of the file a row came from


@dataclass
class _Checked:
    header: bytes | None = None
    body: bytes = b""
    rows: int = 0
    issues: list[str] = field(default_factory=list)


def _check(data: bytes, name: str) -> _Checked:
    """Header + clean body of one log; drops (and reports) a partial last line and bad rows."""
    out = _Checked()
    if not data.strip():
        out.issues.append(f"{name}: empty file")
        return out
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:  # a cell of such bytes becomes text, which _numeric reports and reads as NaN
        data = data.decode("utf-8", errors="replace").encode("utf-8")
        out.issues.append(f"{name}: bytes that are not UTF-8 (read as U+FFFD)")
    if not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]
        out.issues.append(f"{name}: truncated last line (dropped)")
        if not data:
            return out
    header, _, body = data.partition(b"\n")
    commas = header.count(b",")
    rows = body.count(b"\n")
    if b"\n\n" in b"\n" + body or body.count(b",") != commas * rows:
        lines = [line for line in body.split(b"\n") if line.strip()]
        good = [line for line in lines if line.count(b",") == commas]
        if len(good) < len(lines):
            out.issues.append(f"{name}: {len(lines) - len(good)} row(s) with a wrong number of fields (dropped)")
        body, rows = b"".join(line + b"\n" for line in good), len(good)
    out.header, out.body, out.rows = header.strip(), body, rows
    return out


def _parse(header: bytes, body: bytes, usecols) -> pd.DataFrame:
    buffer = io.BytesIO(header + b"\n" + body)
    if usecols is not None:
        present = [c for c in header.decode().split(",") if c in usecols]
        return pd.read_csv(buffer, engine="pyarrow", usecols=present)
    return pd.read_csv(buffer, engine="pyarrow")


def read_logs(paths: list[Path | None], usecols=None) -> tuple[pd.DataFrame, list[list[str]], list[tuple[str, ...]]]:
    """Parse CSV logs into one frame with a `_run` column (index into `paths`).

    Returns `(frame, issues, headers)`: per file, a list of problems (missing, empty,
    truncated, malformed rows, unparseable) and its column names. `None` paths are skipped.
    """
    issues: list[list[str]] = [[] for _ in paths]
    headers: list[tuple[str, ...]] = [() for _ in paths]
    groups: dict[bytes, list[tuple[int, _Checked]]] = {}
    for i, path in enumerate(paths):
        if path is None:
            continue
        try:
            if Path(path).exists() and not Path(path).is_file():  # a FIFO would block forever
                issues[i].append(f"{Path(path).name}: not a regular file")
                continue
            data = read_log(Path(path))  # plain, or the results store's gzip form
        except FileNotFoundError:
            issues[i].append(f"{Path(path).name}: missing")
            continue
        except OSError as error:
            issues[i].append(f"{Path(path).name}: unreadable ({error.strerror or type(error).__name__})")
            continue
        checked = _check(data, Path(path).name)
        issues[i].extend(checked.issues)
        if checked.header is not None:
            headers[i] = tuple(checked.header.decode(errors="replace").split(","))
            if checked.rows:
                groups.setdefault(checked.header, []).append((i, checked))
    frames = []
    for header, members in groups.items():
        try:
            frame = _parse(header, b"".join(c.body for _, c in members), usecols)
            frame[RUN] = np.repeat([i for i, _ in members], [c.rows for _, c in members])
            frames.append(frame)
        except Exception:  # one bad file must not hide the others: parse them one by one
            for i, checked in members:
                try:
                    frame = _parse(header, checked.body, usecols)
                    frame[RUN] = i
                    frames.append(frame)
                except Exception as error:
                    issues[i].append(f"{Path(cast(Path, paths[i])).name}: unparseable ({type(error).__name__})")
    frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({RUN: np.array([], dtype=int)})
    _numeric(frame, paths, issues)
    return frame, issues, headers


def _numeric(frame: pd.DataFrame, paths, issues: list[list[str]]) -> None:
    """Every log column is numeric: text in one becomes NaN, reported for each file it came from."""
    for col in [c for c in frame.columns if c != RUN and not pd.api.types.is_numeric_dtype(frame[c])]:
        numbers = pd.to_numeric(frame[col], errors="coerce")
        bad = numbers.isna() & frame[col].notna() & (frame[col].astype(str).str.strip().str.lower() != "nan")
        for label, n in frame.loc[bad, RUN].value_counts().sort_index().items():
            i = int(cast(int, label))  # RUN holds ints (pandas types index labels as Hashable)
            issues[i].append(f"{Path(paths[i]).name}: {n} non-numeric value(s) in {col} (read as NaN)")
        frame[col] = numbers
