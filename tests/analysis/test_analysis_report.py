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
    synthetic.make_td3_init(root)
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
    argv = ["report", str(runs), "--out", str(out), "--study", "demo", "--resamples", "200", "--quiet", "--jobs", "1"]
    assert main(argv) == 1  # --jobs 1: the recipes are built in this process, where the broken builder is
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


@pytest.fixture
def figures(monkeypatch) -> dict:
    """Every figure a builder saves, by name, left open for inspection."""
    saved: dict = {}
    save = artefacts.plots.save_figure

    def keep(fig, out_dir, name):
        saved[name] = fig
        paths = save(fig, out_dir, name)
        return paths

    monkeypatch.setattr(artefacts.plots, "save_figure", keep)
    monkeypatch.setattr(artefacts.plots.plt, "close", lambda fig=None: None)
    return saved


def context(root: Path, out: Path) -> artefacts.Context:
    return artefacts.Context(load.load_runs(root), out, n_resamples=200)


def band_ys(fig) -> np.ndarray:
    paths = [p for ax in fig.axes for c in ax.collections for p in c.get_paths()]
    return np.concatenate([p.vertices[:, 1] for p in paths]) if paths else np.array([])


def test_curve_bands_stay_in_the_return_range_and_two_seeds_are_drawn_as_runs(tmp_path, figures):
    root = tmp_path / "runs"
    arms = {"near_max": {"init": "near_max"}, "near_zero": {"init": "near_zero"}}
    synthetic.make_study(
        root, "edge", arms, {"near_max": 990.0, "near_zero": 10.0}, envs=("cartpole_balance",), noise=60.0
    )
    synthetic.make_study(root, "two", arms, {"near_max": 800.0, "near_zero": 200.0}, seeds=range(2), noise=60.0)
    ctx = context(root, tmp_path / "out")
    edge = artefacts.build_curves(
        ctx, parse_recipes({"recipes": [{"name": "edge", "kind": "curves", "study": "edge"}]})[0]
    )
    ys = band_ys(figures["edge"])
    assert len(ys) and ys.min() >= 0.0 and ys.max() <= 1000.0 and ys.max() == 1000.0
    assert "clipped to [0, 1000]" in edge.notes[0]
    assert figures["edge"].axes[0].get_ylabel() == "evaluation return"
    two = artefacts.build_curves(
        ctx, parse_recipes({"recipes": [{"name": "two", "kind": "curves", "study": "two"}]})[0]
    )
    assert len(band_ys(figures["two"])) == 0  # 2 seeds: a t band would span 12.7 standard errors
    for ax in figures["two"].axes:
        assert len(ax.lines) == 2 * (1 + 2)  # each arm: its mean and its two runs
    assert "fewer than 3 seeds on a task: no band, their runs drawn" in two.notes[0]


def kl_recipe(study: str):
    return parse_recipes({"recipes": [{"name": f"{study}_kl", "kind": "kl", "study": study}]})[0]


def horizontal_lines(fig) -> list:
    return [line for ax in fig.axes for line in ax.lines if list(line.get_xdata()) == [0, 1]]


def test_kl_thresholds_come_from_each_arms_config(runs, tmp_path, figures):
    """The demo's arms: lrs+an (no KL technique) and lrs+an+kl_cutoff (threshold 0.01 in its config);
    one run's config raised to 0.02 shows the value is the config's, not the recipe's."""
    ctx = context(runs, tmp_path / "out")
    artefacts.build_kl(ctx, kl_recipe("demo"))
    (line,) = horizontal_lines(figures["demo_kl"])
    assert list(line.get_ydata()) == [0.01, 0.01]
    legend = [t.get_text() for t in figures["demo_kl"].legends[0].get_texts()]
    assert legend == ["lrs+an", "lrs+an+kl_cutoff", "KL-cutoff threshold 0.01"]
    assert line.get_color() == artefacts.plots.styles(["lrs+an", "lrs+an+kl_cutoff"])["lrs+an+kl_cutoff"][0]
    rows = load.load_train(ctx.runset, ["demo"], columns=["approx_kl"])[0]
    rows = rows.merge(ctx.runset.runs[["run", "arm", "env"]], on="run") if "arm" not in rows else rows
    limits, notes = artefacts.kl_limits(ctx, kl_recipe("demo"), rows)
    assert limits == {"lrs+an+kl_cutoff": {"KL-cutoff threshold": 0.01}} and notes == []
    assert artefacts.kl_limits(ctx, kl_recipe("demo"), rows[rows["arm"] == "lrs+an"]) == ({}, [])


def test_kl_limits_of_a_config():
    cfg = {"adaptive": {"lrs": {}, "kl_stop": {"threshold": 0.03}, "kl_cutoff": {"coef": 100.0}}, "algo": {}}
    assert artefacts._kl_limits_of(cfg, 0.01) == (
        {"KL-stopping threshold": 0.03, "KL-cutoff threshold": 0.01},
        ["kl_cutoff"],  # selected, no threshold recorded: drawn at the recipe's kl_target, and noted
    )
    assert artefacts._kl_limits_of({"adaptive": {"lrs": {}}, "algo": {"name": "ppo"}}, 0.01) == ({}, [])
    assert artefacts._kl_limits_of({"adaptive": {}, "algo": {"name": "trpo", "max_kl": 0.02}}, 0.01) == (
        {"trust region (max KL)": 0.02},
        [],
    )


