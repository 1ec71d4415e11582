"""Tables, ratios and targets of the speed benchmark, from the per-variant medians.

Variant names are ``section/kind/...`` (``algos/td3/walker_run``, ``sb3/ppo/cartpole_swingup``,
``env/raw/hopper_hop``, ``study/2``, ``jobs/filled/sac``, ``flops/matmul``); every table
is Markdown (printed, and written for docs/performance.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import bench_flops

#: (label, our algo, what is compared, threshold)
TARGETS = (
    ("PPO >= 2.5x SB3 env-steps/s", "ppo", "sb3", 2.5),
    ("PPO rollout >= 70% of raw dm_control steps/s", "ppo", "raw", 0.70),
    ("TD3 >= 2x SB3 env-steps/s", "td3", "sb3", 2.0),
    ("SAC >= 2x SB3 env-steps/s", "sac", "sb3", 2.0),
)
WORKERS_TARGET = ("2 workers >= 1.8x the runs/min of one", 1.8)


def rates(m: dict[str, float]) -> dict[str, float]:
    """Per-step rates derived from a variant's median seconds."""
    out = dict(m)
    if "steps" in m and "total_s" in m:
        out["steps_per_s"] = m["steps"] / m["total_s"]
        out["ms_per_step"] = 1e3 * m["total_s"] / m["steps"]
    if m.get("rollout_s"):
        out["rollout_steps_per_s"] = m["steps"] / m["rollout_s"]
    if "update_s" in m:
        out["update_ms_per_step"] = 1e3 * m["update_s"] / m["steps"]
    return out


def line(name: str, m: dict[str, float]) -> str:
    """One progress line for a freshly measured variant."""
    r, parts = rates(m), []
    if "steps_per_s" in r:
        parts.append(f"{r['steps_per_s']:,.0f} steps/s")
    if "rollout_steps_per_s" in r:
        parts.append(f"rollout {r['rollout_steps_per_s']:,.0f}/s, update {r['update_ms_per_step']:.3f} ms/step")
    for key, fmt in (
        ("gflops", "{:.1f} GFLOP/s"),
        ("runs_per_min", "{:.2f} runs/min"),
        ("peak_rss_mib", "peak RSS {:.0f} MiB"),
        ("startup_s", "start-up {:.2f} s"),
    ):
        if key in r:
            parts.append(fmt.format(r[key]))
    return f"{name}: " + ", ".join(parts)


def env_dims(task: str) -> tuple[int, int]:
    from ablate_rl.envs import make_vec_env

    envs = make_vec_env(task, 1, 0, 0)
    return envs.obs_dim, envs.act_dim


def num(x, spec: str = ",.0f", suffix: str = "") -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:{spec}}{suffix}"


def table(header: list[str], rows: list[list[str]]) -> str:
    if not rows:
        return ""
    align = ["---"] + ["---:"] * (len(header) - 1)
    lines = [header, align, *rows]
    return "\n".join("| " + " | ".join(r) + " |" for r in lines) + "\n"


