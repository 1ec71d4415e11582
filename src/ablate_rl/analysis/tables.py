"""Write tables as CSV, Markdown and LaTeX (no `tabulate` needed)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ablate_rl.logger import atomic_write_text


def format_cell(value, digits: int = 3) -> str:
    """A compact cell: 3 significant digits for floats, blank for missing, ✓ for True."""
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return ""
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return "✓" if value else ""
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def to_markdown(frame: pd.DataFrame, digits: int = 3) -> str:
    """A GitHub-flavoured Markdown table (numbers right-aligned)."""
    if frame.empty:
        return "_(empty)_\n"
    header = [str(c) for c in frame.columns]
    numeric = [_numeric(frame[c]) for c in frame.columns]
    rows = [[format_cell(v, digits).replace("|", "\\|") for v in row] for row in frame.itertuples(index=False)]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" if n else "---" for n in numeric) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def to_latex(frame: pd.DataFrame, caption: str | None = None, label: str | None = None, digits: int = 3) -> str:
    """A booktabs LaTeX table (pandas' writer, cells formatted like the Markdown)."""
    cells = frame.map(lambda v: format_cell(v, digits).replace("✓", "CHECKMARK"))
    align = "".join("r" if _numeric(frame[c]) else "l" for c in frame.columns)
    latex = cells.to_latex(index=False, caption=caption, label=label, escape=True, column_format=align)
    return latex.replace("CHECKMARK", r"\checkmark")


def _numeric(column: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(column) and not pd.api.types.is_bool_dtype(column)


def write_table(
    frame: pd.DataFrame, out_dir: Path, name: str, caption: str | None = None, columns: list[str] | None = None
) -> list[Path]:
    """`name.csv` (every column, full precision), `name.md` and `name.tex` (the `columns`
    shown, all by default); returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.{ext}" for ext in ("csv", "md", "tex")]
    shown = frame[columns] if columns else frame
    atomic_write_text(paths[0], frame.to_csv(index=False))
    atomic_write_text(paths[1], to_markdown(shown))
    atomic_write_text(paths[2], to_latex(shown, caption=caption, label=f"tab:{name}"))
    return paths
