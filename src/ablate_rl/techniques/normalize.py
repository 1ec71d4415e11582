"""Input normalisation with Welford's running mean and variance (paper §3.2).

The paper writes the variance recurrence on sigma^2 directly; as printed it does not
yield the variance. We keep Welford's sum of squared deviations ``M2``
(``M2_n = M2_{n-1} + (s_n - mu_{n-1})(s_n - mu_n)``, ``var = M2 / n``) and update it a
batch at a time with Chan et al.'s exact merge, which equals the per-sample recurrence.

The normaliser (``normalization=obs``) is the last stage of the ``observations`` pipeline
(``techniques.registry``) and agent state: the agent's module ``normalizer``, with buffers saved
in checkpoints, updated only from training transitions, never during evaluation.
``normalization=none`` builds nothing: the observations reach the networks as the stages before
pass them on.
"""

from __future__ import annotations

import torch
from torch import nn


class ObsNormalizer(nn.Module):
    """``clip((x - mean) / sqrt(var + eps), -clip, clip)`` with running statistics."""

    # buffers (register_buffer), declared for the type checker
    count: torch.Tensor
    mean: torch.Tensor
    m2: torch.Tensor
    _scale: torch.Tensor
    _shift: torch.Tensor

    def __init__(self, dim: int | None = None, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.clip, self.eps = float(clip), float(eps)
        if dim is not None:
            self.size(dim)

    def size(self, dim: int) -> None:
        """The statistics of ``dim``-dimensional observations, none seen yet."""
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("m2", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("_scale", torch.ones(dim))  # float32 caches for the hot path
        self.register_buffer("_shift", torch.zeros(dim))

    @property
    def var(self) -> torch.Tensor:
        return self.m2 / self.count.clamp(min=1.0)

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge a batch ``(n, dim)`` into the running statistics."""
        x = x.reshape(-1, self.mean.shape[0]).to(torch.float64)
        n = x.shape[0]
        if n == 0:
            return
        batch_mean = x.mean(0)
        batch_m2 = ((x - batch_mean) ** 2).sum(0)
        total = self.count + n
        delta = batch_mean - self.mean
        self.mean += delta * (n / total)
        self.m2 += batch_m2 + delta.pow(2) * (self.count * n / total)
        self.count.copy_(total)
        self._shift.copy_(self.mean)
        self._scale.copy_(torch.rsqrt(self.var + self.eps))

    @torch.no_grad()
    def merge(self, other: ObsNormalizer) -> None:
        """Combine another stream's statistics into this one (exact)."""
        if other.count == 0:
            return
        total = self.count + other.count
        delta = other.mean - self.mean
        self.mean += delta * (other.count / total)
        self.m2 += other.m2 + delta.pow(2) * (self.count * other.count / total)
        self.count.copy_(total)
        self._shift.copy_(self.mean)
        self._scale.copy_(torch.rsqrt(self.var + self.eps))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self._shift) * self._scale).clamp_(-self.clip, self.clip)

    def observations(self, x: torch.Tensor) -> torch.Tensor:
        """The ``observations`` hook: normalised with the current statistics (no update)."""
        return self(x)
