"""The technique registry: each technique declares its group, its config, the hooks it needs and
how it is built; each agent declares the hooks it exposes (``Agent.HOOKS``). An algorithm honours
a technique exactly when it exposes every hook the technique needs.

Groups (``GROUPS``): ``adaptive`` selects a list (``adaptive=[lrs,an]``, none: ``adaptive=[]``);
``init`` and ``normalization`` select exactly one option each (``init=xavier``,
``normalization=obs``). Every option of every group is a ``Technique``.

Hooks (what an agent that exposes one calls, and when). Each hook is a pipeline: the selected
techniques that need it, in ``GROUPS`` order (the adaptive ones in their listed order, then init's,
then normalization's); an agent skips an empty one on its hot path.

* ``initialize``: ``t.initialize(net, role)`` sets each network's weights in place when the agent
  builds it (``role``: ``policy`` or ``value``, for the head scale): the ``init`` scheme;
* ``observations``: the agent gives each its observation size once, ``t.size(obs_dim)``; every
  observation the networks see, in training, in updates and in evaluation, is ``x =
  t.observations(x)`` stage by stage; each training observation updates each stage's statistics,
  ``t.update(x)``, with ``x`` as the stages before it pass it on. Normalisation comes last: the
  networks see its standardised output, and every other stage sees observations in the env's units;
* ``learning_rate``: ``lr = t.learning_rate(lr, progress)`` before each update, from the
  algorithm's ``lr``; ``progress`` is the fraction of env steps done;
* ``advantages``: ``adv = t.advantages(adv)`` on the batch's advantages;
* ``gradients``: ``norm = t.gradients(params)`` on each network's gradients before its optimiser
  step; it returns their global L2 norm before clipping (logged; an agent with none measures it);
* ``policy_kl_stop``: PPO's early stop of the policy on a batch: ``t.scope`` (``batch`` or
  ``minibatch``), ``t.due(policy_steps)`` (check the whole batch's KL now) and ``t.stops(kl)``;
* ``policy_kl_penalty``: PPO's penalty ``t.penalty(kl)`` added to the policy loss of each
  minibatch, active above ``t.threshold``;
* ``rewards``: the agent gives each its discount once, ``t.discount(gamma)``, then
  calls ``rewards = t.rewards(rewards, terminated, truncated)`` on every training transition
  (it updates the technique's statistics and returns the rewards scaled by them). On-policy
  agents store what it returns; off-policy agents store raw rewards and pass each sampled batch
  through ``t.scale(rewards)`` (the current statistics, no update). Evaluation returns stay raw;
* ``value_loss``: at most one technique, ``t.value_loss(pred, old_pred, target)`` replaces the
  value regression loss (old_pred: the values the batch was collected with);
* ``critic_net``: ``critic = t.critic_net(critic)`` when the critic is built, before
  its initialisation.

A technique that is not selected is absent: it fills no pipeline (``normalization=none`` needs no
hook and builds nothing). A selected technique's object is checkpointed with the agent: an
``nn.Module`` as one of the agent's modules (named ``MODULE_NAMES[group]``, else its name), any
other object with ``state_dict``/``load_state_dict`` under the checkpoint's ``techniques``.

The package's techniques register in torch-free modules of this package (``techniques.configs``,
and any module of ``ablate_rl.techniques`` with a top-level ``register(...)`` call, e.g.
``obs_clip``); a build imports its technique's heavy module when a run builds it. ``load()``
imports them, and every module an installed plugin names (``ablate_rl.config.plugins``).
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

#: the config group that selects a list of techniques (a plugin's technique is one of them)
GROUP = "adaptive"
#: the config groups of techniques, in pipeline order: ``adaptive`` selects a list, the others one option each
GROUPS = (GROUP, "init", "normalization")
#: hooks at most one selected technique may fill
SINGLE = frozenset({"value_loss"})
#: the module that declares the package's paper techniques (it registers them on import)
DECLARED_IN = "ablate_rl.techniques.configs"
#: the package whose modules may register techniques (``load`` imports each that does)
PACKAGE = "ablate_rl.techniques"
#: the agent's name for an ``nn.Module`` technique of a group (its checkpoint keys); else its name
MODULE_NAMES = {"normalization": "normalizer"}


@dataclass(frozen=True)
class Technique:
    name: str  # its option: under ``adaptive`` (``adaptive=[<name>]``), or of its group (``init=<name>``)
    config: type  # its config dataclass: the one source of its defaults (a one-option group's has ``name``)
    hooks: frozenset[str]  # the hooks it needs
    build: Callable[[Any], Any]  # config -> the object agents use; None: nothing to apply
    group: str = GROUP  # one of GROUPS

    @property
    def label(self) -> str:
        """How a run names it: ``adaptive.<name>``'s ``<name>``, or ``<group>=<name>``."""
        return self.name if self.group == GROUP else f"{self.group}={self.name}"


