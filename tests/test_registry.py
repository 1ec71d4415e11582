"""The technique registry: every group's options register alike, compatibility by hooks, absent
techniques leave no trace, pipelines keep their documented order, clashes fail."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pytest
import torch
from hydra.core.config_store import ConfigStore

from ablate_rl.algos import registry as algos
from ablate_rl.algos.base import Techniques
from ablate_rl.launch import study
from ablate_rl.launch.study import compose_run
from ablate_rl.run.config import ConfigError
from ablate_rl.techniques import adaptive, registry
from ablate_rl.techniques.configs import SCHEMES, InitScheme, NormalizationConfig
from ablate_rl.techniques.init import Initializer
from ablate_rl.techniques.normalize import ObsNormalizer
from ablate_rl.techniques.obs_clip import ObsClip, ObsClipConfig


def test_every_technique_module_is_found_without_a_list():
    assert {"lrs", "an", "grad_clip", "kl_stop", "kl_cutoff", "reward_scale", "value_clip", "critic_layer_norm"} <= set(
        registry.load()
    )
    assert "obs_clip" in registry.load()  # a module that registers itself, named nowhere else
    assert list(registry.load())[:5] == list(adaptive.NAMES)  # the paper's order first


def test_init_and_normalization_are_registered_options_with_no_file():
    assert tuple(registry.options("init")) == SCHEMES
    assert SCHEMES == ("default", "naive", "xavier", "kaiming", "lecun", "orthogonal")
    assert list(registry.options("normalization")) == ["none", "obs"]
    repo = ConfigStore.instance().repo
    for group in ("init", "normalization"):
        assert {f"{o}.yaml" for o in registry.options(group)} <= set(repo[group])
        assert not any((d / group).is_dir() for d in study.conf_dirs())  # the dataclass is the one source
    assert compose_run(["init=xavier"]).init == InitScheme("xavier")
    assert compose_run(["algo=td3", "normalization=obs"]).normalization == NormalizationConfig("obs")


def test_the_order_does_not_depend_on_which_module_was_imported_first(monkeypatch):
    first = list(registry.load())
    items = list(registry.TECHNIQUES.items())
    late = [kv for kv in items if kv[0] == "value_clip"]  # as if its module had been imported first
    monkeypatch.setitem(registry.OPTIONS, registry.GROUP, dict(late + [kv for kv in items if kv not in late]))
    assert list(registry.load()) == first


def test_nothing_selected_is_an_empty_pipeline_and_the_defaults_are_the_dataclasses():
    t = Techniques.of()
    hooks = {h for a in algos.load().values() for h in a.hooks}
    assert {h: t.pipeline(h) for h in hooks - {"initialize"}} == dict.fromkeys(hooks - {"initialize"}, [])
    (init,) = t.pipeline("initialize")  # init=default: a scheme that draws weights, never absent
    assert isinstance(init, Initializer) and init.scheme == InitScheme()
    assert t.selected == {} and t.state_dict() == {} and t.modules() == {}
    with pytest.raises(ValueError, match="adaptive='bogus' is not allowed: one of .*reward_scale"):
        Techniques.of(adaptive={"bogus": None})


def test_observation_stages_run_raw_first_and_normalisation_last():
    t = Techniques.of(normalization=NormalizationConfig("obs"), adaptive={"obs_clip": ObsClipConfig(1.0)})
    assert [type(s) for s in t.pipeline("observations")] == [ObsClip, ObsNormalizer]
    assert list(t.modules()) == ["normalizer"]  # the agent's module name, as checkpoints store it


class Spy:
    """An ``observations`` stage that records what it is given."""

    def __init__(self):
        self.seen, self.learned = [], []

    def size(self, obs_dim):
        self.obs_dim = obs_dim

    def observations(self, x):
        self.seen.append(x.clone())
        return x + 1.0

    def update(self, x):
        self.learned.append(x.clone())


@dataclass
class SpyConfig:
    pass


@contextmanager
def registered(technique: registry.Technique):
    """A technique registered for one test, then gone from the registry and from Hydra's ConfigStore."""
    registry.register(technique)
    try:
        yield
    finally:
        del registry.OPTIONS[technique.group][technique.name]
        del ConfigStore.instance().repo[technique.group][f"{technique.name}.yaml"]


