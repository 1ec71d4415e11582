"""``python -m ablate_rl.tools.tune NAME --param KEY=SPACE ... -- ARM_OVERRIDES``: tune one arm with Optuna.

Each trial is one multirun of the arm with the sampled values over ``--seeds`` seeds,
through the project's own launcher (``--launcher local|slurm|basic``), into
``runs/tune_NAME/`` (the run folders are named by their overrides, so a trial that is
launched again resumes or skips its runs). Its objective is the mean or IQM over the
seeds of each run's final evaluation (the last ``eval.csv`` row; a diverged run scores
``DIVERGED_SCORE``, a failed run fails the trial). While a trial runs, the mean over its
seeds at each evaluation step they have all reached is reported to the pruner; a pruned
trial's launcher is stopped (its runs checkpoint and say ``interrupted``).

Optuna keeps the study in sqlite (``runs/tune_NAME/optuna.db``): a tuner that is killed
and started again with the same command continues, re-running the trials the kill left
unfinished (their runs resume from their checkpoints) until ``--trials`` have finished.
After every trial the best values so far are written as an override file,
``user_conf/tuned/NAME.yaml`` in the working directory (the user's config folder, ``catalog.USER_CONF``,
never the installed package), that a study launched from there selects per arm with ``+tuned=NAME``.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ablate_rl.cli import prog_name
from ablate_rl.config.catalog import USER_CONF
from ablate_rl.launch.study import plan
from ablate_rl.logger import atomic_write_text, read_json
from ablate_rl.run.config import ConfigError
from ablate_rl.run.status import is_stale, slurm_jobs

DIVERGED_SCORE = 0.0  # the lowest DMC return: a setting that diverges is as bad as one that does nothing
SEED_OFFSET = 1000  # tuning seeds never coincide with a study's seeds 0, 1, ...


class TuneError(RuntimeError):
    """Bad input or a tuner that cannot go on; one line."""


@dataclass
class Param:
    key: str
    kind: str  # float, log, int, choice
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def corner(self):
        """The space's first point: the first choice, or the low bound."""
        return self.extremes()[0]

    def extremes(self) -> list:
        """Every choice, or the two bounds: the values validation must accept before any trial."""
        if self.kind == "choice":
            return list(self.choices)
        assert self.low is not None and self.high is not None, "parse_param gives every numeric range its bounds"
        return [int(self.low), int(self.high)] if self.kind == "int" else [self.low, self.high]

    def sample(self, trial):
        if self.kind == "choice":
            return trial.suggest_categorical(self.key, list(self.choices))
        if self.kind == "int":
            return trial.suggest_int(self.key, int(self.low), int(self.high))
        return trial.suggest_float(self.key, self.low, self.high, log=self.kind == "log")


KINDS = ("float", "log", "int", "choice")


def parse_param(text: str) -> Param:
    """``algo.lr=log:1e-5:1e-3``, ``algo.clip=float:0.1:0.3``, ``algo.epochs=int:1:10``,
    ``algo.activation=choice:tanh,relu``."""
    key, _, space = text.partition("=")
    kind, _, bounds = space.partition(":")
    if not key or kind not in KINDS or not bounds:
        raise TuneError(
            f"--param {text!r} is not allowed: KEY=float:LOW:HIGH, KEY=log:LOW:HIGH, "
            f"KEY=int:LOW:HIGH or KEY=choice:A,B,..."
        )
    if kind == "choice":
        choices = tuple(c.strip() for c in bounds.split(","))
        if not all(choices):
            raise TuneError(f"--param {text!r} is not allowed: KEY=choice:A,B,... with no empty choice")
        return Param(key, kind, choices=choices)
    try:
        low, high = (float(b) for b in bounds.split(":"))
    except ValueError:
        raise TuneError(f"--param {text!r}: the bounds must be two numbers LOW:HIGH") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise TuneError(f"--param {text!r}: the bounds must be finite numbers")
    if kind == "int" and not (low.is_integer() and high.is_integer()):
        raise TuneError(f"--param {text!r}: the bounds of an int space must be whole numbers")
    if not low < high or (kind == "log" and low <= 0):
        raise TuneError(f"--param {text!r}: needs LOW < HIGH" + (" and LOW > 0 (log)" if kind == "log" else ""))
    return Param(key, kind, low, high)


