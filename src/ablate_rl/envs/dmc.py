"""DeepMind Control Suite wrapper: flat float32 observations, actions in [-1, 1].

DMC episodes end only by the 1000-step time limit. That end is a *truncation*
(the value of the next state still counts), distinct from a *termination*
(``discount == 0``), which no task of the study has but which is handled anyway.

Every episode's initial state is a function of ``(seed, stream, env index, episode
index)`` only: the task's random state is reseeded at each reset. That makes runs
reproducible, evaluation independent of training history, and lets a checkpoint
restore the envs from their episode counters alone.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from ablate_rl.envs import fast_tasks

logging.getLogger("absl").setLevel(logging.ERROR)  # dm_control's model-compiler notices

#: The study's tasks (conf/env/<name>.yaml): option name -> (domain, task). Any other suite
#: task runs too, by its name in ``suite_tasks()``.
TASKS: dict[str, tuple[str, str]] = {
    "cartpole_balance": ("cartpole", "balance"),
    "cartpole_swingup": ("cartpole", "swingup"),
    "acrobot_swingup": ("acrobot", "swingup"),
    "cheetah_run": ("cheetah", "run"),
    "hopper_hop": ("hopper", "hop"),
    "walker_run": ("walker", "run"),
}


@functools.cache
def suite_tasks() -> dict[str, tuple[str, str]]:
    """Every dm_control suite task: ``<domain>_<task>`` -> (domain, task), in suite order."""
    from dm_control import suite

    return {f"{domain}_{task}": (domain, task) for domain, task in suite.ALL_TASKS}


@functools.cache
def mujoco_warnings_to_log() -> None:
    """MuJoCo's warnings go to the ``ablate_rl.mujoco`` logger (a run's run.log; stderr where nothing
    configured logging), instead of a ``MUJOCO_LOG.TXT`` its default handler writes into the
    working directory. Call before the first model is compiled; it changes no number."""
    import mujoco

    log = logging.getLogger("ablate_rl.mujoco")
    mujoco.set_mju_user_warning(lambda message: log.warning("MuJoCo: %s", message.strip()))


def episode_seed(seed: int, stream: int, index: int, episode: int) -> int:
    """A 32-bit seed for one episode, independent across all four coordinates."""
    return int(np.random.SeedSequence(seed, spawn_key=(stream, index, episode)).generate_state(1)[0])


class SingleEnv:
    """One task's env: ``reset`` and ``step`` that allocate, over the subclass's ``obs_dim``,
    ``scale``, ``reset_into`` and ``step_into`` (which write into a given row)."""

    obs_dim: int

    def scale(self, action: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def reset_into(self, row: np.ndarray) -> None:
        raise NotImplementedError

    def step_into(self, scaled_action: np.ndarray, row: np.ndarray) -> tuple[float, bool, bool]:
        raise NotImplementedError

    def reset(self) -> np.ndarray:
        row = np.empty(self.obs_dim, np.float32)
        self.reset_into(row)
        return row

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool]:
        """Returns ``(obs, reward, terminated, truncated)``; actions are clipped to [-1, 1]."""
        row = np.empty(self.obs_dim, np.float32)
        return (row, *self.step_into(self.scale(action), row))


class DMCEnv(SingleEnv):
    """One dm_control task with flat float32 observations and actions in [-1, 1].

    Observations are flattened in dm_control's own order (the task's observation dict,
    as ``flat_observation=True`` would) straight into a caller's float32 row: no
    intermediate arrays per step (``VecEnv`` passes rows of its batch).
    """

    def __init__(self, domain: str, task: str, seed: int, stream: int = 0, index: int = 0):
        from dm_control import suite

        mujoco_warnings_to_log()
        self._env = suite.load(domain, task, task_kwargs={"random": 0})
        self.fast = fast_tasks.install(domain, self._env)  # the same floats, computed faster
        spec = self._env.action_spec()
        self.low, self.high = spec.minimum.astype(np.float64), spec.maximum.astype(np.float64)
        self.unit = bool(np.all(self.low == -1.0) and np.all(self.high == 1.0))
        self._fields: list[tuple[str, slice, bool]] = []  # (key, row slice, needs ravel)
        i = 0
        for key, s in self._env.observation_spec().items():
            n = int(np.prod(s.shape, dtype=int))
            self._fields.append((key, slice(i, i + n), len(s.shape) > 1))
            i += n
        self.obs_dim = i
        self.act_dim = int(spec.shape[0])
        self.seed, self.stream, self.index = seed, stream, index
        self.episode = 0  # index of the *next* episode reset() starts

    def scale(self, action: np.ndarray) -> np.ndarray:
        """Clip to [-1, 1] and map onto the task's action limits (works on batches too)."""
        a = np.clip(action, -1.0, 1.0)
        return a if self.unit else self.low + (a + 1.0) * 0.5 * (self.high - self.low)

    def _write(self, observation, row: np.ndarray) -> None:
        for key, sl, ravel in self._fields:
            v = observation[key]
            row[sl] = v.ravel() if ravel else v

    def reset_into(self, row: np.ndarray) -> None:
        self._env.task.random.seed(episode_seed(self.seed, self.stream, self.index, self.episode))
        self.episode += 1
        self._write(self._env.reset().observation, row)

    def step_into(self, scaled_action: np.ndarray, row: np.ndarray) -> tuple[float, bool, bool]:
        """Steps with an action already ``scale``d; writes the observation into ``row``.

        Returns ``(reward, terminated, truncated)``.
        """
        ts = self._env.step(scaled_action)
        self._write(ts.observation, row)
        last = ts.last()
        terminated = bool(last and ts.discount == 0.0)
        return float(ts.reward or 0.0), terminated, last and not terminated


