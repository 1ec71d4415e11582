"""The install is part of a run's identity: a known-broken simulator pair stops the CLI in one
line, status.json records the library versions, a resume under other versions is refused, and
every failure (env load included) is recorded, counted and makes the launch fail."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ablate_rl.config import versions
from helpers import TINY, cli, run_dirs

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "dmc, mujoco, broken",
    [
        ("1.0.52", "4.1.0", True),
        ("1.0.40", "4.1.2", True),
        ("1.0.52", "4.0.1", False),
        ("1.0.53", "4.1.0", False),
        ("1.0.52", "5.0", True),
    ],
)
def test_the_known_broken_simulator_pair_is_refused_with_both_versions(dmc, mujoco, broken):
    if broken:
        with pytest.raises(versions.BrokenInstall) as e:
            versions.check_simulator(dmc, mujoco)
        line = str(e.value)
        assert f"dm-control {dmc}" in line and f"mujoco {mujoco}" in line and "make install" in line
        assert "\n" not in line
    else:
        versions.check_simulator(dmc, mujoco)


def test_release_tuples_ignore_local_and_pre_release_tails():
    assert versions._release("2.13.0+cpu") == (2, 13, 0)
    assert versions._release("4.1.0rc1") == (4, 1, 0)
    assert versions._release("1.0.52") < versions._release("1.0.53") < versions._release("1.1")


def test_the_install_matches_the_lock():
    """The lock this venv was made from (make test-latest names its own)."""
    lock = Path(os.environ.get("ABLATE_RL_LOCK", ROOT / "requirements.lock")).read_text()
    assert "torch==2.13.0+cpu" in lock and "dm-control==" in lock and "mujoco==" in lock
    assert versions.lock_mismatches(lock) == [], "reinstall: make install"
    assert versions.lock_mismatches("numpy==0.0.1\n") == [f"numpy: lock 0.0.1, installed {versions.installed('numpy')}"]


def _fake_dist(folder: Path, name: str, version: str) -> Path:
    """A dist-info that shadows the installed one for importlib.metadata (first on sys.path wins)."""
    info = folder / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    return folder


def test_the_cli_refuses_a_broken_pair_before_any_folder_is_made(tmp_path):
    fake = _fake_dist(tmp_path / "site", "dm-control", "1.0.52")
    _fake_dist(fake, "mujoco", "4.1.0")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(fake), os.environ.get("PYTHONPATH", "")])}
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "ablate_rl", *TINY], cwd=work, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0, proc.stderr
    assert "dm-control 1.0.52" in proc.stderr and "mujoco 4.1.0" in proc.stderr
    assert list(work.iterdir()) == []


def test_a_plugins_package_is_recorded_with_the_libraries(tmp_path, monkeypatch):
    """A package adding techniques, algorithms or studies is part of the identity of the runs it can
    change: its version is recorded, and a change of it is a difference like a library's."""
    site = _fake_dist(tmp_path / "site", "my-plugin", "0.3.1")
    (site / "my_plugin-0.3.1.dist-info" / "entry_points.txt").write_text(
        "[ablate_rl.techniques]\nmine = my_plugin.mine\n[ablate_rl.studies]\nmy_studies = my_plugin.conf\n"
    )
    _fake_dist(site, "not-a-plugin", "9.9")
    monkeypatch.syspath_prepend(str(site))
    recorded = versions.library_versions()
    assert recorded == {**recorded, "plugin:my-plugin": "0.3.1"}  # once, though it has two entry points
    assert [k for k in recorded if k.startswith("plugin:")] == ["plugin:my-plugin"]
    assert versions.differences(recorded, {**recorded, "plugin:my-plugin": "0.4.0"}) == [
        "plugin:my-plugin 0.3.1 -> 0.4.0"
    ]


@pytest.mark.slow
def test_status_records_versions_and_a_resume_under_others_is_refused(tmp_path):
    cli(TINY, tmp_path)
    (run,) = run_dirs(tmp_path)
    status = json.loads((run / "status.json").read_text())
    assert status["versions"] == versions.library_versions()
    assert set(status["versions"]) == {"python", "torch", "numpy", "mujoco", "dm_control"}
    # make it look like a run interrupted under another mujoco, with a checkpoint to resume from
    status.update(state="interrupted", versions={**status["versions"], "mujoco": "3.0.0"})
    (run / "status.json").write_text(json.dumps(status))
    (run / "checkpoint.pt").write_bytes(b"x")
    before = (run / "status.json").read_text()
    proc = cli(TINY, tmp_path, check=False)
    err = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert proc.returncode == 3 and len(err) == 1, proc.stderr
    assert "mujoco 3.0.0 -> " in err[0] and "remove the folder" in err[0]
    assert (run / "status.json").read_text() == before  # the record is left as it was
    # with nothing to resume, the run simply trains anew under this install
    (run / "checkpoint.pt").unlink()
    cli(TINY, tmp_path)
    assert json.loads((run / "status.json").read_text())["versions"] == versions.library_versions()


SITECUSTOMIZE = """
import dm_control.suite as suite
def load(*args, **kwargs):
    raise AttributeError("'MjModel' object has no attribute 'flex_solmix'\\n(second line)")
suite.load = load
"""


def test_an_env_load_failure_is_recorded_counted_and_fails_the_launch(tmp_path):
    """The fresh-install failure: every env load raises. Nothing may look like success."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITECUSTOMIZE)
    env = {
        **os.environ,
        "MUJOCO_GL": "disable",
        "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]),
    }
    tiny = [a for a in TINY if not a.startswith("seed")]
    proc = subprocess.run(
        [sys.executable, "-m", "ablate_rl", "-m", *tiny, "seed=0,1", "study=broken"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "2 of 2 runs of study broken are not finished: 2 failed" in proc.stderr
    assert "0/2 finished; 2 failed" in proc.stdout
    runs = run_dirs(tmp_path)
    assert len(runs) == 2
    for run in runs:
        status = json.loads((run / "status.json").read_text())
        assert status["state"] == "failed"
        assert status["error"] == "AttributeError: 'MjModel' object has no attribute 'flex_solmix'"
    report = subprocess.run(
        [
            sys.executable,
            "-m",
            "ablate_rl.analysis",
            "report",
            "runs",
            "--study",
            "broken",
            "--out",
            "figs",
            "--quiet",
            "--no-cache",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert report.returncode == 1, report.stdout + report.stderr
    assert "error: study broken has no usable run (2 failed)" in report.stderr
