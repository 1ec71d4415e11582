"""The agent protocol the loop drives, and the techniques an agent is built with.

An agent turns observations into actions (``act``), takes transitions
(``observe``), says when an update is due (``ready``) and performs it (``update``),
returning a flat dict of float metrics. Only the loop logs. ``HOOKS`` names the
technique hooks an algorithm exposes; validation rejects a technique needing any other, so an
arm can never be a silent no-op.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from ablate_rl.algos.registry import Declaration
from ablate_rl.techniques import registry
from ablate_rl.techniques.init import InitScheme
from ablate_rl.techniques.normalize import IdentityNormalizer, ObsNormalizer, identity_normalizer


class StopNow(Exception):
    """Raised at a ``stop_point`` of a long computation (an update, an evaluation) once the loop's
    stop is overdue: the run stops where it is and resumes from its last checkpoint."""


def never() -> bool:
    return False


class Techniques:
    """Everything under test, as ready-made objects: ``init``, the observation ``normalizer``
    factory, and the selected techniques of the registry (``techniques.registry``) by name. A
    slot that is not selected reads as its identity version; ``pipeline(hook)`` lists the
    selected objects that fill a pipeline hook (empty when none is selected)."""

    def __init__(
        self,
        init: InitScheme | None = None,
        normalizer: Callable[[int], ObsNormalizer | IdentityNormalizer] = identity_normalizer,
        **selected: Any,
    ):
        self.init = init if init is not None else InitScheme()
        self.normalizer = normalizer
        self.selected = selected
        known = registry.load()
        for name, obj in selected.items():
            if name not in known:
                raise ValueError(f"technique {name!r}: one of {', '.join(known)}")
            setattr(self, name, obj)

    def __getattr__(self, name: str):  # only for names not set: a slot left off
        technique = registry.load().get(name)
        if technique is None or technique.off is None:
            raise AttributeError(name)
        obj = technique.off()
        setattr(self, name, obj)
        return obj

    def pipeline(self, hook: str) -> list:
        return [obj for name, obj in self.selected.items() if hook in registry.TECHNIQUES[name].hooks]

    def state_dict(self) -> dict:
        return {name: obj.state_dict() for name, obj in self.selected.items() if hasattr(obj, "state_dict")}

    def load_state_dict(self, state: dict) -> None:
        for name, obj in self.selected.items():
            if hasattr(obj, "load_state_dict"):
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
        self.normalizer = techniques.normalizer(obs_dim)
        self.reward_pipeline = techniques.pipeline("rewards")  # empty unless a technique is selected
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
        """The arithmetic this agent computes with, as ``status.json`` records it (``ablate_rl.precision``)."""
        return {"networks": "float32"}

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
