"""The spread of initial policy means under each init scheme: the authors' definitions and ours.

    python benchmarks/init_spread.py            # the table in docs/techniques.md

The std of a fresh 1-output network's output over standard-normal 5-D states (cartpole's
observation size), pooled over ``--nets`` networks, for the ReLU 400-300 actor (TD3, SAC)
and the tanh 64-64 policy (TRPO, PPO). "Authors'" re-states the four schemes of the
paper's code (Nirnai/DeepRL ``models/torch_utils.py``, cited in docs/techniques.md): each
scheme on every layer, the output layer included, with tanh's gain for xavier and
orthogonal and ReLU's for kaiming (uniform), zero biases.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import torch
from torch import nn

from ablate_rl.nets import MLP
from ablate_rl.techniques.init import InitScheme, initialize

NETWORKS = {"ReLU 400-300": ([400, 300], "relu"), "tanh 64-64": ([64, 64], "tanh")}
SCHEMES = ("naive", "default", "lecun", "orthogonal", "xavier", "kaiming")
AUTHORS = ("naive", "orthogonal", "xavier", "kaiming")


@torch.no_grad()
def init_as_the_authors(net: MLP, scheme: str) -> None:
    tanh_gain = nn.init.calculate_gain("tanh")
    for layer in net.linear_layers():
        if scheme == "naive":
            bound = math.sqrt(1.0 / layer.weight.shape[1])
            nn.init.uniform_(layer.weight, -bound, bound)
        elif scheme == "xavier":
            nn.init.xavier_uniform_(layer.weight, gain=tanh_gain)
        elif scheme == "kaiming":
            nn.init.kaiming_uniform_(layer.weight, nonlinearity="relu")
        else:
            nn.init.orthogonal_(layer.weight, gain=tanh_gain)
        nn.init.zeros_(layer.bias)


@torch.no_grad()
def spread(hidden: list[int], activation: str, scheme: str, authors: bool, states: torch.Tensor, nets: int) -> float:
    outputs = []
    for _ in range(nets):
        net = MLP(states.shape[1], hidden, 1, activation)
        if authors:
            init_as_the_authors(net, scheme)
        else:
            initialize(net, InitScheme(scheme), "policy")
        outputs.append(net(states).ravel())
    return float(torch.cat(outputs).std())


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--nets", type=int, default=100)
    p.add_argument("--states", type=int, default=5000)
    args = p.parse_args(argv)
    torch.manual_seed(0)
    states = torch.from_numpy(np.random.default_rng(0).standard_normal((args.states, 5))).float()
    header = " | ".join(f"{name}: {who}" for name in NETWORKS for who in ("authors'", "ours"))
    print(f"| scheme | {header} |\n|---|" + "---|" * 2 * len(NETWORKS))
    for scheme in SCHEMES:
        cells = []
        for hidden, activation in NETWORKS.values():
            cells.append(
                f"{spread(hidden, activation, scheme, True, states, args.nets):.3f}" if scheme in AUTHORS else "–"
            )
            cells.append(f"{spread(hidden, activation, scheme, False, states, args.nets):.3f}")
        print(f"| `{scheme}` | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
