"""Every algorithm x technique pair builds, or raises the incompatibility error."""

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import ablate_rl.launch.study
from ablate_rl.algos import registry as algos
from ablate_rl.build import build
from ablate_rl.run.config import ConfigError, validate
from ablate_rl.techniques import registry

SMALL = ["eval.episodes=1", "steps=5000", "eval.every=1000"]  # steps: every default batch fits (TRPO 5000)
EVERY = {"initialize", "observations", "rewards"}
OFF_POLICY = EVERY | {"learning_rate", "gradients", "critic_net"}
#: the specification the agents' HOOKS must reproduce: which hooks each algorithm's code calls (a
#: technique is honoured where all its hooks are: a new technique needs no row here)
EXPOSES = {
    "ppo": EVERY | {"advantages", "learning_rate", "gradients", "policy_kl_stop", "policy_kl_penalty", "value_loss"},
    "trpo": EVERY | {"advantages"},
    "td3": OFF_POLICY,
    "sac": OFF_POLICY,
    "cgp": OFF_POLICY,
}
#: every option of the one-option groups, as an override
GROUP_OPTIONS = [f"{g}={o}" for g in ("init", "normalization") for o in registry.options(g)]


def compose_run(overrides):
    with initialize_config_dir(str(ablate_rl.launch.study.CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=overrides)
    return validate(OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]))


@pytest.mark.parametrize("algo", sorted(algos.load()))
def test_default_config_builds(algo):
    run = compose_run([f"algo={algo}", *SMALL])
    assert build(run).agent.name == algo


def test_build_flushes_denormals_to_zero():
    """Denormals cost ~100 cycles each on x86 (Adam's decayed moments): a built run flushes them."""
    import torch

    try:
        torch.set_flush_denormal(False)
        assert float(torch.tensor([1e-30]) * 1e-10) > 0  # a denormal, kept
        build(compose_run(["algo=td3", *SMALL]))
        assert float(torch.tensor([1e-30]) * 1e-10) == 0.0
        assert float(torch.tensor([1e-30]) * 1e-5) > 0  # a normal float is untouched
    finally:
        torch.set_flush_denormal(False)


@pytest.mark.parametrize("algo", sorted(algos.load()))
@pytest.mark.parametrize("technique", [*registry.load(), *GROUP_OPTIONS])
def test_algo_technique_pair_builds_or_is_rejected(algo, technique):
    override = technique if "=" in technique else f"adaptive=[{technique}]"
    group, _, option = technique.rpartition("=")
    allowed = registry.options(group or registry.GROUP)[option].hooks <= EXPOSES[algo]
    if allowed:
        assert build(compose_run([f"algo={algo}", override, *SMALL])).agent is not None
    else:
        with pytest.raises(ConfigError, match=f"algo={algo}"):
            compose_run([f"algo={algo}", override, *SMALL])


@pytest.mark.parametrize("algo", ["td3", "sac", "cgp"])
def test_off_policy_algos_default_to_orthogonal_init(algo):
    assert compose_run([f"algo={algo}", *SMALL]).init.name == "orthogonal"


@pytest.mark.parametrize(
    "override, key",
    [
        ("algo=trpo algo.batch_size=5001", "algo.num_envs"),
        ("algo=trpo algo.backtrack_coef=1.0", "algo.backtrack_coef"),
        ("algo=td3 algo.learning_starts=0", "algo.learning_starts"),
        ("algo=td3 algo.tau=0", "algo.tau"),
        ("algo=sac algo.alpha=-1", "algo.alpha"),
        ("algo=sac algo.autotune=maybe", "algo.autotune"),
        ("algo=cgp algo.cem_elites=65", "algo.cem_elites"),
        ("algo=cgp algo.cem_precision=float16", "algo.cem_precision"),
    ],
)
def test_bad_values_fail_in_one_line_naming_the_key(override, key):
    """As the CLI composes (a type error already fails composing the algorithm's typed node)."""
    with pytest.raises(ConfigError) as e:
        ablate_rl.launch.study.compose_run([*override.split(), *SMALL])
    assert key in str(e.value) and "\n" not in str(e.value)


def test_agents_expose_the_specified_hooks():
    assert {n: set(a.agent.HOOKS) for n, a in algos.load().items()} == EXPOSES
