"""The arithmetic of an off-policy agent's networks: ``algo.precision`` (TD3, SAC, CGP).

``float32`` (the default) is every algorithm's computation on every CPU. ``bfloat16`` runs the
*hidden layers* of every network (critics, actors and their target copies, in acting, evaluation
and the gradient steps) as bfloat16 matmuls with float32 accumulation; the forward and backward
passes of those layers are where an update's time goes (docs/performance.md). CGP's searches
(exploration, TD target, policy target: the target critics are used only there) keep their own
key, ``algo.cem_precision``; there ``precision`` covers the critic's fit and the policy.
Everything whose rounding would reach a target or a loss stays float32 (``nets.MLP.compute_dtype``):

* the master weights, their gradients and Adam's moments: bfloat16 weights would lose updates
  smaller than 2^-8 of a weight (most of them, at lr 1e-3);
* the inputs (observations after normalisation) and the output layers (the scalar Q head, the
  actor's mean and log-std): Q values of a few hundred would be rounded to steps of ~1 in
  bfloat16, and that rounding would enter the TD target of every transition;
* TD targets, losses, SAC's log-probabilities and temperature, Polyak averaging.

bfloat16 is asked for explicitly. On a CPU without native bfloat16 (AVX512-BF16 or AMX) the run
fails at build, in one line: emulated bfloat16 is several times slower than float32 (docs/
performance.md), so a fallback could only make a run slower, or change its computation silently.
The precision a run used is recorded in ``status.json`` (``precision``) and, as a config key, in
its identity; the analysis flags arms that mix precisions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ablate_rl.config.checks import ConfigError
from ablate_rl.config.versions import cpu_info

if TYPE_CHECKING:
    import torch

#: the values of ``algo.precision``
PRECISIONS = ("float32", "bfloat16")


def compute_dtype(precision: str) -> torch.dtype | None:
    """The dtype of the hidden layers under ``precision`` (None: the weights' own, float32). Torch
    loads here, when a network is built: checking a config needs only the names."""
    import torch

    return torch.bfloat16 if precision == "bfloat16" else None


def native_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 in hardware (AVX512-BF16 or AMX; ``versions.cpu_info``)."""
    return bool(cpu_info()["native_bf16"])


def require_native(key: str, value: str) -> None:
    """``key=bfloat16`` on a CPU without native bfloat16 fails here, in one line."""
    if value == "bfloat16" and not native_bfloat16():
        raise ConfigError(
            f"{key}=bfloat16 needs a CPU with native bfloat16 (AVX512-BF16 or AMX), which this one "
            f"({cpu_info()['model']}) lacks; emulated it is many times slower: use float32"
        )


def asks_bfloat16(algo) -> bool:
    """Whether an ``algo`` config asks for bfloat16 anywhere (``precision``, CGP's ``cem_precision``)."""
    return "bfloat16" in (getattr(algo, "precision", None), getattr(algo, "cem_precision", None))


def check_launch(to_train: list, launcher: str, dry_run: bool = False) -> list[str]:
    """Before a launch, over the runs it will train (not the finished or shared ones): bfloat16 runs
    on a local CPU without it fail here, in one line (a dry run only warns); on SLURM, whose nodes
    may differ from this machine, they get a warning. Returns the warnings."""
    n = sum(asks_bfloat16(r.algo) for r in to_train)
    if not n:
        return []
    where = f"{n} of the {len(to_train)} runs to train ask for bfloat16"
    if launcher != "slurm" and not native_bfloat16():
        lacking = (
            f"{where}, which this CPU ({cpu_info()['model']}) lacks (AVX512-BF16 or AMX): run them on "
            f"nodes that have it (hydra/launcher=slurm), or leave them out (algo.precision=float32)"
        )
        if not dry_run:
            raise ConfigError(lacking)
        return [f"{lacking}; launched here, this would fail before any run starts"]
    nodes = "the nodes they land on need AVX512-BF16 or AMX, or they fail at build; " if launcher == "slurm" else ""
    return [f"{where}: {nodes}the estimate costs them at float32 rates (bfloat16's are not calibrated)"]
