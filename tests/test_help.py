"""``ablate-rl --help`` (ablate_rl.tools.helptext): the groups with their options and the studies found,
the user's own included, then Hydra's flags, without importing torch or dm_control."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ablate_rl.algos import registry as algos
from ablate_rl.config.catalog import USER_CONF
from ablate_rl.launch.study import group_options
from ablate_rl.techniques import registry
from ablate_rl.tools import helptext

HEAVY = ("torch", "dm_control", "mujoco")


def help_of(cwd, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ablate_rl", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def write(root, rel: str, text: str) -> None:
    path = root / USER_CONF / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_the_options_read_from_source_are_those_the_registries_register():
    for group in ("adaptive", "init", "normalization"):
        assert sorted(d.name for d in helptext.declared(group)) == sorted(registry.options(group))
    declared = {d.name: d.selects for d in helptext.declared("algo")}
    assert declared == {name: dict(a.overrides) for name, a in algos.load().items()}
    assert declared["ppo"] == {"adaptive": ["lrs", "an", "kl_cutoff"]}  # what docs/running.md says


def test_a_registration_the_reader_cannot_follow_is_not_listed():
    source = (
        "class A:\n    name = 'a'\nclass B:\n    name = NAME\n"
        "register(Algorithm(A, overrides={'init': 'orthogonal'}))\nregister(Algorithm(B))\n"
        "register(Technique('t', C, frozenset()))\nregister(Technique(NAME, C, frozenset()))\nregister(other)\n"
    )
    assert helptext._declared_in(source) == [
        helptext.Declared("a", {"init": "orthogonal"}),
        helptext.Declared("t", group="adaptive"),
    ]


def test_help_lists_every_group_with_its_options_and_the_users_own(tmp_runs):
    write(tmp_runs, "tuned/fast.yaml", "# @package _global_\neval:\n  episodes: 7\n")
    write(tmp_runs, "env/finger.yaml", "name: finger_spin\n")
    proc = help_of(tmp_runs, "--help")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    groups = proc.stdout.split("== Config groups")[1].split("\n\n")[0].splitlines()[1:]
    listed = {line.split()[0]: line.split(None, 1)[1] for line in groups if not line.startswith(" ")}
    for group in ("algo", "adaptive", "env", "init", "normalization", "budget", "debug", "tuned"):
        options = [o.split(" (")[0].rstrip("*") for o in listed[group].split(", ")]
        assert options == group_options(group), group
    assert "ppo*" in listed["algo"] and "cartpole_balance*" in listed["env"] and "none*" in listed["normalization"]
    assert "finger (yours)" in listed["env"] and listed["tuned"] == "fast (yours)"
    assert "algo=ppo selects adaptive=[lrs,an,kl_cutoff] (adaptive=[] for none)" in proc.stdout
    assert not {"sweep", "smoke", "budget_study", "smoke_study"} & set(listed)  # studies below; derived groups


def test_help_lists_the_studies_shipped_and_the_users_and_flags_a_broken_file(tmp_runs):
    write(tmp_runs, "sweep/mine.yaml", "# @package _global_\nstudy: mine\nsweep_info:\n  title: My own study\n")
    write(tmp_runs, "sweep/broken.yaml", "a: [\n")
    out = help_of(tmp_runs, "algo=td3", "-h").stdout  # -h anywhere
    studies = out.split("== Studies")[1].split("\n\n")[0]
    shipped, yours = studies.split("\nyours (user_conf/sweep):\n")
    assert [ln.split()[0] for ln in shipped.splitlines()[2:]] == [
        s for s in group_options("sweep") if s not in ("mine", "broken")
    ]
    assert yours.splitlines()[0].split() == ["mine", "My", "own", "study"]
    assert yours.splitlines()[1].startswith("unreadable: user_conf/sweep/broken.yaml: invalid YAML")
    assert out.index("== Tools") < out.index("== Hydra's flags ==") and "--multirun,-m : Run multiple jobs" in out


def test_help_imports_neither_torch_nor_dm_control(tmp_path):
    check = (
        "import sys\nfrom ablate_rl.__main__ import main\nmain(['--help'])\n"
        f"print('IMPORTED', [m for m in {HEAVY!r} if m in sys.modules])"
    )
    proc = subprocess.run([sys.executable, "-c", check], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.stdout.splitlines()[-1] == "IMPORTED []", proc.stderr


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_the_console_script_gives_the_same_listing(flag, tmp_path):
    script = Path(sys.executable).parent / "ablate-rl"
    proc = subprocess.run([str(script), flag], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    listing = help_of(tmp_path, flag).stdout
    assert proc.returncode == 0 and proc.stdout.split("== Hydra's flags")[0] == listing.split("== Hydra's flags")[0]


@pytest.mark.skipif(
    shutil.which("uv", path=str(Path(sys.executable).parent)) is None, reason="needs uv (the dev extra)"
)
def test_help_lists_a_plugins_options_and_studies_without_importing_them(tmp_path):
    from test_plugins import PLUGIN, environment, venv_with

    python = venv_with(tmp_path, PLUGIN)
    check = (
        "import sys\nfrom ablate_rl.__main__ import main\nmain(['--help'])\n"
        "print('IMPORTED', sorted(m for m in sys.modules if m.startswith(('torch', 'ablate_rl_example_plugin.t', "
        "'ablate_rl_example_plugin.r'))))"
    )
    proc = subprocess.run([python, "-c", check], cwd=tmp_path, env=environment(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    out, mark = proc.stdout, "(plugin ablate-rl-example-plugin)"
    assert f"td3_no_delay {mark}" in out.split("\nalgo ")[1].splitlines()[0]
    assert f"reward_center {mark}" in out.split("\nadaptive ")[1].splitlines()[0]
    assert "\nplugin ablate-rl-example-plugin (" in out and "\n  reward_center " in out.split("== Studies")[1]
    assert out.splitlines()[-1] == "IMPORTED []"  # neither torch nor the plugin's code modules
