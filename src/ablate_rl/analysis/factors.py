"""Factor values of a run: Hydra overrides, arm labels, the run contract's names.

Everything here is pure string/dict work, shared by the loader and the completeness report.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from ablate_rl.config import contract as C
from ablate_rl.config.contract import NON_FACTOR_KEYS  # noqa: F401  (the analysis's name for them)

#: config groups whose selected option is `cfg[group].name` (the run contract's keys)
GROUP_KEYS = ("algo", "env", "init", "normalization", "adaptive")
#: arm keys never include the task or the seed
NOT_ARM_KEYS = {"env", "env.name", "env.suite", "seed"}  # env.name, env.suite: env=dmc, env=gym
STATES = (*C.RECORDED_STATES, C.UNKNOWN)
NO_ADAPTIVE = "none"


def split_top_level(text: str, sep: str = ",") -> list[str]:
    """Split on `sep` outside brackets, braces and quotes (`a=[x,y],b=1` -> 2 parts)."""
    parts, depth, quote, start = [], 0, None, 0
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p for p in (s.strip() for s in parts) if p]


def parse_override(text: str) -> tuple[str, str] | None:
    """`+key=value` / `~key` -> (`key`, `value`); None for a string without `=`."""
    key, eq, value = str(text).partition("=")
    if not eq:
        return None
    return key.strip().lstrip("+~"), value.strip()


def adaptive_label(value) -> str:
    """Arm label of the `adaptive` factor: selected names joined by `+`, `none` when empty.

    Accepts the config mapping, a list, or an override string such as `[lrs,an]`.
    """
    if value is None:
        return NO_ADAPTIVE
    if isinstance(value, Mapping):
        names = list(value)
    elif isinstance(value, (list, tuple)):
        names = [str(v) for v in value]
    else:
        text = str(value).strip()
        if text.startswith("[") and text.endswith("]"):
            text = text[1:-1]
        names = [n.strip().strip("'\"") for n in text.replace("+", ",").split(",")]
    names = [n for n in names if n and n != NO_ADAPTIVE]
    return "+".join(names) if names else NO_ADAPTIVE


def normalize_value(key: str, value) -> str:
    """One spelling per value, so that config, overrides and study.json compare equal."""
    if key == "adaptive":
        return adaptive_label(value)
    if isinstance(value, Mapping) and "name" in value:
        return str(value["name"])
    if isinstance(value, bool):
        return "true" if value else "false"
    text = str(value).strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        text = text[1:-1]
    return text


def is_factor_key(key: str) -> bool:
    """True for an override key that may define an arm (not hydra.*, not bookkeeping)."""
    return not (key.startswith("hydra") or key in NON_FACTOR_KEYS)


def override_values(overrides: Iterable[str]) -> dict[str, str]:
    """Normalised `{key: value}` of a job's overrides (seed included, hydra.* dropped)."""
    values = {}
    for text in overrides:
        parsed = parse_override(text)
        if parsed and not parsed[0].startswith("hydra"):
            values[parsed[0]] = normalize_value(*parsed)
    return values


def lookup(cfg: Mapping, dotted: str):
    """`cfg['a']['b']` for `a.b`; None when absent."""
    node = cfg
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def config_value(cfg: Mapping, key: str) -> str | None:
    """The resolved value of factor `key` in a job config (`init` -> `cfg.init.name`)."""
    if key == "adaptive":
        return adaptive_label(cfg["adaptive"]) if "adaptive" in cfg else None
    node = lookup(cfg, key)
    return None if node is None else normalize_value(key, node)


def arm_label(values: Mapping[str, str | None], keys: list[str]) -> str:
    """`lecun` for one arm key, `init=lecun, normalization=obs` for several, `all` for none."""
    if not keys:
        return "all"
    if len(keys) == 1:
        return str(values.get(keys[0]))
    return ", ".join(f"{k}={values.get(k)}" for k in keys)