def test_the_kl_techniques_named_by_the_analysis_are_the_registrys():
    """The analysis reads KL thresholds without importing the techniques (torch): its list of them
    must be the registry's techniques with a KL hook, each with a `threshold`."""
    from dataclasses import fields

    from ablate_rl.techniques import registry

    with_kl = {n for n, t in registry.load().items() if any(h.startswith("policy_kl") for h in t.hooks)}
    assert set(artefacts.KL_TECHNIQUES) == with_kl
    for name in with_kl:
        assert "threshold" in {f.name for f in fields(registry.TECHNIQUES[name].config)}


def test_a_kl_panel_of_one_point_per_run_shows_the_points(tmp_path, figures):
    root = tmp_path / "runs"
    study = synthetic.make_study(
        root, "one", {"none": {"adaptive": []}}, {"none": 500.0}, envs=("cartpole_balance",), kl={"none": 0.02}
    )
    for run in study.iterdir():
        if run.is_dir():
            lines = (run / "train.csv").read_text().splitlines()
            (run / "train.csv").write_text("\n".join(lines[:2]) + "\n")  # one update, at the same step in each run
    artefacts.build_kl(context(root, tmp_path / "out"), kl_recipe("one"))
    ax = figures["one_kl"].axes[0]
    assert "o" in [line.get_marker() for line in ax.lines] and ax.containers  # the point and its interval
    assert horizontal_lines(figures["one_kl"]) == []  # the arm selects no KL technique


def test_the_two_sd_mark_is_shown_only_beside_a_significant_test(runs, tmp_path):
    """Two seeds per arm 100 apart with seed SD 28: the paper's 2-SD criterion holds, Welch's test
    (t = 3.5 on 2 df) does not reject; td3_init's planted 250-point gaps at 3 seeds pass both."""
    root = tmp_path / "runs"
    arms = {"a": {"init": "a"}, "b": {"init": "b"}}
    study = synthetic.make_study(
        root,
        "sd",
        arms,
        {"a": 500.0, "b": 400.0},
        envs=("cartpole_balance",),
        seeds=range(2),
        noise=0.0,
        baseline={"init": "b"},
    )
    for arm, final in (("a", 500.0), ("b", 400.0)):
        curve = synthetic.learning_curve(final, 11, 0.0, np.random.default_rng(0)) + 40.0
        overrides = {"algo": "ppo", "init": arm, "env": "cartpole_balance"}
        synthetic.write_run(study, overrides, study="sd", seed=1, returns=curve, steps=10000, eval_every=1000)
    recipe = parse_recipes({"recipes": [{"name": "sd", "kind": "effects", "study": "sd"}]})[0]
    built = artefacts.build_effects(context(root, tmp_path / "out"), recipe)
    table = pd.read_csv(tmp_path / "out" / "sd.csv")
    assert table["two_sd"].all() and (table["p_welch_holm"] > 0.05).all() and not table["two_sd_sig"].any()
    assert "✓" not in built.markdown and "two_sd_sig" in built.markdown
    assert any("two_sd_sig: ✓ where" in note for note in built.notes)
    recipe = parse_recipes({"recipes": [{"name": "t", "kind": "effects", "study": "td3_init"}]})[0]
    strong = artefacts.build_effects(context(runs, tmp_path / "out"), recipe)
    table = pd.read_csv(tmp_path / "out" / "t.csv")
    assert (table["two_sd_sig"] == (table["two_sd"] & (table["p_welch_holm"] < 0.05))).all()
    assert table["two_sd_sig"].any() and "✓" in strong.markdown


def test_a_report_of_studies_without_claims_says_nothing_of_claims(runs, tmp_path):
    from ablate_rl.analysis.__main__ import DEFAULT_CLAIMS
    from ablate_rl.analysis.claims import load_claims

    root = tmp_path / "runs"
    synthetic.make_study(root, "mine", {"x": {"init": "x"}, "y": {"init": "y"}}, {"x": 300.0, "y": 500.0})
    claims = load_claims(DEFAULT_CLAIMS)
    for studies in (None, ["mine"]):
        out = tmp_path / f"out_{bool(studies)}"
        report = build_all(load.load_runs(root), [], out, kinds=("curves",), studies=studies, claims=claims)
        text = report.path.read_text()
        assert "claims" not in text.lower() and not (out / "claims.csv").exists()
    out = tmp_path / "paper"  # a folder holding one of the paper's studies keeps them
    report = build_all(load.load_runs(runs), [], out, kinds=("curves",), studies=["td3_init"], claims=claims)
    assert "## The paper's claims" in report.path.read_text() and (out / "claims.csv").exists()
