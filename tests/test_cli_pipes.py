"""The tools behind ``| head -1``: a reader that closes the pipe ends them quietly (ablate_rl.cli)."""

from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import synthetic
from ablate_rl import __main__ as launcher
from ablate_rl.analysis import __main__ as analysis
from ablate_rl.cli import CLOSED_PIPE_EXIT, quiet_on_closed_pipe
from ablate_rl.run import status
from ablate_rl.tools import cost

pytestmark = pytest.mark.skipif(not hasattr(fcntl, "F_SETPIPE_SZ"), reason="pipe capacity is set on Linux only")

PIPE_BYTES = 4096  # the smallest pipe Linux makes: a tool's output beyond it meets the closed pipe for sure


def first_line_then_close(args: list[str], cwd: Path) -> tuple[bytes, str, int]:
    """Run ``args`` with stdout into a pipe whose reader takes one line, then closes it (``| head -1``).

    The line is read byte by byte, so the reader takes nothing more: an output longer than the
    line plus ``PIPE_BYTES`` cannot all fit before the close. Returns (line, stderr, exit status).
    """
    read_end, write_end = os.pipe()
    fcntl.fcntl(write_end, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    proc = subprocess.Popen(args, stdout=write_end, stderr=subprocess.PIPE, cwd=cwd)
    os.close(write_end)
    line = b""
    while not line.endswith(b"\n"):
        byte = os.read(read_end, 1)
        if not byte:
            break
        line += byte
    os.close(read_end)
    _, err = proc.communicate(timeout=120)
    return line, err.decode(), proc.returncode


def assert_quiet(stderr: str) -> None:
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr and "Exception ignored" not in stderr, stderr


@pytest.fixture
def failed_study(tmp_path) -> Path:
    """400 failed runs: ``status`` lists each with its error line (tens of kB)."""
    study = tmp_path / "big"
    jobs = [{"dir": f"algo=td3,seed={s}", "overrides": {"algo": "td3", "seed": str(s)}} for s in range(400)]
    study.mkdir()
    (study / "study.json").write_text(json.dumps({"study": "big", "jobs": jobs}))
    for job in jobs:
        (study / job["dir"]).mkdir()
        (study / job["dir"] / "status.json").write_text(
            json.dumps({"state": "failed", "step": 10, "steps": 1000, "wall_time": 1.0, "error": "RuntimeError: boom"})
        )
    return study


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_status_into_a_closed_pipe_exits_quietly(failed_study, extra):
    line, err, code = first_line_then_close(
        [sys.executable, "-m", "ablate_rl.run.status", str(failed_study), *extra], failed_study.parent
    )
    assert line.strip() in (b"study big: 400 runs", b"{")
    assert_quiet(err)
    assert code == CLOSED_PIPE_EXIT  # the pipe closed while the tool was writing: the case under test


def test_analysis_load_into_a_closed_pipe_exits_quietly(tmp_path):
    study = synthetic.make_study(
        tmp_path / "runs",
        "init_a",
        {"a": {"init": "lecun"}, "b": {"init": "orthogonal"}},
        {"a": 1, "b": 2},
        seeds=range(30),
    )
    for i, log in enumerate(sorted(study.glob("*/eval.csv"))):
        if i % 2:  # a run with issues: the completeness report lists it with its path
            log.write_text("")
    line, err, code = first_line_then_close(
        [sys.executable, "-m", "ablate_rl.analysis", "load", "runs", "--no-cache"], tmp_path
    )
    assert line.startswith(b"Completeness of runs")
    assert_quiet(err)
    assert code == CLOSED_PIPE_EXIT


def test_a_tool_without_the_helper_would_print_the_traceback(tmp_path):
    """The control: the same pipe and output, once with the helper and once without."""
    script = (
        "import sys\nfrom ablate_rl.cli import quiet_on_closed_pipe\n"
        "def main():\n    for i in range(2000):\n        print(f'line {i}')\n    return 0\n"
        "sys.exit((quiet_on_closed_pipe(main) if sys.argv[1] == 'wrapped' else main)())\n"
    )
    line, err, code = first_line_then_close([sys.executable, "-c", script, "wrapped"], tmp_path)
    assert line == b"line 0\n"
    assert_quiet(err)
    assert code == CLOSED_PIPE_EXIT
    _, err, _ = first_line_then_close([sys.executable, "-c", script, "bare"], tmp_path)
    assert "BrokenPipeError" in err


@pytest.mark.parametrize("module", [status, analysis, cost, launcher])
def test_every_entry_point_goes_through_the_one_helper(module):
    """``cost --grid`` and ``--dry-run`` print a few lines: no test pipe is small enough to catch them
    mid-write, so they are held to the same helper instead."""
    assert module.main.__code__ is quiet_on_closed_pipe(lambda: None).__code__
    assert module.main.__wrapped__.__module__ == module.__name__
