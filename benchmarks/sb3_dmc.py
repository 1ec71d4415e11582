"""Stable-Baselines3 on the study's dm_control tasks, with this project's hyper-parameters.

``DMCGym`` is a minimal gymnasium env around ``dm_control`` (flattened float32
observations, the task's action box, ``truncated`` at the 1000-step time limit,
``terminated`` only where the discount is 0). ``make_model`` builds SB3's PPO, TD3 or SAC
from a composed ``RunConfig``'s ``algo`` section, so SB3 runs with exactly the sizes and
cadence our agent runs with (including any ``--quick`` shrinking). ``PhaseCallback``
splits ``learn`` into rollout and update time with SB3's own rollout hooks.

Needs the ``bench`` extra: ``pip install -e '.[bench]'``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium.spaces import Box

from ablate_rl.envs import TASKS

#: our algorithm name -> SB3 class name (TRPO and CGP have no SB3 counterpart)
SB3_ALGOS = {"ppo": "PPO", "td3": "TD3", "sac": "SAC"}


class DMCGym(gym.Env):
    """One dm_control task as a gymnasium env; episodes are truncated by the task's time limit."""

    metadata = {"render_modes": []}

    def __init__(self, task: str, seed: int = 0):
        from dm_control import suite

        domain, name = TASKS[task]
        self._env = suite.load(
            domain, name, task_kwargs={"random": seed}, environment_kwargs={"flat_observation": True}
        )
        spec = self._env.action_spec()
        obs_dim = self._env.observation_spec()["observations"].shape[0]
        self.observation_space = Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self.action_space = Box(spec.minimum.astype(np.float32), spec.maximum.astype(np.float32), dtype=np.float32)

    @staticmethod
    def _obs(ts) -> np.ndarray:
        return ts.observation["observations"].astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.task.random.seed(seed)
        return self._obs(self._env.reset()), {}

    def step(self, action):
        ts = self._env.step(action)
        last = ts.last()
        terminated = bool(last and ts.discount == 0.0)
        return self._obs(ts), float(ts.reward or 0.0), terminated, bool(last and not terminated), {}


def _activation(name: str):
    from torch import nn

    return {"relu": nn.ReLU, "tanh": nn.Tanh}[name]


def ppo_kwargs(cfg, adaptive, n_envs: int) -> dict:
    """SB3 PPO arguments equal to our PPO config (separate 64-64 tanh pi/vf nets, no shared trunk)."""
    lr = cfg.lr
    schedule = (lambda remaining: lr * remaining) if "lrs" in adaptive else lr  # ours: linear to 0
    return dict(
        learning_rate=schedule,
        n_steps=cfg.batch_size // n_envs,
        batch_size=cfg.minibatch_size,
        n_epochs=cfg.epochs,
        gamma=cfg.gamma,
        gae_lambda=cfg.lam,
        clip_range=cfg.clip,
        ent_coef=cfg.ent_coef,
        normalize_advantage="an" in adaptive,
        max_grad_norm=math.inf if "grad_clip" not in adaptive else adaptive["grad_clip"].max_norm,
        policy_kwargs=dict(
            net_arch=dict(pi=list(cfg.hidden), vf=list(cfg.hidden)),
            activation_fn=_activation(cfg.activation),
            log_std_init=math.log(cfg.init_std),
        ),
    )


def offpolicy_kwargs(cfg) -> dict:
    """Arguments TD3 and SAC share: sizes, buffer, cadence (``update_every`` env steps, then
    ``gradient_steps`` gradient steps)."""
    return dict(
        learning_rate=cfg.lr,
        buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size,
        tau=cfg.tau,
        gamma=cfg.gamma,
        train_freq=cfg.update_every,
        gradient_steps=cfg.gradient_steps,
        policy_kwargs=dict(net_arch=list(cfg.hidden), activation_fn=_activation(cfg.activation)),
    )


def td3_kwargs(cfg, act_dim: int) -> dict:
    from stable_baselines3.common.noise import NormalActionNoise

    noise = NormalActionNoise(np.zeros(act_dim), cfg.exploration_noise * np.ones(act_dim))
    return dict(
        **offpolicy_kwargs(cfg),
        action_noise=noise,
        policy_delay=cfg.policy_delay,
        target_policy_noise=cfg.policy_noise,
        target_noise_clip=cfg.noise_clip,
    )


def sac_kwargs(cfg) -> dict:
    ent = f"auto_{cfg.alpha}" if cfg.autotune else cfg.alpha  # "auto": target entropy -|A|, as ours
    return dict(**offpolicy_kwargs(cfg), ent_coef=ent, target_entropy="auto")


def make_model(run, n_envs: int = 1):
    """SB3's counterpart of ``run.algo`` on ``run.env`` (CPU, quiet), seeded with ``run.seed``."""
    import stable_baselines3 as sb3
    from stable_baselines3.common.env_util import make_vec_env

    algo = run.algo.name
    env = make_vec_env(lambda: DMCGym(run.env, run.seed), n_envs=n_envs, seed=run.seed)
    if algo == "ppo":
        kwargs = ppo_kwargs(run.algo, run.adaptive, n_envs)
    elif algo == "td3":
        kwargs = td3_kwargs(run.algo, env.action_space.shape[0])
    elif algo == "sac":
        kwargs = sac_kwargs(run.algo)
    else:
        raise ValueError(f"no SB3 counterpart of {algo!r}; one of {', '.join(SB3_ALGOS)}")
    return getattr(sb3, SB3_ALGOS[algo])("MlpPolicy", env, device="cpu", seed=run.seed, verbose=0, **kwargs)


def PhaseCallback(clock):
    """An SB3 callback that times ``collect_rollouts`` as ``rollout`` and the rest as ``update``.

    ``clock`` is anything with ``switch(phase)`` and ``stop()`` (``bench_timing.Clock``).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class _Phases(BaseCallback):
        def _on_rollout_start(self) -> None:
            clock.switch("rollout")

        def _on_rollout_end(self) -> None:
            clock.switch("update")

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            clock.stop()

    return _Phases()
