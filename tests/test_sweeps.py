"""Every study file composes, validates every job and expands to its grid; what a study file says
about itself (``ablate_rl.config.catalog``) is what every list of studies reads."""

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from ablate_rl.analysis.recipes import load_recipes
from ablate_rl.config import catalog, layout
from ablate_rl.launch.study import CONF_DIR, load_stored, main, plan
from ablate_rl.run.config import ConfigError, Settings
from helpers import assert_plan_refused

RECIPES = layout.RECIPES
SHIPPED = catalog.studies([CONF_DIR])
GRIDS = [s.name for s in SHIPPED if s.design is None]  # a drawn design's jobs are no product (test_design)
PAPER_TASKS = {"cartpole_balance", "cartpole_swingup", "acrobot_swingup", "cheetah_run", "hopper_hop", "walker_run"}
#: the paper's budget, which config.yaml's defaults give every study file that does not say otherwise
STEPS, EVAL_EVERY, EVAL_EPISODES, SEEDS = 1_000_000, 10_000, 10, 10


def shipped(name: str) -> catalog.Study:
    return next(s for s in SHIPPED if s.name == name)


@pytest.mark.parametrize("study", GRIDS)
@pytest.mark.slow
def test_study_expands_to_its_grid_and_every_job_validates(study):
    info = shipped(study)
    launch = plan([f"sweep={study}"], multirun=True)
    assert launch.study == study
    assert len(launch.jobs) == info.runs > 0  # the product of its factors' values
    assert len({j.dir for j in launch.jobs}) == len(launch.jobs)
    assert all(j.dir.parent.name == study for j in launch.jobs)
    arms = {tuple(o for o in j.overrides if o.split("=")[0] not in catalog.NOT_ARMS) for j in launch.jobs}
    assert len(arms) == info.arms
    assert launch.baseline == info.baseline != {}  # every study names the arm the others are compared with
    if info.section:  # a study of the paper runs the paper's grid
        assert {j.run.env for j in launch.jobs} == PAPER_TASKS
        assert {j.run.seed for j in launch.jobs} == set(range(SEEDS))
        run = launch.jobs[0].run
        assert (run.steps, run.eval.every, run.eval.episodes) == (STEPS, EVAL_EVERY, EVAL_EPISODES)


def test_hydra_serves_the_files_of_sweeps_as_group_sweep():
    """hydra_plugins/ablate_rl_studies: Hydra's own options of group ``sweep`` are the files of
    sweeps/, a study composes by its name with its ``# @package _global_`` header, and the defaults
    list derives its budget file from the choice."""
    load_stored()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        options = GlobalHydra.instance().config_loader().get_group_options("sweep")
        cfg = compose("config", overrides=["sweep=td3_init", "budget=reduced"], return_hydra_config=True)
    assert options == sorted(p.stem for p in layout.SWEEPS_DIR.glob("*.yaml"))
    assert cfg.hydra.runtime.choices["sweep"] == "td3_init"
    assert cfg.hydra.runtime.choices["budget_study"] == "reduced_td3_init"
    assert cfg.study == "td3_init" and "sweep" not in cfg  # the file's keys are the whole config's
    assert cfg.hydra.sweeper.params.init == "naive,kaiming,orthogonal"


def test_every_study_file_says_what_it_is():
    assert len(SHIPPED) == len(list(layout.SWEEPS_DIR.glob("*.yaml")))
    for s in SHIPPED:
        assert yaml.safe_load(s.path.read_text())["study"] == s.name  # its runs land in runs/<its name>/
        assert s.title or s.description, s.name
        assert s.design is not None or s.baseline, s.name


@pytest.mark.parametrize("study", [s.name for s in SHIPPED])
def test_study_files_state_only_what_differs_from_the_defaults(study):
    defaults = OmegaConf.to_container(OmegaConf.structured(Settings))
    data = yaml.safe_load(shipped(study).path.read_text())
    same = [k for k in ("steps", "eval", "seed", "threads") if k in data and data[k] == defaults[k]]
    assert not same, f"{study} restates the run settings' defaults {same}: leave them out"


def test_the_reproduction_runs_every_listed_study_at_its_reduced_budget(capsys):
    order = catalog.reproduction(SHIPPED)
    assert order and all("reduced" in s.budgets for s in order)  # make reproduce runs budget=reduced
    assert {s.name for s in catalog.paper(SHIPPED)} <= {s.name for s in order}  # the paper's studies are in it
    assert main(["--list", "--reproduce"]) == 0
    assert capsys.readouterr().out.split("\n") == [*(s.name for s in order), ""]  # one name a line, in order


def test_the_list_is_a_table_of_every_study(capsys):
    assert main(["--list"]) == 0
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| ") and not r.startswith("| study ")]
    assert [r.split(" | ")[0].removeprefix("| ") for r in rows] == [s.name for s in SHIPPED]
    td3 = next(r for r in rows if r.startswith("| td3_init "))
    assert "| 4.1 |" in td3 and "| 3 (init: naive, kaiming, orthogonal) |" in td3 and td3.endswith("| paper, reduced |")


def spelled(baseline):
    return {k: str(v) for k, v in baseline.items()} if isinstance(baseline, dict) else baseline


def test_recipes_take_title_and_baseline_from_their_study():
    """One source: a recipe states a title or baseline only where it differs from its study's."""
    entries = yaml.safe_load(RECIPES.read_text())["recipes"]
    for e in entries:
        study = catalog.find(e["study"], [CONF_DIR]) if "study" in e else None
        if study is not None:
            assert e.get("title") != study.title, e["name"]
            assert spelled(e.get("baseline")) != spelled(study.baseline), e["name"]
    for r in load_recipes(RECIPES):
        entry = next(e for e in entries if r.name in (e["name"], f"{e['name']}_{r.kind}"))
        study = catalog.find(r.study, [CONF_DIR]) if r.study else None
        if study is not None:
            assert r.title == entry.get("title", study.title)
            assert r.baseline == entry.get("baseline", study.baseline)


