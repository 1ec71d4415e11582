"""Synthetic run folders written exactly per docs/run_contract.md: a fixture of the tests and of
benchmarks/bench_analysis.py, kept out of the package.

`make_study` writes a study folder with `study.json` and one run per (arm, env, seed);
each arm's final return is planted, so the statistics have a known answer.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ablate_rl.analysis.factors import GROUP_KEYS

_Dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
EVAL_HEADER = "step,return_mean,return_std,return_min,return_max,episodes,wall_time"
DEFAULTS = {"algo": "ppo", "env": "cartpole_balance", "init": "default", "normalization": "none", "adaptive": []}
ADAPTIVE_PARAMS: dict[str, dict[str, Any]] = {
    "lrs": {"schedule": "linear"},
    "an": {"eps": 1e-8},
    "grad_clip": {"max_norm": 0.5},
    "kl_stop": {"threshold": 0.01},
    "kl_cutoff": {"threshold": 0.01, "coef": 100.0},
}


def override_text(key: str, value) -> str:
    """`key=value` as Hydra writes it (`adaptive=[lrs,an]`)."""
    if isinstance(value, (list, tuple)):
        value = "[" + ",".join(map(str, value)) + "]"
    return f"{key}={value}"


def job_dirname(overrides: Mapping) -> str:
    """Hydra's `override_dirname`: sorted `key=value` joined by `,` (`default` when empty)."""
    return ",".join(sorted(override_text(k, v) for k, v in overrides.items())) or "default"


def job_config(study: str, seed: int, steps: int, eval_every: int, overrides: Mapping) -> dict:
    """A resolved job config as Hydra would save it in `.hydra/config.yaml`."""
    choice = {**DEFAULTS, **{k: v for k, v in overrides.items() if k in GROUP_KEYS}}
    adaptive = choice["adaptive"] if isinstance(choice["adaptive"], (list, tuple)) else [choice["adaptive"]]
    domain, _, task = str(choice["env"]).partition("_")
    cfg: dict[str, Any] = {
        "study": study,
        "seed": seed,
        "steps": steps,
        "run_root": "runs",
        "eval": {"every": eval_every, "episodes": 10},
        "algo": {
            "name": choice["algo"],
            "lr": 3e-4,
            "gamma": 0.99,
            "gae_lambda": 0.95,
            "hidden": [64, 64],
            "activation": "tanh",
            "batch_size": 2048,
            "minibatch_size": 64,
            "epochs": 10,
            "clip": 0.2,
        },
        "env": {"name": choice["env"], "domain": domain, "task": task, "time_limit": 1000, "action_repeat": 1},
        "init": {"name": choice["init"], "gain": 1.0, "policy_head_gain": 0.01, "value_head_gain": 1.0},
        "normalization": {"name": choice["normalization"], "clip": 10.0, "eps": 1e-8},
        "adaptive": {name: dict(ADAPTIVE_PARAMS.get(name, {})) for name in adaptive if name != "none"},
        "device": "cpu",
        "checkpoint": {"every": 50000, "keep": 2},
    }
    for key, value in overrides.items():
        if "." in key:
            node: dict[str, Any] = cfg
            *parents, leaf = key.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = value
    return cfg


def _eval_rows(returns: np.ndarray, steps: np.ndarray) -> str:
    lines = [EVAL_HEADER]
    for i, (step, ret) in enumerate(zip(steps, returns)):
        lines.append(f"{int(step)},{ret:.6g},{0.1 * abs(ret):.6g},{0.8 * ret:.6g},{1.1 * ret:.6g},10,{1.5 * i:.3f}")
    return "\n".join(lines) + "\n"


def _train_rows(steps: np.ndarray, kl: np.ndarray, kl_column: str) -> str:
    lines = [f"step,update,wall_time,{kl_column},policy_loss,value_loss,entropy,lr"]
    for i, (step, value) in enumerate(zip(steps, kl)):
        lines.append(f"{int(step)},{i + 1},{0.5 * i:.3f},{value:.6g},{-0.01 * i:.4g},{1.0 / (i + 1):.4g},0.9,3e-4")
    return "\n".join(lines) + "\n"


