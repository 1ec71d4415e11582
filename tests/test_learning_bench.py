"""benchmarks/learning.py --plot-only: docs/learning.md's sections drawn from the results store
alone, each naming its runs' provenance, and a budget without stored runs saying so."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import synthetic
from ablate_rl.tools.archive import archive

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import learning  # noqa: E402

FINALS = {"ppo": 800.0, "trpo": 500.0}
EVAL_EVERY, N_EVALS = 1000, 6
STEPS = (N_EVALS - 1) * EVAL_EVERY


@pytest.fixture(autouse=True)
def no_model_check(monkeypatch):
    """Synthetic runs have no model.pt: their identity is status.json's alone."""
    monkeypatch.setattr("ablate_rl.run.record.model_hash", lambda path: None)


def runs_folder(root: Path, cpu: str = "Synthetic CPU @ 1GHz") -> Path:
    """Finished PPO and TRPO runs of study ``learning``, 3 seeds on cartpole_swingup, with a CPU."""
    study = synthetic.make_study(
        root,
        "learning",
        {algo: {"algo": algo} for algo in FINALS},
        FINALS,
        envs=("cartpole_swingup",),
        n_evals=N_EVALS,
        eval_every=EVAL_EVERY,
        noise=5.0,
        kl={algo: 0.01 for algo in FINALS},
        study_json=False,
    )
    for path in study.glob("*/status.json"):
        status = json.loads(path.read_text())
        path.write_text(json.dumps({**status, "git_rev": "abc1234", "cpu": {"model": cpu}}))
    return study


def plot_only(tmp_path: Path, results: Path, *steps: int) -> str:
    docs = tmp_path / "docs"
    args = ["--plot-only", "--results", str(results), "--docs", str(docs)]
    for n in steps or (None,):
        learning.main(args + (["--steps", str(n)] if n else []))
    return (docs / "learning.md").read_text()


def section(doc: str, steps: int) -> str:
    begin, end = learning.markers(steps)
    return doc[doc.index(begin) : doc.index(end)]


def test_a_section_is_drawn_from_the_archived_runs_with_their_provenance(tmp_path):
    results = tmp_path / "results"
    archive(runs_folder(tmp_path / "runs"), results)
    doc = plot_only(tmp_path, results)  # every budget the store holds
    text = section(doc, STEPS)
    store = (results / "paper" / "learning").as_posix()
    assert f"From the logs in `{store}/`: 6 runs (6 finished) on cartpole_swingup, seeds 3 (0-2)" in text
    assert "commits abc1234 (6); CPUs Synthetic CPU @ 1GHz (6); dates 2024-01-01;" in text
    for algo, final in FINALS.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| cartpole_swingup | {algo} | 3 |"))
        mean = float(row.split("|")[4].split("±")[0])
        assert abs(mean - final) < 30  # the planted final return, through the store
    assert "With 3 seeds or fewer the interval is the range of the seeds' returns." in text
    figure = tmp_path / "docs" / "figures" / f"learning_cartpole_swingup_{STEPS // 1000}k.png"
    assert figure.stat().st_size > 0 and f"(figures/{figure.name})" in text


def test_the_store_alone_gives_the_section_and_a_second_draw_rewrites_it_identically(tmp_path):
    results = tmp_path / "results"
    runs = runs_folder(tmp_path / "runs")
    archive(runs, results)
    for run in runs.iterdir():  # the machine that trained them is gone
        for f in sorted(run.rglob("*"), reverse=True):
            f.unlink() if f.is_file() else f.rmdir()
        run.rmdir()
    first = plot_only(tmp_path, results, STEPS)
    assert "| cartpole_swingup | ppo | 3 |" in first
    assert plot_only(tmp_path, results, STEPS) == first


def test_an_empty_store_says_not_rerun_shows_no_numbers_and_deletes_the_budgets_figures(tmp_path):
    docs = tmp_path / "docs"
    (docs / "figures").mkdir(parents=True)
    old = docs / "figures" / "learning_cartpole_swingup_1000k.png"
    old.write_bytes(b"png")
    other = docs / "figures" / "learning_cartpole_swingup_100k.png"
    other.write_bytes(b"png")
    begin, end = learning.markers(1_000_000)
    (docs / "learning.md").write_text(f"# L\n\nintro 42\n\n{begin}\n| a | 866 ± 3 |\n![x](figures/{old.name})\n{end}\n")
    doc = plot_only(tmp_path, tmp_path / "empty_results", 1_000_000)
    text = section(doc, 1_000_000)
    store = (tmp_path / "empty_results" / "paper" / "learning").as_posix()
    assert f"Not rerun yet: no logs in `{store}/` at 1,000,000 env steps." in text
    assert "866" not in text and "![" not in text and "|" not in text
    assert not old.exists() and other.exists()  # only this budget's figures
    assert doc.startswith("# L\n\nintro 42\n\n")  # the rest of the doc is left alone


def test_plot_only_without_steps_redraws_every_section_of_the_doc_and_of_the_store(tmp_path):
    results = tmp_path / "results"
    archive(runs_folder(tmp_path / "runs"), results)
    docs = tmp_path / "docs"
    docs.mkdir()
    begin, end = learning.markers(50_000)
    (docs / "learning.md").write_text(f"# L\n\n{begin}\nold\n{end}\n")
    doc = plot_only(tmp_path, results)
    assert "Not rerun yet" in section(doc, 50_000) and "old" not in doc
    assert "From the logs in" in section(doc, STEPS)


def test_a_malformed_stored_run_is_flagged_and_the_rest_still_drawn(tmp_path, capsys):
    results = tmp_path / "results"
    archive(runs_folder(tmp_path / "runs"), results)
    broken = next((results / "paper" / "learning").iterdir())
    (broken / "status.json").write_text("{not json")
    doc = plot_only(tmp_path, results, STEPS)
    err = capsys.readouterr().err
    assert f"warning: {broken.as_posix()}: status.json" in err
    assert "1 without a readable status.json" in section(doc, STEPS)


def test_the_committed_doc_is_the_one_the_committed_store_gives(tmp_path):
    """docs/learning.md's sections and figures are exactly those of results/paper/learning/."""
    docs = tmp_path / "docs"
    docs.mkdir()
    committed = learning.ROOT / "docs" / "learning.md"
    (docs / "learning.md").write_text(committed.read_text())
    learning.draw(docs, learning.ROOT / "results" / "paper" / "learning", None)
    assert (docs / "learning.md").read_text() == committed.read_text()
    drawn = sorted(p.name for p in (docs / "figures").glob("learning_*.png"))
    assert sorted(p.name for p in (learning.ROOT / "docs" / "figures").glob("learning_*.png")) == drawn
