"""Two-sample statistics against closed forms, hand-computed cases and scipy.stats."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from ablate_rl.analysis import effects, stats


def test_bootstrap_ci_of_the_mean_covers_the_true_mean():
    rng = np.random.default_rng(1)
    draws = rng.normal(3.0, 2.0, size=(30, 400))  # 400 independent samples of 30 (columns)
    low, high = stats.mean_ci(draws, axis=0, n_resamples=2000, method="percentile")
    coverage = np.mean((low <= 3.0) & (3.0 <= high))
    assert 0.90 <= coverage <= 0.99


def test_mean_difference_ci_matches_scipy_and_finds_a_planted_effect():
    rng = np.random.default_rng(2)
    x, y = rng.normal(1.0, 1.0, 30), rng.normal(0.0, 1.0, 30)
    low, high = stats.mean_difference_ci(x, y, n_resamples=3000, seed=7)
    ref = sps.bootstrap(
        (x, y), lambda a, b, axis: a.mean(axis) - b.mean(axis), n_resamples=3000, rng=np.random.default_rng(7)
    ).confidence_interval
    assert (low, high) == pytest.approx((ref.low, ref.high))
    assert 0 < low < 1.0 < high
    assert stats.welch_p(x, y) == pytest.approx(sps.ttest_ind(x, y, equal_var=False).pvalue)
    assert stats.mann_whitney_p(x, y) == pytest.approx(sps.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    assert stats.welch_p(x, y) < 0.01 and stats.two_sd_effect(x + 3, y)
    assert stats.welch_p(np.zeros(4), np.zeros(5)) == 1.0  # constant arms: a tie is no evidence,
    assert np.isnan(stats.welch_p(np.zeros(4), np.full(5, 9.0)))  # a gap has no t statistic (never p = 0)


def test_constant_samples_do_not_break_the_bootstrap():
    assert stats.mean_difference_ci([5, 5, 5], [5, 5, 5]) == (0.0, 0.0)
    assert np.isnan(stats.mean_difference_ci([1.0], [1.0, 2.0])[0])


def test_hedges_g_closed_form():
    x, y = [1, 2, 3, 4], [3, 4, 5, 6]
    d = -2 / np.sqrt(5 / 3)  # both variances 5/3, pooled sd sqrt(5/3)
    j = 2 / (np.sqrt(3) * 1.329340388179137)  # Γ(3) / (√3 Γ(5/2)), df = 6
    assert stats.cohens_d(x, y) == pytest.approx(d)
    assert stats.hedges_correction(6) == pytest.approx(j)
    assert stats.hedges_g(x, y) == pytest.approx(d * j)
    for df in (5, 10, 18, 50):  # the usual approximation
        assert stats.hedges_correction(df) == pytest.approx(1 - 3 / (4 * df - 1), abs=2e-3)


def test_pooled_standard_deviations():
    # the paper's formula sqrt((s1² + s2²) / 2), not its code's sqrt(s1² + s2²) / 2
    assert stats.paper_pooled_std(3.0, 4.0) == pytest.approx(np.sqrt(12.5))
    assert stats.paper_pooled_std(3.0, 4.0) == pytest.approx(np.sqrt(2) * np.sqrt(9 + 16) / 2)
    rng = np.random.default_rng(3)
    x, y = rng.normal(0, 1, 10), rng.normal(0, 3, 10)  # equal n: both formulas agree
    assert stats.pooled_std(x, y) == pytest.approx(stats.paper_pooled_std(np.std(x, ddof=1), np.std(y, ddof=1)))
    # unequal n: weighted by degrees of freedom
    x, y = [0.0, 2.0], [0.0, 1.0, 2.0, 3.0, 4.0]
    assert stats.pooled_std(x, y) == pytest.approx(np.sqrt((1 * 2.0 + 4 * 2.5) / 5))
    # an arm with one run (a study still running) adds no spread, and no warning; none: undefined
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # sqrt(SS_y / (1 + 5 - 2)): y's own SD, since SS_y / 4 is its variance
        assert stats.pooled_std([7.0], y) == pytest.approx(np.std(y, ddof=1))
        assert stats.hedges_g([7.0], y) == pytest.approx((7.0 - 2.0) / np.std(y, ddof=1) * stats.hedges_correction(4))
        assert np.isnan(stats.pooled_std([], y)) and np.isnan(stats.pooled_std([1.0], [2.0]))


def test_two_sd_criterion():
    x, y = np.array([10.0, 11.0, 12.0]), np.array([0.0, 1.0, 2.0])
    assert stats.two_sd_effect(x, y)  # difference 10 > 2 * 1
    assert not stats.two_sd_effect(x, y + 8.5)  # difference 1.5 < 2


def test_holm_against_a_hand_computed_case():
    # sorted: .005*4 = .02, .01*3 = .03, .03*2 = .06, .04*1 = .04 -> running max .06
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    out = stats.holm([0.01, np.nan, 0.02, 0.9])
    assert np.isnan(out[1]) and out[[0, 2, 3]] == pytest.approx([0.03, 0.04, 0.9])
    assert stats.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])


def test_power_analysis():
    assert stats.seeds_needed(0.5) == 64  # the textbook value (Cohen 1988)
    assert stats.seeds_needed(0.8) == 26
    assert stats.seeds_needed(-0.5) == 64
    assert stats.t_test_power(0.5, 64) >= 0.8 > stats.t_test_power(0.5, 63)
    assert np.isnan(stats.seeds_needed(0.0)) and stats.seeds_needed(1e-4) == np.inf


def _scores(rng, finals: dict, envs=6, seeds=10) -> pd.DataFrame:
    rows = [
        {
            "run": f"{arm}/{e}/{s}",
            "arm": arm,
            "env": f"task{e}",
            "seed": s,
            "final": rng.normal(mu, 50.0),
            "auc": rng.normal(mu / 2, 50.0),
        }
        for arm, mu in finals.items()
        for e in range(envs)
        for s in range(seeds)
    ]
    return pd.DataFrame(rows)


def test_effect_table_finds_a_planted_effect():
    table = effects.effect_table(_scores(np.random.default_rng(4), {"base": 500.0, "better": 700.0}), "base")
    assert len(table) == 6 * 2 and set(table["arm"]) == {"better"}
    assert (table["p_welch_holm"] < 0.05).all() and (table["ci_low"] > 0).all()
    final = table[table["score"] == "final"]  # planted: 200 / sd 50 = 4 standard deviations
    assert (final["hedges_g"] > 2).all() and final["two_sd"].all()
    assert (table["p_welch_holm"] >= table["p_welch"]).all()


def test_no_effect_gives_no_significant_rows_after_holm():
    table = effects.effect_table(
        _scores(np.random.default_rng(5), {"base": 500.0, "a": 500.0, "b": 500.0}, envs=10), "base"
    )
    assert len(table) == 10 * 2 * 2
    assert (table["p_welch_holm"] > 0.05).all() and (table["p_mw_holm"] > 0.05).all()
    assert (table["p_welch"] < 0.05).mean() < 0.15  # raw p-values roughly uniform


def test_baseline_from_a_mapping_or_a_label():
    runs = pd.DataFrame(
        {
            "arm": ["lecun", "orthogonal", "init=lecun, warm=1"],
            "init": ["lecun", "orthogonal", "lecun"],
            "warm": ["0", "0", "1"],
        }
    )
    arms = list(runs["arm"])
    assert effects.resolve_baseline(runs, {"init": "orthogonal"}, arms) == "orthogonal"
    assert effects.resolve_baseline(runs, "lecun", arms) == "lecun"
    assert effects.resolve_baseline(runs, {"init": "xavier"}, arms) is None
