"""The algorithms' configs and their declarations, torch-free: composing or checking a config
imports this module alone; each agent (its module, torch) loads when a run is built.

Each algorithm is declared by a class holding what the config, the planner and the validation
read (``name``, ``Config``, ``FAMILY``, ``HOOKS``; ``algos.base.Agent``) and
registered with where its agent lives (``Algorithm(agent_at=...)``); the agent class subclasses its
declaration, so each of these facts has one source. Each config dataclass is the one source of
its algorithm's defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ablate_rl.algos.precision import PRECISIONS
from ablate_rl.algos.registry import Algorithm, Declaration, register
from ablate_rl.config.checks import (
    LOG_STD_BOUNDS,
    bounded_update,
    check,
    check_network,
    non_negative,
    one_of,
    positive,
    unit_interval,
    whole,
)

#: ``algo.cem_precision``, the arithmetic of CGP's searches (``algos.cgp``)
CEM_PRECISIONS = ("bfloat16", "float32", "float32_fused")

# -- the families ----------------------------------------------------------------------------


@dataclass
class OnPolicyConfig:
    """Fields shared by the Gaussian policy-gradient methods (PPO, TRPO)."""

    name: str = "???"
    hidden: list[int] = field(default_factory=lambda: [64, 64])
    activation: str = "tanh"
    gamma: float = 0.99
    lam: float = 0.95
    batch_size: int = 2048
    init_std: float = 1.0
    num_envs: int = 4

    def __post_init__(self):
        check_network("algo", self.hidden, self.activation)
        unit_interval("algo.gamma", self.gamma)
        unit_interval("algo.lam", self.lam)
        whole("algo.batch_size", self.batch_size)
        positive("algo.init_std", self.init_std)
        check(
            self.num_envs >= 1 and self.batch_size % self.num_envs == 0,
            "algo.num_envs",
            self.num_envs,
            f"a whole number >= 1 dividing algo.batch_size={self.batch_size}",
        )


#: The run settings of every off-policy algorithm: its updates are many and small, so one
#: train.csv row of means per 1000 env steps.
TRAIN_LOG = {"log": {"train_every": 1000}}


@dataclass
class OffPolicyConfig:
    """Fields shared by TD3, SAC and CGP (the paper's TD3 table where it applies)."""

    name: str = "???"
    hidden: list[int] = field(default_factory=lambda: [400, 300])
    activation: str = "relu"
    lr: float = 1e-3
    gamma: float = 0.99
    tau: float = 5e-3
    buffer_size: int = 1_000_000
    batch_size: int = 100
    update_every: int = 5  # env steps between update rounds
    gradient_steps: int = 5  # gradient steps per round ("update steps 5": one per env step)
    learning_starts: int = 1000
    warmup_steps: int = 0
    precision: str = "float32"  # the networks' hidden layers; bfloat16 needs native bf16 (ablate_rl.algos.precision)

    def __post_init__(self):
        check_network("algo", self.hidden, self.activation)
        positive("algo.lr", self.lr)
        unit_interval("algo.gamma", self.gamma)
        unit_interval("algo.tau", self.tau)
        whole("algo.buffer_size", self.buffer_size)
        whole("algo.batch_size", self.batch_size)
        check(self.update_every >= 1, "algo.update_every", self.update_every, "a whole number of env steps >= 1")
        whole("algo.gradient_steps", self.gradient_steps)
        check(
            self.learning_starts >= 1,
            "algo.learning_starts",
            self.learning_starts,
            "a whole number of env steps >= 1 (the buffer must hold a transition)",
        )
        check(self.warmup_steps >= 0, "algo.warmup_steps", self.warmup_steps, "a whole number of env steps >= 0")
        one_of("algo.precision", self.precision, PRECISIONS)


#: the hooks both agent families call (``Agent.initialized``, ``Agent.observations``; techniques.registry)
EVERY_AGENT = frozenset({"initialize", "observations"})


class OnPolicy(Declaration):
    """What the Gaussian policy-gradient methods (PPO, TRPO) share."""

    FAMILY = "on-policy"
    HOOKS = EVERY_AGENT | {"advantages", "rewards"}


class OffPolicy(Declaration):
    """What TD3, SAC and CGP share."""

    FAMILY = "off-policy"
    HOOKS = EVERY_AGENT | {"learning_rate", "gradients", "rewards", "critic_net"}


# -- the algorithms, by name -----------------------------------------------------------------


@dataclass
class CGPConfig(OffPolicyConfig):
    name: str = "cgp"
    exploration_noise: float = 0.1  # added to the CEM action while training
    cem_samples: int = 64  # actions sampled per state and iteration
    cem_elites: int = 6  # top-k refit
    cem_iters: int = 2
    policy_delay: int = 1  # policy regression every gradient step
    cem_precision: str = "float32"  # the search's hidden layers; bfloat16 (ranking only) needs native bf16

    def __post_init__(self):
        super().__post_init__()
        non_negative("algo.exploration_noise", self.exploration_noise)
        whole("algo.cem_samples", self.cem_samples)
        check(
            1 <= self.cem_elites <= self.cem_samples,
            "algo.cem_elites",
            self.cem_elites,
            f"a whole number in [1, algo.cem_samples={self.cem_samples}]",
        )
        whole("algo.cem_iters", self.cem_iters)
        whole("algo.policy_delay", self.policy_delay)
        knobs = {"algo.gradient_steps": self.gradient_steps, "algo.batch_size": self.batch_size}
        searched = {"algo.cem_samples": self.cem_samples, "algo.cem_iters": self.cem_iters}
        bounded_update(  # two searches per gradient step (the TD target's and the policy's)
            {**knobs, **searched},
            "algo.gradient_steps x algo.batch_size x 2 searches x algo.cem_samples x algo.cem_iters",
            self.gradient_steps * self.batch_size * 2 * self.cem_samples * self.cem_iters,
        )
        one_of("algo.cem_precision", self.cem_precision, CEM_PRECISIONS)


class CGPSpec(OffPolicy):
    name = "cgp"
    Config = CGPConfig


@dataclass
class PPOConfig(OnPolicyConfig):
    """The paper's PPO table; ``ent_coef`` and ``num_envs`` are documented choices."""

    name: str = "ppo"
    lr: float = 3e-4
    minibatch_size: int = 64
    epochs: int = 10
    clip: float = 0.2
    ent_coef: float = 0.0  # the table's 0.1 is reproducible with algo.ent_coef=0.1
    weight_decay: float = 0.0  # the table's alternative: 1e-4
    num_envs: int = 8  # envs stepped in lockstep per process (batched forward)

    def __post_init__(self):
        super().__post_init__()
        positive("algo.lr", self.lr)
        check(
            1 <= self.minibatch_size <= self.batch_size,
            "algo.minibatch_size",
            self.minibatch_size,
            f"a whole number in [1, algo.batch_size={self.batch_size}]",
        )
        whole("algo.epochs", self.epochs)
        bounded_update(
            {"algo.epochs": self.epochs, "algo.batch_size": self.batch_size},
            "algo.epochs x algo.batch_size",
            self.epochs * self.batch_size,
        )
        positive("algo.clip", self.clip)
        non_negative("algo.ent_coef", self.ent_coef)
        non_negative("algo.weight_decay", self.weight_decay)


class PPOSpec(OnPolicy):
    name = "ppo"
    Config = PPOConfig
    HOOKS = OnPolicy.HOOKS | {"learning_rate", "gradients", "policy_kl_stop", "policy_kl_penalty", "value_loss"}


@dataclass
class SACConfig(OffPolicyConfig):
    name: str = "sac"
    autotune: bool = True
    alpha: float = 0.2  # the entropy temperature: fixed, or the starting value under autotune
    init_std: float = 1.0  # every state's initial pre-tanh std: the action limits' half-width

    def __post_init__(self):
        super().__post_init__()
        positive("algo.alpha", self.alpha)
        low, high = LOG_STD_BOUNDS
        check(
            math.exp(low) <= self.init_std <= math.exp(high),
            "algo.init_std",
            self.init_std,
            f"a std inside the log-std clamp, exp({low:g}) to exp({high:g})",
        )


class SACSpec(OffPolicy):
    name = "sac"
    Config = SACConfig


@dataclass
class TD3Config(OffPolicyConfig):
    name: str = "td3"
    exploration_noise: float = 0.1
    policy_noise: float = 0.2
    noise_clip: float = 0.5
    policy_delay: int = 2

    def __post_init__(self):
        super().__post_init__()
        non_negative("algo.exploration_noise", self.exploration_noise)
        non_negative("algo.policy_noise", self.policy_noise)
        positive("algo.noise_clip", self.noise_clip)
        whole("algo.policy_delay", self.policy_delay)


class TD3Spec(OffPolicy):
    name = "td3"
    Config = TD3Config


@dataclass
class TRPOConfig(OnPolicyConfig):
    """The paper's TRPO table; ``num_envs=5`` makes a batch five whole 1000-step episodes."""

    name: str = "trpo"
    batch_size: int = 5000
    num_envs: int = 5
    value_lr: float = 1e-3
    value_epochs: int = 80  # full-batch Adam steps per batch
    max_kl: float = 0.01  # trust region delta
    cg_iters: int = 10
    cg_damping: float = 0.1
    backtrack_coef: float = 0.8
    backtrack_iters: int = 10

    def __post_init__(self):
        super().__post_init__()
        positive("algo.value_lr", self.value_lr)
        whole("algo.value_epochs", self.value_epochs)
        positive("algo.max_kl", self.max_kl)
        whole("algo.cg_iters", self.cg_iters)
        non_negative("algo.cg_damping", self.cg_damping)
        check(0 < self.backtrack_coef < 1, "algo.backtrack_coef", self.backtrack_coef, "a number in (0, 1)")
        whole("algo.backtrack_iters", self.backtrack_iters)
        loops = {"algo.value_epochs": self.value_epochs, "algo.cg_iters": self.cg_iters}
        loops["algo.backtrack_iters"] = self.backtrack_iters
        bounded_update(
            {**loops, "algo.batch_size": self.batch_size},
            "(algo.value_epochs + algo.cg_iters + algo.backtrack_iters) x algo.batch_size",
            sum(loops.values()) * self.batch_size,
        )


class TRPOSpec(OnPolicy):
    name = "trpo"
    Config = TRPOConfig


# -- registration: what each algorithm changes in the rest of the run, and its rate ------------

# TD3's initialisation; a CGP env step costs ~0.1 s, so a checkpoint every 5000
register(
    Algorithm(
        CGPSpec,
        train_steps_per_s=4.0,
        overrides={"init": "orthogonal"},
        settings={**TRAIN_LOG, "checkpoint": {"every": 5000}},
        agent_at="ablate_rl.algos.cgp:CGP",
    )
)
register(
    Algorithm(
        PPOSpec,
        train_steps_per_s=1200.0,
        overrides={"adaptive": ["lrs", "an", "kl_cutoff"]},
        agent_at="ablate_rl.algos.ppo:PPO",
    )
)
# the paper's best scheme (its SAC code used it too); a checkpoint every ~3 min of training
register(
    Algorithm(
        SACSpec,
        train_steps_per_s=40.0,
        overrides={"init": "orthogonal"},
        settings={**TRAIN_LOG, "checkpoint": {"every": 20_000}},
        agent_at="ablate_rl.algos.sac:SAC",
    )
)
# the table's initialisation; a checkpoint every ~3 min of training (SIGUSR2 also takes one)
register(
    Algorithm(
        TD3Spec,
        train_steps_per_s=60.0,
        overrides={"init": "orthogonal"},
        settings={**TRAIN_LOG, "checkpoint": {"every": 20_000}},
        agent_at="ablate_rl.algos.td3:TD3",
    )
)
# every baseline the paper cites normalises advantages
register(
    Algorithm(TRPOSpec, train_steps_per_s=1200.0, overrides={"adaptive": ["an"]}, agent_at="ablate_rl.algos.trpo:TRPO")
)
