"""The Hydra task: the only module that touches ``HydraConfig``."""

from __future__ import annotations

import logging
import os
import signal
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from ablate_rl.config import contract as C
from ablate_rl.launch.study import CONF_DIR, load_stored, task_key  # also registers the ${job_dir:} resolver
from ablate_rl.run.config import ConfigError, RunConfig, validate
from ablate_rl.run.progress import evaluation_suffix
from ablate_rl.run.sinks import check_installed

load_stored()  # the algorithms' and techniques' config entries (Hydra's ConfigStore), before @hydra.main composes

#: the runs this process's launch planned and validated (``python -m ablate_rl``), by their task
#: overrides (``study.task_key``): a job Hydra runs in this process is not validated again; a worker
#: process (local or SLURM) validates the config it is given
PLANNED: dict[tuple[str, ...], RunConfig] = {}


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def hydra_main(cfg: DictConfig) -> str:
    import torch  # deferred, with the loop: training code that --cfg never runs (load_stored imports torch still)

    from ablate_rl.loop import Run
    from ablate_rl.run.runfolder import RunLocked
    from ablate_rl.run.stopping import follow_launcher, orphaned

    hc = HydraConfig.get()
    try:
        run = PLANNED.get(task_key(list(hc.overrides.task))) or validate(cfg)
        check_installed(run.log)  # where the run runs
    except ConfigError as e:  # a launch the planner did not see (Hydra flags): still one line
        print(f"error: {e}", file=sys.stderr, flush=True)
        sys.exit(2)
    follow_launcher()
    torch.set_num_threads(run.threads)
    interactive = sys.stderr.isatty() and hc.mode == RunMode.RUN
    bar = interactive if run.progress is None else run.progress
    lines = run.progress is None and not interactive  # SLURM, nohup, a pipe, a multirun's workers
    out = hc.runtime.output_dir
    try:
        state = Run(run, out, progress=bar, lines=lines).execute()
    except KeyboardInterrupt:  # a second Ctrl-C: status.json says interrupted; stop the launch
        print(
            f"error: run {out} stopped at once by a second SIGINT (status interrupted; relaunch to resume)",
            file=sys.stderr,
            flush=True,
        )
        sys.exit(130)
    except RunLocked as e:  # another launch owns the folder: leave it alone
        print(f"error: {e}", file=sys.stderr, flush=True)
        if hc.mode == RunMode.RUN:
            sys.exit(3)
        return "locked"
    except Exception as e:  # status.json says "failed"; a study goes on with its other runs
        logging.getLogger("ablate_rl.trace").exception("run failed")  # the traceback goes to run.log
        print(
            f"error: run {out} failed: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''} "
            f"(traceback in run.log)",
            file=sys.stderr,
            flush=True,
        )
        if hc.mode == RunMode.RUN:
            sys.exit(1)
        return "failed"
    print(f"[{state}] {out}{evaluation_suffix(out, state)}", flush=True)
    if state != C.INTERRUPTED and os.environ.get("SUBMITIT_EXECUTOR") == "slurm":
        # The run is over: a time-limit USR2 from now on would kill the exiting process (Python
        # restores the default action of handled signals at shutdown, not of ignored ones) and
        # SLURM would record the finished job FAILED.
        signal.signal(signal.SIGUSR2, signal.SIG_IGN)
    if orphaned.is_set():  # the launcher died: nobody will collect this worker
        os._exit(0)
    return state
