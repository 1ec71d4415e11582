"""The built wheel works on its own: it ships the top-level conf/, sweeps/ and analysis/, and
installed into a fresh venv it lists and plans the shipped studies, loads the shipped recipes and
claims, runs a small study from an unrelated folder with the shipped configs and an option from that
folder's user_conf/, and analyses it; the source tree is never imported. The wheel ships no test
fixture."""

from __future__ import annotations

import ast
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pandas as pd
import pytest
import yaml

from ablate_rl.config import layout

ROOT = Path(__file__).resolve().parents[1]
UV = shutil.which("uv", path=str(Path(sys.executable).parent))
FOLDERS = [f"+tuned=tiny,algo=ppo,env=cartpole_balance,seed={s}" for s in (0, 1)]
#: the tests' own modules (synthetic run folders, CLI helpers, the example plugin of tests/plugin_pkg/):
#: they live in tests/, never in the wheel
FIXTURES = {p.stem for p in (ROOT / "tests").rglob("*.py") if not p.stem.startswith(("test_", "conftest", "__"))}
#: the wheel's top-level names: the package, and the hook that puts study plugins on Hydra's path
SHIPPED = {"ablate_rl", "hydra_plugins"}
#: the top-level folders the wheel ships inside the package (ablate_rl/shipped/), each with its files
DATA = {d.name: sorted(p.relative_to(ROOT) for p in d.rglob("*.yaml")) for d in layout.SHIPPED}
#: what the wheel is built from (setup.py maps the folders of data into the package)
SOURCES = ("src", *DATA, "pyproject.toml", "setup.py", "README.md")
WHERE = """
import ablate_rl, ablate_rl.analysis.__main__ as a, ablate_rl.config.layout as l, ablate_rl.launch.study as s
print(ablate_rl.__file__, s.CONF_DIR / 'config.yaml', l.SWEEPS_DIR / 'td3_init.yaml', a.DEFAULT_RECIPES,
      a.DEFAULT_CLAIMS, sep='\\n')
"""
ANALYSIS = """
import ablate_rl.analysis.__main__ as a
from ablate_rl.analysis.claims import load_claims
from ablate_rl.analysis.recipes import load_recipes
print(len(load_recipes(a.DEFAULT_RECIPES)), len(load_claims(a.DEFAULT_CLAIMS)[0]))
"""


def run(cmd: list, cwd: Path, env: dict, timeout: int = 300) -> str:
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def fresh_venv(path: Path) -> Path:
    """A venv with nothing of its own: the test venv's libraries through a .pth (a plain path, so the
    editable install's own .pth there, which names src/, is not read)."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", path], check=True, timeout=120)
    python = path / "bin" / "python"
    site = run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], path, {})
    Path(site.strip(), "test_libraries.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python


def absolute_imports(path: Path) -> set[str]:
    """The top-level names a module imports absolutely (`import x.y`, `from x import y`: `x`)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_the_package_holds_and_imports_no_test_fixture():
    """The wheel ships every module under src/ (packages.find): none is a module of tests/, and none
    imports one (it would fail once installed)."""
    assert {"synthetic", "helpers", "reward_center", "td3_no_delay"} <= FIXTURES
    shipped = list((ROOT / "src").rglob("*.py"))
    assert [p for p in shipped if p.stem in FIXTURES] == []
    assert [p for p in shipped if absolute_imports(p) & FIXTURES] == []
    assert importlib.util.find_spec("ablate_rl.analysis.synthetic") is None
    assert importlib.util.find_spec("ablate_rl_example_plugin") is None  # installed only by tests/test_plugins.py


@pytest.mark.slow
@pytest.mark.skipif(UV is None, reason="needs uv (the dev extra)")
def test_the_wheel_runs_and_analyses_a_study_from_anywhere(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(MUJOCO_GL="disable", PYTHONNOUSERSITE="1")
    source = tmp_path / "source"  # a copy: building writes build/ and *.egg-info beside the sources
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy(ROOT / name, source)
    run(
        [
            UV,
            "build",
            "--wheel",
            "--offline",
            "--no-build-isolation",
            "--python",
            sys.executable,
            "-o",
            tmp_path / "dist",
            source,
        ],
        tmp_path,
        env,
    )
    (wheel,) = (tmp_path / "dist").glob("ablate_rl-*.whl")
    with zipfile.ZipFile(wheel) as whl:
        files = [Path(name) for name in whl.namelist()]
    assert [f for f in files if f.parts[0] not in SHIPPED and not f.parts[0].endswith(".dist-info")] == []
    assert [f for f in files if f.parts[0] == "hydra_plugins"] == [Path("hydra_plugins/ablate_rl_studies/__init__.py")]
    assert [f for f in files if f.suffix == ".py" and f.stem in FIXTURES] == []
    for folder, data in DATA.items():  # each shipped folder whole, as ablate_rl/shipped/<folder>/
        inside = Path("ablate_rl", "shipped")
        assert sorted(f.relative_to(inside) for f in files if f.is_relative_to(inside / folder)) == data, folder
    venv = tmp_path / "venv"
    python = fresh_venv(venv)
    run([UV, "pip", "install", "--offline", "--no-deps", "--python", python, wheel], tmp_path, env)

    work = tmp_path / "work"  # the user's folder, with an option of its own in user_conf/
    (work / "user_conf" / "tuned").mkdir(parents=True)
    (work / "user_conf" / "tuned" / "tiny.yaml").write_text("# @package _global_\neval:\n  episodes: 1\n")
    paths = [Path(p) for p in run([python, "-c", WHERE], work, env).split()]
    for p in paths:
        assert p.is_file() and p.is_relative_to(venv), p  # installed, not the source tree

    listed = run([python, "-m", "ablate_rl.launch.study", "--list"], work, env)  # every shipped study
    assert [ln.split(" | ")[0].lstrip("| ") for ln in listed.splitlines()[2:]] == [p.stem for p in DATA["sweeps"]]
    planned = run([python, "-m", "ablate_rl", "-m", "sweep=td3_init", "budget=reduced", "--dry-run"], work, env)
    assert "study td3_init: " in planned and "dry run: nothing was started" in planned
    recipes, claims = map(int, run([python, "-c", ANALYSIS], work, env).split())
    assert recipes > 0 and claims > 0

    run(
        [
            python,
            "-m",
            "ablate_rl",
            "-m",
            "algo=ppo",
            "env=cartpole_balance",
            "debug=smoke",
            "+tuned=tiny",
            "seed=0,1",
            "study=pkg",
            "hydra/launcher=local",
            "hydra.launcher.n_jobs=1",
        ],
        work,
        env,
        timeout=600,
    )
    study = work / "runs_smoke" / "pkg"
    assert sorted(p.name for p in study.iterdir() if p.is_dir()) == FOLDERS
    for folder in FOLDERS:
        assert len(pd.read_csv(study / folder / "eval.csv")) >= 2
        assert yaml.safe_load((study / folder / ".hydra" / "config.yaml").read_text())["eval"]["episodes"] == 1

    run(
        [
            python,
            "-m",
            "ablate_rl.analysis",
            "report",
            "runs_smoke",
            "--study",
            "pkg",
            "--out",
            "figs",
            "--quiet",
            "--no-cache",
        ],
        work,
        env,
    )
    assert (work / "figs" / "report.md").is_file()
    assert sorted(p.name for p in work.iterdir()) == ["figs", "runs_smoke", "user_conf"]  # nothing else written
