"""Across-task metrics (rliable's API on scipy) against closed forms and direct counts."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from ablate_rl.analysis import aggregate


def test_iqm_is_the_mean_of_the_middle_half():
    scores = np.arange(1.0, 9.0).reshape(4, 2)
    assert aggregate.iqm(scores) == pytest.approx(np.mean([3, 4, 5, 6]))
    point, interval = aggregate.interval_estimates({"a": scores}, "iqm", n_resamples=500)
    assert point["a"] == pytest.approx(4.5)
    assert interval["a"][0] <= 4.5 <= interval["a"][1]


def test_bootstrap_is_stratified_over_tasks():
    # task 0 always scores 0, task 1 always 1: any stratified resample has mean 0.5 exactly
    scores = np.column_stack([np.zeros(8), np.ones(8)])
    point, interval = aggregate.interval_estimates({"a": scores}, "mean", n_resamples=500)
    assert point["a"] == 0.5 and interval["a"] == pytest.approx((0.5, 0.5))


def test_stratified_intervals_match_a_numpy_resampler():
    rng = np.random.default_rng(0)
    scores = rng.beta(2, 3, size=(12, 4))
    point, interval = aggregate.interval_estimates({"a": scores}, "iqm", n_resamples=4000, seed=1)
    draws = np.empty(4000)
    for b in range(4000):
        idx = rng.integers(0, 12, size=(12, 4))  # resample runs independently within each task
        draws[b] = aggregate.iqm(np.take_along_axis(scores, idx, axis=0))
    assert point["a"] == pytest.approx(aggregate.iqm(scores))
    assert interval["a"] == pytest.approx(tuple(np.percentile(draws, [2.5, 97.5])), abs=0.015)


def test_probability_of_improvement_against_a_direct_count():
    rng = np.random.default_rng(1)
    x, y = rng.integers(0, 5, size=(6, 3)).astype(float), rng.integers(0, 5, size=(7, 3)).astype(float)
    per_task = []
    for t in range(3):
        wins = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a in x[:, t] for b in y[:, t])
        per_task.append(wins / (6 * 7))
    assert aggregate.probability_of_improvement(x, y) == pytest.approx(np.mean(per_task))
    point, interval = aggregate.improvement_estimates({"x": x, "y": y}, [("x", "y")])
    assert point[("x", "y")] == pytest.approx(np.mean(per_task))
    assert interval[("x", "y")][0] <= point[("x", "y")] <= interval[("x", "y")][1]
    assert aggregate.probability_of_improvement(x, x) == pytest.approx(0.5)


def test_performance_profiles_against_a_direct_count():
    rng = np.random.default_rng(2)
    scores = rng.random((10, 3))
    scores[0, 1] = np.nan  # a missing run only shrinks its task
    taus = np.linspace(0, 1, 11)
    point, interval = aggregate.performance_profiles({"a": scores}, taus, n_resamples=300)
    direct = [np.mean([np.mean(c[np.isfinite(c)] > tau) for c in scores.T]) for tau in taus]
    assert point["a"] == pytest.approx(direct)
    low, high = interval["a"]
    assert low.shape == high.shape == taus.shape and np.all(low <= point["a"] + 1e-12)


def test_score_dict_normalises_and_pivots():
    frame = pd.DataFrame(
        {"arm": ["a", "a", "a", "b"], "env": ["t1", "t1", "t2", "t1"], "final": [1000.0, 500.0, 0.0, 250.0]}
    )
    scores, tasks = aggregate.score_dict(frame, "final")
    assert tasks == ["t1", "t2"]
    np.testing.assert_allclose(scores["a"], [[1.0, 0.0], [0.5, np.nan]])
    np.testing.assert_allclose(scores["b"], [[0.25, np.nan]])


def test_improvement_interval_is_wilson_at_the_delong_effective_n():
    rng = np.random.default_rng(3)
    x, y = rng.normal(0.5, 1, 8), rng.normal(0, 1, 6)
    psi = (x[:, None] > y[None, :]) + 0.5 * (x[:, None] == y[None, :])
    p = psi.mean()
    var = np.var(psi.mean(1), ddof=1) / 8 + np.var(psi.mean(0), ddof=1) / 6  # DeLong
    n = p * (1 - p) / var
    z = sps.norm.ppf(0.975)  # Wilson (1927) at n
    centre, half = (
        (p + z**2 / (2 * n)) / (1 + z**2 / n),
        z / (1 + z**2 / n) * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)),
    )
    point, low, high = aggregate.improvement_interval([x], [y])
    assert (point, low, high) == pytest.approx((p, centre - half, centre + half))
    _, low, high = aggregate.improvement_interval([x + 10], [y])  # p = 1: no variance, still an interval
    assert 0.5 < low < 1 and high == 1


@pytest.mark.parametrize("n, m, tasks", [(2, 5, 1), (3, 4, 3), (5, 5, 2), (10, 11, 3)])
def test_improvement_interval_contains_its_point_at_0_and_1(n, m, tasks):
    x, y = [np.arange(n) + 100.0] * tasks, [np.arange(m, dtype=float)] * tasks
    for a, b, p in ((x, y, 1.0), (y, x, 0.0)):  # rounding once put a bound 1e-17 past p
        point, low, high = aggregate.improvement_interval(a, b)
        assert point == p and low <= point <= high


def test_normalised_label_states_the_normalisation():
    assert aggregate.normalised_label() == "normalised score (return / 1000)"
    assert aggregate.normalised_label((-500, 500), "final return") == "normalised score ((final return + 500) / 1000)"
    assert aggregate.normalised_label((100, 600)) == "normalised score ((return - 100) / 500)"
    assert aggregate.normalize(600, 100, 600) == 1.0
