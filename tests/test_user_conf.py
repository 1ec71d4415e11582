"""The user's config folder (``user_conf/`` of the working directory, or ``ABLATE_RL_USER_CONF``) adds
options to the shipped groups, as ``python -m ablate_rl.tools.tune`` and one's own study files need; a file
named like a shipped option is refused in one line, naming both files, before anything runs."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir

from ablate_rl.config import catalog, layout
from ablate_rl.config.catalog import USER_CONF
from ablate_rl.launch.study import CONF_DIR, compose_run, load_stored, plan
from ablate_rl.run.config import ConfigError


def write(root, rel: str, text: str) -> None:
    path = root / USER_CONF / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def search_path() -> list[str]:
    """The folders Hydra searches for ablate_rl's configs, after its own (pkg://hydra.conf)."""
    load_stored()  # the algorithms' and techniques' config entries, which the defaults list names
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", return_hydra_config=True)
    return [f"{s.schema}://{s.path}" for s in cfg.hydra.runtime.config_sources if s.provider not in ("hydra", "schema")]


def test_hydra_searches_the_folders_the_planner_checks_in_its_order(tmp_runs):
    assert search_path() == [f"file://{CONF_DIR}", f"ablate-rl-sweeps://{layout.SWEEPS_DIR}"]  # no user_conf/ yet
    (tmp_runs / USER_CONF).mkdir()
    assert search_path() == [f"file://{CONF_DIR}", f"ablate-rl-sweeps://{layout.SWEEPS_DIR}", f"file://{USER_CONF}"]
    assert catalog.conf_dirs() == [CONF_DIR, USER_CONF]  # the planner's (no study plugin installed)


def test_a_tuned_file_of_the_working_directory_is_selected(tmp_runs):
    with pytest.raises(ConfigError):  # not there yet
        compose_run(["+tuned=fast"])
    write(tmp_runs, "tuned/fast.yaml", "# @package _global_\neval:\n  episodes: 7\n")
    assert compose_run(["+tuned=fast"]).eval.episodes == 7
    with pytest.raises(ConfigError, match=r"^tuned='slow' is not allowed: one of fast$"):
        compose_run(["+tuned=slow"])


def test_a_study_of_ones_own_plans_and_its_folders_are_named_as_usual(tmp_runs):
    write(
        tmp_runs,
        "sweep/mine.yaml",
        "# @package _global_\nstudy: mine\nhydra:\n  sweeper:\n    params:\n"
        "      init: lecun,orthogonal\n      seed: range(2)\n",
    )
    launch = plan(["sweep=mine"], multirun=True)
    assert [j.dir.as_posix() for j in launch.jobs] == [
        "runs/mine/init=lecun,seed=0",
        "runs/mine/init=lecun,seed=1",
        "runs/mine/init=orthogonal,seed=0",
        "runs/mine/init=orthogonal,seed=1",
    ]


def tool(module: str, *args: str, cwd, **env: str) -> subprocess.CompletedProcess:
    """``python -m <module> <args>`` run in ``cwd``, with ``env`` added to this environment."""
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=cwd,
        env={**os.environ, "MUJOCO_GL": "disable", **env},
        capture_output=True,
        text=True,
        timeout=120,
    )


def refusal(rel: str, shipped) -> str:
    group = rel.rsplit("/", 1)[0]
    return f"{USER_CONF / rel} is refused: {shipped} is the option {shipped.stem} of group {group}; " + (
        "give yours another name"
    )


@pytest.mark.parametrize(
    "rel, shipped",
    [
        ("env/walker_run.yaml", CONF_DIR / "env" / "walker_run.yaml"),
        ("sweep/demo.yaml", layout.SWEEPS_DIR / "demo.yaml"),
        ("hydra/launcher/local.yaml", CONF_DIR / "hydra" / "launcher" / "local.yaml"),
    ],
)
def test_a_user_file_named_like_a_shipped_option_is_refused_naming_both(tmp_runs, rel, shipped):
    write(tmp_runs, rel, "# @package _global_\nsteps: 5\n")
    write(tmp_runs, "env/finger.yaml", "name: finger_spin\n")  # an option of one's own: fine
    assert catalog.shadows() == [refusal(rel, shipped)]
    with pytest.raises(ConfigError) as e:
        plan(["sweep=td3_init"], multirun=True)  # any launch, not only one that selects the file
    assert str(e.value) == refusal(rel, shipped)


def test_the_cli_refuses_a_shadowing_file_in_one_line_before_anything_runs(tmp_path):
    write(tmp_path, "sweep/demo.yaml", "# @package _global_\nsteps: 5\n")
    for args in (["-m", "sweep=demo", "--dry-run"], ["algo=td3"]):
        proc = tool("ablate_rl", *args, cwd=tmp_path)
        assert (proc.returncode, proc.stdout) == (2, ""), proc
        assert proc.stderr == f"error: {refusal('sweep/demo.yaml', layout.SWEEPS_DIR / 'demo.yaml')}\n"
    listed = tool("ablate_rl.launch.study", "--list", cwd=tmp_path)
    assert listed.returncode == 1 and listed.stderr.startswith(f"error: {USER_CONF}/sweep/demo.yaml is refused: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["user_conf"]  # nothing was made


def test_a_user_folder_elsewhere_is_named_by_an_environment_variable(tmp_path):
    mine = tmp_path / "elsewhere"
    (mine / "sweep").mkdir(parents=True)
    (mine / "sweep" / "far.yaml").write_text("# @package _global_\nstudy: far\nsweep_info:\n  title: Far away\n")
    (tmp_path / "work").mkdir()
    listed = tool("ablate_rl.launch.study", "--list", cwd=tmp_path / "work", ABLATE_RL_USER_CONF=str(mine))
    assert listed.returncode == 0 and "| far | - | beyond the paper | Far away |" in listed.stdout, listed
    args = ["-m", "sweep=far", "algo=td3", "seed=0,1", "--dry-run"]
    planned = tool("ablate_rl", *args, cwd=tmp_path / "work", ABLATE_RL_USER_CONF=str(mine))
    assert planned.returncode == 0 and "study far: 2 runs" in planned.stdout, planned


def test_a_user_file_named_as_a_registered_algorithm_fails_in_one_line(tmp_runs):
    """Algorithms are ConfigStore entries (algos.registry): a file of the same name clashes loudly."""
    write(tmp_runs, "algo/ppo.yaml", "# @package algo\nlr: 0.5\n")
    with pytest.raises(ConfigError, match="algo/ppo") as e:
        compose_run(["algo=ppo"])
    assert "\n" not in str(e.value)
