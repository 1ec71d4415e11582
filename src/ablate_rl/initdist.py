"""The initial action distribution of an algorithm under each initialisation scheme.

Paper §4.1 (Fig. "probability density of actions under the initial policy"): 5000 states
drawn from a standard normal, 100 freshly initialised policies, the exploration actions
each policy takes (clipped to the action limits, as the environment does), histogrammed
and averaged over the policies. The mass at the limits is the fraction of actions the
environment clips; ``mean_action_std`` is the spread of the evaluation actions (the
Gaussian's mean, squashed for TD3 and SAC) over all states and policies, the "spread of
the means" the paper's text compares across schemes.

    python -m ablate_rl.initdist --algo td3 --schemes lecun,kaiming,orthogonal \\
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

LIMIT_TOL = 1e-6


def initial_actions(run, states: np.ndarray, act_dim: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """One freshly initialised policy of ``run``: its exploration actions, clipped to
    [-1, 1], and its evaluation actions (unclipped)."""
    torch.manual_seed(seed)
    agent = registry.agent_class(run.algo.name)(
        states.shape[1], act_dim, run.algo, make_techniques(run), run.steps, 1, seed
    )
    x = states.astype(np.float32)
    return np.clip(agent.act(x, explore=True), -1.0, 1.0), agent.act(x, explore=False)


def initial_action_distribution(
    algo: str,
    scheme: str,
    obs_dim: int = 5,
    act_dim: int = 1,
    n_states: int = 5000,
    n_policies: int = 100,
    bins: int = 50,
    seed: int = 0,
    overrides: tuple[str, ...] = (),
) -> pd.DataFrame:
    """Averaged action histogram; columns ``algo, scheme, bin_center, density,
    mass_at_limits, mean_action_std``.

    Defaults are cartpole-swingup's shapes (5-D observations, 1-D actions), as in the paper.
    """
    from ablate_rl.study import compose_run  # composes exactly as the CLI does

    run = compose_run([f"algo={algo}", f"init={scheme}", *overrides])
    rng = np.random.default_rng(seed)
    states = rng.standard_normal((n_states, obs_dim))
    edges = np.linspace(-1.0, 1.0, bins + 1)
    density = np.zeros(bins)
    at_limits = 0.0
    means = []
    for i in range(n_policies):
        a, mean = initial_actions(run, states, act_dim, seed=seed * 1000 + i)
        density += np.histogram(a.ravel(), bins=edges, density=True)[0]
        at_limits += float(np.mean(np.abs(a) >= 1.0 - LIMIT_TOL))
        means.append(mean.ravel())
    centers = 0.5 * (edges[:-1] + edges[1:])
    return pd.DataFrame(
        {
            "algo": algo,
            "scheme": scheme,
            "bin_center": centers,
            "density": density / n_policies,
            "mass_at_limits": at_limits / n_policies,
            "mean_action_std": float(np.std(np.concatenate(means))),
        }
    )


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", required=True, choices=sorted(registry.load()))
    p.add_argument("--schemes", default="default,naive,xavier,kaiming,lecun,orthogonal")
    p.add_argument("--policies", type=int, default=100)
    p.add_argument("--states", type=int, default=5000)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    frames = [
        initial_action_distribution(args.algo, s, n_states=args.states, n_policies=args.policies)
        for s in args.schemes.split(",")
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    out = pd.concat(frames, ignore_index=True)
    out.to_csv(args.out, index=False)
    print(out.groupby("scheme", sort=False)[["mass_at_limits", "mean_action_std"]].first().to_string())


if __name__ == "__main__":
    main()
