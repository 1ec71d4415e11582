"""The console scripts of ``[project.scripts]``: one per tool, installed beside the interpreter by
``make install``, each answering ``--help``."""

from __future__ import annotations

import importlib
import importlib.util
import os
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest
import tomllib

import ablate_rl

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS: dict[str, str] = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
BIN = Path(sys.executable).parent
PACKAGE = Path(ablate_rl.__file__).parent


def tool_modules() -> set[str]:
    """The package's modules that run as a program (``python -m ablate_rl.X``)."""
    found = set()
    for path in PACKAGE.rglob("*.py"):
        if 'if __name__ == "__main__":' in path.read_text():
            parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
            found.add(".".join(parts[:-1] if parts[-1] == "__main__" else parts))
    return found


def test_every_tool_has_a_script_named_after_its_module():
    targets = {}
    for name, target in SCRIPTS.items():
        module, _, function = target.partition(":")
        assert function == "main" and importlib.util.find_spec(module) is not None, target
        targets[module.removesuffix(".__main__")] = name
    assert set(targets) == tool_modules()
    for module, name in targets.items():  # the room drops out: ablate_rl.tools.cost is ablate-rl-cost
        tool = module.rpartition(".")[2]
        assert name == ("ablate-rl" if module == "ablate_rl" else f"ablate-rl-{tool}")


def test_the_install_declares_the_scripts_of_pyproject():
    installed = {ep.name: ep.value for ep in entry_points(group="console_scripts") if ep.name.startswith("ablate-rl")}
    assert installed == SCRIPTS, "the install is older than pyproject.toml: run `make install`"


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_each_script_answers_help_from_the_venv_bin(name, tmp_path):
    script = BIN / name
    assert os.access(script, os.X_OK), f"{script} is missing: run `make install`"
    proc = subprocess.run([str(script), "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "usage:" in proc.stdout and proc.stderr == ""


@pytest.mark.parametrize(
    "command",
    [[str(BIN / "ablate-rl-status")], [sys.executable, "-m", "ablate_rl.run.status"]],
    ids=["console script", "python -m"],
)
def test_the_usage_line_names_the_tool_as_it_was_typed(command, tmp_path):
    typed = "ablate-rl-status" if len(command) == 1 else "python -m ablate_rl.run.status"
    proc = subprocess.run([*command, "--help"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: {typed} ")


@pytest.mark.parametrize("name", sorted(set(SCRIPTS) - {"ablate-rl"}))
def test_no_tool_hard_codes_its_usage_name(name, monkeypatch, capsys):
    """Every tool's parser takes its name from ``cli.prog_name``: under the console script's
    ``argv[0]`` its usage line names the script."""
    module, _, function = SCRIPTS[name].partition(":")
    monkeypatch.setattr(sys, "argv", [str(BIN / name), "--help"])
    with pytest.raises(SystemExit) as e:
        getattr(importlib.import_module(module), function)(["--help"])
    assert e.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: {name} ")
