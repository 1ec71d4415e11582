"""Verdicts on planted data written run by run (exact per-seed scores, not the synthetic
generator's noise model): scopes, floor tasks, the no-variance case, initdist minimum effects,
messages, multiplicity and the claims file's pre-registration rules."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import synthetic
from ablate_rl.analysis import claims as cl
from ablate_rl.analysis import contrast as ct
from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS
from ablate_rl.analysis.load import load_runs
from ablate_rl.analysis.stats import benjamini_hochberg
from ablate_rl.analysis.verdicts import verdict_text, write_claims

SPREAD = np.array([-6.0, -3.0, 0.0, 3.0, 6.0])  # five seeds around each planted mean


def plant(root: Path, means: dict, initial: float = 0.0, spread=SPREAD, study: str = "s", state=None) -> Path:
    """Runs whose last three evaluations equal `means[arm][env] + spread[seed]` exactly and whose
    first is `initial` (a task mean of 0 with `initial` 0: every run stays at the floor)."""
    for arm, by_env in means.items():
        for env, mean in by_env.items():
            for seed, d in enumerate(spread):
                final = max(mean + d, 0.0) if mean > 0 else 0.0
                start = initial if mean > 0 else 0.0
                synthetic.write_run(
                    root / study,
                    {"algo": "td3", "init": arm, "env": env},
                    study=study,
                    seed=seed,
                    returns=[start, (start + final) / 2, final, final, final, final],
                    steps=5000,
                    eval_every=1000,
                    state=(state or {}).get((arm, env, seed), "completed"),
                )
    return root


def claim(**kw) -> dict:
    return {"id": "c", "quote": "q", "section": "§4", "study": "s", "a": "x", "b": "y", "metric": "final", **kw}


def verdicts(root, entries, **defaults) -> pd.DataFrame:
    parsed, settings = cl.parse_claims({"defaults": defaults, "claims": entries})
    return cl.evaluate(load_runs(root, use_cache=False), parsed, settings, use_cache=False).set_index("id")


# --- scopes -------------------------------------------------------------------------------------


def test_opposite_per_task_effects_are_not_equivalent_under_each(tmp_path):
    """+89 on one task, -78 on the other: each is far outside ±50, the mean (5.5) is not."""
    root = plant(tmp_path, {"x": {"t1": 589, "t2": 422}, "y": {"t1": 500, "t2": 500}})
    rows = verdicts(
        root,
        [claim(id="each", expect="equivalent", scope="each"), claim(id="mean", expect="equivalent", scope="mean")],
    )
    assert rows.loc["each", "verdict"] == "contradicted"
    assert rows.loc["each", "decided_by"] in ("t1", "t2")
    assert abs(rows.loc["each", "diff"]) > 50  # the row shows the deciding task, not the mean
    assert rows.loc["mean", "verdict"] == "supported"  # what averaging over tasks would have said
    assert rows.loc["mean", "diff"] == pytest.approx((89 - 78) / 2)


@pytest.mark.parametrize(
    "scope, verdict",
    [("each", "not significant"), ("some", "supported"), ("mean", "supported")],
)
def test_an_effect_on_one_task_of_two_by_scope(tmp_path, scope, verdict):
    root = plant(tmp_path, {"x": {"t1": 700, "t2": 500}, "y": {"t1": 500, "t2": 500}})
    assert verdicts(root, [claim(scope=scope)]).loc["c", "verdict"] == verdict


@pytest.mark.parametrize("scope, verdict", [("each", "contradicted"), ("some", "supported"), ("mean", "too small")])
def test_effects_in_both_directions_by_scope(tmp_path, scope, verdict):
    """x beats y by 200 on t1 and loses by 180 on t2: `each` fails on t2, `some` holds on t1,
    the mean (+10) is significant but below the minimum effect of 50."""
    root = plant(tmp_path, {"x": {"t1": 700, "t2": 320}, "y": {"t1": 500, "t2": 500}})
    assert verdicts(root, [claim(scope=scope)]).loc["c", "verdict"] == verdict


def test_some_is_contradicted_only_when_every_task_goes_the_other_way(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 300, "t2": 350}, "y": {"t1": 500, "t2": 500}})
    assert verdicts(root, [claim(scope="some")]).loc["c", "verdict"] == "contradicted"


def test_some_pays_for_its_tasks_with_bonferroni(tmp_path):
    """p for `some` is T times the smallest per-task p; `each` takes the largest, unadjusted."""
    root = plant(tmp_path, {"x": {"t1": 600, "t2": 640, "t3": 610}, "y": {"t1": 500, "t2": 500, "t3": 500}})
    rows = verdicts(root, [claim(id="some", scope="some"), claim(id="each", scope="each", study="s")])
    values = cl.metric_values(load_runs(root, use_cache=False), "s", "final", use_cache=False)
    p = [
        stats.ttest_ind(
            values.query("arm == 'x' and env == @t")["value"], values.query("arm == 'y' and env == @t")["value"]
        ).pvalue
        for t in ("t1", "t2", "t3")
    ]
    assert rows.loc["some", "p"] == pytest.approx(min(1, 3 * min(p)))
    assert rows.loc["each", "p"] == pytest.approx(max(p))
    assert rows.loc["some", "decided_by"] == "t2" and rows.loc["each", "decided_by"] == "t1"


# --- floor tasks and the no-variance case -------------------------------------------------------


def test_an_all_floor_task_is_not_informative_for_equivalence(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 0}, "y": {"t1": 0}})
    rows = verdicts(root, [claim(expect="equivalent", scope="each"), claim(id="ni", expect="not_less", scope="each")])
    for name in ("c", "ni"):
        assert rows.loc[name, "verdict"] == "not informative"
        assert "no arm leaves its initial return on t1" in rows.loc[name, "reason"]
        assert rows.loc[name, "floor_tasks"] == "t1"


def test_a_floor_task_beside_a_learning_one(tmp_path):
    """A -105 loss on the one task that learns, plus floor tasks: never non-inferior."""
    root = plant(tmp_path, {"x": {"t1": 395, "t2": 0, "t3": 0}, "y": {"t1": 500, "t2": 0, "t3": 0}})
    rows = verdicts(
        root,
        [
            claim(id="each", expect="not_less", scope="each"),
            claim(id="mean", expect="not_less", scope="mean"),
            claim(id="eq", expect="equivalent", scope="each"),
        ],
    )
    assert rows.loc["each", "verdict"] == "contradicted"
    assert rows.loc["mean", "verdict"] == "contradicted"  # the floor tasks are left out of the mean
    assert rows.loc["mean", "diff"] == pytest.approx(-105)
    assert "left out (at the floor): t2, t3" in rows.loc["mean", "flags"]
    assert rows.loc["eq", "verdict"] == "contradicted"


def test_equivalence_on_learning_tasks_with_one_floor_task_is_not_informative_under_each(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 502, "t2": 0}, "y": {"t1": 500, "t2": 0}})
    row = verdicts(root, [claim(expect="equivalent", scope="each")]).loc["c"]
    assert row["verdict"] == "not informative" and row["floor_tasks"] == "t2"


def test_a_run_that_barely_moves_does_not_leave_the_floor():
    assert not cl.leaves_initial_return([3.0, 4.0, 5.0, 4.0, 3.0], margin=50, alpha=0.05)  # significant, tiny
    assert not cl.leaves_initial_return([0.0, 200.0, 0.0, 0.0, 10.0], margin=50, alpha=0.05)  # one run, not the arm
    assert cl.leaves_initial_return([300.0, 280.0, 310.0], margin=50, alpha=0.05)
    assert cl.leaves_initial_return([100.0, 100.0], margin=50, alpha=0.05)  # all alike, above the margin


def test_constant_arms_give_no_p_of_zero():
    """No variance within either arm: a tie is no evidence (p = 1), and a gap has no t statistic
    (NaN, never the old p = 0), so neither equivalence nor a difference is 'certain'."""
    same = ct.contrast([np.zeros(5)], [np.zeros(5)])
    assert same.p_two_sided() == 1.0
    assert np.isnan(ct.test_p(same, "equivalent", 50))
    assert np.isnan(ct.test_p(same, "not_less", 50))
    gap = ct.contrast([np.full(5, 1000.0)], [np.zeros(5)])
    assert np.isnan(gap.p_two_sided())


def test_two_constant_arms_at_the_ceiling_are_not_informative(tmp_path):
    """Every run at 1000 in both arms (not the floor): the TOST is undefined, not p = 0."""
    root = plant(tmp_path, {"x": {"t1": 1000}, "y": {"t1": 1000}}, spread=np.zeros(5), initial=100.0)
    row = verdicts(root, [claim(expect="equivalent", scope="each")]).loc["c"]
    assert row["verdict"] == "not informative"
    assert "undefined" in row["reason"]


# --- initial action distributions ---------------------------------------------------------------


def _policy_csv(folder: Path, algo: str, values: dict, metric="action_sd") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    frame = pd.concat(
        pd.DataFrame({"algo": algo, "scheme": s, "policy": np.arange(len(v)), metric: v}) for s, v in values.items()
    )
    path = folder / f"initdist_{algo}_policies.csv"
    frame.to_csv(path, index=False)
    return path


def _initdist(tmp_path, values, **kw):
    _policy_csv(tmp_path / "data", "td3", values, kw.pop("metric", "action_sd"))
    entry = {"id": "c", "quote": "q", "section": "§4.1", "algo": "td3", "metric": "action_sd", **kw}
    parsed, settings = cl.parse_claims({"claims": [entry]})
    runset = load_runs(tmp_path, use_cache=False)
    return cl.evaluate(runset, parsed, settings, search=[tmp_path], use_cache=False).set_index("id").loc["c"]


def test_an_initdist_difference_of_1e_4_over_100_policies_is_not_supported(tmp_path):
    rng = np.random.default_rng(0)
    values = {"kaiming": 0.5001 + rng.normal(0, 1e-6, 100), "lecun": 0.5 + rng.normal(0, 1e-6, 100)}
    row = _initdist(tmp_path, values, a="kaiming", b="lecun", expect="greater")
    assert row["p"] < 0.01  # the bootstrap sees it ...
    assert row["verdict"] == "too small"  # ... but it is far below one histogram bin (0.04)
    assert row["test"].startswith("bootstrap over policies")


def test_an_initdist_difference_beyond_the_minimum_is_supported_and_equivalence_works(tmp_path):
    rng = np.random.default_rng(1)
    values = {"kaiming": 0.6 + rng.normal(0, 0.05, 100), "lecun": 0.4 + rng.normal(0, 0.05, 100)}
    values["orthogonal"] = 0.4 + rng.normal(0, 0.05, 100)
    assert _initdist(tmp_path, values, a="kaiming", b="lecun", expect="greater")["verdict"] == "supported"
    assert _initdist(tmp_path, values, a="orthogonal", b="lecun", expect="equivalent")["verdict"] == "supported"
    assert _initdist(tmp_path, values, a="kaiming", b="lecun", expect="equivalent")["verdict"] == "contradicted"
    one = _initdist(tmp_path, values, a="kaiming", b=0.5, expect="greater")  # one sample against a constant
    assert one["verdict"] == "supported" and one["diff"] == pytest.approx(np.mean(values["kaiming"]) - 0.5)


def test_the_bootstrap_contrast_agrees_with_welch_on_large_samples():
    rng = np.random.default_rng(2)
    x, y = rng.normal(0.1, 1, 400), rng.normal(0, 1, 400)
    boot = ct.bootstrap_contrast(x, y, resamples=20_000)
    welch = stats.ttest_ind(x, y, equal_var=False)
    low, high = boot.ci(0.95)
    ref = welch.confidence_interval(0.95)
    assert (low, high) == pytest.approx((ref.low, ref.high), abs=0.01)
    assert boot.p_two_sided() == pytest.approx(welch.pvalue, abs=0.01)


# --- messages, multiplicity, pre-registration ---------------------------------------------------


def test_an_effect_below_the_minimum_says_more_seeds_would_not_decide_it(tmp_path):
    spread = np.array([-25.0, -15.0, 0.0, 15.0, 25.0])
    root = plant(tmp_path, {"x": {"t1": 510}, "y": {"t1": 500}}, spread=spread)
    row = verdicts(root, [claim(scope="each")]).reset_index().iloc[0]
    assert row["verdict"] == "not significant" and row["seeds_needed"] <= 5
    expected = "not significant: effect 10 on t1 below the minimum of 50: more seeds would not decide it"
    assert verdict_text(row) == expected


def test_a_small_significant_effect_is_too_small(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 520}, "y": {"t1": 500}}, spread=np.array([-1.0, 0, 1, 0, 0]))
    row = verdicts(root, [claim(scope="each")]).reset_index().iloc[0]
    assert row["verdict"] == "too small"
    assert verdict_text(row).startswith("too small: significant, but the effect 20 is below the minimum of 50")


def test_report_wide_holm_and_benjamini_hochberg_beside_the_study_family(tmp_path):
    plant(tmp_path, {"x": {"t1": 600}, "y": {"t1": 500}})
    plant(tmp_path, {"x": {"t1": 530}, "y": {"t1": 500}}, study="u", spread=np.array([-30.0, -10, 0, 10, 30]))
    entries = [claim(id="s1", scope="each"), claim(id="u1", study="u", scope="each"), claim(id="own", origin="project")]
    rows = verdicts(tmp_path, entries)
    p = rows.loc[["s1", "u1"], "p"].to_numpy()
    assert rows.loc["s1", "family"] == 2 and rows.loc["u1", "family"] == 1  # the study's family
    assert rows.loc[["s1", "u1"], "p_holm_all"].to_numpy() == pytest.approx(
        np.minimum(1, np.maximum.accumulate(np.sort(p) * [2, 1]))[np.argsort(np.argsort(p))]
    )
    assert rows.loc[["s1", "u1"], "q_bh_all"].to_numpy() == pytest.approx(stats.false_discovery_control(p))
    assert np.isnan(rows.loc["own", "p_holm_all"])  # the project's own claims are counted apart
    out = tmp_path / "out"
    parsed, settings = cl.parse_claims({"claims": entries})
    write_claims(load_runs(tmp_path, use_cache=False), parsed, settings, out, use_cache=False)
    md = (out / "claims.md").read_text()
    assert "2 claims of the paper" in md and "## The project's own claims" in md
    assert "Over all 2 tested claims of the paper (combined claims" in md


def test_benjamini_hochberg_by_hand():
    p = [0.01, 0.04, 0.03, np.nan, 0.2]
    # sorted 0.01, 0.03, 0.04, 0.2 (m = 4): q = min over later of p_(i) m / i
    expected = [0.04, 0.04 * 4 / 3, 0.04 * 4 / 3, np.nan, 0.2]
    assert benjamini_hochberg(p) == pytest.approx(expected, nan_ok=True)


def test_a_margin_above_the_studys_minimum_effect_is_refused():
    entries = [claim(id="d"), claim(id="e", expect="equivalent", min_effect=80)]
    with pytest.raises(cl.ClaimError, match=r"\(e\): margin 80 exceeds the smallest minimum effect 50"):
        cl.parse_claims({"claims": entries})
    with pytest.raises(cl.ClaimError, match=r"\(e\): min_effect=-5; allowed: a number > 0"):
        cl.parse_claims({"claims": [claim(id="e", expect="equivalent", min_effect=-5)]})
    with pytest.raises(cl.ClaimError, match="min_effect of \\['final'\\] is derived"):
        cl.parse_claims({"defaults": {"min_effect": {"final": 20}}, "claims": [claim()]})


def test_settings_derive_every_minimum_effect():
    defaults = {"kl_fraction": {"kl_mean": 0.5}, "score_range": [0, 100]}
    _, settings = cl.parse_claims({"defaults": defaults, "claims": []})
    assert settings.effect("kl_mean") == pytest.approx(0.005) and settings.effect("kl_peak") == pytest.approx(0.01)
    assert settings.effect("final") == pytest.approx(5) and settings.effect("auc_spread") == pytest.approx(2.5)
    assert settings.effect("edge_mass") == 0.05


def test_scope_words_must_be_words_of_the_quote():
    with pytest.raises(cl.ClaimError, match="scope_words='for all environments' are not words of its quote"):
        cl.parse_claims({"claims": [claim(scope="each", scope_words="for all environments")]})
    with pytest.raises(cl.ClaimError, match="scope='every'"):
        cl.parse_claims({"claims": [claim(scope="every")]})


def test_the_claims_file_states_every_scope_and_marks_every_revision(tmp_path):
    parsed, settings = cl.load_claims(DEFAULT_CLAIMS)
    tested = [c for c in parsed if not c.all_of and not c.two_sd_of and c.study]
    assert all(c.scope_words and c.scope in ct.SCOPES for c in tested)
    assert all(c.revised_after_results and c.revised_after_results.startswith("2026-12-19") for c in tested)
    assert {c.origin for c in parsed if c.id.startswith("precision.")} == {"project"}
    assert all(c.origin == "paper" for c in parsed if not c.id.startswith("precision."))
    ids = {c.id for c in parsed}
    for needed in (
        "initdist.trpo.most_density_at_edges",
        "initdist.td3.kaiming_edges_hold_much_mass_by_clipping",
        "initdist.sac.lecun_like_orthogonal",
        "ppo_adaptive_extra.combination_beats_vanilla.final",
        "experiments.all_effects_above_two_sd",
    ):
        assert needed in ids, needed
    assert settings.effect("final") == 50 and settings.effect("kl_mean") == pytest.approx(0.0025)
    path = tmp_path / "claims.yaml"  # a file claim without its scope is refused
    path.write_text("claims:\n- {id: c, quote: q, section: s, study: s, a: x, b: y}\n")
    with pytest.raises(cl.ClaimError, match=r"\(c\): `scope` and `scope_words` are required"):
        cl.load_claims(path)


def test_the_paper_two_sd_claim_counts_the_supported_effects(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 700, "t2": 700}, "y": {"t1": 500, "t2": 500}})
    plant(root, {"x": {"t1": 580}, "y": {"t1": 500}}, study="u", spread=np.array([-60.0, -30, 0, 30, 60]))
    entries = [
        claim(id="big", scope="each"),
        claim(id="small", study="u", scope="each"),
        {"id": "sd", "quote": "q", "section": "§4", "two_sd_of": "paper"},
    ]
    rows = verdicts(root, entries)
    assert rows.loc["big", "two_sd"] == "2/2" and rows.loc["small", "verdict"] == "supported"
    assert rows.loc["small", "two_sd"] == "0/1"  # 80 points at a pooled SD of 47: below 2 SD
    assert rows.loc["sd", "verdict"] == "contradicted" and "small (0/1)" in rows.loc["sd", "reason"]


# --- KL survivorship ----------------------------------------------------------------------------


def test_a_run_that_diverged_before_its_first_update_counts_at_the_worst_kl(tmp_path):
    arms = {"none": {"adaptive": []}, "lrs+an": {"adaptive": ["lrs", "an"]}}
    kl = {"none": 0.02, "lrs+an": 0.02}
    synthetic.make_study(tmp_path, "p", arms, {"none": 100, "lrs+an": 600}, envs=("t1",), seeds=range(4), kl=kl)
    run = next((tmp_path / "p").glob("*adaptive=[[]lrs,an[]]*seed=0*"))
    (run / "train.csv").unlink()  # blew up before its first update
    status = (run / "status.json").read_text().replace('"completed"', '"diverged"')
    (run / "status.json").write_text(status)
    runset = load_runs(tmp_path, use_cache=False)
    values = cl.metric_values(runset, "p", "kl_peak", use_cache=False).set_index("run")["value"]
    assert len(values) == 8
    assert values[run.relative_to(tmp_path).as_posix()] == pytest.approx(values.max())
    dropped = cl.metric_values(runset, "p", "kl_peak", rule="drop", use_cache=False)
    assert len(dropped) == 7


# --- runs the loader leaves out; failed runs counted ---------------------------------------------


def test_a_diverged_run_the_loader_leaves_out_stays_out(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 600}, "y": {"t1": 500}})
    synthetic.write_run(  # a sixth x run: diverged, and on another budget than its arm's
        root / "s",
        {"algo": "td3", "init": "x", "env": "t1"},
        study="s",
        seed=5,
        returns=[0.0, 100.0],
        steps=9000,
        eval_every=1000,
        state="diverged",
    )
    runset = load_runs(root, use_cache=False)
    assert runset.issues["issue"].str.contains("budget steps=9000 differs").any()
    row = verdicts(root, [claim(scope="each")]).loc["c"]
    assert row["n_a"] == 5  # not scored at the floor
    assert row["diff"] == pytest.approx(100)
    also = tmp_path / "other"
    plant(also, {"x": {"t1": 600}, "y": {"t1": 500}}, state={("x", "t1", 4): "diverged"})
    assert verdicts(also, [claim(scope="each")]).loc["c", "n_a"] == 5  # an ordinary diverged run enters


def test_effect_tables_count_failed_runs(tmp_path):
    from ablate_rl.analysis import artefacts
    from ablate_rl.analysis.recipes import make_recipe

    root = plant(tmp_path, {"x": {"t1": 600}, "y": {"t1": 500}}, state={("x", "t1", 1): "failed"})
    ctx = artefacts.Context(load_runs(root, use_cache=False), tmp_path / "out")
    recipe = make_recipe({"name": "e", "kind": "effects", "study": "s", "baseline": "y"})[0]
    table = pd.read_csv(artefacts.build(ctx, recipe).files[0])
    assert (table["failed"] == 1).all() and (table["failed_base"] == 0).all()


# --- divergence cannot rescue an arm from "contradicted" ------------------------------------------


TEN = np.array([-25.0, -20, -14, -8, -3, 3, 8, 14, 20, 25])


def test_divergence_cannot_rescue_an_arm_from_contradicted(tmp_path):
    """x is 30 points below y on every seed: contradicted. Let two of x's ten seeds diverge (the
    floor): Welch's interval widens past significance, the ranks do not move, and the claim stays
    contradicted."""
    claims = [claim(scope="each")]
    calm = plant(tmp_path / "calm", {"x": {"t1": 470}, "y": {"t1": 500}}, spread=TEN)
    assert verdicts(calm, claims).loc["c", "verdict"] == "contradicted"
    bad = {("x", "t1", 0): "diverged", ("x", "t1", 9): "diverged"}
    root = plant(tmp_path / "div", {"x": {"t1": 470}, "y": {"t1": 500}}, spread=TEN, state=bad)
    for seed in (0, 9):  # they stopped after two evaluations: the rest scores the floor
        run = next((root / "s").glob(f"*init=x*seed={seed}*"))
        lines = (run / "eval.csv").read_text().splitlines()
        (run / "eval.csv").write_text("\n".join(lines[:3]) + "\n")
    row = verdicts(root, claims).loc["c"]
    assert row["p"] > 0.05  # Welch alone would have said "not significant"
    assert row["verdict"] == "contradicted" and "rank test" in row["flags"]
    assert row["p_against_rank"] < 0.01


def test_the_rank_test_is_only_asked_when_the_favoured_arm_diverged_more(tmp_path):
    root = plant(tmp_path, {"x": {"t1": 495}, "y": {"t1": 500}}, spread=TEN, state={("y", "t1", 0): "diverged"})
    row = verdicts(root, [claim(scope="each")]).loc["c"]
    assert np.isnan(row["p_against_rank"]) and row["verdict"] == "not significant"


def test_divergence_counts_only_the_runs_the_statistics_read(tmp_path):
    """A diverged run of another budget is left out of the scores: it must not be counted as a
    divergence of its arm either (nor its seed as an ended run)."""
    import json

    root = plant(tmp_path, {"x": {"t1": 495}, "y": {"t1": 500}}, state={("x", "t1", 0): "diverged"})
    counted = verdicts(root, [claim(scope="each")]).loc["c"]
    assert (counted["div_a"], counted["ended_a"]) == (1, 5)
    run = next((root / "s").glob("*init=x*seed=0*"))
    status = json.loads((run / "status.json").read_text())
    (run / "status.json").write_text(json.dumps({**status, "steps": 20000}))
    row = verdicts(root, [claim(scope="each")]).loc["c"]
    assert (row["div_a"], row["ended_a"], row["div_b"], row["ended_b"]) == (0, 4, 0, 5)


def test_rank_against_by_scope_against_scipy():
    x = [np.arange(5.0), np.arange(5.0) + 10]
    y = [np.arange(5.0) + 3, np.arange(5.0) + 8]
    p = [stats.mannwhitneyu(a, b).pvalue for a, b in zip(x, y)]
    assert ct.rank_against(x, y, "each", "greater") == pytest.approx(min(1, 2 * p[0]))  # task 2 goes the claim's way
    assert ct.rank_against(x, y, "some", "greater") == 1.0  # task 2 holds the claim up
    assert ct.rank_against(x, y, "each", "less") == pytest.approx(min(1, 2 * p[1]))
    assert ct.rank_against(x, y, "some", "less") == 1.0  # task 1 holds it up
    down = [a - 4 for a in x]  # both tasks below: the mean scope combines their one-sided z (Stouffer)
    one = [stats.mannwhitneyu(a, b, alternative="less").pvalue for a, b in zip(down, y)]
    total = sum(stats.norm.isf(q) for q in one) / np.sqrt(2)
    assert ct.rank_against(down, y, "mean", "greater") == pytest.approx(2 * stats.norm.sf(total))
    assert ct.rank_against(down, y, "mean", "less") == 1.0


def rank_rule_calibration(reps: int, effect_sd: float, p_div: float, fixed_div: int, tasks: int, level: float, seed=0):
    """Share of replications contradicted, Welch alone and with the rank rule: arm a (the arm
    "a > b" favours) is `effect_sd` SDs worse than b (SD 50, n = 10 per task); its runs diverge
    (score 0) with probability `p_div` in both arms, or exactly `fixed_div` of a's per task."""
    rng = np.random.default_rng(seed)
    hits = {"welch": 0, "rule": 0}
    for _ in range(reps):
        a, b, da, db = [], [], 0, 0
        for _t in range(tasks):
            x, y = rng.normal(500 - 50 * effect_sd, 50, 10), rng.normal(500, 50, 10)
            mx = np.arange(10) < fixed_div if fixed_div else rng.random(10) < p_div
            my = np.zeros(10, bool) if fixed_div else rng.random(10) < p_div
            x[mx], y[my] = 0.0, 0.0
            da, db = da + mx.sum(), db + my.sum()
            a.append(x)
            b.append(y)
        welch = ct.task_tests(ct.contrast(a, b), "greater", 50.0)[1] < level
        rank = da > db and ct.rank_against(a, b, "mean", "greater") < level
        hits["welch"] += welch
        hits["rule"] += welch or rank
    return {k: v / reps for k, v in hits.items()}


