"""``python -m ablate_rl.run.status RUNS/STUDY``: one screen on a study, while it runs or after.

It only reads what runs and launches write (``study.json``, ``*/status.json``, the last
rows of ``eval.csv``/``train.csv``), never takes a lock, so it is safe at any time. A run
is ``queued`` when ``study.json`` lists it and it has no ``status.json`` yet. A
``running`` status whose process is gone (its pid is dead on this host, or its SLURM job
is no longer in ``squeue``) is counted as ``interrupted`` and marked stale: relaunching
the study resumes it. Steps done are the newest of status.json and the CSV tails; the
study's rate is the sum of its live runs' rates (steps / wall time), and the ETA is the
steps left over that rate, assuming the runs that are not started yet have the median
budget of those that are. A run whose records cannot be trusted (``record.inspect``: an
unreadable status.json, a finished run without its logs, records of different configurations)
is ``damaged``, with the reason; a malformed file is never a crash, and FIFOs are never opened.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ablate_rl.cli import prog_name, quiet_on_closed_pipe
from ablate_rl.logger import number, read_json, tail_row
from ablate_rl.run.record import DAMAGED, NEW, inspect

STATES = ("completed", "running", "queued", "interrupted", "failed", "diverged", DAMAGED)


@dataclass
class RunView:
    dir: str
    arm: str
    state: str
    step: int = 0
    steps: int | None = None
    wall_time: float = 0.0
    error: str | None = None
    stale: bool = False

    @property
    def rate(self) -> float:
        return self.step / self.wall_time if self.wall_time > 0 else 0.0


@dataclass
class ArmView:
    arm: str
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATES, 0))
    step: int = 0
    steps: int = 0
    rate: float = 0.0  # env steps/s of its live runs together


def progress(run_dir: Path, status: dict, logs: bool = True) -> tuple[int, float]:
    """(steps done, wall time) from the newest of status.json and (``logs``) the CSV tails."""
    step, wall = number(status.get("step"), int) or 0, number(status.get("wall_time")) or 0.0
    for name in ("eval.csv", "train.csv") if logs else ():
        row = tail_row(run_dir / name)
        if row is None:
            continue
        s, w = number(row.get("step"), int), number(row.get("wall_time"))
        if s is not None and w is not None and s > step:
            step, wall = s, w
    return step, wall


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def slurm_jobs() -> set[str] | None:
    """Job ids squeue knows (pending or running), or ``None`` without SLURM."""
    if shutil.which("squeue") is None:
        return None
    try:
        out = subprocess.run(["squeue", "-h", "-o", "%i %A"], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return set(out.stdout.split())  # both the array form (123_4) and the unique job id


def slurm_end(job: str) -> str | None:
    """How SLURM says a job ended (``sacct``: state and exit code), or ``None``."""
    if shutil.which("sacct") is None:
        return None
    try:
        out = subprocess.run(
            ["sacct", "-n", "-X", "-P", "-j", str(job), "-o", "State,ExitCode"],
            capture_output=True,
            text=True,
            timeout=20,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    line = first_line(out.stdout) if out.returncode == 0 else None
    return f"SLURM job {job}: {line.replace('|', ', exit code ')}" if line else None


def is_stale(status: dict, host: str, squeue: set[str] | None) -> bool:
    """A ``running`` status whose process is known to be gone."""
    job = status.get("slurm_job_id")
    if job and squeue is not None:
        return str(job) not in squeue
    pid = number(status.get("pid"), int)
    if status.get("host") == host and pid and pid > 0:
        return not pid_alive(pid)
    return False


def split_dirname(name: str) -> list[str]:
    """A job folder's ``key=value`` items (Hydra joins them with commas; lists keep theirs)."""
    items, depth, start = [], 0, 0
    for i, c in enumerate(name):
        depth += (c in "[{(") - (c in "]})")
        if c == "," and depth == 0:
            items.append(name[start:i])
            start = i + 1
    return [*items, name[start:]] if name else []


def arm_from_dirname(name: str) -> str:
    """A run's arm: its folder name (the overrides that define it) without the seed."""
    parts = [p for p in split_dirname(name) if not p.startswith("seed=")]
    return ",".join(parts) or "default"


def first_line(text) -> str | None:
    text = None if text is None else str(text)
    return text.strip().splitlines()[0] if text and text.strip() else text


def study_jobs(study_dir: Path) -> list[str]:
    """The job folder names study.json lists (entries that are not one folder name are left out)."""
    study = read_json(study_dir / "study.json") or {}
    jobs = study.get("jobs")
    names = [j.get("dir") for j in jobs if isinstance(j, dict)] if isinstance(jobs, list) else []
    return [n for n in names if isinstance(n, str) and n not in ("", ".", "..") and not set(n) & {"/", "\0"}]


