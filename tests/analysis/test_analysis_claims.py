"""Claims as data and their verdicts, checked on planted effects of known size."""

from __future__ import annotations

import itertools
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats

import synthetic
from ablate_rl.analysis import artefacts, completeness, outcomes
from ablate_rl.analysis import claims as cl
from ablate_rl.analysis import contrast as ct
from ablate_rl.analysis import verdicts as verdicts_module
from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS, DEFAULT_RECIPES, main
from ablate_rl.analysis.load import load_runs
from ablate_rl.analysis.recipes import load_recipes, make_recipe
from ablate_rl.config import layout

REPO = Path(__file__).resolve().parents[2]
ENVS = ("cartpole_balance", "cheetah_run")
INIT = {a: {"init": a} for a in ("lecun", "kaiming", "orthogonal")}


def claim(**kw) -> dict:
    return {
        "id": "c",
        "quote": "q",
        "section": "§4.1",
        "study": "s",
        "a": "orthogonal",
        "b": "lecun",
        "metric": "final",
        "expect": "greater",
        **kw,
    }


def verdicts(root, entries, **defaults):
    parsed, settings = cl.parse_claims({"defaults": defaults, "claims": entries})
    return cl.evaluate(load_runs(root, use_cache=False), parsed, settings, use_cache=False).set_index("id")


def study(tmp_path, finals, seeds=10, noise=30.0, name="s", seed=1, arms=INIT, **kw):
    synthetic.make_study(
        tmp_path, name, arms, finals, algo="td3", envs=ENVS, seeds=range(seeds), noise=noise, seed=seed, **kw
    )
    return tmp_path


# --- the contrast against scipy and closed forms -------------------------------------------------


def test_one_task_contrast_is_welchs_t_test():
    rng = np.random.default_rng(0)
    x, y = rng.normal(1, 1, 7), rng.normal(0, 2, 9)
    c = ct.contrast([x], [y])
    ref = stats.ttest_ind(x, y, equal_var=False)
    assert c.p_two_sided() == pytest.approx(ref.pvalue, rel=1e-10)
    low, high = c.ci(0.95)
    ref_ci = ref.confidence_interval(0.95)
    assert (low, high) == pytest.approx((ref_ci.low, ref_ci.high), rel=1e-10)
    one = ct.contrast([x], constant=0.3)
    assert one.p_two_sided() == pytest.approx(stats.ttest_1samp(x, 0.3).pvalue, rel=1e-10)


def test_multi_task_contrast_by_hand():
    a = [np.array([1.0, 2, 3]), np.array([10.0, 12, 14, 16])]
    b = [np.array([0.0, 1, 2, 3]), np.array([9.0, 10])]
    c = ct.contrast(a, b)
    parts = [np.var(x, ddof=1) / len(x) / 4 for x in (*a, *b)]
    df = sum(parts) ** 2 / sum(p**2 / (len(x) - 1) for p, x in zip(parts, (*a, *b)))
    assert c.diff == pytest.approx(((2 - 1.5) + (13 - 9.5)) / 2)
    assert c.se == pytest.approx(np.sqrt(sum(parts)))
    assert c.df == pytest.approx(df)
    assert c.p_two_sided() == pytest.approx(2 * stats.t.sf(c.diff / c.se, df))


def test_seeds_needed_is_a_priori_and_textbook():
    # one task, d = 0.5 at alpha 0.05 and power 0.8: the textbook 64 per group
    assert ct.seeds_needed(1, effect=0.5, sd=1.0, expect="greater") == 64
    # it depends on the stated minimum effect and the SD only, never on an observed difference
    assert ct.seeds_needed(4, effect=1.0, sd=2.0, expect="greater") == ct.seeds_needed(1, 0.5, 1.0, "greater") / 4
    n = ct.seeds_needed(2, effect=50, sd=80, expect="less", alpha=0.05 / 3)
    assert ct.power(n, 2, 50, 80, "less", 0.05 / 3) >= 0.8 > ct.power(n - 1, 2, 50, 80, "less", 0.05 / 3)