#: every registered technique: group -> option -> technique
OPTIONS: dict[str, dict[str, Technique]] = {group: {} for group in GROUPS}
#: the ``adaptive`` group's options (plugins register theirs here)
TECHNIQUES = OPTIONS[GROUP]


def register(technique: Technique) -> Technique:
    group, name = technique.group, technique.name
    if group not in OPTIONS:
        raise ValueError(f"technique {name!r}: group {group!r}; allowed: {', '.join(GROUPS)}")
    options = OPTIONS[group]
    if name in options and options[name] != technique:
        raise ValueError(f"technique {technique.label!r} is registered twice")
    options[name] = technique
    store = ConfigStore.instance()
    if group == GROUP:  # ``adaptive=[<name>]`` selects it, with the dataclass's defaults
        store.store(group=GROUP, name=name, node=technique.config, package=f"{GROUP}.{name}")
    else:  # ``<group>=<name>``: the dataclass's defaults, its ``name`` the option's
        node = OmegaConf.structured(technique.config)
        node.name = name
        store.store(group=group, name=name, node=node, package=group)
    return technique


def lazy(path: str) -> Any:
    """The object at ``"module:name"``, importing its module now (a build's heavy side loads late)."""
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


_REGISTERS = re.compile(r"^register\(", re.MULTILINE)
_declared = False


def _import_declaring_modules() -> None:
    """Import ``DECLARED_IN`` and every module of ``PACKAGE`` whose source registers at its top level
    (read, not imported, first: the others import torch)."""
    global _declared
    if _declared:
        return
    importlib.import_module(DECLARED_IN)
    package = importlib.import_module(PACKAGE)
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        spec = importlib.util.find_spec(f"{PACKAGE}.{info.name}")
        origin = spec.origin if spec is not None else None
        if origin and origin.endswith(".py") and _REGISTERS.search(Path(origin).read_text(encoding="utf-8")):
            importlib.import_module(f"{PACKAGE}.{info.name}")
    _declared = True


def options(group: str) -> dict[str, Technique]:
    """A group's registered options: for ``adaptive``, the package's (the paper's techniques in its
    order, ``NAMES``, then the others by name), then the plugins' (``plugins.TECHNIQUES``, in the
    order they registered): the same order whichever module registered first."""
    from ablate_rl.config import plugins

    _import_declaring_modules()
    plugins.load(plugins.TECHNIQUES, TECHNIQUES)
    registered = OPTIONS[group]
    if group != GROUP:
        return dict(registered)
    paper = list(importlib.import_module(DECLARED_IN).NAMES)

    def rank(name: str) -> tuple[bool, int, str]:
        if not registered[name].config.__module__.startswith(f"{PACKAGE}."):
            return (True, 0, "")
        return (False, paper.index(name) if name in paper else len(paper), name)

    return {name: registered[name] for name in sorted(registered, key=rank)}


def load() -> dict[str, Technique]:
    """Every registered technique of ``adaptive`` (``options(GROUP)``)."""
    return options(GROUP)


def supported(agent_hooks: frozenset[str], group: str = GROUP) -> list[str]:
    """The options of ``group`` an agent exposing ``agent_hooks`` honours, in registration order."""
    return [n for n, t in options(group).items() if t.hooks <= agent_hooks]
