"""PPO's value-function clipping (OpenAI baselines' ppo2; Engstrom et al. 2020): the value
loss is the larger of the squared errors of the new prediction and of the prediction clipped
to within ``clip`` of the value the batch was collected with,
``max((V - R)^2, (V_old + clamp(V - V_old, -clip, clip) - R)^2)``, averaged over the minibatch.
"""

from __future__ import annotations

import torch

from ablate_rl.techniques.configs import ValueClipConfig  # noqa: F401  (re-exported)


class ValueClip:
    def __init__(self, clip: float = 0.2):
        self.clip = clip

    def value_loss(self, pred: torch.Tensor, old_pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        clipped = old_pred + (pred - old_pred).clamp(-self.clip, self.clip)
        return torch.max((pred - target).pow(2), (clipped - target).pow(2)).mean()
