"""TD3 without delayed policy updates (Fujimoto et al. 2018's ablation "TD3 - DP"): the actor and
the targets move on every critic step (``policy_delay`` 1); everything else is ablate_rl's TD3."""

from __future__ import annotations

from dataclasses import dataclass

from ablate_rl.algos.offpolicy import TRAIN_LOG
from ablate_rl.algos.registry import Algorithm, register
from ablate_rl.algos.td3 import TD3, TD3Config


@dataclass
class TD3NoDelayConfig(TD3Config):
    name: str = "td3_no_delay"
    policy_delay: int = 1


class TD3NoDelay(TD3):
    name = "td3_no_delay"
    Config = TD3NoDelayConfig


register(
    Algorithm(
        TD3NoDelay,
        train_steps_per_s=50.0,  # TD3's rate, less the extra actor steps
        overrides={"init": "orthogonal"},
        settings={**TRAIN_LOG, "checkpoint": {"every": 20_000}},
    )
)
