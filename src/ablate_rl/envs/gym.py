"""Gymnasium continuous-control tasks under the contract of ``dmc.DMCEnv``.

Flat float32 observations (``gymnasium.spaces.flatten``), actions in [-1, 1] mapped onto the
task's finite ``Box`` limits, and Gymnasium's own ``terminated`` kept apart from ``truncated``
(its ``TimeLimit`` is a truncation, as DMC's time limit is). Each episode starts from
``reset(seed=episode_seed(...))``, so the initial state depends only on ``(seed, stream, env
index, episode index)``, as for dm_control.

Needs the optional ``gymnasium`` extra (``pip install 'ablate_rl[gymnasium]'``); it is
imported only when a Gymnasium task is used.
"""

from __future__ import annotations

import functools

import numpy as np

from ablate_rl.envs.dmc import SingleEnv, episode_seed, mujoco_warnings_to_log

#: ``RunConfig.env`` of Gymnasium's environment ``<id>`` is ``gym:<id>`` (``env=gym env.name=<id>``).
PREFIX = "gym:"


def _gymnasium():
    try:
        import gymnasium
    except ImportError:
        raise ValueError("a gym: task needs Gymnasium: pip install 'ablate_rl[gymnasium]'") from None
    return gymnasium


@functools.cache
def problem(env_id: str) -> str | None:
    """Why ``env_id`` cannot run under the contract (one line), or None when it can."""
    gymnasium = _gymnasium()
    if env_id not in gymnasium.envs.registry:
        return "a Gymnasium environment id (e.g. Pendulum-v1, HalfCheetah-v5)"
    try:
        mujoco_warnings_to_log()  # Gymnasium's MuJoCo tasks
        env = gymnasium.make(env_id)
    except Exception as e:  # a missing extra (box2d, mujoco), a broken install
        return f"Gymnasium cannot make it: {str(e).splitlines()[0] if str(e) else type(e).__name__}"
    space = env.action_space
    env.close()
    if not isinstance(space, gymnasium.spaces.Box):
        return f"a continuous-control task (a Box action space; it has {type(space).__name__})"
    if not (np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))):
        return "a task with finite action limits (they are rescaled from [-1, 1])"
    return None


class GymEnv(SingleEnv):
    """One Gymnasium task with flat float32 observations and actions in [-1, 1]."""

    def __init__(self, env_id: str, seed: int, stream: int = 0, index: int = 0):
        gymnasium = _gymnasium()
        why = problem(env_id)
        if why is not None:
            raise ValueError(f"env.name={env_id!r} is not allowed: {why}")
        mujoco_warnings_to_log()
        self._env = gymnasium.make(env_id)
        self._flatten = functools.partial(gymnasium.spaces.flatten, self._env.observation_space)
        space = self._env.action_space
        self.low, self.high = space.low.astype(np.float64).ravel(), space.high.astype(np.float64).ravel()
        self.unit = bool(np.all(self.low == -1.0) and np.all(self.high == 1.0))
        self._action_shape = space.shape
        self.obs_dim = int(gymnasium.spaces.flatdim(self._env.observation_space))
        self.act_dim = int(self.low.size)
        self.seed, self.stream, self.index = seed, stream, index
        self.episode = 0  # index of the *next* episode reset() starts

    def scale(self, action: np.ndarray) -> np.ndarray:
        """Clip to [-1, 1] and map onto the task's action limits (works on batches too)."""
        a = np.clip(action, -1.0, 1.0)
        return a if self.unit else self.low + (a + 1.0) * 0.5 * (self.high - self.low)

    def reset_into(self, row: np.ndarray) -> None:
        obs, _ = self._env.reset(seed=episode_seed(self.seed, self.stream, self.index, self.episode))
        self.episode += 1
        row[:] = self._flatten(obs)

    def step_into(self, scaled_action: np.ndarray, row: np.ndarray) -> tuple[float, bool, bool]:
        """Steps with an action already ``scale``d; writes the observation into ``row``.

        Returns ``(reward, terminated, truncated)``; an episode that terminates on its last
        allowed step is a termination (its next state has no value).
        """
        action = np.asarray(scaled_action, self._env.action_space.dtype).reshape(self._action_shape)
        obs, reward, terminated, truncated, _ = self._env.step(action)
        row[:] = self._flatten(obs)
        terminated = bool(terminated)
        return float(reward), terminated, bool(truncated) and not terminated
