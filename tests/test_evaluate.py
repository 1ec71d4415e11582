"""``python -m ablate_rl.tools.evaluate`` on real tiny runs: it reloads exactly the trained policy."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from ablate_rl.build import EVAL_STREAM
from ablate_rl.run import checkpoint
from ablate_rl.tools import evaluate
from helpers import TINY, cli, run_dirs

OFF_POLICY = {
    "td3": ["algo.batch_size=16", "algo.learning_starts=200", "algo.warmup_steps=100"],
    "sac": ["algo.batch_size=16", "algo.learning_starts=200", "algo.warmup_steps=100"],
    "cgp": ["algo.batch_size=16", "algo.learning_starts=200", "algo.cem_samples=16", "algo.cem_elites=4"],
}


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("ppo")
    cli(TINY, root)
    (run,) = run_dirs(root)
    return run


def replay_last_eval(policy: evaluate.Policy, run_dir) -> tuple[np.ndarray, pd.Series]:
    """The run's last evaluation, replayed from its own eval seeds with the reloaded policy."""
    rows = pd.read_csv(run_dir / "eval.csv")
    returns = evaluate.episode_returns(
        policy, policy.run.eval.episodes, policy.run.seed, stream=EVAL_STREAM, index=len(rows) - 1
    )
    return returns, rows.iloc[-1]


@pytest.mark.slow
def test_reloaded_ppo_policy_replays_the_runs_last_evaluation(ppo_run):
    policy = evaluate.load_policy(ppo_run)
    assert policy.source == "model.pt" and policy.step == 2048
    returns, last = replay_last_eval(policy, ppo_run)
    assert returns.mean() == pytest.approx(last["return_mean"], rel=1e-9)
    assert returns.min() == pytest.approx(last["return_min"], rel=1e-9)
    assert returns.max() == pytest.approx(last["return_max"], rel=1e-9)