def test_tost_and_non_inferiority_against_one_sided_t_tests():
    rng = np.random.default_rng(1)
    x, y = rng.normal(0, 1, 12), rng.normal(0.1, 1, 12)
    c = ct.contrast([x], [y])
    lower = stats.ttest_ind(x + 0.8, y, equal_var=False, alternative="greater").pvalue
    upper = stats.ttest_ind(x - 0.8, y, equal_var=False, alternative="less").pvalue
    assert ct.test_p(c, "equivalent", 0.8) == pytest.approx(max(lower, upper), rel=1e-8)
    assert ct.test_p(c, "not_less", 0.8) == pytest.approx(lower, rel=1e-8)


# --- planted effects ----------------------------------------------------------------------------


def test_null_effect_is_not_significant(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 500})
    row = verdicts(root, [claim()]).loc["c"]
    assert row["verdict"] == "not significant"
    assert row["ci_low"] < 0 < row["ci_high"]
    assert np.isfinite(row["seeds_needed"])


def test_planted_effect_with_and_against_the_claim(tmp_path):
    root = study(tmp_path, {"lecun": 400, "kaiming": 500, "orthogonal": 600})
    rows = verdicts(
        root, [claim(id="with"), claim(id="against", expect="less"), claim(id="equal", expect="equivalent")]
    )
    assert rows.loc["with", "verdict"] == "supported"
    assert rows.loc["against", "verdict"] == "contradicted"
    assert rows.loc["equal", "verdict"] == "contradicted"  # 200 points is far outside the ±50 margin
    assert rows.loc["with", "diff"] == pytest.approx(200, abs=25)
    assert rows.loc["with", "two_sd"] == "2/2"


def test_equivalence_is_supported_when_the_interval_is_inside_the_margin(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 505}, noise=10.0)
    row = verdicts(root, [claim(expect="equivalent")]).loc["c"]
    assert row["verdict"] == "supported"
    assert -50 < row["ci_low"] and row["ci_high"] < 50


def test_underpowered_contrast_says_how_many_seeds(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 530}, seeds=3, noise=120.0)
    row = verdicts(root, [claim()]).loc["c"]
    assert row["verdict"] == "not significant"
    # a priori: 50 points at the pooled SD, 2 tasks, one claim in the family
    assert row["seeds_needed"] == ct.seeds_needed(2, 50.0, row["sd"], "greater")
    assert row["seeds_needed"] > 3


def test_contrast_between_two_non_baseline_arms(tmp_path):
    arms = {f"{i}{w}": {"init": i, "algo.warmup_steps": w} for i in ("lecun", "orthogonal") for w in (0, 10000)}
    finals = {"lecun0": 300, "lecun10000": 450, "orthogonal0": 600, "orthogonal10000": 600}
    root = study(
        tmp_path, finals, arms=arms, name="td3_warmstart", baseline={"init": "orthogonal", "algo.warmup_steps": 0}
    )
    rows = verdicts(
        root,
        [
            claim(
                id="warm",
                study="td3_warmstart",
                a={"init": "lecun", "algo.warmup_steps": 10000},
                b={"init": "lecun", "algo.warmup_steps": 0},
            )
        ],
    )
    assert rows.loc["warm", "verdict"] == "supported"
    assert rows.loc["warm", "a"] == "init=lecun, algo.warmup_steps=10000"
    assert rows.loc["warm", "diff"] == pytest.approx(150, abs=25)


