"""SLURM tests (``@pytest.mark.slurm``) run against the cluster of ``.ci/slurm/start.sh``.

Without a cluster they skip, with the reason; with ``ABLATE_RL_REQUIRE_SLURM=1`` (CI,
``.ci/run``) they fail instead, so that a CI machine whose cluster did not come up
cannot pass silently. Each test cancels its own jobs on the way out, so at most the
jobs of one test (two here) are ever queued at once.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from slurm_helpers import REQUIRE_ENV, cluster_problem  # noqa: E402

_problem: list = []  # computed once per session, on the first SLURM test


def _cluster_problem() -> str | None:
    if not _problem:
        _problem.append(cluster_problem())
    return _problem[0]


@pytest.fixture(autouse=True)
def _needs_slurm(request):
    if request.node.get_closest_marker("slurm") is None:
        return
    problem = _cluster_problem()
    if problem is None:
        return
    if os.environ.get(REQUIRE_ENV) == "1":
        pytest.fail(f"{REQUIRE_ENV}=1 but no usable SLURM cluster: {problem}", pytrace=False)
    pytest.skip(f"no SLURM cluster: {problem} (set {REQUIRE_ENV}=1 to fail instead)")
