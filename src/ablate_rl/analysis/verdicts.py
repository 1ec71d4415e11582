"""claims.csv and claims.md: one row per claim (the paper's, then the project's own), with the
numbers behind its verdict."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ablate_rl.logger import atomic_write_text

from .claims import VERDICTS, Claim, Settings, evaluate, evaluate_one
from .load import RunSet
from .tables import format_cell, to_markdown

SHOWN = [
    "id",
    "verdict",
    "scope",
    "a",
    "b",
    "metric",
    "diff",
    "CI 95%",
    "CI family",
    "decided by",
    "2 SD",
    "test",
    "p",
    "p (Holm)",
    "p (Holm, report)",
    "n",
    "tasks",
    "diverged",
    "flags",
    "figure",
]


def _interval(low, high) -> str:
    return f"[{format_cell(low)}, {format_cell(high)}]" if np.isfinite(low) and np.isfinite(high) else ""


def _figure_link(claim: Claim, out_dir: Path) -> str:
    if claim.all_of or claim.two_sd_of:
        return ""
    if claim.figure:
        name = claim.figure
    elif claim.algo:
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


def _text(x) -> bool:
    return isinstance(x, str) and bool(x)


def _finite(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and bool(np.isfinite(x))


def verdict_text(row) -> str:
    """The verdict and what happened: why a test did not decide, and whether more seeds could."""
    verdict, m = row["verdict"], row.get("min_effect", np.nan)
    if verdict == "too small":
        return f"too small: significant, but the effect {format_cell(row['diff'])} is below the minimum of {m:g}"
    if verdict == "not informative":
        return f"not informative: {row['reason']}" if isinstance(row.get("reason"), str) and row["reason"] else verdict
    if verdict != "not significant":
        return verdict
    needed, run = row.get("seeds_needed", np.nan), row.get("min_n", np.nan)
    enough = _finite(needed) and _finite(run) and needed <= run
    directional = row.get("expect") in ("greater", "less")
    if directional and _finite(row.get("diff")) and abs(row["diff"]) < m:
        where = f"on {row['decided_by']}" if isinstance(row.get("decided_by"), str) and row["decided_by"] else ""
        text = f"not significant: effect {format_cell(row['diff'])} {where} below the minimum of {m:g}".replace(
            "  ", " "
        )
        if enough:
            return f"{text}: more seeds would not decide it"
        return text + (
            f" (power 0.8 for {m:g} needs {needed:.0f} seeds/arm/task, {run:.0f} run)" if _finite(needed) else ""
        )
    if _finite(needed) and not enough:
        ran = f", {run:.0f} run" if _finite(run) else ""
        return f"not significant (needs {needed:.0f} seeds/arm/task for power 0.8 at the minimum effect{ran})"
    if needed == np.inf:
        return "not significant (needs > 10000 seeds)"
    if enough:
        return f"not significant ({run:.0f} seeds/arm/task already give power 0.8 at the minimum effect)"
    return verdict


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
                "id": r["id"]
                + (" †" if isinstance(r["revised_after_results"], str) and r["revised_after_results"] else ""),
                "verdict": verdict_text(r),
                "scope": r["scope"] if isinstance(r["scope"], str) else "",
                "a": r["a"],
                "b": r["b"],
                "metric": r["metric"],
                "diff": r["diff"],
                "CI 95%": _interval(r["ci_low"], r["ci_high"]),
                "CI family": _interval(r["ci_fam_low"], r["ci_fam_high"]),
                "decided by": r["decided_by"] if isinstance(r["decided_by"], str) else "",
                "2 SD": r["two_sd"] if isinstance(r["two_sd"], str) else "",
                "test": r["test"] if isinstance(r["test"], str) else "",
                "p": r["p"],
                "p (Holm)": r["p_holm"],
                "p (Holm, report)": r["p_holm_all"],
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
    out.attrs["lost_runs"] = bool(len(bad))
    return out


LEGEND = """\
Each row is one claim (quoted below the table) as a contrast of arm **a** against arm **b** (or a
constant) on one metric, over the tasks its **scope** names: *each* (every task must hold on its own;
intersection-union), *some* (at least one task, Bonferroni over the tasks) or *mean* (the average
over tasks, only where the paper speaks of the whole). `diff` and **CI 95%** (unadjusted) are those of
the task that **decides** (each: the weakest task; some: the strongest; mean: the average). **CI
family**: the same at 1 − α/m for the m claims of the study. **p (Holm)**: Holm over the claims of
the study: **the verdict follows it**. **p (Holm, report)**: Holm over every tested claim of the
paper, shown beside it (claims.csv also has Benjamini-Hochberg's q and the verdict under the
report-wide Holm). A directional claim is *supported* when its test rejects and the effect reaches the
stated minimum effect (*too small* otherwise); an equivalence or non-inferiority claim when its
interval lies inside the margin; tasks on which no arm leaves its initial return are *not
informative* for those. **2 SD**: tasks meeting the paper's |diff| > 2·sqrt((s₁² + s₂²)/2).
**diverged**: runs that diverged or failed / runs that ended, per arm, with Fisher's exact test; they
enter every statistic by the survivorship rule (docs/analysis.md). † = revised after the first
verdicts (what and why below). Verdicts: *supported*, *contradicted*, *too small*, *not
significant*, *not informative*, *not run* (no data: the reason is in claims.csv)."""


def _summary(frame: pd.DataFrame) -> str:
    counts = frame["verdict"].value_counts()
    return ", ".join(f"{counts[v]} {v}" for v in VERDICTS if v in counts) or "none concerns the studies analysed"


def _report_wide(frame: pd.DataFrame) -> str:
    """The line on multiplicity over the whole report."""
    tested = frame[frame["origin"].eq("paper") & frame["p_holm_all"].notna()]
    if tested.empty:
        return ""
    supported = tested["verdict"].eq("supported")
    kept = (supported & tested["verdict_all"].eq("supported")).sum()
    fdr = (supported & (tested["q_bh_all"] < 0.05)).sum()
    return (
        f"Multiplicity: verdicts use Holm within each study (per-study family-wise error 0.05). Over all "
        f"{len(tested)} tested claims of the paper (combined claims, decided by the claims they combine, are not "
        f"among them), Holm (family-wise error 0.05 for the whole report) keeps {kept} of their "
        f"{int(supported.sum())} supported verdicts, Benjamini-Hochberg (false discovery rate 0.05) keeps {fdr}."
    )


def _words(frame: pd.DataFrame, by_id: dict[str, Claim]) -> list[str]:
    parts = []
    for _, r in frame.iterrows():
        c = by_id[r["id"]]
        reason = (
            f" — {r['reason']}" if isinstance(r["reason"], str) and r["reason"] and r["verdict"] == "not run" else ""
        )
        scope = f" Scope *{c.scope}*: “{c.scope_words}”." if c.scope_words else ""
        revised = f" *Revised after results:* {c.revised_after_results}" if c.revised_after_results else ""
        parts.append(
            f"- **{r['id']}** ({c.section}; {verdict_text(r)}{reason}): “{c.quote.strip()}”{scope}"
            + (f" *Note:* {c.note.strip()}" if c.note else "")
            + revised
        )
    return parts


def evaluate_claims(
    runset: RunSet, claims: list[Claim], settings: Settings, out_dir: Path, search: Sequence[Path] = (), use_cache=True
) -> pd.DataFrame:
    """Every claim's verdict row; data files are looked up in ``out_dir``, then ``search``."""
    return evaluate(runset, claims, settings, search=[Path(out_dir), *search], use_cache=use_cache)


