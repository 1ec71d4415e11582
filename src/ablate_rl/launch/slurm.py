"""SLURM support: the ``${slurm_minutes:...}`` resolver behind ``hydra/launcher=slurm``.

``conf/hydra/launcher/slurm.yaml`` asks for one CPU per run and derives the job's time
limit from the budget::

    timeout_min: ${slurm_minutes:${steps},${algo.name},${eval.every},${eval.episodes}}

The estimate is deliberately generous (a job that runs out of time is not lost: submitit
requeues it and the run resumes from its last checkpoint, see docs/slurm.md, but every
time-out costs up to ``checkpoint.every`` steps and a trip through the queue). It is
``ceil((STARTUP_S + train_s + eval_s) * SAFETY / 60)``, rounded up to a multiple of
``ROUND_MIN`` and at least ``MIN_MINUTES``, where

* ``train_s = steps / train_steps_per_s(algo)``: env steps per second of one run on one
  core, updates included, a little below what walker_run did on a shared 2-core x86 VM
  (each algorithm registers its rate, ``algos.registry``; docs/slurm.md has the table and
  how to re-measure);
* ``eval_s = eval_count(steps, every) * episodes * EPISODE_STEPS / EVAL_STEPS_PER_S``:
  the offline evaluations (deterministic policy, 1000-step DMC episodes).

``gpus_per_node: ${slurm_gpus:${device}}`` asks for one GPU per run when the run is told
``device=cuda``, and for none otherwise (``device=auto`` takes a GPU only where the node has one).

Importing this module registers the resolvers (``replace=True``: importing twice is fine).
They must be registered before Hydra instantiates the launcher, so ``ablate_rl.launch.app`` imports it.
"""

from __future__ import annotations

import math

from omegaconf import OmegaConf

from ablate_rl.algos import registry

EVAL_STEPS_PER_S = 1000.0  # deterministic policy, batched over the eval episodes (measured 1300-5000)
EPISODE_STEPS = 1000  # every DMC task of the study
STARTUP_S = 60.0  # python + torch + dm_control imports, building envs, queue slack
SAFETY = 1.5  # slower cores, shared nodes, a busy filesystem
MIN_MINUTES = 5  # submitit signals USR2 signal_delay_s (120 s) before the limit
ROUND_MIN = 5  # round limits up: fewer distinct limits, friendlier to backfill


def eval_count(steps: int, every: int) -> int:
    """Evaluations of a run: at step 0, at the first step past each multiple of ``every``, and at
    the end unless the last multiple is the end (``loop.Run``)."""
    return -(-int(steps) // max(int(every), 1)) + 1


def train_steps_per_s(algo: str) -> float:
    """Env steps per second of one training run of ``algo`` on one core (threads=1), evaluation
    excluded, as its module registers it (about 0.6-0.7x what a default-config run did on
    walker_run on a shared 2-core x86 VM); an algorithm not registered gets the slowest rate."""
    rates = {name: a.train_steps_per_s for name, a in registry.load().items()}
    return rates.get(str(algo), min(rates.values()))


def estimate_seconds(steps: int, algo: str, eval_every: int | None = None, eval_episodes: int | None = None) -> float:
    """Expected wall time of one run, in seconds, before the safety factor."""
    steps = int(steps)
    seconds = STARTUP_S + steps / train_steps_per_s(algo)
    if eval_every and eval_episodes:
        seconds += eval_count(steps, eval_every) * int(eval_episodes) * EPISODE_STEPS / EVAL_STEPS_PER_S
    return seconds


def slurm_minutes(steps, algo, eval_every=None, eval_episodes=None) -> int:
    """SLURM time limit in whole minutes for one run of ``steps`` env steps of ``algo``."""
    minutes = math.ceil(estimate_seconds(steps, algo, eval_every, eval_episodes) * SAFETY / 60)
    minutes = ROUND_MIN * math.ceil(minutes / ROUND_MIN)
    return max(MIN_MINUTES, minutes)


def slurm_gpus(device) -> int | None:
    """GPUs per node for one run: 1 for ``device=cuda``, none (no ``--gpus-per-node``) otherwise."""
    return 1 if str(device) == "cuda" else None


OmegaConf.register_new_resolver("slurm_minutes", slurm_minutes, replace=True)
OmegaConf.register_new_resolver("slurm_gpus", slurm_gpus, replace=True)
