"""`python -m ablate_rl.archive`: a runs folder's logs without its weights, analysable as the original."""

from __future__ import annotations

import pytest

from ablate_rl.analysis import synthetic
from ablate_rl.analysis.__main__ import DEFAULT_RECIPES
from ablate_rl.analysis.__main__ import main as analysis
from ablate_rl.archive import _logs, archive, main


@pytest.fixture
def runs(tmp_path):
    root = tmp_path / "runs"
    study = synthetic.make_demo(root)
    for run in study.iterdir():
        if (run / "status.json").exists():  # what a real run holds besides its logs
            (run / "model.pt").write_bytes(b"\0" * 4096)
            (run / "checkpoint.pt").write_bytes(b"\0" * 4096)
            (run / "checkpoint.json").write_text("{}")
            (run / "run.lock").touch()
            (run / "run.log").write_text("step 10\n")
    return root


def effects(root, out):
    args = ["effects", str(root), "--out", str(out), "--recipes", str(DEFAULT_RECIPES), "--study", "demo"]
    assert analysis([*args, "--resamples", "200", "--quiet"]) == 0
    return (out / "demo_effects.csv").read_text()


def test_the_archive_keeps_every_log_drops_the_weights_and_analyses_the_same(runs, tmp_path):
    dest = tmp_path / "results" / "runs"
    copied = archive(runs, dest)
    src_files = {p.relative_to(runs) for p in runs.rglob("*") if p.is_file()}
    kept = {p.relative_to(dest) for p in dest.rglob("*") if p.is_file()}
    dropped = {p.name for p in src_files - kept}
    assert dropped == {"model.pt", "checkpoint.pt", "checkpoint.json", "run.lock"}
    assert {p.name for p in kept} >= {"eval.csv", "train.csv", "status.json", "run.log", "config.yaml", "study.json"}
    assert all((runs / p).read_bytes() == (dest / p).read_bytes() for p in kept)
    assert copied.runs == 6 and copied.files == len(kept) and copied.unchanged == 0
    assert effects(dest, tmp_path / "a") == effects(runs, tmp_path / "b")
    order = [str(rel) for rel in _logs(runs)[1]]  # a run's status before its logs: never "completed" on torn logs
    for rel in order:
        if rel.endswith("eval.csv"):
            assert order.index(rel.replace("eval.csv", "status.json")) < order.index(rel)


def test_a_second_call_copies_only_what_changed(runs, tmp_path, capsys):
    dest = tmp_path / "archive"
    archive(runs, dest)
    status = next(runs.rglob("status.json"))
    status.write_text(status.read_text().replace('"completed"', '"running"'))
    again = archive(runs, dest)
    assert again.files == 1 and again.unchanged == sum(p.is_file() for p in dest.rglob("*")) - 1
    assert (dest / status.relative_to(runs)).read_text() == status.read_text()
    main([str(runs / "demo"), str(tmp_path / "one_study")])  # one study of a runs folder works too
    assert "6 runs" in capsys.readouterr().err and (tmp_path / "one_study" / "study.json").exists()
    assert not list(dest.rglob(".*.tmp"))


def test_a_run_shared_from_another_study_is_archived_as_a_copy_of_its_logs(runs, tmp_path):
    from ablate_rl.share import materialize

    source = next(p.parent for p in (runs / "demo").rglob("status.json"))
    materialize(runs / "other" / source.name, source)  # as a study reusing a finished run does
    dest = tmp_path / "archive"
    archive(runs, dest)
    copy = dest / "other" / source.name
    assert not (copy / "eval.csv").is_symlink()
    assert (copy / "eval.csv").read_bytes() == (source / "eval.csv").read_bytes()
    assert "shared_from" in (copy / "status.json").read_text()


def test_linked_folders_and_runs_without_a_status_are_archived_as_the_analysis_finds_them(runs, tmp_path):
    from ablate_rl.analysis.load import discover

    (runs / "linked").symlink_to("demo")  # a study folder linked in from elsewhere in the tree
    bare = runs / "bare" / "run0"
    bare.mkdir(parents=True)
    (bare / "eval.csv").write_text("step,return_mean\n0,1.0\n")  # killed before its first status
    dest = tmp_path / "archive"
    copied = archive(runs, dest)
    found = sorted(p.relative_to(runs) for p in discover(runs)[0])
    assert copied.runs == len(found) == 7
    assert sorted(p.relative_to(dest) for p in discover(dest)[0]) == found
    assert (dest / "bare" / "run0" / "eval.csv").exists() and not any(p.is_symlink() for p in dest.rglob("*"))
    run = next(p for p in (runs / "demo").iterdir() if p.is_dir())
    main([str(run), str(tmp_path / "one_run")])  # a single run folder
    assert (tmp_path / "one_run" / "status.json").exists() and (
        tmp_path / "one_run" / ".hydra" / "config.yaml"
    ).exists()


def test_refuses_a_destination_inside_the_source(runs):
    with pytest.raises(SystemExit, match="lies inside"):
        archive(runs, runs / "copy")