@pytest.mark.slow
def test_calibration_of_the_rank_rule():
    """The rows of docs/analysis.md's rank-rule calibration, at 500 replications (2000 there)."""
    null = rank_rule_calibration(500, 0.0, 0.1, 0, tasks=3, level=0.05)
    assert null["rule"] <= 0.045  # one-sided contradictions of a true null: nominal 0.025
    rescued = rank_rule_calibration(500, 3.0, 0.0, 2, tasks=1, level=0.05 / 20, seed=1)
    calm = rank_rule_calibration(500, 3.0, 0.0, 0, tasks=1, level=0.05 / 20, seed=2)
    assert rescued["welch"] < calm["welch"] - 0.1  # divergence hides the effect from Welch ...
    assert rescued["rule"] >= calm["rule"] - 0.03  # ... not from the rule


# --- one-sample claims on a skewed positive metric ------------------------------------------------


def test_the_ratio_contrast_is_the_t_test_of_log_values():
    x = np.array([0.004, 0.02, 0.011, 0.05, 0.007, 0.013])
    c = ct.log_contrast([x], 0.01)
    ref = stats.ttest_1samp(np.log(x), np.log(0.01))
    gm = np.exp(np.log(x).mean())
    assert c.diff == pytest.approx(gm - 0.01)
    assert c.p_two_sided() == pytest.approx(ref.pvalue)
    low, high = c.ci(0.95)
    ci = ref.confidence_interval(0.95)  # of mean(log x): the geometric mean's interval, less c
    assert (low, high) == pytest.approx((np.exp(ci.low) - 0.01, np.exp(ci.high) - 0.01))
    bound = 0.0025  # H0: G - c <= 0.0025, i.e. mean(log x) <= log(0.0125)
    one = stats.ttest_1samp(np.log(x), np.log(0.0125), alternative="greater").pvalue
    assert c.p_greater(bound) == pytest.approx(one)
    assert ct.log_contrast([np.array([0.0, 0.1])], 0.01) is None  # not positive: the plain t test


