"""Plugins (``ablate_rl.config.plugins``): a technique, an algorithm and a study of another installed
package, found through entry points. ``tests/plugin_pkg/`` is such a package; it is installed into
a fresh venv of the test's own (the test venv's libraries through a .pth, nothing installed into
the test venv), and everything runs there: the plan of its study, a run of its algorithm with its
technique, a multirun of its study, ``evaluate``, ``status`` and the analysis report. A plugin that
does not load fails in one line naming its entry point; the read-only tools never import one."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from importlib.metadata import EntryPoint
from pathlib import Path

import pandas as pd
import pytest

from ablate_rl.config import catalog, layout, plugins
from ablate_rl.config.catalog import CONF_DIR

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "tests" / "plugin_pkg"
UV = shutil.which("uv", path=str(Path(sys.executable).parent))
STUDY = "runs_smoke/reward_center"
ARMS = ["adaptive=[lrs,an,reward_center],seed=0", "adaptive=[lrs,an],seed=0"]

pytestmark = pytest.mark.skipif(UV is None, reason="needs uv (the dev extra)")


def environment() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(MUJOCO_GL="disable", PYTHONNOUSERSITE="1")
    return env


def venv_with(tmp: Path, package: Path) -> Path:
    """A fresh venv that sees the test venv's libraries and this checkout's ablate_rl (a .pth; the
    editable install's own .pth is not read there), with ``package`` installed into it; returns
    its python. The package is built from a copy: building writes build/ and *.egg-info."""
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", venv], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    Path(site, "test_libraries.pth").write_text(f"{sysconfig.get_paths()['purelib']}\n{ROOT / 'src'}\n")
    source = tmp / "source"
    shutil.copytree(package, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    install = [UV, "pip", "install", "--offline", "--no-deps", "--no-build-isolation", "--python", python, source]
    subprocess.run([str(c) for c in install], check=True, capture_output=True, timeout=300, env=environment())
    return python


def cli(python: Path, args: list[str], cwd: Path, ok: bool = True, timeout: int = 600) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [str(python), *args], cwd=cwd, env=environment(), capture_output=True, text=True, timeout=timeout
    )
    if ok:
        assert proc.returncode == 0, f"{args}: exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def plugin_python(tmp_path_factory) -> Path:
    return venv_with(tmp_path_factory.mktemp("plugin"), PLUGIN)


def test_the_plugin_is_not_installed_here():
    """Only the fresh venvs of these tests have it: the registries of the test venv stay the package's."""
    assert plugins.found(plugins.TECHNIQUES) == plugins.found(plugins.ALGOS) == plugins.found(plugins.STUDIES) == []


def test_the_plugins_study_plans_with_its_technique_and_algorithm(plugin_python, tmp_path):
    plan = cli(plugin_python, ["-m", "ablate_rl", "sweep=reward_center", "-m", "--dry-run"], tmp_path).stdout
    assert "study reward_center: 6 runs" in plan and "dry run: nothing was started" in plan
    one = ["-m", "ablate_rl", "algo=td3_no_delay", "adaptive=[reward_center]", "--dry-run"]
    assert "study adhoc: 1 runs" in cli(plugin_python, one, tmp_path).stdout
    bad = ["-m", "ablate_rl", "algo=td3_no_delay", "adaptive=[reward_center]", "adaptive.reward_center.step=2"]
    bad = cli(plugin_python, bad, tmp_path, ok=False)
    assert (bad.returncode, bad.stderr.strip()) == (
        2,
        "error: adaptive.reward_center.step=2.0 is not allowed: a number in (0, 1]",
    )
    help_text = cli(plugin_python, ["-m", "ablate_rl", "--help"], tmp_path).stdout
    assert "reward_center" in help_text  # Hydra lists the plugin's study among sweep's options
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing was started


def test_the_plugins_technique_is_reward_centering(plugin_python, tmp_path):
    """Against a numpy loop: ``rbar += step * (mean(r) - rbar)``, then ``r - rbar``."""
    code = """
import numpy as np
from ablate_rl.techniques import registry
t = registry.load()["reward_center"]
obj = t.build(t.config(step=0.1))
rng = np.random.default_rng(0)
rbar, ok = 0.0, True
for _ in range(50):
    r = rng.uniform(0, 1, 4)
    rbar += 0.1 * (r.mean() - rbar)
    ok &= np.allclose(obj.rewards(r, np.zeros(4, bool), np.zeros(4, bool)), r - rbar, atol=1e-6)
print(ok, t.hooks, obj.state_dict()["average"] == rbar)
"""
    out = cli(plugin_python, ["-c", code], tmp_path).stdout.split()
    assert out == ["True", "frozenset({'rewards'})", "True"]


@pytest.mark.slow
def test_a_plugin_runs_sweeps_evaluates_and_is_analysed(plugin_python, tmp_path):
    """The plugin's algorithm with its technique (at the smoke budget of the plugin's own
    ``conf/smoke/``), a multirun of its study (one seed), then ``evaluate``, ``status`` and the
    analysis report of that study."""
    run = cli(
        plugin_python,
        ["-m", "ablate_rl", "algo=td3_no_delay", "adaptive=[reward_center]", "debug=smoke", "steps=2048"],
        tmp_path,
    )
    assert "[completed]" in run.stdout, run.stdout
    (folder,) = (tmp_path / "runs_smoke" / "adhoc").iterdir()
    status = json.loads((folder / "status.json").read_text())
    config = (folder / ".hydra" / "config.yaml").read_text()
    assert status["state"] == "completed" and status["step"] == 2048
    assert status["versions"]["plugin:ablate-rl-example-plugin"] == "0.1.0"  # the plugin's code is recorded
    assert "name: td3_no_delay" in config and "policy_delay: 1" in config
    assert "learning_starts: 500" in config  # the plugin's smoke file

    cli(plugin_python, ["-m", "ablate_rl", "sweep=reward_center", "debug=smoke", "-m", "seed=0"], tmp_path)
    study = tmp_path / STUDY
    assert sorted(p.name for p in study.iterdir() if p.is_dir()) == ARMS
    centred = study / ARMS[0]
    assert "reward_center" in (centred / ".hydra" / "config.yaml").read_text()

    out = cli(plugin_python, ["-m", "ablate_rl.tools.evaluate", centred, "--episodes", "2"], tmp_path).stdout
    assert "2 deterministic episodes" in out
    assert json.loads((centred / "evaluate.json").read_text())["episodes"] == 2

    views = json.loads(cli(plugin_python, ["-m", "ablate_rl.run.status", STUDY, "--json"], tmp_path).stdout)
    assert views["total"]["completed"] == 2

    args = ["-m", "ablate_rl.analysis", "report", "runs_smoke", "--study", "reward_center", "--out", "figs"]
    cli(plugin_python, [*args, "--quiet", "--no-cache"], tmp_path)
    effects = pd.read_csv(tmp_path / "figs" / "reward_center_effects.csv")
    assert set(effects["arm"]) == {"lrs+an+reward_center"}  # against the study's baseline, lrs+an
    assert "reward_center_effects" in (tmp_path / "figs" / "report.md").read_text()


BROKEN = """[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"
[project]
name = "broken-plugin"
version = "0.0.1"
[project.entry-points."ablate_rl.techniques"]
broken = "broken_plugin"
[tool.setuptools]
py-modules = ["broken_plugin"]
"""


def test_a_broken_plugin_fails_in_one_line_naming_its_entry_point(tmp_path):
    package = tmp_path / "broken"
    package.mkdir()
    (package / "pyproject.toml").write_text(BROKEN)
    (package / "broken_plugin.py").write_text("import no_such_module_of_anyone\n")
    python = venv_with(tmp_path, package)
    line = (
        "error: plugin ablate_rl.techniques:broken = 'broken_plugin' of package broken-plugin 0.0.1 does not "
        "load: ModuleNotFoundError: No module named 'no_such_module_of_anyone'"
    )
    work = tmp_path / "work"
    work.mkdir()
    for args in (
        ["-m", "ablate_rl", "--dry-run"],
        ["-m", "ablate_rl", "seed=1"],
        ["-m", "ablate_rl.tools.evaluate", "x"],
    ):
        proc = cli(python, args, work, ok=False)
        assert (proc.returncode, proc.stderr.strip()) == (2, line), args
    # the read-only tools never import a plugin: they still read what exists
    (work / "runs" / "s").mkdir(parents=True)
    assert "holds no study.json" in cli(python, ["-m", "ablate_rl.run.status", "runs/s"], work, ok=False).stderr
    assert cli(python, ["-m", "ablate_rl.analysis", "load", "runs", "--no-cache"], work).returncode == 0


@pytest.fixture
def entry_points_of(monkeypatch):
    """Stands in for the installed entry points (nothing is registered: no registry changes)."""

    def use(group: str, name: str, value: str) -> None:
        monkeypatch.setattr(plugins, "_loaded", {})
        monkeypatch.setattr(plugins, "_folders", None)
        monkeypatch.setattr(plugins, "found", lambda g: [EntryPoint(name, value, g)] if g == group else [])

    return use


def test_an_entry_point_must_register_its_own_name(entry_points_of):
    from ablate_rl.techniques import registry

    entry_points_of(plugins.TECHNIQUES, "mine", "json")
    with pytest.raises(plugins.PluginError) as e:
        registry.load()
    assert str(e.value) == (
        "plugin ablate_rl.techniques:mine = 'json' loads, but registers no technique named 'mine' "
        "(the entry point's name must be the one its module registers)"
    )


def test_a_study_entry_point_must_name_a_package(entry_points_of):
    entry_points_of(plugins.STUDIES, "mine", "csv")
    with pytest.raises(plugins.PluginError, match=r"^plugin ablate_rl.studies:mine = 'csv' is not a package"):
        plugins.conf_dirs()
    entry_points_of(plugins.STUDIES, "mine", "ablate_rl.conf_of_nobody")
    with pytest.raises(plugins.PluginError, match="does not load: ModuleNotFoundError"):
        plugins.conf_dirs()


def test_a_plugin_file_named_like_an_earlier_option_is_refused(tmp_path):
    """Hydra would load the first file of that name on its path and never the plugin's (or the
    user's, after the plugin's): catalog.shadows names both files."""
    plugin, user = tmp_path / "plugin", tmp_path / "user"
    for path in (plugin / "sweep" / "td3_init.yaml", plugin / "env" / "mine.yaml", user / "env" / "mine.yaml"):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("# @package _global_\n")
    assert catalog.shadows([CONF_DIR, plugin, user]) == [
        f"{plugin / 'sweep' / 'td3_init.yaml'} is refused: {layout.SWEEPS_DIR / 'td3_init.yaml'} is the option "
        "td3_init of group sweep; give yours another name",
        f"{user / 'env' / 'mine.yaml'} is refused: {plugin / 'env' / 'mine.yaml'} is the option mine of group env; "
        "give yours another name",
    ]
