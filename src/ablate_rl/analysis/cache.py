"""Parquet cache of loaded frames, invalidated by the sizes and mtimes of the files read."""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

import pandas as pd

CACHE_VERSION = "1"  # bump when the loader's output changes shape


def _code_signature() -> str:
    """Sizes and mtimes of the analysis modules: editing the loader invalidates the cache."""
    here = Path(__file__).parent
    return ";".join(f"{p.name}:{p.stat().st_size}:{p.stat().st_mtime_ns}" for p in sorted(here.glob("*.py")))


def fingerprint(paths, extra: str = "", base=None) -> str:
    """Hash of (path, size, mtime_ns) of every path; a missing path hashes as missing.
    With `base`, paths are hashed relative to it, so the same folder named by another path
    (relative, absolute, through a link) keeps its key."""
    digest = hashlib.sha1(f"{CACHE_VERSION}|{_code_signature()}|{extra}".encode())
    for path in paths:
        name = os.path.relpath(path, base) if base is not None else path
        try:
            st = os.stat(path)
            digest.update(f"{name}\t{st.st_size}\t{st.st_mtime_ns}\n".encode())
        except OSError:
            digest.update(f"{name}\t-\n".encode())
    return digest.hexdigest()


def read(cache_dir: Path, name: str, key: str) -> tuple[dict[str, pd.DataFrame], dict] | None:
    """Frames and metadata stored under `name` if their key matches, else None."""
    meta_path = Path(cache_dir) / f"{name}.json"
    try:
        meta = json.loads(meta_path.read_text())
        if meta.get("key") != key:
            return None
        frames = {part: pd.read_parquet(Path(cache_dir) / f"{name}.{part}.parquet") for part in meta["parts"]}
    except (OSError, ValueError, KeyError):
        return None
    except Exception:  # a corrupt parquet file is a cache miss, never an error
        return None
    return frames, meta.get("extra", {})


def write(cache_dir: Path, name: str, key: str, frames: dict[str, pd.DataFrame], extra: dict) -> bool:
    """Store frames (parquet) and metadata (json); a read-only runs folder only warns."""
    try:
        Path(cache_dir).mkdir(parents=True, exist_ok=True)
        for part, frame in frames.items():
            frame.to_parquet(Path(cache_dir) / f"{name}.{part}.parquet", index=False)
        meta = {"key": key, "parts": list(frames), "extra": extra}
        tmp = Path(cache_dir) / f"{name}.json.tmp"
        tmp.write_text(json.dumps(meta))
        os.replace(tmp, Path(cache_dir) / f"{name}.json")
        return True
    except OSError as error:
        warnings.warn(f"analysis cache not written to {cache_dir}: {error}", stacklevel=2)
        return False
