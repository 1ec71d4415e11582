"""One env-step loop and offline evaluation for every algorithm, with checkpoints.

The loop owns the run folder: it takes a lock, resumes from the newest intact
checkpoint (truncating the CSVs to the rows that checkpoint had seen), writes
``status.json`` on every change of state and catches divergence. Checkpoints are taken
at episode boundaries (all DMC episodes end together), where the envs' state is just
their episode counters, so a resumed run repeats the uninterrupted one exactly.
SIGTERM/SIGINT/SIGHUP/SIGUSR1 ask the loop to stop at the next boundary after a checkpoint
(state ``interrupted``; also when they come while the run is being built); when no boundary comes
within ``STOP_GRACE_S`` the run stops where it is, inside an update or an evaluation too (still
``interrupted``: the last checkpoint resumes); a second SIGINT stops at once; SIGUSR2 (SLURM time
limit or preemption, via submitit) does the same with ``USR2_GRACE_S``, then hands over to
submitit's requeue.
"""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from filelock import FileLock, Timeout

from ablate_rl import __version__, checkpoint
from ablate_rl import contract as C
from ablate_rl.algos.base import StopNow
from ablate_rl.build import Built, build, device_record
from ablate_rl.config import RunConfig
from ablate_rl.contract import config_hash
from ablate_rl.envs import VecEnv
from ablate_rl.logger import CSVLog, MetricMean, complete_rows, read_json, write_json
from ablate_rl.progress import ProgressLines, final_evaluation
from ablate_rl.schedule import Every, Until
from ablate_rl.sinks import open_sinks
from ablate_rl.versions import cpu_info, differences, library_versions


class Diverged(RuntimeError):
    def __init__(self, metric: str, step: int, value: float):
        super().__init__(f"{metric} is {value} at step {step}")
        self.metric, self.step = metric, step


class RunLocked(RuntimeError):
    """The folder is not this launch's to write (held by another process, or another config)."""


class VersionMismatch(RunLocked):
    """The run's checkpoint was written under other library versions: resuming would mix them."""


def attempt_history(previous: dict | None) -> list[dict]:
    """The attempts recorded in an earlier ``status.json`` (one made up from its top-level
    fields when it predates the history)."""
    if not previous:
        return []
    history = previous.get("history")
    if isinstance(history, list):
        return [h for h in history if isinstance(h, dict)]
    return [
        {
            "attempt": previous.get("attempts", 1),
            "version": previous.get("version"),
            "git_rev": previous.get("git_rev"),
            "versions": previous.get("versions"),
            "from_step": previous.get("resumed_from") or 0,
            "to_step": previous.get("step"),
            "state": previous.get("state"),
            "started": previous.get("started"),
            "host": previous.get("host"),
            "notes": [],
        }
    ]


def first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0]}" if text else type(e).__name__


def git_rev() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def evaluate(agent, envs: VecEnv, index: int) -> np.ndarray:
    """Returns of one deterministic episode per eval env; episode seeds depend on ``index``."""
    for env in envs.envs:
        env.episode = index
    obs = envs.reset()
    returns = np.zeros(envs.num_envs)
    done = np.zeros(envs.num_envs, bool)
    while not done.all():
        agent.stop_point()
        obs = envs.step(agent.act(obs, explore=False))
        returns += np.where(done, 0.0, envs.reward)
        done |= envs.terminated | envs.truncated
    envs.drain_returns()
    return returns


LAUNCHER_PID = "ABLATE_RL_LAUNCHER_PID"  # set by ``python -m ablate_rl -m`` for its workers


orphaned = threading.Event()