def collect(study_dir: Path, squeue: set[str] | None = None) -> list[RunView]:
    study_dir = Path(study_dir)
    arms = {name: arm_from_dirname(name) for name in study_jobs(study_dir)}  # bookkeeping keys excluded
    for path in sorted(study_dir.glob("*/status.json")):  # runs launched outside study.json too
        arms.setdefault(path.parent.name, arm_from_dirname(path.parent.name))
    host = socket.gethostname()
    views = []
    for name, arm in sorted(arms.items()):
        record = inspect(study_dir / name, root=study_dir.parent)
        state = record.state()
        if state == NEW:
            views.append(RunView(name, arm, "queued"))
            continue
        status = record.status or {}
        stale = state == "running" and is_stale(status, host, squeue)
        step, wall = progress(study_dir / name, status, logs=state != DAMAGED)  # a damaged run's may link out
        error = first_line(status.get("error")) if state in ("failed", "diverged") else None
        if state == DAMAGED:
            error = record.why
        if stale:
            job = status.get("slurm_job_id")
            error = (
                slurm_end(job) if job and squeue is not None else None
            ) or f"status says running, but pid {status.get('pid')} on {status.get('host')} is gone"
        views.append(
            RunView(
                name, arm, "interrupted" if stale else state, step, number(status.get("steps"), int), wall, error, stale
            )
        )
    return views


def summarize(views: list[RunView]) -> tuple[dict[str, ArmView], dict]:
    known = sorted(v.steps for v in views if v.steps)
    typical = known[len(known) // 2] if known else None
    arms: dict[str, ArmView] = {}
    for v in views:
        a = arms.setdefault(v.arm, ArmView(v.arm))
        a.counts[v.state] += 1
        a.step += v.step
        budget = v.steps or typical or 0
        a.steps += v.step if v.state in ("completed", "diverged", "failed", DAMAGED) else max(budget, v.step)
        if v.state == "running":
            a.rate += v.rate
    total = {k: sum(a.counts[k] for a in arms.values()) for k in STATES}
    step, steps = sum(a.step for a in arms.values()), sum(a.steps for a in arms.values())
    rate = sum(a.rate for a in arms.values())
    left = steps - step
    eta = left / rate if rate > 0 else (0.0 if left == 0 else None)
    return arms, {
        "runs": len(views),
        **total,
        "step": step,
        "steps": steps,
        "rate": rate,
        "eta_s": eta,
        "assumed_budget": typical if any(not v.steps for v in views) else None,
    }


def duration(seconds: float | None) -> str:
    if seconds is None:
        return "unknown (no live run)"
    s = int(round(seconds))
    return (
        f"{s // 86400}d {s % 86400 // 3600}h {s % 3600 // 60}m"
        if s >= 86400
        else f"{s // 3600}h {s % 3600 // 60}m {s % 60}s"
        if s >= 3600
        else f"{s // 60}m {s % 60}s"
    )


def render(study_dir: Path, views: list[RunView]) -> str:
    arms, total = summarize(views)
    parts = {name: split_dirname(name) for name in arms}
    common = set.intersection(*map(set, parts.values())) if len(arms) > 1 else set()
    label = lambda name: ",".join(p for p in parts[name] if p not in common) or "(base)"  # noqa: E731
    head = ["arm", *STATES, "steps done", "steps/s"]
    rows = [
        [label(a.arm), *(str(a.counts[k]) for k in STATES), f"{a.step:,}/{a.steps:,}", f"{a.rate:,.0f}"]
        for a in arms.values()
    ]
    rows.append(
        ["all", *(str(total[k]) for k in STATES), f"{total['step']:,}/{total['steps']:,}", f"{total['rate']:,.0f}"]
    )
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    fmt = lambda r: "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))  # noqa: E731
    lines = [
        f"study {Path(study_dir).name}: {total['runs']} runs"
        + (f"; every arm has {','.join(sorted(common))}" if common else ""),
        fmt(head),
        *map(fmt, rows),
    ]
    pct = 100 * total["step"] / total["steps"] if total["steps"] else 100.0
    lines.append(
        f"progress {pct:.1f}%  rate {total['rate']:,.0f} env-steps/s  ETA {duration(total['eta_s'])}"
        + (f"  (runs not started assumed {total['assumed_budget']:,} steps)" if total["assumed_budget"] else "")
    )
    for v in views:
        if v.state in ("failed", "diverged", DAMAGED) or v.stale:
            what = "stale: its process is gone, relaunch to resume" if v.stale else v.state
            lines.append(f"{what}: {Path(study_dir) / v.dir}\n    {v.error or '(no error recorded)'}")
    return "\n".join(lines)


@quiet_on_closed_pipe
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog=prog_name("run.status"), description=__doc__.splitlines()[0])
    p.add_argument("study_dir", type=Path, help="runs/<study>")
    p.add_argument("--json", action="store_true", help="print the runs and totals as JSON")
    args = p.parse_args(argv)
    if not args.study_dir.is_dir():
        print(f"error: {args.study_dir} is not a folder", file=sys.stderr)
        return 1
    views = collect(args.study_dir, slurm_jobs())
    if not views:
        print(f"error: {args.study_dir} holds no study.json and no run (*/status.json)", file=sys.stderr)
        return 1
    if args.json:
        arms, total = summarize(views)
        print(
            json.dumps(
                {"runs": [asdict(v) for v in views], "arms": {k: asdict(a) for k, a in arms.items()}, "total": total},
                indent=2,
                default=str,
            )
        )
    else:
        print(render(args.study_dir, views))
    return 0


if __name__ == "__main__":
    sys.exit(main())
