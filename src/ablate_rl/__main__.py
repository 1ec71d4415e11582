"""``python -m ablate_rl [overrides] [-m] [--dry-run]``: compose -> validate -> run (or sweep).

Accepts ``-m``/``--multirun`` anywhere (Hydra's own parser wants it first), checks
every job of the launch before any starts, and leaves the rest to ``@hydra.main``.
"""

from __future__ import annotations

import os
import sys

from ablate_rl.cli import quiet_on_closed_pipe
from ablate_rl.run.progress import evaluation_suffix
from ablate_rl.run.stopping import LAUNCHER_PID

MULTIRUN_FLAGS = ("-m", "--multirun")
HELP_FLAGS = {"-h", "--help"}


DRY_RUN = "--dry-run"
RETRAIN_DAMAGED = "--retrain-damaged"  # a damaged run (record.DAMAGED) is moved aside and trained anew


def normalize_argv(argv: list[str]) -> tuple[list[str], bool]:
    """Move ``-m``/``--multirun`` to the front; returns (argv, multirun).

    ``+sweep=x`` is accepted for ``sweep=x`` (the ``sweep`` group is in the defaults list).
    """
    multirun = any(a in MULTIRUN_FLAGS for a in argv)
    rest = [a[1:] if a.startswith("+sweep=") else a for a in argv if a not in MULTIRUN_FLAGS]
    return (["-m"] + rest if multirun else rest), multirun


def is_plain(argv: list[str]) -> bool:
    """Only overrides (``key=value``, ``~key``) and -m: the case we pre-validate. Hydra flags pass
    straight through."""
    return all(a in MULTIRUN_FLAGS or (not a.startswith("-") and ("=" in a or a.startswith("~"))) for a in argv)


def check_install() -> None:
    """A simulator pair known not to work stops here, before any folder is made."""
    from ablate_rl.config.versions import BrokenInstall, check_simulator

    try:
        check_simulator()
    except BrokenInstall as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


def check_devices(to_train: list, launcher: str, dry_run: bool = False) -> list[str]:
    """Before a launch, over the runs it will train: ``device=cuda`` where torch sees no GPU fails
    here, in one line, before any job starts (a dry run only warns); SLURM's nodes may have the GPU
    this machine lacks. Torch is imported only when a run asks for cuda. Returns the warnings."""
    n = sum(r.device == "cuda" for r in to_train)
    if not n or launcher == "slurm":
        return []
    import torch

    if torch.cuda.is_available():  # only asked: the launcher itself holds no CUDA context
        return []
    from ablate_rl.build import resolve_device
    from ablate_rl.config.checks import ConfigError

    try:
        resolve_device("cuda")  # the refusal a run would meet at build, in its words
    except ConfigError as e:
        lacking = f"{e}; {n} of the {len(to_train)} runs to train ask for it: run them where torch sees a GPU"
        if not dry_run:
            raise ConfigError(lacking) from None
        return [f"{lacking}; launched here, this would fail before any run starts"]
    return []