def test_holm_family_is_the_claims_of_a_study(tmp_path):
    root = study(tmp_path, {"lecun": 480, "kaiming": 500, "orthogonal": 520}, seeds=5)
    study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 600}, name="t", seed=2)
    entries = [
        claim(id="s1"),
        claim(id="s2", b="kaiming"),
        claim(id="s3", a="kaiming", metric="auc"),
        claim(id="t1", study="t"),
    ]
    rows = verdicts(root, entries)
    s = rows.loc[["s1", "s2", "s3"]]
    p = s["p"].to_numpy()
    order = np.argsort(p)
    expected = np.minimum(np.maximum.accumulate(p[order] * (3 - np.arange(3))), 1)
    assert s["p_holm"].to_numpy()[order] == pytest.approx(expected)
    assert (s["family"] == 3).all()
    assert rows.loc["t1", "family"] == 1 and rows.loc["t1", "p_holm"] == rows.loc["t1", "p"]


def _ppo_kl_study(root, kl, seeds):
    """A PPO study of vanilla and LRS+AN whose runs' KL hovers around ``kl[arm]``."""
    arms = {"none": {"adaptive": []}, "lrs+an": {"adaptive": ["lrs", "an"]}}
    synthetic.make_study(root, "ppo_adaptive", arms, {"none": 100, "lrs+an": 600}, envs=ENVS, seeds=range(seeds), kl=kl)


def test_one_sample_claim_against_a_threshold(tmp_path):
    kl = {"none": 0.05, "lrs+an": 0.012}
    _ppo_kl_study(tmp_path, kl, seeds=6)
    rows = verdicts(
        tmp_path,
        [
            claim(id="above", study="ppo_adaptive", a="none", b=0.01, metric="kl_mean"),
            claim(id="cut", study="ppo_adaptive", a="lrs+an", b="none", metric="kl_mean", expect="less"),
        ],
    )
    assert rows.loc["above", "verdict"] == "supported"
    assert rows.loc["above", "diff"] == pytest.approx(0.04, abs=0.01)
    assert rows.loc["cut", "verdict"] == "supported"
    runset = load_runs(tmp_path, use_cache=False)
    for metric, direct in (("kl_mean", np.mean), ("kl_peak", np.max), ("kl_above", lambda k: np.mean(k > 0.01))):
        values = cl.metric_values(runset, "ppo_adaptive", metric, use_cache=False).set_index("run")["value"]
        for run in list(values.index)[:3]:
            kl = pd.read_csv(tmp_path / run / "train.csv")["approx_kl"].to_numpy()
            assert values[run] == pytest.approx(direct(kl)), (metric, run)


def test_kl_claims_read_the_exact_kl_where_the_runs_log_it(tmp_path):
    """PPO logs both: the exact KL (``kl``) decides, not the in-sample estimate ``approx_kl``."""
    _ppo_kl_study(tmp_path, {"none": 0.002, "lrs+an": 0.002}, seeds=3)
    for path in tmp_path.glob("ppo_adaptive/*/train.csv"):
        train = pd.read_csv(path)
        train.assign(kl=train["approx_kl"] + 0.02).to_csv(path, index=False)
    runset = load_runs(tmp_path, use_cache=False)
    values = cl.metric_values(runset, "ppo_adaptive", "kl_mean", use_cache=False).set_index("run")["value"]
    for run in values.index:
        assert values[run] == pytest.approx(pd.read_csv(tmp_path / run / "train.csv")["kl"].mean())


def test_missing_study_or_arm_is_not_run(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 500}, seeds=3)
    rows = verdicts(
        root,
        [
            claim(id="nostudy", study="nope"),
            claim(id="noarm", b="xavier"),
            {"id": "both", "quote": "q", "section": "§5", "all_of": ["nostudy", "noarm"]},
        ],
    )
    assert (rows["verdict"] == "not run").all()
    assert "xavier" in rows.loc["noarm", "reason"]


def test_composite_claims_need_every_part(tmp_path):
    root = study(tmp_path, {"lecun": 400, "kaiming": 500, "orthogonal": 600})
    rows = verdicts(
        root,
        [
            claim(id="p1"),
            claim(id="p2", b="kaiming"),
            claim(id="p3", expect="less"),
            {"id": "yes", "quote": "q", "section": "§5", "all_of": ["p1", "p2"]},
            {"id": "no", "quote": "q", "section": "§5", "all_of": ["p1", "p3"]},
        ],
    )
    assert rows.loc["yes", "verdict"] == "supported"
    assert rows.loc["no", "verdict"] == "contradicted"


