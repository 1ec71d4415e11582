"""`report` on small synthetic studies: every figure (PNG + PDF), tables, report.md, CLI."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

import synthetic
from ablate_rl.analysis import artefacts, load
from ablate_rl.analysis.__main__ import DEFAULT_RECIPES, main
from ablate_rl.analysis.recipes import RecipeError, load_recipes, parse_recipes
from ablate_rl.analysis.report import build_all

RECIPES = DEFAULT_RECIPES


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("report") / "runs"
    synthetic.make_demo(root)
    synthetic.make_study(
        root,
        "td3_init",
        {a: {"init": a} for a in ("naive", "kaiming", "orthogonal")},
        {"naive": 500.0, "kaiming": 350.0, "orthogonal": 750.0},
        algo="td3",
        seed=1,
    )
    return root


def initdist_csv(out: Path) -> None:
    """The initdist data where `make figures` writes it: the output folder's data/."""
    x = np.linspace(-1, 1, 41)
    rows = [
        pd.DataFrame(
            {"scheme": scheme, "bin_center": x, "density": np.exp(-(x**2) / (2 * w**2)) / w, "mass_at_limits": mass}
        )
        for scheme, w, mass in (("naive", 0.2, 0.01), ("kaiming", 0.6, 0.2), ("orthogonal", 0.4, 0.05))
    ]
    (out / "data").mkdir(parents=True, exist_ok=True)
    pd.concat(rows).to_csv(out / "data" / "initdist_td3.csv", index=False)


def assert_not_blank(png: Path) -> None:
    image = matplotlib.image.imread(png)[..., :3]
    ink = np.mean(np.any(image < 0.9, axis=-1))
    colours = len(np.unique((image * 255).astype(np.uint8).reshape(-1, 3), axis=0))
    assert ink > 0.03 and colours > 20, f"{png.name} looks blank ({ink:.3f} ink, {colours} colours)"


