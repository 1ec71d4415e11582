"""Random designs: a study file's ``design:`` and ``choices:``, drawn into the planner's jobs.

A study file with ``design: {kind: random, configs: N, seeds: S, seed: K}`` and ``choices:``
samples N configurations of its choices from ``numpy.random.default_rng(K)``, one after another,
skipping a repeat of an earlier one (the first N of a larger draw are the draw of N). Each is
validated on every task of the study; a configuration that validation refuses is dropped, and the
plan says how many and why. The rest fan out over the study's grid (``hydra.sweeper.params`` and
the command line: the tasks) times ``seed=range(S)``, as ordinary jobs of ``study.plan``: one run
folder per job, named by its overrides, shared, restored, costed and skipped as any other.

``choices`` (docs/designs.md):

* ``group: [option, ...]``: a config group (``init``, ``normalization``), one option per draw;
* ``adaptive: {technique: [off, on], ...}``: each technique of the ``adaptive`` group on or off;
* ``key: [value, ...]``: any other config key, one listed value per draw;
* ``key: {log_uniform: [low, high]}`` / ``{uniform: [low, high]}``: a number drawn on that scale
  (3 significant digits; a whole number where the key's default is one).

A choice's reference level (the regression's baseline in ``analysis.marginal``) is the study's
default: the option or value the study file composes without the choice.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf

from ablate_rl.config.checks import ConfigError

if TYPE_CHECKING:
    from ablate_rl.run.config import RunConfig

KINDS = ("random",)
DESIGN_KEYS = ("kind", "configs", "seeds", "seed")
SCALES = ("log_uniform", "uniform")
SWITCH = ("off", "on")
ADAPTIVE = "adaptive"
FAN_OUT = ("env", "seed")  # the design's own axes: a task or a seed is never a choice
SEED_MAX = 2**32 - 1
FORMAT = "design: {kind: random, configs: N, seeds: S, seed: K}"
DRAWS_PER_CONFIG = 1000  # a draw of repeats only: the choices allow fewer distinct configurations


@dataclass(frozen=True)
class Choice:
    """One choice: ``kind`` is ``group``, ``switch`` (a technique of ``adaptive``), ``values``, or a
    scale of ``SCALES`` (``values`` then holds ``(low, high)``)."""

    key: str  # init, normalization, adaptive.lrs, algo.lr
    kind: str
    values: tuple
    reference: Any  # the study's default
    whole: bool = False  # a drawn number is rounded to a whole number

    def draw(self, rng: np.random.Generator):
        if self.kind in SCALES:
            low, high = self.values
            if self.kind == "log_uniform":
                x = 10 ** rng.uniform(math.log10(low), math.log10(high))
            else:
                x = rng.uniform(low, high)
            return int(round(x)) if self.whole else float(f"{x:.3g}")
        return self.values[int(rng.integers(len(self.values)))]

    def extremes(self) -> tuple:
        """The values a check of the choice covers: each listed one, or a scale's bounds as drawn."""
        if self.kind not in SCALES:
            return self.values
        return tuple(int(round(v)) if self.whole else float(f"{v:.3g}") for v in self.values)

    def as_json(self) -> dict:
        return {"key": self.key, "kind": self.kind, "values": list(self.values), "reference": self.reference}


