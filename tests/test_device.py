"""``device=auto|cpu|cuda``: the values, the identity and the cpu path are tested everywhere; the
CUDA path where torch sees a GPU (``benchmarks/gpu_check.sh`` runs this file there)."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from omegaconf import OmegaConf

from ablate_rl import build as building
from ablate_rl.__main__ import check_devices
from ablate_rl.algos import registry as algos
from ablate_rl.algos.cem import cem
from ablate_rl.build import build, local_device, resolve_device
from ablate_rl.config.contract import config_hash
from ablate_rl.launch.study import plan
from ablate_rl.loop import Run
from ablate_rl.nets import TwinQ
from ablate_rl.run import checkpoint
from ablate_rl.run.config import ConfigError
from ablate_rl.tools import evaluate
from helpers import TINY, cli, compose_run, composed, eval_frame, run_dirs

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

needs_cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="torch sees no CUDA device")
CPU = torch.device("cpu")
#: a short run of each algorithm, every phase in it: acting, updates, evaluations, a checkpoint
SHORT = {
    "ppo": ["algo=ppo", *TINY, "algo.num_envs=2"],
    "trpo": ["algo=trpo", "steps=2000", "eval.every=1000", "eval.episodes=2", "algo.batch_size=1000"],
    "td3": ["algo=td3", "steps=1000", "eval.every=500", "eval.episodes=2", "algo.learning_starts=500"],
    "sac": ["algo=sac", "steps=1000", "eval.every=500", "eval.episodes=2", "algo.learning_starts=500"],
    "cgp": ["algo=cgp", "steps=700", "eval.every=350", "eval.episodes=2", "algo.learning_starts=500"],
}
SMALL_NETS = {"ppo": [], "trpo": [], "td3": ["algo.hidden=[32,32]"], "sac": ["algo.hidden=[32,32]"]}
SMALL_NETS["cgp"] = ["algo.hidden=[32,32]", "algo.cem_samples=16", "algo.cem_elites=4"]


@pytest.fixture
def no_gpu(monkeypatch):
    """A machine where torch sees no CUDA device (this one, or a GPU machine pretending)."""
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)


def short(algo: str, *extra: str):
    return compose_run([*SHORT[algo], *SMALL_NETS[algo], "progress=false", *extra])


def status(run_dir: Path) -> dict:
    return json.loads((run_dir / "status.json").read_text())


def logs(run_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    return eval_frame(run_dir), pd.read_csv(run_dir / "train.csv").drop(columns="wall_time")


# -- values, resolution, identity: everywhere -----------------------------------------------


@pytest.mark.parametrize("value", ["gpu", "cuda:0", "CPU", ""])
def test_a_bad_device_fails_in_one_line_naming_what_is_allowed(value):
    with pytest.raises(ConfigError) as e:
        compose_run([f"device={value}"])
    assert str(e.value) == f"device={value!r} is not allowed: one of auto, cpu, cuda"


def test_cuda_without_a_gpu_fails_at_build_in_one_line_before_any_env_is_made(no_gpu, monkeypatch, tmp_path):
    run = compose_run(["device=cuda", *TINY])  # valid anywhere: a login node plans GPU runs without a GPU
    monkeypatch.setattr(building, "make_vec_env", lambda *a: pytest.fail("an env was built"))
    with pytest.raises(ConfigError) as e:
        build(run)
    msg = str(e.value)
    assert msg.startswith("device='cuda' is not allowed: cpu or auto (") and "\n" not in msg
    with pytest.raises(ConfigError):
        Run(run, tmp_path / "run").execute()
    s = status(tmp_path / "run")
    assert s["state"] == "failed" and s["error"] == f"ConfigError: {msg}" and s["step"] == 0


def test_a_local_multirun_on_cuda_without_a_gpu_is_refused_at_launch_before_any_job_starts(monkeypatch, tmp_path):
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "")  # torch sees no GPU, on a GPU machine too
    args = ["-m", "device=cuda", *TINY, "seed=1,2", "progress=false"]
    proc = cli(args, tmp_path, check=False)
    assert proc.returncode == 2 and run_dirs(tmp_path) == []
    (line,) = proc.stderr.splitlines()
    assert line.startswith("error: device='cuda' is not allowed: cpu or auto (")
    assert line.endswith("; 2 of the 2 runs to train ask for it: run them where torch sees a GPU")
    dry = cli([*args, "--dry-run"], tmp_path)  # a plan only warns
    assert f"warning: {line.removeprefix('error: ')}; launched here, this would fail" in dry.stderr
    assert run_dirs(tmp_path) == []


def test_only_runs_asking_for_cuda_and_only_local_launches_are_checked_at_launch(no_gpu):
    to_train = [j.run for j in plan(["device=cpu,auto,cuda", *TINY], multirun=True).jobs]
    assert check_devices(to_train[:2], "local") == [] and check_devices(to_train, "slurm") == []
    with pytest.raises(ConfigError, match=r"; 1 of the 3 runs to train ask for it"):
        check_devices(to_train, "basic")


def test_auto_is_the_cpu_where_torch_sees_no_gpu(no_gpu):
    assert resolve_device("auto") == resolve_device("cpu") == local_device("cuda") == local_device("auto") == CPU
    agent = build(compose_run(["device=auto", *TINY])).agent
    assert agent.device == CPU and {p.device for p in agent.state_dict().values()} == {CPU}


def test_device_cpu_keeps_every_pinned_identity_and_other_devices_get_their_own():
    """``device`` is hashed as asked for, and not at all at ``cpu`` (tests/test_identity_pins.py)."""
    base = ["algo=td3", "init=orthogonal", "normalization=obs", "env=cheetah_run", "seed=2"]
    jobs = {
        d: plan([*base, *([f"device={d}"] if d else [])], multirun=True).jobs[0] for d in ("", "cpu", "auto", "cuda")
    }
    hashes = {d: config_hash(j.run) for d, j in jobs.items()}
    assert hashes[""] == hashes["cpu"] == "15b2c8a3634d9e17"
    assert len({hashes["cpu"], hashes["auto"], hashes["cuda"]}) == 3
    assert jobs[""].dir.name == "algo=td3,env=cheetah_run,init=orthogonal,normalization=obs,seed=2"
    assert jobs["cuda"].dir.name == "algo=td3,device=cuda,env=cheetah_run,init=orthogonal,normalization=obs,seed=2"


def test_the_identity_does_not_depend_on_the_machine_it_is_computed_on(monkeypatch):
    """Records are re-hashed on machines without the run's GPU (the analysis, evaluate, a login node)."""
    seen = {}
    for available in (True, False):
        monkeypatch.setattr(torch.cuda, "is_available", lambda a=available: a)
        seen[available] = [config_hash(compose_run([f"device={d}", *TINY])) for d in ("auto", "cuda")]
    assert seen[True] == seen[False]


