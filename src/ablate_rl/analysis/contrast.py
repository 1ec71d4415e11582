"""One contrast between two arms across tasks: estimate, Welch-type t interval, tests, power.

The contrast of arm A against arm B (or against a constant) over T tasks is

    D = (1/T) Σ_t (mean(A_t) - mean(B_t)),   SE² = (1/T²) Σ_t (s²(A_t)/n(A_t) + s²(B_t)/n(B_t)),

with Welch-Satterthwaite degrees of freedom. Runs of different tasks are independent, so
this is the textbook Welch interval of a linear contrast; for T = 1 it is `ttest_ind(equal_var=False)`.
The interval and the two-sided p-value come from the same t statistic, so they always agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy import stats

from .stats import finite, paper_pooled_std

ALPHA = 0.05
POWER = 0.8
EXPECTATIONS = ("greater", "less", "equivalent", "not_less")
DIRECTIONAL = ("greater", "less")
SCOPES = ("each", "some", "mean")


@dataclass
class Contrast:
    """The numbers of one contrast (NaN where undefined)."""

    diff: float
    se: float
    df: float
    tasks: int
    n_a: int
    n_b: int
    sd: float  # pooled within-arm SD (the planning SD of `seeds_needed`)
    two_sd: int  # tasks meeting the paper's |diff| > 2 * sqrt((s1² + s2²) / 2)
    one_sample: bool  # B is a constant

    def ci(self, confidence: float = 1 - ALPHA) -> tuple[float, float]:
        """Two-sided t interval at `confidence`."""
        if not np.isfinite(self.se) or self.df <= 0:
            return np.nan, np.nan
        half = stats.t.ppf(0.5 + confidence / 2, self.df) * self.se if self.se > 0 else 0.0
        return self.diff - half, self.diff + half

    def p_greater(self, bound: float = 0.0) -> float:
        """One-sided p of H0: D <= bound against D > bound."""
        return self._tail(self.diff - bound)

    def p_less(self, bound: float = 0.0) -> float:
        """One-sided p of H0: D >= bound against D < bound."""
        return self._tail(bound - self.diff)

    def p_two_sided(self) -> float:
        tails = (self.p_greater(), self.p_less())
        return min(1.0, 2 * min(tails)) if np.all(np.isfinite(tails)) else np.nan

    def _tail(self, distance: float) -> float:
        if not np.isfinite(distance) or not np.isfinite(self.se) or self.df <= 0:
            return np.nan
        if self.se == 0:  # no variance within either arm: a tie is no evidence, and a gap is
            return 1.0 if distance <= 0 else np.nan  # no t statistic (never "certain", p = 0)
        return float(stats.t.sf(distance / self.se, self.df))


def _components(samples) -> list[tuple[float, float, int]]:
    """(mean, variance, n) of each sample with at least two finite values."""
    out = []
    for x in samples:
        x = finite(x)
        if len(x) >= 2:
            out.append((float(x.mean()), float(np.var(x, ddof=1)), len(x)))
    return out


def contrast(a_tasks, b_tasks=None, constant: float | None = None) -> Contrast:
    """Contrast of A against B over tasks (`a_tasks[t]`, `b_tasks[t]`: the runs of task t),
    or of A against `constant`. Tasks where either arm has fewer than two runs are left out."""
    one_sample = b_tasks is None
    pairs = []
    for t, a in enumerate(a_tasks):
        ca = _components([a])
        cb = [(float(cast(float, constant)), 0.0, 0)] if one_sample else _components([b_tasks[t]])
        if ca and cb:
            pairs.append((ca[0], cb[0]))
    T = len(pairs)
    if T == 0:
        return Contrast(np.nan, np.nan, np.nan, 0, 0, 0, np.nan, 0, one_sample)
    diff = float(np.mean([a[0] - b[0] for a, b in pairs]))
    parts = [(v / n / T**2, n) for a, b in pairs for (_, v, n) in (a, b) if n > 0]
    var = sum(p for p, _ in parts)
    denominator = sum(p**2 / (n - 1) for p, n in parts)
    df = var**2 / denominator if denominator > 0 else float(sum(n - 1 for _, n in parts))
    variances = [v for a, b in pairs for (_, v, n) in (a, b) if n > 0]
    two_sd = (
        0
        if one_sample
        else sum(abs(a[0] - b[0]) > 2 * paper_pooled_std(np.sqrt(a[1]), np.sqrt(b[1])) for a, b in pairs)
    )
    return Contrast(
        diff,
        float(np.sqrt(var)),
        float(df),
        T,
        sum(a[2] for a, _ in pairs),
        sum(b[2] for _, b in pairs),
        float(np.sqrt(np.mean(variances))),
        int(two_sd),
        one_sample,
    )


def test_p(c: Contrast, expect: str, margin: float) -> float:
    """p-value of the test whose rejection supports the claim.

    greater / less: two-sided test of D = 0; equivalent: TOST of |D| >= margin;
    not_less: one-sided non-inferiority test of D <= -margin.
    """
    if expect in ("greater", "less"):
        return c.p_two_sided()
    if expect == "equivalent":
        return max(c.p_greater(-margin), c.p_less(margin))
    if expect == "not_less":
        return c.p_greater(-margin)
    raise ValueError(f"expect={expect!r}; allowed: {list(EXPECTATIONS)}")


def against_p(c: Contrast, expect: str, margin: float) -> float:
    """p-value of the test whose rejection contradicts the claim.

    greater / less: the same two-sided test (the sign decides); equivalent: D lies beyond
    the margin on the side of the estimate; not_less: D < -margin.
    """
    if expect in ("greater", "less"):
        return c.p_two_sided()
    if expect == "equivalent":
        return c.p_greater(margin) if c.diff >= 0 else c.p_less(-margin)
    return c.p_less(-margin)


def power(
    n: int, tasks: int, effect: float, sd: float, expect: str, alpha: float = ALPHA, one_sample: bool = False
) -> float:
    """Power with n runs per arm and task on `tasks` tasks when the true contrast is `effect`
    (greater/less/not_less) or 0 with margin `effect` (equivalent), within-arm SD `sd`."""
    arms = 1 if one_sample else 2
    se = sd * np.sqrt(arms / (n * tasks))
    df = arms * tasks * (n - 1)
    if se == 0:
        return 1.0
    nc = abs(effect) / se
    if expect in ("greater", "less"):
        crit = stats.t.ppf(1 - alpha / 2, df)
        return float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))
    crit = stats.t.ppf(1 - alpha, df)
    if expect == "not_less":  # true D = 0, margin `effect`
        return float(stats.nct.sf(crit, df, nc))
    return float(max(0.0, 2 * stats.nct.sf(crit, df, nc) - 1))  # TOST at D = 0


def seeds_needed(
    tasks: int,
    effect: float,
    sd: float,
    expect: str,
    alpha: float = ALPHA,
    target: float = POWER,
    one_sample: bool = False,
    max_n: int = 10_000,
) -> float:
    """Smallest runs per arm and task giving `target` power for the stated minimum effect
    `effect` (a priori: the observed difference is not used). NaN without an SD; inf past `max_n`."""
    if not (np.isfinite(sd) and np.isfinite(effect) and effect > 0 and tasks > 0):
        return np.nan
    if power(max_n, tasks, effect, sd, expect, alpha, one_sample) < target:
        return np.inf
    low, high = 2, max_n
    while low < high:
        mid = (low + high) // 2
        low, high = (mid + 1, high) if power(mid, tasks, effect, sd, expect, alpha, one_sample) < target else (low, mid)
    return float(low)


@dataclass
class RatioContrast:
    """A one-sample contrast of strictly positive values against a constant c > 0 on the log
    scale: the runs' geometric mean G against c, by the t test of mean(log x) - log c (the t test
    of the arithmetic mean rejects far above its level on right-skewed positive data such as a
    run's mean KL; docs/analysis.md, "Calibration"). Estimates and bounds are in the metric's unit,
    G - c."""

    log: Contrast
    constant: float

    diff = property(lambda self: self.constant * np.expm1(self.log.diff))
    se = property(lambda self: self.log.se)
    df = property(lambda self: self.log.df)
    tasks = property(lambda self: self.log.tasks)
    n_a = property(lambda self: self.log.n_a)
    n_b = property(lambda self: self.log.n_b)
    sd = property(lambda self: self.log.sd)  # on the log scale (see log_effect)
    two_sd = property(lambda self: self.log.two_sd)
    one_sample = property(lambda self: True)

    def log_effect(self, effect: float) -> float:
        """An effect in the metric's unit above c, as a log ratio."""
        return float(np.log1p(effect / self.constant))

    def _bound(self, bound: float) -> float:
        return float(np.log1p(bound / self.constant)) if bound > -self.constant else -np.inf

    def ci(self, confidence: float = 1 - ALPHA) -> tuple[float, float]:
        low, high = self.log.ci(confidence)
        return self.constant * np.expm1(low), self.constant * np.expm1(high)

    def p_greater(self, bound: float = 0.0) -> float:
        return self.log.p_greater(self._bound(bound))

    def p_less(self, bound: float = 0.0) -> float:
        return self.log.p_less(self._bound(bound))

    def p_two_sided(self) -> float:
        return self.log.p_two_sided()


