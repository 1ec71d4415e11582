"""The initial action distribution of an algorithm under each initialisation scheme.

Paper §4.1 (Fig. "probability density of actions under the initial policy"): 5000 states
drawn from a standard normal, 100 freshly initialised policies, the exploration actions
each policy takes (clipped to the action limits, as the environment does), histogrammed
and averaged over the policies. The mass at the limits is the fraction of actions the
environment clips; ``mean_action_std`` is the spread of the evaluation actions (the
Gaussian's mean, squashed for TD3 and SAC) over all states and policies, the "spread of
the means" the paper's text compares across schemes.

Each policy is also one sample of the statistics the claims test (``policy_statistics``,
written beside the histogram as ``<out>_policies.csv``): its action SD, its mass in the edge
band |a| > EDGE_BAND (a band a tanh-squashed action reaches; "at the edges" in the paper), its
mass at the clipped limits, and the SD of its mean actions over the states.

    python -m ablate_rl.tools.initdist --algo td3 --schemes lecun,kaiming,orthogonal \\
        --out figures/data/initdist_td3.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from ablate_rl.algos import registry
from ablate_rl.build import make_techniques
from ablate_rl.cli import prog_name
from ablate_rl.logger import atomic_write_text

LIMIT_TOL = 1e-6  # an action this close to ±1 was clipped (reachable only by clipping)
EDGE_BAND = 0.9  # "at the edges": the outer 5% of the action range on each side
POLICY_STATISTICS = ("action_sd", "edge_mass", "mass_at_limits", "mean_action_sd")


def initial_actions(run, states: np.ndarray, act_dim: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """One freshly initialised policy of ``run``: its exploration actions, clipped to
    [-1, 1], and its evaluation actions (unclipped)."""
    torch.manual_seed(seed)
    agent = registry.agent_class(run.algo.name)(
        states.shape[1], act_dim, run.algo, make_techniques(run), run.steps, 1, seed
    )
    x = states.astype(np.float32)
    return np.clip(agent.act(x, explore=True), -1.0, 1.0), agent.act(x, explore=False)


def sample_policies(
    algo: str,
    scheme: str,
    obs_dim: int = 5,
    act_dim: int = 1,
    n_states: int = 5000,
    n_policies: int = 100,
    bins: int = 50,
    seed: int = 0,
    overrides: tuple[str, ...] = (),
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The averaged action histogram (columns ``algo, scheme, bin_center, density,
    mass_at_limits, edge_mass, mean_action_std``) and one row per policy (``algo, scheme,
    policy, action_sd, edge_mass, mass_at_limits, mean_action_sd``).

    Defaults are cartpole-swingup's shapes (5-D observations, 1-D actions), as in the paper.
    """
    from ablate_rl.launch.study import compose_run  # composes exactly as the CLI does

    run = compose_run([f"algo={algo}", f"init={scheme}", *overrides])
    rng = np.random.default_rng(seed)
    states = rng.standard_normal((n_states, obs_dim))
    edges = np.linspace(-1.0, 1.0, bins + 1)
    density = np.zeros(bins)
    rows, means = [], []
    for i in range(n_policies):
        a, mean = initial_actions(run, states, act_dim, seed=seed * 1000 + i)
        density += np.histogram(a.ravel(), bins=edges, density=True)[0]
        means.append(mean.ravel())
        rows.append(
            {
                "policy": i,
                "action_sd": float(np.std(a)),
                "edge_mass": float(np.mean(np.abs(a) > EDGE_BAND)),
                "mass_at_limits": float(np.mean(np.abs(a) >= 1.0 - LIMIT_TOL)),
                "mean_action_sd": float(np.std(mean)),
            }
        )
    policies = pd.DataFrame(rows).assign(algo=algo, scheme=scheme)
    histogram = pd.DataFrame(
        {
            "algo": algo,
            "scheme": scheme,
            "bin_center": 0.5 * (edges[:-1] + edges[1:]),
            "density": density / n_policies,
            "mass_at_limits": float(policies["mass_at_limits"].mean()),
            "edge_mass": float(policies["edge_mass"].mean()),
            "mean_action_std": float(np.std(np.concatenate(means))),
        }
    )
    return histogram, policies[["algo", "scheme", "policy", *POLICY_STATISTICS]]


def initial_action_distribution(algo: str, scheme: str, **kw) -> pd.DataFrame:
    """The averaged action histogram of `sample_policies`."""
    return sample_policies(algo, scheme, **kw)[0]


def policies_path(out: Path) -> Path:
    """Where the per-policy statistics go beside the histogram CSV `out`."""
    return out.with_name(f"{out.stem}_policies.csv")


def study_schemes(study: str) -> str:
    """Fig. histInit's schemes for a study of initialisations: its ``init`` arms, with ``lecun`` (the
    true LeCun) after ``naive`` (the paper's "LeCun", docs/techniques.md)."""
    from ablate_rl.config import catalog

    found = catalog.find(study)
    arms = found.arm_factors.get("init", []) if found is not None else []
    if not arms:
        raise SystemExit(f"error: --study {study} is not allowed: a study file whose sweep has init arms")
    return ",".join(s for a in arms for s in ((a, "lecun") if a == "naive" and "lecun" not in arms else (a,)))


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog=prog_name("tools.initdist"), description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", required=True, choices=sorted(registry.load()))
    p.add_argument("--schemes", default="default,naive,xavier,kaiming,lecun,orthogonal")
    p.add_argument("--study", help="instead of --schemes: the init arms of this study, and lecun (make figures)")
    p.add_argument("--policies", type=int, default=100)
    p.add_argument("--states", type=int, default=5000)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    schemes = study_schemes(args.study) if args.study else args.schemes
    pairs = [sample_policies(args.algo, s, n_states=args.states, n_policies=args.policies) for s in schemes.split(",")]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    out = pd.concat([h for h, _ in pairs], ignore_index=True)
    atomic_write_text(args.out, out.to_csv(index=False))
    policies = pd.concat([p for _, p in pairs], ignore_index=True)
    atomic_write_text(policies_path(args.out), policies.to_csv(index=False))
    print(policies.groupby("scheme", sort=False)[["action_sd", "edge_mass", "mass_at_limits"]].mean().to_string())


if __name__ == "__main__":
    main()
