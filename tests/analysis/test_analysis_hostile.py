"""Hostile runs folders: names that would become paths, bad logs, odd files, links."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import synthetic
from ablate_rl.analysis import load
from ablate_rl.analysis.__main__ import main
from ablate_rl.analysis.recipes import RecipeError, make_recipe

ARMS = {"lecun": {"init": "lecun"}, "orthogonal": {"init": "orthogonal"}}


@pytest.fixture
def study(tmp_path) -> Path:
    root = tmp_path / "runs"
    synthetic.make_study(
        root,
        "s",
        ARMS,
        {"lecun": 400.0, "orthogonal": 700.0},
        algo="td3",
        envs=("cartpole_balance",),
        seeds=range(3),
        baseline={"init": "orthogonal"},
    )
    return root


def runs_of(root: Path, init: str) -> list[Path]:
    return sorted(p for p in (root / "s").iterdir() if f"init={init}" in p.name)


def issues_of(runset, run: Path) -> list[str]:
    return list(runset.issues.loc[runset.issues["path"] == run.as_posix(), "issue"])


def usable(runset, run: Path) -> bool:
    rel = run.relative_to(runset.root).as_posix()
    return bool(runset.runs.loc[runset.runs["run"] == rel, "usable"].iloc[0])


def rewrite_eval(run: Path, edit) -> None:
    frame = pd.read_csv(run / "eval.csv")
    edit(frame)
    frame.to_csv(run / "eval.csv", index=False)


# -- names that become paths -------------------------------------------------------


def test_a_study_name_from_the_run_data_never_leaves_out(study, tmp_path, capsys):
    outside = tmp_path / "x"
    for run in (study / "s").iterdir():
        if run.is_dir():
            cfg = run / ".hydra" / "config.yaml"
            cfg.write_text(cfg.read_text().replace("study: s", f"study: {outside}/pwn"))
    (study / "s" / "study.json").write_text(
        (study / "s" / "study.json").read_text().replace('"study": "s"', f'"study": "{outside}/pwn"')
    )
    out = tmp_path / "o"
    main(["report", str(study), "--out", str(out), "--no-cache", "--quiet", "--resamples", "100"])
    assert not outside.exists()
    written = [p for p in out.rglob("*") if p.is_file()]
    assert written and all(load.os.path.realpath(p).startswith(str(out.resolve())) for p in written)
    runset = load.load_runs(study, use_cache=False)
    assert any("not a safe folder name" in i for i in runset.issues["issue"])
    assert set(runset.runs["study"]) == {"_" + str(outside)[1:].replace("/", "_") + "_pwn"}


@pytest.mark.parametrize("name", ["../up", "/abs/x", "a/b", ".hidden"])
def test_a_recipe_name_that_is_a_path_is_refused(name):
    with pytest.raises(RecipeError, match="not a safe folder name"):
        make_recipe({"name": name, "kind": "curves", "study": "s"})


# -- bad logs stay out of the statistics -----------------------------------------


@pytest.mark.parametrize("bad", ["nan", "inf"])
def test_a_non_finite_return_is_flagged_and_left_out(study, bad):
    run = runs_of(study, "lecun")[0]
    rewrite_eval(run, lambda f: f.__setitem__("return_mean", f["return_mean"].where(f.index != 5, float(bad))))
    runset = load.load_runs(study, use_cache=False)
    assert any("non-finite return_mean" in i for i in issues_of(runset, run))
    assert not usable(runset, run)
    assert sum(usable(runset, r) for r in runs_of(study, "lecun")) == 2


def test_repeated_steps_are_flagged_and_left_out(study):
    run = runs_of(study, "lecun")[0]
    frame = pd.read_csv(run / "eval.csv")
    pd.concat([frame, frame.iloc[-3:]]).to_csv(run / "eval.csv", index=False)
    runset = load.load_runs(study, use_cache=False)
    assert any("3 repeated step" in i for i in issues_of(runset, run)) and not usable(runset, run)


def test_a_step_beyond_the_budget_is_flagged_and_left_out(study):
    run = runs_of(study, "lecun")[0]
    rewrite_eval(run, lambda f: f.__setitem__("step", f["step"].where(f.index != len(f) - 1, 10**6)))
    runset = load.load_runs(study, use_cache=False)
    assert any("beyond the budget" in i for i in issues_of(runset, run)) and not usable(runset, run)


def test_another_budget_inside_an_arm_is_flagged_and_left_out(study):
    run = runs_of(study, "lecun")[0]
    status = json.loads((run / "status.json").read_text())
    (run / "status.json").write_text(json.dumps({**status, "steps": 20000}))
    runset = load.load_runs(study, use_cache=False)
    assert any("differs from its arm's steps=10000" in i for i in issues_of(runset, run))
    assert not usable(runset, run)


def test_another_step_grid_inside_an_arm_is_flagged_and_left_out(study):
    run = runs_of(study, "lecun")[0]
    rewrite_eval(run, lambda f: f.__setitem__("step", f["step"].where(f.index != 3, 3500)))
    runset = load.load_runs(study, use_cache=False)
    assert any("evaluation steps differ" in i for i in issues_of(runset, run)) and not usable(runset, run)
    assert all(usable(runset, r) for r in runs_of(study, "lecun")[1:])


# -- odd input: one line each, the rest still read ---------------------------------


def test_an_empty_folder_loads_and_reports(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert load.load_runs(empty, use_cache=False).runs.empty
    assert main(["load", str(empty), "--no-cache"]) == 0
    assert main(["report", str(empty), "--out", str(tmp_path / "o"), "--no-cache", "--quiet"]) == 0
    assert (tmp_path / "o" / "report.md").exists()


def test_text_in_a_number_column_is_flagged_and_the_report_builds(study, tmp_path):
    run = runs_of(study, "lecun")[0]
    text = (run / "eval.csv").read_text().splitlines()
    cells = text[4].split(",")
    cells[1] = "abc"
    text[4] = ",".join(cells)
    (run / "eval.csv").write_text("\n".join(text) + "\n")
    runset = load.load_runs(study, use_cache=False)
    assert any("non-numeric value(s) in return_mean" in i for i in issues_of(runset, run))
    assert not usable(runset, run)
    assert (
        main(["report", str(study), "--out", str(tmp_path / "o"), "--no-cache", "--quiet", "--resamples", "100"]) == 0
    )


@pytest.mark.parametrize("text", ["[1, 2]", '"running"', "3"])
def test_a_status_json_that_is_no_object_is_one_issue(study, text):
    run = runs_of(study, "lecun")[0]
    (run / "status.json").write_text(text)
    runset = load.load_runs(study, use_cache=False)
    assert any(i.startswith("status.json: unparseable") for i in issues_of(runset, run))
    assert len(runset.runs) == 6


@pytest.mark.parametrize(
    "data",
    [
        [1, 2],
        {"study": "s", "jobs": 3},
        {"study": "s", "jobs": [1, "x"]},
        {"study": "s", "jobs": [{"dir": "a", "overrides": [1]}]},
        {"study": "s", "factors": [1]},
        {"study": ["s"]},
    ],
)
def test_a_malformed_study_json_is_one_issue(study, data, tmp_path):
    path = study / "s" / "study.json"
    path.write_text(json.dumps(data))
    runset = load.load_runs(study, use_cache=False)
    assert any(
        i.startswith("study.json:") for i in runset.issues.loc[runset.issues["path"] == path.as_posix(), "issue"]
    )
    assert len(runset.runs) == 6
    assert (
        main(["report", str(study), "--out", str(tmp_path / "o"), "--no-cache", "--quiet", "--resamples", "100"]) == 0
    )


def test_a_log_that_is_a_folder_or_a_fifo_is_one_issue_and_never_hangs(study, tmp_path):
    folder, fifo = runs_of(study, "lecun")[:2]
    (folder / "eval.csv").unlink()
    (folder / "eval.csv").mkdir()
    (fifo / "eval.csv").unlink()
    os.mkfifo(fifo / "eval.csv")
    (fifo / "status.json").unlink()
    os.mkfifo(fifo / "status.json")
    result = {}
    worker = threading.Thread(target=lambda: result.update(runset=load.load_runs(study, use_cache=True)), daemon=True)
    worker.start()
    worker.join(120)
    assert not worker.is_alive(), "load_runs blocked on a FIFO"
    runset = result["runset"]
    assert "eval.csv: not a regular file" in issues_of(runset, folder)
    assert {"eval.csv: not a regular file", "status.json: not a regular file"} <= set(issues_of(runset, fifo))
    assert sum(runset.runs["usable"]) == 4


def test_links_inside_the_root_are_followed_and_links_out_are_refused(study, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    (study / "s").rename(elsewhere)
    (study / "s").symlink_to(elsewhere)  # a study folder kept on another disk: outside the root
    runset = load.load_runs(study, use_cache=False)
    assert runset.runs.empty
    (line,) = runset.issues["issue"]
    assert "outside the runs folder (not followed)" in line
    (study / "s").unlink()
    (study / "store").mkdir()
    elsewhere.rename(study / "store" / "s")
    (study / "s").symlink_to(study / "store" / "s")  # the same, inside the root: read once
    runset = load.load_runs(study, use_cache=False)
    assert len(runset.runs) == 6 and runset.runs["usable"].all()
    assert runset.issues.empty
    assert np.isfinite(runset.evals["return_mean"]).all()


# -- one bad file, one line ----------------------------------------


def edit_cell(run: Path, row: int, column: int, value: bytes) -> None:
    lines = (run / "eval.csv").read_bytes().split(b"\n")
    cells = lines[row].split(b",")
    cells[column] = value
    lines[row] = b",".join(cells)
    (run / "eval.csv").write_bytes(b"\n".join(lines))


def report(study: Path, out: Path) -> int:
    """The report built in this process (``--jobs 1``), where the tests' monkeypatches reach."""
    return main(["report", str(study), "--out", str(out), "--no-cache", "--quiet", "--resamples", "100", "--jobs", "1"])