def one_sample_calibration(reps: int, noise: str, n: int, seed: int = 0) -> dict:
    """Share of replications rejecting at one-sided 0.025: the t test of the mean at a true mean
    of c (low and high side) and the t test of log values at a true geometric mean of c."""
    rng = np.random.default_rng(seed)
    if noise == "lognormal":  # standardised lognormal's sigma = 1 (skewness 6.2)
        draw = rng.lognormal(0.0, 1.0, (reps, n))
        mean, gm = np.exp(0.5), 1.0
    else:  # gamma with shape k, scale 1: mean k, geometric mean exp(digamma(k))
        k = float(noise.removeprefix("gamma"))
        draw = rng.gamma(k, 1.0, (reps, n))
        mean, gm = k, float(np.exp(__import__("scipy").special.digamma(k)))
    t_low = stats.ttest_1samp(draw, mean, axis=1, alternative="less").pvalue < 0.025
    t_high = stats.ttest_1samp(draw, mean, axis=1, alternative="greater").pvalue < 0.025
    logs = np.log(draw)
    l_low = stats.ttest_1samp(logs, np.log(gm), axis=1, alternative="less").pvalue < 0.025
    l_high = stats.ttest_1samp(logs, np.log(gm), axis=1, alternative="greater").pvalue < 0.025
    rates = {"t_low": t_low, "t_high": t_high, "log_low": l_low, "log_high": l_high}
    return {k: float(v.mean()) for k, v in rates.items()}


