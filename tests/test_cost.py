"""The cost estimate: its model against hand-computed cases, the dry run, and a real calibration."""

import json
import math
import time

import pytest

from ablate_rl.launch import slurm
from ablate_rl.tools import cost
from helpers import TINY, cli, compose_run, run_dirs


def test_makespan_longest_first_against_hand_computed_cases():
    assert cost.makespan([], 4) == 0
    assert cost.makespan([3, 3, 2, 2, 2], 2) == 7  # LPT: {3,2,2} {3,2}
    assert cost.makespan([5, 1, 1], 10) == 5
    assert cost.makespan([1.0] * 10, 1) == 10


def test_run_seconds_follows_the_stated_model():
    rates = cost.Rates({"td3": 0.004}, {"walker_run": 0.001}, {"walker_run": 0.0015}, startup_s=30, source="x")
    got = rates.run_seconds("td3", "walker_run", 100_000, 10_000, 10)
    assert got == pytest.approx(30 + 100_000 * 0.005 + 11 * 10 * 1000 * 0.0015)  # evals at 0, 10k, ..., 100k
    table = cost.Rates().run_seconds("sac", "walker_run", 100_000, 10_000, 10)  # no calibration: the table
    assert table == pytest.approx(
        slurm.STARTUP_S + 100_000 / slurm.train_steps_per_s("sac") + 11 * 10 * 1000 / slurm.EVAL_STEPS_PER_S
    )


def test_an_off_policy_run_pays_the_agent_rate_only_from_its_first_update():
    rates = cost.Rates({"td3": 0.004, "ppo": 0.001}, {"cheetah_run": 0.001}, {"cheetah_run": 0.002}, 30, "x")
    evals = 11 * 10 * 1000 * 0.002  # 20k steps, evaluated every 2k
    warm = compose_run(["algo=td3", "env=cheetah_run", "steps=20000", "eval.every=2000", "algo.warmup_steps=10000"])
    assert cost.run_seconds(rates, warm) == pytest.approx(30 + 10_000 * 0.004 + 20_000 * 0.001 + evals)
    plain = compose_run(["algo=td3", "env=cheetah_run", "steps=20000", "eval.every=2000"])  # learning_starts 1000
    assert cost.run_seconds(rates, plain) == pytest.approx(30 + 19_000 * 0.004 + 20_000 * 0.001 + evals)
    ppo = compose_run(["algo=ppo", "env=cheetah_run", "steps=20000", "eval.every=2000"])  # updates from the start
    assert cost.run_seconds(rates, ppo) == pytest.approx(30 + 20_000 * 0.002 + evals)


def test_eval_count_against_hand_counted_schedules():
    assert slurm.eval_count(100_000, 10_000) == 11  # 0, 10k, ..., 100k
    assert slurm.eval_count(20_000, 3_000) == 8  # 0, 3k, ..., 18k, and the end
    assert slurm.eval_count(150_000, 25_000) == 7
    assert slurm.eval_count(4, 4) == 2


def test_a_task_without_a_calibrated_rate_costs_as_the_slowest_and_the_estimate_says_so():
    rates = cost.Rates(
        {"td3": 0.004},
        {"walker_run": 0.001, "cartpole_balance": 0.0002},
        {"walker_run": 0.0015, "cartpole_balance": 0.0003},
        startup_s=30,
        source="x",
    )
    slowest = rates.run_seconds("td3", "walker_run", 100_000, 10_000, 10)
    assert rates.run_seconds("td3", "finger_spin", 100_000, 10_000, 10) == slowest
    assert rates.run_seconds("td3", "gym:Pendulum-v1", 100_000, 10_000, 10) == slowest
    run = compose_run(["algo=td3", "env=dmc", "env.name=finger_spin"])
    study_task = compose_run(["algo=td3", "env=walker_run"])
    est = cost.estimate([(run, "new", 0), (study_task, "new", 0)], rates)
    assert est.uncalibrated == ["finger_spin"]
    assert "no calibrated rate for finger_spin: costed as the slowest calibrated task" in est.text("local", 1)
    assert "no calibrated rate" not in cost.estimate([(study_task, "new", 0)], rates).text("local", 1)


@pytest.mark.slow
def test_a_dry_run_prints_plan_and_cost_and_starts_nothing(tmp_path):
    proc = cli(["-m", "sweep=td3_init", "--dry-run"], tmp_path)
    assert "study td3_init: 180 runs" in proc.stdout and "core-hours" in proc.stdout
    assert "dry run: nothing was started" in proc.stdout
    assert list(tmp_path.iterdir()) == []
    slurm_run = cli(["-m", "sweep=td3_init", "hydra/launcher=slurm", "--dry-run"], tmp_path)
    assert "10 nodes x 32 cores" in slurm_run.stdout