def test_status_and_its_history_record_the_device_a_run_ran_on(no_gpu, tmp_path):
    assert Run(compose_run(["device=auto", *TINY]), tmp_path / "run").execute() == "completed"
    s = status(tmp_path / "run")
    assert (s["device"], s["gpu"], s["history"][-1]["device"]) == ("cpu", None, "cpu")


def test_evaluate_loads_an_auto_run_on_this_machines_device_and_says_which(no_gpu, tmp_path, capsys):
    cli(["device=auto", *TINY], tmp_path)  # on a GPU machine it trains there; evaluated here without one
    (run_dir,) = run_dirs(tmp_path)
    assert evaluate.main([str(run_dir), "--episodes", "2"]) == 0
    assert json.loads((run_dir / "evaluate.json").read_text())["device"] == "cpu"


def test_cgp_refuses_its_fused_cpu_search_on_another_device_before_moving():
    agent = build(short("cgp", "algo.cem_precision=float32_fused")).agent
    with pytest.raises(ConfigError) as e:
        agent.place(torch.device("cuda"))
    assert str(e.value) == (
        "algo.cem_precision='float32_fused' is not allowed: float32 or bfloat16 on device=cuda "
        "(float32_fused runs oneDNN's CPU kernels)"
    )
    assert agent.device == CPU and all(p.device == CPU for p in agent.parameters())


