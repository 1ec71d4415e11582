"""The package's techniques' configs and their registration, torch-free: composing or checking a
config imports this module alone (and the other technique modules that register themselves, such
as ``obs_clip``); each technique's object (its module, torch) loads when a run builds it.

Each config dataclass is the one source of its technique's defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

from ablate_rl.config.checks import check, non_negative, one_of, positive, unit_interval, whole
from ablate_rl.techniques.registry import OPTIONS, Technique, lazy, register

ADAPTIVE = "ablate_rl.techniques.adaptive"
INIT = "ablate_rl.techniques.init"

#: The adaptive techniques, in the order the paper introduces them.
NAMES = ("lrs", "an", "grad_clip", "kl_stop", "kl_cutoff")

# -- init (a group of its own: ``init=<scheme>``; techniques.init) ------------------------------


@dataclass
class InitScheme:
    """The weight initialisation scheme (``init=<name>``) and the output layers' scales."""

    name: str = "default"
    policy_head_scale: float = 1.0  # the policy's output layer: the scheme's weights times this
    value_head_scale: float = 1.0  # the value or Q output layer: the scheme's weights times this

    def __post_init__(self):
        one_of("init.name", self.name, SCHEMES)
        positive("init.policy_head_scale", self.policy_head_scale)
        positive("init.value_head_scale", self.value_head_scale)


# -- normalization (a group of its own: ``normalization=<name>``; techniques.normalize) ----------


@dataclass
class NormalizationConfig:
    """``obs``: Welford running mean and variance of the observations, updated from training
    transitions only; ``none``: the observations as they are (its fields unused)."""

    name: str = "none"
    clip: float = 10.0  # normalised observations are clipped to [-clip, clip]
    eps: float = 1e-8  # added to the variance before the square root

    def __post_init__(self):
        one_of("normalization", self.name, tuple(OPTIONS["normalization"]))
        positive("normalization.clip", self.clip)
        positive("normalization.eps", self.eps)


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


# -- registration: init's schemes, normalization's options, the paper's adaptive techniques in
# its order, then the others by name ----------------------------------------------------------

INITIALIZES = frozenset({"initialize"})


def build_init(scheme: InitScheme):
    return lazy(f"{INIT}:Initializer")(scheme)


# PyTorch's default: weights and biases ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (the paper's PPO/TRPO tables)
register(Technique("default", InitScheme, INITIALIZES, build_init, group="init"))
# the paper's "LeCun" (the authors' code calls it naive): those weights for every layer, zero biases
register(Technique("naive", InitScheme, INITIALIZES, build_init, group="init"))
# Glorot/Xavier uniform: U(+-g*sqrt(6/(fan_in+fan_out))), g the activation's gain; zero biases
register(Technique("xavier", InitScheme, INITIALIZES, build_init, group="init"))
# He/Kaiming normal: N(0, g^2/fan_in); zero biases
register(Technique("kaiming", InitScheme, INITIALIZES, build_init, group="init"))
# LeCun normal: N(0, 1/fan_in) for every layer; zero biases
register(Technique("lecun", InitScheme, INITIALIZES, build_init, group="init"))
# Orthogonal (Saxe et al.): g * a random orthogonal matrix; zero biases
register(Technique("orthogonal", InitScheme, INITIALIZES, build_init, group="init"))
#: the schemes of ``techniques.init`` (the options registered above)
SCHEMES = tuple(name for name, t in OPTIONS["init"].items() if t.config is InitScheme)

register(Technique("none", NormalizationConfig, frozenset(), lambda c: None, group="normalization"))
register(
    Technique(
        "obs",
        NormalizationConfig,
        frozenset({"observations"}),
        lambda c: lazy("ablate_rl.techniques.normalize:ObsNormalizer")(clip=c.clip, eps=c.eps),
        group="normalization",
    )
)

register(
    Technique(
        "lrs",
        LRSConfig,
        frozenset({"learning_rate"}),
        lambda c: lazy(f"{ADAPTIVE}:LinearLR")(c.final_fraction),
    )
)
register(
    Technique(
        "an",
        ANConfig,
        frozenset({"advantages"}),
        lambda c: lazy(f"{ADAPTIVE}:AdvantageNorm")(c.eps),
    )
)
register(
    Technique(
        "grad_clip",
        GradClipConfig,
        frozenset({"gradients"}),
        lambda c: lazy(f"{ADAPTIVE}:GradClip")(c.max_norm),
    )
)
register(
    Technique(
        "kl_stop",
        KLStopConfig,
        frozenset({"policy_kl_stop"}),
        lambda c: lazy(f"{ADAPTIVE}:KLStop")(c.threshold, c.scope, c.check_every, c.margin),
    )
)
register(
    Technique(
        "kl_cutoff",
        KLCutoffConfig,
        frozenset({"policy_kl_penalty"}),
        lambda c: lazy(f"{ADAPTIVE}:KLCutoff")(c.threshold, c.coef),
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