def override(key: str, value) -> str:
    return f"{key}={value!r}" if isinstance(value, float) else f"{key}={value}"


@dataclass
class Tuner:
    name: str
    params: list[Param]
    arm: list[str]  # the arm's overrides, e.g. algo=ppo adaptive=[lrs] env=cartpole_balance
    seeds: int
    objective: str  # mean or iqm
    launcher: str
    out: Path
    poll_s: float = 2.0

    @property
    def study(self) -> str:
        return f"tune_{self.name}"

    def trial_overrides(self, values: dict) -> list[str]:
        seeds = ",".join(str(SEED_OFFSET + i) for i in range(self.seeds))
        launcher = [] if self.launcher == "basic" else [f"hydra/launcher={self.launcher}"]
        return [
            *self.arm,
            *(override(k, v) for k, v in values.items()),
            f"study={self.study}",
            f"seed={seeds}",
            *launcher,
        ]

    def plan(self, values: dict):

        try:
            return plan(self.trial_overrides(values), multirun=True)
        except ConfigError as e:
            raise TuneError(f"a trial's config is invalid: {e}") from None

    def check_space(self):
        """Plan the space's corner, then each other extreme of each parameter (the rest at the
        corner), so that a bound no trial could run with is refused before any trial trains; returns
        the corner's launch."""
        corner = {p.key: p.corner() for p in self.params}
        launch = self.plan(corner)
        for p in self.params:
            for value in p.extremes()[1:]:
                try:
                    self.plan({**corner, p.key: value})
                except TuneError as e:
                    raise TuneError(f"--param {p.key}: the value {value!r} of its space is refused: {e}") from None
        return launch

    # -- one trial ----------------------------------------------------------------
    def run_trial(self, trial) -> float:
        import optuna

        values = {p.key: p.sample(trial) for p in self.params}
        launch = self.plan(values)
        trial.set_user_attr("runs", [str(j.dir) for j in launch.jobs])
        wait_for_runs(launch.jobs)
        cmd = [sys.executable, "-m", "ablate_rl", "-m", *self.trial_overrides(values)]
        log = open(launch.root / f"trial_{trial.number}.log", "a")
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=die_with(os.getpid())
        )
        reported: set[int] = set()
        try:
            while proc.poll() is None:
                for step, value in self.intermediate(launch.jobs):
                    if step not in reported:
                        reported.add(step)
                        trial.report(value, step)
                        if trial.should_prune():
                            self.stop(proc, launch.jobs)
                            raise optuna.TrialPruned(f"pruned at step {step} (mean over seeds {value:.1f})")
                time.sleep(self.poll_s)
        except BaseException as e:  # a pruned trial, or the tuner itself is stopped: stop its runs too
            if isinstance(e, KeyboardInterrupt):
                trial.set_user_attr("interrupted", True)  # the next start queues it again
            self.stop(proc, launch.jobs)
            raise
        finally:
            log.close()
        scores = self.final_scores(launch.jobs)
        trial.set_user_attr("scores", scores)
        return self.aggregate(scores)

    def aggregate(self, scores: list[float]) -> float:
        from ablate_rl.analysis.aggregate import iqm  # deferred: pandas, for the trials' scores only

        return float(iqm(np.asarray(scores)) if self.objective == "iqm" else np.mean(scores))

    def stop(self, proc: subprocess.Popen, jobs) -> None:
        """SIGTERM the trial's launcher group: every run checkpoints and says interrupted.
        Under SLURM its jobs are cancelled too (``scancel`` sends them SIGTERM first)."""
        if self.launcher == "slurm" and shutil.which("scancel"):
            ids = {
                str(s.get("slurm_array_job_id") or s.get("slurm_job_id"))
                for s in (read_json(j.dir / "status.json") or {} for j in jobs)
                if s.get("slurm_job_id")
            }
            if ids:
                subprocess.run(["scancel", *sorted(ids)], capture_output=True, timeout=60)
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            try:
                proc.wait(timeout=120)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()

    @staticmethod
    def intermediate(jobs) -> list[tuple[int, float]]:
        """(eval step, mean over seeds) for each step every seed has evaluated."""
        import pandas as pd

        frames = []
        for job in jobs:
            column = eval_column(job.dir)
            if column is None:
                return []
            frames.append(column)
        both = pd.concat(frames, axis=1, join="inner").dropna()
        return [(int(s), float(row.mean())) for s, row in both.iterrows()]

    @staticmethod
    def final_scores(jobs) -> list[float]:

        scores = []
        for job in jobs:
            status = read_json(job.dir / "status.json") or {}
            state = status.get("state", "never started")
            if state == "diverged":
                scores.append(DIVERGED_SCORE)
            elif state == "completed":
                column = eval_column(job.dir)
                if column is None or not len(column) or not math.isfinite(column.iloc[-1]):
                    raise RuntimeError(f"run {job.dir} is completed, but its eval.csv has no final return_mean")
                scores.append(float(column.iloc[-1]))
            else:
                raise RuntimeError(f"run {job.dir} is {state}: {status.get('error') or 'see its run.log'}")
        return scores

    # -- the study ----------------------------------------------------------------
    def optuna_study(self, storage: str, sampler_seed: int, pruner: str):
        import optuna

        pruners = {
            "median": optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=1),
            "none": optuna.pruners.NopPruner(),
        }
        return optuna.create_study(
            study_name=self.study,
            storage=storage,
            load_if_exists=True,
            direction="maximize",
            sampler=optuna.samplers.TPESampler(seed=sampler_seed),
            pruner=pruners[pruner],
        )

    def write_best(self, study) -> Path | None:
        import optuna

        done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        if not done:
            return None
        best = study.best_trial
        nested: dict = {}
        for key, value in best.params.items():
            *parents, leaf = key.split(".")
            node = nested
            for p in parents:
                node = node.setdefault(p, {})
            node[leaf] = yaml.safe_load(value) if isinstance(value, str) else value
        header = (
            f"# @package _global_\n"
            f"# Tuned by python -m ablate_rl.tools.tune {self.name}: best of {len(done)} finished trials "
            f"(trial {best.number}),\n# {self.objective} over {self.seeds} seeds of the final "
            f"evaluation = {best.value:.2f} (scores {best.user_attrs.get('scores')}).\n"
            f"# Arm: {' '.join(self.arm) or '(defaults)'}\n"
            f"# Use it for this arm of a study: python -m ablate_rl -m ... +tuned={self.name}\n"
        )

        try:
            self.out.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(self.out, header + yaml.safe_dump(nested, sort_keys=True))
        except OSError as e:  # a full disk: the previous file is intact, no temporary file is left
            raise TuneError(f"cannot write {self.out}: {e.strerror or e}") from None
        return self.out


