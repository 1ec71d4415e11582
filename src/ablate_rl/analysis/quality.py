"""The quality checks of a loaded runs folder (``load.build`` runs them).

Each check names one thing that keeps a run's numbers from being used as they are, and appends one
line per problem to the run's ``issues``: a short or empty log, odd columns, rows no statistic may
use, a budget or evaluation steps that differ from its arm's, a run resumed under other code,
library versions or precisions mixed in a study, a run outside the study's grid or a duplicate. A
line ending in ``LEFT_OUT`` makes its run unusable (``RunSet.runs["usable"]``).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence

import numpy as np
import pandas as pd

from .csvlog import RUN

LEFT_OUT = " (run left out of the statistics)"  # the suffix of every issue that makes a run unusable
PRECISION_KEYS = {"algo.precision", "algo.cem_precision"}


# -- one run's status -----------------------------------------------------------
def mixed_code(history) -> str | None:
    """Which code wrote which steps, when status.json's attempts ran more than one code."""
    if not isinstance(history, list):
        return None
    wrote = [h for h in history if isinstance(h, dict) and (h.get("to_step") or 0) > (h.get("from_step") or 0)]
    code = lambda h: (h.get("version"), h.get("git_rev"), json.dumps(h.get("versions"), sort_keys=True))  # noqa: E731
    if len({code(h) for h in wrote}) < 2:
        return None
    return ", ".join(
        f"steps {h.get('from_step') or 0}-{h.get('to_step')} by {h.get('version')} ({h.get('git_rev')})" for h in wrote
    )


def resumed_under_other_code(history, issues: list[str]) -> None:
    mixed = mixed_code(history)
    if mixed:
        issues.append(f"resumed under other code: {mixed}")


# -- the logs, run by run ----------------------------------------------------------
def whole_steps(frame: pd.DataFrame, records: list[dict]) -> pd.DataFrame:
    """Drop the rows whose step is not a finite whole number (``inf``, text read as NaN): no grid
    places them; their run is flagged and left out."""
    if not len(frame) or "step" not in frame:
        return frame
    step = frame["step"].to_numpy(dtype=float)
    bad = ~np.isfinite(step) | (step != np.round(step))
    if not bad.any():
        return frame
    for i, n in frame.loc[bad, RUN].value_counts().items():
        records[int(i)]["issues"].append(
            f"eval.csv: {n} row(s) whose step is not a finite whole number (dropped){LEFT_OUT}"
        )
    return frame.loc[~bad].reset_index(drop=True)


def check_logs(records: list[dict], frame: pd.DataFrame, headers: list[tuple], columns: Sequence[str]) -> None:
    """The checks of each run's evaluation log (``n_evals`` and ``last_step`` already counted);
    ``columns``: those every eval.csv of this version has."""
    eval_columns(records, headers, columns)
    stops_short(records)
    no_eval_rows(records)
    if len(frame) and "step" in frame:  # rows no statistic may use
        non_finite_returns(records, frame)
        repeated_steps(records, frame)
        beyond_budget(records)


def eval_columns(records: list[dict], headers: list[tuple], columns: Sequence[str]) -> None:
    """An eval.csv that lacks columns (an older version?), or whose columns differ from the most
    common ones of its study."""
    by_study: dict[str, list[tuple]] = {}
    for r, h in zip(records, headers):
        if h:
            by_study.setdefault(r["study"], []).append(h)
    common = {s: max(set(hs), key=hs.count) for s, hs in by_study.items()}
    for r, header in zip(records, headers):
        if not header:
            continue
        missing = [c for c in columns if c not in header]
        if missing:
            r["issues"].append(f"eval.csv: columns of an older version? missing {missing}")
        elif header != common.get(r["study"]):
            r["issues"].append("eval.csv: columns differ from the other runs of the study")


def stops_short(records: list[dict]) -> None:
    """A completed run whose last evaluation comes before its budget."""
    for r in records:
        if r["state"] == "completed" and r["steps"] is not None and (r["last_step"] or 0) < r["steps"]:
            r["issues"].append(f"stops short: last evaluation at step {r['last_step']} of {r['steps']}")


def no_eval_rows(records: list[dict]) -> None:
    """A completed run without evaluation rows (and no other word about its eval.csv)."""
    for r in records:
        if r["state"] == "completed" and r["n_evals"] == 0 and not any(s.startswith("eval.csv") for s in r["issues"]):
            r["issues"].append("eval.csv: no evaluation rows")


def non_finite_returns(records: list[dict], frame: pd.DataFrame) -> None:
    if "return_mean" not in frame:
        return
    ret = frame["return_mean"].to_numpy(dtype=float)
    bad_return = frame.loc[~np.isfinite(ret), RUN].value_counts()
    for i, r in enumerate(records):
        if bad_return.get(i):
            r["issues"].append(f"eval.csv: {bad_return[i]} non-finite return_mean (NaN or inf){LEFT_OUT}")


def repeated_steps(records: list[dict], frame: pd.DataFrame) -> None:
    repeated = frame.loc[frame.duplicated([RUN, "step"]), RUN].value_counts()
    for i, r in enumerate(records):
        if repeated.get(i):
            r["issues"].append(f"eval.csv: {repeated[i]} repeated step(s){LEFT_OUT}")


