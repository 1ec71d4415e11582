"""`python -m ablate_rl.tools.archive`: a runs folder's finished runs into the results store's form,
analysable as the original, rewritten byte for byte, and never through a link out of the source."""

from __future__ import annotations

import errno
import gzip
import json
import os

import pytest

import synthetic
from ablate_rl.analysis.__main__ import DEFAULT_RECIPES
from ablate_rl.analysis.__main__ import main as analysis
from ablate_rl.launch.results import RUN_FILES
from ablate_rl.tools import archive as archive_module
from ablate_rl.tools.archive import archive, main
from helpers import TINY, cli

TRAIN = "step,update,wall_time,approx_kl\n2048,1,0.5,0.01\n4096,2,1.0,0.02\n"


@pytest.fixture
def runs(tmp_path):
    root = tmp_path / "runs"
    study = synthetic.make_demo(root)
    for run in study.iterdir():
        if (run / "status.json").exists():  # what a real run holds besides its logs
            (run / "train.csv").write_text(TRAIN)
            (run / "model.pt").write_bytes(b"\0" * 4096)
            (run / "checkpoint.pt").write_bytes(b"\0" * 4096)
            (run / "checkpoint.json").write_text("{}")
            (run / "run.lock").touch()
            (run / "run.log").write_text("step 10\n")
    return root


def finished(root):
    return sorted(
        p.parent for p in root.rglob("status.json") if json.loads(p.read_text())["state"] in ("completed", "diverged")
    )


def effects(root, out):
    args = ["effects", str(root), "--out", str(out), "--recipes", str(DEFAULT_RECIPES), "--study", "demo"]
    assert analysis([*args, "--resamples", "200", "--quiet"]) == 0
    return (out / "demo_effects.csv").read_text()


@pytest.fixture(autouse=True)
def no_model_check(monkeypatch):
    """The fixture's model.pt is zeros: the archive reads the identity from status.json alone here."""
    monkeypatch.setattr("ablate_rl.run.record.model_hash", lambda path: None)


def test_the_store_holds_exactly_the_logs_of_each_finished_run_and_analyses_the_same(runs, tmp_path, capsys):
    dest = tmp_path / "results"
    assert main([str(runs), str(dest)]) == 0
    out = capsys.readouterr().out
    done = finished(runs)
    assert f"archive: {len(done)} finished runs" in out and "left out: " in out
    for run in done:
        stored = dest / "paper" / "demo" / run.name
        files = {p.relative_to(stored).as_posix() for p in stored.rglob("*") if p.is_file()}
        assert files == {f for f in RUN_FILES if (run / f.removesuffix(".gz")).exists()}
        assert gzip.decompress((stored / "train.csv.gz").read_bytes()).decode() == TRAIN
        assert (stored / "eval.csv").read_bytes() == (run / "eval.csv").read_bytes()
    assert (dest / "paper" / "demo" / "study.json").exists()
    assert effects(dest / "paper", tmp_path / "a") == effects(runs, tmp_path / "b")


def test_a_second_call_writes_nothing_and_the_gzip_is_byte_identical(runs, tmp_path):
    dest = tmp_path / "results"
    first = archive(runs, dest)
    before = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in dest.rglob("*") if p.is_file()}
    again = archive(runs, dest)
    assert first.files > 0 and again.files == 0 and again.unchanged == first.files
    assert before == {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in dest.rglob("*") if p.is_file()}
    (dest / "paper").rename(tmp_path / "elsewhere")
    archive(runs, dest)  # written anew: the same bytes
    assert all(
        p.read_bytes() == before[dest / "paper" / p.relative_to(tmp_path / "elsewhere")][0]
        for p in (tmp_path / "elsewhere").rglob("*")
        if p.is_file()
    )


def test_unfinished_runs_are_left_out_and_counted(runs, tmp_path):
    run = finished(runs)[0]
    status = json.loads((run / "status.json").read_text())
    (run / "status.json").write_text(json.dumps({**status, "state": "running"}))
    done = archive(runs, tmp_path / "results")
    assert (str(run), "running") in done.left_out and not (tmp_path / "results" / "paper" / "demo" / run.name).exists()


