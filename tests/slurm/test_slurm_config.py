"""The ``hydra/launcher=slurm`` preset and the time-limit resolver (no cluster needed)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import ablate_rl.launch.slurm as slurm
from ablate_rl.algos import registry as algos
from ablate_rl.launch.study import CONF_DIR, load_stored, plan


def launcher(overrides: list[str]) -> dict:
    load_stored()  # the algorithms' configs, as the command line stores them before composing
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=["hydra/launcher=slurm", *overrides], return_hydra_config=True)
    return OmegaConf.to_container(cfg.hydra.launcher, resolve=True)


def test_the_preset_asks_for_one_core_memory_and_a_limit_from_the_budget():
    p = launcher(["steps=100000", "algo=ppo"])
    assert p["_target_"].endswith("submitit_launcher.SlurmLauncher")
    assert (p["nodes"], p["tasks_per_node"], p["cpus_per_task"], p["mem_gb"]) == (1, 1, 1, 4)
    assert p["timeout_min"] == slurm.slurm_minutes(100000, "ppo", 10000, 10) == 10
    assert p["signal_delay_s"] == 120 and p["max_num_timeout"] >= 1
    assert p["array_parallelism"] == 64 and p["partition"] is None
    assert p["submitit_folder"] == "runs/adhoc/.submitit/%j"  # under the study folder
    assert p["name"] == "ablate_rl-adhoc"
    assert p["additional_parameters"] == {"requeue": True}
    assert any("OMP_NUM_THREADS=1" in line for line in p["setup"])
    assert p["gpus_per_node"] is None  # device=cpu, the default


@pytest.mark.parametrize("device, gpus", [("cpu", None), ("auto", None), ("cuda", 1)])
def test_a_run_told_device_cuda_asks_for_one_gpu(device, gpus):
    assert launcher([f"device={device}"])["gpus_per_node"] == gpus
    assert launcher([f"device={device}", "hydra.launcher.gpus_per_node=2"])["gpus_per_node"] == 2


def test_every_key_is_overridable_from_the_command_line():
    p = launcher(
        [
            "hydra.launcher.partition=gpu",
            "hydra.launcher.mem_gb=8",
            "hydra.launcher.timeout_min=3",
            "hydra.launcher.array_parallelism=8",
            "hydra.launcher.account=proj42",
            "hydra.launcher.qos=high",
            "+hydra.launcher.additional_parameters.mail-type=END",
            "study=s",
            "run_root=/scratch/me",
        ]
    )
    assert (p["partition"], p["mem_gb"], p["timeout_min"], p["array_parallelism"]) == ("gpu", 8, 3, 8)
    assert (p["account"], p["qos"]) == ("proj42", "high")
    assert p["additional_parameters"] == {"requeue": True, "mail-type": "END"}
    assert p["submitit_folder"] == "/scratch/me/s/.submitit/%j" and p["name"] == "ablate_rl-s"


def test_the_limit_grows_with_the_budget_and_the_algorithm_cost():
    m = slurm.slurm_minutes
    assert m(2048, "ppo", 1024, 2) == slurm.MIN_MINUTES  # tiny budgets: the floor
    assert m(1_000_000, "ppo", 10000, 10) < m(1_000_000, "td3", 10000, 10) < m(1_000_000, "sac", 10000, 10)
    assert m(1_000_000, "sac", 10000, 10) < m(1_000_000, "cgp", 10000, 10)
    assert m(2_000_000, "td3", 10000, 10) > m(1_000_000, "td3", 10000, 10)
    assert m(1_000_000, "unknown", 10000, 10) == m(1_000_000, "cgp", 10000, 10)  # the slowest rate
    assert all(m(s, a, 10000, 10) % slurm.ROUND_MIN == 0 for s in (10**4, 10**5, 10**6) for a in algos.load())
    # at least the expected time with the margin: one run of the study's budget fits
    for algo in algos.load():
        assert m(1_000_000, algo, 10000, 10) * 60 >= slurm.estimate_seconds(1_000_000, algo, 10000, 10) * slurm.SAFETY


def test_the_cli_registers_the_resolver_before_hydra_composes():
    code = (
        "import ablate_rl.launch.app; from omegaconf import OmegaConf; print(OmegaConf.has_resolver('slurm_minutes'))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "True", (
        "hydra/launcher=slurm needs ${slurm_minutes:}: "
        "src/ablate_rl/launch/app.py must `import ablate_rl.launch.slurm`\n" + out.stderr
    )


def test_pre_validation_accepts_the_preset():
    launch = plan(["hydra/launcher=slurm", "hydra.launcher.timeout_min=3", "steps=20000", "seed=0,1"], True)
    assert [j.dir.name for j in launch.jobs] == ["seed=0,steps=20000", "seed=1,steps=20000"]


def test_the_sbatch_script_carries_the_resources(monkeypatch):
    submitit = pytest.importorskip("submitit")
    monkeypatch.setattr(submitit.SlurmExecutor, "affinity", classmethod(lambda cls: 1))  # no srun needed
    p = launcher(["steps=100000", "hydra.launcher.partition=debug"])
    executor = submitit.AutoExecutor(
        folder="/tmp/unused-submitit", cluster="slurm", slurm_max_num_timeout=p.pop("max_num_timeout")
    )
    p.pop("submitit_folder"), p.pop("_target_")
    base = {
        "timeout_min",
        "cpus_per_task",
        "gpus_per_node",
        "tasks_per_node",
        "mem_gb",
        "nodes",
        "name",
        "stderr_to_stdout",
    }
    executor.update_parameters(**{k if k in base else f"slurm_{k}": v for k, v in p.items()})
    try:
        text = executor._executor._make_submission_file_text("CMD", "UID")
    except AttributeError:  # a submitit without this private helper
        pytest.skip("submitit has no _make_submission_file_text")
    for flag in (
        "--cpus-per-task=1",
        "--ntasks-per-node=1",
        "--mem=4GB",
        "--time=10",
        "--partition=debug",
        "--signal=USR2@120",
        "--requeue",
        "--job-name=ablate_rl-adhoc",
        "export OMP_NUM_THREADS=1",
    ):
        assert flag in text, text
    assert "--gpus-per-node" not in text