def write_claims(
    runset: RunSet,
    claims: list[Claim],
    settings: Settings,
    out_dir: Path,
    search: Sequence[Path] = (),
    use_cache: bool = True,
    frame: pd.DataFrame | None = None,
) -> tuple[list[Path], str]:
    """Evaluate every claim (unless ``frame`` holds ``evaluate_claims``' verdicts); write claims.csv
    and claims.md (figure links to the PNGs already in ``out_dir``); return the paths and the
    Markdown table of the paper's claims (report.md opens with it)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if frame is None:
        frame = evaluate_claims(runset, claims, settings, out_dir, search, use_cache)
    by_id = {c.id: c for c in claims}
    atomic_write_text(out_dir / "claims.csv", frame.to_csv(index=False))
    paper, own = frame[frame["origin"] == "paper"], frame[frame["origin"] == "project"]
    table = to_markdown(display(paper, by_id, out_dir))
    head = f"{len(paper)} claims of the paper: {_summary(paper)}."
    wide = _report_wide(frame)
    parts = ["# The paper's claims and their verdicts", "", head, "", wide, "", LEGEND, "", table, ""]
    if len(own):
        parts += [
            "## The project's own claims",
            "",
            f"{len(own)} claims beyond the paper (counted apart): {_summary(own)}.",
            "",
            to_markdown(display(own, by_id, out_dir)),
            "",
        ]
    parts += ["## The claims, in their words", "", *_words(frame, by_id)]
    demo = rule_demo(runset, claims, settings, frame)
    if demo is not None:
        parts += [
            "",
            "## The survivorship rule, shown once",
            "",
            f"Claim `{demo.attrs['claim']}` with diverged and failed runs scored by the rule and with them dropped:"
            if demo.attrs["lost_runs"]
            else f"No tested claim has a diverged or failed run yet, so the two rules agree; claim "
            f"`{demo.attrs['claim']}` shows the comparison:",
            "",
            to_markdown(demo),
        ]
    atomic_write_text(out_dir / "claims.md", "\n".join(parts) + "\n")
    return [out_dir / "claims.csv", out_dir / "claims.md"], "\n\n".join(filter(None, [head, wide, LEGEND, table]))