@dataclass
class Design:
    kind: str
    configs: int
    seeds: int
    seed: int
    choices: list[Choice]
    base_adaptive: tuple[str, ...] = ()  # techniques the study selects outside the choices

    def draw(self) -> list[dict[str, Any]]:
        """``configs`` distinct configurations ``{choice key: value}``, deterministic in ``seed``."""
        rng = np.random.default_rng(self.seed)
        space = self.space()
        if space is not None and self.configs > space:
            raise ConfigError(
                f"design.configs={self.configs} is not allowed: at most the {space} distinct configurations "
                f"the choices allow"
            )
        drawn: list[dict[str, Any]] = []
        seen: set[tuple] = set()
        for _ in range(self.configs * DRAWS_PER_CONFIG):
            config = {c.key: c.draw(rng) for c in self.choices}
            key = tuple(config.values())
            if key not in seen:
                seen.add(key)
                drawn.append(config)
                if len(drawn) == self.configs:
                    return drawn
        raise ConfigError(f"design.configs={self.configs}: only {len(drawn)} distinct configurations were drawn")

    def space(self) -> int | None:
        """How many distinct configurations the choices allow (None: a number is drawn on a scale)."""
        if any(c.kind in SCALES for c in self.choices):
            return None
        return math.prod(len(c.values) for c in self.choices)

    def overrides(self, config: dict[str, Any]) -> list[str]:
        """The job overrides of one configuration: one per group or key, one ``adaptive=[...]``."""
        out, on = [], list(self.base_adaptive)
        for c in self.choices:
            if c.kind == "switch":
                if config[c.key] == "on":
                    on.append(c.key.split(".", 1)[1])
            else:
                out.append(f"{c.key}={config[c.key]}")
        if any(c.kind == "switch" for c in self.choices):
            out.append(f"{ADAPTIVE}=[{','.join(on)}]")
        return out

    def as_json(self, kept: int, dropped: dict[str, int]) -> dict:
        """study.json's record of the design (read by ``analysis.marginal``)."""
        return {
            "kind": self.kind,
            "configs": self.configs,
            "seeds": self.seeds,
            "seed": self.seed,
            "kept": kept,
            "dropped": dropped,
            "choices": [c.as_json() for c in self.choices],
        }


def _plain(node) -> Any:
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, (DictConfig, ListConfig)) else node


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def parse_design(node) -> tuple[str, int, int, int]:
    """``design:`` of a study file: (kind, configs, seeds, seed), or a one-line ``ConfigError``."""
    node = _plain(node)
    if not isinstance(node, dict):
        raise ConfigError(f"design={node!r} is not allowed: a mapping, {FORMAT}")
    extra = [k for k in node if k not in DESIGN_KEYS]
    if extra:
        raise ConfigError(f"design.{extra[0]} is not a key of design; allowed: {', '.join(DESIGN_KEYS)}")
    kind = node.get("kind")
    if kind not in KINDS:
        raise ConfigError(
            f"design.kind={kind!r} is not allowed: one of {', '.join(KINDS)} (a full grid is hydra.sweeper.params)"
        )
    for key in ("configs", "seeds"):
        if not _whole(node.get(key)) or node[key] < 1:
            raise ConfigError(f"design.{key}={node.get(key)!r} is not allowed: a whole number >= 1")
    seed = node.get("seed", 0)
    if not _whole(seed) or not 0 <= seed <= SEED_MAX:
        raise ConfigError(f"design.seed={seed!r} is not allowed: a whole number in [0, {SEED_MAX}]")
    return kind, node["configs"], node["seeds"], seed


def _switch(value) -> str | None:
    """``off``/``on`` (YAML reads them as booleans) or None."""
    if isinstance(value, bool):
        return "on" if value else "off"
    return value if value in SWITCH else None


def _listed(key: str, values) -> tuple:
    if not isinstance(values, list) or not values:
        raise ConfigError(
            f"choices.{key}={values!r} is not allowed: a non-empty list of values, or "
            f"{{log_uniform: [low, high]}} / {{uniform: [low, high]}}"
        )
    bad = [v for v in values if not isinstance(v, (str, int, float, bool))]
    if bad:
        raise ConfigError(f"choices.{key}={bad[0]!r} is not allowed: a plain value (a string or a number)")
    twice = sorted({str(v) for v in values if values.count(v) > 1})
    if twice:
        raise ConfigError(f"choices.{key}={values} is not allowed: it lists {', '.join(twice)} twice")
    return tuple(values)


