"""``python -m ablate_rl.tools.evaluate RUN_DIR``: score a saved policy on fresh episodes, optionally film one.

The policy is the run's ``model.pt`` (a completed run) or its newest intact checkpoint
(a running or interrupted one), loaded with ``torch.load(weights_only=True)`` into an
agent built from the run's own ``.hydra/config.yaml``, on the run's ``device`` where this
machine has it and on the cpu where not (``build.local_device``). Episodes are deterministic
(``explore=False``, as in the run's evaluations) and start from seeds of their own
stream, ``EVALUATE_STREAM``: ``episode_seed(seed, stream, env index, episode)`` is
independent across its coordinates, so none of them is a training or an evaluation
episode of the run (those use ``build.TRAIN_STREAM`` and ``build.EVAL_STREAM``).

Writes ``evaluate.json`` (summary) and ``evaluate.csv`` (one return per episode) into
the run folder or ``--out``. ``--video`` films the first scored episode (MP4 through
imageio-ffmpeg, GIF through Pillow), rendering every k-th control step with
``MUJOCO_GL=egl``: training never renders (the package sets ``MUJOCO_GL=disable``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ablate_rl.cli import prog_name
from ablate_rl.launch.study import load_or_exit
from ablate_rl.run.config import EPISODES_MAX  # the episodes run at once, one simulator each, as in training

if TYPE_CHECKING:
    from ablate_rl.algos.base import Agent
    from ablate_rl.run.config import RunConfig

EVALUATE_STREAM = 2  # next to build.TRAIN_STREAM = 0 and build.EVAL_STREAM = 1
CONFIDENCE = 0.95


class EvaluateError(RuntimeError):
    """A run that cannot be evaluated; the message is the one line the user sees."""


@dataclass
class Policy:
    run: RunConfig
    agent: Agent
    source: str  # the file the weights came from
    step: int | None  # env steps trained (None where the file does not say)


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0]}" if text else type(e).__name__


def load_config(run_dir: Path):
    from omegaconf import DictConfig, OmegaConf

    from ablate_rl.logger import is_regular
    from ablate_rl.run.config import ConfigError, validate

    path = run_dir / ".hydra" / "config.yaml"
    if not os.path.lexists(path):
        raise EvaluateError(f"{run_dir} is not a run folder: {path} is missing")
    if not is_regular(path):  # a FIFO would block, a device never end
        raise EvaluateError(f"{path} is not a regular file")
    try:
        cfg = OmegaConf.load(path)
    except Exception as e:  # not UTF-8, not YAML, an OmegaConf grammar error
        raise EvaluateError(f"{path} is not a readable config: {_first_line(e)}") from None
    if not isinstance(cfg, DictConfig):
        raise EvaluateError(f"{path} is not a config: it holds a {type(cfg).__name__}, not a mapping")
    try:
        return validate(cfg)
    except ConfigError as e:
        raise EvaluateError(f"{path}: {_first_line(e)}") from None
    except Exception as e:  # wrong types where validation expects sections (algo: 3)
        raise EvaluateError(f"{path} is not a valid run config: {_first_line(e)}") from None


def _weights(run_dir: Path) -> tuple[dict, str, int | None]:
    """The agent's state dict, the file it came from and its step."""
    import torch

    from ablate_rl.logger import is_regular, read_json
    from ablate_rl.run import checkpoint

    model = run_dir / "model.pt"
    if os.path.lexists(model):
        if not is_regular(model):
            raise EvaluateError(f"{model} is not a regular file")
        try:
            state = torch.load(model, weights_only=True, map_location="cpu")  # a GPU run's too
        except Exception as e:  # truncated zip, wrong format, not a tensor file
            raise EvaluateError(f"{model} is corrupt or unreadable ({_first_line(e)})") from None
        if not isinstance(state, dict) or not isinstance(state.get("agent"), dict):
            raise EvaluateError(
                f"{model} holds no agent: a {type(state).__name__}, not {{agent: state dict, config_hash: ...}}"
            )
        step = (read_json(run_dir / "status.json") or {}).get("step")
        return state, model.name, step if isinstance(step, int) else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            state = checkpoint.load(run_dir)
        except Exception as e:  # the checksum matched but the file does not load
            raise EvaluateError(f"the checkpoint in {run_dir} is unreadable ({_first_line(e)})") from None
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    if state is None:
        present = [f"{n}.pt" for n in (checkpoint.LATEST, checkpoint.PREVIOUS) if (run_dir / f"{n}.pt").exists()]
        why = f"{', '.join(present)} fail their size/sha256 record" if present else "no model.pt and no checkpoint.pt"
        raise EvaluateError(f"{run_dir} has no intact policy to evaluate: {why}")
    source = (read_json(run_dir / "checkpoint.json") or {}).get("file", "checkpoint")
    return {"agent": state["agent"]["modules"], "config_hash": state["config_hash"]}, source, state["loop"]["step"]


