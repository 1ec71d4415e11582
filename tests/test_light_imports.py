"""The light entry points import neither torch nor dm_control, each checked in a fresh process
through ``python -X importtime`` (one stderr line per module the process imports)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from ablate_rl.build import build
from ablate_rl.config import contract as C
from ablate_rl.launch.study import compose_run
from ablate_rl.run import record
from synthetic import make_demo

HEAVY = ("torch", "dm_control")


def imported(args: list[str], cwd: Path) -> set[str]:
    """The modules ``python -X importtime <args>`` imports (it must exit 0)."""
    env = {**os.environ, "MUJOCO_GL": "disable", "PYTHONDONTWRITEBYTECODE": "1"}
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("import time:") and ln.count("|") == 2]
    assert lines, "no -X importtime lines"
    return {ln.rsplit("|", 1)[1].strip() for ln in lines}


def heavy(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if m in HEAVY)


def test_the_reader_sees_what_importtime_reports(tmp_path):
    assert heavy(imported(["-c", "import torch"], tmp_path)) == ["torch"]
    assert heavy(imported(["-c", "import json"], tmp_path)) == []


def finished_study(root: Path) -> Path:
    """The demo study's synthetic runs, each with what a real finished run records: its config
    hash in status.json and a model.pt (``torch.save``, as the loop writes it) recording the same."""
    study = make_demo(root)
    for status_path in sorted(study.glob(f"*/{C.STATUS}")):
        status = json.loads(status_path.read_text())
        if status.get("state") != C.COMPLETED:
            continue
        digest = hashlib.sha256(status_path.parent.name.encode()).hexdigest()[:16]
        status["config_hash"] = digest
        status_path.write_text(json.dumps(status))
        agent = {"policy.weight": torch.zeros(2, 3), "obs_rms.count": torch.tensor(4.0)}
        torch.save({"agent": agent, "config_hash": digest}, status_path.parent / C.MODEL)
    return study


def test_status_of_finished_runs_imports_neither(tmp_path):
    study = finished_study(tmp_path / "runs")
    assert len(list(study.glob(f"*/{C.MODEL}"))) >= 2
    assert heavy(imported(["-m", "ablate_rl.run.status", str(study)], tmp_path)) == []
    out = subprocess.run(
        [sys.executable, "-m", "ablate_rl.run.status", "--json", str(study)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    runs = json.loads(out.stdout)["runs"]
    assert sum(r["state"] == C.COMPLETED for r in runs) == len(list(study.glob(f"*/{C.MODEL}")))  # all read


@pytest.mark.parametrize("algo", ["ppo", "trpo", "td3", "sac", "cgp"])
def test_model_pt_hash_without_torch_is_torch_loads(tmp_path, algo):
    run = compose_run([f"algo={algo}", "normalization=obs" if algo in ("ppo", "td3") else "normalization=none"])
    path = tmp_path / C.MODEL
    torch.save({"agent": build(run).agent.state_dict(), "config_hash": C.config_hash(run)}, path)
    light = record._saved_without_torch(path)
    full = torch.load(path, weights_only=True, map_location="cpu")
    assert isinstance(light, dict) and light["config_hash"] == full["config_hash"] == C.config_hash(run)
    assert list(light["agent"]) == list(full["agent"])


def test_a_model_pt_the_light_reader_cannot_read_goes_to_torch(tmp_path):
    path = tmp_path / C.MODEL
    torch.save({"agent": {"w": torch.zeros(3)}, "config_hash": "0123456789abcdef"}, path)
    path.write_bytes(path.read_bytes()[:-40])  # truncated: no central directory
    assert record._saved_without_torch(path) is None
    with pytest.raises(ValueError, match="model.pt is unreadable"):
        record._load_model_hash(path)
    path.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="model.pt is unreadable"):
        record._load_model_hash(path)


def test_cfg_job_imports_neither(tmp_path):
    assert heavy(imported(["-m", "ablate_rl", "--cfg", "job"], tmp_path)) == []


def test_dry_run_of_a_sweep_imports_neither(tmp_path):
    args = ["-m", "ablate_rl", "sweep=demo", "-m", f"run_root={tmp_path / 'runs'}", "--dry-run"]
    assert heavy(imported(args, tmp_path)) == []