@pytest.mark.slow
def test_cli_scores_fresh_episodes_and_writes_json_and_csv(ppo_run, tmp_path, capsys):
    out = tmp_path / "out"
    assert evaluate.main([str(ppo_run), "--episodes", "6", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "6 deterministic episodes on fresh seeds" in printed and "bootstrap CI" in printed
    summary = json.loads((out / "evaluate.json").read_text())
    x = pd.read_csv(out / "evaluate.csv")["return"].to_numpy()
    assert len(x) == 6 and summary["episodes"] == 6 and summary["stream"] == evaluate.EVALUATE_STREAM
    assert summary["mean"] == pytest.approx(x.mean())
    assert summary["std"] == pytest.approx(np.std(x, ddof=1))
    assert summary["iqm"] == pytest.approx(np.sort(x)[1:5].mean())  # 6 values: IQM drops one each side
    assert summary["ci_low"] <= summary["mean"] <= summary["ci_high"]
    # fresh seeds: none of these episodes is one of the run's evaluation episodes
    policy = evaluate.load_policy(ppo_run)
    seen = np.concatenate([evaluate.episode_returns(policy, 2, 0, EVAL_STREAM, k) for k in range(3)])
    assert not np.isin(np.round(x, 6), np.round(seen, 6)).any()
    # the same seed gives the same episodes; another seed, other ones
    assert np.array_equal(evaluate.episode_returns(policy, 6, 0), x)
    assert not np.array_equal(evaluate.episode_returns(policy, 6, 1), x)


def test_summary_matches_numpy_and_scipy():
    rng = np.random.default_rng(3)
    x = rng.normal(500, 40, 40)
    s = evaluate.summarize(x)
    assert s["mean"] == pytest.approx(x.mean()) and s["std"] == pytest.approx(x.std(ddof=1))
    assert s["iqm"] == pytest.approx(stats.trim_mean(x, 0.25))
    t_low, t_high = stats.t.interval(0.95, len(x) - 1, x.mean(), stats.sem(x))  # independent reference
    assert s["ci_low"] == pytest.approx(t_low, rel=0.01) and s["ci_high"] == pytest.approx(t_high, rel=0.01)


def copy_run(run_dir, tmp_path):
    dst = tmp_path / "run"
    shutil.copytree(run_dir, dst)
    return dst


def one_error_line(capsys) -> str:
    """The one error line (warnings, e.g. a checkpoint fallback said on the way, may precede it)."""
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    err = [ln for ln in lines if not ln.startswith("warning:")]
    assert len(err) == 1, lines
    return err[0]


def test_corrupt_model_gives_one_line(ppo_run, tmp_path, capsys):
    run = copy_run(ppo_run, tmp_path)
    data = (run / "model.pt").read_bytes()
    (run / "model.pt").write_bytes(data[: len(data) // 2])
    assert evaluate.main([str(run), "--episodes", "2"]) == 1
    line = one_error_line(capsys)
    assert line.startswith("error: ") and "model.pt is corrupt" in line


def test_missing_policy_and_missing_folder_give_one_line(ppo_run, tmp_path, capsys):
    run = copy_run(ppo_run, tmp_path)
    (run / "model.pt").unlink()
    assert evaluate.main([str(run)]) == 1
    assert "no intact policy to evaluate: no model.pt and no checkpoint.pt" in one_error_line(capsys)
    assert evaluate.main([str(tmp_path / "nowhere")]) == 1
    assert "is not a folder" in one_error_line(capsys)


def test_unfinished_run_uses_newest_intact_checkpoint(ppo_run, tmp_path, capsys):
    """A run without model.pt (running, interrupted) is scored from checkpoint.pt, or from
    checkpoint.prev.pt when the latest is corrupt; with both corrupt it is one line."""
    run = copy_run(ppo_run, tmp_path)
    policy = evaluate.load_policy(run)
    (run / "model.pt").unlink()

    def state(step):
        return {
            "config_hash": json.loads((run / "status.json").read_text())["config_hash"],
            "agent": policy.agent.checkpoint_state(),
            "loop": {"step": step},
        }

    checkpoint.save(run, state(1024), 1024)
    checkpoint.save(run, state(2048), 2048)
    loaded = evaluate.load_policy(run)
    assert (loaded.source, loaded.step) == ("checkpoint.pt", 2048)
    expected, _ = replay_last_eval(policy, run)
    assert np.array_equal(replay_last_eval(loaded, run)[0], expected)
    with open(run / "checkpoint.pt", "r+b") as f:
        f.seek(100)
        f.write(b"\0" * 64)
    assert evaluate.main([str(run), "--episodes", "2", "--out", str(tmp_path / "o")]) == 0
    assert "resuming from checkpoint.prev.pt" in capsys.readouterr().err
    (run / "checkpoint.prev.pt").write_bytes(b"garbage")
    assert evaluate.main([str(run), "--episodes", "2"]) == 1
    assert "checkpoint.pt, checkpoint.prev.pt fail their size/sha256 record" in one_error_line(capsys)


def test_bad_video_name_and_bad_flags(ppo_run, tmp_path, capsys):
    assert evaluate.main([str(ppo_run), "--video", str(tmp_path / "v.avi")]) == 1
    assert "must end in .mp4 or .gif" in one_error_line(capsys)
    for episodes in ("0", "1001"):  # capped like eval.episodes
        with pytest.raises(SystemExit):
            evaluate.main([str(ppo_run), "--episodes", episodes])
        assert "--episodes" in capsys.readouterr().err


@pytest.mark.parametrize("algo", sorted(OFF_POLICY))
@pytest.mark.slow
def test_off_policy_runs_evaluate(algo, tmp_path):
    cli(
        [
            f"algo={algo}",
            "env=cartpole_swingup",
            "steps=300",
            "eval.every=300",
            "eval.episodes=2",
            "algo.hidden=[32,32]",
            "progress=false",
            *OFF_POLICY[algo],
        ],
        tmp_path,
    )
    (run,) = run_dirs(tmp_path)
    policy = evaluate.load_policy(run)
    returns, last = replay_last_eval(policy, run)
    assert returns.mean() == pytest.approx(last["return_mean"], rel=1e-9)
    assert evaluate.main([str(run), "--episodes", "2"]) == 0
    assert json.loads((run / "evaluate.json").read_text())["algo"] == algo


def evaluate_cli(args, env_gl: str | None):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if env_gl:
        env["MUJOCO_GL"] = env_gl
    return subprocess.run(
        [sys.executable, "-m", "ablate_rl.tools.evaluate", *args], env=env, capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_video_gif_shows_the_episode(ppo_run, tmp_path):
    """EGL is selected for rendering only (the package default is MUJOCO_GL=disable)."""
    from PIL import Image, ImageSequence

    gif = tmp_path / "episode.gif"
    out = evaluate_cli(
        [str(ppo_run), "--episodes", "2", "--video", str(gif), "--frame-every", "250", "--out", str(tmp_path)],
        env_gl=None,
    )
    if "rendering is unavailable" in out.stderr:
        pytest.skip(out.stderr.strip())
    assert out.returncode == 0, out.stderr
    assert "every 250th of 1000 control steps rendered -> 5 frames at 1 fps" in out.stdout
    frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(gif))]
    assert len(frames) == 5 and frames[0].shape == (240, 320, 3)
    assert frames[0].std() > 10  # a scene, not a blank frame
    assert not np.array_equal(frames[0], frames[-1])  # the cart moved
    video = json.loads((tmp_path / "evaluate.json").read_text())["video"]
    first = pd.read_csv(tmp_path / "evaluate.csv")["return"][0]
    assert video["frames"] == 5 and video["return"] == pytest.approx(first, rel=1e-5)  # the filmed episode is episode 0


@pytest.mark.slow  # over 15 s; the default suite stays under 10 min (CONTRIBUTING.md)
def test_rendering_unavailable_is_one_line(ppo_run, tmp_path):
    out = evaluate_cli([str(ppo_run), "--episodes", "2", "--video", str(tmp_path / "v.gif")], env_gl="osmesa")
    if out.returncode == 0:
        pytest.skip("OSMesa is installed here: rendering works")
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert out.returncode == 1 and len(lines) == 1 and "rendering is unavailable (MUJOCO_GL=osmesa)" in lines[0]
