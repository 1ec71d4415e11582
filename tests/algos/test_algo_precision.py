"""``algo.precision``: bfloat16 hidden layers for TD3, SAC and CGP, float32 everywhere else."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_algo_offpolicy import OFF_POLICY, feed, make

from ablate_rl.algos import precision
from ablate_rl.build import build
from ablate_rl.config.checks import ConfigError
from ablate_rl.config.contract import config_hash
from ablate_rl.launch.study import compose_run
from ablate_rl.nets import MLP, TanhGaussianActor, TwinQ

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
    with torch.no_grad():  # a learned log-std head (it starts at zero weights)
        torch.nn.init.normal_(actor.log_std_head.weight, std=0.1)
    low_log_std = actor(obs)[1]
    actor.compute_dtype = None
    exact_log_std = actor(obs)[1]
    assert low_log_std.dtype == torch.float32 and 0 < _rel_err(low_log_std, exact_log_std) < 8 * BF16_EPS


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


#: the networks whose hidden layers algo.precision sets, per algorithm (CGP's target critic is used
#: only by its searches, which follow algo.cem_precision)
NETWORKS = {"td3": ("critic", "critic_target", "actor", "actor_target"), "sac": ("critic", "critic_target", "actor")}
NETWORKS["cgp"] = ("critic", "policy")


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_every_network_of_a_bfloat16_agent_computes_in_bfloat16(algo, native):
    """Switching any one network back to float32 changes the update: each one really is bfloat16."""

    def one_round(float32_net=None):
        agent = make(algo, precision="bfloat16")
        if float32_net:
            getattr(agent, float32_net).compute_dtype = None
        feed(agent, 10, np.random.default_rng(0))
        out = agent.update(10)
        return [out[k] for k in agent.METRICS if np.isfinite(out[k])], agent

    reference, agent = one_round()
    assert set(NETWORKS[algo]) <= {name for name, m in vars(agent)["_modules"].items() if isinstance(m, MLP)}
    for name in NETWORKS[algo]:
        assert one_round(name)[0] != reference, f"{name} did not compute in bfloat16"


def test_cgp_searches_follow_cem_precision_not_precision(native):
    agent = make("cgp", precision="bfloat16", cem_precision="float32")
    obs, act = torch.randn(20, 3), torch.rand(20, 2) * 2 - 1
    exact = agent.critic_target.evaluator(None, None)(obs, act).min(0).values
    assert torch.equal(agent.target_q()(obs, act), exact)  # the TD target's search: float32


def test_cgp_records_its_search_precision_beside_the_networks(native):
    agent = make("cgp", precision="bfloat16", cem_precision="float32")
    assert agent.precision() == {"networks": "bfloat16", "search": "float32"}


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_precision_float32_keeps_the_identity_of_runs_made_before_the_key_existed(algo):
    base = [f"algo={algo}", "env=cheetah_run", "seed=3"]
    assert config_hash(compose_run([*base, "algo.precision=float32"])) == config_hash(compose_run(base))
    assert config_hash(compose_run([*base, "algo.precision=bfloat16"])) != config_hash(compose_run(base))
    if algo == "td3":
        assert config_hash(compose_run(base)) == "d439769c6bfc97f8"  # tests/test_config.py's pin


@pytest.mark.slow
def test_a_local_launch_with_bfloat16_runs_to_train_fails_before_any_run_without_native_support(
    monkeypatch, tmp_path, capsys
):
    from ablate_rl.__main__ import main
    from ablate_rl.launch.study import plan

    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    study = ["sweep=precision_td3_sac", "budget=reduced", f"run_root={tmp_path}", "hydra/launcher=local"]
    (finished,) = [j for j in plan(study, multirun=True).jobs if j.dir.name.startswith("algo.precision=bfloat16")][:1]
    finished.dir.mkdir(parents=True)
    # a folder with a record is not trained again (this one, a bare status.json, is reported damaged)
    (finished.dir / "status.json").write_text('{"state": "completed"}')
    with pytest.raises(SystemExit) as e:
        main([*study, "-m"])
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert e.value.code == 2 and errors[0].startswith(
        "error: 19 of the 39 runs to train ask for bfloat16, which this CPU"
    )
    assert not list(tmp_path.glob("*/*/.hydra"))  # nothing was launched
    main([*study, "-m", "--dry-run"])  # a dry run says so, and still shows the plan and its cost
    out, err = capsys.readouterr()
    assert "launched here, this would fail before any run starts" in err and "cost: 39 runs to train" in out
    main([*study, "-m", "--dry-run", "algo.precision=float32"])
    assert "bfloat16" not in capsys.readouterr().err


def test_check_launch_warns_for_slurm_nodes_and_for_float32_rates(monkeypatch):
    from ablate_rl.launch.study import plan

    runs = [j.run for j in plan(["sweep=precision_td3_sac", "budget=reduced"], multirun=True).jobs]
    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    (warning,) = precision.check_launch(runs, "slurm")  # the nodes may have it
    assert warning.startswith("20 of the 40 runs to train ask for bfloat16: the nodes they land on need AVX512-BF16")
    assert precision.check_launch([r for r in runs if r.algo.precision == "float32"], "local") == []
    monkeypatch.setattr(precision, "native_bfloat16", lambda: True)
    (warning,) = precision.check_launch(runs, "local")
    assert "costs them at float32 rates" in warning


@pytest.mark.slow
def test_a_bfloat16_run_records_its_precision_and_is_refused_for_evaluation_without_native_support(
    native, monkeypatch, tmp_path
):
    import json

    from omegaconf import OmegaConf

    from ablate_rl.loop import Run
    from ablate_rl.tools import evaluate
    from helpers import composed

    overrides = ["algo=td3", "env=cartpole_swingup", "steps=300", "eval.every=300", "eval.episodes=1"]
    small = ["algo.hidden=[32,32]", "algo.learning_starts=100", "progress=false", "algo.precision=bfloat16"]
    assert Run(compose_run([*overrides, *small]), tmp_path / "r").execute() == "completed"
    (tmp_path / "r" / ".hydra").mkdir()  # what Hydra writes beside a run
    OmegaConf.save(composed([*overrides, *small]), tmp_path / "r" / ".hydra" / "config.yaml")
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["precision"] == {"networks": "bfloat16"}
    assert evaluate.load_policy(tmp_path / "r").agent.actor.compute_dtype is torch.bfloat16
    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    with pytest.raises(evaluate.EvaluateError, match=r"r: algo.precision=bfloat16 needs a CPU with native bfloat16"):
        evaluate.load_policy(tmp_path / "r")


def test_the_layer_normalised_critic_computes_in_bfloat16_too(native):
    from ablate_rl.techniques.critic_layer_norm import LayerNormTwinQ

    overrides = ["algo=td3", "env=cartpole_swingup", "adaptive=[critic_layer_norm]", "algo.hidden=[32,32]"]
    agent = build(compose_run([*overrides, "algo.precision=bfloat16"])).agent
    assert isinstance(agent.critic, LayerNormTwinQ) and agent.critic.compute_dtype is torch.bfloat16
    obs, act = torch.randn(16, agent.obs_dim), torch.rand(16, agent.act_dim) * 2 - 1
    low = agent.critic(obs, act)
    agent.critic.compute_dtype = None
    assert low.dtype == torch.float32 and 0 < _rel_err(low, agent.critic(obs, act)) < 8 * BF16_EPS


@pytest.mark.parametrize("algo", OFF_POLICY)
def test_a_bfloat16_agent_resumes_from_its_checkpoint_bit_for_bit(algo, native):
    import copy

    first, resumed = make(algo, precision="bfloat16"), make(algo, precision="bfloat16", seed=1)
    feed(first, 10, np.random.default_rng(0))
    first.update(10)
    resumed.load_checkpoint_state(copy.deepcopy(first.checkpoint_state()))
    outs = []
    for agent in (first, resumed):
        feed(agent, 5, np.random.default_rng(1))
        outs.append(agent.update(15))
    assert outs[0] == pytest.approx(outs[1], rel=0, abs=0, nan_ok=True)
