"""Reward scaling as Stable-Baselines3's ``VecNormalize`` normalises rewards (``norm_reward``;
the scheme of Engstrom et al. 2020 and OpenAI baselines): each training reward is divided by
the running standard deviation of the discounted return, not shifted, and clipped.

On every training step, exactly as ``VecNormalize.step_wait`` (SB3 2.x):

1. each env's return ``R <- gamma R + r`` (float64, ``R`` reset to 0 after the env's previous
   step ended an episode);
2. the running moments of ``R`` take this step's ``R`` of every env as one batch (Chan et al.'s
   parallel update, SB3's ``RunningMeanStd``), from a prior of mean 0, variance ``prior_var``
   (SB3: 1) with weight ``prior_count`` (SB3: its ``epsilon``, 1e-4);
3. the reward is scaled by the moments just updated,
   ``clip(r / sqrt(var + eps), -clip, clip)``, cast to float32;
4. ``R`` is reset to 0 where the step ended an episode, by termination or by truncation (SB3's
   ``dones``, which ``DummyVecEnv`` sets to ``terminated or truncated``).

``rewards`` does all four (on-policy agents store its output); ``scale`` is step 3 alone, with
the current moments (off-policy agents store raw rewards and scale each sampled batch, as SB3's
``ReplayBuffer`` does under ``VecNormalize``). Evaluation returns stay raw. ``gamma`` is the
algorithm's own discount unless the config sets it. Each env's ``R`` and the moments are
checkpointed with the agent.
"""

from __future__ import annotations

import numpy as np

from ablate_rl.techniques.configs import RewardScaleConfig  # noqa: F401  (re-exported)


class RewardScale:
    def __init__(
        self,
        gamma: float | None = None,
        eps: float = 1e-8,
        clip: float = 10.0,
        prior_var: float = 1.0,
        prior_count: float = 1e-4,
    ):
        self.gamma, self.eps, self.clip = gamma, eps, clip
        self.ret: np.ndarray | None = None  # each env's discounted return so far
        self.count, self.mean, self.var = float(prior_count), 0.0, float(prior_var)  # of every R seen

    def discount(self, gamma: float) -> None:
        """The agent's own discount, used unless the config set ``gamma``."""
        if self.gamma is None:
            self.gamma = gamma

    def _add(self, x: np.ndarray) -> None:
        """Chan et al.'s parallel update of the running mean and (population) variance by a batch
        ``x``, operation for operation as SB3's ``RunningMeanStd.update``."""
        n, m, v = len(x), float(x.mean()), float(x.var())
        total = self.count + n
        delta = m - self.mean
        self.var = (self.var * self.count + v * n + delta**2 * self.count * n / total) / total
        self.mean += delta * n / total
        self.count = total

    def scale(self, rewards: np.ndarray) -> np.ndarray:
        """``rewards`` scaled by the current moments (no update): SB3's ``normalize_reward``."""
        return np.clip(rewards / np.sqrt(self.var + self.eps), -self.clip, self.clip).astype(np.float32)

    def rewards(self, rewards: np.ndarray, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """One training step of every env: update the moments, then scale (SB3's ``step_wait``)."""
        if self.gamma is None:
            raise RuntimeError("reward_scale: the agent must give its discount (discount(gamma)) first")
        if self.ret is None:
            self.ret = np.zeros(len(rewards))
        self.ret = self.ret * self.gamma + rewards
        self._add(self.ret)
        scaled = self.scale(rewards)
        self.ret[terminated | truncated] = 0.0
        return scaled

    def state_dict(self) -> dict:
        """Plain floats (exact for float64): ``torch.load(weights_only=True)`` refuses numpy arrays."""
        return {
            "ret": None if self.ret is None else self.ret.tolist(),
            "count": self.count,
            "mean": self.mean,
            "var": self.var,
        }

    def load_state_dict(self, state: dict) -> None:
        self.ret = None if state["ret"] is None else np.array(state["ret"], np.float64)
        self.count, self.mean, self.var = float(state["count"]), float(state["mean"]), float(state["var"])
