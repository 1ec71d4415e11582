"""Observation clipping: every observation is clipped to ``[-clip, clip]`` in the env's units,
before normalisation, ``x <- min(max(x, -clip), clip)`` elementwise.

An ``observations`` technique (``techniques.registry``), so it applies wherever the networks see
an observation: acting in training and evaluation, and the batches of every update. SB3's and
baselines' ``VecNormalize`` clip only after normalising (``clip_obs``, here ``normalization.clip``);
this clip comes first, in the env's units, so it bounds what a normaliser's running statistics
learn from (one outlying observation cannot inflate the variance) and it works with
``normalization=none`` too. It keeps no state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ablate_rl.config.checks import positive
from ablate_rl.techniques.registry import Technique, register

if TYPE_CHECKING:  # a tensor's own method clips it: composing a config imports no torch
    import torch


@dataclass
class ObsClipConfig:
    clip: float = 10.0  # |observation| <= clip, in the env's units

    def __post_init__(self):
        positive("adaptive.obs_clip.clip", self.clip)


class ObsClip:
    def __init__(self, clip: float = 10.0):
        self.clip = clip

    def size(self, obs_dim: int) -> None:
        """Any size: the same bound for every dimension."""

    def observations(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` clipped elementwise to ``[-clip, clip]``."""
        return x.clamp(-self.clip, self.clip)

    def update(self, x: torch.Tensor) -> None:
        """No statistics to learn."""


register(Technique("obs_clip", ObsClipConfig, frozenset({"observations"}), lambda c: ObsClip(c.clip)))