def test_bad_claims_fail_naming_the_key():
    with pytest.raises(cl.ClaimError, match="metric='score'"):
        cl.parse_claims({"claims": [claim(metric="score")]})
    with pytest.raises(cl.ClaimError, match="unknown key"):
        cl.parse_claims({"claims": [claim(arm="x")]})
    with pytest.raises(cl.ClaimError, match="all_of names unknown"):
        cl.parse_claims({"claims": [{"id": "x", "quote": "q", "section": "s", "all_of": ["y"]}]})


# --- the repository's claims file ---------------------------------------------------------------


def _sweep_arms(path: Path) -> tuple[str, dict[str, list[str]]]:
    doc = yaml.safe_load(path.read_text())
    params = doc["hydra"]["sweeper"]["params"]
    factors = {k: [v.strip() for v in _split(str(params[k]))] for k in params if k not in ("env", "seed")}
    return doc["study"], factors


def _split(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return [*out, cur]


def _labels(values: list[str]) -> set[str]:
    return {"none" if v == "[]" else v.strip("[]").replace(",", "+") for v in values}


def test_the_recipes_name_real_studies_arms():
    """A recipe arm that is no arm of its study would silently drop out of the figure."""
    sweeps = dict(_sweep_arms(p) for p in layout.SWEEPS_DIR.glob("*.yaml"))
    checked = 0
    for r in load_recipes(DEFAULT_RECIPES):
        if not r.arms or r.study not in sweeps or len(sweeps[r.study]) != 1:
            continue
        (values,) = sweeps[r.study].values()
        assert {str(a) for a in r.arms} <= _labels(values), (r.name, r.arms, values)
        checked += 1
    assert checked >= 9  # the init, norm and adaptive figures


def test_the_recipes_label_real_arms():
    """A label for no arm of the study would leave the arm under its raw name (`k=v, k=v`)."""
    sweeps = dict(_sweep_arms(p) for p in layout.SWEEPS_DIR.glob("*.yaml"))
    checked = 0
    for r in load_recipes(DEFAULT_RECIPES):
        if not r.labels or r.study not in sweeps:
            continue
        factors = sweeps[r.study]
        if len(factors) == 1:
            (values,) = factors.values()
            arms = _labels(values)
        else:  # several factors: `key=value, key=value`, keys sorted (docs/analysis.md)
            combos = itertools.product(*(_labels(v) for _, v in sorted(factors.items())))
            arms = {", ".join(f"{k}={v}" for k, v in zip(sorted(factors), c)) for c in combos}
        assert set(r.labels) <= arms, (r.name, sorted(set(r.labels) - arms), sorted(arms))
        checked += 1
    assert checked >= 10  # the init, norm, adaptive and warm-start figures


def test_a_recipe_arm_the_study_lacks_is_not_drawn_silently(tmp_path):
    root = study(tmp_path, {"lecun": 400, "kaiming": 500, "orthogonal": 600}, seeds=3)
    ctx = artefacts.Context(load_runs(root, use_cache=False), tmp_path / "out")
    recipe = make_recipe({"name": "c", "kind": "curves", "study": "s", "arms": ["naive", "kaiming", "orthogonal"]})[0]
    built = artefacts.build(ctx, recipe)
    assert built.files == [] and "['naive'] are not arms of the study" in built.notes[0]


def test_the_claims_file_names_real_studies_arms_and_every_required_claim():
    parsed, _ = cl.load_claims(DEFAULT_CLAIMS)
    sweeps = dict(_sweep_arms(p) for p in layout.SWEEPS_DIR.glob("*.yaml"))
    for c in parsed:
        if c.all_of or c.two_sd_of or c.metric in cl.INITDIST_METRICS:
            continue
        factors = sweeps[c.study]
        for spec in (c.a, c.b):
            if isinstance(spec, (int, float)):
                continue
            if isinstance(spec, dict):
                assert all(str(v) in factors[k] for k, v in spec.items()), (c.id, spec)
            else:
                (values,) = factors.values()
                assert spec in _labels(values), (c.id, spec, values)
        tasks = yaml.safe_load((layout.SWEEPS_DIR / f"{c.study}.yaml").read_text())["hydra"]["sweeper"]["params"]["env"]
        assert set(c.tasks or ()) <= set(tasks.split(",")), c.id
    ids = " ".join(c.id for c in parsed)
    for needed in (
        "initdist.",
        "td3_init.",
        "td3_warmstart.warmstart_improves_lecun",
        "warmstart_below_orthogonal",
        "sac_init.",
        "trpo_init.lecun_slightly_above_xavier",
        "trpo_norm.normalisation_reduces_curve_variance",
        "td3_norm.normalisation_hurts",
        "sac_norm.normalisation_hurts",
        "lrs_an_beats_vanilla",
        "lrs_lowers_mean_kl",
        "an_filters_spikes",
        "kl_cutoff_beats_kl_stop",
        "kl_cutoff_beats_grad_clip",
        "kl_cutoff_holds_threshold",
        "best_ppo_combination",
        "orthogonal_best_overall",
    ):
        assert needed in ids, needed
    from ablate_rl.tools.initdist import study_schemes

    makefile = (REPO / "Makefile").read_text()  # `make figures` computes initdist_<algo>.csv from study <algo>_init
    assert "--study $*_init" in makefile
    schemes = {a: set(study_schemes(f"{a}_init").split(",")) for a in re.findall(r"initdist_(\w+)\.csv", makefile)}
    for c in parsed:
        if c.metric in cl.INITDIST_METRICS:
            arms = {x for x in (c.a, c.b) if not isinstance(x, (int, float))}
            assert arms <= schemes[c.algo], (c.id, schemes.get(c.algo))


def test_report_opens_with_the_claims_table(tmp_path):
    runs = study(
        tmp_path / "runs",
        {"naive": 400, "kaiming": 450, "orthogonal": 600},
        name="td3_init",
        seeds=4,
        arms={a: {"init": a} for a in ("naive", "kaiming", "orthogonal")},
        baseline={"init": "orthogonal"},
    )
    data = tmp_path / "out" / "data"
    data.mkdir(parents=True)
    rng = np.random.default_rng(0)
    # TD3: per-policy action SDs ordered naive < orthogonal < kaiming, far beyond the minimum effect
    _policies(data / "initdist_td3_policies.csv", "td3", {"naive": 0.2, "kaiming": 0.6, "orthogonal": 0.4}, rng)
    # TRPO: the same action SD everywhere; the means' spread and the edge mass ordered naive < orthogonal < xavier
    _policies(
        data / "initdist_trpo_policies.csv",
        "trpo",
        {"naive": 0.5, "orthogonal": 0.5, "xavier": 0.5},
        rng,
        mean_sd={"naive": 0.1, "orthogonal": 0.3, "xavier": 0.6},
        edge={"naive": 0.5, "orthogonal": 0.6, "xavier": 0.7},
    )
    assert main(["report", str(runs), "--out", str(tmp_path / "out"), "--quiet", "--resamples", "200"]) == 0
    report = (tmp_path / "out" / "report.md").read_text()
    assert report.index("## The paper's claims") < report.index("## Completeness")
    csv = (tmp_path / "out" / "claims.csv").read_text()
    assert "td3_init.orthogonal_beats_lecun.final" in csv
    md = (tmp_path / "out" / "claims.md").read_text()
    assert "[td3_init_curves](td3_init_curves.png)" in md
    assert "Orthogonal initialization outperforms all other schemes" in md
    frame = __import__("pandas").read_csv(tmp_path / "out" / "claims.csv").set_index("id")
    assert frame.loc["initdist.td3.kaiming_spreads_more_than_orthogonal", "verdict"] == "supported"
    assert frame.loc["initdist.td3.orthogonal_spreads_more_than_lecun", "verdict"] == "supported"
    assert frame.loc["initdist.sac.kaiming_spreads_more_than_orthogonal", "verdict"] == "not run"
    for claim in ("spreads_least", "spreads_means_less_than_xavier", "less_mass_at_edges_than_xavier"):
        assert frame.loc[f"initdist.trpo.lecun_{claim}", "verdict"] == "supported"
    assert frame.loc["initdist.trpo.lecun_spreads_least", "diff"] == pytest.approx(0.1 - 0.3, abs=0.01)
    # equal SDs in truth: at most a difference below the minimum effect
    assert frame.loc["initdist.trpo.xavier_spreads_more_than_orthogonal", "verdict"] in ("not significant", "too small")
    assert frame.loc["sac_init.kaiming_below_orthogonal.final", "verdict"] == "not run"


def _policies(path, algo, sd, rng, mean_sd=None, edge=None, n=100):
    """A per-policy initdist CSV (python -m ablate_rl.tools.initdist's `_policies.csv`) with planted means."""
    rows = []
    for scheme, s in sd.items():
        rows.append(
            pd.DataFrame(
                {
                    "algo": algo,
                    "scheme": scheme,
                    "policy": np.arange(n),
                    "action_sd": s + rng.normal(0, 0.02, n),
                    "edge_mass": (edge or {}).get(scheme, 0.1) + rng.normal(0, 0.02, n),
                    "mass_at_limits": 0.0,
                    "mean_action_sd": (mean_sd or {}).get(scheme, 0.1) + rng.normal(0, 0.02, n),
                }
            )
        )
    pd.concat(rows).to_csv(path, index=False)


def test_cli_contrast_of_any_pair(tmp_path, capsys):
    root = study(tmp_path, {"lecun": 400, "kaiming": 500, "orthogonal": 600})
    assert main(["contrast", str(root), "--study", "s", "--a", "kaiming", "--b", "lecun", "--quiet", "--no-cache"]) == 0
    out = capsys.readouterr().out
    assert "supported" in out and "kaiming" in out


# --- no survivorship ----------------------------------------------------------------------------


def _diverge(root: Path, study_name: str, init: str, seeds, keep: int = 6, state: str = "diverged") -> None:
    """Cut the runs' eval.csv after `keep` evaluations and mark them `state`."""
    for env, s in itertools.product(ENVS, seeds):
        run = root / study_name / synthetic.job_dirname({"algo": "td3", "init": init, "env": env, "seed": s})
        lines = (run / "eval.csv").read_text().splitlines()
        (run / "eval.csv").write_text("\n".join(lines[: keep + 1]) + "\n")
        status = json.loads((run / "status.json").read_text())
        (run / "status.json").write_text(json.dumps({**status, "state": state}))


def test_diverged_runs_score_the_floor_after_their_last_evaluation(tmp_path):
    root = study(tmp_path, {"lecun": 600, "kaiming": 500, "orthogonal": 500}, noise=10.0)
    _diverge(root, "s", "lecun", range(5))
    runset = load_runs(root, use_cache=False)
    floor = outcomes.run_outcomes(runset, "s", rule="floor")
    drop = outcomes.run_outcomes(runset, "s", rule="drop")
    bad = floor[floor["state"] == "diverged"]
    assert len(bad) == 10 and (bad["imputed"] == 5).all() and (bad["final"] == 0).all()
    one = bad.iloc[0]
    curve = runset.evals[runset.evals["run"] == one["run"]].sort_values("step")
    steps = np.r_[curve["step"].to_numpy(float), np.arange(6, 11) * 1000.0]
    values = np.r_[curve["return_mean"].to_numpy(float), np.zeros(5)]
    assert one["auc"] == pytest.approx(np.trapezoid(values, steps) / 10_000)
    assert set(drop["state"]) == {"completed"} and len(drop) == len(floor) - 10
    rows = verdicts(root, [claim(id="x", a="lecun", b="orthogonal")])
    assert rows.loc["x", "verdict"] == "contradicted"  # half its seeds diverged: 300 on average, not 600
    assert (rows.loc["x", "div_a"], rows.loc["x", "ended_a"], rows.loc["x", "div_b"]) == (10, 20, 0)
    assert rows.loc["x", "p_div"] == pytest.approx(stats.fisher_exact([[10, 10], [0, 20]]).pvalue)
    parsed, settings = cl.parse_claims({"claims": [claim(id="x", a="lecun", b="orthogonal")]})
    dropped = cl.evaluate_one(runset, parsed[0], settings, rule="drop", use_cache=False)
    assert dropped["diff"] > 50 and dropped["n_a"] == 10  # what dropping them would have claimed
    demo = verdicts_module.rule_demo(runset, parsed, settings, cl.evaluate(runset, parsed, settings, use_cache=False))
    assert demo.attrs["claim"] == "x" and list(demo["n"]) == ["20 vs 20", "10 vs 20"]
    assert demo["diff"].iloc[0] < 0 < demo["diff"].iloc[1]
    assert demo.attrs["lost_runs"]
    clean = study(tmp_path / "clean", {"lecun": 600, "kaiming": 500, "orthogonal": 500}, noise=10.0)
    clean_runs = load_runs(clean, use_cache=False)
    same = verdicts_module.rule_demo(
        clean_runs, parsed, settings, cl.evaluate(clean_runs, parsed, settings, use_cache=False)
    )
    assert not same.attrs["lost_runs"] and same["diff"].iloc[0] == same["diff"].iloc[1]  # nothing lost: one answer


def test_failed_runs_score_the_floor_and_the_claim_says_they_may_be_the_machines(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 500}, noise=10.0)
    _diverge(root, "s", "kaiming", [3], keep=2, state="failed")
    rows = verdicts(root, [claim(id="x", a="kaiming", b="orthogonal"), claim(id="y", a="lecun", b="orthogonal")])
    assert "kaiming: 2 failed run(s) scored at the floor" in rows.loc["x", "flags"]
    assert (rows.loc["x", "div_a"], rows.loc["x", "ended_a"]) == (2, 20)
    assert "failed" not in str(rows.loc["y", "flags"])