def beyond_budget(records: list[dict]) -> None:
    """An evaluation after the run's budget ``steps``."""
    for r in records:
        if r["steps"] is not None and r["last_step"] is not None and r["last_step"] > r["steps"]:
            r["issues"].append(
                f"eval.csv: an evaluation at step {r['last_step']}, beyond the budget steps={r['steps']}{LEFT_OUT}"
            )


# -- the runs of one study --------------------------------------------------------
def outside_grid(runs: list[dict], unmatched) -> None:
    """The runs (indices ``unmatched``) that no job of study.json places."""
    for i in sorted(unmatched):
        runs[i]["issues"].append("not in the grid of study.json")


def mixed_versions(runs: list[dict]) -> None:
    """A study whose runs were made under different library versions: each run says so (arms too)."""
    labels = {r["versions"] for r in runs if r.get("versions")}
    if len(labels) < 2:
        return
    for r in runs:
        arm_labels = {o["versions"] for o in runs if o["arm"] == r["arm"] and o.get("versions")}
        where = f"arm {r['arm']}" if len(arm_labels) > 1 else "study"
        r["issues"].append(
            f"mixed library versions in the {where} ({len(labels)} installs); "
            f"this run: {r.get('versions') or 'not recorded'}"
        )


def mixed_precision(runs: list[dict], arm_keys: list[str]) -> None:
    """Runs of one study computed at different precisions: where precision is a factor of the
    study (``arm_keys``), only an arm that mixes them is flagged (its arms differ on purpose);
    where it is not, every run of the study is, since its contrasts would be confounded with it."""
    labels = {r["precision"] for r in runs if r.get("precision")}
    if len(labels) < 2:
        return
    by_arm: dict[str, set[str]] = {}
    for r in runs:
        if r.get("precision"):
            by_arm.setdefault(r["arm"], set()).add(r["precision"])
    a_factor = bool(PRECISION_KEYS & set(arm_keys))
    for r in runs:
        arm_labels = by_arm.get(r["arm"], set())
        if a_factor and len(arm_labels) < 2:
            continue
        where = f"arm {r['arm']}" if len(arm_labels) > 1 else "study (precision is not one of its factors)"
        shown = arm_labels if len(arm_labels) > 1 else labels
        r["issues"].append(
            f"mixed precisions in the {where} ({'; '.join(sorted(shown))}); "
            f"this run: {r.get('precision') or 'not recorded'}"
        )


def duplicates(runs: list[dict]) -> None:
    """A run of the same arm, env and seed as an earlier one."""
    seen: dict[tuple, str] = {}
    for r in runs:
        cell = (r["arm"], r["values"].get("env"), r["seed"])
        if cell in seen:
            r["issues"].append(f"duplicate of {seen[cell]} (same arm, env and seed)")
        seen.setdefault(cell, r["run"])


# -- the runs of one arm ----------------------------------------------------------
def check_arms(records: list[dict], frame: pd.DataFrame) -> None:
    """Within one (study, arm), every run has the arm's budget and evaluation steps (the most
    common ones); runs that stop early (not completed) need only a prefix of those steps."""
    arms: dict[tuple, list[int]] = {}
    for i, r in enumerate(records):
        arms.setdefault((r["study"], r["arm"]), []).append(i)
    budgets = {key: arm_budget(records, members) for key, members in arms.items()}
    for key, members in arms.items():
        budget_differs(records, members, budgets[key])
    grids = frame.groupby(RUN)["step"].agg(tuple) if len(frame) and "step" in frame else pd.Series(dtype=object)
    for key, members in arms.items():
        eval_steps_differ(records, grids, members, budgets[key])


def arm_budget(records: list[dict], members: list[int]) -> int | None:
    """The most common budget ``steps`` of an arm's runs (``members``)."""
    budgets = Counter(records[i]["steps"] for i in members if records[i]["steps"] is not None)
    return budgets.most_common(1)[0][0] if budgets else None


def budget_differs(records: list[dict], members: list[int], budget: int | None) -> None:
    for i in members:
        r = records[i]
        if budget is not None and r["steps"] is not None and r["steps"] != budget:
            r["issues"].append(f"budget steps={r['steps']} differs from its arm's steps={budget}{LEFT_OUT}")


def eval_steps_differ(records: list[dict], grids: pd.Series, members: list[int], budget: int | None) -> None:
    """A run of the arm's budget whose evaluation steps (``grids``: each run's, by its index) are not
    the arm's: the most common ones of its completed runs; a prefix of them for a run not completed."""
    full = Counter(grids.get(i) for i in members if records[i]["state"] == "completed" and i in grids)
    grid = full.most_common(1)[0][0] if full else None
    for i in members:
        r, mine = records[i], grids.get(i)
        if grid is None or mine is None or r["steps"] != budget:
            continue
        if mine != grid and (r["state"] == "completed" or mine != grid[: len(mine)]):
            r["issues"].append(
                f"eval.csv: evaluation steps differ from its arm's ({len(mine)} steps, the arm's {len(grid)}){LEFT_OUT}"
            )
