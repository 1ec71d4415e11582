"""The off-policy heads: TwinQ's fast forward equals the plain ensemble, members are independent."""

import torch

from ablate_rl.nets import DeterministicActor, TwinQ


def test_twin_q_forward_and_gradients_match_the_plain_ensemble():
    torch.manual_seed(0)
    q = TwinQ(5, 2, [16, 8])
    obs, act = torch.randn(7, 5), torch.randn(7, 2)
    ref = q.net(torch.cat([obs, act], -1)).squeeze(-1)  # nn.Sequential with out-of-place ReLU
    out = q(obs, act)
    assert out.shape == (2, 7)
    torch.testing.assert_close(out, ref)
    torch.testing.assert_close(q.q1(obs, act), ref[0])
    params = list(q.parameters())
    for fast, plain in zip(
        torch.autograd.grad(out.pow(2).sum(), params), torch.autograd.grad(ref.pow(2).sum(), params)
    ):
        torch.testing.assert_close(fast, plain)


def test_q1_gradient_reaches_only_the_first_member():
    torch.manual_seed(0)
    q = TwinQ(3, 1, [8])
    q.q1(torch.randn(4, 3), torch.randn(4, 1)).sum().backward()
    for layer in q.linear_layers():
        assert layer.weight.grad[0].abs().sum() > 0 and layer.weight.grad[1].abs().sum() == 0


def test_twin_q_low_precision_hidden_layers_stay_close_to_float32():
    """bfloat16 hidden layers (CGP's search): float32 output, within bfloat16's rounding."""
    torch.manual_seed(0)
    q = TwinQ(5, 2, [400, 300]).requires_grad_(False)
    obs, act = torch.randn(256, 5), torch.rand(256, 2) * 2 - 1
    with torch.no_grad():
        q.net[-1].bias.add_(50.0)  # Q values of a trained critic's magnitude
        exact, low = q(obs, act), q.evaluator(dtype=torch.bfloat16)(obs, act)
        low1 = q.evaluator(0, torch.bfloat16)(obs, act)
    assert low.dtype == low1.dtype == torch.float32 and low.shape == exact.shape
    err = (low - exact).abs().max() / exact.std()
    assert 0 < err < 0.05  # really computed at low precision, and close
    torch.testing.assert_close(low1, low[0])
    assert torch.equal(q.evaluator()(obs, act), exact) and torch.allclose(q.evaluator(1)(obs, act), exact[1])


def test_deterministic_actor_is_bounded():
    torch.manual_seed(0)
    actor = DeterministicActor(3, 2, [8, 8])
    with torch.no_grad():
        actor.net[-1].weight.mul_(100.0)
    assert actor(torch.randn(16, 3)).abs().max() <= 1.0


def test_mlp_functional_forward_is_bit_identical_to_its_modules():
    """The fast forward must not change results: same kernels as ``nn.Sequential``."""
    from ablate_rl.nets import MLP

    torch.manual_seed(0)
    for activation in ("tanh", "relu"):
        net = MLP(7, [64, 64], 3, activation)
        for x in (torch.randn(4, 7), torch.randn(5, 4, 7)):
            assert torch.equal(net(x), net.net(x))
            g_fast = torch.autograd.grad(net(x).square().sum(), list(net.parameters()))
            g_ref = torch.autograd.grad(net.net(x).square().sum(), list(net.parameters()))
            assert all(torch.equal(a, b) for a, b in zip(g_fast, g_ref))


def test_mlp_fast_forward_follows_every_way_parameters_change():
    """The cached parameter list must see in-place updates, loads, copies and flat-vector writes."""
    from ablate_rl.algos.offpolicy import frozen_copy
    from ablate_rl.nets import MLP

    torch.manual_seed(0)
    net, other = MLP(3, [8], 2), MLP(3, [8], 2)
    x = torch.randn(5, 3)
    with torch.no_grad():
        next(net.parameters()).add_(1.0)
    assert torch.equal(net(x), net.net(x))
    net.load_state_dict(other.state_dict())
    assert torch.equal(net(x), other(x))
    copy = frozen_copy(net)
    with torch.no_grad():
        next(net.parameters()).add_(1.0)  # the copy must not follow its source
    assert torch.equal(copy(x), copy.net(x)) and not torch.equal(copy(x), net(x))
    torch.nn.utils.vector_to_parameters(torch.zeros(sum(p.numel() for p in net.parameters())), net.parameters())
    assert torch.equal(net(x), torch.zeros(5, 2))