def eval_column(run_dir: Path):
    """``return_mean`` of a run's eval.csv indexed by finite whole steps, or ``None`` when the file is
    missing, no regular file, not UTF-8 or malformed (a bad file fails its trial, not the tuner)."""
    from ablate_rl.analysis.csvlog import read_logs  # deferred: pandas

    frame, issues, headers = read_logs([run_dir / "eval.csv"])
    if "step" not in headers[0] or "return_mean" not in headers[0] or not len(frame):
        return None
    steps = frame["step"].to_numpy(dtype=float)
    if not np.isfinite(steps).all() or (steps != np.round(steps)).any():
        return None
    return frame.assign(step=steps.astype(int)).set_index("step")["return_mean"].astype(float)


def wait_for_runs(jobs, poll_s: float = 2.0) -> None:
    """Before a trial (re)launches its runs: wait while a live process of an earlier launch
    still writes one of them (a relaunch would find it locked)."""
    import socket

    host, said = socket.gethostname(), False
    while True:
        squeue = slurm_jobs()
        statuses = [(j.dir, read_json(j.dir / "status.json") or {}) for j in jobs]
        busy = [
            d
            for d, s in statuses
            if s.get("state") == "running"
            and not is_stale(s, host, squeue)
            and (s.get("host") == host or (s.get("slurm_job_id") and squeue is not None))
        ]
        if not busy:
            return
        if not said:
            print(f"waiting for {len(busy)} run(s) of an earlier launch to stop, e.g. {busy[0]}", flush=True)
            said = True
        time.sleep(poll_s)


