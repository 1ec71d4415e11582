"""Helpers for the SLURM tests: is a cluster there, launch the CLI, read sacct.

The tests expect the single-node cluster of ``.ci/slurm/start.sh`` (partitions ``debug``,
the default, and ``preempt``, whose jobs preempt and requeue ``debug`` jobs).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

REQUIRE_ENV = "ABLATE_RL_REQUIRE_SLURM"
START_HINT = "start one with `sudo bash .ci/slurm/start.sh` (docs/slurm.md)"
PARTITIONS = ("debug", "preempt")


def _run(cmd: list[str], timeout: float = 20) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def cluster_problem() -> str | None:
    """Why the SLURM tests cannot run here, or None when the ci cluster is up."""
    for tool in ("sinfo", "sbatch", "squeue", "scancel", "sacct"):
        if shutil.which(tool) is None:
            return f"`{tool}` not found: no SLURM client on this machine; {START_HINT}"
    try:
        out = _run(["sinfo", "-h", "-o", "%P %t"])
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"`sinfo` did not answer ({e}); {START_HINT}"
    if out.returncode != 0:
        return f"`sinfo` failed: {out.stderr.strip() or out.stdout.strip()}; {START_HINT}"
    states = {}
    for line in out.stdout.split("\n"):
        if line.strip():
            part, state = line.split()[:2]
            states[part.rstrip("*")] = state
    missing = [p for p in PARTITIONS if p not in states]
    if missing:
        return (
            f"this SLURM cluster has no partition {', '.join(missing)} (partitions: "
            f"{', '.join(states) or 'none'}); the tests need the cluster of .ci/slurm/start.sh"
        )
    bad = {p: s for p, s in states.items() if p in PARTITIONS and s.rstrip("*~#") not in ("idle", "mix", "alloc")}
    if bad:
        return f"SLURM partitions not usable: {bad}; {START_HINT}"
    try:
        acct = _run(["sacct", "-n", "-X", "-S", "now-1minutes", "-o", "JobID"])
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"`sacct` did not answer ({e})"
    if acct.returncode != 0:
        return f"`sacct` failed (accounting is needed by submitit): {acct.stderr.strip()}"
    return None


def node_cpus() -> int:
    out = _run(["sinfo", "-h", "-p", "debug", "-o", "%c"]).stdout.split()
    return int(out[0].rstrip("+"))


def unique_study(kind: str) -> str:
    return f"slurmtest_{kind}_{uuid.uuid4().hex[:6]}"


def job_name(study: str) -> str:
    return f"ablate_rl-{study}"  # conf/hydra/launcher/slurm.yaml: name


def queued(names: list[str]) -> list[str]:
    """Ids of queued/running jobs with one of these names."""
    out = _run(["squeue", "-h", "-o", "%i", f"--name={','.join(names)}"])
    return out.stdout.split()


def cancel_and_wait(names: list[str], grace: float = 0, timeout: float = 60) -> None:
    """Let the jobs with these names leave the queue for ``grace`` s (a job whose result is
    in is still COMPLETING for a moment), then cancel what is left and wait for it to go."""
    deadline = time.time() + grace
    while queued(names) and time.time() < deadline:
        time.sleep(0.5)
    if not queued(names):
        return
    _run(["scancel", f"--name={','.join(names)}"])
    deadline = time.time() + timeout
    while queued(names) and time.time() < deadline:
        time.sleep(0.5)


def sacct_records(job: str, duplicates: bool = False) -> list[dict]:
    """sacct allocation records of ``job`` (``123`` or ``123_4``), oldest first."""
    cmd = ["sacct", "-n", "-X", "-P", "-j", job, "-o", "JobID,JobName,Partition,State,Timelimit,Elapsed,ExitCode"]
    if duplicates:
        cmd.insert(1, "-D")
    rows = []
    for line in _run(cmd).stdout.strip().splitlines():
        f = line.split("|")
        rows.append(dict(zip(("job", "name", "partition", "state", "timelimit", "elapsed", "exit"), f)))
    return rows


def wait_sacct_state(job: str, state: str, timeout: float = 60) -> list[dict]:
    """Poll until sacct's latest record of ``job`` is in ``state`` (slurmdbd lags a little)."""
    deadline = time.time() + timeout
    while True:
        rows = sacct_records(job)
        if rows and rows[-1]["state"].split()[0] == state:
            return rows
        if time.time() > deadline:
            raise AssertionError(f"sacct: job {job} is {rows}, expected {state}")
        time.sleep(1)


class Launch:
    """``python -m ablate_rl <args>`` in ``cwd``, in the background (the submitit launcher
    blocks until every job of the array has finished)."""

    def __init__(self, args: list[str], cwd: Path):
        self.args, self.cwd, self.ok = args, Path(cwd), False
        env = {**os.environ, "MUJOCO_GL": "disable", "HYDRA_FULL_ERROR": "1"}
        self.log = open(self.cwd / "launch.log", "w")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "ablate_rl", *args],
            cwd=cwd,
            env=env,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )

    def output(self) -> str:
        self.log.flush()
        return (self.cwd / "launch.log").read_text()

    def wait(self, timeout: float) -> str:
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop()
            raise AssertionError(f"launch did not finish in {timeout:.0f} s\n{self.output()[-4000:]}") from None
        out = self.output()
        assert rc == 0, f"launch exited {rc}\n{out[-4000:]}"
        self.ok = True
        return out

    def stop(self, job_names: list[str] = ()) -> None:
        """Stop the launcher if it still runs, then clear the queue of ``job_names``."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self.log.close()
        if job_names:
            cancel_and_wait(list(job_names), grace=30 if self.ok else 0)


def run_dirs(study_dir: Path) -> list[Path]:
    return sorted(p.parent for p in Path(study_dir).rglob("status.json") if ".submitit" not in p.parts)


def status(run_dir: Path) -> dict:
    return json.loads((run_dir / "status.json").read_text())


def slurm_job(st: dict) -> str:
    """The run's SLURM job as sacct names it, from status.json: ``<array id>_<task>`` for a
    task of an array, the job id for a one-job launch (submitit then submits no array)."""
    if st.get("slurm_array_job_id") and st.get("slurm_array_task_id") is not None:
        return f"{st['slurm_array_job_id']}_{st['slurm_array_task_id']}"
    assert st.get("slurm_job_id"), st
    return str(st["slurm_job_id"])


def job_logs(study_dir: Path) -> str:
    """The jobs' stdout/stderr, for assertion messages."""
    texts = []
    for p in sorted((Path(study_dir) / ".submitit").rglob("*_log.*")):
        texts.append(f"--- {p.name}\n{p.read_text(errors='replace')[-3000:]}")
    return "\n".join(texts)
