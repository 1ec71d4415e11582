"""The paper's initial action distribution (§4.1): TD3 Kaiming puts more mass at the limits;
SAC starts at tanh(N(mean, 1)) whatever the scheme."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from ablate_rl.tools.initdist import initial_action_distribution


def test_td3_kaiming_puts_more_mass_at_the_limits_than_lecun():
    kw = dict(n_states=500, n_policies=20, seed=0, overrides=("algo.hidden=[400,300]",))
    kaiming = initial_action_distribution("td3", "kaiming", **kw)
    lecun = initial_action_distribution("td3", "lecun", **kw)
    assert kaiming.mass_at_limits.iloc[0] > lecun.mass_at_limits.iloc[0] + 0.02
    for frame in (kaiming, lecun):
        widths = np.diff(frame.bin_center).mean()
        assert np.isclose((frame.density * widths).sum(), 1.0)  # a density over [-1, 1]


def test_gaussian_policies_with_unit_std_are_clipped_at_least_as_often_as_a_standard_normal():
    frame = initial_action_distribution("ppo", "default", n_states=500, n_policies=5, seed=1)
    assert frame.mass_at_limits.iloc[0] >= 0.3  # P(|N(0,1)| > 1) = 0.317, plus the spread of means


SAC_SMALL = ("algo.buffer_size=1000",)


def cdf_at_edges(frame):
    widths = np.diff(frame.bin_center).mean()
    return np.concatenate([[0.0], np.cumsum(frame.density * widths)])


@pytest.mark.parametrize("scheme", ["naive", "kaiming"])
def test_sac_with_a_vanishing_mean_starts_at_tanh_of_a_standard_normal(scheme):
    """The std is init_std = 1 under every scheme: with the mean head scaled to ~0 the actions
    are tanh(N(0, 1)), whose CDF at a is Phi(atanh(a))."""
    frame = initial_action_distribution(
        "sac", scheme, n_states=2000, n_policies=5, seed=0, overrides=(*SAC_SMALL, "init.policy_head_scale=1e-6")
    )
    edges = np.linspace(-1.0, 1.0, len(frame) + 1)
    expected = stats.norm.cdf(np.arctanh(np.clip(edges, -1 + 1e-12, 1 - 1e-12)))
    assert np.abs(cdf_at_edges(frame) - expected).max() < 0.02  # KS 99.9% band for 10 000 draws: 0.019
    assert frame.mean_action_std.iloc[0] < 1e-5


def test_sac_kaiming_spreads_the_means_and_moves_mass_towards_the_limits():
    kw = dict(n_states=1000, n_policies=10, seed=0, overrides=SAC_SMALL)
    kaiming, naive = (initial_action_distribution("sac", s, **kw) for s in ("kaiming", "naive"))
    assert kaiming.mean_action_std.iloc[0] > 3 * naive.mean_action_std.iloc[0]
    outer = np.abs(kaiming.bin_center) > 0.9
    assert kaiming.density[outer].mean() > naive.density[outer].mean() + 0.1


def test_each_policy_is_one_sample_of_the_statistics_the_claims_test():
    from ablate_rl.tools.initdist import EDGE_BAND, POLICY_STATISTICS, sample_policies

    kw = dict(n_states=400, n_policies=8, seed=0, overrides=SAC_SMALL)
    (hist_k, kaiming), (_, naive) = (sample_policies("sac", s, **kw) for s in ("kaiming", "naive"))
    assert len(kaiming) == 8 and list(kaiming.columns) == ["algo", "scheme", "policy", *POLICY_STATISTICS]
    assert hist_k["edge_mass"].iloc[0] == pytest.approx(kaiming["edge_mass"].mean())
    assert hist_k["mass_at_limits"].iloc[0] == pytest.approx(kaiming["mass_at_limits"].mean())
    # a tanh-squashed action reaches the band |a| > 0.9 (never the limit itself): Kaiming more often
    assert (kaiming["edge_mass"] > 0).all() and kaiming["edge_mass"].mean() > naive["edge_mass"].mean() + 0.05
    assert (kaiming["mass_at_limits"] < 0.01).all()
    assert (kaiming["policy"].diff().dropna() == 1).all() and EDGE_BAND == 0.9


def test_the_command_writes_the_histogram_and_the_policies(tmp_path):
    from ablate_rl.tools.initdist import main, policies_path

    out = tmp_path / "data" / "initdist_ppo.csv"
    main(["--algo", "ppo", "--schemes", "default", "--policies", "3", "--states", "50", "--out", str(out)])
    policies = policies_path(out)
    assert policies.name == "initdist_ppo_policies.csv"
    assert len(pd.read_csv(out)) == 50 and len(pd.read_csv(policies)) == 3
