"""Runs shared across studies: an identical, finished run of another study is hard-linked, not retrained."""

import json
import os
import shutil

import pytest

from ablate_rl.analysis.load import load_runs
from ablate_rl.run import status
from helpers import TINY, cli

TINY_NO_SEED = [a for a in TINY if not a.startswith("seed")]


@pytest.mark.slow
def test_a_study_reuses_the_identical_runs_of_another_and_the_analysis_counts_them_in_both(tmp_path):
    cli(["-m", *TINY_NO_SEED, "seed=0,1", "study=first"], tmp_path)
    second = cli(["-m", *TINY_NO_SEED, "seed=0,1", "normalization=none,obs", "study=second"], tmp_path)
    assert "2 of them are shared with finished runs of other studies" in second.stdout
    assert "cost: 2 runs to train (2 already done)" in second.stdout
    runs = tmp_path / "runs"
    shared = sorted(p for p in (runs / "second").glob("*normalization=none*"))
    assert len(shared) == 2
    for job in shared:
        status = json.loads((job / "status.json").read_text())
        assert status["state"] == "completed" and status["shared_from"].startswith("../../first/")
        source = (job / status["shared_from"]).resolve()
        assert not (job / "eval.csv").is_symlink() and os.path.samefile(job / "eval.csv", source / "eval.csv")
        assert (job / ".hydra" / "overrides.yaml").read_text().count("normalization=none") == 1
    study_json = json.loads((runs / "second" / "study.json").read_text())
    assert sorted(study_json["shared"]) == sorted(j.name for j in shared)
    trained = [p for p in (runs / "second").glob("*normalization=obs*")]
    assert len(trained) == 2 and not any((p / "eval.csv").is_symlink() for p in trained)
    runset = load_runs(runs, use_cache=False)
    mine = runset.runs[runset.runs["study"] == "second"]
    assert len(mine) == 4 and mine["usable"].all() and set(mine["normalization"]) == {"none", "obs"}
    assert len(runset.runs[runset.runs["study"] == "first"]) == 2  # still members of the first study
    again = cli(["-m", *TINY_NO_SEED, "seed=0,1", "normalization=none,obs", "study=second"], tmp_path)
    assert "4 done" in again.stdout and "cost: 0 runs to train" in again.stdout
    shutil.rmtree(runs / "first")  # hard links: the shared runs keep their logs and weights
    after = load_runs(runs, use_cache=False).runs
    assert len(after) == 4 and after["usable"].all()
    again = cli(["-m", *TINY_NO_SEED, "seed=0,1", "normalization=none,obs", "study=second"], tmp_path)
    assert "4 done" in again.stdout and "cost: 0 runs to train" in again.stdout


@pytest.mark.slow
def test_a_share_whose_source_is_gone_is_set_aside_and_trained_anew(tmp_path):
    """A share made by symbolic links (an earlier version) dangles once its source is deleted."""
    cli(["-m", *TINY_NO_SEED, "seed=0", "study=first"], tmp_path)
    cli(["-m", *TINY_NO_SEED, "seed=0", "study=second"], tmp_path)
    runs = tmp_path / "runs"
    (shared,) = [p for p in (runs / "second").iterdir() if p.is_dir()]
    for name in ("eval.csv", "train.csv", "model.pt"):
        (shared / name).unlink()
        (shared / name).symlink_to(os.path.relpath(runs / "first" / shared.name / name, shared))
    shutil.rmtree(runs / "first")
    assert status.collect(runs / "second")[0].state == "damaged"
    again = cli(["-m", *TINY_NO_SEED, "seed=0", "study=second"], tmp_path)
    assert "was damaged: moved to" in again.stdout and "1 new" in again.stdout
    assert json.loads((shared / "status.json").read_text())["state"] == "completed"
    assert not (shared / "eval.csv").is_symlink() and len(list((runs / "second" / ".damaged").iterdir())) == 1


@pytest.mark.slow
def test_a_dry_run_says_what_would_be_shared_and_links_nothing(tmp_path):
    cli(["-m", *TINY_NO_SEED, "seed=0", "study=first"], tmp_path)
    dry = cli(["-m", *TINY_NO_SEED, "seed=0,1", "study=other", "--dry-run"], tmp_path)
    assert "1 of them would be shared" in dry.stdout and "cost: 1 runs to train (1 already done)" in dry.stdout
    assert not (tmp_path / "runs" / "other").exists()
