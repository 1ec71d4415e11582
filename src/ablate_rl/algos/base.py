"""The agent protocol the loop drives, and the techniques an agent is built with.

An agent turns observations into actions (``act``), takes transitions
(``observe``), says when an update is due (``ready``) and performs it (``update``),
returning a flat dict of float metrics. Only the loop logs. ``HOOKS`` names the
technique hooks an algorithm exposes; validation rejects a technique needing any other, so an
arm can never be a silent no-op.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from ablate_rl.algos.registry import Declaration
from ablate_rl.techniques import registry
from ablate_rl.techniques.adaptive import global_grad_norm
from ablate_rl.techniques.configs import InitScheme, NormalizationConfig


class StopNow(Exception):
    """Raised at a ``stop_point`` of a long computation (an update, an evaluation) once the loop's
    stop is overdue: the run stops where it is and resumes from its last checkpoint."""


def never() -> bool:
    return False


class Techniques:
    """The run's selected techniques, built: ``built`` holds each with its object (``None``: it
    applies nothing, as ``normalization=none``), in pipeline order (``registry.GROUPS``: the adaptive
    ones in their listed order, then init's, then normalization's). ``pipeline(hook)`` lists the
    objects that fill a hook, empty when none is selected; ``selected`` maps each adaptive
    technique's name to its object."""

    def __init__(self, built: list[tuple[registry.Technique, Any]] | None = None):
        self.built = [(t, obj) for t, obj in built or [] if obj is not None]
        self.selected = {t.name: obj for t, obj in self.built if t.group == registry.GROUP}

    @classmethod
    def of(
        cls,
        init: InitScheme | None = None,
        normalization: NormalizationConfig | None = None,
        adaptive: Mapping[str, Any] | None = None,
    ) -> Techniques:
        """The techniques these configs select (``init`` and ``normalization``: their dataclasses'
        defaults when None; ``adaptive``: name -> config), built."""
        groups: dict[str, Any] = {"init": init or InitScheme(), "normalization": normalization or NormalizationConfig()}
        known = registry.load()
        chosen = []
        for name, config in (adaptive or {}).items():
            if name not in known:
                raise ValueError(f"adaptive={name!r} is not allowed: one of {', '.join(known)}")
            chosen.append((known[name], config))
        chosen += [(registry.options(group)[config.name], config) for group, config in groups.items()]
        return cls([(t, t.build(config)) for t, config in chosen])

    def pipeline(self, hook: str) -> list:
        return [obj for t, obj in self.built if hook in t.hooks]

    def modules(self) -> dict[str, nn.Module]:
        """The technique objects that are modules, by the name the agent keeps each under."""
        return {registry.MODULE_NAMES.get(t.group, t.name): obj for t, obj in self.built if isinstance(obj, nn.Module)}

    def state_dict(self) -> dict:
        """The other objects' state (the modules' is the agent's own)."""
        return {
            name: obj.state_dict()
            for name, obj in self.selected.items()
            if hasattr(obj, "state_dict") and not isinstance(obj, nn.Module)
        }

    def load_state_dict(self, state: dict) -> None:
        for name, obj in self.selected.items():
            if hasattr(obj, "load_state_dict") and not isinstance(obj, nn.Module):
                obj.load_state_dict(state[name])


