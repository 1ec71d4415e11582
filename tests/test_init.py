"""Every initialisation scheme against its formula, on every role."""

import math

import numpy as np
import pytest
import torch
from torch import nn

from ablate_rl.nets import MLP
from ablate_rl.techniques.init import InitScheme, initialize

WIDE = [512, 384]  # wide layers: empirical moments are close to their formulas


def expected_std(scheme: str, fan_in: int, fan_out: int, gain: float) -> float:
    if scheme in ("default", "naive"):
        return (1 / math.sqrt(fan_in)) / math.sqrt(3)  # U(-b, b) has std b / sqrt(3), gain-free
    if scheme == "xavier":
        return gain * math.sqrt(2.0 / (fan_in + fan_out))
    if scheme in ("kaiming", "lecun", "orthogonal_rowsum"):
        return gain / math.sqrt(fan_in)
    raise AssertionError(scheme)


@pytest.mark.parametrize("activation", ["relu", "tanh"])
@pytest.mark.parametrize("scheme", ["default", "naive", "xavier", "kaiming", "lecun"])
@pytest.mark.parametrize("members", [1, 2])
def test_weight_std_matches_the_scheme(scheme, activation, members):
    torch.manual_seed(0)
    net = MLP(300, WIDE, 200, activation, members=members)
    initialize(net, InitScheme(scheme, policy_head_scale=0.5, value_head_scale=2.0), role="value")
    act_gain = {"relu": math.sqrt(2), "tanh": 5 / 3}[activation]
    for layer in net.linear_layers():
        head = layer in net.head_layers()
        gain = 2.0 if head else (1.0 if scheme == "lecun" else act_gain)
        weights = layer.member_weights() if members > 1 else [layer.weight]
        for w in weights:
            fan_out, fan_in = w.shape
            std = expected_std(scheme, fan_in, fan_out, gain)
            if scheme in ("default", "naive") and head:
                std *= 2.0  # the head scale multiplies the uniform schemes' weights
            w = w.detach()
            assert float(w.std()) == pytest.approx(std, rel=0.03), (scheme, fan_in, fan_out)
            assert abs(float(w.mean())) < 0.05 * std
            if scheme in ("default", "naive"):
                assert float(w.abs().max()) <= (2.0 if head else 1.0) / math.sqrt(fan_in)
        if scheme == "default":
            assert float(layer.bias.detach().abs().max()) <= 1 / math.sqrt(layer.weight.shape[-2 if members > 1 else 1])
        else:
            assert float(layer.bias.detach().abs().max()) == 0.0


@pytest.mark.parametrize("activation", ["relu", "tanh"])
def test_orthogonal_rows_are_orthogonal_with_the_activation_gain(activation):
    torch.manual_seed(0)
    net = MLP(64, [128, 32], 8, activation, members=2)
    initialize(net, InitScheme("orthogonal", policy_head_scale=0.01), role="policy")
    g = nn.init.calculate_gain(activation)
    for layer in net.linear_layers():
        gain = 0.01 if layer in net.head_layers() else g
        for w in layer.member_weights():
            w = w.detach().double()
            gram = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w  # the smaller side is orthonormal
            np.testing.assert_allclose(gram.numpy(), gain**2 * np.eye(gram.shape[0]), atol=1e-6 * max(1, gain**2))
        assert float(layer.bias.detach().abs().max()) == 0.0


def test_ensemble_members_are_independent_draws():
    torch.manual_seed(0)
    net = MLP(10, [16], 1, "relu", members=2)
    initialize(net, InitScheme("orthogonal"), role="value")
    w0, w1 = net.linear_layers()[0].member_weights()
    assert not torch.allclose(w0, w1)


def test_bad_scheme_or_scale_names_the_key():
    with pytest.raises(ValueError, match="init.name='he'"):
        InitScheme("he")
    with pytest.raises(ValueError, match="init.policy_head_scale"):
        InitScheme("xavier", policy_head_scale=0.0)


def test_naive_is_defaults_weights_with_zero_biases():
    """The paper's "LeCun" (the authors' ``naive``): ``default``'s weight draws, biases 0."""
    nets = {}
    for scheme in ("default", "naive"):
        torch.manual_seed(0)
        nets[scheme] = initialize(MLP(6, [32, 16], 2, "relu"), InitScheme(scheme), role="policy")
    for d, n in zip(nets["default"].linear_layers(), nets["naive"].linear_layers()):
        assert torch.equal(d.weight, n.weight)
        assert float(d.bias.detach().abs().min()) > 0 and float(n.bias.detach().abs().max()) == 0.0
