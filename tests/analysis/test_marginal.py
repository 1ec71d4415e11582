"""The marginal analysis of a random design (analysis.marginal): planted effects are found, the
statistics match independent references (closed forms, scipy, simulation)."""

import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from ablate_rl.analysis import marginal as M
from ablate_rl.analysis.load import load_runs
from ablate_rl.analysis.report import build_all
from synthetic import write_run

SWITCHES = ("lrs", "an", "kl_cutoff", "kl_stop", "grad_clip")
INIT = M.Choice("init", "group", ("default", "naive", "xavier", "orthogonal"), "default")
CHOICES = [INIT, *(M.Choice(f"adaptive.{t}", "switch", ("off", "on"), "off") for t in SWITCHES)]


def planted(n: int, seed: int = 0, noise: float = 30.0, an: float = 200.0, lrs_x_clip: float = 0.0) -> pd.DataFrame:
    """``n`` configurations drawn uniformly: `an` adds ``an``, init=orthogonal adds 60, LRS with
    gradient clipping adds ``lrs_x_clip``; every other choice does nothing."""
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame({"env": "cartpole_swingup", "init": rng.choice(INIT.values, n)})
    for t in SWITCHES:
        frame[f"adaptive.{t}"] = rng.choice(["off", "on"], n)
    on = {t: (frame[f"adaptive.{t}"] == "on").to_numpy() for t in SWITCHES}
    mean = 300 + an * on["an"] + 60 * (frame["init"] == "orthogonal") + lrs_x_clip * (on["lrs"] & on["grad_clip"])
    frame["scores"] = [m + rng.normal(0, noise, 2) for m in mean]
    frame["score"] = frame["scores"].map(np.mean)
    frame["seeds"] = 2
    return frame


def test_a_planted_main_effect_ranks_first_and_significant_and_a_null_choice_does_not():
    configs = planted(48)
    _, ranking, fit = M.main_effects(configs, CHOICES, min_effect=50)
    assert fit is not None
    top = ranking.iloc[0]
    assert top["choice"] == "adaptive.an" and top["significant"] and top["ci_low"] < 200 < top["ci_high"]
    assert top["best"] == "on"
    nulls = ranking[ranking["choice"].isin([f"adaptive.{t}" for t in ("lrs", "kl_cutoff", "kl_stop", "grad_clip")])]
    assert not nulls["significant"].any()
    assert (ranking["p_holm"] >= ranking["p"]).all()
    assert list(ranking["rank"]) == list(range(1, len(CHOICES) + 1))


def test_a_planted_interaction_is_found_when_the_design_can_estimate_it():
    configs = planted(64, seed=1, lrs_x_clip=180)
    _, _, fit = M.main_effects(configs, CHOICES, min_effect=50)
    pairs = M.interactions(configs, CHOICES, fit, min_effect=50).set_index("pair")
    assert pairs["estimable"].all()
    assert pairs.loc["adaptive.lrs × adaptive.grad_clip", "significant"]
    assert pairs["significant"].sum() == 1
    assert (pairs["power"] > 0.05).all() and (pairs["power"] < 1).all()


def test_an_interaction_the_design_cannot_estimate_is_said_so():
    configs = planted(10, seed=2)
    _, ranking, fit = M.main_effects(configs, CHOICES, min_effect=50)
    assert fit is None and ranking.empty  # 9 coefficients + MIN_DF > 10 configurations
    pairs = M.interactions(configs, CHOICES, fit, min_effect=50)
    assert not pairs["estimable"].any() and pairs["why_not"].notna().all()


def test_ols_matches_the_normal_equations_and_scipy_linregress():
    rng = np.random.default_rng(3)
    x = np.c_[np.ones(30), rng.normal(size=(30, 3))]
    y = x @ [1.0, 2.0, -1.0, 0.5] + rng.normal(0, 0.3, 30)
    fit = M.ols(x, y)
    np.testing.assert_allclose(fit.beta, np.linalg.solve(x.T @ x, x.T @ y), rtol=1e-10)
    one = M.ols(x[:, :2], y)
    ref = sps.linregress(x[:, 1], y)
    np.testing.assert_allclose([one.beta[1], np.sqrt(one.cov[1, 1])], [ref.slope, ref.stderr], rtol=1e-10)
    t = one.beta[1] / np.sqrt(one.cov[1, 1])
    np.testing.assert_allclose(2 * sps.t.sf(abs(t), one.df), ref.pvalue, rtol=1e-8)


