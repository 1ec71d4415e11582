"""Data stores: GAE, the on-policy rollout buffer and the off-policy replay ring."""

from __future__ import annotations

import numpy as np
import torch


def gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    next_values: torch.Tensor,
    terminated: torch.Tensor,
    truncated: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation over a ``(T, N)`` rollout.

    ``next_values[t]`` is V of the true successor of step ``t`` (the final observation
    where an episode ended), so a truncated step bootstraps from it while a terminated
    one does not; both cut the trace. Returns ``(advantages, returns)``.
    """
    not_term = 1.0 - terminated.to(rewards.dtype)
    not_done = 1.0 - (terminated | truncated).to(rewards.dtype)
    deltas = rewards + gamma * not_term * next_values - values
    adv = torch.zeros_like(rewards)
    running = torch.zeros_like(rewards[0])
    for t in range(rewards.shape[0] - 1, -1, -1):
        running = deltas[t] + gamma * lam * not_done[t] * running
        adv[t] = running
    return adv, adv + values


class RolloutBuffer:
    """A preallocated ``(T, N)`` on-policy batch: ``T * N`` env steps (PPO's 2048).

    Storage is numpy, written row by row from the numpy arrays the envs and the policy
    already hold (a numpy row assignment costs a fraction of a torch indexed copy);
    the fields are exposed as torch tensors sharing that memory.
    """

    FIELDS = ("obs", "actions", "rewards", "next_obs", "terminated", "truncated")

    def __init__(self, steps_per_env: int, num_envs: int, obs_dim: int, act_dim: int):
        t, n = steps_per_env, num_envs
        shapes = {
            "obs": ((t, n, obs_dim), np.float32),
            "actions": ((t, n, act_dim), np.float32),
            "rewards": ((t, n), np.float32),
            "next_obs": ((t, n, obs_dim), np.float32),
            "terminated": ((t, n), np.bool_),
            "truncated": ((t, n), np.bool_),
        }
        self._rows: list[np.ndarray] = [np.zeros(shape, dtype) for shape, dtype in shapes.values()]
        for f, a in zip(self.FIELDS, self._rows):
            setattr(self, f, torch.from_numpy(a))
        self.capacity, self.pos = t, 0

    @property
    def full(self) -> bool:
        return self.pos == self.capacity

    def add(self, obs, actions, rewards, next_obs, terminated, truncated) -> None:
        """One step of every env, as numpy arrays (or anything numpy can assign from)."""
        i = self.pos
        for a, v in zip(self._rows, (obs, actions, rewards, next_obs, terminated, truncated)):
            a[i] = v
        self.pos += 1

    def clear(self) -> None:
        self.pos = 0

    def state_dict(self) -> dict:
        return {"pos": self.pos, **{f: getattr(self, f)[: self.pos].clone() for f in self.FIELDS}}

    def load_state_dict(self, state: dict) -> None:
        self.pos = int(state["pos"])
        for f in self.FIELDS:
            getattr(self, f)[: self.pos] = state[f]


class ReplayBuffer:
    """Preallocated ring of transitions; samples with the run's own generator.

    Observations are stored raw; an observation normaliser is applied at sampling
    time with the current statistics (normalising at insertion would freeze stale
    statistics into old transitions). ``truncated`` is stored so TD targets can
    bootstrap at the time limit; only ``terminated`` stops bootstrapping.
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, rng: np.random.Generator):
        self.capacity, self.rng = int(capacity), rng
        self.obs = np.zeros((self.capacity, obs_dim), np.float32)
        self.next_obs = np.zeros((self.capacity, obs_dim), np.float32)
        self.actions = np.zeros((self.capacity, act_dim), np.float32)
        self.rewards = np.zeros(self.capacity, np.float32)
        self.terminated = np.zeros(self.capacity, np.float32)
        self.truncated = np.zeros(self.capacity, np.float32)
        self.pos, self.size = 0, 0

    FIELDS = ("obs", "next_obs", "actions", "rewards", "terminated", "truncated")

    def __len__(self) -> int:
        return self.size

    def add(self, obs, actions, rewards, next_obs, terminated, truncated) -> None:
        """Add a batch of ``n`` transitions (one per env)."""
        n = len(rewards)
        idx = (self.pos + np.arange(n)) % self.capacity
        self.obs[idx], self.actions[idx], self.rewards[idx] = obs, actions, rewards
        self.next_obs[idx], self.terminated[idx], self.truncated[idx] = next_obs, terminated, truncated
        self.pos = int((self.pos + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int) -> dict[str, torch.Tensor]:
        idx = self.rng.integers(0, self.size, size=batch_size)
        return {f: torch.from_numpy(getattr(self, f)[idx]) for f in self.FIELDS}

    def state_dict(self) -> dict:
        """The filled part only (a 1e6 buffer is mostly empty early in a run)."""
        n = self.size
        return {"pos": self.pos, "size": n, **{f: torch.from_numpy(getattr(self, f)[:n].copy()) for f in self.FIELDS}}

    def load_state_dict(self, state: dict) -> None:
        self.pos, self.size = int(state["pos"]), int(state["size"])
        for f in self.FIELDS:
            getattr(self, f)[: self.size] = state[f].numpy()
