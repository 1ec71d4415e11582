"""Typed, validated run configuration (structured configs over the composed Hydra tree).

``validate(cfg)`` merges each section of a composed config into its dataclass
(OmegaConf checks the types), then each dataclass checks its ranges in
``__post_init__``. Every failure is a ``ConfigError`` whose message is one line naming
the key, the bad value and what is allowed, raised before anything is built.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from ablate_rl.algos import registry as algos
from ablate_rl.config.checks import ConfigError, bounded_update, check, one_of, positive, unit_interval, whole
from ablate_rl.config.names import unsafe
from ablate_rl.envs.tasks import task_of
from ablate_rl.techniques import registry

SEED_MAX = 2**32 - 1  # numpy's SeedSequence and torch.manual_seed both take it
EPISODES_MAX = 1000  # eval.episodes: one simulator each, all built up front
#: ``device``: where the networks and CGP's search compute (``build.resolve_device``)
DEVICES = ("auto", "cpu", "cuda")


def check_seed(value: int) -> None:
    check(0 <= value <= SEED_MAX, "seed", value, f"a whole number in [0, {SEED_MAX}]")


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@dataclass
class EvalConfig:
    every: int = 10_000
    episodes: int = 10

    def __post_init__(self):
        check(self.every >= 1, "eval.every", self.every, "a whole number of env steps >= 1")
        whole("eval.episodes", self.episodes)
        check(
            self.episodes <= EPISODES_MAX,
            "eval.episodes",
            self.episodes,
            f"at most {EPISODES_MAX} (one simulator per episode, all built before training)",
        )


@dataclass
class CheckpointConfig:
    every: int = 50_000  # env steps; taken at the next episode boundary

    def __post_init__(self):
        check(self.every >= 1, "checkpoint.every", self.every, "a whole number of env steps >= 1")


@dataclass
class LogConfig:
    train_every: int = 0  # 0: one train.csv row per update; else mean metrics every N env steps
    tensorboard: bool = False  # live sinks fed from the CSV rows (src/ablate_rl/run/sinks.py)
    wandb: bool = False  # W&B in offline mode
    # a run without a progress bar logs a progress line every this fraction of its steps or this
    # many minutes, whichever comes first (ablate_rl.run.progress)
    progress_fraction: float = 0.05
    progress_minutes: float = 10.0

    def __post_init__(self):
        whole("log.train_every", self.train_every, 0)
        unit_interval("log.progress_fraction", self.progress_fraction)
        positive("log.progress_minutes", self.progress_minutes)


TOP_LEVEL = {
    "study",
    "run_root",
    "results_root",
    "seed",
    "steps",
    "threads",
    "eval",
    "checkpoint",
    "log",
    "progress",
    "device",
    "algo",
    "env",
    "init",
    "normalization",
    "adaptive",
    "sweep_info",
    "design",  # a random design's study metadata (ablate_rl.launch.design): not part of any run
    "choices",
}


@dataclass
class Settings:
    """The run keys besides the technique groups, with their defaults: their one source. Hydra's
    config ``settings`` (``store_settings``, first in conf/config.yaml's defaults list) holds these
    values (stored below), so ``--cfg job`` shows them; a config recorded before a key existed reads
    its default here."""

    study: str = "adhoc"  # runs land in ${run_root}/${study}/<job>/
    run_root: str = "runs"
    results_root: str | None = None  # the results store (docs/run_contract.md); None: results/ beside run_root
    seed: int = 0
    steps: int = 1_000_000  # total env steps of training
    threads: int = 1  # torch threads per run (many runs share the cores)
    # one of DEVICES: cpu; cuda (refused at launch and build without a GPU); auto: cuda if torch sees one
    device: str = "cpu"
    # None: a bar on interactive single runs, progress lines (log.progress_*) otherwise; True: a bar; False: neither
    progress: bool | None = None
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    log: LogConfig = field(default_factory=LogConfig)


#: the sections of ``Settings``, each typed by its own dataclass (errors name ``eval.every``, not ``run.eval``)
SECTIONS = {"eval": EvalConfig, "checkpoint": CheckpointConfig, "log": LogConfig}
#: its scalar keys
SCALARS = tuple(f.name for f in dataclasses.fields(Settings) if f.name not in SECTIONS)


# ``Settings``' defaults as the root config ``settings`` of Hydra's ConfigStore, on import (as the
# registries store their options): a plain node, so the composed config stays untyped until ``validate``.
ConfigStore.instance().store(name="settings", node=OmegaConf.to_container(OmegaConf.structured(Settings)))


@dataclass(kw_only=True)
class RunConfig(Settings):
    """The whole run, typed: its ``Settings`` and what it computes with. ``algo`` is the algorithm's own dataclass."""

    algo: Any
    env: str
    init: Any  # the config of its option of group init (techniques.configs.InitScheme)
    normalization: Any  # the config of its option of group normalization (techniques.configs.NormalizationConfig)
    adaptive: dict[str, Any]

    def __post_init__(self):
        check(self.steps >= 1, "steps", self.steps, "a whole number of env steps >= 1")
        check_seed(self.seed)
        one_of("device", self.device, DEVICES)
        whole("threads", self.threads)
        check(self.threads <= cores(), "threads", self.threads, f"at most the {cores()} cores this process may use")
        problem = unsafe(self.study)
        check(problem is None, "study", self.study, (problem or "").split(": ", 1)[-1])
        check(
            self.eval.every <= self.steps,
            "eval.every",
            self.eval.every,
            f"at most steps={self.steps} (otherwise only steps 0 and the end are evaluated)",
        )


def typed(schema: type, node: Any, key: str):
    """Merge ``node`` into dataclass ``schema``; type errors become one-line ConfigErrors."""
    if isinstance(node, DictConfig):  # a node typed by ``schema`` already would drop a key added with +
        names = [f.name for f in dataclasses.fields(schema)]
        extra = [str(k) for k in node if k not in names]
        check(
            not extra,
            f"{key}.{extra[0]}" if extra else key,
            "(new key)",
            f"not a key of {key}; allowed: {', '.join(names)}",
        )
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node if node is not None else {})
        return OmegaConf.to_object(merged)
    except ConfigError:
        raise
    except OmegaConfBaseException as e:
        cause = e.__cause__ or e.__context__
        if isinstance(cause, ConfigError):  # a range check inside OmegaConf's to_object
            raise cause from None
        sub = getattr(e, "full_key", None) or ""
        where = f"{key}.{sub}" if sub else key
        msg = str(getattr(e, "msg", e)).splitlines()[0]
        raise ConfigError(f"{where}: {msg}") from None
    except ValueError as e:  # a range check in __post_init__ of a class defined elsewhere
        raise ConfigError(str(e)) from None