def test_one_sample_calibration_on_skewed_positive_data():
    """The rows of docs/analysis.md's one-sample calibration (20 000 replications there)."""
    for n in (5, 10):
        skewed = one_sample_calibration(4000, "lognormal", n)
        assert skewed["t_low"] > 0.1  # the mean's t test: the audit's 11-18% on the low side
        assert skewed["log_low"] < 0.035 and skewed["log_high"] < 0.035
        gamma = one_sample_calibration(4000, "gamma2", n, seed=1)  # log of a gamma is left-skewed:
        assert gamma["log_low"] < 0.025 and gamma["log_high"] < 0.055  # the high side runs to ~2x
        assert max(gamma["log_low"], gamma["log_high"]) < gamma["t_low"]


@pytest.mark.parametrize(
    "text, reason",
    [
        ("", "unreadable"),
        ("algo,policy,action_sd\ntd3,0,0.1\n", "no column 'scheme'"),
        ("algo,scheme,policy,edge_mass\ntd3,kaiming,0,0.1\n", "no column 'action_sd'"),
        (
            "algo,scheme,policy,action_sd\ntd3,kaiming,0,abc\ntd3,kaiming,1,0.2\ntd3,lecun,0,0.1\ntd3,lecun,1,0.1\n",
            "fewer than 2",
        ),
    ],
)
def test_a_malformed_policies_file_is_one_reason_not_a_crash(tmp_path, text, reason):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "initdist_td3_policies.csv").write_text(text)
    entry = {
        "id": "c",
        "quote": "q",
        "section": "§4.1",
        "algo": "td3",
        "metric": "action_sd",
        "a": "kaiming",
        "b": "lecun",
    }
    parsed, settings = cl.parse_claims({"claims": [entry]})
    row = cl.evaluate(load_runs(tmp_path, use_cache=False), parsed, settings, search=[tmp_path], use_cache=False).iloc[
        0
    ]
    assert row["verdict"] == "not run" and reason in row["reason"]
