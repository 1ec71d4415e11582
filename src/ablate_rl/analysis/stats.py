"""Two-sample statistics: bootstrap CIs, effect sizes, tests, Holm correction, power.

Thin, tested wrappers over `scipy.stats`; each takes plain arrays (NaNs dropped).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import special, stats

CONFIDENCE = 0.95


def finite(x) -> np.ndarray:
    """The finite values of `x` as a 1-D float array."""
    x = np.asarray(x, dtype=float).ravel()
    return x[np.isfinite(x)]


def bootstrap_ci(samples, statistic, *, confidence=CONFIDENCE, n_resamples=5000, method="BCa", seed=0, axis=0) -> tuple:
    """`scipy.stats.bootstrap` CI of `statistic(*samples, axis)`, resampling each sample
    independently. BCa falls back to percentile where BCa is undefined (constant data);
    fewer than two values in any sample give NaN."""
    if min(np.shape(s)[axis] for s in samples) < 2:
        return np.nan, np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # DegenerateDataWarning on constant samples
        for how in dict.fromkeys([method, "percentile"]):
            ci = stats.bootstrap(
                samples,
                statistic,
                n_resamples=n_resamples,
                confidence_level=confidence,
                method=how,
                rng=np.random.default_rng(seed),
                axis=axis,
                vectorized=True,
            )
            low, high = ci.confidence_interval
            if np.all(np.isfinite(low)) and np.all(np.isfinite(high)):
                break
    return low, high


def _mean(x, axis=-1):
    return np.mean(x, axis=axis)


def _mean_difference(x, y, axis=-1):
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


def mean_ci(x, **kw) -> tuple[float, float]:
    """Bootstrap CI of the mean of `x` (1-D, or column-wise for a 2-D `x` with axis=0)."""
    x = np.asarray(x, dtype=float)
    return bootstrap_ci((x,), _mean, **kw)


def mean_difference_ci(x, y, **kw) -> tuple[float, float]:
    """Two-sample bootstrap CI of mean(x) - mean(y)."""
    return bootstrap_ci((finite(x), finite(y)), _mean_difference, **kw)


def pooled_std(x, y) -> float:
    """Classic pooled standard deviation, sqrt(((n1-1)s1² + (n2-1)s2²) / (n1+n2-2))."""
    x, y = finite(x), finite(y)
    n1, n2 = len(x), len(y)
    if min(n1, n2) == 0 or n1 + n2 < 3:
        return np.nan
    # (n - 1) s² as a sum of squares, so that a one-run arm adds 0 rather than 0 × NaN
    squares = np.sum((x - x.mean()) ** 2) + np.sum((y - y.mean()) ** 2)
    return float(np.sqrt(squares / (n1 + n2 - 2)))


def paper_pooled_std(s1: float, s2: float) -> float:
    """The paper's pooled standard deviation, sqrt((s1² + s2²) / 2).

    The paper's public code computed sqrt(s1² + s2²) / 2, which is √2 too small and
    inflates every standardised effect by √2; this is the intended formula.
    """
    return float(np.sqrt((s1**2 + s2**2) / 2))


def two_sd_effect(x, y) -> bool:
    """The paper's criterion: |mean(x) - mean(y)| > 2 * paper_pooled_std(s_x, s_y)."""
    x, y = finite(x), finite(y)
    if len(x) < 2 or len(y) < 2:
        return False
    sd = paper_pooled_std(np.std(x, ddof=1), np.std(y, ddof=1))
    return bool(abs(x.mean() - y.mean()) > 2 * sd)


def hedges_correction(df: float) -> float:
    """Exact small-sample correction J(df) = Γ(df/2) / (√(df/2) Γ((df-1)/2)) ≈ 1 - 3/(4df-1)."""
    return float(np.exp(special.gammaln(df / 2) - special.gammaln((df - 1) / 2)) / np.sqrt(df / 2))


def cohens_d(x, y) -> float:
    """(mean(x) - mean(y)) / pooled_std(x, y)."""
    x, y = finite(x), finite(y)
    sd = pooled_std(x, y)
    if not np.isfinite(sd):
        return np.nan
    diff = x.mean() - y.mean()
    if sd == 0:
        return 0.0 if diff == 0 else np.copysign(np.inf, diff)
    return float(diff / sd)


def hedges_g(x, y) -> float:
    """Hedges' g: Cohen's d times the exact small-sample correction J(n1 + n2 - 2)."""
    n = len(finite(x)) + len(finite(y))
    return cohens_d(x, y) * hedges_correction(n - 2) if n >= 4 else np.nan


def welch_p(x, y) -> float:
    """Two-sided Welch t-test p-value (`scipy.stats.ttest_ind(equal_var=False)`)."""
    x, y = finite(x), finite(y)
    if len(x) < 2 or len(y) < 2:
        return np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = stats.ttest_ind(x, y, equal_var=False).pvalue
    if np.ptp(x) == 0 and np.ptp(y) == 0:  # both constant: equal means are no evidence, and unequal
        p = 1.0 if x.mean() == y.mean() else np.nan  # ones have no t statistic (as contrast.Contrast)
    return float(p)


def mann_whitney_p(x, y) -> float:
    """Two-sided Mann-Whitney U p-value (`scipy.stats.mannwhitneyu`)."""
    x, y = finite(x), finite(y)
    if len(x) < 1 or len(y) < 1:
        return np.nan
    return float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)


def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjusted p-values (NaNs stay NaN and do not count as tests).

    Sorted ascending, p_(i) is multiplied by (m - i + 1), made monotone by a running
    maximum, and capped at 1. Reject where adjusted <= alpha (family-wise error rate).
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    order = ok[np.argsort(p[ok], kind="stable")]
    m = len(order)
    scaled = p[order] * (m - np.arange(m))
    out[order] = np.minimum(np.maximum.accumulate(scaled), 1.0)
    return out


def benjamini_hochberg(pvalues) -> np.ndarray:
    """Benjamini-Hochberg adjusted p-values (q-values; `scipy.stats.false_discovery_control`).
    NaNs stay NaN and do not count. Reject where q <= alpha (false discovery rate)."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    ok = np.isfinite(p)
    if ok.any():
        out[ok] = stats.false_discovery_control(p[ok], method="bh")
    return out


def t_test_power(effect_size: float, n: int, alpha: float = 0.05) -> float:
    """Power of a two-sided two-sample t-test with n per group (noncentral t)."""
    df = 2 * n - 2
    nc = abs(effect_size) * np.sqrt(n / 2)
    crit = stats.t.ppf(1 - alpha / 2, df)
    return float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))


def seeds_needed(effect_size: float, alpha: float = 0.05, power: float = 0.8, max_n: int = 100_000) -> float:
    """Smallest seeds per arm with the given power to detect `effect_size` (Cohen's d / g).

    NaN when the effect is zero or undefined, inf beyond `max_n`; d = 0.5 gives 64.
    """
    if not np.isfinite(effect_size) or effect_size == 0:
        return np.nan
    if t_test_power(effect_size, max_n, alpha) < power:
        return np.inf
    low, high = 2, 2
    while t_test_power(effect_size, high, alpha) < power:
        low, high = high, high * 2
    while low < high:  # smallest n in [low, high] with enough power
        mid = (low + high) // 2
        low, high = (mid + 1, high) if t_test_power(effect_size, mid, alpha) < power else (low, mid)
    return float(low)