def die_with(tuner: int):
    """For the trial's launcher (``preexec_fn``): SIGTERM when the tuner ``tuner`` dies, even by
    SIGKILL (Linux), so its runs stop (``stopping.STOP_GRACE_S``, at once inside a long update) and say
    interrupted instead of training on unwatched; a tuner that died before the signal was armed
    is noticed too."""

    def arm() -> None:
        import ctypes

        try:
            ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            return
        if os.getppid() != tuner:  # gone between the fork and prctl
            os.kill(os.getpid(), signal.SIGTERM)

    return arm


def terminate_as_interrupt(signum, frame):
    raise KeyboardInterrupt(f"stopped by {signal.Signals(signum).name}")


def interrupted(trial) -> bool:
    """A trial that a kill (RUNNING left behind) or a stop (FAIL, marked) cut short."""
    import optuna

    states = optuna.trial.TrialState
    return trial.state == states.RUNNING or (trial.state == states.FAIL and trial.user_attrs.get("interrupted"))


def requeue_unfinished(study) -> int:
    """Queue the trials a killed or stopped tuner left unfinished again, with the same values
    (their runs resume from their checkpoints); one tuner per study (``tune.lock``)."""
    import optuna

    done = {t.user_attrs.get("requeued_from") for t in study.trials}
    stale = [t for t in study.trials if interrupted(t) and t.number not in done]
    for t in stale:
        if t.state == optuna.trial.TrialState.RUNNING:
            study._storage.set_trial_user_attr(t._trial_id, "interrupted", True)
            study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
        study.enqueue_trial(t.params, user_attrs={"requeued_from": t.number}, skip_if_exists=False)
    return len(stale)


def finished(study) -> int:
    """Trials that count towards ``--trials``: complete, pruned, or failed by themselves."""
    import optuna

    states = optuna.trial.TrialState
    return sum(
        t.state in (states.COMPLETE, states.PRUNED) or (t.state == states.FAIL and not interrupted(t))
        for t in study.trials
    )


def parse(argv: list[str] | None) -> argparse.Namespace:
    argv = list(sys.argv[1:] if argv is None else argv)
    arm = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(
        prog=prog_name("tools.tune"),
        description=__doc__.splitlines()[0],
        epilog="Everything after -- is the arm's overrides, passed to every trial.",
    )
    p.add_argument("name", help="names the tuning study (runs/tune_NAME/) and the override file")
    p.add_argument("--param", action="append", required=True, help="KEY=float|log|int:LOW:HIGH or KEY=choice:A,B")
    p.add_argument("--trials", type=int, default=20, help="finished (complete, pruned or failed) trials to reach")
    p.add_argument("--seeds", type=int, default=3, help="seeds per trial")
    p.add_argument("--objective", choices=("mean", "iqm"), default="iqm", help="over the seeds' final scores")
    p.add_argument("--launcher", choices=("local", "slurm", "basic"), default="local")
    p.add_argument("--pruner", choices=("median", "none"), default="median")
    p.add_argument("--sampler-seed", type=int, default=0)
    p.add_argument("--run-root", default="runs", help="where runs/tune_NAME/ goes (default runs)")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="the override file (default user_conf/tuned/NAME.yaml of the working directory)",
    )
    args = p.parse_args(argv)
    args.arm = arm
    if args.trials < 1 or args.seeds < 1:
        p.error("--trials and --seeds must be whole numbers >= 1")
    if not args.name.replace("_", "").replace("-", "").isalnum():
        p.error(f"name {args.name!r} is not allowed: letters, digits, - and _")
    return args