@quiet_on_closed_pipe
def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if HELP_FLAGS & set(argv):  # torch-free: the groups, their options and the studies, then Hydra's flags
        from ablate_rl.tools.helptext import text

        print(text(), end="")
        return
    dry_run, retrain = DRY_RUN in argv, RETRAIN_DAMAGED in argv
    argv, multirun = normalize_argv([a for a in argv if a not in (DRY_RUN, RETRAIN_DAMAGED)])
    check_install()
    from ablate_rl.launch.study import load_or_exit  # deferred, as those below: --help reads no config

    load_or_exit()  # every plugin (ablate_rl.config.plugins), or one line naming the broken one
    launch = prepared = None
    if (dry_run or retrain) and not is_plain(argv):
        print(f"error: {DRY_RUN} and {RETRAIN_DAMAGED} take only overrides (and -m)", file=sys.stderr)
        sys.exit(2)
    if is_plain(argv):
        from ablate_rl.algos.precision import check_launch
        from ablate_rl.config.contract import FINAL_STATES
        from ablate_rl.launch.study import plan, prepare
        from ablate_rl.run.config import ConfigError
        from ablate_rl.run.sinks import check_installed
        from ablate_rl.tools.cost import plan_cost

        overrides = [a for a in argv if a not in MULTIRUN_FLAGS]
        try:
            launch = plan(overrides, multirun)
            launch.check_folders()  # a folder recording another run is never written into
            check_installed(*(j.run.log for j in launch.jobs if j.run is not None))  # the sinks they select
        except ConfigError as e:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
        for warning in launch.warnings:
            print(f"warning: {warning}", file=sys.stderr)
        if multirun or dry_run:
            prepared = prepare(launch, dry_run=dry_run, retrain_damaged=retrain)
            for job, why in prepared.damaged:
                print(
                    f"warning: {job.dir} is damaged ({why}): left as it is, not trained; relaunch with "
                    f"{RETRAIN_DAMAGED} to move it to {launch.root / '.damaged'}/ and train it anew",
                    file=sys.stderr,
                )
            for job, where in prepared.set_aside:
                print(f"warning: {job.dir} was damaged: {'moved to ' + str(where) if where else 'would be set aside'}")
            to_train = [
                j.run
                for j in launch.jobs
                if j.run is not None and prepared.launches(j.overrides) and j.state not in FINAL_STATES
            ]
            try:
                for warning in check_devices(to_train, launch.launcher, dry_run):
                    print(f"warning: {warning}", file=sys.stderr)
                for warning in check_launch(to_train, launch.launcher, dry_run):
                    print(f"warning: {warning}", file=sys.stderr)
            except ConfigError as e:
                print(f"error: {e}", file=sys.stderr)
                sys.exit(2)
            would = "would be" if dry_run else "are"
            print(
                launch.summary()
                + (
                    f"; {len(prepared.shared)} of them {would} shared with finished runs of other studies "
                    f"(not trained again)"
                    if prepared.shared
                    else ""
                )
                + (
                    f"; {len(prepared.restored)} of them {would} restored from the results store "
                    f"{launch.results / launch.budget} (not trained again)"
                    if prepared.restored
                    else ""
                )
            )
            idle = prepared.not_trained | {j.dir.name for j, _ in prepared.damaged}  # damaged: not trained either
            print(plan_cost(launch, exclude=idle).text(launch.launcher, launch.workers), flush=True)
        if dry_run:
            print("dry run: nothing was started")
            return
        if multirun:
            assert prepared is not None  # prepared above: a multirun that is not a dry run
            launch.write_study_json(prepared.shared, prepared.restored)
            for job in launch.jobs:  # not launched: Hydra would rewrite their .hydra/ and run.log
                if not prepared.launches(job.overrides):
                    print(f"[skipped] {job.dir} ({job.state}){evaluation_suffix(job.dir, job.state)}")
            argv += launch.hydra_overrides
        else:
            state = launch.jobs[0].state
            if state in FINAL_STATES:
                print(
                    f"[skipped] {launch.jobs[0].dir} is {state} already{evaluation_suffix(launch.jobs[0].dir, state)}"
                )
                return
            if state == "damaged":
                if not retrain:
                    print(
                        f"error: {launch.jobs[0].dir} is damaged ({launch.jobs[0].record().why}); relaunch "
                        f"with {RETRAIN_DAMAGED} to move it aside and train it anew",
                        file=sys.stderr,
                    )
                    sys.exit(1)
                launch.set_aside(launch.jobs[0])
    if multirun:  # the local launcher's workers stop if this process dies (stopping.follow_launcher)
        os.environ[LAUNCHER_PID] = str(os.getpid())
    from ablate_rl.config.hydra_compat import launching_only
    from ablate_rl.launch.app import PLANNED, hydra_main
    from ablate_rl.launch.study import task_key

    if launch is not None:  # validated by the planner: a job run in this process is not validated again
        PLANNED.update({task_key(j.overrides): j.run for j in launch.jobs if j.run is not None})
    sys.argv = [sys.argv[0]] + argv
    design_jobs = launch.launched_jobs() if launch is not None and multirun else None  # a random design's
    with launching_only(prepared.launches if prepared is not None else lambda job: True, design_jobs):
        hydra_main()  # the jobs that are done are not launched: Hydra would rewrite their .hydra/ and run.log
    if launch is not None and multirun:
        c = launch.counts()
        failed, damaged = c.get("failed", 0), c.get("damaged", 0)
        held = c.get("running", 0) + c.get("new", 0)  # launched, yet still running or not started: refused
        if failed or damaged or held:  # the study went on with its other runs; the launch did not succeed
            print(
                f"error: {failed + damaged + held} of {len(launch.jobs)} runs of study {launch.study} are not "
                f"finished: {failed} failed, {damaged} damaged, {held} refused (held by another process) "
                f"(status.json, run.log and the lines above say why; relaunch to retry them)",
                file=sys.stderr,
            )
            sys.exit(1)


if __name__ == "__main__":
    main()
