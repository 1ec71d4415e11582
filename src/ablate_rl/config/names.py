"""Names that become paths: a study, a recipe, a run folder must stay inside their root."""

from __future__ import annotations

import os
import re
from pathlib import Path

SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+=,\-]*")
ALLOWED = "letters, digits and _ . + = , - (not starting with . or -), no / or .."


def unsafe(name: str) -> str | None:
    """Why ``name`` cannot be one folder or file name, or ``None`` when it can."""
    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name):
        return f"{name!r} is not a safe folder name: {ALLOWED}"
    return None


def slug(name: str) -> str:
    """A safe stand-in for an unsafe name (every other character becomes ``_``)."""
    return re.sub(r"[^A-Za-z0-9_.+=,\-]", "_", str(name)).lstrip(".-") or "_"


def inside(path: str | Path, root: str | Path) -> bool:
    """Whether ``path`` (links resolved) lies in ``root`` (links resolved)."""
    real, top = os.path.realpath(path), os.path.realpath(root)
    return real == top or real.startswith(top.rstrip(os.sep) + os.sep)
