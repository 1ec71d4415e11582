"""The only place that instantiates: a validated ``RunConfig`` -> envs, agent, techniques."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ablate_rl.algos import Agent, Techniques
from ablate_rl.algos import registry as algos
from ablate_rl.config.checks import check
from ablate_rl.envs import VecEnv, make_vec_env
from ablate_rl.run.config import RunConfig

TRAIN_STREAM, EVAL_STREAM = 0, 1


def make_techniques(run: RunConfig) -> Techniques:
    """The run's techniques (``init``, ``normalization``, ``adaptive``), built through the registry."""
    return Techniques.of(run.init, run.normalization, run.adaptive)


def resolve_device(requested: str) -> torch.device:
    """Where a run with ``device=requested`` computes on this machine: ``cpu``; ``cuda`` (the current
    CUDA device), refused in one line where torch sees none; ``auto``: cuda where torch sees one, else cpu."""
    if requested == "cpu" or (requested == "auto" and not torch.cuda.is_available()):
        return torch.device("cpu")
    why = "this torch is a CPU-only build" if torch.version.cuda is None else "torch sees no CUDA device here"
    check(torch.cuda.is_available(), "device", requested, f"cpu or auto ({why})")
    return torch.device("cuda", torch.cuda.current_device())


def local_device(requested: str) -> torch.device:
    """``resolve_device`` where it can be had, else the cpu: where ``evaluate`` loads a policy."""
    return resolve_device("auto" if requested == "cuda" else requested)


def device_record(device: torch.device) -> dict:
    """``status.json``'s ``device`` and, on a GPU, its ``gpu`` model."""
    gpu = torch.cuda.get_device_name(device) if device.type == "cuda" else None
    return {"device": str(device), "gpu": gpu}


def num_envs(run: RunConfig) -> int:
    return int(getattr(run.algo, "num_envs", 1))


@dataclass
class Built:
    envs: VecEnv
    eval_envs: VecEnv
    agent: Agent


def build(run: RunConfig, device: torch.device | None = None) -> Built:
    """The run's envs and agent, the agent on ``device`` (default: ``resolve_device(run.device)``)."""
    device = resolve_device(run.device) if device is None else device  # first: cuda without a GPU fails here
    torch.manual_seed(run.seed)  # network initialisation draws from the global generator
    # Denormal floats (below 1.2e-38) cost ~100 cycles each on x86. Adam's moments of dead
    # ReLU units decay into that range and stay there for thousands of steps: 28% of a TD3
    # critic's Adam state after 30k steps, which nearly halves its update speed. Flushing
    # them to zero changes no value above that range (docs/performance.md#denormals).
    torch.set_flush_denormal(True)
    n = num_envs(run)
    envs = make_vec_env(run.env, n, run.seed, TRAIN_STREAM)
    eval_envs = make_vec_env(run.env, run.eval.episodes, run.seed, EVAL_STREAM)
    agent = algos.agent_class(run.algo.name)(
        envs.obs_dim, envs.act_dim, run.algo, make_techniques(run), run.steps, n, run.seed
    )
    agent.place(device)  # built on the cpu, as every run: the same initial weights on every device
    return Built(envs, eval_envs, agent)