def follow_launcher(poll_s: float = 1.0) -> bool:
    """In a worker process of a local multirun: stop when the launcher that started it dies.

    Killing the launcher of a joblib multirun (``kill``, ``timeout``, a job manager) leaves
    its loky workers training on, holding their run locks. A daemon thread polls the
    parent pid and, once the launcher is gone, sends this process SIGTERM: the run
    checkpoints at its next episode boundary and says ``interrupted``, and relaunching
    the study resumes it. Only a direct child of the launcher watches (not the launcher
    itself under the basic launcher, not SLURM jobs). Returns whether it watches; once
    the launcher is gone ``orphaned`` is set, and the task exits the worker after its run.
    """
    launcher = os.environ.get(LAUNCHER_PID)
    if not launcher or os.getppid() != int(launcher):
        return False
    if any(t.name == "follow-launcher" for t in threading.enumerate()):
        return True  # a reused worker already watches

    def watch():
        while os.getppid() == int(launcher):
            time.sleep(poll_s)
        orphaned.set()
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="follow-launcher", daemon=True).start()
    return True


STOP_GRACE_S = 20.0  # after a signal: the wait for an episode boundary before stopping where the run is
USR2_GRACE_S = 60.0  # the same after submitit's SIGUSR2 (SLURM's time-limit warning comes earlier)


class StopRequest:
    """Turns termination signals into a flag the loop polls.

    SIGTERM, SIGINT, SIGHUP (the terminal closed) and SIGUSR1 stop the run at the next
    episode boundary, after a checkpoint; once ``grace_s`` seconds pass without one the stop is
    ``overdue`` and the run stops where it is (an update or evaluation polls it too); a second
    SIGINT stops at once. Entering it again while it is installed (the loop inside
    ``Run.execute``) keeps the first installation. SIGUSR2 is how submitit announces a SLURM
    time limit or preemption: its own handler (requeue, then exit) is kept and called after the
    boundary checkpoint, or once ``usr2_grace_s`` seconds pass without one.
    """

    SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGUSR1, signal.SIGUSR2)

    def __init__(self, grace_s: float | None = None, usr2_grace_s: float | None = None):
        self.requested: str | None = None
        self.grace_s = STOP_GRACE_S if grace_s is None else grace_s
        self.usr2_grace_s = USR2_GRACE_S if usr2_grace_s is None else usr2_grace_s
        self._previous: dict = {}
        self._deferred = None
        self._since = 0.0
        self._depth = 0

    def __enter__(self):
        self._depth += 1
        if self._depth > 1:
            return self
        for sig in self.SIGNALS:
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (e.g. a joblib thread backend)
                pass
        return self

    def _handle(self, signum, frame):
        if self.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        previous = self._previous.get(signum)
        if signum == signal.SIGUSR2 and callable(previous):
            self._deferred = (previous, signum, frame)
        self.requested, self._since = signal.Signals(signum).name, time.monotonic()

    @property
    def grace(self) -> float:
        return self.usr2_grace_s if self.requested == "SIGUSR2" else self.grace_s

    @property
    def overdue(self) -> bool:
        """A stop was asked for and no episode boundary came within its grace."""
        return self.requested is not None and time.monotonic() - self._since > self.grace

    def hand_over(self) -> None:
        """Run the deferred handler (submitit: requeue this job, then exit)."""
        if self._deferred is not None:
            handler, signum, frame = self._deferred
            self._deferred = None
            handler(signum, frame)

    def __exit__(self, *exc):
        self._depth -= 1
        if self._depth:
            return
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}


@dataclass
class Loop:
    """The training loop between two env steps: what a checkpoint saves and a resume restores,
    and when each periodic job is next due (``schedule``)."""

    obs: np.ndarray
    eval_log: CSVLog
    train_log: CSVLog
    every_eval: Every
    every_checkpoint: Every  # taken at the first episode boundary once due
    every_train_row: Every | None  # None: log.train_every=0, a row per update
    step: int = 0
    evals: int = 0
    wall_before: float = 0.0  # seconds trained by the earlier attempts
    train_returns: list[float] = field(default_factory=list)  # training episodes since the last eval
    mean: MetricMean = field(default_factory=MetricMean)  # the train-log interval being filled
    last_return: float = math.nan
    started: float = field(default_factory=time.time)

    def wall(self) -> float:
        return self.wall_before + time.time() - self.started


