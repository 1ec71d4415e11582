"""Hydra's private functions that ``hydra_compat`` wraps: a Hydra release that moves, renames or
changes them fails here, before any run folder is named differently."""

from __future__ import annotations

import inspect

import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.config_loader_impl import get_overrides_dirname
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException

from ablate_rl.config.hydra_compat import expand_sweep, overrides_dirname
from ablate_rl.launch.study import CONF_DIR, load_stored

PARSE = OverridesParser.create().parse_overrides


def test_the_private_functions_keep_their_signatures():
    assert list(inspect.signature(get_overrides_dirname).parameters) == [
        "overrides",
        "exclude_keys",
        "item_sep",
        "kv_sep",
    ]
    assert list(inspect.signature(BasicSweeper.split_arguments).parameters) == ["overrides", "max_batch_size"]


def test_overrides_dirname_sorts_the_lines_and_leaves_out_the_excluded_keys():
    lines = ["seed=1", "algo=ppo", "+tuned=x", "study=s", "adaptive=[lrs,an]", "algo.lr=1e-4"]
    assert overrides_dirname(PARSE(lines), ["study"]) == "+tuned=x,adaptive=[lrs,an],algo.lr=1e-4,algo=ppo,seed=1"
    assert overrides_dirname([], ["study"]) == ""


def test_overrides_dirname_is_the_one_hydra_composes():
    load_stored()  # the algorithms' configs live in the ConfigStore, not in conf/algo/
    lines = ["seed=3", "algo=td3", "init=orthogonal", "study=s", "threads=2"]
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=lines, return_hydra_config=True)
    exclude = list(cfg.hydra.job.config.override_dirname.exclude_keys)
    assert (
        overrides_dirname(PARSE(lines), exclude) == cfg.hydra.job.override_dirname == "algo=td3,init=orthogonal,seed=3"
    )


def test_expand_sweep_is_the_grid_in_the_sweepers_order():
    grid = expand_sweep(PARSE(["init=lecun,orthogonal", "algo=td3", "seed=range(2)"]))
    assert grid == [
        ["init=lecun", "algo=td3", "seed=0"],
        ["init=lecun", "algo=td3", "seed=1"],
        ["init=orthogonal", "algo=td3", "seed=0"],
        ["init=orthogonal", "algo=td3", "seed=1"],
    ]
    assert expand_sweep(PARSE(["algo=ppo"])) == [["algo=ppo"]]
    with pytest.raises(HydraException):  # an interval is for optimising sweepers only
        expand_sweep(PARSE(["algo.lr=interval(0.1,0.2)"]))