def test_cem_in_one_pass_ranks_the_same_values_as_in_cache_sized_blocks():
    """The GPU's single pass (``block=None``) computes every row as the cpu's blocks do."""
    torch.manual_seed(0)
    q = TwinQ(5, 2, [64, 64]).evaluator(0)
    states = torch.randn(40, 5)  # 40 x 64 = 2560 rows: three blocks of 1024
    with torch.no_grad():
        one = cem(q, states, 2, generator=torch.Generator().manual_seed(1), return_values=True, block=None)
        blocks = cem(q, states, 2, generator=torch.Generator().manual_seed(1), return_values=True)
    assert all(torch.equal(a, b) for a, b in zip(one, blocks))


def test_the_speed_benchmark_times_both_sides_and_names_the_machines(capsys):
    """``benchmarks/device_speed.py`` (gpu_check.sh's timing), here with the cpu on both sides."""
    import device_speed

    device_speed.main(["--device", "cpu", "--algos", "td3", "cgp", "--rounds", "1", "--updates", "1", "--small"])
    out = capsys.readouterr().out
    assert "CPU: " in out and "| td3 | update round |" in out and "| cgp | CEM search, 100 states |" in out


# -- the CUDA path: where torch sees a GPU ----------------------------------------------------


def cuda_agents(algo: str):
    """The same run built on the cpu and on the GPU."""
    run = short(algo, "device=cuda")
    return build(run, CPU).agent, build(run).agent


@needs_cuda
@pytest.mark.parametrize("algo", sorted(algos.load()))
def test_every_module_moves_to_the_gpu_with_the_cpus_initial_weights(algo):
    cpu, gpu = cuda_agents(algo)
    assert gpu.device.type == "cuda"
    state = gpu.state_dict()
    assert {t.device for t in state.values()} == {gpu.device}
    assert all(torch.equal(state[k].cpu(), v) for k, v in cpu.state_dict().items())
    own = {id(p) for p in gpu.parameters()}
    for opt in gpu.optimizers().values():  # they step the moved parameters themselves
        assert all(id(p) in own for group in opt.param_groups for p in group["params"])
    for net in gpu.modules():  # the MLPs' cached weights are the moved ones
        assert all(id(t) in own for pair in getattr(net, "_weights", []) for t in pair)