@pytest.mark.slow
def test_report_writes_every_figure_table_and_report_md(runs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # data paths are also looked up in the cwd: not the developer's figures/
    out = tmp_path / "figures_out"
    initdist_csv(out)
    report = build_all(load.load_runs(runs), load_recipes(RECIPES), out, base_dir=tmp_path, n_resamples=300)
    built = {a.recipe.name: a for a in report.built}
    assert set(built) == {
        "demo_curves",
        "demo_kl",
        "demo_effects",
        "demo_aggregate",
        "td3_init_curves",
        "td3_init_effects",
        "td3_init_aggregate",
        "initdist",
    }
    for name in ("demo_curves", "demo_kl", "demo_aggregate", "td3_init_curves", "td3_init_aggregate", "initdist"):
        assert (out / f"{name}.pdf").stat().st_size > 1000
        assert_not_blank(out / f"{name}.png")
    for name in ("demo_effects", "td3_init_effects", "demo_aggregate", "td3_init_aggregate"):
        for ext in ("csv", "md", "tex"):
            assert (out / f"{name}.{ext}").stat().st_size > 100
    effects = pd.read_csv(out / "td3_init_effects.csv")
    assert set(effects["baseline"]) == {"orthogonal"} and len(effects) == 2 * 2 * 2
    # each row shows both arms' own means; "final" is the mean of the last 3 evaluations
    rows = []
    for d in (runs / "td3_init").iterdir():
        if d.is_dir():
            factors = dict(kv.split("=", 1) for kv in d.name.split(","))
            rows.append({**factors, "last": pd.read_csv(d / "eval.csv")["return_mean"].iloc[-3:].mean()})
    finals = pd.DataFrame(rows).groupby(["env", "init"])["last"].mean()
    for row in effects[effects["score"] == "final"].itertuples():
        assert row.mean == pytest.approx(finals[row.env, row.arm])
        assert row.mean_base == pytest.approx(finals[row.env, "orthogonal"])
    assert "| mean | mean_base |" in (out / "td3_init_effects.md").read_text()
    text = report.path.read_text()
    assert text.index("## Completeness") < text.index("## Not built") < text.index("![")
    for png in out.glob("*.png"):
        assert f"]({png.name})" in text
    assert "study `sac_init`: no runs found" in text and "initdist_sac.csv" in text
    assert (out / "completeness.csv").exists() and (out / "issues.csv").exists()


def test_cli_exit_codes_and_outputs(runs, tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(
            [
                "effects",
                str(runs),
                "--out",
                str(out),
                "--recipes",
                str(RECIPES),
                "--study",
                "demo",
                "--resamples",
                "200",
                "--quiet",
            ]
        )
        == 0
    )
    assert (out / "demo_effects.tex").exists() and not (out / "report.md").exists()
    assert main(["load", str(runs), "--out", str(out)]) == 0
    assert "Runs per study and arm" in capsys.readouterr().out
    assert len(pd.read_parquet(out / "evals.parquet")) == 2 * 3 * 11 + 3 * 2 * 3 * 11
    with pytest.raises(SystemExit) as bad_dir:
        main(["report", str(tmp_path / "nowhere")])
    bad = tmp_path / "bad.yaml"
    bad.write_text("recipes:\n  - {name: x, kind: curvs, study: demo}\n")
    with pytest.raises(SystemExit) as bad_recipes:
        main(["report", str(runs), "--recipes", str(bad), "--quiet"])
    assert bad_dir.value.code == bad_recipes.value.code == 2


def test_a_failing_recipe_is_recorded_and_the_rest_still_built(runs, tmp_path, monkeypatch, capsys):
    def broken(ctx, recipe):
        raise ValueError("'xerr' must not contain negative values")

    monkeypatch.setitem(artefacts.BUILDERS, "aggregate", broken)
    out = tmp_path / "out"
    argv = ["report", str(runs), "--out", str(out), "--study", "demo", "--resamples", "200", "--quiet"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "recipe demo_aggregate failed" in err and "Traceback" in err and "1 recipe(s) failed (demo_aggregate)" in err
    assert (out / "demo_curves.png").exists() and (out / "demo_effects.csv").exists()
    text = (out / "report.md").read_text()
    assert "failed: ValueError: 'xerr' must not contain negative values: `demo_aggregate`" in text


def test_recipe_validation_and_expansion():
    recipes = parse_recipes(
        {
            "defaults": {"facets": "env"},
            "recipes": [{"name": "a", "kind": ["curves", "kl"], "study": "s", "arms": ["x", "y"]}],
        }
    )
    assert [(r.name, r.kind, r.arms) for r in recipes] == [
        ("a_curves", "curves", ("x", "y")),
        ("a_kl", "kl", ("x", "y")),
    ]
    with pytest.raises(RecipeError, match="unknown key"):
        parse_recipes({"recipes": [{"name": "a", "kind": "curves", "study": "s", "colour": "red"}]})
    with pytest.raises(RecipeError, match="needs a `study`"):
        parse_recipes({"recipes": [{"name": "a", "kind": "effects"}]})
    paper = {r.study for r in load_recipes(RECIPES)}
    assert paper >= {
        "td3_init",
        "sac_init",
        "trpo_init",
        "td3_warmstart",
        "trpo_norm",
        "td3_norm",
        "sac_norm",
        "ppo_adaptive",
        "ppo_adaptive_extra",
        "demo",
    }


def test_studies_without_a_recipe_get_a_kl_figure_when_their_runs_log_a_kl(runs):
    """The synthetic demo (PPO) logs approx_kl in train.csv, td3_init logs none."""
    from ablate_rl.analysis.report import auto_recipes

    kinds = {(r.study, r.kind) for r in auto_recipes(load.load_runs(runs), [])}
    assert ("demo", "kl") in kinds and ("demo", "curves") in kinds
    assert ("td3_init", "curves") in kinds and ("td3_init", "kl") not in kinds
