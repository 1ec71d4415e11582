"""CGP's fused float32 search (``cem_precision=float32_fused``): the same Q, the same search."""

import numpy as np
import pytest
import torch

from ablate_rl.algos.cem import cem
from ablate_rl.algos.offpolicy import twin_min
from ablate_rl.config.checks import ConfigError
from ablate_rl.nets import TwinQ
from ablate_rl.techniques.critic_layer_norm import LayerNormTwinQ


@pytest.mark.parametrize("activation", ["relu", "tanh"])
def test_fused_evaluator_is_the_plain_ensemble_forward(activation):
    torch.manual_seed(0)
    q = TwinQ(5, 2, [64, 32], activation)
    obs, act = torch.randn(300, 5), torch.rand(300, 2) * 2 - 1
    with torch.no_grad():
        ref = q.net(torch.cat([obs, act], -1)).squeeze(-1)  # nn.Sequential: Linear and activation modules
        fused, fused1 = q.fused_evaluator()(obs, act), q.fused_evaluator(1)(obs, act)
    assert fused.shape == (2, 300) and fused1.shape == (300,)
    torch.testing.assert_close(fused, ref, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(fused1, ref[1], rtol=1e-5, atol=1e-6)


def test_fused_evaluator_takes_no_gradient_and_follows_the_weights():
    torch.manual_seed(0)
    q = TwinQ(3, 1, [8])
    obs, act = torch.randn(4, 3), torch.rand(4, 1)
    assert not q.fused_evaluator()(obs, act).requires_grad
    with torch.no_grad():
        q.net[-1].bias.add_(1.0)
    torch.testing.assert_close(q.fused_evaluator()(obs, act), q(obs, act).detach())


def test_fused_evaluator_refuses_a_critic_with_another_forward():
    with pytest.raises(TypeError, match="LayerNormTwinQ"):
        LayerNormTwinQ(TwinQ(3, 1, [8])).fused_evaluator()


def test_fused_search_finds_what_the_plain_search_finds():
    """Same samples, Q equal to float32 rounding: the same argmax on a critic without near-ties."""
    torch.manual_seed(1)
    q = TwinQ(4, 2, [32, 16]).requires_grad_(False)
    s = torch.randn(30, 4)
    with torch.no_grad():
        runs = [
            cem(
                lambda o, a, f=f: twin_min(f(o, a)),
                s,
                2,
                n=16,
                k=3,
                iters=2,
                generator=torch.Generator().manual_seed(2),
                return_values=True,
            )
            for f in (q.evaluator(), q.fused_evaluator())
        ]
    (a, v), (a_fused, v_fused) = runs
    assert torch.equal(a, a_fused)
    torch.testing.assert_close(v_fused, v, rtol=1e-5, atol=1e-6)


def _agent(**kw):
    from ablate_rl.algos.base import Techniques
    from ablate_rl.algos.cgp import CGP
    from ablate_rl.techniques.configs import NormalizationConfig

    torch.manual_seed(0)
    cfg = CGP.Config(
        hidden=[16, 16],
        buffer_size=200,
        batch_size=8,
        learning_starts=10,
        update_every=5,
        gradient_steps=3,
        cem_samples=8,
        cem_elites=2,
        **kw,
    )
    return CGP(3, 2, cfg, Techniques.of(normalization=NormalizationConfig("obs")), total_steps=1000, num_envs=1, seed=0)


def test_cgp_with_the_fused_search_trains():
    agent, rng = _agent(cem_precision="float32_fused"), np.random.default_rng(0)
    assert agent.cem_fused and agent.cem_dtype is None
    for _ in range(10):
        obs = rng.standard_normal((1, 3)).astype(np.float32)
        agent.observe(
            obs,
            agent.act(obs, explore=True),
            rng.standard_normal(1).astype(np.float32),
            obs + 0.1,
            np.zeros(1, bool),
            np.zeros(1, bool),
        )
    out = agent.update(10)
    assert all(np.isfinite(out[k]) for k in agent.METRICS)


def test_the_fused_search_is_refused_with_a_critic_net_technique():
    from ablate_rl.build import build
    from ablate_rl.launch.study import compose_run

    with pytest.raises(ConfigError, match="algo.cem_precision=float32_fused.*use float32"):
        build(
            compose_run(
                ["algo=cgp", "env=cartpole_swingup", "adaptive=[critic_layer_norm]", "algo.cem_precision=float32_fused"]
            )
        )