def log_contrast(a_tasks, constant: float) -> RatioContrast | None:
    """RatioContrast of `a_tasks` against `constant`, or None where a value is not positive."""
    values = [finite(x) for x in a_tasks]
    if constant <= 0 or any((x <= 0).any() for x in values):
        return None
    return RatioContrast(contrast([np.log(x) for x in values], constant=float(np.log(constant))), constant)


@dataclass
class BootstrapContrast:
    """The difference of means of two samples of policies (or of one sample against a
    constant) with its percentile-bootstrap distribution `draws`: the initial action
    distributions are statistics of independently initialised policies, a sample like any
    other. p-values invert the percentile interval: p of H0 D <= bound is the share of
    draws at or below the bound (with the usual +1 in numerator and denominator)."""

    diff: float
    draws: np.ndarray
    n_a: int
    n_b: int
    sd: float
    one_sample: bool
    tasks: int = 1
    two_sd: int = 0

    @property
    def se(self) -> float:
        return float(np.std(self.draws, ddof=1))

    @property
    def df(self) -> float:
        return np.inf

    def ci(self, confidence: float = 1 - ALPHA) -> tuple[float, float]:
        low, high = np.quantile(self.draws, [0.5 - confidence / 2, 0.5 + confidence / 2])
        return float(low), float(high)

    def p_greater(self, bound: float = 0.0) -> float:
        return float((1 + np.sum(self.draws <= bound)) / (len(self.draws) + 1))

    def p_less(self, bound: float = 0.0) -> float:
        return float((1 + np.sum(self.draws >= bound)) / (len(self.draws) + 1))

    def p_two_sided(self) -> float:
        return min(1.0, 2 * min(self.p_greater(), self.p_less()))