@pytest.mark.slow
def test_finished_runs_cost_nothing_and_every_multirun_says_its_cost(tmp_path):
    tiny = [a for a in TINY if not a.startswith("seed")]
    first = cli(["-m", *tiny, "seed=0,1"], tmp_path)
    assert "cost: 2 runs to train (0 already done)" in first.stdout
    again = cli(["-m", *tiny, "seed=0,1,2", "--dry-run"], tmp_path)
    assert "cost: 1 runs to train (2 already done)" in again.stdout
    assert len(run_dirs(tmp_path)) == 2


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_a_calibration_measures_caches_and_is_used(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(cost, "measure_startup", lambda: 7.0)  # a real one: the slow test below
    assert "built-in table" in cost.load_rates().source
    rates = cost.calibrate(["ppo"], ["cartpole_balance"], seconds=0.5, progress=lambda line: None)
    assert 0 < rates.env_s["cartpole_balance"] < 0.01 and rates.agent_s["ppo"] >= 0
    assert math.isfinite(rates.agent_s["ppo"])
    cost.save_rates(rates)
    loaded = cost.load_rates()
    assert loaded.agent_s == rates.agent_s and "calibrated on" in loaded.source
    assert loaded.startup_s == rates.startup_s == 7.0
    data = json.loads(cost.cache_path().read_text())
    assert list(data) == [cost.machine_key()]


@pytest.mark.slow
def test_the_start_up_is_a_real_run_minus_its_loop_and_the_loop_evaluates_as_counted(tmp_path):
    t0 = time.perf_counter()
    startup = cost.measure_startup()
    assert 0 < startup < time.perf_counter() - t0
    tiny = [a for a in TINY if not a.startswith("seed")]
    cli([*tiny, "seed=0"], tmp_path)
    (run,) = run_dirs(tmp_path)
    rows = (run / "eval.csv").read_text().splitlines()[1:]
    run_cfg = compose_run(tiny)
    assert len(rows) == slurm.eval_count(run_cfg.steps, run_cfg.eval.every)


@pytest.mark.slow
def test_a_job_identity_is_the_config_hash_its_run_records(tmp_path):
    """Run sharing and the grid's cost rest on this: the planner's identity == the run's own hash."""
    from ablate_rl.launch.study import plan

    tiny = [a for a in TINY if not a.startswith("seed")]
    cli([*tiny, "seed=3"], tmp_path)
    (run,) = run_dirs(tmp_path)
    recorded = json.loads((run / "status.json").read_text())["config_hash"]
    (job,) = plan([*tiny, "seed=3"], multirun=True).jobs
    assert job.identity == recorded
    other = plan([*tiny, "seed=4", "study=elsewhere"], multirun=True).jobs[0]
    assert other.identity != recorded  # the seed is part of it; the study name is not:
    assert plan([*tiny, "seed=3", "study=elsewhere"], multirun=True).jobs[0].identity == recorded


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_the_paper_grid_counts_runs_shared_between_studies():
    table = cost.grid_table(("td3_init", "td3_norm"), rates=cost.Rates())
    rows = {line.split("|")[1].strip(): line.split("|") for line in table.splitlines() if line.startswith("| td3")}
    assert rows["td3_init"][3].strip() == "0"
    assert rows["td3_norm"][3].strip() == "60"  # normalization=none is td3_init's orthogonal arm


def test_check_sets_the_estimate_beside_the_measured_loop_of_runs_finished_in_one_attempt(tmp_path):
    from omegaconf import OmegaConf

    from ablate_rl.launch.study import load_stored
    from helpers import composed

    load_stored()  # the registered algorithms' options
    rates = cost.Rates({"ppo": 0.001}, {"cartpole_swingup": 0.0005}, {"cartpole_swingup": 0.001}, startup_s=10)
    overrides = ["algo=ppo", "env=cartpole_swingup", "steps=20000", "eval.every=10000", "eval.episodes=2"]
    loop = rates.run_seconds("ppo", "cartpole_swingup", 20_000, 10_000, 2) - 10  # 20000 * 1.5 ms + 3 * 2000 * 1 ms
    assert loop == pytest.approx(36.0)
    cases = [  # wall_time, attempts, started, other status keys: only the first two are comparable
        (45.0, 1, 200.0, {}),
        (27.0, 1, 300.0, {}),
        (99.0, 2, 300.0, {}),  # resumed
        (9.0, 1, 50.0, {}),  # before --since
        (30.0, 1, 300.0, {"shared_from": "../../other/run"}),  # trained by another study
        (30.0, 1, 300.0, {"cpu": {"model": "another CPU"}}),  # at other rates
        (30.0, 1, None, {"state": "failed"}),
    ]
    for seed, (wall, attempts, started, extra) in enumerate(cases):
        run = tmp_path / f"seed={seed}"
        (run / ".hydra").mkdir(parents=True)
        OmegaConf.save(composed([*overrides, f"seed={seed}"]), run / ".hydra/config.yaml")
        status = {"state": "completed", "attempts": attempts, "wall_time": wall, "started": started, **extra}
        (run / "status.json").write_text(json.dumps(status))
    bf16 = tmp_path / "seed=9"  # costed at float32 rates it would skew the ratio
    (bf16 / ".hydra").mkdir(parents=True)
    OmegaConf.save(
        composed(["algo=td3", "env=cartpole_swingup", "algo.precision=bfloat16"]), bf16 / ".hydra/config.yaml"
    )
    (bf16 / "status.json").write_text(json.dumps({"state": "completed", "attempts": 1, "wall_time": 5, "started": 300}))
    lines = cost.check(tmp_path, rates, since=100.0).splitlines()
    assert lines[2:4] == ["| seed=0 | 36 | 45 | 1.25 |", "| seed=1 | 36 | 27 | 0.75 |"]
    assert lines[4] == "| **all 2** | 72 | 72 | **1.00** |"
    assert "2 runs compared, 6 left out" in lines[-1]
