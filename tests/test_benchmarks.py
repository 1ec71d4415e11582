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
        folder / "eval.csv", index=False)
    pd.DataFrame({"step": [10], "loss": [float("nan")], "wall_time": [wall]}).to_csv(
        folder / "train.csv", index=False)
    return folder


def test_same_results_ignores_wall_clock_and_nan_but_catches_the_last_bit(tmp_path):
    a = _run(tmp_path / "a", 2.0, 1.0)
    assert same_results.compare(a, _run(tmp_path / "b", 2.0, 9.0)) is None
    diff = same_results.compare(a, _run(tmp_path / "c", 2.0 + 2 ** -50, 1.0))
    assert diff is not None and "eval.csv:return_mean" in diff and "row 1" in diff


@pytest.mark.slow
def test_steady_state_trains_saves_and_times_both_denormal_modes(tmp_path, capsys):
    import steady_state

    steady_state.main(["--algos", "td3", "--train-steps", "1050", "--updates", "1", "--rounds", "1",
                       "--keep", str(tmp_path)])
    out = capsys.readouterr().out
    assert "| td3 | ours ieee |" in out and "| td3 | ours ftz |" in out
    assert (tmp_path / "td3_cartpole_swingup_1050.pt.json").exists()  # a second call only times


def test_calibration_simulates_the_analysis_intervals_and_flags_misses():
    import calibration

    rows = calibration.calibrate(reps=400, seeds=(5,), effects=(0.0, 1.0))
    assert [(r["noise"], r["effect (SD)"]) for r in rows] == [("normal", 0.0), ("normal", 1.0),
                                                              ("lognormal", 0.0), ("lognormal", 1.0)]
    normal_null = rows[0]
    assert normal_null["diff coverage"] + normal_null["diff false positives"] == 1.0
    assert 0.9 < normal_null["diff coverage"] <= 1 and rows[1]["P(improvement)"] > 0.75
    bad = dict(normal_null, **{"P coverage": 0.90, "diff false positives": 0.08})
    assert len(calibration.failures([bad])) == 2
    assert "| normal | 5 | 0 |" in calibration.markdown(rows, 400, 3)
