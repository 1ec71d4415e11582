"""The algorithm registry: each algorithm module declares, in one ``register(Algorithm(...))``
call, its agent class (which carries ``name``, ``Config``, ``FAMILY`` and ``HOOKS``), what it
changes in the rest of the run's config, and its rate for the SLURM time limit. Nothing else
lists the algorithms: ask ``load()``.

Registering stores the config dataclass in Hydra's ConfigStore as option ``name`` of group
``algo``, so the dataclass is the one source of the defaults and ``algo=<name>`` needs no YAML
file. The option is a ``_global_`` node: besides ``algo`` it holds ``settings`` (other run keys
it sets, e.g. ``log.train_every``) and a defaults list with ``overrides`` (the options it picks
in other groups, e.g. ``init: orthogonal``), exactly what a ``# @package _global_`` YAML file of
group ``algo`` would hold. ``load()`` imports every module of ``ablate_rl.algos``, so a new
module is found without being listed anywhere, and every module an installed plugin names
(``ablate_rl.plugins``).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from hydra.core.config_store import ConfigStore

if TYPE_CHECKING:
    from ablate_rl.algos.base import Agent

#: the config group that selects the algorithm
GROUP = "algo"
FAMILIES = ("on-policy", "off-policy")


@dataclass(frozen=True)
class Algorithm:
    agent: type[Agent]
    train_steps_per_s: float  # one run on one core, for the SLURM limit (slurm.py)
    overrides: Mapping[str, Any] = field(default_factory=dict)  # group -> option it selects
    settings: Mapping[str, Any] = field(default_factory=dict)  # other run keys it sets

    @property
    def name(self) -> str:
        return self.agent.name

    @property
    def config(self) -> type:
        """Its config dataclass: the one source of its defaults."""
        return self.agent.Config

    @property
    def family(self) -> str:
        return self.agent.FAMILY

    def node(self) -> dict:
        """Its ConfigStore entry (package ``_global_``)."""
        defaults = [{f"override /{group}": option} for group, option in self.overrides.items()]
        return {"defaults": [*defaults, "_self_"], GROUP: self.config, **self.settings}


ALGORITHMS: dict[str, Algorithm] = {}


def register(algorithm: Algorithm) -> Algorithm:
    name = algorithm.name
    if name in ALGORITHMS and ALGORITHMS[name] != algorithm:
        raise ValueError(f"algorithm {name!r} is registered twice")
    if getattr(algorithm.config, "name", None) != name or algorithm.family not in FAMILIES:
        raise ValueError(
            f"algorithm {name!r}: its Config.name is {getattr(algorithm.config, 'name', None)!r} and its "
            f"FAMILY {algorithm.family!r} (one of {', '.join(FAMILIES)})"
        )
    ALGORITHMS[name] = algorithm
    ConfigStore.instance().store(group=GROUP, name=name, node=algorithm.node(), package="_global_")
    return algorithm


def load() -> dict[str, Algorithm]:
    """Every registered algorithm (importing each module of ``ablate_rl.algos`` once, then the
    plugins' ones: ``plugins.ALGOS``)."""
    import ablate_rl.algos as package
    from ablate_rl import plugins

    for info in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"{package.__name__}.{info.name}")
    plugins.load(plugins.ALGOS, ALGORITHMS)
    return ALGORITHMS


def agent_class(name: str) -> type[Agent]:
    return load()[name].agent


def names(family: str | None = None) -> list[str]:
    """The registered names (of one family), sorted (registration follows import order)."""
    return sorted(n for n, a in load().items() if family is None or a.family == family)
