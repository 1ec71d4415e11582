"""Weight initialisation schemes (``init=<scheme>``), applied to any network through ``initialize``.

Each scheme fixes a weight distribution per layer from its fan-in/fan-out and a gain:

============  =====================================  ======================
scheme        weights                                 biases
============  =====================================  ======================
default       U(-1/sqrt(fan_in), 1/sqrt(fan_in))      PyTorch default (same)
naive         U(-1/sqrt(fan_in), 1/sqrt(fan_in))      0
xavier        U(+-g sqrt(6/(fan_in+fan_out)))         0
kaiming       N(0, g^2/fan_in)                        0
lecun         N(0, 1/fan_in) (times head scale)       0
orthogonal    g * orthogonal matrix                   0
============  =====================================  ======================

Hidden layers use the gain of the network's activation (``nn.init.calculate_gain``:
sqrt(2) for ReLU, 5/3 for tanh); LeCun's and the two uniform schemes are gain-free. Output
layers are linear (gain 1) times an explicit per-role scale: ``policy_head_scale``
for policy means/actions and ``value_head_scale`` for value and Q heads. Both default
to 1 (the scheme itself decides the initial action spread, which is what the paper
studies); OpenAI Baselines' orthogonal init corresponds to ``policy_head_scale=0.01``.
``naive`` is the paper's "LeCun" (the authors' code names it so; docs/techniques.md).
Only networks' linear layers are set: SAC's log-std head is not one of them.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from ablate_rl.nets import MLP, EnsembleLinear
from ablate_rl.techniques.configs import SCHEMES, InitScheme  # noqa: F401  (re-exported)

ROLES = ("policy", "value")


def _weights(layer: nn.Linear | EnsembleLinear) -> list[torch.Tensor]:
    return layer.member_weights() if isinstance(layer, EnsembleLinear) else [layer.weight]


@torch.no_grad()
def init_weight(w: torch.Tensor, scheme: str, gain: float) -> None:
    """Fill an ``(out, in)`` weight (a view is fine) in place."""
    fan_out, fan_in = w.shape
    if scheme in ("default", "naive"):
        bound = 1.0 / math.sqrt(fan_in)
        w.uniform_(-bound, bound)
        if gain != 1.0:
            w.mul_(gain)
    elif scheme == "xavier":
        bound = gain * math.sqrt(6.0 / (fan_in + fan_out))
        w.uniform_(-bound, bound)
    elif scheme in ("kaiming", "lecun"):
        w.normal_(0.0, gain / math.sqrt(fan_in))
    elif scheme == "orthogonal":
        # nn.init.orthogonal_ needs a real tensor, not a transposed view of an ensemble slice
        q = torch.empty(fan_out, fan_in)
        nn.init.orthogonal_(q, gain=gain)
        w.copy_(q)
    else:
        raise ValueError(f"init.name={scheme!r} is not allowed: one of {', '.join(SCHEMES)}")


@torch.no_grad()
def _init_layer(layer: nn.Linear | EnsembleLinear, scheme: str, gain: float) -> None:
    for w in _weights(layer):
        init_weight(w, scheme, gain)
    if scheme != "default":
        layer.bias.zero_()


def hidden_gain(scheme: str, activation: str) -> float:
    if scheme in ("default", "naive", "lecun"):
        return 1.0
    return nn.init.calculate_gain(activation)  # type: ignore[arg-type]  # torch wants a Literal; checks.check_network allows tanh, relu


def initialize(net: MLP, scheme: InitScheme, role: str) -> MLP:
    """Initialise ``net`` in place with ``scheme``; ``role`` picks the head scale."""
    if role not in ROLES:
        raise ValueError(f"role={role!r} is not allowed: one of {', '.join(ROLES)}")
    for layer in net.hidden_layers():
        _init_layer(layer, scheme.name, hidden_gain(scheme.name, net.activation))
    head_scale = scheme.policy_head_scale if role == "policy" else scheme.value_head_scale
    for layer in net.head_layers():
        _init_layer(layer, scheme.name, head_scale)
    return net


class Initializer:
    """An ``init=<scheme>`` technique: the ``initialize`` hook (``techniques.registry``)."""

    def __init__(self, scheme: InitScheme):
        self.scheme = scheme

    def initialize(self, net: MLP, role: str) -> MLP:
        return initialize(net, self.scheme, role)
