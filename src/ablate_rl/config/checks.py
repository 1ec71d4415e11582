"""The one-line range checks every config dataclass uses (ablate_rl.run.config and the algorithms'
own configs). It imports nothing of the package, so any module may use it."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any


class ConfigError(ValueError):
    """A bad configuration value; the message is the one line the user sees."""


def check(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise ConfigError(f"{key}={value!r} is not allowed: {allowed}")


def finite(key: str, value: float, allowed: str) -> None:
    check(math.isfinite(value), key, value, f"a finite {allowed.removeprefix('a ')}")


def positive(key: str, value: float) -> None:
    finite(key, value, "a number > 0")
    check(value > 0, key, value, "a number > 0")


def non_negative(key: str, value: float) -> None:
    finite(key, value, "a number >= 0")
    check(value >= 0, key, value, "a number >= 0")


def whole(key: str, value: int, low: int = 1) -> None:
    check(value >= low, key, value, f"a whole number >= {low}")


def unit_interval(key: str, value: float) -> None:
    check(0 < value <= 1, key, value, "a number in (0, 1]")


def one_of(key: str, value: Any, allowed: Iterable) -> None:
    check(value in allowed, key, value, f"one of {', '.join(map(str, allowed))}")


def check_network(key: str, hidden: list, activation: str) -> None:
    check(
        len(hidden) >= 1 and all(int(h) >= 1 for h in hidden),
        f"{key}.hidden",
        list(hidden),
        "a non-empty list of layer widths >= 1",
    )
    one_of(f"{key}.activation", activation, ("tanh", "relu"))


#: SAC's log-std clamp (Spinning Up's): ``nets.TanhGaussianActor`` clamps to it, ``algo.init_std``
#: must lie inside it
LOG_STD_BOUNDS = (-20.0, 2.0)


#: The most samples one update may pass through a network (each forward and backward over one
#: sample is one): 20 times TRPO's default update (5000 samples x (80 value epochs + 10 CG
#: iterations + 10 line-search steps)), 500 times PPO's (10 epochs x 2048). An update past it is
#: a typo (``algo.epochs=1000000000``), not an experiment: it would hold the run at one step.
UPDATE_SAMPLES_MAX = 10_000_000


def bounded_update(knobs: dict[str, int], formula: str, samples: int) -> None:
    """Refuse an update that passes ``samples`` > ``UPDATE_SAMPLES_MAX`` samples through the
    networks; ``formula`` says how ``knobs`` (key: value, its per-update loop counts and batch) make
    them. The largest knob is named (a typo is the one far beyond its default)."""
    key = max(knobs, key=lambda k: knobs[k])
    check(
        samples <= UPDATE_SAMPLES_MAX,
        key,
        knobs[key],
        f"one update would pass {formula} = {samples:,} samples through the networks "
        f"({', '.join(f'{k}={v}' for k, v in knobs.items())}); at most {UPDATE_SAMPLES_MAX:,} (docs/reliability.md)",
    )