class Agent(Declaration, nn.Module):
    """Base class: owns the run's generators and the state an agent must checkpoint."""

    #: Metrics whose NaN means divergence (others may be NaN when not computed).
    MUST_BE_FINITE: ClassVar[frozenset[str]] = frozenset()

    def __init__(
        self, obs_dim: int, act_dim: int, cfg: Any, techniques: Techniques, total_steps: int, num_envs: int, seed: int
    ):
        super().__init__()
        self.obs_dim, self.act_dim, self.cfg = obs_dim, act_dim, cfg
        self.tech, self.total_steps, self.num_envs = techniques, total_steps, num_envs
        self.gen = torch.Generator().manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        # The hooks every agent calls, each a pipeline of the selected techniques (techniques.registry)
        self.init_pipeline = techniques.pipeline("initialize")
        self.observation_pipeline = techniques.pipeline("observations")
        self.reward_pipeline = techniques.pipeline("rewards")
        self.gradient_pipeline = techniques.pipeline("gradients")
        self.lr_pipeline = techniques.pipeline("learning_rate")
        for name, module in techniques.modules().items():  # their state is the agent's (checkpoints)
            self.add_module(name, module)
        for stage in self.observation_pipeline:
            stage.size(obs_dim)
        self.updates = 0
        self.stop_overdue: Callable[[], bool] = never  # the loop's stop, once watched (``watch_stop``)
        self.device = torch.device("cpu")  # where the networks are (``place``)

    # -- the device ---------------------------------------------------------------
    def place(self, device: torch.device) -> None:
        """Move every module, parameter and buffer of the agent to ``device``, right after construction
        (``build``; the optimisers hold no state yet and keep their parameters, which move in place).
        The generators, the stored transitions and the techniques' statistics stay in host memory:
        random numbers are drawn there (the same streams on every device), a batch goes to the device
        once per update and an action comes back once per step. On the cpu nothing moves."""
        device = torch.device(device)
        if device != self.device:
            self.to(device)
            self.device = device

    def on_device(self, x: np.ndarray | torch.Tensor) -> torch.Tensor:
        """``x`` as a tensor on the agent's device (on the cpu, a numpy array's memory, not a copy)."""
        return torch.as_tensor(x).to(self.device)

    def noise(self, shape) -> torch.Tensor:
        """Standard normal draws of the run's generator (in host memory), on the agent's device."""
        return torch.randn(shape, generator=self.gen).to(self.device)

    # -- the loop's interface -------------------------------------------------
    def act(self, obs: np.ndarray, explore: bool) -> np.ndarray:
        raise NotImplementedError

    def observe(self, obs, actions, rewards, next_obs, terminated, truncated) -> None:
        raise NotImplementedError

    def ready(self) -> bool:
        raise NotImplementedError

    def update(self, step: int) -> dict[str, float]:
        raise NotImplementedError

    # -- stopping inside long computations ----------------------------------------
    def watch_stop(self, overdue: Callable[[], bool]) -> None:
        """Poll ``overdue`` before every optimiser step (each minibatch, epoch and gradient step of
        every algorithm) and at the other ``stop_point``s (TRPO's CG and line search, CGP's searches,
        evaluation episodes): once it is true they raise ``StopNow``. Polling changes no number."""
        self.stop_overdue = overdue
        for opt in self.optimizers().values():
            opt.register_step_pre_hook(lambda *_: self.stop_point())

    def stop_point(self) -> None:
        if self.stop_overdue():
            raise StopNow

    def precision(self) -> dict[str, str]:
        """The arithmetic this agent computes with, as ``status.json`` records it (``ablate_rl.algos.precision``)."""
        return {"networks": "float32"}

    # -- the hooks every agent calls ----------------------------------------------
    def initialized(self, net: nn.Module, role: str) -> Any:
        """``net`` through the ``initialize`` pipeline (the init scheme), in place; ``role``: policy or value."""
        for technique in self.init_pipeline:
            technique.initialize(net, role)
        return net

    def observations(self, x: torch.Tensor) -> torch.Tensor:
        """What the networks see of observations ``x``: each ``observations`` stage in turn."""
        for stage in self.observation_pipeline:
            x = stage.observations(x)
        return x

    def learn_observations(self, x: torch.Tensor) -> None:
        """Update each ``observations`` stage's statistics from training observations ``x``, as the
        stages before it pass them on."""
        for i, stage in enumerate(self.observation_pipeline):
            if i:
                x = self.observation_pipeline[i - 1].observations(x)
            stage.update(x)

    def learning_rate(self, lr: float, progress: float) -> float:
        """``lr`` through the ``learning_rate`` pipeline at ``progress`` (the fraction of env steps done)."""
        for technique in self.lr_pipeline:
            lr = technique.learning_rate(lr, progress)
        return lr

    def set_learning_rate(self, opt: torch.optim.Optimizer, lr: float, progress: float) -> float:
        """Set ``opt``'s learning rate from ``lr`` through the pipeline; returns it (logged)."""
        lr = self.learning_rate(lr, progress)
        for group in opt.param_groups:
            group["lr"] = lr
        return lr

    def clip_gradients(self, params: Iterable[torch.Tensor]) -> float:
        """The ``gradients`` pipeline on ``params``' gradients; returns their global L2 norm before
        clipping (measured when the pipeline is empty)."""
        params = list(params)
        if not self.gradient_pipeline:
            return float(global_grad_norm(params))
        norms = [technique.gradients(params) for technique in self.gradient_pipeline]
        return norms[0]

    def train_rewards(self, rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """The training rewards after the ``rewards`` pipeline (call only when it is not empty)."""
        for technique in self.reward_pipeline:
            rewards = technique.rewards(rewards, terminated, truncated)
        return rewards

    # -- checkpointing ----------------------------------------------------------
    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {k: v for k, v in vars(self).items() if isinstance(v, torch.optim.Optimizer)}

    def extra_state(self) -> dict:
        """Non-module state (buffers, counters); subclasses extend."""
        return {}

    def load_extra_state(self, state: dict) -> None:
        pass

    def checkpoint_state(self) -> dict:
        return {
            "modules": self.state_dict(),
            "optimizers": {k: o.state_dict() for k, o in self.optimizers().items()},
            "gen": self.gen.get_state(),
            "rng": self.rng.bit_generator.state,
            "updates": self.updates,
            "extra": self.extra_state(),
            **({"techniques": t} if (t := self.tech.state_dict()) else {}),
        }

    def load_checkpoint_state(self, state: dict) -> None:
        self.load_state_dict(state["modules"])
        for k, o in self.optimizers().items():
            o.load_state_dict(state["optimizers"][k])
        self.gen.set_state(state["gen"])
        self.rng.bit_generator.state = state["rng"]
        self.updates = int(state["updates"])
        self.load_extra_state(state["extra"])
        self.tech.load_state_dict(state.get("techniques", {}))

    def parameters_finite(self) -> bool:
        return all(bool(torch.isfinite(p).all()) for p in self.parameters())