def test_flags_name_identical_seeds_few_seeds_and_mixed_grids(tmp_path):
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 500}, seeds=4)
    for s in range(4):  # lecun: every seed writes the same curve
        for env in ENVS:
            src = root / "s" / synthetic.job_dirname({"algo": "td3", "init": "lecun", "env": ENVS[0], "seed": 0})
            dst = root / "s" / synthetic.job_dirname({"algo": "td3", "init": "lecun", "env": env, "seed": s})
            (dst / "eval.csv").write_text((src / "eval.csv").read_text())
    for s in (2, 3):  # kaiming: two seeds gone
        for env in ENVS:
            shutil.rmtree(root / "s" / synthetic.job_dirname({"algo": "td3", "init": "kaiming", "env": env, "seed": s}))
    run = root / "s" / synthetic.job_dirname({"algo": "td3", "init": "orthogonal", "env": ENVS[0], "seed": 0})
    lines = (run / "eval.csv").read_text().splitlines()  # orthogonal: one run evaluated at other steps
    shifted = [lines[0]] + [",".join([str(int(line.split(",")[0]) + 500), *line.split(",")[1:]]) for line in lines[1:]]
    (run / "eval.csv").write_text("\n".join(shifted) + "\n")
    rows = verdicts(root, [claim(id="a", a="lecun", b="kaiming"), claim(id="b", a="orthogonal", b="lecun")])
    assert "lecun: identical across seeds" in rows.loc["a", "flags"]
    assert "kaiming: 2 seed(s)" in rows.loc["a", "flags"]
    # the run on another grid is left out by the loader's stated rule (docs/analysis.md) and flagged there
    issues = load_runs(root, use_cache=False).issues
    assert issues[issues["path"] == run.as_posix()]["issue"].str.contains("evaluation steps differ").any()
    assert rows.loc["b", "n_a"] == 2 * 4 - 1
    ctx = artefacts.Context(load_runs(root, use_cache=False), tmp_path / "out")
    table = artefacts.build(
        ctx, make_recipe({"name": "e", "kind": "effects", "study": "s", "baseline": {"init": "orthogonal"}})[0]
    )
    effect = pd.read_csv(table.files[0]).set_index(["env", "score", "arm"])
    assert "lecun: identical across seeds on cheetah_run" in effect.loc[("cheetah_run", "final", "lecun"), "flags"]
    assert "kaiming: 2 seed(s) on cheetah_run" in effect.loc[("cheetah_run", "final", "kaiming"), "flags"]