def write_run(
    study_dir: Path,
    overrides: Mapping,
    *,
    study: str,
    seed: int,
    returns,
    steps: int,
    eval_every: int,
    state: str = "completed",
    kl=None,
    hydra: bool = True,
) -> Path:
    """One run folder: eval.csv, status.json, .hydra/ (and train.csv when `kl` is given).

    `returns` are the `return_mean` of evaluations at 0, eval_every, 2*eval_every, ...
    """
    overrides = {**overrides, "seed": seed}
    run_dir = Path(study_dir) / job_dirname(overrides)
    run_dir.mkdir(parents=True, exist_ok=True)
    returns = np.asarray(returns, dtype=float)
    eval_steps = np.arange(len(returns)) * eval_every
    (run_dir / "eval.csv").write_text(_eval_rows(returns, eval_steps))
    cfg = job_config(study, seed, steps, eval_every, overrides)
    last = int(eval_steps[-1]) if len(eval_steps) else 0
    if kl is not None:
        kl = np.asarray(kl, dtype=float)
        column = "kl" if cfg["algo"]["name"] == "trpo" else "approx_kl"
        (run_dir / "train.csv").write_text(_train_rows(np.linspace(last / len(kl), last, len(kl)), kl, column))
    status = {
        "state": state,
        "step": last,
        "steps": steps,
        "wall_time": 1.5 * len(returns),
        "error": "RuntimeError: synthetic failure" if state == "failed" else None,
        "diverged_metric": "value_loss" if state == "diverged" else None,
        "version": "0.1.0",
        "git_rev": "0000000",
        "host": "synthetic",
        "slurm_job_id": None,
        "started": "2024-01-01T00:00:00",
        "updated": "2024-01-01T01:00:00",
    }
    (run_dir / "status.json").write_text(json.dumps(status))
    if hydra:
        (run_dir / ".hydra").mkdir(exist_ok=True)
        (run_dir / ".hydra" / "config.yaml").write_text(yaml.dump(cfg, Dumper=_Dumper, sort_keys=False))
        texts = [f"+sweep={study}", *(override_text(k, v) for k, v in overrides.items())]
        (run_dir / ".hydra" / "overrides.yaml").write_text(yaml.dump(texts, Dumper=_Dumper))
        choices = {k: cfg[k]["name"] for k in GROUP_KEYS if k != "adaptive"}
        choices["adaptive"] = "[" + ",".join(cfg["adaptive"]) + "]"
        hydra_cfg = {
            "hydra": {
                "runtime": {"choices": choices},
                "job": {"name": "ablate_rl", "override_dirname": job_dirname(overrides)},
            }
        }
        (run_dir / ".hydra" / "hydra.yaml").write_text(yaml.dump(hydra_cfg, Dumper=_Dumper))
    return run_dir


def learning_curve(final: float, n_evals: int, noise: float, rng: np.random.Generator) -> np.ndarray:
    """A saturating curve from ~0 to `final` with Gaussian noise, clipped to [0, 1000]."""
    t = np.linspace(0.0, 1.0, n_evals)
    return np.clip(final * (1 - np.exp(-5 * t)) + rng.normal(0, noise, n_evals), 0, 1000)


def make_study(
    root: Path,
    study: str,
    arms: Mapping[str, Mapping],
    finals: Mapping[str, float],
    *,
    envs=("cartpole_balance", "cartpole_swingup"),
    seeds=range(3),
    algo: str = "ppo",
    n_evals: int = 11,
    eval_every: int = 1000,
    noise: float = 20.0,
    baseline=None,
    kl: Mapping[str, float] | None = None,
    study_json: bool = True,
    seed: int = 0,
) -> Path:
    """A complete synthetic study: arms `{label: overrides}`, planted final returns per arm.

    With `kl`, runs also get a train.csv whose KL hovers around `kl[label]`.
    """
    rng = np.random.default_rng(seed)
    study_dir = Path(root) / study
    steps = (n_evals - 1) * eval_every
    jobs = []
    for label, arm in arms.items():
        for env in envs:
            for s in seeds:
                overrides = {"algo": algo, **arm, "env": env}
                run_dir = write_run(
                    study_dir,
                    overrides,
                    study=study,
                    seed=s,
                    steps=steps,
                    eval_every=eval_every,
                    returns=learning_curve(finals[label], n_evals, noise, rng),
                    kl=None if kl is None else np.abs(rng.normal(kl[label], kl[label] / 3, 20)),
                )
                jobs.append(
                    {
                        "dir": run_dir.name,
                        "overrides": {
                            k: override_text(k, v).partition("=")[2] for k, v in {**overrides, "seed": s}.items()
                        },
                    }
                )
    if study_json:
        factors = {
            k: list(dict.fromkeys(override_text(k, a[k]).partition("=")[2] for a in arms.values()))
            for k in next(iter(arms.values()))
        }
        factors.update(env=list(envs), seed=list(seeds))
        (study_dir / "study.json").write_text(
            json.dumps(
                {
                    "study": study,
                    "sweep": study,
                    "factors": factors,
                    "baseline": baseline or {},
                    "steps": steps,
                    "jobs": jobs,
                },
                indent=1,
            )
        )
    return study_dir


DEMO_ARMS = {"lrs+an": {"adaptive": ["lrs", "an"]}, "lrs+an+kl_cutoff": {"adaptive": ["lrs", "an", "kl_cutoff"]}}


def make_demo(root: Path) -> Path:
    """The `demo` study's two arms (sweeps/demo.yaml) on cartpole_balance, 3 seeds, with a
    train.csv KL per run: final returns 600 (`lrs+an`, the baseline) and 800 planted."""
    return make_study(
        root,
        "demo",
        DEMO_ARMS,
        {"lrs+an": 600.0, "lrs+an+kl_cutoff": 800.0},
        envs=("cartpole_balance",),
        kl={"lrs+an": 0.03, "lrs+an+kl_cutoff": 0.01},
        baseline={"adaptive": "lrs+an"},
    )


def make_td3_init(root: Path) -> Path:
    """Three of `td3_init`'s arms on the default tasks and seeds: final returns 500 (naive), 350
    (kaiming) and 750 (orthogonal) planted."""
    return make_study(
        root,
        "td3_init",
        {a: {"init": a} for a in ("naive", "kaiming", "orthogonal")},
        {"naive": 500.0, "kaiming": 350.0, "orthogonal": 750.0},
        algo="td3",
        seed=1,
    )