def load_policy(run_dir: Path) -> Policy:
    """The run's config and its agent with the newest intact weights; raises ``EvaluateError``."""
    from ablate_rl.build import build, local_device
    from ablate_rl.config.contract import config_hash
    from ablate_rl.run.config import ConfigError

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise EvaluateError(f"{run_dir} is not a folder")
    run = load_config(run_dir)
    state, source, step = _weights(run_dir)
    if state.get("config_hash") != config_hash(run):
        raise EvaluateError(
            f"{run_dir / source} belongs to another configuration than "
            f"{run_dir / '.hydra/config.yaml'} (config_hash {state.get('config_hash')} "
            f"!= {config_hash(run)})"
        )
    try:  # a bfloat16 run on a CPU without native bfloat16 is refused in one line (ablate_rl.algos.precision)
        one = dataclasses.replace(run, eval=dataclasses.replace(run.eval, episodes=1))
        agent = build(one, local_device(run.device)).agent  # a GPU run's policy on the cpu of a machine without one
    except ConfigError as e:
        raise EvaluateError(f"{run_dir}: {_first_line(e)}") from None
    try:
        agent.load_state_dict(state["agent"])
    except Exception as e:  # missing or unexpected keys, wrong shapes, values that are no tensors
        raise EvaluateError(f"{run_dir / source} does not fit algo={run.algo.name}: {_first_line(e)}") from None
    agent.eval()
    return Policy(run, agent, source, step)


def episode_returns(
    policy: Policy, episodes: int, seed: int, stream: int = EVALUATE_STREAM, index: int = 0
) -> np.ndarray:
    """Returns of ``episodes`` deterministic episodes, env ``i`` starting from
    ``episode_seed(seed, stream, i, index)`` (``stream=EVAL_STREAM, index=k`` replays the
    run's k-th evaluation)."""
    from ablate_rl.envs import make_vec_env
    from ablate_rl.loop import evaluate

    envs = make_vec_env(policy.run.env, episodes, seed, stream)
    return evaluate(policy.agent, envs, index)


def summarize(returns: np.ndarray) -> dict:
    """Mean, sample std (ddof=1), IQM and a bootstrap CI of the mean (BCa, percentile if degenerate);
    the std and the CI are NaN for one episode."""
    from ablate_rl.analysis.aggregate import iqm
    from ablate_rl.analysis.stats import mean_ci

    x = np.asarray(returns, dtype=float)
    low, high = mean_ci(x, confidence=CONFIDENCE) if len(x) > 1 else (math.nan, math.nan)
    return {
        "episodes": len(x),
        "mean": float(x.mean()),
        "std": float(x.std(ddof=1)) if len(x) > 1 else float("nan"),
        "iqm": float(iqm(x)),
        "ci_low": float(low),
        "ci_high": float(high),
        "confidence": CONFIDENCE,
        "min": float(x.min()),
        "max": float(x.max()),
    }


# -- video ----------------------------------------------------------------------
def use_renderer() -> None:
    """Select EGL unless the user chose a renderer; must run before dm_control is imported."""
    if "dm_control" in sys.modules or "mujoco" in sys.modules:
        return
    if os.environ.get("MUJOCO_GL", "disable") in ("disable", "disabled", "off", "false", "0", ""):
        os.environ["MUJOCO_GL"] = "egl"


def _render(env, width: int, height: int) -> np.ndarray:
    try:
        return env._env.physics.render(height=height, width=width, camera_id=0)
    except Exception as e:
        sys.unraisablehook = lambda _: None  # the half-made GL context's __del__ fails too: one line is enough
        raise EvaluateError(
            f"rendering is unavailable (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): "
            f"{_first_line(e)}; install EGL (libegl1) or try MUJOCO_GL=osmesa"
        ) from None


def record(policy: Policy, path: Path, seed: int, every: int, width: int = 320, height: int = 240) -> dict:
    """Film episode 0 of ``episode_returns(policy, ., seed)`` (env 0), one frame per ``every`` steps."""
    from ablate_rl.envs import DMCEnv, make_env

    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise EvaluateError(f"--video {path}: the file name must end in .mp4 or .gif")
    env = make_env(policy.run.env, seed, EVALUATE_STREAM, 0)
    if not isinstance(env, DMCEnv):
        raise EvaluateError(f"--video: filming is for dm_control tasks only, not env={policy.run.env}")
    obs = env.reset()
    frames, total, t = [_render(env, width, height)], 0.0, 0
    done = False
    while not done:
        action = policy.agent.act(obs[None], explore=False)[0]
        obs, reward, terminated, truncated = env.step(action)
        total += reward
        t += 1
        done = terminated or truncated
        if t % every == 0 or done:
            frames.append(_render(env, width, height))
    fps = max(1, round(1.0 / (env._env.control_timestep() * every)))
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    else:
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise EvaluateError(
                "--video *.mp4 needs imageio and imageio-ffmpeg: pip install 'ablate_rl[video]' (or write a .gif)"
            ) from None
        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
            for f in frames:
                writer.append_data(f)  # type: ignore[attr-defined]  # imageio types v2's get_writer as its base class
    return {
        "video": str(path),
        "frames": len(frames),
        "every": every,
        "fps": fps,
        "steps": t,
        "return": total,
        "size": f"{width}x{height}",
    }