def typed_option(group: str, node: Any):
    """The config of the option of a one-option technique group (``init``, ``normalization``) that
    ``node`` names (its ``name``), typed by that option's dataclass."""
    options = registry.options(group)
    name = node.get("name") if isinstance(node, DictConfig) else None
    check(name in options, group if name is None else f"{group}.name", name, f"one of {', '.join(options)}")
    return typed(options[str(name)].config, node, group)


def validate(cfg: DictConfig) -> RunConfig:
    """Turn a composed config into a ``RunConfig``, or raise a one-line ``ConfigError``."""
    unknown = {str(k) for k in cfg.keys()} - TOP_LEVEL
    check(
        not unknown,
        sorted(unknown)[0] if unknown else "",
        "(new key)",
        f"not a key of the run config; allowed: {', '.join(sorted(TOP_LEVEL))}",
    )
    algo_name = cfg.algo.get("name") if isinstance(cfg.get("algo"), DictConfig) else None
    check(algo_name in algos.load(), "algo", algo_name, f"one of {', '.join(algos.names())}")
    env_name = task_of(cfg.get("env"))
    techniques = registry.load()
    adaptive_node = cfg.get("adaptive") or {}
    adaptive = {}
    for name in adaptive_node:
        check(name in techniques, "adaptive", name, f"one of {', '.join(techniques)}")
        adaptive[name] = typed(techniques[name].config, adaptive_node[name], f"adaptive.{name}")
    init, normalization = (typed_option(group, cfg.get(group)) for group in ("init", "normalization"))
    scalars = typed(Settings, {k: cfg[k] for k in SCALARS if k in cfg}, "run")
    try:
        run = RunConfig(
            algo=typed(algos.ALGORITHMS[str(algo_name)].config, cfg.algo, "algo"),
            env=env_name,
            init=init,
            normalization=normalization,
            adaptive=adaptive,
            **{key: typed(schema, cfg.get(key), key) for key, schema in SECTIONS.items()},
            **{key: getattr(scalars, key) for key in SCALARS},
        )
    except ConfigError:
        raise
    except ValueError as e:  # range checks of dataclasses defined elsewhere
        raise ConfigError(str(e)) from None
    check_compatible(run)
    check_updates(run)
    return run