def check_out(out: Path) -> None:
    """Before any trial trains: the override file can be written where it is asked for."""
    if os.path.lexists(out) and not out.is_file():
        raise TuneError(f"--out {out} is not a regular file (a folder?); name the .yaml file to write")
    folder = out.absolute().parent
    while not os.path.lexists(folder):  # the folders to be made are made inside the nearest existing one
        folder = folder.parent
    if not folder.is_dir():
        raise TuneError(f"--out {out}: {folder} is in the way (not a folder)")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise TuneError(f"--out {out}: cannot write into {folder} (permission denied)")


def tuned_path(name: str) -> Path:
    """Where ``+tuned=NAME`` finds its file: the user's config folder of the working directory."""
    return USER_CONF / "tuned" / f"{name}.yaml"


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    try:
        import optuna
    except ImportError:
        print("error: tuning needs optuna, which is not installed: pip install -e '.[tune]'", file=sys.stderr)
        return 1
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        params = [parse_param(t) for t in args.param]
        tuner = Tuner(
            args.name,
            params,
            [*args.arm, f"run_root={args.run_root}"],
            args.seeds,
            args.objective,
            args.launcher,
            args.out or tuned_path(args.name),
        )
        launch = tuner.check_space()  # the arm and the space's extremes compose and validate before any trial
        check_out(tuner.out)
    except TuneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    launch.root.mkdir(parents=True, exist_ok=True)
    from filelock import FileLock, Timeout

    lock = FileLock(launch.root / "tune.lock")
    try:
        lock.acquire(timeout=0)
    except Timeout:
        print(
            f"error: another tuner is running {launch.root} (lock {launch.root / 'tune.lock'} is held)", file=sys.stderr
        )
        return 3
    signal.signal(signal.SIGTERM, terminate_as_interrupt)  # stop the trial's runs on the way out
    storage = f"sqlite:///{(launch.root / 'optuna.db').resolve()}"
    study = tuner.optuna_study(storage, args.sampler_seed, args.pruner)
    requeued = requeue_unfinished(study)
    print(
        f"tune {args.name}: {finished(study)}/{args.trials} trials finished, {requeued} requeued; storage {storage}",
        flush=True,
    )

    def after(study, trial):
        try:
            path = tuner.write_best(study)
        except TuneError as e:  # said, and tried again after the next trial
            print(f"warning: {e}", file=sys.stderr, flush=True)
            path = None
        value = (
            "pruned"
            if trial.state == optuna.trial.TrialState.PRUNED
            else f"{trial.value:.2f}"
            if trial.value is not None
            else trial.state.name.lower()
        )
        print(
            f"trial {trial.number} {trial.params}: {value}" + (f"; best so far -> {path}" if path else ""), flush=True
        )
        if finished(study) >= args.trials:
            study.stop()

    remaining = args.trials - finished(study)
    if remaining > 0:
        try:
            study.optimize(tuner.run_trial, n_trials=None, callbacks=[after], catch=(RuntimeError,))
        except KeyboardInterrupt as e:
            print(f"tune {args.name}: {e or 'interrupted'}; start the same command again to continue", file=sys.stderr)
            return 130
    try:
        path = tuner.write_best(study)
    except TuneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if path is None:
        print("error: no trial completed; nothing to write", file=sys.stderr)
        return 1
    best = study.best_trial
    here = path.resolve() == tuned_path(path.stem).resolve()
    use = (
        f"; a study launched from here selects it with +tuned={path.stem}"
        if here
        else " (copy it into user_conf/tuned/ of the launch's working directory to select it with +tuned=...)"
    )
    print(
        f"best: trial {best.number} {best.params} = {best.value:.2f} ({args.objective} over {args.seeds} "
        f"seeds)\nwrote {path}{use}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
