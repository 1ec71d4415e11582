"""Optional live sinks (TensorBoard, W&B offline) fed from the very rows the CSVs get.

The CSVs stay the record of truth; a sink is a view of them. A resumed run truncates its
CSVs to the rows its checkpoint had seen and rewrites the rest identically, so a sink
that kept what it had received before the kill would hold the rows written between the
checkpoint and the kill twice. Instead a sink starts empty on every (re)start: it
deletes what it wrote before, replays the rows the CSVs kept, then follows each new
row. Each point is then held exactly once, in the files themselves, whatever reader
looks at them. Non-finite values stay in the CSVs only.

Scalars are named ``eval/<column>`` and ``train/<column>`` at ``global_step = step``
(env steps); ``step`` is the x axis, not a scalar. TensorBoard writes to
``<run>/tensorboard/`` (``tensorboard --logdir runs/<study>`` shows every run under its
folder name, i.e. arm and seed); W&B writes an offline run to ``<run>/wandb/``, grouped by
study and tagged by arm and seed, for ``wandb sync`` once the run is over.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import shutil
from pathlib import Path

from ablate_rl.config.checks import ConfigError
from ablate_rl.config.contract import config_hash
from ablate_rl.run.config import to_dict
from ablate_rl.run.status import arm_from_dirname

EXTRAS = {"tensorboard": "tensorboard", "wandb": "wandb"}  # log.<key> -> the module it needs


def check_installed(*logs) -> None:
    """A sink selected by any of ``logs`` (runs' ``config.LogConfig``) whose package is missing fails
    in one line. Checked where runs are launched (``python -m ablate_rl``, before any job starts, and
    in the process that runs each), not when a config is read: a tool reading a finished run's config
    needs no sink."""
    for key, module in EXTRAS.items():
        if any(getattr(log, key) for log in logs) and importlib.util.find_spec(module) is None:
            raise ConfigError(
                f"log.{key}=true needs the {module} package, which is not installed: "
                f"pip install -e '.[{key}]' (or set log.{key}=false)"
            )


def scalars(row: dict) -> dict[str, float]:
    """The finite numeric columns of a row, ``step`` excluded (CSV strings parsed back)."""
    out = {}
    for k, v in row.items():
        if k == "step":
            continue
        try:
            x = float(v)
        except (TypeError, ValueError):
            continue
        if math.isfinite(x):
            out[k] = x
    return out


def csv_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class TensorBoardSink:
    def __init__(self, run_dir: Path):
        from torch.utils.tensorboard import SummaryWriter  # the optional tensorboard extra (and torch)

        self.dir = Path(run_dir) / "tensorboard"
        shutil.rmtree(self.dir, ignore_errors=True)  # a restart rewrites it from the CSVs
        self.writer = SummaryWriter(str(self.dir), flush_secs=30)

    def write(self, table: str, row: dict) -> None:
        step = int(float(row["step"]))
        for k, v in scalars(row).items():
            self.writer.add_scalar(f"{table}/{k}", v, step)

    def close(self) -> None:
        self.writer.close()


class WandbSink:
    def __init__(self, run_dir: Path, cfg):
        import wandb  # the optional wandb extra

        run_dir = Path(run_dir)
        shutil.rmtree(run_dir / "wandb", ignore_errors=True)  # a restart rewrites it from the CSVs
        self.run = wandb.init(
            mode="offline",
            dir=str(run_dir),
            project="ablate_rl",
            group=cfg.study,
            name=run_dir.name,
            id=config_hash(cfg),
            job_type=cfg.algo.name,
            tags=[arm_from_dirname(run_dir.name), f"seed={cfg.seed}"],
            config=to_dict(cfg),
        )
        for table in ("eval", "train"):
            self.run.define_metric(f"{table}/*", step_metric=f"{table}/step")

    def write(self, table: str, row: dict) -> None:
        values = {f"{table}/{k}": v for k, v in scalars(row).items()}
        self.run.log({**values, f"{table}/step": int(float(row["step"]))})

    def close(self) -> None:
        self.run.finish()


class Sinks:
    """The sinks a run selected, attached to its CSV logs."""

    def __init__(self, sinks: list):
        self.sinks = sinks

    def attach(self, table: str, log) -> None:
        for row in csv_rows(log.path):  # what the CSV kept (all of it on a fresh start: nothing)
            for sink in self.sinks:
                sink.write(table, row)
        log.listeners.append(lambda row: [sink.write(table, row) for sink in self.sinks])

    def close(self) -> None:
        for sink in self.sinks:
            sink.close()


def open_sinks(cfg, run_dir: Path, eval_log, train_log) -> Sinks:
    """Open the sinks ``cfg.log`` selects; replays the CSVs' rows first (see the module doc)."""
    sinks: list[TensorBoardSink | WandbSink] = []
    if cfg.log.tensorboard:
        sinks.append(TensorBoardSink(run_dir))
    if cfg.log.wandb:
        sinks.append(WandbSink(run_dir, cfg))
    out = Sinks(sinks)
    if sinks:
        out.attach("eval", eval_log)
        out.attach("train", train_log)
    return out