def test_a_byte_that_is_not_utf8_is_flagged_and_the_report_builds(study, tmp_path):
    run = runs_of(study, "lecun")[0]
    edit_cell(run, 4, 1, b"\xff")  # return_mean
    runset = load.load_runs(study, use_cache=False)
    issues = issues_of(runset, run)
    assert "eval.csv: bytes that are not UTF-8 (read as U+FFFD)" in issues and not usable(runset, run)
    assert sum(runset.runs["usable"]) == 5
    assert report(study, tmp_path / "o") == 0 and (tmp_path / "o" / "report.md").exists()


@pytest.mark.parametrize("step", [b"inf", b"-inf", b"nan", b"1e400", b"12.5", b"\xff"])
def test_a_step_that_is_no_whole_number_is_flagged_and_the_report_builds(study, tmp_path, step):
    run = runs_of(study, "lecun")[0]
    edit_cell(run, 4, 0, step)
    runset = load.load_runs(study, use_cache=False)
    assert any("whose step is not a finite whole number (dropped)" in i for i in issues_of(runset, run))
    assert not usable(runset, run) and sum(runset.runs["usable"]) == 5
    assert np.isfinite(runset.evals["step"].astype(float)).all()
    assert report(study, tmp_path / "o") == 0


def test_an_eval_csv_linked_out_of_the_root_is_not_read(study, tmp_path):
    run = runs_of(study, "lecun")[0]
    outside = tmp_path / "outside.csv"
    (run / "eval.csv").rename(outside)
    (run / "eval.csv").symlink_to(outside)
    (run / "status.json").rename(tmp_path / "status.json")
    (run / "status.json").symlink_to(tmp_path / "status.json")
    runset = load.load_runs(study, use_cache=False)
    issues = issues_of(runset, run)
    assert f"eval.csv: symbolic link to {outside}, outside the runs folder (not read)" in issues
    assert any(i.startswith("status.json: symbolic link to") for i in issues)
    assert not usable(runset, run) and sum(runset.runs["usable"]) == 5
    rel = run.relative_to(study).as_posix()
    assert not (runset.evals["run"] == rel).any()
    (tmp_path / "train.csv").write_text("step,update,loss\n0,1,0.5\n")
    (run / "train.csv").symlink_to(tmp_path / "train.csv")
    train, train_issues = load.load_train(runset, use_cache=False)
    assert train.empty and any("train.csv: symbolic link to" in i for i in train_issues["issue"])


