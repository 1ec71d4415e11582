"""What a launch will cost, said before it starts: core-hours and wall-clock.

A run's time is modelled as ``startup + (steps - idle) * agent_s[algo] + steps * env_s[env] +
evals * episodes * 1000 * eval_s[env]``: the agent's per-env-step cost (acting and updates, in a
trained-shape state: off-policy algorithms are timed after ``learning_starts``), paid from the
first update on (``idle``: an off-policy run's ``max(learning_starts, warmup_steps)``, 0 on-policy),
plus the simulator's own step cost, which differs several-fold between tasks and is most of an
on-policy run; ``startup`` is what a run costs besides its loop, and ``evals`` is
``slurm.eval_count``. All are measured on the machine at hand by ``python -m ablate_rl.tools.cost
--calibrate`` (about a minute per algorithm at most; CGP's float32 search is the slowest) and
cached per CPU model and library versions. Without a calibration the built-in table (the rates
the algorithms register, ``slurm.train_steps_per_s``) is used, and the estimate says so.

``python -m ablate_rl ... -m --dry-run`` prints the plan and this estimate and stops;
every multirun prints it before its first job.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import time
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path

from ablate_rl import __version__
from ablate_rl.cli import prog_name, quiet_on_closed_pipe
from ablate_rl.config import catalog
from ablate_rl.config import contract as C
from ablate_rl.config.versions import cpu_info, library_versions
from ablate_rl.launch import slurm
from ablate_rl.launch.study import Plan, compose_run, plan
from ablate_rl.run.status import duration

EPISODE_STEPS = slurm.EPISODE_STEPS
CALIBRATION_ENV = "walker_run"  # the agents' cost is measured on one task, minus its raw step cost
NODE_COUNTS = (1, 10, 100)


def cache_path() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "ablate_rl" / "rates.json"


def machine_key() -> str:
    v = library_versions()
    return f"{cpu_info()['model']} | ablate_rl {__version__} torch {v['torch']} mujoco {v['mujoco']}"


@dataclass
class Rates:
    """Seconds per env step of each agent and each env; ``source`` says where they come from."""

    agent_s: dict[str, float] = field(default_factory=dict)
    env_s: dict[str, float] = field(default_factory=dict)
    eval_env_s: dict[str, float] = field(default_factory=dict)
    startup_s: float = slurm.STARTUP_S
    source: str = (
        "the built-in table (the rates the algorithms register; run python -m ablate_rl.tools.cost --calibrate)"
    )

    def uncalibrated(self, env: str) -> bool:
        return bool(self.env_s) and env not in self.env_s

    def run_seconds(
        self, algo: str, env: str, steps: int, eval_every: int, episodes: int, idle_steps: int = 0
    ) -> float:
        """An env without a calibrated rate (any task but the study's) costs as the slowest one.
        ``idle_steps``: env steps before the first update (an off-policy warm start), which cost the
        simulator's step only (acting is well under a millisecond)."""
        if algo in self.agent_s:
            busy = max(steps - idle_steps, 0)
            train = busy * self.agent_s[algo] + steps * self.env_s.get(env, max(self.env_s.values(), default=0.0))
        else:
            train = steps / slurm.train_steps_per_s(algo)
        eval_step = self.eval_env_s.get(env, max(self.eval_env_s.values(), default=1.0 / slurm.EVAL_STEPS_PER_S))
        return self.startup_s + train + slurm.eval_count(steps, eval_every) * episodes * EPISODE_STEPS * eval_step


def run_seconds(rates: Rates, run) -> float:
    """``Rates.run_seconds`` of one composed run config. Off-policy runs update only once
    ``max(learning_starts, warmup_steps)`` steps are stored (``OffPolicy``); the agent's rate is
    timed with updates running (``measure_agent``), so only the steps after that pay it."""
    algo = run.algo
    idle = max(getattr(algo, "learning_starts", 0) or 0, getattr(algo, "warmup_steps", 0) or 0)
    return rates.run_seconds(algo.name, run.env, run.steps, run.eval.every, run.eval.episodes, idle)


def load_rates() -> Rates:
    """The cached calibration of this machine, or the built-in table."""
    try:
        data = json.loads(cache_path().read_text()).get(machine_key())
    except (OSError, ValueError, AttributeError):
        data = None
    if not isinstance(data, dict):
        return Rates()
    tables = [data.get(k, {}) for k in ("agent_s", "env_s", "eval_env_s")]
    startup, source = data.get("startup_s", slurm.STARTUP_S), data.get("source", "calibration")
    if not (all(map(seconds_table, tables)) and seconds(startup) and isinstance(source, str)):
        return Rates(
            source=f"the built-in table (the calibration cached in {cache_path()} is malformed: "
            f"run python -m ablate_rl.tools.cost --calibrate)"
        )
    agent_s, env_s, eval_env_s = tables
    return Rates(agent_s, env_s, eval_env_s, float(startup), source)


def seconds(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value >= 0


def seconds_table(table) -> bool:
    """A cached table of rates: names to finite seconds >= 0."""
    return isinstance(table, dict) and all(isinstance(k, str) and seconds(v) for k, v in table.items())


def save_rates(rates: Rates) -> Path:
    path = cache_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        data = {}
    data[machine_key()] = {
        "agent_s": rates.agent_s,
        "env_s": rates.env_s,
        "eval_env_s": rates.eval_env_s,
        "startup_s": rates.startup_s,
        "source": rates.source,
    }
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    return path


# -- calibration --------------------------------------------------------------------------------
def measure_env(env: str, steps: int = 2000) -> float:
    """Seconds per step of the raw task under uniform random actions (one env)."""
    import numpy as np

    from ablate_rl.envs import make_vec_env

    envs = make_vec_env(env, 1, 0, 0)
    rng = np.random.default_rng(0)
    envs.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.uniform(-1, 1, (1, envs.act_dim)).astype(np.float32))
    return (time.perf_counter() - t0) / steps


def measure_agent(algo: str, seconds: float = 20.0, env: str = CALIBRATION_ENV) -> float:
    """Seconds per env step of ``algo``'s default config on ``env``, acting and updating.

    Off-policy agents are timed once updates run (after ``learning_starts``); on-policy ones over
    whole batches. The env's own step cost is not subtracted here (see ``calibrate``).
    """
    import torch  # deferred, as the two below: torch and dm_control, for calibrating only

    from ablate_rl.build import build

    torch.set_num_threads(1)
    run = compose_run([f"algo={algo}", f"env={env}", "steps=1000000"])
    built = build(run)
    envs, agent = built.envs, built.agent
    obs = envs.reset()
    step, timed_from, t0 = 0, None, 0.0
    warm = getattr(run.algo, "learning_starts", 0) + 2 * envs.num_envs
    while True:
        actions = agent.act(obs, explore=True)
        next_obs = envs.step(actions)
        agent.observe(obs, actions, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated)
        obs = next_obs
        step += envs.num_envs
        if agent.ready():
            agent.update(step)
            if timed_from is None and step >= warm:
                timed_from, t0 = step, time.perf_counter()
            elif timed_from is not None and time.perf_counter() - t0 >= seconds:
                return (time.perf_counter() - t0) / (step - timed_from)


def measure_startup() -> float:
    """Seconds of a run besides its training loop: a real 8-step run in a fresh process, timed
    from outside, minus the loop's own ``wall_time`` (imports, composing, building, saving)."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as root:
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "ablate_rl",
                "algo=ppo",
                "env=cartpole_balance",
                "steps=8",
                "eval.every=8",
                "eval.episodes=1",
                "algo.batch_size=8",  # one update of one 8-step batch (a run must update: config.check_updates)
                "algo.minibatch_size=8",
                f"run_root={root}",
                "study=startup",
            ],
            check=True,
            capture_output=True,
        )
        total = time.perf_counter() - t0
        (status,) = Path(root).glob(f"startup/*/{C.STATUS}")
        return max(total - float(json.loads(status.read_text())["wall_time"]), 0.0)


def calibrate(algos: list[str], envs: list[str], seconds: float = 20.0, progress=print) -> Rates:
    startup_s = measure_startup()
    progress(f"  start-up of a run: {startup_s:.1f} s")
    env_s = {}
    for env in dict.fromkeys([CALIBRATION_ENV, *envs]):
        env_s[env] = measure_env(env)
        progress(f"  env {env}: {env_s[env] * 1e3:.3f} ms per step")
    agent_s = {}
    for algo in algos:
        total = measure_agent(algo, seconds)
        agent_s[algo] = max(total - env_s[CALIBRATION_ENV], 0.0)
        progress(f"  agent {algo}: {agent_s[algo] * 1e3:.3f} ms per env step (besides the env)")
    cpu = cpu_info()
    source = (
        f"calibrated on {cpu['model']} (native bf16: {cpu['native_bf16']}) "
        f"on {time.strftime('%Y-%m-%d')}; python -m ablate_rl.tools.cost --calibrate to redo"
    )
    # evaluation acts deterministically with no updates: the env step dominates; 1.5x for acting
    return Rates(agent_s, env_s, {e: 1.5 * s for e, s in env_s.items()}, startup_s, source)


# -- estimates -----------------------------------------------------------------------------------
def makespan(durations: list[float], workers: int) -> float:
    """Wall time of ``durations`` on ``workers`` slots, longest job first (greedy)."""
    if not durations:
        return 0.0
    slots = [0.0] * max(1, min(workers, len(durations)))
    for d in sorted(durations, reverse=True):
        heapq.heapreplace(slots, slots[0] + d)
    return max(slots)


@dataclass
class Estimate:
    seconds: list[float]  # per run still to train
    skipped: int  # runs already finished (or shared)
    rates: Rates
    uncalibrated: list[str] = field(default_factory=list)  # tasks costed at the slowest calibrated rate

    @property
    def core_hours(self) -> float:
        return sum(self.seconds) / 3600

    def text(self, launcher: str, workers: int, cores_per_node: int = 32) -> str:
        n = len(self.seconds)
        head = (
            f"cost: {n} runs to train ({self.skipped} already done), {self.core_hours:.1f} core-hours, "
            f"longest run {duration(max(self.seconds, default=0))}; rates: {self.rates.source}"
        )
        if self.uncalibrated:
            head += (
                f"\n  no calibrated rate for {', '.join(self.uncalibrated)}: costed as the slowest "
                f"calibrated task, with {EPISODE_STEPS}-step evaluation episodes"
            )
        if launcher == "slurm":
            walls = ", ".join(
                f"{k} node{'s' if k > 1 else ''} x {cores_per_node} cores: "
                f"{duration(makespan(self.seconds, k * cores_per_node))}"
                for k in NODE_COUNTS
            )
            return f"{head}\n  wall-clock on SLURM (one core per run, queue waits not included): {walls}"
        return (
            f"{head}\n  wall-clock on {workers} local worker{'s' if workers > 1 else ''}: "
            f"{duration(makespan(self.seconds, workers))}"
        )


def estimate(jobs, rates: Rates | None = None) -> Estimate:
    """``jobs``: ``(run_config, state, steps_done)`` for each run of a plan."""
    rates = rates or load_rates()
    seconds, skipped = [], 0
    for run, state, done in jobs:
        if state in ("completed", "diverged"):
            skipped += 1
            continue
        full = run_seconds(rates, run)
        seconds.append(full * max(0.0, 1 - (done or 0) / max(run.steps, 1)))
    uncalibrated = sorted({str(run.env) for run, _, _ in jobs if rates.uncalibrated(str(run.env))})
    return Estimate(seconds, skipped, rates, uncalibrated)


def plan_cost(launch: Plan, rates: Rates | None = None, exclude: Collection[str] = frozenset()) -> Estimate:
    """The estimated cost of a plan's runs still to train; ``exclude``: job folder names that will
    not train (shared with another study's finished run, restored from the results store)."""
    return estimate(
        [
            (j.run, C.COMPLETED if j.dir.name in exclude else j.state, launch.steps_done(j))
            for j in launch.jobs
            if j.run is not None
        ],
        rates,
    )


def paper_studies() -> list[str]:
    """The studies of the paper (their files name its section), in the order the reproduction runs them."""
    return [s.name for s in catalog.paper(catalog.studies())]


def check(study_dir: Path, rates: Rates | None = None, since: float = 0.0) -> str:
    """The estimate against what the finished runs of ``study_dir`` took: per run, the training
    loop's estimated seconds (``run_seconds`` less the start-up) against its ``wall_time``, for
    runs trained here (this CPU model; not shared from another study) in float32, completed in one
    attempt that started after ``since`` (a Unix time). The start-up is not in ``status.json``; it
    is the calibrated one, measured as a real process by ``--calibrate``."""
    from ablate_rl.algos.precision import asks_bfloat16
    from ablate_rl.logger import read_json
    from ablate_rl.tools.evaluate import EvaluateError, load_config

    rates, model = rates or load_rates(), cpu_info()["model"]
    rows, left_out, flagged = [], 0, []
    for run_dir in sorted(p.parent for p in Path(study_dir).glob(f"*/{C.STATUS}")):
        status = read_json(run_dir / C.STATUS) or {}
        bad = mistyped(status)
        if bad:
            flagged.append(f"- {run_dir.name}: status.json {bad} (left out)")
            left_out += 1
            continue
        comparable = (
            status.get("state") == C.COMPLETED
            and status.get("attempts") == 1
            and not status.get("shared_from")
            and (status.get("cpu") or {}).get("model", model) == model
            and float(status.get("started") or 0) >= since
            and float(status.get("wall_time") or 0) > 0
        )
        try:
            run = load_config(run_dir) if comparable else None
        except EvaluateError as e:
            flagged.append(f"- {run_dir.name}: {e} (left out)")
            run = None
        if run is None or asks_bfloat16(run.algo):  # bfloat16 rates are not calibrated
            left_out += 1
            continue
        loop = run_seconds(rates, run) - rates.startup_s
        rows.append((run_dir.name, max(loop, 1e-9), float(status["wall_time"])))
    if not rows:
        return "\n".join(
            [f"{study_dir}: no run completed in one attempt after the given time ({left_out} left out)", *flagged]
        )
    est, real = sum(r[1] for r in rows), sum(r[2] for r in rows)
    lines = ["| run | estimated loop s | measured wall_time s | measured / estimated |", "|---|---:|---:|---:|"]
    lines += [f"| {name} | {e:.0f} | {m:.0f} | {m / e:.2f} |" for name, e, m in rows]
    lines.append(f"| **all {len(rows)}** | {est:.0f} | {real:.0f} | **{real / est:.2f}** |")
    return "\n".join(
        [
            *lines,
            "",
            f"{len(rows)} runs compared, {left_out} left out (not completed in one attempt here in float32, "
            f"shared, or started before the given time); start-up {rates.startup_s:.1f} s per run, "
            f"calibrated; rates: {rates.source}",
            *flagged,
        ]
    )


#: the status.json fields ``check`` reads, and the JSON types each may have (None: absent or null)
STATUS_TYPES = {
    "state": (str,),
    "attempts": (int,),
    "started": (int, float),
    "wall_time": (int, float),
    "cpu": (dict,),
    "shared_from": (str, dict, list),
}


def mistyped(status: dict) -> str | None:
    """Which field of a ``status.json`` has a type (or a non-finite number) ``check`` cannot use."""
    for key, types in STATUS_TYPES.items():
        value = status.get(key)
        if value is None:
            continue
        if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
            return f"field {key} is {value!r}, not of type {' or '.join(t.__name__ for t in types)}"
        if isinstance(value, float) and not math.isfinite(value):
            return f"field {key} is {value!r}, not a finite number"
    model = (status.get("cpu") or {}).get("model")
    if model is not None and not isinstance(model, str):
        return f"field cpu.model is {model!r}, not of type str"
    return None


def grid_table(
    studies=None, overrides: tuple[str, ...] = (), rates: Rates | None = None, cores_per_node: int = 32
) -> str:
    """Markdown: each study's runs (default: ``paper_studies``), the runs it shares with a study above
    it (same config hash: trained once), core-hours before and after sharing, and wall-clock on
    1/10/100 nodes."""
    studies = paper_studies() if studies is None else studies
    rates = rates or load_rates()
    seen: set[str] = set()
    head = (
        "| study | runs | shared with a study above | core-hours | core-hours, shared runs once | "
        + " | ".join(f"wall-clock, {k} node{'s' if k > 1 else ''}" for k in NODE_COUNTS)
        + " |"
    )
    lines = [head, "|" + "---|" * (5 + len(NODE_COUNTS))]
    total_all = total_once = 0.0
    every = []
    for study in studies:
        launch = plan([f"sweep={study}", *overrides], multirun=True)
        all_s, once_s = [], []
        for job in launch.jobs:
            r = job.run
            assert r is not None, "a planned job has its config"
            secs = run_seconds(rates, r)
            all_s.append(secs)
            if job.identity not in seen:
                seen.add(job.identity)
                once_s.append(secs)
        every += once_s
        total_all, total_once = total_all + sum(all_s), total_once + sum(once_s)
        walls = " | ".join(f"{makespan(once_s, k * cores_per_node) / 3600:.1f} h" for k in NODE_COUNTS)
        lines.append(
            f"| {study} | {len(all_s)} | {len(all_s) - len(once_s)} | {sum(all_s) / 3600:.1f} | "
            f"{sum(once_s) / 3600:.1f} | {walls} |"
        )
    walls = " | ".join(f"{makespan(every, k * cores_per_node) / 3600:.1f} h" for k in NODE_COUNTS)
    lines.append(f"| **all** | | | **{total_all / 3600:.1f}** | **{total_once / 3600:.1f}** | {walls} |")
    return "\n".join(lines) + f"\n\nRates: {rates.source}. Nodes of {cores_per_node} cores, one core per run.\n"


@quiet_on_closed_pipe
def main(argv: list[str] | None = None) -> int:
    from ablate_rl.algos import registry
    from ablate_rl.envs import TASKS

    p = argparse.ArgumentParser(prog=prog_name("tools.cost"), description=__doc__.splitlines()[0])
    p.add_argument("--calibrate", action="store_true", help="measure this machine's rates and cache them")
    algos = sorted(registry.load())
    p.add_argument("--algos", nargs="+", default=algos, choices=algos)
    p.add_argument("--seconds", type=float, default=20.0, help="timed seconds per algorithm (default 20)")
    p.add_argument(
        "--grid",
        nargs="*",
        metavar="OVERRIDE",
        default=None,
        help="cost of every study of the paper (Markdown table), e.g. --grid budget=reduced",
    )
    p.add_argument(
        "--check",
        type=Path,
        metavar="STUDY_DIR",
        help="the estimate against the measured wall time of a study's finished runs (Markdown table)",
    )
    p.add_argument("--since", type=float, default=0.0, help="with --check: runs started after this Unix time")
    args = p.parse_args(argv)
    if args.check is not None:
        print(check(args.check, since=args.since))
        return 0
    if args.grid is not None:
        print(grid_table(overrides=tuple(args.grid)))
        return 0
    if args.calibrate:
        print(f"calibrating on {cpu_info()['model']} (one core; other load on the machine skews this)")
        rates = load_rates() if load_rates().agent_s else Rates()
        new = calibrate(args.algos, sorted(TASKS), args.seconds)
        rates.agent_s.update(new.agent_s)
        rates.env_s.update(new.env_s)
        rates.eval_env_s.update(new.eval_env_s)
        rates.startup_s, rates.source = new.startup_s, new.source
        print(f"wrote {save_rates(rates)}")
    rates = load_rates()
    print(f"rates ({rates.source}):")
    for algo in algos:
        per_run = rates.run_seconds(algo, CALIBRATION_ENV, 1_000_000, 10_000, 10)
        print(
            f"  {algo}: one 1M-step {CALIBRATION_ENV} run with 10-episode evals every 10k steps = "
            f"{per_run / 3600:.2f} core-hours"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
