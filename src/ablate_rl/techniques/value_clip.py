"""PPO's value-function clipping (OpenAI baselines' ppo2; Engstrom et al. 2020): the value
loss is the larger of the squared errors of the new prediction and of the prediction clipped
to within ``clip`` of the value the batch was collected with,
``max((V - R)^2, (V_old + clamp(V - V_old, -clip, clip) - R)^2)``, averaged over the minibatch.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ablate_rl.checks import positive
from ablate_rl.techniques.registry import Technique, register


@dataclass
class ValueClipConfig:
    clip: float = 0.2  # baselines uses the policy's clip range

    def __post_init__(self):
        positive("adaptive.value_clip.clip", self.clip)


class ValueClip:
    def __init__(self, clip: float = 0.2):
        self.clip = clip

    def value_loss(self, pred: torch.Tensor, old_pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        clipped = old_pred + (pred - old_pred).clamp(-self.clip, self.clip)
        return torch.max((pred - target).pow(2), (clipped - target).pow(2)).mean()


register(Technique("value_clip", ValueClipConfig, frozenset({"value_loss"}), lambda c: ValueClip(c.clip)))
