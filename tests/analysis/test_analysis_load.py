"""The loader and the completeness report on a synthetic runs tree with every defect."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import synthetic
from ablate_rl.analysis import completeness, factors, load, scores


def _issues(runset, path: Path) -> list[str]:
    return list(runset.issues.loc[runset.issues["path"] == path.as_posix(), "issue"])


def _row(table, study, arm):
    return table[(table["study"] == study) & (table["arm"] == arm)].iloc[0]


def test_every_defect_is_reported_with_its_path(broken_tree):
    runset = load.load_runs(broken_tree["root"], use_cache=False)
    assert any("truncated last line" in i for i in _issues(runset, broken_tree["truncated"]))
    assert any("stops short" in i for i in _issues(runset, broken_tree["truncated"]))
    assert any("empty file" in i for i in _issues(runset, broken_tree["empty"]))
    assert any("missing .hydra/" in i for i in _issues(runset, broken_tree["no_hydra"]))
    assert any("older version" in i for i in _issues(runset, broken_tree["old_columns"]))
    text = completeness.report_text(runset)
    for key in ("truncated", "empty", "no_hydra", "old_columns"):
        assert broken_tree[key].as_posix() in text
    missing = completeness.missing_runs(runset)
    assert broken_tree["deleted"].as_posix() in set(missing["path"])
    assert len(missing[missing["study"] == "init_a"]) == 1


def test_completeness_counts_per_arm(broken_tree):
    table = completeness.summary(load.load_runs(broken_tree["root"], use_cache=False))
    lecun, orthogonal = _row(table, "init_a", "lecun"), _row(table, "init_a", "orthogonal")
    assert (lecun["expected"], lecun["completed"], lecun["failed"], lecun["missing"]) == (6, 4, 1, 1)
    assert (orthogonal["expected"], orthogonal["completed"], orthogonal["diverged"], orthogonal["missing"]) == (
        6,
        5,
        1,
        0,
    )
    assert lecun["flagged"] == 2 and orthogonal["flagged"] == 2  # truncated+empty / no .hydra+old columns
    # norm_b has no study.json: the grid is the product of the observed values over seeds
    obs, none = _row(table, "norm_b", "obs"), _row(table, "norm_b", "none")
    assert (obs["expected"], obs["completed"], obs["missing"]) == (3, 2, 1)
    assert (none["expected"], none["missing"]) == (3, 0)


def test_runs_without_hydra_keep_their_factors(broken_tree):
    runset = load.load_runs(broken_tree["root"], use_cache=False)
    run = runset.runs[runset.runs["run"] == broken_tree["no_hydra"].relative_to(broken_tree["root"]).as_posix()]
    assert run[["study", "arm", "env", "seed", "state"]].iloc[0].tolist() == [
        "init_a",
        "orthogonal",
        "cartpole_balance",
        0,
        "completed",
    ]
    assert runset.arm_keys == {"init_a": ["init"], "norm_b": ["normalization"]}


def test_tidy_frame_and_what_the_analysis_uses(broken_tree):
    runset = load.load_runs(broken_tree["root"], use_cache=False)
    evals = runset.evals
    for column in (
        "run",
        "study",
        "arm",
        "algo",
        "env",
        "seed",
        "init",
        "normalization",
        "adaptive",
        "step",
        "return_mean",
        "return_std",
        "wall_time",
    ):
        assert column in evals
    assert len(evals) == runset.runs["n_evals"].sum()
    truncated = runset.runs[
        runset.runs["run"].str.contains("init=lecun,seed=0") & runset.runs["run"].str.contains("cartpole_balance")
    ].iloc[0]
    assert truncated["n_evals"] == 10 and not truncated["usable"]  # kept, reported, not analysed
    used = scores.select(runset, study="init_a")
    assert used["run"].nunique() == 6  # 12 expected - deleted - truncated - empty - failed - diverged - old columns
    assert set(used["state"]) == {"completed"}


def test_cache_is_used_and_invalidated(broken_tree, monkeypatch):
    root = broken_tree["root"]
    first = load.load_runs(root)
    monkeypatch.setattr(load, "build", lambda *a, **k: pytest.fail("cache not used"))
    cached = load.load_runs(root)
    monkeypatch.chdir(root.parent)
    assert len(load.load_runs(Path(root.name)).runs) == len(first.runs)  # the same folder by another path
    pd.testing.assert_frame_equal(first.runs, cached.runs)
    pd.testing.assert_frame_equal(first.evals, cached.evals)
    monkeypatch.undo()
    path = broken_tree["failed"] / "eval.csv"
    path.write_text(path.read_text() + "11000,1,0,1,1,10,1.0\n")
    changed = load.load_runs(root)
    run = broken_tree["failed"].relative_to(root).as_posix()
    assert changed.runs.set_index("run").loc[run, "n_evals"] == 12


def test_train_metrics_on_request(tmp_path):
    synthetic.make_study(
        tmp_path,
        "demo",
        {"lrs+an": {"adaptive": ["lrs", "an"]}},
        {"lrs+an": 500.0},
        kl={"lrs+an": 0.02},
        seeds=range(2),
    )
    runset = load.load_runs(tmp_path, use_cache=False)
    train, issues = load.load_train(runset, columns=["approx_kl"], use_cache=False)
    assert {"approx_kl", "step", "update", "arm", "env", "seed"} <= set(train.columns)
    assert "policy_loss" not in train and issues.empty
    assert len(train) == 2 * 2 * 20
    assert set(train["arm"]) == {"lrs+an"}


def test_run_scores_final_and_auc():
    frame = pd.DataFrame(
        {
            "run": ["a"] * 11 + ["b"] * 3,
            "study": "s",
            "arm": "x",
            "env": "e",
            "seed": 0,
            "step": [*range(0, 110, 10), 0, 10, 30],
            "return_mean": [*np.arange(11.0), 2.0, 2.0, 4.0],
        }
    )
    out = scores.run_scores(frame, last_frac=0.1).set_index("run")
    assert out.loc["a", "final"] == 10.0  # last 10% of 11 evaluations = 1
    assert out.loc["a", "auc"] == pytest.approx(5.0)  # time-average of a line from 0 to 10
    assert out.loc["b", "final"] == 4.0
    assert out.loc["b", "auc"] == pytest.approx((2 * 10 + 3 * 20) / 30)
    assert scores.run_scores(frame, k=3).set_index("run").loc["a", "final"] == 9.0
    assert scores.run_scores(frame).set_index("run").loc["a", "final"] == 9.0  # the default: the last 3


def test_override_parsing_and_arm_labels():
    assert factors.split_top_level("adaptive=[lrs,an],env=cartpole_balance,seed=0") == [
        "adaptive=[lrs,an]",
        "env=cartpole_balance",
        "seed=0",
    ]
    assert factors.override_values(["+sweep=demo", "adaptive=[lrs,an]", "hydra.verbose=true"]) == {
        "sweep": "demo",
        "adaptive": "lrs+an",
    }
    for spelling in ("[lrs,an]", ["lrs", "an"], {"lrs": {}, "an": {}}, "lrs+an"):
        assert factors.adaptive_label(spelling) == "lrs+an"
    assert factors.adaptive_label({}) == factors.adaptive_label("[]") == "none"
    assert (
        factors.arm_label({"init": "lecun", "normalization": "obs"}, ["init", "normalization"])
        == "init=lecun, normalization=obs"
    )


def test_analysis_never_imports_torch():
    code = (
        "import sys\nfrom ablate_rl.analysis import __main__, report, load, stats, plots, aggregate\n"
        "assert 'torch' not in sys.modules, 'torch imported'\n"
        "assert not any(m.startswith('ablate_rl.algos') for m in sys.modules)\n"
    )
    src = Path(__file__).resolve().parents[2] / "src"
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(src), "PATH": ""},
        timeout=60,
    )
    assert result.returncode == 0, result.stderr


def test_a_non_product_grid_from_study_json(tmp_path):
    arms = {
        "lecun": {"init": "lecun"},
        "orthogonal": {"init": "orthogonal"},
        "warm": {"init": "lecun", "algo.warmup": 10000},
    }
    synthetic.make_study(
        tmp_path,
        "td3_warmstart",
        arms,
        {"lecun": 300.0, "orthogonal": 600.0, "warm": 450.0},
        algo="td3",
        envs=("cartpole_balance",),
        seeds=range(2),
    )
    runset = load.load_runs(tmp_path, use_cache=False)
    assert runset.arm_keys["td3_warmstart"] == ["init", "algo.warmup"]
    table = completeness.summary(runset)
    assert list(table["arm"]) == [
        "init=lecun, algo.warmup=10000",
        "init=lecun, algo.warmup=default",
        "init=orthogonal, algo.warmup=default",
    ]
    assert list(table["expected"]) == list(table["completed"]) == [2, 2, 2]
    assert table["missing"].sum() == 0


def test_runs_made_under_different_library_versions_are_flagged(tmp_path):
    root = tmp_path / "runs"
    study = synthetic.make_study(
        root,
        "mix",
        {"lecun": {"init": "lecun"}, "orthogonal": {"init": "orthogonal"}},
        {"lecun": 400.0, "orthogonal": 700.0},
        algo="td3",
        baseline={"init": "orthogonal"},
    )
    statuses = sorted(study.glob("*/status.json"))
    versions = {"python": "3.11.7", "torch": "2.13.0+cpu", "numpy": "2.4.6", "mujoco": "4.1.0", "dm_control": "1.0.53"}
    for i, path in enumerate(statuses):
        status = json.loads(path.read_text())
        status["versions"] = dict(versions, mujoco="4.0.1") if i == 0 else versions
        path.write_text(json.dumps(status))
    runset = load.load_runs(root, use_cache=False)
    flagged = runset.issues[runset.issues["issue"].str.startswith("mixed library versions")]
    assert len(flagged) == len(statuses)
    odd = statuses[0].parent.relative_to(root).as_posix()
    odd_arm = runset.runs.loc[runset.runs["run"] == odd, "arm"].iloc[0]
    lines = flagged.set_index("path")["issue"]
    assert "mujoco=4.0.1" in lines[statuses[0].parent.as_posix()]
    for path in statuses:  # the odd run's arm is named; the other arm only shares the study
        arm = runset.runs.loc[runset.runs["run"] == path.parent.relative_to(root).as_posix(), "arm"].iloc[0]
        assert (f"in the arm {odd_arm}" in lines[path.parent.as_posix()]) == (arm == odd_arm)


def _set_precision(path, networks):
    status = json.loads(path.read_text())
    path.write_text(json.dumps({**status, "precision": {"networks": networks}}))


def test_a_study_whose_runs_mix_precisions_without_varying_it_is_flagged_whole(tmp_path):
    root = tmp_path / "runs"
    arms = {"lecun": {"init": "lecun"}, "orthogonal": {"init": "orthogonal"}}
    study = synthetic.make_study(root, "mix", arms, {"lecun": 400.0, "orthogonal": 700.0}, algo="td3")
    statuses = sorted(study.glob("*/status.json"))
    assert not load.load_runs(root, use_cache=False).issues["issue"].str.startswith("mixed precisions").any()
    lecun = [p for p in statuses if "init=lecun" in p.parent.name]
    for path in lecun:  # one arm at bfloat16: the init contrast is confounded with precision
        _set_precision(path, "bfloat16")
    flagged = load.load_runs(root, use_cache=False).issues
    flagged = flagged[flagged["issue"].str.startswith("mixed precisions")]
    assert sorted(flagged["path"]) == sorted(p.parent.as_posix() for p in statuses)
    line = flagged.set_index("path")["issue"][lecun[0].parent.as_posix()]
    assert line == (
        "mixed precisions in the study (precision is not one of its factors) "
        "(networks=bfloat16; networks=float32); this run: networks=bfloat16"
    )


def test_a_precision_study_flags_only_an_arm_that_mixes_them(tmp_path):
    root = tmp_path / "runs"
    arms = {p: {"algo.precision": p} for p in ("float32", "bfloat16")}
    study = synthetic.make_study(root, "prec", arms, {"float32": 500.0, "bfloat16": 500.0}, algo="td3")
    statuses = sorted(study.glob("*/status.json"))
    bf16 = [p for p in statuses if "algo.precision=bfloat16" in p.parent.name]
    for path in statuses:  # what each run would record
        _set_precision(path, "bfloat16" if path in bf16 else "float32")
    assert not load.load_runs(root, use_cache=False).issues["issue"].str.startswith("mixed precisions").any()
    _set_precision(bf16[0], "float32")  # one run of the bfloat16 arm computed otherwise
    runset = load.load_runs(root, use_cache=False)
    flagged = runset.issues[runset.issues["issue"].str.startswith("mixed precisions")]
    assert sorted(flagged["path"]) == sorted(p.parent.as_posix() for p in bf16)
    assert flagged["issue"].str.startswith("mixed precisions in the arm bfloat16 ").all()


def test_the_precision_of_a_run_from_before_it_was_recorded_is_read_from_its_config():
    label = load._precision_label
    assert label({"networks": "bfloat16", "search": "float32"}, None) == "networks=bfloat16 search=float32"
    assert label(None, {"algo": {"name": "td3"}}) == "networks=float32"
    assert label(None, {"algo": {"name": "cgp"}}) == "networks=float32 search=float32"  # before cem_precision
    assert label(None, {"algo": {"name": "cgp", "cem_precision": "bfloat16"}}) == "networks=float32 search=bfloat16"
    assert label(None, None) is None


def test_load_study_writes_only_that_studys_rows(broken_tree, tmp_path, capsys):
    """``load --study norm_b --out``: each file is the whole tree's file restricted to norm_b."""
    from ablate_rl.analysis.__main__ import main

    whole, only = tmp_path / "whole", tmp_path / "only"
    assert main(["load", str(broken_tree["root"]), "--out", str(whole), "--no-cache", "--quiet"]) == 0
    assert main(["load", str(broken_tree["root"]), "--study", "norm_b", "--out", str(only), "--no-cache"]) == 0
    assert "init_a" not in capsys.readouterr().out  # the printed report is narrowed too
    for name in ("runs.csv", "completeness.csv", "missing.csv", "issues.csv"):
        expected = pd.read_csv(whole / name)
        expected = expected[expected["study"] == "norm_b"].reset_index(drop=True)
        got = pd.read_csv(only / name)
        assert len(got) == len(expected) and (name != "runs.csv" or len(got) == 5), name
        pd.testing.assert_frame_equal(got, expected, check_dtype=False)
    evals, expected = pd.read_parquet(only / "evals.parquet"), pd.read_parquet(whole / "evals.parquet")
    expected = expected[expected["study"] == "norm_b"].reset_index(drop=True)
    assert list(evals["study"].cat.categories) == ["norm_b"]
    pd.testing.assert_frame_equal(evals.astype(str), expected.astype(str))
    assert len(pd.read_csv(only / "missing.csv")) == 1  # norm_b's deleted seed


def test_load_a_study_that_is_not_there_fails_in_one_line(broken_tree, tmp_path, capsys):
    from ablate_rl.analysis.__main__ import main

    out = tmp_path / "out"
    assert main(["load", str(broken_tree["root"]), "--study", "nope", "--out", str(out), "--quiet"]) == 1
    assert (
        capsys.readouterr().err == "error: study nope has no usable run (no runs); see the completeness report above\n"
    )
    assert pd.read_csv(out / "runs.csv").empty
