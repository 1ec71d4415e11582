"""``algo.precision``: bfloat16 hidden layers for TD3, SAC and CGP, float32 everywhere else."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_algo_offpolicy import OFF_POLICY, feed, make

from ablate_rl import precision
from ablate_rl.build import build
from ablate_rl.checks import ConfigError
from ablate_rl.loop import config_hash
from ablate_rl.nets import MLP, TanhGaussianActor, TwinQ
from ablate_rl.study import compose_run

BF16_EPS = 2.0**-8  # bfloat16's relative rounding step (8 significant bits)


@pytest.fixture
def native(monkeypatch):
    """Pretend the CPU multiplies bfloat16 natively (this one may not); the arithmetic is the same."""
    monkeypatch.setattr(precision, "native_bfloat16", lambda: True)


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_bfloat16_without_native_support_fails_at_build_in_one_line(algo, monkeypatch):
    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    with pytest.raises(ConfigError, match=r"^algo.precision=bfloat16 needs a CPU with native bfloat16.*use float32$"):
        build(compose_run([f"algo={algo}", "env=cartpole_swingup", "algo.precision=bfloat16"]))


def test_precision_is_one_of_the_two():
    with pytest.raises(ConfigError, match="algo.precision='float16' is not allowed: one of float32, bfloat16"):
        compose_run(["algo=td3", "algo.precision=float16"])


def _rel_err(low: torch.Tensor, exact: torch.Tensor) -> float:
    return float((low - exact).detach().abs().max() / exact.detach().abs().max())


def test_bfloat16_hidden_layers_leave_float32_outputs_within_bfloat16_rounding():
    torch.manual_seed(0)
    mlp = MLP(17, [400, 300], 6, "relu")
    x = torch.randn(256, 17)
    exact = mlp(x)
    mlp.compute_dtype = torch.bfloat16
    low = mlp(x)
    assert low.dtype == torch.float32 and low.shape == exact.shape
    # each of the three layers rounds its inputs and weights once: a few bfloat16 steps in all
    assert 0 < _rel_err(low, exact) < 8 * BF16_EPS
    # the gradients reach the float32 weights, as float32, pointing where float32's do
    params = list(mlp.parameters())
    g_low = torch.autograd.grad(low.pow(2).sum(), params)
    mlp.compute_dtype = None
    g_exact = torch.autograd.grad(mlp(x).pow(2).sum(), params)
    for gl, ge in zip(g_low, g_exact):
        assert gl.dtype == torch.float32
        cos = torch.nn.functional.cosine_similarity(gl.flatten(), ge.flatten(), dim=0)
        assert cos > 0.999


def test_the_critic_and_sac_actor_follow_their_compute_dtype():
    torch.manual_seed(0)
    q, actor = TwinQ(5, 2, [64, 64]), TanhGaussianActor(5, 2, [64, 64])
    obs, act = torch.randn(32, 5), torch.rand(32, 2) * 2 - 1
    exact_q, exact_q1, (exact_mean, exact_log_std) = q(obs, act), q.q1(obs, act), actor(obs)
    q.compute_dtype = actor.compute_dtype = torch.bfloat16
    low_q, (low_mean, low_log_std) = q(obs, act), actor(obs)
    assert low_q.dtype == low_mean.dtype == low_log_std.dtype == torch.float32
    assert 0 < _rel_err(low_q, exact_q) < 8 * BF16_EPS and 0 < _rel_err(low_mean, exact_mean) < 8 * BF16_EPS
    low_q1 = q.q1(obs, act)  # one member's addmm, not the ensemble's baddbmm: the same to bfloat16's rounding
    assert 0 < _rel_err(low_q1, exact_q1) < 8 * BF16_EPS and _rel_err(low_q1, low_q[0]) < 8 * BF16_EPS
    torch.testing.assert_close(low_log_std, exact_log_std)  # its head starts at zero weights


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_bfloat16_agents_train_with_float32_weights_and_optimiser_state(algo, native):
    rng = np.random.default_rng(0)
    agents = {p: make(algo, precision=p) for p in ("float32", "bfloat16")}
    out = {}
    for p, agent in agents.items():
        feed(agent, 10, np.random.default_rng(0))
        out[p] = agent.update(10)
        assert all(np.isfinite(out[p][k]) for k in ("critic_loss", "q_mean", "target_mean", "critic_grad_norm"))
    low = agents["bfloat16"]
    nets = [m for m in low.modules() if isinstance(m, MLP)]
    assert len(nets) >= 3 and all(m.compute_dtype is torch.bfloat16 for m in nets)  # targets too
    assert all(p.dtype == torch.float32 for p in low.parameters())
    for opt in low.optimizers().values():
        for state in opt.state.values():
            assert all(v.dtype == torch.float32 for v in state.values() if torch.is_tensor(v) and v.dim())
    assert low.precision()["networks"] == "bfloat16" and agents["float32"].precision()["networks"] == "float32"
    # one round of the same data at both precisions: different numbers, the same learning step
    assert out["bfloat16"]["critic_loss"] != out["float32"]["critic_loss"]
    assert out["bfloat16"]["critic_loss"] == pytest.approx(out["float32"]["critic_loss"], rel=0.05)
    obs = rng.standard_normal((1, 3)).astype(np.float32)
    assert low.act(obs, explore=False).dtype == np.float32


def test_cgp_records_its_search_precision_beside_the_networks(native):
    agent = make("cgp", precision="bfloat16", cem_precision="float32")
    assert agent.precision() == {"networks": "bfloat16", "search": "float32"}


def test_precision_float32_keeps_the_identity_of_runs_made_before_the_key_existed():
    base = ["algo=td3", "env=cheetah_run", "seed=3"]
    assert config_hash(compose_run([*base, "algo.precision=float32"])) == config_hash(compose_run(base))
    assert config_hash(compose_run(base)) == "d439769c6bfc97f8"  # tests/test_config.py's pin
    assert config_hash(compose_run([*base, "algo.precision=bfloat16"])) != config_hash(compose_run(base))


def test_a_local_launch_with_bfloat16_runs_fails_before_any_run_without_native_support(monkeypatch):
    from ablate_rl.study import plan

    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    study = ["sweep=precision_td3_sac", "budget=reduced"]
    with pytest.raises(ConfigError, match=r"^20 of the 40 runs ask for bfloat16, which this CPU .* lacks"):
        plan([*study, "hydra/launcher=local"], multirun=True)
    assert plan([*study, "hydra/launcher=local", "algo.precision=float32"], multirun=True).warnings == []
    (warning,) = plan([*study, "hydra/launcher=slurm"], multirun=True).warnings  # the nodes may have it
    assert warning.startswith("20 of the 40 runs ask for bfloat16: the nodes they land on need AVX512-BF16 or AMX")
    monkeypatch.setattr(precision, "native_bfloat16", lambda: True)
    (warning,) = plan([*study, "hydra/launcher=local"], multirun=True).warnings
    assert "costs them at float32 rates" in warning