def test_a_shared_run_is_stored_as_a_full_copy(runs, tmp_path):
    from ablate_rl.launch.share import materialize

    source = finished(runs)[0]
    materialize(runs / "other" / source.name, source)
    (runs / "other" / source.name / ".hydra").mkdir()
    dest = tmp_path / "results"
    archive(runs, dest)
    copy = dest / "paper" / "other" / source.name
    assert not (copy / "eval.csv").is_symlink() and (copy / "eval.csv").stat().st_nlink == 1
    assert (copy / "eval.csv").read_bytes() == (source / "eval.csv").read_bytes()


def test_a_log_linking_out_of_the_source_is_never_read(runs, tmp_path):
    secret = tmp_path / "secret.csv"
    secret.write_text("step,return_mean\n0,1\n")
    run = finished(runs)[0]
    (run / "eval.csv").unlink()
    (run / "eval.csv").symlink_to(secret)
    (run / "run.log").unlink()
    (run / "run.log").symlink_to(secret)
    done = archive(runs, tmp_path / "results")
    assert any(r == str(run) and "outside" in why and "not read" in why for r, why in done.left_out)
    assert not any(b"1\n" == p.read_bytes()[-2:] and "secret" in str(p) for p in (tmp_path / "results").rglob("*.csv"))
    assert not (tmp_path / "results" / "paper" / "demo" / run.name).exists()


def test_a_destination_that_is_a_file_or_full_is_one_line_and_leaves_no_temporary_file(
    runs, tmp_path, capsys, monkeypatch
):
    (tmp_path / "file").write_text("x")
    assert main([str(runs), str(tmp_path / "file")]) == 1
    assert main([str(runs), str(runs / "copy")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("error: archive: ") for e in err)
    real = archive_module.atomic_write_bytes
    calls = []

    def full(path, data):
        calls.append(path)
        if len(calls) > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(path, data)

    monkeypatch.setattr(archive_module, "atomic_write_bytes", full)
    assert main([str(runs), str(tmp_path / "results")]) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert not [p for p in (tmp_path / "results").rglob("*") if p.name.endswith(".tmp")]


@pytest.mark.slow
def test_a_study_resumes_from_the_store_and_never_writes_into_it(tmp_path, monkeypatch):
    """archive -> a fresh runs folder -> the relaunch trains nothing, the store is untouched, and
    the restored runs analyse as the trained ones did."""
    monkeypatch.undo()  # real model.pt files here
    args = ["-m", *[a for a in TINY if not a.startswith("seed")], "seed=0,1", "study=st"]
    cli(args, tmp_path)
    assert main([str(tmp_path / "runs"), str(tmp_path / "results")]) == 0
    stored = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in (tmp_path / "results").rglob("*") if p.is_file()}
    os.rename(tmp_path / "runs", tmp_path / "trained")
    dry = cli([*args, "--dry-run"], tmp_path)
    assert "2 of them would be restored from the results store" in dry.stdout and "cost: 0 runs to train" in dry.stdout
    again = cli(args, tmp_path)
    assert "2 done" in again.stdout and "0 new" in again.stdout and "2 of them are restored" in again.stdout
    assert "[completed]" not in again.stdout
    assert not list((tmp_path / "runs" / "st").glob("*/model.pt"))
    assert stored == {
        p: (p.read_bytes(), p.stat().st_mtime_ns) for p in (tmp_path / "results").rglob("*") if p.is_file()
    }
    cli(args, tmp_path)  # and again: still nothing trained, nothing written into the store
    assert stored == {
        p: (p.read_bytes(), p.stat().st_mtime_ns) for p in (tmp_path / "results").rglob("*") if p.is_file()
    }
    for name in ("eval.csv", "train.csv"):
        for run in (tmp_path / "trained" / "st").glob("*/"):
            if run.is_dir() and (run / name).exists():
                assert (run / name).read_bytes() == (tmp_path / "runs" / "st" / run.name / name).read_bytes()
