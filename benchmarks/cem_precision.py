"""Does CGP's bfloat16 (or fused float32) search find actions as good as the float32 one? On trained critics.

    python benchmarks/cem_precision.py runs/learning/algo=cgp,*      # run folders with model.pt
    python benchmarks/cem_precision.py --precision float32_fused runs/learning/algo=cgp,*

For each trained CGP run: collect states by running its policy (with exploration noise)
in the task, then search ``argmax_a Q`` with CEM at float32 and at ``--precision``
(``bfloat16``, or ``float32_fused``: ``TwinQ.fused_evaluator``) over the same states, with
``--repeats`` generator seeds each, and score every chosen action by its *float32* Q.
Prints, per run and per search (TD target: the target twins' minimum; policy target: ``Q_1``):

* ``alt - fp32``: mean over states of Q(the other search's action) - Q(float32 search's
  action), same generator seed, averaged over seeds: the bias (negative: worse actions);
* ``|alt - fp32|``: the same, per state in absolute value;
* ``same action``: the share of states where both searches chose the same action;
* ``seed noise``: per state, |Q(action) of two float32 searches with different seeds|:
  how much CEM's own sampling moves each result, the scale to judge the two above by;
* the mean Q the float32 search reaches, for scale.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
import yaml

from ablate_rl.algos.cem import cem
from ablate_rl.algos.offpolicy import twin_min
from ablate_rl.build import build
from ablate_rl.launch.study import compose_run


def load(run_dir: Path):
    """The run's agent with its final weights, and its envs."""
    overrides = yaml.safe_load((run_dir / ".hydra" / "overrides.yaml").read_text())
    run = compose_run([o for o in overrides if not o.startswith(("hydra", "study="))])
    built = build(run)
    built.agent.load_state_dict(torch.load(run_dir / "model.pt", weights_only=True)["agent"])
    return built


@torch.no_grad()
def states(built, n: int) -> torch.Tensor:
    agent, envs = built.agent, built.envs
    obs, out = envs.reset(), []
    while len(out) < n:
        x = agent.observations(torch.from_numpy(obs))
        out.append(x)
        a = (agent.policy(x) + 0.3 * torch.randn(x.shape[0], envs.act_dim)).clamp(-1, 1)
        obs = envs.step(a.numpy())
    return torch.cat(out)[:n]


@torch.no_grad()
def compare(built, s: torch.Tensor, repeats: int, precision: str = "bfloat16") -> dict[str, dict[str, float]]:
    agent, cfg = built.agent, built.agent.cfg
    searches = {"TD target (min Q'_i)": (agent.critic_target, None), "policy target (Q_1)": (agent.critic, 0)}
    out = {}
    for name, (critic, member) in searches.items():
        exact = critic.evaluator(member)

        def score(a, exact=exact, member=member):  # the float32 Q of each state's chosen action
            q = exact(s, a)
            return twin_min(q) if member is None else q

        def search(q, seed, member=member):
            fn = (lambda o, act: twin_min(q(o, act))) if member is None else q
            return cem(
                fn,
                s,
                agent.act_dim,
                cfg.cem_samples,
                cfg.cem_elites,
                cfg.cem_iters,
                torch.Generator().manual_seed(seed),
            )

        alt_q = (
            critic.fused_evaluator(member) if precision == "float32_fused" else critic.evaluator(member, torch.bfloat16)
        )
        fp32_a = [search(exact, i) for i in range(repeats + 1)]
        alt_a = [search(alt_q, i) for i in range(repeats)]
        fp32, alt = [score(a) for a in fp32_a], [score(a) for a in alt_a]
        out[name] = {
            "alt - fp32": float(np.mean([(b - f).mean() for b, f in zip(alt, fp32)])),
            "|alt - fp32|": float(np.mean([(b - f).abs().mean() for b, f in zip(alt, fp32)])),
            "same action": float(np.mean([(a == f).all(-1).float().mean() for a, f in zip(alt_a, fp32_a)])),
            "seed noise": float(np.mean([(x - y).abs().mean() for x, y in zip(fp32[1:], fp32)])),
            "fp32 mean Q": float(torch.stack(fp32).mean()),
        }
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", type=Path, help="CGP run folders (with model.pt)")
    p.add_argument("--states", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=5, help="CEM generator seeds per precision")
    p.add_argument(
        "--precision",
        choices=["bfloat16", "float32_fused"],
        default="bfloat16",
        help="the search compared with float32's",
    )
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    runs = [r for r in args.runs if (r / "model.pt").exists()]
    if not runs:
        sys.exit("no finished CGP run (model.pt) among the given folders")
    print(
        f"| run | search | {args.precision} − fp32 (mean) | mean abs per state | same action | "
        "CEM seed noise per state | fp32 mean Q |\n|---|---|---:|---:|---:|---:|---:|"
    )
    for run_dir in runs:
        torch.manual_seed(0)
        built = load(run_dir)
        for name, r in compare(built, states(built, args.states), args.repeats, args.precision).items():
            print(
                f"| {run_dir.name} | {name} | {r['alt - fp32']:+.3g} | {r['|alt - fp32|']:.3g} | "
                f"{r['same action']:.1%} | {r['seed noise']:.3g} | {r['fp32 mean Q']:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
