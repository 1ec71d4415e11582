"""The algorithm registry: every algorithm registers itself, its dataclass is the one source of
its defaults, and the configs it composes are those of the YAML files it replaced."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from ablate_rl.algos import registry
from ablate_rl.algos.base import Agent
from ablate_rl.algos.ppo import PPO, PPOConfig
from ablate_rl.config.contract import without_new_keys
from ablate_rl.launch.study import CONF_DIR, load_stored

#: Every run key of these compositions at 4a2579a, when conf/algo/<name>.yaml held the defaults
#: (tests/algos/composed_at_4a2579a.json, written once from that revision; `_choices` and
#: `_sweeper` are hydra.runtime.choices and hydra.sweeper).
PINNED = json.loads((Path(__file__).parent / "composed_at_4a2579a.json").read_text())


#: keys added after the pin that compute nothing: a bookkeeping key at its default, and the choice of
#: an optional group (what it selects shows in the other keys)
LATER = {"results_root": None}
LATER_LOG = {"progress_fraction": 0.05, "progress_minutes": 10}  # how often a run reports progress
LATER_CHOICES = ("smoke_study",)


def composed(overrides: list[str]) -> dict:
    load_stored()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = OmegaConf.to_container(compose("config", overrides=overrides, return_hydra_config=True))
    hydra = cfg.pop("hydra")
    for node, later in ((cfg, LATER), (cfg.get("log", {}), LATER_LOG)):
        for key, default in later.items():
            if node.get(key, default) == default:
                node.pop(key, None)
    choices = {k: v for k, v in hydra["runtime"]["choices"].items() if k not in LATER_CHOICES}
    return {**cfg, "_choices": choices, "_sweeper": hydra["sweeper"]}


def typed_json(d: dict) -> str:
    """Type-strict: 1000 and 1000.0 differ here (they are == in Python)."""
    return json.dumps(d, sort_keys=True)


@pytest.mark.parametrize("overrides", list(PINNED), ids=lambda k: k or "(defaults)")
def test_every_algorithm_composes_what_its_yaml_file_composed(overrides):
    got = without_new_keys(composed(overrides.split()))  # keys added since, at the value that computes as then
    pinned = json.loads(json.dumps(PINNED[overrides]))
    for d in (
        got,
        pinned,
    ):  # what is said about a study (ablate_rl.config.catalog), not composition: its baseline stays
        info = d.get("sweep_info", {})
        for key in set(info) - {"baseline"}:
            info.pop(key)
    assert typed_json(got) == typed_json(pinned)
    assert list(got) == list(pinned)  # the top-level order too (the algo keys' order may differ)


def test_every_pinned_algorithm_is_still_registered():
    assert {k.split()[0].removeprefix("algo=") for k in PINNED if k.startswith("algo=")} <= set(registry.load())


@pytest.mark.parametrize("name", sorted(registry.load()))
def test_the_dataclass_is_the_one_source_of_the_defaults(name):
    algorithm = registry.load()[name]
    defaults = OmegaConf.to_container(OmegaConf.structured(algorithm.config))
    assert composed([f"algo={name}"])["algo"] == defaults
    assert algorithm.name == name == algorithm.agent.name and issubclass(algorithm.agent, Agent)


def test_families():
    assert registry.names("on-policy") == ["ppo", "trpo"]
    assert registry.names("off-policy") == ["cgp", "sac", "td3"]
    assert registry.names() == ["cgp", "ppo", "sac", "td3", "trpo"]


def test_a_registration_becomes_a_global_config_node():
    ppo = registry.load()["ppo"]
    assert ppo.node() == {"defaults": [{"override /adaptive": ["lrs", "an", "kl_cutoff"]}, "_self_"], "algo": PPOConfig}
    td3 = registry.load()["td3"]
    assert td3.node()["defaults"] == [{"override /init": "orthogonal"}, "_self_"]
    assert td3.node()["log"] == {"train_every": 1000} and td3.node()["checkpoint"] == {"every": 20_000}


def test_registering_a_name_twice_or_inconsistently_fails():
    with pytest.raises(ValueError, match="registered twice"):
        registry.register(registry.Algorithm(PPO, train_steps_per_s=1.0))

    class Misnamed(PPO):
        name = "ppo2"  # its Config still says ppo

    with pytest.raises(ValueError, match="Config.name"):
        registry.register(registry.Algorithm(Misnamed, train_steps_per_s=1.0))
    assert "ppo2" not in registry.ALGORITHMS