def fill(agent, steps: int, seed: int = 0) -> None:
    """``steps`` env steps of the same synthetic transitions into each agent."""
    rng = np.random.default_rng(seed)
    n, obs_dim, act_dim = agent.num_envs, agent.obs_dim, agent.act_dim
    for _ in range(steps // n):
        obs = rng.standard_normal((n, obs_dim)).astype(np.float32)
        if agent.FAMILY == "on-policy":  # it stores what it acted on
            actions = agent.act(obs, explore=True)
        else:
            actions = rng.uniform(-1, 1, (n, act_dim)).astype(np.float32)
        rewards = rng.uniform(0, 1, n).astype(np.float32)
        agent.observe(obs, actions, rewards, obs + 0.1, np.zeros(n, bool), np.zeros(n, bool))


@needs_cuda
@pytest.mark.parametrize("algo", sorted(algos.load()))
def test_a_gpu_update_computes_what_the_cpus_computes(algo):
    """Same weights, same transitions, same random draws (all drawn in host memory): the first
    update's metrics agree up to float32 rounding (and CGP's near-ties)."""
    cpu, gpu = cuda_agents(algo)
    steps = cpu.cfg.batch_size if cpu.FAMILY == "on-policy" else cpu.cfg.learning_starts
    for agent in (cpu, gpu):
        fill(agent, steps)
        assert agent.ready()
    a, b = cpu.update(steps), gpu.update(steps)
    assert a.keys() == b.keys()
    for k in a:
        assert np.isclose(a[k], b[k], rtol=1e-2, atol=1e-3, equal_nan=True), (k, a[k], b[k])


@needs_cuda
def test_cem_on_the_gpu_finds_the_values_the_cpu_finds():
    torch.manual_seed(0)
    critic = TwinQ(24, 6, [400, 300])
    states = torch.randn(100, 24)
    found = {}
    for device in (CPU, torch.device("cuda")):
        q = critic.to(device).evaluator(0)
        with torch.no_grad():
            a, v = cem(q, states.to(device), 6, generator=torch.Generator().manual_seed(1), return_values=True)
        found[device.type] = (a.cpu(), v.cpu())
    (a_cpu, v_cpu), (a_gpu, v_gpu) = found["cpu"], found["cuda"]
    torch.testing.assert_close(v_gpu, v_cpu, rtol=1e-4, atol=1e-4)
    same = ((a_gpu - a_cpu).abs().amax(1) < 1e-3).float().mean()
    assert same >= 0.9  # the same samples; near-ties may rank differently


def stopped_after_first_checkpoint(run, run_dir: Path) -> None:
    real = checkpoint.save

    def save(*a, **k):
        real(*a, **k)
        os.kill(os.getpid(), signal.SIGTERM)  # the loop stops at this checkpoint

    checkpoint.save = save
    try:
        assert Run(run, run_dir).execute() == "interrupted"
    finally:
        checkpoint.save = real


@needs_cuda
@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_a_gpu_run_resumes_to_its_uninterrupted_results_and_evaluates_without_a_gpu(algo, tmp_path, monkeypatch):
    """Checkpointed at its first episode boundary (step 2000 of PPO's two envs, 1000 of TD3's one)."""
    budget = {"ppo": [*TINY, "algo.num_envs=2"], "td3": ["steps=1500", "eval.every=500", "algo.learning_starts=500"]}
    overrides = [f"algo={algo}", *budget[algo], *SMALL_NETS[algo], "eval.episodes=2", "progress=false"]
    overrides += ["checkpoint.every=400", "device=cuda"]
    run = compose_run(overrides)
    for folder in ("ref", "run"):  # what evaluate builds the agent from
        (tmp_path / folder / ".hydra").mkdir(parents=True)
        OmegaConf.save(composed(overrides), tmp_path / folder / ".hydra" / "config.yaml")
    assert Run(run, tmp_path / "ref").execute() == "completed"
    s = status(tmp_path / "ref")
    assert s["device"].startswith("cuda") and s["gpu"] == torch.cuda.get_device_name()
    stopped_after_first_checkpoint(run, tmp_path / "run")
    with monkeypatch.context() as m:  # the checkpoint (GPU tensors) loads where there is no GPU
        m.setattr(torch.cuda, "is_available", lambda: False)
        policy = evaluate.load_policy(tmp_path / "run")
        assert policy.agent.device == CPU and policy.source == "checkpoint.pt"
    assert Run(run, tmp_path / "run").execute() == "completed"
    for resumed, reference in zip(logs(tmp_path / "run"), logs(tmp_path / "ref")):
        pd.testing.assert_frame_equal(resumed, reference)
    on_gpu = evaluate.load_policy(tmp_path / "ref")  # model.pt, on the run's device
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    on_cpu = evaluate.load_policy(tmp_path / "ref")  # mapped to the cpu
    assert on_gpu.agent.device.type == "cuda" and on_cpu.agent.device == CPU
    obs = np.random.default_rng(0).standard_normal((8, on_cpu.agent.obs_dim)).astype(np.float32)
    np.testing.assert_allclose(on_cpu.agent.act(obs, False), on_gpu.agent.act(obs, False), atol=1e-4)
