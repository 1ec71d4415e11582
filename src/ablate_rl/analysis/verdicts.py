"""claims.csv and claims.md: one row per claim of the paper, with the numbers behind its verdict."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .claims import Claim, Settings, evaluate, evaluate_one
from .load import RunSet
from .tables import format_cell, to_markdown

SHOWN = [
    "id",
    "verdict",
    "a",
    "b",
    "metric",
    "diff",
    "CI 95%",
    "CI family",
    "2 SD",
    "test",
    "p",
    "p (Holm)",
    "seeds",
    "n",
    "tasks",
    "diverged",
    "flags",
    "figure",
]


def _interval(low, high) -> str:
    return f"[{format_cell(low)}, {format_cell(high)}]" if np.isfinite(low) and np.isfinite(high) else ""


def _figure_link(claim: Claim, out_dir: Path) -> str:
    if claim.figure:
        name = claim.figure
    elif claim.metric in ("action_sd", "mass_at_limits"):
        name = "initdist"
    else:
        name = f"{claim.study}_kl" if claim.metric.startswith("kl_") else f"{claim.study}_curves"
    png = Path(out_dir) / f"{name}.png"
    return f"[{name}]({name}.png)" if png.is_file() else ""


def _runs(n_a, n_b) -> str:
    """Runs used per arm: `20 vs 20`, or `20` for a one-sample contrast."""
    if not np.isfinite(n_a):
        return ""
    return f"{n_a:.0f}" if n_b == 0 else f"{n_a:.0f} vs {n_b:.0f}"


def _verdict_text(row) -> str:
    if row["verdict"] == "not significant" and np.isfinite(row["seeds_needed"]):
        return f"not significant (needs {row['seeds_needed']:.0f} seeds/arm/task)"
    if row["verdict"] == "not significant" and row["seeds_needed"] == np.inf:
        return "not significant (needs > 10000 seeds)"
    return row["verdict"]


def display(frame: pd.DataFrame, claims: dict[str, Claim], out_dir: Path) -> pd.DataFrame:
    """The columns shown in claims.md, formatted."""

    def count(x, n):
        return f"{int(x)}/{int(n)}" if np.isfinite(x) and np.isfinite(n) else ""

    rows = []
    for _, r in frame.iterrows():
        claim = claims[r["id"]]
        diverged = count(r["div_a"], r["ended_a"])
        if np.isfinite(r["div_b"]):
            diverged += f" vs {count(r['div_b'], r['ended_b'])} (Fisher p {format_cell(r['p_div'])})"
        rows.append(
            {
                "id": r["id"],
                "verdict": _verdict_text(r),
                "a": r["a"],
                "b": r["b"],
                "metric": r["metric"],
                "diff": r["diff"],
                "CI 95%": _interval(r["ci_low"], r["ci_high"]),
                "CI family": _interval(r["ci_fam_low"], r["ci_fam_high"]),
                "2 SD": r["two_sd"] if isinstance(r["two_sd"], str) else "",
                "test": r["test"] if isinstance(r["test"], str) else "",
                "p": r["p"],
                "p (Holm)": r["p_holm"],
                "seeds": r["seeds_needed"] if r["verdict"] == "not significant" else np.nan,
                "n": _runs(r["n_a"], r["n_b"]),
                "tasks": r["n_tasks"] if np.isfinite(r["n_tasks"]) else "",
                "diverged": diverged,
                "flags": r["flags"] if isinstance(r["flags"], str) else "",
                "figure": _figure_link(claim, out_dir),
            }
        )
    return pd.DataFrame(rows, columns=SHOWN)


def rule_demo(runset: RunSet, claims: list[Claim], settings: Settings, frame: pd.DataFrame) -> pd.DataFrame | None:
    """One claim computed with the survivorship rule and without it (completed runs only):
    the first tested claim whose arms have diverged or failed runs, else the first tested claim."""
    tested = frame[frame["p"].notna() & frame["metric"].isin(["final", "auc"])]
    if tested.empty:
        return None
    bad = tested[(tested["div_a"].fillna(0) + tested["div_b"].fillna(0)) > 0]
    row = (bad if len(bad) else tested).iloc[0]
    claim = next(c for c in claims if c.id == row["id"])
    drop = evaluate_one(runset, claim, settings, rule="drop")
    drop.pop("_contrast", None)
    out = pd.DataFrame(
        [
            {
                "rule": "floor (default)",
                "n": _runs(row["n_a"], row["n_b"]),
                "diff": row["diff"],
                "CI 95%": _interval(row["ci_low"], row["ci_high"]),
                "p (unadjusted)": row["p"],
            },
            {
                "rule": "drop (completed runs only)",
                "n": _runs(drop.get("n_a", np.nan), drop.get("n_b", 0)),
                "diff": drop.get("diff", np.nan),
                "CI 95%": _interval(drop.get("ci_low", np.nan), drop.get("ci_high", np.nan)),
                "p (unadjusted)": drop.get("p", np.nan),
            },
        ]
    )
    out.attrs["claim"] = claim.id
    return out


LEGEND = """\
Each row is one claim of the paper (quoted below the table) as a contrast of arm **a** against arm
**b** (or a constant) on one metric, averaged over the tasks used: `diff` = mean over tasks of
(mean a − mean b). **CI 95%**: Welch t interval, unadjusted (it excludes 0 exactly when `p` < 0.05
for the directional tests). **CI family**: the same at 1 − α/m for the m claims of the study
(Bonferroni; simultaneous). **p (Holm)**: Holm-adjusted over the claims of the study; the verdict
follows from it. **2 SD**: tasks on which the paper's criterion |diff| > 2·sqrt((s₁² + s₂²)/2)
holds. **seeds**: runs per arm and task a decision would need (power 0.8 at α/m for the stated
minimum effect, not the observed one). **diverged**: runs that diverged or failed / runs that
ended, per arm, with Fisher's exact test. Diverged and failed runs enter every statistic by the
survivorship rule (docs/analysis.md). Verdicts: *supported*, *contradicted*, *not significant*,
*not run* (no data: the reason is in claims.csv)."""


def write_claims(
    runset: RunSet,
    claims: list[Claim],
    settings: Settings,
    out_dir: Path,
    search: Sequence[Path] = (),
    use_cache: bool = True,
) -> tuple[list[Path], str]:
    """Evaluate every claim; write claims.csv and claims.md; return the paths and the
    Markdown table (report.md opens with it)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = evaluate(runset, claims, settings, search=[out_dir, *search], use_cache=use_cache)
    by_id = {c.id: c for c in claims}
    frame.to_csv(out_dir / "claims.csv", index=False)
    counts = frame["verdict"].value_counts()
    summary = (
        ", ".join(
            f"{counts[v]} {v}" for v in ("supported", "contradicted", "not significant", "not run") if v in counts
        )
        or "none concerns the studies analysed"
    )
    table = to_markdown(display(frame, by_id, out_dir))
    parts = [
        "# The paper's claims and their verdicts",
        "",
        f"{len(frame)} claims: {summary}.",
        "",
        LEGEND,
        "",
        table,
        "",
        "## The claims, in the paper's words",
        "",
    ]
    for _, r in frame.iterrows():
        c = by_id[r["id"]]
        reason = (
            f" — {r['reason']}" if isinstance(r["reason"], str) and r["reason"] and r["verdict"] == "not run" else ""
        )
        parts.append(
            f"- **{r['id']}** ({c.section}; {_verdict_text(r)}{reason}): “{c.quote.strip()}”"
            + (f" *Note:* {c.note.strip()}" if c.note else "")
        )
    demo = rule_demo(runset, claims, settings, frame)
    if demo is not None:
        parts += [
            "",
            "## The survivorship rule, shown once",
            "",
            f"Claim `{demo.attrs['claim']}` with diverged and failed runs scored by the rule and with them dropped:",
            "",
            to_markdown(demo),
        ]
    (out_dir / "claims.md").write_text("\n".join(parts) + "\n")
    return [out_dir / "claims.csv", out_dir / "claims.md"], f"{len(frame)} claims: {summary}.\n\n{LEGEND}\n\n{table}"