def bootstrap_contrast(a, b=None, constant: float | None = None, resamples: int = 10_000, seed: int = 0):
    """BootstrapContrast of mean(a) - mean(b) (or - constant), resampling each sample."""
    rng = np.random.default_rng(seed)
    a = finite(a)
    draws = a[rng.integers(0, len(a), (resamples, len(a)))].mean(axis=1)
    if b is None:
        k = cast(float, constant)
        diff, draws, n_b, sd = float(a.mean() - k), draws - k, 0, np.std(a, ddof=1)
    else:
        b = finite(b)
        draws = draws - b[rng.integers(0, len(b), (resamples, len(b)))].mean(axis=1)
        diff, n_b = float(a.mean() - b.mean()), len(b)
        sd = paper_pooled_std(np.std(a, ddof=1), np.std(b, ddof=1))
    return BootstrapContrast(diff, draws, len(a), n_b, float(sd), b is None)


# --- a claim's scope over tasks -----------------------------------------------------------------


@dataclass
class Decision:
    """What one claim's tests say over its tasks: `p` (its rejection supports the claim),
    `p_against` (its rejection contradicts it), whether every effect that supports it reaches
    the minimum effect (`large_enough`), and the task that decides (`decided_by`, '' = the mean)."""

    p: float
    p_against: float
    large_enough: bool
    decided_by: str
    shown: Contrast | RatioContrast | BootstrapContrast  # the contrast the row shows
    per_task: dict


