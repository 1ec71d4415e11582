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
The package's techniques register in ``techniques.configs`` (torch-free: their configs, and builds
that import each technique's module when a run builds it); ``load()`` imports it, and every module
an installed plugin names (``ablate_rl.plugins``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hydra.core.config_store import ConfigStore

#: the config group that selects techniques
GROUP = "adaptive"
#: hooks at most one selected technique may fill
SINGLE = frozenset({"value_loss"})
#: the module that declares the package's techniques (it registers them on import)
DECLARED_IN = "ablate_rl.techniques.configs"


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


def lazy(path: str) -> Any:
    """The object at ``"module:name"``, importing its module now (a build's heavy side loads late)."""
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


def load() -> dict[str, Technique]:
    """Every registered technique: the package's (``DECLARED_IN``: the paper's adaptive ones in its
    order, ``NAMES``, then the others by name), then the plugins' (``plugins.TECHNIQUES``, in the order
    they registered): the same order whichever module registered first."""
    from ablate_rl import plugins

    paper = list(importlib.import_module(DECLARED_IN).NAMES)
    plugins.load(plugins.TECHNIQUES, TECHNIQUES)

    def rank(name: str) -> tuple[bool, int, str]:
        if TECHNIQUES[name].config.__module__ != DECLARED_IN:
            return (True, 0, "")
        return (False, paper.index(name) if name in paper else len(paper), name)

    return {name: TECHNIQUES[name] for name in sorted(TECHNIQUES, key=rank)}


def supported(agent_hooks: frozenset[str]) -> list[str]:
    """The techniques an agent exposing ``agent_hooks`` honours, in registration order."""
    return [n for n, t in load().items() if t.hooks <= agent_hooks]