@pytest.mark.parametrize(
    "info,words",
    [
        ("reproduce: first", ["sweep_info.reproduce='first'", "whole number"]),
        ("reproduce: 0", ["sweep_info.reproduce=0"]),
        ("reprodcue: 3", ["sweep_info.reprodcue", "one of section"]),
        ("section: 4.1", ["sweep_info.section=4.1", "as a string"]),
        ("baseline: orthogonal", ["sweep_info.baseline='orthogonal'", "mapping"]),
        ("title: ''", ["sweep_info.title=''"]),
    ],
)
def test_bad_metadata_is_flagged_in_one_line_and_the_rest_still_listed(scratch_sweep, capsys, info, words):
    name = scratch_sweep("_scratch_meta", f"# @package _global_\nsweep_info:\n  {info}\n")
    assert main(["--list"]) == 1
    out, err = capsys.readouterr()
    assert "| td3_init |" in out and "_scratch_meta" not in out
    (line,) = err.splitlines()
    assert line.startswith("error: ") and f"{name}.yaml" in line
    for w in words:
        assert w in line, line


def test_two_studies_at_one_place_in_the_reproduction_are_refused(scratch_sweep, capsys):
    first = catalog.reproduction(SHIPPED)[0]
    scratch_sweep("_scratch_twin", f"# @package _global_\nsweep_info:\n  reproduce: {first.reproduce}\n")
    with pytest.raises(ConfigError, match=f"sweep_info.reproduce={first.reproduce} is not allowed: .* has that place"):
        catalog.reproduction(catalog.studies())
    assert main(["--list", "--reproduce"]) == 1
    out, err = capsys.readouterr()
    assert out.strip() == "" and err.count("\n") == 1  # nothing for make reproduce to run


def test_a_users_study_joins_the_list_and_a_shipped_name_stays_shipped(scratch_sweep):
    scratch_sweep("_scratch_mine", "# @package _global_\nsweep_info:\n  title: mine\n  reproduce: 99\n")
    scratch_sweep("td3_init", "# @package _global_\nsweep_info:\n  title: not the shipped one\n")
    found = {s.name: s for s in catalog.studies()}
    assert found["_scratch_mine"].title == "mine" and found["_scratch_mine"].budgets == ("paper",)
    assert catalog.reproduction(found.values())[-1].name == "_scratch_mine"
    assert found["td3_init"].path == shipped("td3_init").path  # Hydra's search path: the shipped file wins


def test_smoke_keeps_the_grid_and_moves_it_to_runs_smoke():
    real = plan(["sweep=td3_norm"], multirun=True)
    smoke = plan(["sweep=td3_norm", "debug=smoke"], multirun=True)
    assert [j.dir.name for j in smoke.jobs] == [j.dir.name for j in real.jobs]
    # beside runs/, not inside it: `make figures` (the analysis of runs/) never reads smoke runs
    assert smoke.root.parts[0] == "runs_smoke" and real.root.parts[0] == "runs"


@pytest.mark.parametrize("study", [s.name for s in SHIPPED if "reduced" in s.budgets and s.design is None])
@pytest.mark.slow
def test_the_reduced_budget_can_still_answer_the_claims(study):
    """5+ seeds per arm, 2+ tasks, a non-cartpole task for the on-policy studies, its own runs folder;
    the treatments kept: the on-policy studies at the paper's steps (LRS anneals over its horizon),
    a warm start at most 20% of its run."""
    launch = plan([f"sweep={study}", "budget=reduced"], multirun=True)
    assert launch.root.parts[0] == "runs_reduced"  # beside runs/: the analysis of runs/ never reads it
    envs = {j.run.env for j in launch.jobs}
    seeds = {o for j in launch.jobs for o in j.overrides if o.startswith("seed=")}
    assert len(seeds) >= 5 and len(envs) >= 2
    assert len(launch.jobs) == shipped(study).arms * len(envs) * len(seeds)
    if launch.jobs[0].run.algo.name in ("ppo", "trpo"):
        assert any(not e.startswith("cartpole") for e in envs)
    paper = plan([f"sweep={study}"], multirun=True)
    if launch.jobs[0].run.algo.name in ("ppo", "trpo"):
        assert launch.jobs[0].run.steps == paper.jobs[0].run.steps
    else:
        assert launch.jobs[0].run.steps < paper.jobs[0].run.steps
    for job in launch.jobs:
        assert getattr(job.run.algo, "warmup_steps", 0) <= 0.2 * job.run.steps


def test_demo_is_small():
    assert len(plan(["sweep=demo"], multirun=True).jobs) == 6


def test_command_line_narrows_a_study():
    launch = plan(["sweep=td3_init", "env=cartpole_swingup", "seed=range(2)"], multirun=True)
    assert len(launch.jobs) == 3 * 2


@pytest.mark.parametrize(
    "text,words",
    [
        ("# @package _global_\nstudy: [unclosed\n", ["_scratch_bad"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      init: lecun,he\n", ["init", "he", "orthogonal"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      algo.lr: 1e-3,-1\n", ["algo.lr", "-1"]),
        ("# @package _global_\nhydra:\n  sweeper:\n    params:\n      seed: range(\n", ["seed"]),
    ],
)
def test_malformed_study_files_fail_in_one_line(scratch_sweep, text, words):
    assert_plan_refused(scratch_sweep("_scratch_bad", text), words)
