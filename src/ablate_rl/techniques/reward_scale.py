"""Reward scaling (Engstrom et al. 2020, "Implementation Matters"): each training reward is
divided by the running standard deviation of the discounted return ``R_t = gamma R_{t-1} + r_t``
(one ``R`` per env, reset after an episode ends), not shifted. Evaluation returns stay raw.

Its state (each env's ``R`` and the running moments) is checkpointed with the agent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ablate_rl.checks import positive, unit_interval
from ablate_rl.techniques.registry import Technique, register


@dataclass
class RewardScaleConfig:
    gamma: float = 0.99  # the return's discount (the algorithms' own gamma by default)
    eps: float = 1e-8

    def __post_init__(self):
        unit_interval("adaptive.reward_scale.gamma", self.gamma)
        positive("adaptive.reward_scale.eps", self.eps)


class RewardScale:
    def __init__(self, gamma: float = 0.99, eps: float = 1e-8):
        self.gamma, self.eps = gamma, eps
        self.ret: np.ndarray | None = None  # each env's discounted return so far
        self.count, self.mean, self.var = 0, 0.0, 0.0  # of every R seen (population variance)

    def _add(self, x: np.ndarray) -> None:
        """Chan et al.'s parallel update of the running mean and variance by a batch ``x``."""
        n, m, v = len(x), float(x.mean()), float(x.var())
        total = self.count + n
        delta = m - self.mean
        self.var = (self.var * self.count + v * n + delta**2 * self.count * n / total) / total
        self.mean += delta * n / total
        self.count = total

    def rewards(self, rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        if self.ret is None:
            self.ret = np.zeros(len(rewards))
        self.ret = self.gamma * self.ret + rewards
        self._add(self.ret)
        scaled = (rewards / np.sqrt(self.var + self.eps)).astype(rewards.dtype)
        self.ret[terminated | truncated] = 0.0
        return scaled

    def state_dict(self) -> dict:
        return {
            "ret": None if self.ret is None else self.ret.copy(),
            "count": self.count,
            "mean": self.mean,
            "var": self.var,
        }

    def load_state_dict(self, state: dict) -> None:
        self.ret = None if state["ret"] is None else np.array(state["ret"])
        self.count, self.mean, self.var = int(state["count"]), float(state["mean"]), float(state["var"])


register(Technique("reward_scale", RewardScaleConfig, frozenset({"rewards"}), lambda c: RewardScale(c.gamma, c.eps)))