# -- command line ---------------------------------------------------------------
RESULTS = ("evaluate.json", "evaluate.csv")


def check_out(out: Path) -> None:
    """Before any episode is scored: ``out`` is (or can be made) a folder this process may write."""
    if os.path.lexists(out) and not out.is_dir():
        raise EvaluateError(f"--out {out} is not a folder")
    for name in RESULTS:
        if os.path.lexists(out / name) and not (out / name).is_file():
            raise EvaluateError(f"{out / name} is in the way: not a regular file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise EvaluateError(f"cannot create --out {out}: {e.strerror or _first_line(e)}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise EvaluateError(f"cannot write into {out} (permission denied)")


def write_results(out: Path, summary: dict, returns: np.ndarray) -> None:
    """Both files atomically (``logger.atomic_write_text``): a full disk leaves the earlier ones intact
    and no temporary file; raises ``EvaluateError``."""
    import json

    from ablate_rl.logger import atomic_write_text

    rows = "".join(f"{i},{r!r}\n" for i, r in enumerate(map(float, returns)))
    texts = {
        "evaluate.json": json.dumps(summary, indent=2, sort_keys=True, default=str) + "\n",
        "evaluate.csv": "episode,return\n" + rows,
    }
    try:
        for name in RESULTS:
            atomic_write_text(out / name, texts[name])
    except OSError as e:
        raise EvaluateError(
            f"cannot write {out}: {e.strerror or _first_line(e)} (earlier results are intact)"
        ) from None


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=prog_name("tools.evaluate"), description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path, help="a run folder (runs/<study>/<job>)")
    p.add_argument("--episodes", type=int, default=30, help="deterministic episodes to score (default 30)")
    p.add_argument("--seed", type=int, default=None, help="seed of the episodes (default: the run's seed)")
    p.add_argument("--video", type=Path, default=None, help="write one episode as .mp4 or .gif")
    p.add_argument("--frame-every", type=int, default=5, help="render every k-th control step (default 5)")
    p.add_argument("--out", type=Path, default=None, help="folder for evaluate.json/.csv (default: the run folder)")
    args = p.parse_args(argv)
    if not 1 <= args.episodes <= EPISODES_MAX:
        p.error(
            f"--episodes={args.episodes} is not allowed: a whole number in [1, {EPISODES_MAX}] (as eval.episodes: "
            f"one simulator per episode; a CI needs two)"
        )
    if args.frame_every < 1:
        p.error(f"--frame-every={args.frame_every} is not allowed: a whole number >= 1")
    if args.seed is not None and args.seed < 0:
        p.error(f"--seed={args.seed} is not allowed: a whole number >= 0")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    load_or_exit()  # the plugins' techniques and algorithms the run may use (ablate_rl.config.plugins)
    if args.video is not None:
        use_renderer()
    try:
        import torch

        torch.set_num_threads(1)
        out = args.out or args.run_dir
        policy = load_policy(args.run_dir)
        check_out(out)
        seed = policy.run.seed if args.seed is None else args.seed
        video = None
        if args.video is not None:
            video = record(policy, args.video, seed, args.frame_every)
        returns = episode_returns(policy, args.episodes, seed)
        summary = summary_of(args, policy, seed, returns, video)
        write_results(out, summary, returns)
    except EvaluateError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    report(args, summary, seed, out)
    return 0


def summary_of(args, policy: Policy, seed: int, returns: np.ndarray, video: dict | None) -> dict:
    return {
        **summarize(returns),
        "run_dir": str(args.run_dir),
        "source": policy.source,
        "trained_steps": policy.step,
        "algo": policy.run.algo.name,
        "env": policy.run.env,
        "device": str(policy.agent.device),
        "seed": seed,
        "stream": EVALUATE_STREAM,
        "video": video,
    }


def report(args, s: dict, seed: int, out: Path) -> None:
    ci = (
        f"{CONFIDENCE:.0%} bootstrap CI of the mean [{s['ci_low']:.2f}, {s['ci_high']:.2f}]"
        if s["episodes"] > 1
        else "no CI (one episode)"
    )
    print(
        f"{s['algo']}/{s['env']} {args.run_dir} ({s['source']}, step {s['trained_steps']}): "
        f"{s['episodes']} deterministic episodes on fresh seeds (seed {seed}, stream {EVALUATE_STREAM})"
    )
    print(
        f"  mean {s['mean']:.2f}  std {s['std']:.2f}  IQM {s['iqm']:.2f}  {ci}  min {s['min']:.2f}  max {s['max']:.2f}"
    )
    video = s["video"]
    if video:
        print(
            f"  video {video['video']}: episode 0 (return {video['return']:.2f}), every {video['every']}th "
            f"of {video['steps']} control steps rendered -> {video['frames']} frames at {video['fps']} fps"
        )
    print(f"  wrote {out / 'evaluate.json'} and evaluate.csv")


if __name__ == "__main__":
    sys.exit(main())
