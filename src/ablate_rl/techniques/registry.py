"""The technique registry: each technique declares its config, the hooks it needs and how it is
built; each agent declares the hooks it exposes (``Agent.HOOKS``). An algorithm honours a
technique exactly when it exposes every hook the technique needs.

Hooks (what an agent that exposes one calls, and when):

* ``learning_rate``: the ``lrs`` slot, a factory ``lr0 -> schedule``, applied before each update;
* ``advantages``: the ``an`` slot, applied to the batch's advantages;
* ``gradients``: the ``grad_clip`` slot, applied to each network's gradients before a step;
* ``policy_kl_stop``, ``policy_kl_penalty``: the ``kl_stop`` and ``kl_cutoff`` slots (PPO);
* ``rewards``: a pipeline; the agent gives each its discount once, ``t.discount(gamma)``, then
  calls ``rewards = t.rewards(rewards, terminated, truncated)`` on every training transition
  (it updates the technique's statistics and returns the rewards scaled by them). On-policy
  agents store what it returns; off-policy agents store raw rewards and pass each sampled batch
  through ``t.scale(rewards)`` (the current statistics, no update). Evaluation returns stay raw;
* ``value_loss``: at most one technique, ``t.value_loss(pred, old_pred, target)`` replaces the
  value regression loss (old_pred: the values the batch was collected with);
* ``critic_net``: a pipeline, ``critic = t.critic_net(critic)`` when the critic is built, before
  its initialisation.

A technique that is not selected is absent: a slot holds its identity version, a pipeline is
empty (an agent skips an empty one on its hot path). A selected technique's object is
checkpointed with the agent when it has ``state_dict``/``load_state_dict``.
Technique modules register on import; ``load()`` imports every module of this package, and every
module an installed plugin names (``ablate_rl.plugins``).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hydra.core.config_store import ConfigStore

#: the config group that selects techniques
GROUP = "adaptive"
#: hooks at most one selected technique may fill
SINGLE = frozenset({"value_loss"})


@dataclass(frozen=True)
class Technique:
    name: str  # its key under ``adaptive`` (``adaptive=[<name>]`` selects it)
    config: type  # its config dataclass: the one source of its defaults
    hooks: frozenset[str]  # the hooks it needs
    build: Callable[[Any], Any]  # config -> the object agents use
    off: Callable[[], Any] | None = None  # the identity object of a slot; None: a pipeline


TECHNIQUES: dict[str, Technique] = {}


def register(technique: Technique) -> Technique:
    if technique.name in TECHNIQUES and TECHNIQUES[technique.name] != technique:
        raise ValueError(f"technique {technique.name!r} is registered twice")
    TECHNIQUES[technique.name] = technique
    # Its config entry: ``adaptive=[<name>]`` selects it, with the dataclass's defaults.
    ConfigStore.instance().store(
        group=GROUP, name=technique.name, node=technique.config, package=f"{GROUP}.{technique.name}"
    )
    return technique


def load() -> dict[str, Technique]:
    """Every registered technique (importing each module of ``ablate_rl.techniques`` once, then the
    plugins' ones: ``plugins.TECHNIQUES``), in the order of their modules' names and, within a
    module, of registration (the plugins' after them): the same whichever module was imported first."""
    import ablate_rl.techniques as package
    from ablate_rl import plugins

    modules = [f"{package.__name__}.{info.name}" for info in pkgutil.iter_modules(package.__path__)]
    for module in modules:
        importlib.import_module(module)
    plugins.load(plugins.TECHNIQUES, TECHNIQUES)
    rank = {module: i for i, module in enumerate(modules)}
    return dict(sorted(TECHNIQUES.items(), key=lambda item: rank.get(item[1].config.__module__, len(rank))))


def supported(agent_hooks: frozenset[str]) -> list[str]:
    """The techniques an agent exposing ``agent_hooks`` honours, in registration order."""
    return [n for n, t in load().items() if t.hooks <= agent_hooks]