def test_report_out_that_is_a_file_is_one_line(study, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file", tmp_path / "file" / "below"):
        assert report(study, out) == 1
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(err) == 1 and err[0].startswith("error: --out"), err
    assert (tmp_path / "file").read_text() == "x"


def outputs(out: Path) -> dict[str, bytes]:
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}


def test_a_report_on_a_full_disk_keeps_the_previous_one(study, tmp_path, capsys, monkeypatch):
    import errno
    import shutil

    out = tmp_path / "o"
    assert report(study, out) == 0
    before = outputs(out)
    capsys.readouterr()
    rewrite_eval(runs_of(study, "lecun")[0], lambda f: f.__setitem__("return_mean", f["return_mean"] + 1))
    usage = shutil.disk_usage(out)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=1000))  # no room: nothing written
    assert report(study, out) == 1
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "MB free on its disk" in err[0], err
    assert outputs(out) == before
    monkeypatch.undo()

    real = os.fdopen

    def fdopen(fd, mode="r", *a, **k):  # the disk fills while the completeness files are written
        if "w" in mode and "completeness" in os.readlink(f"/proc/self/fd/{fd}"):
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, mode, *a, **k)

    monkeypatch.setattr(os, "fdopen", fdopen)
    assert report(study, out) == 1
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert err[-1].startswith("error: cannot write") and "No space left on device" in err[-1], err
    assert "Traceback" not in "\n".join(err)
    after = outputs(out)
    assert after["completeness.csv"] == before["completeness.csv"] and after["report.md"] == before["report.md"]
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp") or (p.is_file() and p.stat().st_size == 0)]


def test_a_disk_that_fills_during_a_figure_or_table_keeps_the_previous_files(study, tmp_path, monkeypatch):
    import errno

    out = tmp_path / "o"
    assert report(study, out) == 0
    before = outputs(out)
    rewrite_eval(runs_of(study, "lecun")[0], lambda f: f.__setitem__("return_mean", f["return_mean"] + 1))
    real = os.fdopen

    def fdopen(fd, mode="r", *a, **k):  # no room for any figure or effects table
        name = os.readlink(f"/proc/self/fd/{fd}")
        if "w" in mode and (".pdf." in name or ".png." in name or "_effects." in name):
            os.close(fd)
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, mode, *a, **k)

    monkeypatch.setattr(os, "fdopen", fdopen)
    report(study, out)
    after = outputs(out)
    figures = [k for k in before if k.endswith((".png", ".pdf")) or "_effects." in k]
    assert figures and all(after[k] == before[k] for k in figures)
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp") or (p.is_file() and p.stat().st_size == 0)]
