"""The launches the README and docs/running.md show are valid commands: each ``ablate-rl ...`` line
of their shell blocks is planned with ``--dry-run`` (``--help`` and ``--cfg`` lines run as they
are) in an empty folder, and must exit 0 without training. The README's lines run in the default
suite; docs/running.md's in the slow one. A line whose comment names a ``pip install`` needs an
optional package: where it is missing, the launch must refuse in one line naming the extra."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHELL_BLOCK = re.compile(r"```(?:bash|sh)\n(.*?)```", re.S)


def launches(doc: str) -> list[str]:
    """The ``ablate-rl`` command lines of ``doc``'s shell blocks, comments kept."""
    text = (ROOT / doc).read_text()
    return [line for block in SHELL_BLOCK.findall(text) for line in block.splitlines() if line.startswith("ablate-rl ")]


def arguments(line: str) -> list[str]:
    """The line's arguments after ``ablate-rl``, planned (``--dry-run``) unless it asks for help or a config."""
    args = shlex.split(line.partition("  #")[0])[1:]
    return args if {"--help", "--cfg"} & set(args) else [*args, "--dry-run"]


def plan(line: str, cwd: Path) -> subprocess.CompletedProcess:
    args = arguments(line)
    env = {**os.environ, "MUJOCO_GL": "disable"}
    return subprocess.run(
        [sys.executable, "-m", "ablate_rl", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def check(line: str, cwd: Path) -> None:
    proc = plan(line, cwd)
    extra = re.search(r"pip install -e '\.\[(\w+)\]'", line)
    if extra and proc.returncode != 0:  # an optional sink that is not installed here
        errors = [x for x in proc.stderr.splitlines() if x.startswith("error:")]
        assert len(errors) == 1 and extra[1] in errors[0], proc.stderr
        return
    assert proc.returncode == 0, f"{line}\n{proc.stderr}"
    assert "Traceback" not in proc.stderr
    if "--dry-run" in arguments(line):
        assert not list(cwd.iterdir()), f"a dry run wrote {sorted(p.name for p in cwd.iterdir())}"


def test_the_readme_shows_launches():
    assert launches("README.md"), "the README's first study launches nothing"


@pytest.mark.parametrize("line", launches("README.md"))
def test_a_readme_launch_plans(line, tmp_path):
    check(line, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("line", launches("docs/running.md"))
def test_a_running_md_launch_plans(line, tmp_path):
    check(line, tmp_path)