def task_tests(c, expect: str, margin: float) -> tuple[float, float, bool]:
    """(p for, p against, large enough) of one contrast. A directional claim is supported by
    a significant estimate in its direction that reaches the minimum effect, contradicted by a
    significant estimate against it (of any size)."""
    if expect in DIRECTIONAL:
        p2 = c.p_two_sided()
        right = np.sign(c.diff) == (1 if expect == "greater" else -1)
        wrong = c.diff != 0 and not right
        return (p2 if right else 1.0), (p2 if wrong else 1.0), bool(right and abs(c.diff) >= margin)
    return test_p(c, expect, margin), against_p(c, expect, margin), True


def decide(contrasts: dict, scope: str, expect: str, margin: float, mean=None) -> Decision:
    """The claim's tests from its per-task contrasts (`{task: contrast}`) by its scope:

    each: every task must hold (intersection-union: p = max over tasks, no correction);
    contradicted when one task is (Bonferroni over the T tasks);
    some: one task holding suffices (p = T x min over the tasks large enough, Bonferroni);
    contradicted when every task is (intersection-union);
    mean: the contrast of the mean over tasks (`mean`)."""
    tests = {t: task_tests(c, expect, margin) for t, c in contrasts.items()}
    T = len(tests)
    if scope == "mean":
        p, against, large = task_tests(mean, expect, margin)
        return Decision(p, against, large, "", mean, tests)
    fors = {t: v[0] for t, v in tests.items()}
    againsts = {t: v[1] for t, v in tests.items()}
    if scope == "each":
        worst = max(fors, key=lambda t: (np.nan_to_num(fors[t], nan=np.inf), t))
        p = np.nan if any(np.isnan(v) for v in fors.values()) else fors[worst]
        against = min(1.0, T * np.nanmin(list(againsts.values()))) if T else np.nan
        large = all(v[2] for v in tests.values())
        return Decision(p, against, large, worst, contrasts[worst], tests)
    if scope != "some":
        raise ValueError(f"scope={scope!r}; allowed: {list(SCOPES)}")
    witnesses = {t: v for t, v in fors.items() if tests[t][2] and np.isfinite(v)}
    pool = witnesses or {t: v for t, v in fors.items() if np.isfinite(v)} or fors
    best = min(pool, key=lambda t: (np.nan_to_num(pool[t], nan=np.inf), t))
    p = min(1.0, T * pool[best]) if np.isfinite(pool[best]) else np.nan
    against = max(againsts.values()) if againsts else np.nan
    return Decision(p, against, bool(witnesses), best, contrasts[best], tests)


def rank_against(a_tasks, b_tasks, scope: str, expect: str) -> float:
    """p of the rank test whose rejection contradicts a directional claim (Mann-Whitney U per
    task, two-sided; tasks combined by the claim's scope as `decide` combines Welch's tests:
    each = Bonferroni over tasks, some = every task, mean = Stouffer over the tasks' one-sided z).

    Ranks do not widen when runs score the floor, so this is the test that keeps a divergence
    from hiding an effect against the arm that diverged (docs/analysis.md, "No survivorship")."""
    sign = 1 if expect == "greater" else -1  # the claim's direction
    against, z = [], []
    for x, y in zip(a_tasks, b_tasks):
        x, y = finite(x), finite(y)
        if len(x) < 2 or len(y) < 2:
            continue
        two = stats.mannwhitneyu(x, y, alternative="two-sided")
        shift = np.sign(two.statistic / (len(x) * len(y)) - 0.5)  # +1: a tends above b
        against.append(float(two.pvalue) if shift == -sign else 1.0)
        side = "less" if sign == 1 else "greater"  # one-sided against the claim
        z.append(float(stats.norm.isf(stats.mannwhitneyu(x, y, alternative=side).pvalue)))
    if not against:
        return np.nan
    T = len(against)
    if scope == "each":
        return min(1.0, T * min(against))
    if scope == "some":
        return max(against)
    total = float(np.sum(z) / np.sqrt(T))
    return float(min(1.0, 2 * stats.norm.sf(total))) if total > 0 else 1.0
