"""The one timing helper of the speed benchmark, the round-robin driver and the machine record.

Every number of ``bench_speed.py`` comes from a ``Clock`` (wall seconds per named phase,
``time.perf_counter``) or, for child processes, from ``run_child`` (wall seconds and the
child's own peak RSS, through a small wrapper process: ``python bench_timing.py CMD...``).
``round_robin`` runs every variant once per round, rotating the order each round, so that
machine noise (other processes, frequency scaling, a warm page cache) falls on every
variant alike; ``medians`` summarises.
"""

from __future__ import annotations

import gc
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path


class Clock:
    """Wall seconds per named phase.

    ``switch(p)`` ends the running phase and starts ``p`` (phases that alternate, such as
    rollout and update); ``stop()`` ends it. ``span(p)`` times one block and may enclose
    switches (a total around alternating phases).
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._phase: str | None = None
        self._since = 0.0

    def switch(self, phase: str | None) -> None:
        now = time.perf_counter()
        if self._phase is not None:
            self.seconds[self._phase] += now - self._since
        self._phase, self._since = phase, now

    def stop(self) -> None:
        self.switch(None)

    @contextmanager
    def span(self, phase: str) -> Iterator[Clock]:
        start = time.perf_counter()
        try:
            yield self
        finally:
            self.seconds[phase] += time.perf_counter() - start


@dataclass
class Child:
    """A finished child process: exit code, wall seconds, peak RSS and its output."""

    returncode: int
    wall_s: float
    spawned: float  # time.time() just before the spawn (to compare with the child's clock)
    maxrss_kib: int  # ru_maxrss: Linux counts KiB
    output: str

    @property
    def maxrss_mib(self) -> float:
        return self.maxrss_kib / 1024.0

    def check(self, what: str) -> Child:
        if self.returncode != 0:
            raise RuntimeError(f"{what} exited with {self.returncode}:\n{self.output[-3000:]}")
        return self


TAG = "BENCH_CHILD "  # the wrapper's last output line: TAG + JSON


def run_child(cmd: list[str], env: dict[str, str] | None = None, cwd: Path | None = None) -> Child:
    """Run ``cmd`` under this file's wrapper (``wrap``); its record and the child's output.

    Why a wrapper: Linux starts an exec'ed process's ``ru_maxrss`` at the high-water mark
    of the address space it replaces, i.e. of the benchmark process itself (hundreds of
    MiB once SB3 has run). The wrapper is a bare interpreter (~10 MiB), so the
    ``getrusage(RUSAGE_CHILDREN).ru_maxrss`` it reports for its one child is the child's own.
    """
    wrapped = [sys.executable, str(Path(__file__).resolve()), *cmd]
    with tempfile.TemporaryFile("w+") as log:
        subprocess.run(wrapped, env=env, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, text=True)
        log.seek(0)
        output, _, record = log.read().rpartition(TAG)
    if not record:
        raise RuntimeError(f"the wrapper of {cmd} reported nothing:\n{output[-3000:]}")
    r = json.loads(record)
    return Child(r["returncode"], r["wall_s"], r["spawned"], r["maxrss_kib"], output)


def wrap(cmd: list[str]) -> None:
    """The wrapper: run ``cmd``, then print TAG + its exit code, wall time, spawn time and peak RSS."""
    spawned, start = time.time(), time.perf_counter()
    returncode = subprocess.run(cmd).returncode
    wall = time.perf_counter() - start
    maxrss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    print(
        TAG + json.dumps({"returncode": returncode, "wall_s": wall, "spawned": spawned, "maxrss_kib": maxrss}),
        flush=True,
    )


Variant = tuple[str, Callable[[], dict[str, float]]]  # (name, measure) -> metrics of one round


def round_robin(
    variants: list[Variant], rounds: int, on_result: Callable[[int, str, dict], None]
) -> dict[str, list[dict[str, float]]]:
    """Each round measures every variant once; round ``r`` starts at variant ``r mod n``."""
    results: dict[str, list[dict[str, float]]] = {name: [] for name, _ in variants}
    for r in range(rounds):
        k = r % len(variants) if variants else 0
        for name, measure in variants[k:] + variants[:k]:
            gc.collect()
            metrics = measure()
            results[name].append(metrics)
            on_result(r, name, metrics)
    return results


def medians(results: dict[str, list[dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Per variant, the median over rounds of every metric (of per-round rates, not of times)."""
    return {
        name: {key: statistics.median(m[key] for m in rows) for key in rows[0]}
        for name, rows in results.items()
        if rows
    }


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict[str, object]:
    """Where the numbers were taken; written into the JSON and the Markdown."""
    import mujoco
    import numpy
    import torch

    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": cpu_model(),
        "logical_cpus": os.cpu_count(),
        "usable_cpus": len(os.sched_getaffinity(0)),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "numpy": numpy.__version__,
        "mujoco": mujoco.__version__,
        "load_average_at_start": os.getloadavg(),
    }


if __name__ == "__main__":
    wrap(sys.argv[1:])
