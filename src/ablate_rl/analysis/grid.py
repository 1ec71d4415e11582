"""A study's arms and expected grid, from its runs and (when present) its study.json.

An *entity* is an observed run or an expected job: a dict with `values` (factor -> value),
`overridden` (factor keys its overrides set), `cfg` (resolved job config, or None when only
overrides are known), `seed` and `job` (folder name). Values an entity does not know are
filled with the study's default: the most common value among runs that did not override
that key (None when no such run is known). The arm keys are the factors (other than the task and the seed) that vary.
"""

from __future__ import annotations

import itertools
from collections import Counter

from .factors import GROUP_KEYS, NOT_ARM_KEYS, arm_label, config_value, is_factor_key, normalize_value

DEFAULT = "default"


def job_entity(job: dict) -> dict:
    """An expected job of study.json (`{"dir": ..., "overrides": {key: value}}`)."""
    overrides = {k.lstrip("+~"): v for k, v in (job.get("overrides") or {}).items()}
    values = {k: normalize_value(k, v) for k, v in overrides.items() if is_factor_key(k)}
    if "env.name" in values:  # env=dmc env.name=finger_spin: the task is finger_spin, as its run's config says
        values["env"] = values["env.name"]
    seed = overrides.get("seed")
    return {"values": values, "overridden": set(values), "cfg": None, "seed": _int_or_none(seed), "job": job.get("dir")}


def _int_or_none(value):
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def _mode(values):
    values = [v for v in values if v is not None]
    return Counter(values).most_common(1)[0][0] if values else None


def factor_keys(entities: list[dict], study_json: dict | None) -> list[str]:
    """Group keys, then study.json factor keys, then any other overridden key (sorted)."""
    declared = [k for k in (study_json or {}).get("factors", {}) if is_factor_key(k)]
    extra = sorted({k for e in entities for k in e["overridden"]} - set(GROUP_KEYS) - set(declared))
    return list(dict.fromkeys([*GROUP_KEYS, *declared, *extra]))


def fill_values(entities: list[dict], keys: list[str]) -> None:
    """Give every entity a value for every key (config first, then the study's default)."""
    for e in entities:
        if e["cfg"] is not None:
            for k in keys:
                if e["values"].get(k) is None:
                    e["values"][k] = config_value(e["cfg"], k)
    known = [e for e in entities if e["cfg"] is not None]
    for k in keys:
        default = _mode(e["values"].get(k) for e in known if k not in e["overridden"])
        for e in entities:
            if e["values"].get(k) is None:
                e["values"][k] = default if e["cfg"] is None else None


def arm_keys(entities: list[dict], keys: list[str], study_json: dict | None) -> list[str]:
    """Factors whose value varies within the study, in study.json's order when declared.

    A single-arm study is labelled by its declared factors (other than algo), else `all`.
    """
    varying = [k for k in keys if k not in NOT_ARM_KEYS and len({e["values"].get(k) for e in entities}) > 1]
    declared = [k for k in (study_json or {}).get("factors", {}) if k in keys and k not in NOT_ARM_KEYS]
    if not varying:
        return [k for k in declared if k != "algo"]
    return list(dict.fromkeys([*(k for k in declared if k in varying), *varying]))


def label(entity: dict, keys: list[str]) -> str:
    return arm_label({k: entity["values"].get(k) or DEFAULT for k in keys}, keys)


def expected_grid(runs: list[dict], study_json: dict | None, keys: list[str], arms: list[str]) -> list[dict]:
    """Expected jobs: study.json's job list, else the product of factor values over seeds."""
    factors = {k: v for k, v in (study_json or {}).get("factors", {}).items()}
    axes = {}
    for k in [*arms, "env"]:
        if k in factors:
            axes[k] = list(dict.fromkeys(normalize_value(k, v) for v in factors[k]))
        else:
            axes[k] = list(dict.fromkeys(r["values"].get(k) for r in runs))
    seeds = factors.get("seed") or sorted({r["seed"] for r in runs if r["seed"] is not None})
    template = {k: _mode(r["values"].get(k) for r in runs) for k in keys}
    grid = []
    for combo in itertools.product(*axes.values(), seeds):
        values = {**template, **dict(zip(axes, combo[:-1]))}
        grid.append({"values": values, "overridden": set(), "cfg": None, "seed": _int_or_none(combo[-1]), "job": None})
    return grid


def resolve_study(runs: list[dict], study_json: dict | None) -> tuple[list[str], list[dict]]:
    """Fill values, find the arm keys, label runs and jobs (`entity["arm"]`).

    Returns `(arm_keys, expected)`; `expected` are the jobs the study should have.
    """
    jobs = [job_entity(j) for j in (study_json or {}).get("jobs", [])]
    entities = runs + jobs
    keys = factor_keys(entities, study_json)
    fill_values(entities, keys)
    arms = arm_keys(entities, keys, study_json)
    expected = jobs or expected_grid(runs, study_json, keys, arms)
    for e in runs + expected:
        e["arm"] = label(e, arms)
    return arms, expected


def match(expected: list[dict], runs: list[dict]) -> tuple[list[int | None], set[int]]:
    """Pair expected jobs with observed runs: by folder name, then by (arm, env, seed).

    Returns the matched run index per expected job (None: missing) and the unmatched runs.
    """
    free = set(range(len(runs)))
    by_job = {r["job"]: i for i, r in enumerate(runs)}
    matched: list[int | None] = [None] * len(expected)
    for j, e in enumerate(expected):
        i = by_job.get(e["job"]) if e["job"] is not None else None
        if i is not None and i in free:
            matched[j] = i
            free.discard(i)
    by_cell: dict[tuple, list[int]] = {}
    for i in sorted(free):
        r = runs[i]
        by_cell.setdefault((r["arm"], r["values"].get("env"), r["seed"]), []).append(i)
    for j, e in enumerate(expected):
        if matched[j] is None:
            candidates = by_cell.get((e["arm"], e["values"].get("env"), e["seed"]))
            if candidates:
                matched[j] = candidates.pop(0)
                free.discard(matched[j])
    return matched, free