def _scale(key: str, spec: dict, default) -> Choice:
    if len(spec) != 1 or next(iter(spec)) not in SCALES:
        raise ConfigError(
            f"choices.{key}={spec!r} is not allowed: a list of values, or one of "
            f"{{log_uniform: [low, high]}}, {{uniform: [low, high]}}"
        )
    scale, bounds = next(iter(spec.items()))
    ok = isinstance(bounds, list) and len(bounds) == 2 and all(map(_number, bounds)) and bounds[0] < bounds[1]
    if not ok or (scale == "log_uniform" and bounds[0] <= 0):
        low = "0 < low < high" if scale == "log_uniform" else "low < high"
        raise ConfigError(f"choices.{key}.{scale}={bounds!r} is not allowed: [low, high], two numbers with {low}")
    if not _number(default):
        raise ConfigError(f"choices.{key}.{scale} is not allowed: {key}'s default {default!r} is not a number")
    return Choice(key, scale, (float(bounds[0]), float(bounds[1])), default, whole=_whole(default))


def parse_choices(node, base, groups) -> tuple[list[Choice], tuple[str, ...]]:
    """``choices:`` of a study file against the composed ``base`` config; ``groups(name)``: the
    options of a config group, or None when ``name`` is not one. Returns the choices and the
    techniques the study selects outside them."""
    from ablate_rl.techniques import registry

    node = _plain(node)
    if not isinstance(node, dict) or not node:
        raise ConfigError(f"choices={node!r} is not allowed: a mapping of at least one choice (docs/designs.md)")
    chosen = base.hydra.runtime.choices
    out: list[Choice] = []
    base_adaptive = tuple(str(k) for k in (base.get(ADAPTIVE) or {}))
    for key, spec in node.items():
        key = str(key)
        if key in FAN_OUT or key.startswith(("env.", "hydra")):
            raise ConfigError(
                f"choices.{key} is not allowed: tasks and seeds are the design's fan-out "
                f"(hydra.sweeper.params, design.seeds), and hydra.* is not a run's config"
            )
        if key == ADAPTIVE:
            techniques = registry.load()
            if not isinstance(spec, dict) or not spec:
                raise ConfigError(f"choices.adaptive={spec!r} is not allowed: a mapping {{technique: [off, on]}}")
            for name, values in spec.items():
                if name not in techniques:
                    raise ConfigError(f"choices.adaptive.{name} is not allowed: one of {', '.join(techniques)}")
                states = [_switch(v) for v in values] if isinstance(values, list) and values else [None]
                if None in states or len(set(states)) < len(states):
                    raise ConfigError(
                        f"choices.adaptive.{name}={values!r} is not allowed: [off, on] (or one of them alone)"
                    )
                reference = "on" if name in base_adaptive else "off"
                out.append(Choice(f"{ADAPTIVE}.{name}", "switch", tuple(states), reference))
            base_adaptive = tuple(t for t in base_adaptive if t not in spec)
            continue
        options = groups(key)
        if options is not None:
            values = _listed(key, spec)
            bad = [v for v in values if str(v) not in options]
            if bad:
                raise ConfigError(f"choices.{key}={bad[0]!r} is not allowed: one of {', '.join(options)}")
            out.append(Choice(key, "group", tuple(str(v) for v in values), _reference(str(chosen.get(key)), values)))
            continue
        default = OmegaConf.select(base, key, default=_MISSING)
        if default is _MISSING or isinstance(default, (DictConfig, ListConfig)):
            raise ConfigError(
                f"choices.{key} is not allowed: not a value of the config (a config group, adaptive, or a "
                f"key such as algo.lr)"
            )
        if isinstance(spec, dict):
            out.append(_scale(key, spec, default))
        else:
            values = _listed(key, spec)
            out.append(Choice(key, "values", values, _reference(default, values)))
    return out, base_adaptive


_MISSING = object()


def _reference(default, values: tuple):
    """A listed choice's reference level: the study's default where it is listed, else the first value."""
    return next((v for v in values if str(v) == str(default)), values[0])


def load(base, groups) -> Design:
    """The design of a composed study config (``base.design``, ``base.choices``)."""
    kind, configs, seeds, seed = parse_design(base.get("design"))
    choices, base_adaptive = parse_choices(base.get("choices"), base, groups)
    return Design(kind, configs, seeds, seed, choices, base_adaptive)


