"""``python -m ablate_rl [overrides] [-m] [--dry-run]``: compose -> validate -> run (or sweep).

Accepts ``-m``/``--multirun`` anywhere (Hydra's own parser wants it first), checks
every job of the launch before any starts, and leaves the rest to ``@hydra.main``.
"""

from __future__ import annotations

import os
import sys

MULTIRUN_FLAGS = ("-m", "--multirun")


DRY_RUN = "--dry-run"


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
    from ablate_rl.versions import BrokenInstall, check_simulator

    try:
        check_simulator()
    except BrokenInstall as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    dry_run = DRY_RUN in argv
    argv, multirun = normalize_argv([a for a in argv if a != DRY_RUN])
    check_install()
    launch = None
    if dry_run and not is_plain(argv):
        print(f"error: {DRY_RUN} takes only overrides (and -m)", file=sys.stderr)
        sys.exit(2)
    if is_plain(argv):
        from ablate_rl.config import ConfigError
        from ablate_rl.contract import FINAL_STATES
        from ablate_rl.precision import check_launch
        from ablate_rl.study import plan

        overrides = [a for a in argv if a not in MULTIRUN_FLAGS]
        try:
            launch = plan(overrides, multirun)
        except ConfigError as e:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
        for warning in launch.warnings:
            print(f"warning: {warning}", file=sys.stderr)
        if multirun or dry_run:
            from ablate_rl.share import share

            shared = share(launch.jobs, launch.root.parent, launch.study, dry_run=True)
            to_train = [
                j.run
                for j in launch.jobs
                if j.run is not None and j.state not in FINAL_STATES and j.dir.name not in shared
            ]
            try:
                for warning in check_launch(to_train, launch.launcher, dry_run):
                    print(f"warning: {warning}", file=sys.stderr)
            except ConfigError as e:
                print(f"error: {e}", file=sys.stderr)
                sys.exit(2)
            if not dry_run:
                shared = share(launch.jobs, launch.root.parent, launch.study)
            print(
                launch.summary()
                + (
                    f"; {len(shared)} of them {'would be' if dry_run else 'are'} shared with "
                    f"finished runs of other studies (not trained again)"
                    if shared
                    else ""
                )
            )
            print(launch.cost(exclude=set(shared)).text(launch.launcher, launch.workers), flush=True)
        if dry_run:
            print("dry run: nothing was started")
            return
        if multirun:
            launch.write_study_json(shared)
    if multirun:  # the local launcher's workers stop if this process dies (loop.follow_launcher)
        os.environ["ABLATE_RL_LAUNCHER_PID"] = str(os.getpid())
    from ablate_rl.app import hydra_main

    sys.argv = [sys.argv[0]] + argv
    hydra_main()
    if launch is not None and multirun:
        failed = launch.counts().get("failed", 0)
        if failed:  # the study went on with its other runs; the launch as a whole did not succeed
            print(
                f"error: {failed} of {len(launch.jobs)} runs of study {launch.study} failed "
                f"(their status.json and run.log say why; relaunch to retry them)",
                file=sys.stderr,
            )
            sys.exit(1)


if __name__ == "__main__":
    main()
