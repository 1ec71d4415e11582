"""The user's config folder (``conf/`` of the working directory) adds options to the shipped
groups, as ``python -m ablate_rl.tune`` and one's own study files need; a shipped name wins."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir

from ablate_rl.config import ConfigError
from ablate_rl.study import CONF_DIR, USER_CONF, compose_run, load_stored, plan


def write(root, rel: str, text: str) -> None:
    path = root / USER_CONF / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_hydra_searches_the_folder_the_planner_checks():
    load_stored()  # the algorithms' and techniques' config entries, which the defaults list names
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", return_hydra_config=True)
    assert list(cfg.hydra.searchpath) == [f"file://{USER_CONF}"]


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


def test_a_shipped_option_wins_over_a_user_file_of_the_same_name(tmp_runs):
    write(tmp_runs, "env/walker_run.yaml", "name: cheetah_run\n")
    assert compose_run(["env=walker_run"]).env == "walker_run"


def test_a_user_file_named_as_a_registered_algorithm_fails_in_one_line(tmp_runs):
    """Algorithms are ConfigStore entries (algos.registry): a file of the same name clashes loudly."""
    write(tmp_runs, "algo/ppo.yaml", "# @package algo\nlr: 0.5\n")
    with pytest.raises(ConfigError, match="algo/ppo") as e:
        compose_run(["algo=ppo"])
    assert "\n" not in str(e.value)
