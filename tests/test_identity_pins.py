"""Config hashes and job folder names are a run's identity: a reproduction started on an
earlier revision resumes, and shares its runs, only while they stay the same. The values were
computed at revision 890b011; a change of them orphans every run folder made before it."""

from __future__ import annotations

import pytest

from ablate_rl.config.contract import config_hash
from ablate_rl.launch.study import plan

PINS = [  # overrides -> (first job's folder name, its config_hash, jobs)
    (
        ["algo=ppo", "adaptive=[lrs,an,kl_stop]", "adaptive.kl_stop.threshold=0.02", "seed=1"],
        "adaptive.kl_stop.threshold=0.02,adaptive=[lrs,an,kl_stop],algo=ppo,seed=1",
        "1be66eaa7e08dd4a",
        1,
    ),
    (["algo=ppo", "seed=4"], "algo=ppo,seed=4", "415e7462dbb035b5", 1),
    (
        ["algo=td3", "init=orthogonal", "normalization=obs", "env=cheetah_run", "seed=2"],
        "algo=td3,env=cheetah_run,init=orthogonal,normalization=obs,seed=2",
        "15b2c8a3634d9e17",
        1,
    ),
    (["algo=cgp", "seed=0"], "algo=cgp,seed=0", "eb1751c6985a3a9c", 1),
    (["sweep=td3_init"], "env=cartpole_balance,init=naive,seed=0", "07bcbfcce95f3937", 180),
]


@pytest.mark.parametrize("overrides,folder,digest,jobs", PINS, ids=[" ".join(p[0]) for p in PINS])
def test_identity_unchanged_since_890b011(overrides, folder, digest, jobs):
    p = plan(overrides, multirun=True)
    assert (p.jobs[0].dir.name, config_hash(p.jobs[0].run), len(p.jobs)) == (folder, digest, jobs)