def test_a_choice_f_test_is_one_way_anova_alone_and_the_nested_model_f_with_others():
    configs = planted(40, seed=4)
    x, labels = M.design_matrix(configs, [INIT])
    f, p = M.wald_f(M.ols(x, configs["score"].to_numpy()), M._block(labels, "init"))
    groups = [configs.loc[configs["init"] == v, "score"] for v in INIT.values]
    ref = sps.f_oneway(*groups)
    np.testing.assert_allclose([f, p], [ref.statistic, ref.pvalue], rtol=1e-8)
    x, labels = M.design_matrix(configs, CHOICES)  # with every choice: F = ((RSS_r - RSS_f) / q) / (RSS_f / df)
    y = configs["score"].to_numpy()
    idx = M._block(labels, "init")
    rss = lambda a: float(np.sum((y - a @ np.linalg.lstsq(a, y, rcond=None)[0]) ** 2))  # noqa: E731
    full, restricted = rss(x), rss(np.delete(x, idx, axis=1))
    df = len(y) - x.shape[1]
    expected = ((restricted - full) / len(idx)) / (full / df)
    np.testing.assert_allclose(M.wald_f(M.ols(x, y), idx)[0], expected, rtol=1e-8)


def test_the_interaction_power_matches_a_simulation():
    """The share of simulated designs whose interaction F-test rejects at 0.05 (unadjusted) when
    an interaction of 50 is planted, against ``t_power`` at the true residual SD."""
    rng = np.random.default_rng(5)
    configs = planted(40, seed=6)
    x, _ = M.design_matrix(configs, CHOICES)
    xa, _ = M.columns_of(configs, CHOICES[1])
    xb, _ = M.columns_of(configs, CHOICES[5])
    full = np.c_[x, xa[:, 0] * xb[:, 0]]
    sd = 40.0
    unit = np.sqrt(np.linalg.inv(full.T @ full)[-1, -1])
    expected = M.t_power(50.0, sd * unit, len(full) - full.shape[1])
    rejections = 0
    for _ in range(1000):
        y = full @ np.r_[np.zeros(x.shape[1]), 50.0] + rng.normal(0, sd, len(full))
        rejections += M.wald_f(M.ols(full, y), [full.shape[1] - 1])[1] <= 0.05
    assert abs(rejections / 1000 - expected) < 0.045  # 3 binomial SDs at p = 0.5


def test_the_two_stage_bootstrap_is_scipys_percentile_bootstrap_with_one_seed_each():
    rng = np.random.default_rng(7)
    scores = [np.array([v]) for v in rng.normal(500, 80, 25)]
    boot = M.resample(scores, 20000, np.random.default_rng(8))
    ours = M._ci(boot.mean(axis=1))
    ref = sps.bootstrap((np.concatenate(scores),), np.mean, method="percentile", n_resamples=20000, rng=9)
    np.testing.assert_allclose(ours, ref.confidence_interval, atol=4.0)  # Monte Carlo error of the tails
    many = [rng.normal(500, 10, 3) + rng.normal(0, 200, 3) for _ in range(25)]  # noisy seeds widen the CI
    two_stage = np.ptp(M._ci(M.resample(many, 20000, np.random.default_rng(8)).mean(axis=1)))
    means_only = np.ptp(M._ci(M.resample([np.array([m.mean()]) for m in many], 20000, rng).mean(axis=1)))
    assert two_stage > 1.1 * means_only


def test_marginals_give_each_value_its_mean_percentile_and_cis():
    configs = planted(48)
    table = M.marginals(configs, CHOICES, n_resamples=500)
    an = table[(table["choice"] == "adaptive.an")].set_index("value")
    assert an.loc["on", "mean"] - an.loc["off", "mean"] > 150
    assert an.loc["on", "configs"] + an.loc["off", "configs"] == 48
    for value in ("on", "off"):
        row = an.loc[value]
        assert row["mean_low"] < row["mean"] < row["mean_high"] and row["p90_low"] <= row["p90"] <= row["p90_high"]
        scores = configs.loc[configs["adaptive.an"] == value, "score"]
        assert row["p90"] == pytest.approx(np.percentile(scores, 90)) and row["mean"] == pytest.approx(scores.mean())
    assert bool(an.loc["off", "reference"]) and not bool(an.loc["on", "reference"])


def test_a_scale_choice_enters_as_one_column_across_its_range():
    rng = np.random.default_rng(10)
    lr = M.Choice("algo.lr", "log_uniform", (1e-4, 1e-2), 1e-3)
    values = 10 ** rng.uniform(-4, -2, 40)
    configs = pd.DataFrame({"env": "t", "algo.lr": values, "seeds": 1})
    configs["score"] = 400 + 100 * np.log10(values / 1e-3) / 2 + rng.normal(0, 5, 40)  # +100 across the range
    configs["scores"] = [np.array([s]) for s in configs["score"]]
    _, ranking, _ = M.main_effects(configs, [lr], min_effect=50)
    assert ranking.iloc[0]["effect"] == pytest.approx(100, abs=10) and ranking.iloc[0]["best"] == "0.01"
    assert len(M.marginals(configs, [lr], n_resamples=200)) == M.BINS