def test_a_score_at_its_ceiling_on_every_seed_is_not_flagged_identical(tmp_path):
    """Every seed of an arm ending at 1000 (cartpole_balance's ceiling) is no seeding bug: the
    flag compares whole curves, which still differ before the ceiling."""
    root = study(tmp_path, {"lecun": 500, "kaiming": 500, "orthogonal": 500}, seeds=4)
    for run in (root / "s").glob("*init=lecun*"):
        lines = (run / "eval.csv").read_text().splitlines()
        for i in (-3, -2, -1):  # "final" averages the last 3 evaluations
            last = lines[i].split(",")
            lines[i] = ",".join([last[0], "1000", "0", "1000", "1000", *last[5:]])
        (run / "eval.csv").write_text("\n".join(lines) + "\n")
    rows = verdicts(root, [claim(id="a", a="lecun", b="kaiming")])
    runs = load_runs(root, use_cache=False)
    assert outcomes.run_outcomes(runs, "s").query("arm == 'lecun'")["final"].eq(1000).all()
    assert "identical" not in str(rows.loc["a", "flags"])
    assert "lecun" not in set(completeness.data_flags(runs)["arm"])


def _precision_study(root, sac_bf16: float):
    arms = {f"{a}-{p}": {"algo": a, "algo.precision": p} for a in ("td3", "sac") for p in ("float32", "bfloat16")}
    finals = {"td3-float32": 600, "td3-bfloat16": 600, "sac-float32": 700, "sac-bfloat16": sac_bf16}
    synthetic.make_study(
        root, "precision_td3_sac", arms, finals, algo="td3", envs=ENVS, seeds=range(10), noise=10.0, seed=3
    )
    return root


@pytest.mark.parametrize(
    "sac_bf16, sac_verdict, harmless", [(700, "supported", "supported"), (500, "contradicted", "contradicted")]
)
def test_the_precision_claims_compare_each_algorithm_with_itself(tmp_path, sac_bf16, sac_verdict, harmless):
    """The study varies algo and precision: each claim contrasts one algorithm's two precisions."""
    root = _precision_study(tmp_path / "runs", sac_bf16)
    parsed, settings = cl.load_claims(DEFAULT_CLAIMS)
    parsed = [c for c in parsed if c.id.startswith("precision.")]
    rows = cl.evaluate(load_runs(root, use_cache=False), parsed, settings, use_cache=False).set_index("id")
    assert rows.loc["precision.td3_bfloat16_equivalent.final", "verdict"] == "supported"
    assert rows.loc["precision.td3_bfloat16_equivalent.final", "diff"] == pytest.approx(0, abs=15)
    assert rows.loc["precision.sac_bfloat16_equivalent.final", "verdict"] == sac_verdict
    assert rows.loc["precision.bfloat16_harmless", "verdict"] == harmless