@dataclass
class Report:
    medians: dict[str, dict[str, float]]
    info: dict
    dims: dict[str, tuple[int, int]]  # task -> (obs_dim, act_dim)
    configs: dict[tuple[str, str], object]  # (algo, task) -> composed algo config

    def get(self, name: str, key: str):
        m = self.medians.get(name)
        return rates(m).get(key) if m else None

    def names(self, section: str) -> list[list[str]]:
        return [n.split("/")[1:] for n in self.medians if n.split("/")[0] == section]

    def derived(self) -> dict[str, dict[str, float]]:
        return {name: rates(m) for name, m in self.medians.items()}

    # -- floors and ratios ------------------------------------------------------------------
    def floor_ms(self, algo: str, task: str):
        gflops, cfg = self.get("flops/matmul", "gflops"), self.configs.get((algo, task))
        if gflops is None or cfg is None or task not in self.dims:
            return None
        total = bench_flops.per_env_step(algo, *self.dims[task], cfg)
        low = bench_flops.low_precision_per_env_step(algo, *self.dims[task], cfg)
        low_gflops = self.get("flops/matmul_bf16", "gflops")
        if low and not low_gflops:
            return None
        return 1e3 * ((total - low) / (gflops * 1e9) + (low / (low_gflops * 1e9) if low else 0.0))

    def ratio(self, algo: str, task: str, versus: str):
        ours = self.get(f"algos/{algo}/{task}", "rollout_steps_per_s" if versus == "raw" else "steps_per_s")
        other = self.get(f"env/raw/{task}" if versus == "raw" else f"sb3/{algo}/{task}", "steps_per_s")
        return ours / other if ours and other else None

    def workers_ratio(self):
        one, two = self.get("study/1", "runs_per_min"), self.get("study/2", "runs_per_min")
        return two / one if one and two else None

    def targets(self) -> list[dict]:
        out = []
        tasks = sorted({t for _, t in self.configs})
        for label, algo, versus, threshold in TARGETS:
            for task in tasks:
                r = self.ratio(algo, task, versus)
                if r is not None:
                    out.append(
                        {"target": label, "task": task, "measured": r, "threshold": threshold, "pass": r >= threshold}
                    )
        r = self.workers_ratio()
        if r is not None:
            out.append(
                {
                    "target": WORKERS_TARGET[0],
                    "task": self.info["sizes"]["study_task"],
                    "measured": r,
                    "threshold": WORKERS_TARGET[1],
                    "pass": r >= WORKERS_TARGET[1],
                }
            )
        return out

    # -- tables -----------------------------------------------------------------------------
    def machine_md(self) -> str:
        m, s = self.info["machine"], self.info["sizes"]
        gflops = self.get("flops/matmul", "gflops")
        lines = [
            f"- CPU: {m['cpu']} ({m['usable_cpus']} usable of {m['logical_cpus']} logical CPUs); "
            f"load average at start {', '.join(f'{x:.2f}' for x in m['load_average_at_start'])}",
            f"- {m['platform']}, Python {m['python']}, torch {m['torch']} ({m['torch_threads']} thread), "
            f"numpy {m['numpy']}, MuJoCo {m['mujoco']}",
            f"- median of {s['rounds']} round(s), variants alternated round-robin; method: docs/performance_method.md",
        ]
        if gflops:
            lines.append(f"- matmul 100x400x300 float32: {gflops:.1f} GFLOP/s (one thread)")
        low = self.get("flops/matmul_bf16", "gflops")
        if low:
            lines.append(f"- matmul 1024x400x300 bfloat16: {low:.1f} GFLOP/s (one thread; CGP's searches)")
        if self.info["quick"]:
            lines.insert(0, "- **--quick: smoke-test sizes, these are not results**")
        return "\n".join(lines) + "\n"

    def env_md(self) -> str:
        rows = []
        for kind, task in self.names("env"):
            if kind != "raw":
                continue
            raw, vec, gym = (self.get(f"env/{k}/{task}", "steps_per_s") for k in ("raw", "vecenv", "gym"))
            rows.append(
                [
                    task,
                    num(raw),
                    num(vec),
                    num(gym),
                    num(vec / raw if vec else None, ".2f"),
                    num(gym / raw if gym else None, ".2f"),
                ]
            )
        return table(
            ["task", "raw dm_control steps/s", "ablate_rl VecEnv", "SB3 gym wrapper", "VecEnv / raw", "gym / raw"], rows
        )

    def algos_md(self) -> str:
        rows = []
        for algo, task in self.names("algos"):
            d = self.derived()[f"algos/{algo}/{task}"]
            floor = self.floor_ms(algo, task)
            rows.append(
                [
                    task,
                    algo,
                    num(d["steps_per_s"]),
                    num(d["rollout_steps_per_s"]),
                    num(d["update_ms_per_step"], ".3f"),
                    num(d["ms_per_step"], ".3f"),
                    num(floor, ".3f"),
                    num(100 * floor / d["ms_per_step"] if floor else None, ".0f", "%"),
                ]
            )
        return table(
            [
                "task",
                "algo",
                "env-steps/s",
                "rollout env-steps/s",
                "update ms/env-step",
                "ms/env-step",
                "matmul floor ms/env-step",
                "floor / measured",
            ],
            rows,
        )

    def sb3_md(self) -> str:
        rows = []
        for algo, task in self.names("sb3"):
            d = self.derived()[f"sb3/{algo}/{task}"]
            rows.append(
                [
                    task,
                    algo,
                    num(self.get(f"algos/{algo}/{task}", "steps_per_s")),
                    num(d["steps_per_s"]),
                    num(self.ratio(algo, task, "sb3"), ".2f", "x"),
                    num(d.get("rollout_steps_per_s")),
                    num(d["update_ms_per_step"], ".3f"),
                    num(d["ms_per_step"], ".3f"),
                ]
            )
        return table(
            [
                "task",
                "algo",
                "ours env-steps/s",
                "SB3 env-steps/s",
                "ours / SB3",
                "SB3 rollout env-steps/s",
                "SB3 update ms/env-step",
                "SB3 ms/env-step",
            ],
            rows,
        )

    def targets_md(self) -> str:
        rows = [
            [
                t["target"],
                t["task"],
                f"{t['measured']:.2f}",
                f"{t['threshold']:.2f}",
                "pass" if t["pass"] else "**miss**",
            ]
            for t in self.targets()
        ]
        return table(["target", "task", "measured", "threshold", "result"], rows)

    def study_md(self) -> str:
        rows = []
        one = self.get("study/1", "runs_per_min")
        for (w,) in sorted(self.names("study")):
            d = self.derived()[f"study/{w}"]
            rows.append(
                [
                    w,
                    num(d["runs"]),
                    num(d["total_s"], ".1f"),
                    num(d["runs_per_min"], ".2f"),
                    num(d["loop_s_mean"], ".1f"),
                    num(d["fixed_s"], ".1f"),
                    num(d["runs_per_min"] / one if one else None, ".2f", "x"),
                ]
            )
        return table(
            [
                "workers",
                "runs",
                "wall s (whole launch)",
                "runs/min",
                "mean loop s per run",
                "outside the loops s",
                "vs 1 worker",
            ],
            rows,
        )

    def jobs_md(self) -> str:
        rows = []
        for kind, algo in self.names("jobs"):
            if kind != "run":
                continue
            run, fill = self.medians[f"jobs/run/{algo}"], self.medians.get(f"jobs/filled/{algo}", {})
            rows.append(
                [
                    algo,
                    num(run["steps"]),
                    num(run["peak_rss_mib"]),
                    num(run["startup_s"], ".2f"),
                    num(run["first_step_s"], ".2f"),
                    num(run["teardown_s"], ".2f"),
                    num(fill.get("alloc_mib")),
                    num(fill.get("fill")),
                    num(fill.get("touched_mib")),
                    num(fill.get("rss_built_mib")),
                    num(fill.get("rss_filled_mib")),
                    num(fill.get("peak_rss_mib")),
                ]
            )
        return table(
            [
                "algo",
                "run steps",
                "run peak RSS MiB",
                "start-up s",
                "first env step s",
                "teardown s",
                "replay allocated MiB",
                "replay filled to",
                "replay touched MiB",
                "RSS built MiB",
                "RSS filled MiB",
                "peak RSS filled MiB",
            ],
            rows,
        )

    def markdown(self) -> str:
        task = self.info["sizes"]["job_task"]
        parts = [
            ("Machine", self.machine_md()),
            ("Environment step rate", self.env_md()),
            ("This project's algorithms (appendix defaults)", self.algos_md()),
            ("Against Stable-Baselines3 (same hyper-parameters)", self.sb3_md()),
            ("Targets", self.targets_md()),
            (f"Study throughput (PPO, {self.info['sizes']['study_task']}, hydra/launcher=local)", self.study_md()),
            (f"Per run: memory and start-up ({task})", self.jobs_md()),
        ]
        return "\n".join(f"### {title}\n\n{body}" for title, body in parts if body.strip())
