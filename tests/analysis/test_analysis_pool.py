"""A report built by worker processes writes the files a serial build writes, in recipe order,
and a recipe that fails in a worker costs only itself."""

from __future__ import annotations

from pathlib import Path

import pytest

import synthetic
from ablate_rl.analysis import load
from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS, DEFAULT_RECIPES
from ablate_rl.analysis.claims import load_claims
from ablate_rl.analysis.pool import RecipeBuilds
from ablate_rl.analysis.recipes import load_recipes, parse_recipes
from ablate_rl.analysis.report import build_all


@pytest.fixture(scope="module")
def runset(tmp_path_factory) -> load.RunSet:
    root = tmp_path_factory.mktemp("pool") / "runs"
    synthetic.make_td3_init(root)
    return load.load_runs(root, use_cache=False)


def files(folder: Path) -> dict[str, bytes]:
    """Every file but the PDFs (they carry their creation date)."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.suffix != ".pdf"
    }


def test_workers_write_what_a_serial_build_writes(runset, tmp_path):
    recipes = [r for r in load_recipes(DEFAULT_RECIPES) if r.study == "td3_init"]
    kw = dict(studies=["td3_init"], n_resamples=200, use_cache=False, claims=load_claims(DEFAULT_CLAIMS))
    serial = build_all(runset, recipes, tmp_path / "serial", jobs=1, **kw)
    pooled = build_all(runset, recipes, tmp_path / "pooled", jobs=2, **kw)
    assert [a.recipe.name for a in pooled.artefacts] == [a.recipe.name for a in serial.artefacts]
    assert len(serial.built) >= 3 and not any(a.failed for a in pooled.artefacts)
    mine, theirs = files(tmp_path / "serial"), files(tmp_path / "pooled")
    assert mine.keys() == theirs.keys() and "claims.csv" in mine
    assert [k for k in mine if mine[k] != theirs[k]] == []


def test_a_recipe_that_cannot_be_built_in_a_worker_costs_only_itself(runset, tmp_path):
    good = [r for r in load_recipes(DEFAULT_RECIPES) if r.study == "td3_init" and r.kind == "effects"]
    bad = parse_recipes({"recipes": [{"name": "broken", "kind": "effects", "study": "no_such_study"}]})
    from ablate_rl.analysis.artefacts import Context

    ctx = Context(runset, tmp_path, n_resamples=200, use_cache=False)
    with RecipeBuilds(ctx, [*bad, *good], jobs=2) as builds:
        out = builds.results()
    assert [a.recipe.name for a in out] == ["broken", *(r.name for r in good)]
    assert not out[0].files and out[0].notes and all(a.files for a in out[1:])


def test_a_recipe_that_raises_becomes_a_failed_artefact(runset, tmp_path, monkeypatch):
    from ablate_rl.analysis import pool

    def explode(ctx, recipe):
        raise RuntimeError("drawing failed")

    monkeypatch.setattr(pool, "build", explode)
    recipe = next(r for r in load_recipes(DEFAULT_RECIPES) if r.study == "td3_init")
    with RecipeBuilds(pool.Context(runset, tmp_path), [recipe], jobs=1) as builds:
        (artefact,) = builds.results()
    assert artefact.failed and artefact.notes == ["failed: RuntimeError: drawing failed"]


def test_an_unchanged_study_is_reused_and_a_changed_one_rebuilt(tmp_path, monkeypatch):
    from ablate_rl.analysis import pool

    root = tmp_path / "runs"
    synthetic.make_td3_init(root)
    recipes = [r for r in load_recipes(DEFAULT_RECIPES) if r.study == "td3_init"]
    out = tmp_path / "out"
    first = build_all(load.load_runs(root), recipes, out, studies=["td3_init"], n_resamples=200)
    assert first.built
    written = files(out)

    def explode(ctx, recipe):
        raise RuntimeError("drawn again")

    monkeypatch.setattr(pool, "build", explode)
    again = build_all(load.load_runs(root), recipes, out, studies=["td3_init"], n_resamples=200)
    assert not any(a.failed for a in again.artefacts) and files(out) == written  # nothing drawn again
    assert [a.files for a in again.artefacts] == [a.files for a in first.artefacts]

    png = next(out.glob("*.png"))
    png.write_bytes(b"edited")  # an output edited by hand: its recipe is built again
    edited = build_all(load.load_runs(root), recipes, out, studies=["td3_init"], n_resamples=200)
    assert [a.recipe.name for a in edited.artefacts if a.failed] == [png.stem]

    run = next(root.glob("td3_init/*seed=0*"))
    (run / "eval.csv").write_text((run / "eval.csv").read_text().replace(".", "1", 1))  # the data changed
    changed = build_all(load.load_runs(root), recipes, out, studies=["td3_init"], n_resamples=200)
    assert all(a.failed for a in changed.artefacts)  # every recipe of the study is built again


def test_no_cache_means_no_reuse(runset, tmp_path, monkeypatch):
    from ablate_rl.analysis import pool, reuse

    recipe = next(r for r in load_recipes(DEFAULT_RECIPES) if r.study == "td3_init")
    assert reuse.key(pool.Context(runset, tmp_path, use_cache=False), recipe) is None
    assert reuse.key(pool.Context(runset, tmp_path), recipe) is not None
