"""Provenance table: per study, the commits, CPUs, dates and versions its runs record."""

from __future__ import annotations

import json
import os

import pandas as pd

import synthetic
from ablate_rl.analysis.load import load_runs
from ablate_rl.analysis.provenance import study_provenance, write_provenance

ARMS = {"lecun": {"init": "lecun"}, "orthogonal": {"init": "orthogonal"}}


def _study(root):
    study = synthetic.make_study(root, "init_p", ARMS, {"lecun": 400.0, "orthogonal": 700.0}, algo="td3")
    runs = sorted(p for p in study.iterdir() if (p / "status.json").is_file())
    for i, run in enumerate(runs):
        status = json.loads((run / "status.json").read_text())
        status.update(git_rev="abc1234" if i else "def5678", cpu={"model": "AMD EPYC", "native_bf16": False})
        status.update(started=1797715426.5 + 86400 * (i == 1), updated=1797715426.5 + 86400 * 2)
        (run / "status.json").write_text(json.dumps(status))
    return runs


def test_provenance_counts_commits_cpus_and_dates(tmp_path):
    runs = _study(tmp_path / "runs")
    row = study_provenance(load_runs(tmp_path / "runs", use_cache=False)).iloc[0]
    n = len(runs)
    assert (row.study, row.runs, row.finished, row.unrecorded) == ("init_p", n, n, 0)
    assert row.commits == f"abc1234 ({n - 1}), def5678 (1)"
    assert row.cpus == f"AMD EPYC ({n})"
    assert (row.first_start, row.last_update) == ("2026-12-19", "2026-12-21")
    assert (row.arms, row.tasks, row.seeds) == (2, "cartpole_balance, cartpole_swingup", "3 (0-2)")
    assert row.steps == str(json.loads((runs[0] / "status.json").read_text())["steps"])


def test_malformed_status_is_counted_not_fatal(tmp_path):
    runs = _study(tmp_path / "runs")
    runset = load_runs(tmp_path / "runs", use_cache=False)  # then the files go bad
    (runs[0] / "status.json").write_text("[1, 2]")  # valid JSON, wrong type
    (runs[1] / "status.json").write_bytes(b"\xff\xfe")  # not UTF-8
    os.remove(runs[2] / "status.json")
    os.mkfifo(runs[2] / "status.json")  # a FIFO is never opened
    row = study_provenance(runset).iloc[0]
    assert row.unrecorded == 3
    files = write_provenance(runset, tmp_path / "out")
    assert pd.read_csv(files[0]).loc[0, "unrecorded"] == 3
    assert "| init_p |" in files[1].read_text()
