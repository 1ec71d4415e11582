"""SAC's tanh-Gaussian: log-prob against torch.distributions, stability, eval action, and an
initial std that no initialisation scheme touches."""

import math

import pytest
import torch
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import TanhTransform

from ablate_rl.algos.base import Techniques
from ablate_rl.algos.sac import SAC, SACConfig
from ablate_rl.nets import TanhGaussianActor, tanh_gaussian_log_prob, tanh_log_det_jacobian
from ablate_rl.run.config import ConfigError
from ablate_rl.techniques.configs import NormalizationConfig
from ablate_rl.techniques.init import SCHEMES, InitScheme, initialize


def test_log_prob_matches_transformed_distribution():
    g = torch.Generator().manual_seed(0)
    mean = torch.randn(64, 3, generator=g, dtype=torch.float64)
    log_std = 0.5 * torch.randn(64, 3, generator=g, dtype=torch.float64)
    u = mean + log_std.exp() * torch.randn(64, 3, generator=g, dtype=torch.float64)
    dist = TransformedDistribution(Normal(mean, log_std.exp()), [TanhTransform()])
    expected = dist.log_prob(torch.tanh(u)).sum(-1)
    torch.testing.assert_close(tanh_gaussian_log_prob(mean, log_std, u), expected)


def test_log_det_jacobian_is_stable_where_tanh_saturates():
    u = torch.tensor([-30.0, -8.0, 0.0, 8.0, 30.0])
    ld = tanh_log_det_jacobian(u)
    assert torch.isfinite(ld).all()
    # log(1 - tanh(u)^2) = log(4) - 2|u| - 2 log(1 + exp(-2|u|))
    expected = math.log(4.0) - 2 * u.abs() - 2 * torch.log1p(torch.exp(-2 * u.abs()))
    torch.testing.assert_close(ld, expected)
    assert not torch.isfinite(torch.log(1 - torch.tanh(u[[0, 4]]) ** 2)).any()  # the naive form fails


def test_actor_sample_is_reparameterised_and_bounded():
    torch.manual_seed(0)
    actor = TanhGaussianActor(4, 2, [16, 16])
    obs = torch.randn(32, 4)
    a, logp = actor.sample(obs, torch.randn(32, 2))
    assert a.shape == (32, 2) and logp.shape == (32,)
    assert a.abs().max() < 1.0
    a.sum().backward()
    assert all(p.grad is not None for p in actor.parameters())


def make_sac(scheme: str, seed: int = 0, **cfg) -> SAC:
    torch.manual_seed(seed)
    techniques = Techniques.of(InitScheme(scheme), NormalizationConfig("obs"))
    return SAC(5, 3, SACConfig(hidden=[64, 48], **cfg), techniques, total_steps=1000, num_envs=1, seed=seed)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("init_std", [1.0, 0.3])
def test_initial_std_is_init_std_in_every_state_under_every_scheme(scheme, init_std):
    actor = make_sac(scheme, init_std=init_std).actor
    obs = 3.0 * torch.randn(256, 5)
    with torch.no_grad():
        mean, log_std = actor(obs)
    assert torch.equal(log_std, torch.full_like(log_std, math.log(init_std)))
    assert float(mean.std()) > 1e-3  # the scheme does set a state-dependent mean


def test_init_schemes_set_the_mean_head_and_never_the_log_std_head():
    torch.manual_seed(0)
    actor = TanhGaussianActor(5, 2, [32, 32])
    head = {k: v.clone() for k, v in actor.log_std_head.state_dict().items()}
    before = [layer.weight.clone() for layer in actor.linear_layers()]
    initialize(actor, InitScheme("kaiming"), "policy")
    assert all(torch.equal(v, actor.log_std_head.state_dict()[k]) for k, v in head.items())
    assert all(not torch.equal(b, layer.weight) for b, layer in zip(before, actor.linear_layers()))
    assert actor.head_layers()[0].out_features == 2  # the mean head alone: xavier's fan_out is |A|


def test_the_log_std_head_learns_a_state_dependent_std():
    torch.manual_seed(0)
    actor = TanhGaussianActor(4, 2, [16, 16])
    obs = torch.randn(32, 4)
    actor(obs)[1].sum().backward()
    assert actor.log_std_head.weight.grad.abs().sum() > 0  # zero weights still get a gradient
    with torch.no_grad():
        actor.log_std_head.weight.add_(0.1)
    assert float(actor(obs)[1].detach().std()) > 0


def test_forward_equals_the_two_heads_on_the_modules_trunk():
    torch.manual_seed(0)
    actor = TanhGaussianActor(4, 2, [16, 8])
    with torch.no_grad():
        actor.log_std_head.weight.normal_(0, 5.0)  # some log-stds beyond the clamp
    obs = torch.randn(64, 4)
    features = actor.net[:-1](obs)
    mean, log_std = actor(obs)
    torch.testing.assert_close(mean, actor.net(obs))
    torch.testing.assert_close(log_std, actor.log_std_head(features).clamp(-20.0, 2.0))
    assert float(log_std.detach().max()) == 2.0


def test_init_std_outside_the_log_std_clamp_names_the_key():
    with pytest.raises(ConfigError, match="algo.init_std=10.0"):
        SACConfig(init_std=10.0)
    with pytest.raises(ConfigError, match="algo.init_std=0.0"):
        SACConfig(init_std=0.0)
