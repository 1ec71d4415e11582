"""Layer normalisation in the critics (Ball et al. 2023, RLPD): every hidden layer of each twin
Q network becomes ``act(LayerNorm(W x + b))``, with a learned gain (starting at 1) and bias
(starting at 0) per unit and twin. The linear layers are initialised as without it.
"""

from __future__ import annotations

import torch
from torch import nn

from ablate_rl.nets import TwinQ
from ablate_rl.techniques.configs import CriticLayerNormConfig  # noqa: F401  (re-exported)


class LayerNormTwinQ(TwinQ):
    """``TwinQ`` with a layer norm after each hidden linear layer; shares ``base``'s layers."""

    def __init__(self, base: TwinQ, eps: float = 1e-5):
        nn.Module.__init__(self)
        self.activation, self.members, self.net, self._weights = base.activation, base.members, base.net, base._weights
        self.eps = eps
        widths = [layer.out_features for layer in self.hidden_layers()]
        self.gains = nn.ParameterList(nn.Parameter(torch.ones(self.members, 1, w)) for w in widths)
        self.biases = nn.ParameterList(nn.Parameter(torch.zeros(self.members, 1, w)) for w in widths)

    def _params(self, member: int | None, dtype: torch.dtype | None) -> list:
        out = super()._params(member, dtype)
        norms = []
        for g, b in zip(self.gains, self.biases):
            if member is not None:
                g, b = g[member], b[member]
            if dtype is not None:
                g, b = g.to(dtype), b.to(dtype)
            norms.append((g, b))
        return [(*wb, *gb) for wb, gb in zip(out, norms)] + out[len(norms) :]

    def _run(self, x: torch.Tensor, params: list, dtype: torch.dtype | None) -> torch.Tensor:
        activation = self.INPLACE[self.activation]
        ensemble = params[0][0].dim() == 3
        out_dtype = x.dtype
        if dtype is not None:
            x = x.to(dtype)
        if ensemble:
            x = x.expand(self.members, *x.shape)
        for w, b, g, beta in params[:-1]:
            x = torch.baddbmm(b, x, w) if ensemble else torch.addmm(b, x, w)
            x = activation(torch.nn.functional.layer_norm(x, x.shape[-1:], eps=self.eps) * g + beta)
        w, b = params[-1]
        x = x.to(out_dtype)
        return (torch.baddbmm(b, x, w) if ensemble else torch.addmm(b, x, w)).squeeze(-1)


class CriticLayerNorm:
    def __init__(self, eps: float = 1e-5):
        self.eps = eps

    def critic_net(self, critic: TwinQ) -> TwinQ:
        return LayerNormTwinQ(critic, self.eps)