@dataclass
class Drawn:
    """A design drawn and validated: its jobs for ``study.plan``, its record, why some were dropped."""

    jobs: list[list[str]]
    runs: list[RunConfig]
    record: dict  # study.json's ``design``
    dropped: list[str] = field(default_factory=list)  # one line per reason a configuration was dropped


def _without_seed(job: list[str]) -> tuple[str, ...]:
    return tuple(o for o in job if not o.lstrip("+").startswith("seed="))


def expand(design: Design, grid: list[list[str]], validate, seed_of) -> Drawn:
    """Draw ``design``, validate each configuration on every job of ``grid`` (``validate(job)``:
    the job's ``RunConfig`` or a ``ConfigError``), drop the refused ones and the ones computing an
    earlier one's runs, and cross the rest with ``grid``. A value that validation refuses on its
    own (with the study's defaults for every other choice) is the study file's error, not a drop."""
    from ablate_rl.config.contract import config_hash
    from ablate_rl.run.config import check_seed

    cache: dict[tuple, RunConfig | ConfigError] = {}

    def checked(job: list[str]) -> RunConfig | ConfigError:
        key = _without_seed(job)
        if key not in cache:
            try:
                cache[key] = validate(list(key))
            except ConfigError as e:
                cache[key] = e
        return cache[key]

    reference = {c.key: c.reference for c in design.choices}
    alone: dict[tuple, None] = {}

    def check_alone(choice: Choice, value, jobs: list[list[str]]) -> None:
        if (choice.key, value, len(jobs)) in alone:
            return
        alone[(choice.key, value, len(jobs))] = None
        for job in jobs:
            found = checked(job + design.overrides({**reference, choice.key: value}))
            if isinstance(found, ConfigError):
                raise ConfigError(f"choices.{choice.key}={value!r} is refused on its own: {found}")

    dropped: Counter[str] = Counter()
    identities: set[str] = set()
    kept: list[tuple[dict, list[str], list[RunConfig]]] = []
    for c in design.choices:  # every listed value (a scale: its bounds) on the first task, before any draw
        for value in c.extremes():
            check_alone(c, value, grid[:1])
    drawn = design.draw()
    for config in drawn:
        extra = design.overrides(config)
        found = [checked(job + extra) for job in grid]
        refused = next((f for f in found if isinstance(f, ConfigError)), None)
        if refused is not None:
            for c in design.choices:  # an input error: a value refused with every other choice at its default
                check_alone(c, config[c.key], grid)
            dropped[str(refused)] += 1
            continue
        runs = [f for f in found if not isinstance(f, ConfigError)]
        identity = "|".join(config_hash(dataclasses.replace(r, seed=0)) for r in runs)
        if identity in identities:
            dropped["computes the runs of an earlier configuration"] += 1
            continue
        identities.add(identity)
        kept.append((config, extra, runs))
    if not kept:
        raise ConfigError(
            f"design: every one of the {len(drawn)} configurations drawn is refused, e.g. {next(iter(dropped))}"
        )
    jobs, runs = [], []
    for g, job in enumerate(grid):  # seed-major: each seed of every configuration before the next seed
        given = seed_of(job)
        for _, extra, config_runs in kept:
            seed = config_runs[g].seed if given is None else given
            check_seed(seed)
            jobs.append(job + extra)
            runs.append(dataclasses.replace(config_runs[g], seed=seed))
    notes = [f"design: dropped {n} of the {len(drawn)} configurations drawn: {why}" for why, n in dropped.most_common()]
    return Drawn(jobs, runs, design.as_json(len(kept), dict(dropped)), notes)


def summary(record: dict) -> str:
    """The plan summary's part about the design (``Design.as_json``)."""
    dropped = sum(record["dropped"].values())
    return (
        f"; design: {record['configs']} configurations drawn (design.seed={record['seed']}), {record['kept']} kept"
        + (f", {dropped} dropped (see the warnings above)" if dropped else "")
    )
