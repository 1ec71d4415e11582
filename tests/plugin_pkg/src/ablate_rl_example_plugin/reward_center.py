"""Reward centering (Naik et al. 2024, "simple" centering): training rewards minus a running
average of the rewards, ``rbar <- rbar + step * (mean(r) - rbar)`` over each step's envs, updated
before it is subtracted. A ``rewards`` technique: on-policy agents store ``rewards(...)``,
off-policy agents store raw rewards and pass sampled batches through ``scale``. Evaluation
returns stay raw. The average is checkpointed with the agent."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ablate_rl.config.checks import unit_interval
from ablate_rl.techniques.registry import Technique, register


@dataclass
class RewardCenterConfig:
    step: float = 0.01  # the running average's step size

    def __post_init__(self):
        unit_interval("adaptive.reward_center.step", self.step)


class RewardCenter:
    def __init__(self, step: float = 0.01):
        self.step, self.average = step, 0.0

    def discount(self, gamma: float) -> None:
        """Centering needs no discount."""

    def scale(self, rewards: np.ndarray) -> np.ndarray:
        return (rewards - self.average).astype(np.float32)

    def rewards(self, rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        self.average += self.step * (float(np.mean(rewards)) - self.average)
        return self.scale(rewards)

    def state_dict(self) -> dict:
        return {"average": self.average}

    def load_state_dict(self, state: dict) -> None:
        self.average = float(state["average"])


register(Technique("reward_center", RewardCenterConfig, frozenset({"rewards"}), lambda c: RewardCenter(c.step)))