class VecEnv:
    """``n`` copies of a task stepped in lockstep in this process, with auto-reset.

    Batching lets the policy run one forward pass for all envs per step. ``reward``,
    ``terminated``, ``truncated`` and ``final_obs`` are reused buffers (copy what you keep);
    each step returns a fresh observation array.
    """

    def __init__(self, envs: list):  # DMCEnv or anything with its interface (envs.gym.GymEnv)
        self.envs = envs
        self.num_envs = len(envs)
        self.obs_dim, self.act_dim = envs[0].obs_dim, envs[0].act_dim
        n, d = self.num_envs, self.obs_dim
        self.obs = np.zeros((n, d), np.float32)
        self.final_obs = np.zeros((n, d), np.float32)  # last obs of an episode that just ended
        self.reward = np.zeros(n, np.float32)
        self.terminated = np.zeros(n, bool)
        self.truncated = np.zeros(n, bool)
        self.episode_return = np.zeros(n, np.float64)
        self.completed_returns: list[float] = []  # returns of episodes finished since last drained
        self.t = 0  # steps since the last reset of all envs (lockstep)

    @property
    def at_episode_start(self) -> bool:
        """True when every env has just been reset together.

        DMC episodes all end together, by the time limit; where episodes can terminate (some
        Gymnasium tasks), several envs meet such a boundary only by chance.
        """
        return self.t == 0

    def reset(self) -> np.ndarray:
        for env, row in zip(self.envs, self.obs):
            env.reset_into(row)
        self.episode_return[:] = 0.0
        self.t = 0
        return self.obs

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Step every env; fills ``reward``, ``terminated``, ``truncated``, ``final_obs``.

        Returns the next observations (the reset observation where an episode ended).
        """
        any_done = False
        out = np.empty_like(self.obs)  # fresh each step: callers may keep the previous one
        scaled = self.envs[0].scale(actions)  # every env has the same limits
        for i, env in enumerate(self.envs):
            row = out[i]
            r, term, trunc = env.step_into(scaled[i], row)
            self.reward[i], self.terminated[i], self.truncated[i] = r, term, trunc
            self.episode_return[i] += r
            if term or trunc:
                any_done = True
                self.final_obs[i] = row
                self.completed_returns.append(float(self.episode_return[i]))
                self.episode_return[i] = 0.0
                env.reset_into(row)
        self.obs = out
        self.t = 0 if any_done and (self.terminated | self.truncated).all() else self.t + 1
        return self.obs

    def next_obs_for_bootstrap(self) -> np.ndarray:
        """The true successor observations of the last step (``final_obs`` where done)."""
        done = self.terminated | self.truncated
        return np.where(done[:, None], self.final_obs, self.obs) if done.any() else self.obs

    def drain_returns(self) -> list[float]:
        out, self.completed_returns = self.completed_returns, []
        return out

    def state_dict(self) -> dict:
        return {"episodes": [env.episode for env in self.envs], "t": self.t}

    def load_state_dict(self, state: dict) -> np.ndarray:
        """Restore at an episode start: replays each env's last reset from its counter."""
        if state["t"] != 0:
            raise ValueError("VecEnv state can only be restored at an episode start")
        for env, episode, row in zip(self.envs, state["episodes"], self.obs):
            env.episode = int(episode) - 1
            env.reset_into(row)
        self.episode_return[:] = 0.0
        self.t = 0
        return self.obs
