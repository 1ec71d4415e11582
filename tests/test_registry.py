"""The technique registry: compatibility by hooks, absent techniques leave no trace, clashes fail."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from ablate_rl.algos.base import Techniques
from ablate_rl.config import ConfigError
from ablate_rl.study import compose_run
from ablate_rl.techniques import adaptive, registry


def test_every_technique_module_is_found_without_a_list():
    assert {"lrs", "an", "grad_clip", "kl_stop", "kl_cutoff", "reward_scale", "value_clip", "critic_layer_norm"} <= set(
        registry.load()
    )
    assert list(registry.load())[:5] == list(adaptive.NAMES)  # the paper's order first


def test_the_order_does_not_depend_on_which_module_was_imported_first(monkeypatch):
    first = list(registry.load())
    items = list(registry.TECHNIQUES.items())
    late = [kv for kv in items if kv[0] == "value_clip"]  # as if its module had been imported first
    monkeypatch.setattr(registry, "TECHNIQUES", dict(late + [kv for kv in items if kv not in late]))
    assert list(registry.load()) == first


def test_a_slot_left_off_is_its_identity_version_and_a_pipeline_is_empty():
    t = Techniques()
    assert type(t.an) is adaptive.NoAdvantageNorm and t.lrs is adaptive.ConstantLR
    assert t.pipeline("rewards") == [] and t.state_dict() == {}
    with pytest.raises(AttributeError):
        t.reward_scale  # a pipeline technique has no identity object  # noqa: B018
    with pytest.raises(ValueError, match="technique 'bogus'"):
        Techniques(bogus=object())


def test_unknown_technique_is_one_line_naming_the_allowed():
    with pytest.raises(ConfigError, match="adaptive='bogus' is not allowed: one of .*reward_scale"):
        compose_run(["adaptive=[bogus]"])


def test_two_techniques_replacing_the_same_computation_are_refused():
    @dataclass
    class Other:
        pass

    registry.register(registry.Technique("other_value_loss", Other, frozenset({"value_loss"}), lambda c: None))
    try:
        with pytest.raises(ConfigError, match="at most one technique of value_loss"):
            compose_run(["algo=ppo", "adaptive=[value_clip,other_value_loss]"])
    finally:
        del registry.TECHNIQUES["other_value_loss"]
