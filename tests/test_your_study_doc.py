"""docs/your_study.md works as written: its files are written and its commands run, in order, in an
empty folder, with the installed package.

The doc marks what is run: ``<!-- file: PATH -->`` before a block writes it to PATH;
``<!-- test -->`` before a ```bash block runs it (the smoke pipeline: slow); ``<!-- test fast -->``
runs it in the default suite too (plans, nothing trained). Unmarked launches (the real budget) are
planned with ``--dry-run``, so they are valid commands as well."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "your_study.md"
BLOCK = re.compile(r"(?:<!-- (?P<mark>[^>]*?) -->\n)?```(?P<lang>\w*)\n(?P<body>.*?)```", re.S)
STUDY = "ppo_obs_norm"


@dataclass
class Block:
    mark: str  # "", "test", "test fast" or "file: PATH"
    lang: str
    body: str


def blocks() -> list[Block]:
    return [Block((m["mark"] or "").strip(), m["lang"], m["body"]) for m in BLOCK.finditer(DOC.read_text())]


def shell(body: str, cwd: Path, timeout: int = 900) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env.update(MUJOCO_GL="disable", PATH=f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}")
    proc = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", body], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert proc.returncode == 0, f"{body}: exit {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


def write_files(work: Path) -> list[str]:
    written = []
    for b in blocks():
        if b.mark.startswith("file:"):
            path = work / b.mark.removeprefix("file:").strip()
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(b.body)
            written.append(path.relative_to(work).as_posix())
    return written


def run_marked(work: Path, marks: tuple[str, ...]) -> list[str]:
    outputs = []
    for b in blocks():
        if b.mark in marks:
            assert b.lang == "bash", f"a block marked {b.mark!r} is ```{b.lang}: only bash blocks run"
            outputs.append(shell(b.body, work))
    return outputs


def unmarked_launches() -> list[str]:
    """The doc's unmarked ``python -m ablate_rl`` launches (the real budget), one a line."""
    lines = [ln.strip() for b in blocks() if b.lang == "bash" and not b.mark for ln in b.body.splitlines()]
    return [ln for ln in lines if ln.startswith("python -m ablate_rl ")]


def test_the_doc_marks_its_files_and_commands():
    marks = {b.mark for b in blocks() if b.mark}
    assert marks <= {"test", "test fast"} | {m for m in marks if m.startswith("file: ")}, marks
    assert {"test", "test fast"} <= marks
    assert len(unmarked_launches()) >= 2


def test_the_docs_study_plans_as_written(tmp_path):
    """Fast: the files and the marked plans."""
    assert write_files(tmp_path) == [
        f"user_conf/sweep/{STUDY}.yaml",
        "my_claims.yaml",
        f"user_conf/budget_study/reduced_{STUDY}.yaml",
    ]
    plans = run_marked(tmp_path, ("test fast",))
    assert f"study {STUDY}: 20 runs" in plans[0]  # 2 normalisations x 2 tasks x 5 seeds
    assert f"study {STUDY}: 4 runs" in plans[1]  # narrowed: one task, two seeds
    assert f"study {STUDY}: 12 runs" in plans[2]  # budget=reduced: the doc's 3 seeds
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_claims.yaml", "user_conf"]  # nothing was started


@pytest.mark.slow
def test_the_docs_smoke_pipeline_ends_in_the_effects_and_claims_tables(tmp_path):
    """The unmarked launches planned (--dry-run), then every marked block in order: plans, the smoke
    study (4 runs), its status, the report with the claims."""
    write_files(tmp_path)
    for line in unmarked_launches():  # the real budget's launches: valid as written
        assert "dry run: nothing was started" in shell(f"{line} --dry-run", tmp_path), line
    outputs = run_marked(tmp_path, ("test", "test fast"))
    assert any("4/4 finished (4 completed)" in out for out in outputs), outputs
    figures = tmp_path / "figures_smoke"
    effects = pd.read_csv(figures / f"{STUDY}_effects.csv")
    assert set(effects["arm"]) == {"obs"} and set(effects["env"]) == {"cartpole_balance"}
    claims = pd.read_csv(figures / "claims.csv")
    assert list(claims["id"]) == [f"{STUDY}.obs_not_worse.final"]
    report = (figures / "report.md").read_text()
    assert f"{STUDY}_effects" in report and (figures / "claims.md").is_file()
