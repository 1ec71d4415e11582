"""The techniques' configs and their registration, torch-free: composing or checking a config
imports this module alone; each technique's object (its module, torch) loads when a run builds it.

Each config dataclass is the one source of its technique's defaults.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from ablate_rl.checks import check, non_negative, one_of, positive, unit_interval, whole
from ablate_rl.techniques.registry import Technique, lazy, register

ADAPTIVE = "ablate_rl.techniques.adaptive"

#: The adaptive techniques, in the order the paper introduces them.
NAMES = ("lrs", "an", "grad_clip", "kl_stop", "kl_cutoff")

# -- init (a config group of its own: ``init=<scheme>``) ---------------------------------------

SCHEMES = ("default", "naive", "xavier", "kaiming", "lecun", "orthogonal")


@dataclass(frozen=True)
class InitScheme:
    name: str = "default"
    policy_head_scale: float = 1.0
    value_head_scale: float = 1.0

    def __post_init__(self):
        if self.name not in SCHEMES:
            raise ValueError(f"init.name={self.name!r}; allowed: {', '.join(SCHEMES)}")
        for key in ("policy_head_scale", "value_head_scale"):
            if not getattr(self, key) > 0:
                raise ValueError(f"init.{key}={getattr(self, key)}; allowed: a number > 0")


# -- adaptive (techniques.adaptive) ------------------------------------------------------------


@dataclass
class LRSConfig:
    final_fraction: float = 0.0

    def __post_init__(self):
        check(0 <= self.final_fraction <= 1, "adaptive.lrs.final_fraction", self.final_fraction, "a number in [0, 1]")


@dataclass
class ANConfig:
    eps: float = 1e-8

    def __post_init__(self):
        positive("adaptive.an.eps", self.eps)


@dataclass
class GradClipConfig:
    max_norm: float = 0.5

    def __post_init__(self):
        positive("adaptive.grad_clip.max_norm", self.max_norm)


@dataclass
class KLStopConfig:
    threshold: float = 0.01
    scope: str = "batch"  # where the KL is estimated: the whole batch, or the current minibatch
    check_every: int = 1  # scope=batch: check before every N-th policy minibatch step
    margin: float = 1.0  # stop once KL > margin * threshold (Spinning Up uses 1.5)

    def __post_init__(self):
        positive("adaptive.kl_stop.threshold", self.threshold)
        one_of("adaptive.kl_stop.scope", self.scope, ("batch", "minibatch"))
        whole("adaptive.kl_stop.check_every", self.check_every)
        check(
            self.scope == "batch" or self.check_every == 1,
            "adaptive.kl_stop.check_every",
            self.check_every,
            "1 with adaptive.kl_stop.scope=minibatch (it checks every minibatch)",
        )
        positive("adaptive.kl_stop.margin", self.margin)


@dataclass
class KLCutoffConfig:
    threshold: float = 0.01
    coef: float = 100.0

    def __post_init__(self):
        positive("adaptive.kl_cutoff.threshold", self.threshold)
        non_negative("adaptive.kl_cutoff.coef", self.coef)


ADAPTIVE_SCHEMAS = {
    "lrs": LRSConfig,
    "an": ANConfig,
    "grad_clip": GradClipConfig,
    "kl_stop": KLStopConfig,
    "kl_cutoff": KLCutoffConfig,
}

# -- the other techniques ----------------------------------------------------------------------


@dataclass
class CriticLayerNormConfig:
    eps: float = 1e-5  # torch.nn.LayerNorm's

    def __post_init__(self):
        positive("adaptive.critic_layer_norm.eps", self.eps)


@dataclass
class RewardScaleConfig:
    gamma: float | None = None  # the return's discount; None: the algorithm's algo.gamma
    eps: float = 1e-8  # added to the variance (SB3's epsilon)
    clip: float = 10.0  # |scaled reward| <= clip (SB3's clip_reward)
    prior_var: float = 1.0  # the variance the moments start from (SB3's RunningMeanStd: 1)
    prior_count: float = 1e-4  # its weight in steps (SB3's RunningMeanStd epsilon); 0: no prior

    def __post_init__(self):
        if self.gamma is not None:
            unit_interval("adaptive.reward_scale.gamma", self.gamma)
        positive("adaptive.reward_scale.eps", self.eps)
        positive("adaptive.reward_scale.clip", self.clip)
        non_negative("adaptive.reward_scale.prior_var", self.prior_var)
        non_negative("adaptive.reward_scale.prior_count", self.prior_count)


@dataclass
class ValueClipConfig:
    clip: float = 0.2  # baselines uses the policy's clip range

    def __post_init__(self):
        positive("adaptive.value_clip.clip", self.clip)


# -- registration: the paper's adaptive techniques in its order, then the others by name ----------

register(
    Technique(
        "lrs",
        LRSConfig,
        frozenset({"learning_rate"}),
        lambda c: partial(lazy(f"{ADAPTIVE}:LinearLR"), final_fraction=c.final_fraction),
        lambda: lazy(f"{ADAPTIVE}:ConstantLR"),
    )
)
register(
    Technique(
        "an",
        ANConfig,
        frozenset({"advantages"}),
        lambda c: lazy(f"{ADAPTIVE}:AdvantageNorm")(c.eps),
        lambda: lazy(f"{ADAPTIVE}:NoAdvantageNorm")(),
    )
)
register(
    Technique(
        "grad_clip",
        GradClipConfig,
        frozenset({"gradients"}),
        lambda c: lazy(f"{ADAPTIVE}:GradClip")(c.max_norm),
        lambda: lazy(f"{ADAPTIVE}:NoGradClip")(),
    )
)
register(
    Technique(
        "kl_stop",
        KLStopConfig,
        frozenset({"policy_kl_stop"}),
        lambda c: lazy(f"{ADAPTIVE}:KLStop")(c.threshold, c.scope, c.check_every, c.margin),
        lambda: lazy(f"{ADAPTIVE}:NoKLStop")(),
    )
)
register(
    Technique(
        "kl_cutoff",
        KLCutoffConfig,
        frozenset({"policy_kl_penalty"}),
        lambda c: lazy(f"{ADAPTIVE}:KLCutoff")(c.threshold, c.coef),
        lambda: lazy(f"{ADAPTIVE}:NoKLCutoff")(),
    )
)
register(
    Technique(
        "critic_layer_norm",
        CriticLayerNormConfig,
        frozenset({"critic_net"}),
        lambda c: lazy("ablate_rl.techniques.critic_layer_norm:CriticLayerNorm")(c.eps),
    )
)
register(
    Technique(
        "reward_scale",
        RewardScaleConfig,
        frozenset({"rewards"}),
        lambda c: lazy("ablate_rl.techniques.reward_scale:RewardScale")(
            c.gamma, c.eps, c.clip, c.prior_var, c.prior_count
        ),
    )
)
register(
    Technique(
        "value_clip",
        ValueClipConfig,
        frozenset({"value_loss"}),
        lambda c: lazy("ablate_rl.techniques.value_clip:ValueClip")(c.clip),
    )
)
