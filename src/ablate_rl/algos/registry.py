"""The algorithm registry: each algorithm is declared in one ``register(Algorithm(...))`` call: the
class that carries its ``name``, ``Config``, ``FAMILY`` and ``HOOKS`` (its agent
class, or a torch-free declaration its agent class subclasses, with ``agent_at`` naming where the
agent lives), what it changes in the rest of the run's config, and its rate for the SLURM time
limit. Nothing else lists the algorithms: ask ``load()``.

Registering stores the config dataclass in Hydra's ConfigStore as option ``name`` of group
``algo``, so the dataclass is the one source of the defaults and ``algo=<name>`` needs no YAML
file. The option is a ``_global_`` node: besides ``algo`` it holds ``settings`` (other run keys
it sets, e.g. ``log.train_every``) and a defaults list with ``overrides`` (the options it picks
in other groups, e.g. ``init: orthogonal``), exactly what a ``# @package _global_`` YAML file of
group ``algo`` would hold. The package's algorithms are declared in ``algos.configs``, which
imports no torch: ``load()`` imports it, and every module an installed plugin names
(``ablate_rl.config.plugins``); an agent's module (torch) is imported when its ``agent`` is asked for.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, cast

from hydra.core.config_store import ConfigStore

if TYPE_CHECKING:
    from ablate_rl.algos.base import Agent

#: the config group that selects the algorithm
GROUP = "algo"
FAMILIES = ("on-policy", "off-policy")
#: the module that declares the package's algorithms (it registers them on import)
DECLARED_IN = "ablate_rl.algos.configs"


class Declaration:
    """What an algorithm declares for its config, the planner and the validation (torch-free); its
    agent class (``algos.base.Agent``) is one, or subclasses one."""

    name: ClassVar[str]
    #: The config dataclass of ``algo`` (the one source of its defaults).
    Config: ClassVar[type]
    #: ``on-policy`` or ``off-policy`` (``FAMILIES``).
    FAMILY: ClassVar[str]
    #: The technique hooks this algorithm exposes (``techniques.registry``): it honours the
    #: techniques whose hooks are all among them (of every group: ``init``, ``normalization``,
    #: ``adaptive``).
    HOOKS: ClassVar[frozenset[str]] = frozenset()


@dataclass(frozen=True)
class Algorithm:
    declared: type[Declaration]  # carries name, Config, FAMILY, HOOKS: the agent class, or its declaration
    train_steps_per_s: float  # one run on one core, for the SLURM limit (slurm.py)
    overrides: Mapping[str, Any] = field(default_factory=dict)  # group -> option it selects
    settings: Mapping[str, Any] = field(default_factory=dict)  # other run keys it sets
    agent_at: str = ""  # "module:Class" of the agent class when ``declared`` is its declaration

    @property
    def name(self) -> str:
        return self.declared.name

    @property
    def config(self) -> type:
        """Its config dataclass: the one source of its defaults."""
        return self.declared.Config

    @property
    def family(self) -> str:
        return self.declared.FAMILY

    @property
    def hooks(self) -> frozenset[str]:
        """The technique hooks it exposes (``techniques.registry``)."""
        return self.declared.HOOKS

    @property
    def agent(self) -> type[Agent]:
        """Its agent class, importing the agent's module (torch) when ``agent_at`` names it."""
        if not self.agent_at:
            return cast("type[Agent]", self.declared)
        from ablate_rl.techniques.registry import lazy

        agent = lazy(self.agent_at)
        if not (isinstance(agent, type) and issubclass(agent, self.declared)):
            raise TypeError(f"algorithm {self.name!r}: {self.agent_at} is not a subclass of {self.declared.__name__}")
        return cast("type[Agent]", agent)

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
    """Every registered algorithm: the package's (``DECLARED_IN``), then the plugins'
    (``plugins.ALGOS``)."""
    from ablate_rl.config import plugins

    importlib.import_module(DECLARED_IN)
    plugins.load(plugins.ALGOS, ALGORITHMS)
    return ALGORITHMS


def agent_class(name: str) -> type[Agent]:
    return load()[name].agent


def names(family: str | None = None) -> list[str]:
    """The registered names (of one family), sorted (registration follows import order)."""
    return sorted(n for n, a in load().items() if family is None or a.family == family)
