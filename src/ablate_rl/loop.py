"""One env-step loop and offline evaluation for every algorithm, with checkpoints.

The loop owns the run folder (``ablate_rl.run.runfolder``): it takes the lock, resumes from the newest
intact checkpoint (truncating the CSVs to the rows that checkpoint had seen), writes
``status.json`` on every change of state (``ablate_rl.run.provenance``: what an attempt records when it
starts) and catches divergence. Each iteration (``Run._steps``) does the jobs that are due, each a
named step: evaluate, checkpoint, act (and store the transitions), update, log. Checkpoints are
taken at episode boundaries (all DMC episodes end together), where the envs' state is just their
episode counters, so a resumed run repeats the uninterrupted one exactly. A signal stops the run
at the next boundary, or where it is once its grace passes (``ablate_rl.run.stopping``).
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ablate_rl.algos.base import StopNow
from ablate_rl.build import Built, build, device_record
from ablate_rl.config import contract as C
from ablate_rl.config.contract import config_hash
from ablate_rl.envs import VecEnv
from ablate_rl.logger import CSVLog, MetricMean, read_json, write_json
from ablate_rl.run import checkpoint
from ablate_rl.run.config import RunConfig
from ablate_rl.run.progress import ProgressLines, final_evaluation
from ablate_rl.run.provenance import starting_status
from ablate_rl.run.runfolder import locked, refuse_other_config, refuse_other_versions, resume_state
from ablate_rl.run.schedule import Every, Until
from ablate_rl.run.sinks import open_sinks
from ablate_rl.run.stopping import StopRequest


class Diverged(RuntimeError):
    def __init__(self, metric: str, step: int, value: float):
        super().__init__(f"{metric} is {value} at step {step}")
        self.metric, self.step = metric, step


def first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0]}" if text else type(e).__name__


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
        """``progress``: a tqdm bar on stderr; ``lines``: progress lines instead (ablate_rl.run.progress)."""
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
        self.status = starting_status(self.cfg.steps, self.hash, previous, step, self.notes)

    # -- entry ------------------------------------------------------------------
    def execute(self) -> str:
        """Train to completion (or interruption); returns the final state."""
        with locked(self.dir):
            previous = read_json(self.dir / C.STATUS)
            refuse_other_config(self.dir, self.hash, previous)
            if previous and previous.get("state") == C.COMPLETED:
                checkpoint.remove(self.dir)  # left there when a kill came right after the final status
                return C.SKIPPED
            refuse_other_versions(self.dir, previous)
            try:
                with self.stop:  # from here on: a signal while the run is built stops it at step 0
                    return self._train()
            except Exception as e:  # failures before the loop (build, env load, checkpoint) too
                if self.status.get("state") != C.FAILED:
                    if not self.status:
                        self._init_status(previous, 0)
                    self._record_failure(C.FAILED, error=first_line(e))
                raise

    def _train(self) -> str:
        built: Built = build(self.cfg)
        agent = built.agent
        loop = self._start(built.envs, agent, resume_state(self.dir, self.hash, self.notes))
        agent.watch_stop(lambda: self.stop.overdue)
        sinks = open_sinks(self.cfg, self.dir, loop.eval_log, loop.train_log)  # replays the rows kept, then follows
        self._init_status(read_json(self.dir / C.STATUS), loop.step)
        self.status["precision"] = agent.precision()
        self.status.update(device_record(agent.device))  # what device= resolved to (ablate_rl.build)
        self.status["history"][-1]["device"] = self.status["device"]
        self.set_status(C.RUNNING)
        bar = self._progress_bar(loop.step)
        self.lines = self._progress_lines(loop.step)
        try:
            with self.stop:
                stopped = self._steps(loop, built, bar)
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
        return stopped or self._complete(loop, agent)

    # -- the loop -----------------------------------------------------------------
    def _steps(self, loop: Loop, built: Built, bar) -> str | None:
        """Iterate until trained (None) or stopped by a signal (the state)."""
        envs, agent, stop, until_trained = built.envs, built.agent, self.stop, Until(self.cfg.steps)
        while True:
            if loop.every_eval(loop.step) or not until_trained(loop.step):  # at most one per step
                self._evaluate(loop, agent, built.eval_envs)
            if not until_trained(loop.step):
                self._log_the_rest(loop, agent)
                return None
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
        """One exploring step of every env, its transitions stored; returns whether episodes ended."""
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

    def _log_the_rest(self, loop: Loop, agent) -> None:
        """At the end of training: the last, partly filled logging interval and progress line."""
        if loop.mean.updates:
            self._write_train_row(loop, agent, loop.mean.pop())
        if self.lines is not None:
            self.lines.report(loop.step)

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

    # -- how it ends --------------------------------------------------------------
    def _complete(self, loop: Loop, agent) -> str:
        """The trained model saved, the run completed, its checkpoints removed."""
        torch.save({"agent": agent.state_dict(), "config_hash": self.hash}, self.dir / f"{C.MODEL}.tmp")
        os.replace(self.dir / f"{C.MODEL}.tmp", self.dir / C.MODEL)
        self.set_status(C.COMPLETED, step=loop.step, wall_time=loop.wall())  # before the checkpoints go: a kill
        checkpoint.remove(self.dir)  # in between leaves them behind, never an unfinished run
        return C.COMPLETED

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

    # -- progress -----------------------------------------------------------------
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