class Run:
    """A run folder and the training loop that fills it."""

    def __init__(self, run: RunConfig, run_dir: Path | str, progress: bool = False, lines: bool = False):
        """``progress``: a tqdm bar on stderr; ``lines``: progress lines instead (ablate_rl.progress)."""
        self.cfg, self.dir, self.progress = run, Path(run_dir), progress
        self.lines: ProgressLines | None = None
        self._want_lines = lines
        self.hash = config_hash(run)
        self.status: dict = {}
        self.stop = StopRequest()
        self.notes: list[str] = []  # what the resume had to fall back on, for the history

    # -- status -----------------------------------------------------------------
    def set_status(self, state: str, **fields) -> None:
        now = time.time()
        self.status.update(state=state, updated=now, **fields)
        if self.status.get("history"):
            self.status["history"][-1].update(to_step=self.status.get("step"), state=state)
        write_json(self.dir / C.STATUS, self.status)

    def _record_failure(self, state: str, **fields) -> None:
        """``set_status`` while an error propagates: a status that cannot be written (disk full)
        must not hide that error."""
        try:
            self.set_status(state, **fields)
        except OSError as e:
            print(
                f"warning: could not record state {state} in {self.dir / C.STATUS}: {first_line(e)}",
                file=sys.stderr,
                flush=True,
            )

    def _init_status(self, previous: dict | None, step: int) -> None:
        self.status = {
            "state": C.RUNNING,
            "step": step,
            "steps": self.cfg.steps,
            "wall_time": 0.0,
            "error": None,
            "diverged_metric": None,
            "config_hash": self.hash,
            "version": __version__,
            "git_rev": git_rev(),
            "versions": library_versions(),
            "cpu": cpu_info(),
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "slurm_job_id": os.environ.get("SLURM_JOB_ID"),
            "slurm_array_job_id": os.environ.get("SLURM_ARRAY_JOB_ID"),
            "slurm_array_task_id": os.environ.get("SLURM_ARRAY_TASK_ID"),
            "started": time.time(),
            "resumed_from": step if step else None,
            "attempts": int((previous or {}).get("attempts", 0)) + 1,
        }
        self.status["history"] = attempt_history(previous) + [
            {
                "attempt": self.status["attempts"],
                "version": __version__,
                "git_rev": self.status["git_rev"],
                "versions": self.status["versions"],
                "from_step": step,
                "to_step": step,
                "state": C.RUNNING,
                "started": self.status["started"],
                "host": self.status["host"],
                "notes": list(self.notes),
            }
        ]

    # -- entry ------------------------------------------------------------------
    def execute(self) -> str:
        """Train to completion (or interruption); returns the final state."""
        self.dir.mkdir(parents=True, exist_ok=True)
        lock = FileLock(self.dir / C.RUN_LOCK)
        try:
            lock.acquire(timeout=0)
        except Timeout:
            raise RunLocked(
                f"{self.dir} is being written by another process (lock {self.dir / C.RUN_LOCK} is held)"
            ) from None
        try:
            previous = read_json(self.dir / C.STATUS)
            if previous and previous.get("config_hash") not in (None, self.hash):
                raise RunLocked(
                    f"{self.dir} holds a run of a different configuration "
                    f"(config_hash {previous.get('config_hash')} != {self.hash}); "
                    f"choose another study name or remove the folder"
                )
            if previous and previous.get("state") == C.COMPLETED:
                checkpoint.remove(self.dir)  # left there when a kill came right after the final status
                return C.SKIPPED
            changed = differences(previous.get("versions"), library_versions()) if previous else []
            if changed and checkpoint.exists(self.dir):
                raise VersionMismatch(
                    f"{self.dir} was trained up to step {(previous or {}).get('step')} under other "
                    f"library versions ({', '.join(changed)}); resume it with those "
                    f"versions, or remove the folder to train it anew"
                )
            try:
                with self.stop:  # from here on: a signal while the run is built stops it at step 0
                    return self._train()
            except Exception as e:  # failures before the loop (build, env load, checkpoint) too
                if self.status.get("state") != C.FAILED:
                    if not self.status:
                        self._init_status(previous, 0)
                    self._record_failure(C.FAILED, error=first_line(e))
                raise
        finally:
            lock.release()

    def _train(self) -> str:
        cfg = self.cfg
        built: Built = build(cfg)
        envs, agent = built.envs, built.agent
        state = self._resume_state()
        if state is not None and state["config_hash"] != self.hash:
            raise RunLocked(f"{self.dir / C.CHECKPOINT} belongs to another configuration")
        loop = self._start(envs, agent, state)
        agent.watch_stop(lambda: self.stop.overdue)
        sinks = open_sinks(cfg, self.dir, loop.eval_log, loop.train_log)  # replays the rows kept, then follows
        self._init_status(read_json(self.dir / C.STATUS), loop.step)
        self.status["precision"] = agent.precision()
        self.status.update(device_record(agent.device))  # what device= resolved to (ablate_rl.build)
        self.status["history"][-1]["device"] = self.status["device"]
        self.set_status(C.RUNNING)
        until_trained = Until(cfg.steps)
        bar = self._progress_bar(loop.step)
        self.lines = self._progress_lines(loop.step)
        try:
            with self.stop as stop:
                while True:
                    if loop.every_eval(loop.step) or not until_trained(loop.step):  # at most one per step
                        self._evaluate(loop, agent, built.eval_envs)
                    if not until_trained(loop.step):
                        if loop.mean.updates:  # the last, partly filled logging interval
                            self._write_train_row(loop, agent, loop.mean.pop())
                        if self.lines is not None:
                            self.lines.report(loop.step)
                        break
                    if envs.at_episode_start and (loop.every_checkpoint(loop.step) or stop.requested):
                        self._checkpoint(agent, envs, loop)
                        if stop.requested:
                            return self._interrupt(loop, f"stopped by {stop.requested}; resume by relaunching")
                    if stop.overdue:  # no episode boundary in time: resume from the last checkpoint
                        return self._stop_where_it_is(loop)
                    if self._act(loop, envs, agent):
                        bar.update(loop.step - bar.n)
                    if agent.ready():
                        self._update(loop, agent)
                        bar.set_postfix(ret=f"{loop.last_return:.1f}", refresh=False)
                    if self.lines is not None and until_trained(loop.step) and self.lines.due(loop.step):
                        self.lines.report(loop.step)
        except StopNow:  # the stop came due inside an update or an evaluation
            return self._stop_where_it_is(loop)
        except Diverged as e:
            self.set_status(C.DIVERGED, step=loop.step, wall_time=loop.wall(), diverged_metric=e.metric, error=str(e))
            return C.DIVERGED
        except KeyboardInterrupt:  # a second SIGINT: stopped at once, the last checkpoint resumes
            self._record_failure(
                C.INTERRUPTED,
                step=loop.step,
                wall_time=loop.wall(),
                error=f"stopped at once by a second SIGINT; relaunch to resume from the last "
                f"checkpoint (step {self.status.get('checkpoint_step') or self.status.get('resumed_from') or 0})",
            )
            raise
        except SystemExit as e:  # submitit's requeue exits the process: the run will resume
            self.set_status(
                C.INTERRUPTED, step=loop.step, wall_time=loop.wall(), error=f"exited ({e.code}) to be requeued"
            )
            raise
        except BaseException as e:
            self._record_failure(C.FAILED, step=loop.step, wall_time=loop.wall(), error=first_line(e))
            raise
        finally:
            bar.close()
            loop.eval_log.close()
            loop.train_log.close()
            sinks.close()
        torch.save({"agent": agent.state_dict(), "config_hash": self.hash}, self.dir / f"{C.MODEL}.tmp")
        os.replace(self.dir / f"{C.MODEL}.tmp", self.dir / C.MODEL)
        self.set_status(C.COMPLETED, step=loop.step, wall_time=loop.wall())  # before the checkpoints go: a kill
        checkpoint.remove(self.dir)  # in between leaves them behind, never an unfinished run
        return C.COMPLETED

    # -- the loop's jobs ----------------------------------------------------------
    def _start(self, envs: VecEnv, agent, state: dict | None) -> Loop:
        """The loop at step 0, or where checkpoint ``state`` left it (agent and envs restored)."""
        cfg, started = self.cfg, time.time()
        train_every = cfg.log.train_every
        if state is None:
            eval_log, train_log = CSVLog(self.dir / C.EVAL_LOG), CSVLog(self.dir / C.TRAIN_LOG)
            return Loop(
                obs=envs.reset(),
                eval_log=eval_log,
                train_log=train_log,
                every_eval=Every(cfg.eval.every, next=0),
                every_checkpoint=Every.after(0, cfg.checkpoint.every),
                every_train_row=Every.after(0, train_every) if train_every else None,
                started=started,
            )
        agent.load_checkpoint_state(state["agent"])
        torch.set_rng_state(state["torch_rng"])
        saved = state["loop"]
        eval_log = CSVLog(self.dir / C.EVAL_LOG, resume_rows=saved["eval_rows"])
        train_log = CSVLog(self.dir / C.TRAIN_LOG, resume_rows=saved["train_rows"])
        mean = MetricMean()
        mean.__dict__.update(saved["metric_mean"])  # a partly filled logging interval continues where it was
        step = saved["step"]
        return Loop(
            obs=envs.load_state_dict(state["envs"]),
            eval_log=eval_log,
            train_log=train_log,
            every_eval=Every(cfg.eval.every, next=saved["next_eval"]),
            every_checkpoint=Every(cfg.checkpoint.every, next=saved["next_ckpt"]),
            every_train_row=Every.after(step, train_every) if train_every else None,
            step=step,
            evals=saved["evals"],
            wall_before=saved["wall_time"],
            train_returns=list(saved["train_returns"]),
            mean=mean,
            started=started,
        )

    def _evaluate(self, loop: Loop, agent, eval_envs: VecEnv) -> None:
        ret = evaluate(agent, eval_envs, loop.evals)
        loop.evals += 1
        loop.last_return = float(ret.mean())
        row = {
            "step": loop.step,
            "return_mean": loop.last_return,
            "return_std": float(ret.std()),
            "return_min": float(ret.min()),
            "return_max": float(ret.max()),
            "episodes": len(ret),
            "train_return": float(np.mean(loop.train_returns)) if loop.train_returns else math.nan,
            "wall_time": round(loop.wall(), 3),
        }
        loop.eval_log.write(row)
        if self.lines is not None:
            self.lines.evaluated(row)
        loop.train_returns = []
        if not agent.parameters_finite():
            raise Diverged("parameters", loop.step, math.nan)
        loop.every_eval.passed(loop.step)

    def _act(self, loop: Loop, envs: VecEnv, agent) -> bool:
        """One exploring step of every env; returns whether episodes ended."""
        actions = agent.act(loop.obs, explore=True)
        if not np.isfinite(actions).all():
            raise Diverged("action", loop.step, float(actions[~np.isfinite(actions)][0]))
        next_obs = envs.step(actions)
        agent.observe(loop.obs, actions, envs.reward, envs.next_obs_for_bootstrap(), envs.terminated, envs.truncated)
        loop.obs = next_obs
        loop.step += envs.num_envs
        if not envs.completed_returns:
            return False
        loop.train_returns.extend(envs.drain_returns())
        return True

    def _update(self, loop: Loop, agent) -> None:
        metrics = agent.update(loop.step)
        bad = [k for k, v in metrics.items() if math.isinf(v) or (math.isnan(v) and k in agent.MUST_BE_FINITE)]
        if bad:
            raise Diverged(bad[0], loop.step, metrics[bad[0]])
        if loop.every_train_row is None:  # log.train_every=0: a row per update
            self._write_train_row(loop, agent, metrics)
            return
        loop.mean.add(metrics)
        if loop.every_train_row(loop.step):
            self._write_train_row(loop, agent, loop.mean.pop())
            loop.every_train_row.advance()

    def _write_train_row(self, loop: Loop, agent, metrics: dict[str, float]) -> None:
        loop.train_log.write(
            {"step": loop.step, "update": agent.updates, "wall_time": round(loop.wall(), 3), **metrics}
        )

    def _stop_where_it_is(self, loop: Loop) -> str:
        last = self.status.get("checkpoint_step") or self.status.get("resumed_from") or 0
        return self._interrupt(
            loop,
            f"stopped by {self.stop.requested} where it was (no episode boundary within "
            f"{self.stop.grace:g} s); relaunch to resume from the last checkpoint (step {last})",
        )

    def _interrupt(self, loop: Loop, why: str) -> str:
        self.set_status(C.INTERRUPTED, step=loop.step, wall_time=loop.wall(), error=why)
        self.stop.hand_over()  # under submitit: requeue and exit
        return C.INTERRUPTED

    def _resume_state(self) -> dict | None:
        """The newest checkpoint whose rows the logs still hold; what was skipped is said on stderr
        and kept in the attempt's history."""
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                state = checkpoint.load(self.dir, accept=self._logs_hold)
            except checkpoint.Unusable as e:
                raise checkpoint.Unusable(
                    f"{e}; the logs lost rows the run had written, so it cannot "
                    f"resume: remove {self.dir} to train it anew"
                ) from None
        for w in caught:
            self.notes.append(str(w.message))
            print(f"warning: {w.message}", file=sys.stderr, flush=True)
        return state

    def _logs_hold(self, state: dict) -> str | None:
        """Why the CSV logs cannot continue from ``state`` (fewer complete rows than it saw)."""
        for name, key in ((C.EVAL_LOG, "eval_rows"), (C.TRAIN_LOG, "train_rows")):
            expected = state["loop"][key]
            rows = complete_rows(self.dir / name)
            if expected and rows is None:
                return f"{name} is missing, it had {expected} rows at step {state['loop']['step']}"
            if expected and rows < expected:
                return f"{name} has {rows} complete rows, it had {expected} at step {state['loop']['step']}"
        return None

    def _checkpoint(self, agent, envs: VecEnv, loop: Loop) -> None:
        loop.every_checkpoint.passed(loop.step)
        wall_time = loop.wall()
        checkpoint.save(
            self.dir,
            {
                "config_hash": self.hash,
                "agent": agent.checkpoint_state(),
                "torch_rng": torch.get_rng_state(),
                "envs": envs.state_dict(),
                "loop": {
                    "step": loop.step,
                    "evals": loop.evals,
                    "next_eval": loop.every_eval.next,
                    "next_ckpt": loop.every_checkpoint.next,
                    "eval_rows": loop.eval_log.rows,
                    "train_rows": loop.train_log.rows,
                    "wall_time": wall_time,
                    "train_returns": list(loop.train_returns),
                    "metric_mean": dict(vars(loop.mean)),
                },
            },
            loop.step,
        )
        self.set_status(C.RUNNING, step=loop.step, wall_time=wall_time, checkpoint_step=loop.step)

    def _progress_lines(self, step: int) -> ProgressLines | None:
        if not self._want_lines:
            return None
        return ProgressLines(
            name=f"{self.dir.parent.name}/{self.dir.name}",
            steps=self.cfg.steps,
            step=step,
            fraction=self.cfg.log.progress_fraction,
            minutes=self.cfg.log.progress_minutes,
            last_eval=final_evaluation(self.dir),  # a resumed run's newest kept evaluation
        )

    def _progress_bar(self, step: int):
        from tqdm import tqdm

        return tqdm(
            total=self.cfg.steps,
            initial=step,
            unit="step",
            unit_scale=True,
            dynamic_ncols=True,
            disable=not self.progress,
            desc=f"{self.cfg.algo.name}/{self.cfg.env}/s{self.cfg.seed}",
            file=sys.stderr,
            mininterval=1.0,
        )
