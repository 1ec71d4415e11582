"""Progress lines of a run without a bar (ablate_rl.run.progress), and the final evaluation a run prints."""

from __future__ import annotations

import logging

import pandas as pd
import pytest

from ablate_rl.config import contract as C
from ablate_rl.config.contract import config_hash
from ablate_rl.launch.study import compose_run, plan
from ablate_rl.loop import Run
from ablate_rl.run.config import ConfigError
from ablate_rl.run.progress import LOGGER, ProgressLines, evaluation_text, final_evaluation
from helpers import TINY, cli, run_dirs

#: TINY with progress left at its default (null), so a run without a TTY writes progress lines
QUIET_FREE = [o for o in TINY if not o.startswith("progress=")]


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def lines_of(steps: int = 1000, fraction: float = 0.1, minutes: float = 1.0, step: int = 0):
    clock = Clock()
    return ProgressLines("s/r", steps, step, fraction, minutes, clock=clock), clock


def test_a_line_is_due_every_fraction_of_the_steps():
    p, _ = lines_of(steps=1000, fraction=0.1)
    assert not p.due(99)
    assert p.due(100)
    p.report(104)  # steps come in multiples of the env count: the next line is due at 200, not 204
    assert not p.due(199) and p.due(200)


def test_a_line_is_due_after_the_minutes_whatever_the_step():
    p, clock = lines_of(steps=10**6, fraction=0.5, minutes=2.0)
    clock.now += 119.0
    assert not p.due(10)
    clock.now += 1.0
    assert p.due(10)
    p.report(10)
    assert not p.due(11)  # the clock starts again at the line


def test_a_resumed_run_counts_its_intervals_from_the_step_it_resumed_at():
    p, _ = lines_of(steps=1000, fraction=0.1, step=450)
    assert not p.due(499) and p.due(500)


def test_the_line_says_step_rate_eta_and_the_last_evaluation(caplog):
    p, clock = lines_of(steps=1000, fraction=0.1)
    clock.now += 10.0
    with caplog.at_level(logging.INFO, logger=LOGGER.name):
        p.report(200)  # 200 steps in 10 s: 20 steps/s, 800 left: 40 s
        p.evaluated({"step": 200, "return_mean": 812.34, "return_std": 20.06, "episodes": 10})
        clock.now += 50.0
        p.report(300)  # 100 steps in 50 s since the last line: 2 steps/s, 700 left: 350 s
    first, second = [r.getMessage() for r in caplog.records]
    assert first == "s/r: step 200/1,000 (20%), 20 steps/s, ETA 0m 40s, last evaluation none yet"
    assert second == (
        "s/r: step 300/1,000 (30%), 2 steps/s, ETA 5m 50s, last evaluation 812.3 ± 20.1 (SD of 10 episodes) at step 200"
    )


@pytest.mark.parametrize(
    "row, text",
    [
        (
            {"step": "1000", "return_mean": "5.25", "return_std": "1.0", "episodes": "3"},
            "5.2 ± 1.0 (SD of 3 episodes) at step 1,000",
        ),
        ({"step": "1000", "return_mean": "5.25", "return_std": "nan", "episodes": "1"}, "5.2 at step 1,000"),
        ({"step": "x", "return_mean": "5.25"}, "5.2"),
        ({"step": "1000", "return_mean": "nan"}, None),
        ({"return_mean": "a,b"}, None),
        (None, None),
    ],
)
def test_evaluation_text_survives_malformed_rows(row, text):
    assert evaluation_text(row) == text


def test_final_evaluation_of_a_missing_or_torn_log(tmp_path):
    assert final_evaluation(tmp_path) is None
    (tmp_path / C.EVAL_LOG).write_text("step,return_mean,return_std,episodes\n0,1.5,0.5,2\n10,2.5,0.5")
    assert final_evaluation(tmp_path) == "1.5 ± 0.5 (SD of 2 episodes) at step 0"  # the torn row is not read