@pytest.fixture
def spy_technique():
    with registered(registry.Technique("spy_obs", SpyConfig, frozenset({"observations"}), lambda c: Spy())):
        yield


@pytest.mark.parametrize("algo", sorted(algos.load()))
def test_every_agent_passes_every_observation_through_the_pipeline(algo, spy_technique):
    """Acting in training and evaluation, and the stored or sampled batches of an update."""
    cls = algos.agent_class(algo)
    small: dict = dict(hidden=[8], batch_size=4)
    if cls.FAMILY == "on-policy":
        small.update(num_envs=1, **({"minibatch_size": 4, "epochs": 1} if algo == "ppo" else {"value_epochs": 1}))
    else:
        small.update(buffer_size=16, learning_starts=4, update_every=4, gradient_steps=1)
    if algo == "cgp":
        small.update(cem_samples=4, cem_elites=2)
    agent = cls(3, 1, cls.Config(**small), Techniques.of(adaptive={"spy_obs": SpyConfig()}), 1000, 1, 0)
    (spy,) = agent.observation_pipeline
    assert spy.obs_dim == 3
    obs = np.full((1, 3), 2.0, np.float32)
    agent.act(obs, explore=False)
    assert torch.equal(spy.seen[-1], torch.as_tensor(obs))  # evaluation
    for _ in range(4):
        agent.act(obs, explore=True)
        agent.observe(obs, np.zeros((1, 1), np.float32), np.zeros(1, np.float32), obs, *np.zeros((2, 1), bool))
    assert len(spy.learned) == 4 and all(torch.equal(x, torch.as_tensor(obs)) for x in spy.learned)
    assert agent.ready()
    seen = len(spy.seen)
    agent.update(4)
    assert len(spy.seen) > seen or cls.FAMILY == "on-policy"  # replay: sampled raw, then passed through
    if cls.FAMILY == "on-policy":  # stored as the policy saw them
        assert all(torch.equal(x, torch.as_tensor(obs)) for x in spy.seen)


def test_an_agent_sets_every_param_group_to_the_scheduled_rate():
    agent = algos.agent_class("td3")(3, 1, algos.ALGORITHMS["td3"].config(hidden=[8]), Techniques.of(), 1000, 1, 0)
    opt = torch.optim.Adam(
        [{"params": [torch.zeros(1, requires_grad=True)]}, {"params": [torch.zeros(1, requires_grad=True)]}], lr=1.0
    )
    assert agent.set_learning_rate(opt, 1.0, 0.25) == 1.0  # no lrs: the rate stays
    agent.lr_pipeline = Techniques.of(adaptive={"lrs": adaptive.LRSConfig()}).pipeline("learning_rate")
    assert agent.set_learning_rate(opt, 1.0, 0.25) == 0.75
    assert [g["lr"] for g in opt.param_groups] == [0.75, 0.75]


def test_unknown_technique_is_one_line_naming_the_allowed():
    with pytest.raises(ConfigError, match="adaptive='bogus' is not allowed: one of .*reward_scale"):
        compose_run(["adaptive=[bogus]"])
    with pytest.raises(ConfigError, match=r"init.name='he' is not allowed: one of default, naive, xavier"):
        compose_run(["init.name=he"])


def test_an_option_an_algorithm_cannot_apply_is_refused_in_one_line(monkeypatch):
    monkeypatch.setattr(algos.ALGORITHMS["td3"].declared, "HOOKS", frozenset({"initialize"}))
    refused = "normalization='obs' is not allowed: algo=td3 supports normalization=none only"
    with pytest.raises(ConfigError, match=refused):
        compose_run(["algo=td3", "normalization=obs"])


def test_two_techniques_replacing_the_same_computation_are_refused():
    @dataclass
    class Other:
        pass

    with registered(registry.Technique("other_value_loss", Other, frozenset({"value_loss"}), lambda c: None)):
        with pytest.raises(ConfigError, match="at most one technique of value_loss"):
            compose_run(["algo=ppo", "adaptive=[value_clip,other_value_loss]"])


def test_a_technique_of_an_unknown_group_is_refused():
    with pytest.raises(ValueError, match="group 'optim'; allowed: adaptive, init, normalization"):
        registry.register(registry.Technique("sgd", SpyConfig, frozenset(), lambda c: None, group="optim"))