def write_design(root, n=40, seed=0):
    """A design study folder as the planner and the runs leave it (study.json with its design)."""
    rng = np.random.default_rng(seed)
    study_dir = root / "ppo_random"
    jobs = []
    for _ in range(n):
        init = str(rng.choice(INIT.values))
        on = [t for t in SWITCHES if rng.random() < 0.5]
        for s in range(2):
            final = 300 + 250 * ("an" in on) + rng.normal(0, 20)
            overrides = {"algo": "ppo", "init": init, "adaptive": on, "env": "cartpole_swingup"}
            run = write_run(
                study_dir, overrides, study="ppo_random", seed=s, returns=np.full(6, final), steps=5000, eval_every=1000
            )
            jobs.append({"dir": run.name, "overrides": {"init": init, "adaptive": "[" + ",".join(on) + "]", "seed": s}})
    record = {
        "kind": "random",
        "configs": n,
        "seeds": 2,
        "seed": 0,
        "kept": n,
        "dropped": {},
        "choices": [
            {"key": c.key, "kind": c.kind, "values": list(c.values), "reference": c.reference} for c in CHOICES
        ],
    }
    (study_dir / "study.json").write_text(json.dumps({"study": "ppo_random", "jobs": jobs, "design": record}))
    return study_dir


def test_the_report_builds_the_marginal_analysis_of_a_design_study(tmp_path):
    write_design(tmp_path / "runs")
    runset = load_runs(tmp_path / "runs", use_cache=False)
    out = tmp_path / "figures"
    report = build_all(runset, [], out, n_resamples=300)
    (artefact,) = [a for a in report.artefacts if a.recipe.name == "ppo_random_marginal"]
    names = {p.name for p in artefact.files}
    assert {"ppo_random_marginal_cartpole_swingup.png", "ppo_random_marginal_cartpole_swingup.pdf"} <= names
    assert {
        "ppo_random_marginal.csv",
        "ppo_random_marginal_ranking.md",
        "ppo_random_marginal_interactions.csv",
    } <= names
    ranking = pd.read_csv(out / "ppo_random_marginal_ranking.csv")
    assert ranking.iloc[0]["choice"] == "adaptive.an" and ranking.iloc[0]["significant"]
    assert not any(a.recipe.name.startswith("ppo_random_curves") for a in report.artefacts)  # no 40-arm curves
    assert "ppo_random_marginal" in (out / "report.md").read_text()


def test_a_malformed_design_record_is_a_note_not_a_failure(tmp_path):
    study_dir = write_design(tmp_path / "runs", n=4)
    data = json.loads((study_dir / "study.json").read_text())
    data["design"]["choices"][0] = {"key": "init"}
    (study_dir / "study.json").write_text(json.dumps(data))
    report = build_all(load_runs(tmp_path / "runs", use_cache=False), [], tmp_path / "out", n_resamples=100)
    (artefact,) = [a for a in report.artefacts if a.recipe.name == "ppo_random_marginal"]
    assert not artefact.files and not artefact.failed and "design.choices[0]" in artefact.notes[0]


def test_the_design_is_set_against_the_one_factor_studies_of_the_runs_folder(tmp_path):
    """`an` helps by 250 in both; `lrs` helps by 200 in the one-factor study, by nothing in the design."""
    from synthetic import make_study

    write_design(tmp_path / "runs")
    arms = {"none": {"adaptive": []}, "an": {"adaptive": ["an"]}, "lrs": {"adaptive": ["lrs"]}}
    make_study(
        tmp_path / "runs",
        "ppo_adaptive",
        arms,
        {"none": 300, "an": 550, "lrs": 500},
        envs=("cartpole_swingup",),
        seeds=range(5),
        baseline={"adaptive": "none"},
    )
    build_all(load_runs(tmp_path / "runs", use_cache=False), [], tmp_path / "out", n_resamples=200)
    table = pd.read_csv(tmp_path / "out" / "ppo_random_marginal_vs_one_factor.csv").set_index("choice")
    assert set(table.index) == {"adaptive.an", "adaptive.lrs"} and set(table["vs"]) == {"none"}
    assert table.loc["adaptive.an", "same_verdict"] and table.loc["adaptive.an", "cis_overlap"]
    assert table.loc["adaptive.an", "design_effect"] == pytest.approx(250, abs=30)
    assert not table.loc["adaptive.lrs", "same_verdict"] and not table.loc["adaptive.lrs", "cis_overlap"]
