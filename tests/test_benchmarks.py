"""The benchmark tools' own logic (the benchmarks themselves are not timed tests)."""

import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import same_results  # noqa: E402


def _run(folder: Path, ret: float, wall: float) -> Path:
    folder.mkdir()
    pd.DataFrame({"step": [0, 10], "return_mean": [1.0, ret], "wall_time": [0.0, wall]}).to_csv(
        folder / "eval.csv", index=False
    )
    pd.DataFrame({"step": [10], "loss": [float("nan")], "wall_time": [wall]}).to_csv(folder / "train.csv", index=False)
    return folder


def test_same_results_ignores_wall_clock_and_nan_but_catches_the_last_bit(tmp_path):
    a = _run(tmp_path / "a", 2.0, 1.0)
    assert same_results.compare(a, _run(tmp_path / "b", 2.0, 9.0)) is None
    diff = same_results.compare(a, _run(tmp_path / "c", 2.0 + 2**-50, 1.0))
    assert diff is not None and "eval.csv:return_mean" in diff and "row 1" in diff


@pytest.mark.slow
def test_steady_state_trains_saves_and_times_both_denormal_modes(tmp_path, capsys):
    import steady_state

    steady_state.main(
        ["--algos", "td3", "--train-steps", "1050", "--updates", "1", "--rounds", "1", "--keep", str(tmp_path)]
    )
    out = capsys.readouterr().out
    assert "| td3 | ours ieee |" in out and "| td3 | ours ftz |" in out
    assert (tmp_path / "td3_cartpole_swingup_1050.pt.json").exists()  # a second call only times

    import precision_profile  # splits the saved state's update into matmuls, casts and the rest

    precision_profile.main(
        ["--keep", str(tmp_path), "--algos", "td3", "--train-steps", "1050", "--updates", "1"]
        + ["--precisions", "float32", "--matmul-ratio", "2"]
    )
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("| td3 | float32 |"))
    total, matmul = (float(cell.split()[0]) for cell in row.split("|")[3:5])
    # matmul comes from a profiled loop, total from a separately timed one: on a loaded machine either
    # may swing past the other, so only their presence is checked here (the timing is the benchmark's)
    assert 0 < matmul and 0 < total and row.split("|")[7].strip() == "1.00x"


def test_precision_profile_bounds_the_speed_up_by_amdahl():
    import precision_profile

    fp32 = {"total": 10.0, "matmul": 4.0, "cast": 0.5, "other": 5.5}
    b = precision_profile.bounds(fp32, matmul_ratio=2.0)
    assert b == {"at ratio": 10.0 / (6.0 + 2.0), "free": 10.0 / 6.0}
    out = precision_profile.table({"td3": {"float32": fp32, "bfloat16": dict(fp32, total=8.0)}}, 2.0)
    assert "| td3 | float32 | 10.000 | 4.000 (40%) | 0.500 (5%) | 5.500 (55%) | 1.00x | 1.25x | 1.67x |" in out
    assert "| td3 | bfloat16 | 8.000 |" in out and "| 1.25x |  |  |" in out


def test_steady_state_refuses_the_bfloat16_side_without_native_support(monkeypatch, capsys):
    import steady_state
    from ablate_rl.algos import precision

    monkeypatch.setattr(precision, "native_bfloat16", lambda: False)
    with pytest.raises(SystemExit) as e:
        steady_state.main(["--bf16"])
    assert e.value.code == 2 and "--bf16 needs a CPU with native bfloat16" in capsys.readouterr().err


def test_calibration_simulates_the_analysis_intervals_and_flags_misses():
    import calibration

    rows = calibration.calibrate(reps=400, seeds=(5,), effects=(0.0, 1.0))
    assert [(r["noise"], r["effect (SD)"]) for r in rows] == [
        ("normal", 0.0),
        ("normal", 1.0),
        ("lognormal", 0.0),
        ("lognormal", 1.0),
    ]
    normal_null = rows[0]
    assert normal_null["diff coverage"] + normal_null["diff false positives"] == 1.0
    assert 0.9 < normal_null["diff coverage"] <= 1 and rows[1]["P(improvement)"] > 0.75
    bad = dict(normal_null, **{"P coverage": 0.90, "diff false positives": 0.08})
    assert len(calibration.failures([bad])) == 2
    assert "| normal | 5 | 0 |" in calibration.markdown(rows, 400, 3)