def first_update(algo: Any, family: str) -> tuple[int, str]:
    """The env step of a run's first update, and what sets it: an on-policy agent updates once its
    rollout holds ``batch_size`` steps (``OnPolicyAgent.ready``), a replay agent at the first multiple
    of ``update_every`` once ``max(learning_starts, warmup_steps)`` steps are stored
    (``OffPolicyAgent.ready``; ``test_config`` checks both against the agents)."""
    if family == "on-policy":
        return algo.batch_size, f"after algo.batch_size={algo.batch_size} env steps"
    start = max(algo.learning_starts, algo.warmup_steps)
    step = -(-start // algo.update_every) * algo.update_every
    return step, (
        f"at env step {step}: max(algo.learning_starts={algo.learning_starts}, "
        f"algo.warmup_steps={algo.warmup_steps}), rounded up to a multiple of algo.update_every={algo.update_every}"
    )


def check_updates(run: RunConfig) -> None:
    """Reject a run that would never update within ``steps``, or whose replay updates are absurd
    (the algorithms' other per-update loops are bounded by their own configs)."""
    family = algos.load()[run.algo.name].family
    step, when = first_update(run.algo, family)
    if step > run.steps:
        knobs = ("algo.batch_size",) if family == "on-policy" else ("algo.learning_starts", "algo.warmup_steps")
        key = max(knobs, key=lambda k: getattr(run.algo, k.split(".")[1]))
        check(
            False,
            key,
            getattr(run.algo, key.split(".")[1]),
            f"the first update comes {when}, beyond steps={run.steps}: the run would never update "
            f"(raise steps or lower {' / '.join(knobs)})",
        )
    if family == "off-policy":
        algo = run.algo
        bounded_update(
            {"algo.gradient_steps": algo.gradient_steps, "algo.batch_size": algo.batch_size},
            "algo.gradient_steps x algo.batch_size",
            algo.gradient_steps * algo.batch_size,
        )


def check_compatible(run: RunConfig) -> None:
    """Reject arms that would silently do nothing for the selected algorithm."""
    algo = algos.load()[run.algo.name]
    uses = registry.supported(algo.hooks)
    for name in run.adaptive:
        check(
            name in uses,
            "adaptive",
            name,
            f"algo={run.algo.name} does not use it; it supports adaptive=[{', '.join(sorted(uses))}]"
            if uses
            else f"algo={run.algo.name} uses no adaptive technique (adaptive=[])",
        )
    hooks = [h for name in run.adaptive for h in registry.TECHNIQUES[name].hooks if h in registry.SINGLE]
    clash = sorted({h for h in hooks if hooks.count(h) > 1})
    check(
        not clash,
        "adaptive",
        sorted(run.adaptive),
        f"at most one technique of {', '.join(clash)} (each replaces the same computation)",
    )
    for group in ("init", "normalization"):
        name, allowed = getattr(run, group).name, registry.supported(algo.hooks, group)
        check(name in allowed, group, name, f"algo={run.algo.name} supports {group}={', '.join(allowed)} only")


def to_dict(run: RunConfig) -> dict:
    return dataclasses.asdict(run)