@pytest.mark.parametrize(
    "override, allowed",
    [
        ("log.progress_fraction=0", r"a number in \(0, 1\]"),
        ("log.progress_fraction=1.5", r"a number in \(0, 1\]"),
        ("log.progress_minutes=0", "a number > 0"),
        ("log.progress_minutes=nan", "a finite number > 0"),
    ],
)
def test_bad_intervals_fail_in_one_line_naming_the_key(override, allowed):
    key, value = override.split("=")
    with pytest.raises(ConfigError, match=rf"^{key}={value}\.?0? is not allowed: {allowed}$"):
        compose_run([*TINY, override])


def test_the_intervals_are_bookkeeping_not_identity(tmp_runs):
    base = compose_run(TINY)
    other = compose_run([*TINY, "log.progress_fraction=0.5", "log.progress_minutes=1"])
    assert config_hash(base) == config_hash(other)
    assert plan(TINY, False).jobs[0].dir == plan([*TINY, "log.progress_minutes=1"], False).jobs[0].dir


def train(tmp_path, name: str, lines: bool, caplog) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    caplog.clear()
    with caplog.at_level(logging.INFO, logger=LOGGER.name):
        Run(compose_run([*TINY, "log.progress_fraction=0.25"]), tmp_path / name, lines=lines).execute()
    logged = [r.getMessage() for r in caplog.records if r.name == LOGGER.name]
    frames = [pd.read_csv(tmp_path / name / log).drop(columns="wall_time") for log in (C.EVAL_LOG, C.TRAIN_LOG)]
    return frames[0], frames[1], logged


def test_lines_come_at_each_quarter_and_change_nothing_the_run_computes(tmp_path, caplog):
    eval_on, train_on, logged = train(tmp_path, "on", True, caplog)
    eval_off, train_off, silent = train(tmp_path, "off", False, caplog)
    pd.testing.assert_frame_equal(eval_on, eval_off)
    pd.testing.assert_frame_equal(train_on, train_off)
    assert silent == []
    assert [line.split(" step ")[1].split("/")[0] for line in logged] == ["512", "1,024", "1,536", "2,048"]
    assert logged[-1].endswith(f"last evaluation {final_evaluation(tmp_path / 'on')}")
    assert final_evaluation(tmp_path / "on").endswith("at step 2,048")


def test_a_run_without_a_tty_logs_progress_to_run_log_and_stderr_and_prints_its_final_evaluation(tmp_path):
    proc = cli([*QUIET_FREE, "log.progress_fraction=0.5"], tmp_path)  # captured: stderr is a pipe
    (run,) = run_dirs(tmp_path / "runs")
    in_log = [ln for ln in (run / "run.log").read_text().splitlines() if "[ablate_rl.progress]" in ln]
    in_stderr = [ln for ln in proc.stderr.splitlines() if "[ablate_rl.progress]" in ln]
    assert len(in_log) == 2 and in_log == in_stderr  # at 50% and at the end
    assert "step 1,024/2,048 (50%)" in in_log[0] and "step 2,048/2,048 (100%)" in in_log[1]
    last = pd.read_csv(run / C.EVAL_LOG).iloc[-1]
    final = f"{last.return_mean:.1f} ± {last.return_std:.1f} (SD of {int(last.episodes)} episodes) at step 2,048"
    assert proc.stdout.splitlines()[-1] == f"[completed] {run.resolve()}: final evaluation {final}"
    again = cli([*QUIET_FREE, "log.progress_fraction=0.5"], tmp_path)  # complete already: the same evaluation
    skipped = f"[skipped] {run.relative_to(tmp_path)} is completed already: final evaluation {final}"
    assert again.stdout.splitlines()[-1] == skipped


@pytest.mark.slow
def test_progress_false_writes_no_lines(tmp_path):
    proc = cli(TINY, tmp_path)
    (run,) = run_dirs(tmp_path / "runs")
    assert "[ablate_rl.progress]" not in (run / "run.log").read_text() + proc.stderr
    assert ": final evaluation " in proc.stdout