def test_cgp_flops_by_part_match_a_hand_count():
    from types import SimpleNamespace

    import bench_flops

    # critic 3-3-1 on obs 2 + act 1: 2 * (3*3 + 3*1) = 24 FLOPs a row; actor 2-3-1: 2 * (2*3 + 3*1) = 18
    cfg = SimpleNamespace(
        hidden=[3], batch_size=4, cem_samples=5, cem_iters=2, policy_delay=2, gradient_steps=3, update_every=6
    )
    parts = bench_flops.cgp_parts(2, 1, cfg)
    # per env step: one exploration search (2 iters x 5 samples) and half a gradient step, whose
    # searches cover 2 x 5 x 4 = 40 rows; a trained net's first layer skips its input gradient
    assert parts == {
        "exploration search": 2 * 5 * 24,
        "TD-target search": 0.5 * 2 * 40 * 24,
        "policy-target search": 0.5 * 40 * 24 / 2,
        "critic fit": 0.5 * 2 * (3 * 4 * 24 - 2 * 4 * 3 * 3),
        "policy fit": 0.5 * (3 * 4 * 18 - 2 * 4 * 2 * 3) / 2,
    }
    assert sum(parts.values()) == 1698 == bench_flops.per_env_step("cgp", 2, 1, cfg)


@pytest.mark.slow
def test_cgp_profile_attributes_the_time_to_phases_and_ops():
    import cgp_profile

    r = cgp_profile.measure(
        "cartpole_swingup",
        1,
        ["algo.hidden=[16,16]", "algo.learning_starts=20", "algo.batch_size=8", "algo.cem_samples=8"],
    )
    assert r["steps"] == 5 and all(v > 0 for v in r["phases"].values())
    assert sum(r["phases"].values()) < 1 and 0 < r["ops_of_wall"] < 1
    assert abs(sum(share for _, _, share in r["ops"]) - 1) < 1e-9
    assert {"aten::addmm", "aten::baddbmm", "aten::topk"} <= {key for key, _, _ in r["ops"]}
    assert r["flops"] == sum(r["parts"].values()) and r["floor_of_measured"] > 0


@pytest.mark.slow
def test_cem_precision_compares_the_fused_search_with_float32():
    from types import SimpleNamespace

    import torch

    import cem_precision
    from ablate_rl.algos.base import Techniques
    from ablate_rl.algos.cgp import CGP
    from ablate_rl.techniques.configs import NormalizationConfig

    torch.manual_seed(0)
    cfg = CGP.Config(hidden=[32, 32], cem_samples=16, cem_elites=3)
    techniques = Techniques.of(normalization=NormalizationConfig("obs"))
    agent = CGP(3, 2, cfg, techniques, total_steps=1000, num_envs=1, seed=0)
    out = cem_precision.compare(SimpleNamespace(agent=agent), torch.randn(200, 3), 2, "float32_fused")
    for r in out.values():  # rounding-level differences: the same action almost everywhere
        assert r["same action"] > 0.9 and r["|alt - fp32|"] < r["seed noise"]


def test_learning_table_sets_every_source_at_its_nearest_budget_beside_the_runs():
    import learning

    rows = [
        (task, "ppo", seed, step, final + noise)
        for task, final in (("cheetah_run", 300.0), ("hopper_hop", 5.0))
        for seed, noise in ((0, -10.0), (1, 10.0))
        for step in (0, 100_000)
    ]
    rows.append(("walker_run", "trpo", 0, 50_000, 20.0))  # not finished at 100k
    df = pd.DataFrame(rows, columns=["task", "algo", "seed", "step", "return_mean"])
    lines = learning.table(df, learning.curves(df), 100_000).splitlines()
    cheetah = next(line for line in lines if line.startswith("| cheetah_run | ppo |"))
    # CleanRL publishes 1M only; Li 2021 has 100k
    assert "| 2 | 300 ± 14 |" in cheetah
    assert "433 ± 83 at 1M steps (CleanRL); 106 ± 39 at 100k steps (Spinning Up, Li 2021)" in cheetah
    assert learning.reference("cheetah_run", "ppo", 600_000).endswith("204 ± 71 at 500k steps (Spinning Up, Li 2021)")
    walker = next(line for line in lines if line.startswith("| walker_run | trpo |"))
    assert walker == "| walker_run | trpo | 0 | (not finished) | | — |"


def test_env_kernels_times_both_sides_and_restores_the_kernels(capsys):
    import env_kernels
    from ablate_rl.envs import fast_tasks
    from ablate_rl.envs.dmc import TASKS

    before = set(fast_tasks.DOMAINS)
    rows = env_kernels.main(["--rounds", "1", "--steps", "50"])
    assert [r["task"] for r in rows] == list(TASKS)
    assert all(r["slow_us"] > 0 and r["fast_us"] > 0 for r in rows)
    assert fast_tasks.DOMAINS == before
    assert "| cartpole_swingup |" in capsys.readouterr().out
