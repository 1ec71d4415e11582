"""The run contract's names agree with the config files and with the code that uses them."""

from __future__ import annotations

import yaml

from ablate_rl.analysis import factors
from ablate_rl.config import contract as C
from ablate_rl.launch.study import CONF_DIR


def test_folder_exclusions_are_those_of_the_config_file():
    cfg = yaml.safe_load((CONF_DIR / "config.yaml").read_text())
    keys = cfg["hydra"]["job"]["config"]["override_dirname"]["exclude_keys"]
    assert tuple(keys) == C.FOLDER_EXCLUDED


def test_keys_out_of_the_hash_are_out_of_the_folder_name_and_no_factor():
    for key in C.HASH_EXCLUDED:
        assert key in C.FOLDER_EXCLUDED and key in C.NON_FACTOR_KEYS | {"threads", "progress"}
    for key in C.HASH_EXCLUDED_LOG:
        assert f"log.{key}" in C.FOLDER_EXCLUDED


def test_analysis_uses_the_contract():
    assert factors.STATES[:-1] == C.RECORDED_STATES and factors.STATES[-1] == C.UNKNOWN
    assert not factors.is_factor_key("checkpoint.every") and factors.is_factor_key("algo.lr")
    assert set(C.FINAL_STATES) <= set(C.RECORDED_STATES)
