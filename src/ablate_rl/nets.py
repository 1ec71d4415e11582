"""Network building blocks: MLPs (optionally an ensemble of twins) and policy heads.

Every network exposes ``hidden_layers()`` and ``head_layers()`` so one function,
``techniques.init.initialize``, can apply any initialisation scheme to any algorithm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from ablate_rl.config.checks import LOG_STD_BOUNDS

ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}
FUNCTIONAL = {"tanh": torch.tanh, "relu": torch.relu}  # what the modules above call


class EnsembleLinear(nn.Module):
    """``members`` independent linear layers evaluated with one batched matmul.

    Weight shape ``(members, in, out)``; input ``(members, batch, in)`` or ``(batch, in)``
    (broadcast to every member). Twin critics computed this way cost one kernel call
    instead of two.
    """

    def __init__(self, members: int, in_features: int, out_features: int):
        super().__init__()
        self.members, self.in_features, self.out_features = members, in_features, out_features
        self.weight = nn.Parameter(torch.empty(members, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(members, 1, out_features))
        bound = 1.0 / math.sqrt(in_features)  # PyTorch's nn.Linear default, per member
        nn.init.uniform_(self.weight, -bound, bound)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() == 2:
            x = x.expand(self.members, *x.shape)
        return torch.baddbmm(self.bias, x, self.weight)

    def member_weights(self) -> list[torch.Tensor]:
        """Each member's weight as an ``(out, in)`` view, the layout ``nn.init`` expects."""
        return [self.weight[i].T for i in range(self.members)]


class MLP(nn.Module):
    """Fully connected network; ``members > 1`` builds an ensemble sharing nothing.

    ``compute_dtype`` (``algo.precision``, ``ablate_rl.algos.precision``): None computes at the
    weights' own float32; bfloat16 runs the hidden layers with bfloat16 copies of the weights
    (gradients reach the float32 weights through the casts) and the output layer at the input's
    dtype, so what leaves the network is float32 either way.
    """

    compute_dtype: torch.dtype | None = None

    def __init__(self, in_dim: int, hidden: Sequence[int], out_dim: int, activation: str = "tanh", members: int = 1):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation={activation!r}; allowed: {', '.join(ACTIVATIONS)}")
        self.activation, self.members = activation, members
        sizes = [in_dim, *hidden, out_dim]
        layers: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
            layers.append(nn.Linear(a, b) if members == 1 else EnsembleLinear(members, a, b))
            if i < len(sizes) - 2:
                layers.append(ACTIVATIONS[activation]())
        self.net = nn.Sequential(*layers)
        # The Parameter objects themselves (every in-place update, load_state_dict,
        # vector_to_parameters and deepcopy keeps them valid): module attribute lookups
        # cost ~1 us each, a third of a small forward.
        self._weights = [(m.weight, m.bias) for m in self.linear_layers()]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``self.net(x)``, computed functionally: the same kernels without a module call or
        attribute lookup per layer (half the time of a 64-64 forward on a few rows, where
        acting is call-bound)."""
        if self.members > 1:
            return self.net(x)
        return nn.functional.linear(self.features(x), *self._weights[-1])

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """The last hidden layer's output, computed at ``compute_dtype`` and returned at ``x``'s dtype."""
        activation, layers, dtype = FUNCTIONAL[self.activation], self._weights[:-1], self.compute_dtype
        if dtype is None:
            for w, b in layers:
                x = activation(nn.functional.linear(x, w, b))
            return x
        out = x.dtype
        x = x.to(dtype)
        for w, b in layers:
            x = activation(nn.functional.linear(x, w.to(dtype), b.to(dtype)))
        return x.to(out)

    def linear_layers(self) -> list[nn.Linear | EnsembleLinear]:
        return [m for m in self.net if isinstance(m, (nn.Linear, EnsembleLinear))]

    def hidden_layers(self) -> list[nn.Linear | EnsembleLinear]:
        return self.linear_layers()[:-1]

    def head_layers(self) -> list[nn.Linear | EnsembleLinear]:
        return self.linear_layers()[-1:]


class GaussianPolicy(nn.Module):
    """Unbounded diagonal Gaussian with a state-independent log-std (PPO, TRPO).

    The log-std starts at ``log(init_std)``: the paper initialises the std at the
    action limits' scale (1 for DMC). Initialisation schemes touch only the mean.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], activation: str, init_std: float = 1.0):
        super().__init__()
        self.mean = MLP(obs_dim, hidden, act_dim, activation)
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(init_std)))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean = self.mean(obs)
        return mean, self.log_std.expand_as(mean)

    def log_prob(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Log-density of ``actions`` and the entropy, both summed over action dims."""
        mean, log_std = self(obs)
        return gaussian_log_prob(mean, log_std, actions), gaussian_entropy(log_std)


LOG_2PI = math.log(2 * math.pi)


def gaussian_log_prob(mean: torch.Tensor, log_std: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """Diagonal Gaussian log-density summed over the last dim (closed form, no Distribution objects)."""
    z = (x - mean) * torch.exp(-log_std)
    return (-0.5 * z.pow(2) - log_std - 0.5 * LOG_2PI).sum(-1)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    return (log_std + 0.5 * (1.0 + LOG_2PI)).sum(-1)


def gaussian_kl(
    mean_p: torch.Tensor, log_std_p: torch.Tensor, mean_q: torch.Tensor, log_std_q: torch.Tensor
) -> torch.Tensor:
    """KL(p || q) of diagonal Gaussians, summed over the last dim."""
    var_p, var_q = torch.exp(2 * log_std_p), torch.exp(2 * log_std_q)
    return (log_std_q - log_std_p + (var_p + (mean_p - mean_q).pow(2)) / (2 * var_q) - 0.5).sum(-1)


# -- off-policy heads (TD3, SAC, CGP) ------------------------------------------------------


class DeterministicActor(MLP):
    """``tanh(MLP(obs))``: a deterministic policy bounded to the [-1, 1] action box (TD3, CGP)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], activation: str = "relu"):
        super().__init__(obs_dim, hidden, act_dim, activation)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(super().forward(obs))


class TwinQ(MLP):
    """``members`` Q functions ``Q_i(obs, act)`` in one ensemble forward: returns ``(members, B)``.

    The forward applies the activations in place (autograd-safe: ReLU and tanh backward
    use their outputs, the linear layers do not need theirs). CEM evaluates Q on
    ``B * 64`` rows, where the saved allocations are a third of the time.
    """

    INPLACE = {"relu": torch.relu_, "tanh": torch.tanh_}

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], activation: str = "relu", members: int = 2):
        super().__init__(obs_dim + act_dim, hidden, 1, activation, members=members)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:  # type: ignore[override]  # Q(s, a): the MLP of their concatenation
        return self.evaluator(None, self.compute_dtype)(obs, act)

    def q1(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """The first member only, ``(B,)`` (TD3's actor loss): half the work."""
        return self.evaluator(0, self.compute_dtype)(obs, act)

    def evaluator(self, member: int | None = None, dtype: torch.dtype | None = None):
        """``(obs, act) -> Q`` with the *current* weights fetched (and cast) once, for many
        evaluations (CEM's blocks; ``forward`` and ``q1`` are one-off evaluators). ``member``: one
        member's ``(B,)``, else all ``(members, B)``. ``dtype`` (e.g. bfloat16): the hidden layers run at that
        precision, the scalar head at the input's."""
        params = self._params(member, dtype)
        return lambda obs, act: self._run(torch.cat([obs, act], -1), params, dtype)

    def fused_evaluator(self, member: int | None = None):
        """``evaluator(member)`` computed another way, for searches (no gradients): each hidden
        layer's matmul, bias and activation in one oneDNN kernel per member
        (``torch.ops.mkldnn._linear_pointwise``), so no separate pass fills the output with the
        bias and none applies the activation; the scalar head is an ``addmm``. oneDNN blocks the
        sums differently from MKL: the values differ from ``evaluator``'s in the last bits."""
        if type(self)._run is not TwinQ._run:
            raise TypeError(f"{type(self).__name__} changes the forward; fused_evaluator covers TwinQ's only")
        layers = self.linear_layers()
        members = range(self.members) if member is None else [member]
        hidden = [
            [(layer.weight[i].detach().T.contiguous(), layer.bias[i].detach().reshape(-1)) for layer in layers[:-1]]
            for i in members
        ]
        heads = [(layers[-1].bias[i].detach(), layers[-1].weight[i].detach()) for i in members]
        pointwise, activation = torch.ops.mkldnn._linear_pointwise, self.activation  # oneDNN's names too

        def q(obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
            x, out = torch.cat([obs, act], -1), []
            for layers_i, (b, w) in zip(hidden, heads):
                h = x
                for wt, bt in layers_i:
                    h = pointwise(h, wt, bt, activation, [], "")
                out.append(torch.addmm(b, h, w).squeeze(-1))
            return out[0] if member is not None else torch.stack(out)

        return q

    def _params(self, member: int | None, dtype: torch.dtype | None) -> list:
        layers = self.linear_layers()
        out = []
        for i, layer in enumerate(layers):
            w, b = (layer.weight, layer.bias) if member is None else (layer.weight[member], layer.bias[member])
            if dtype is not None and i < len(layers) - 1:
                w, b = w.to(dtype), b.to(dtype)
            out.append((w, b))
        return out

    def _run(self, x: torch.Tensor, params: list, dtype: torch.dtype | None) -> torch.Tensor:
        activation = self.INPLACE[self.activation]
        ensemble = params[0][0].dim() == 3
        out_dtype = x.dtype
        if dtype is not None:
            x = x.to(dtype)
        if ensemble:
            x = x.expand(self.members, *x.shape)
        for i, (w, b) in enumerate(params):
            last = i == len(params) - 1
            if last:
                x = x.to(out_dtype)  # a no-op at full precision
            x = torch.baddbmm(b, x, w) if ensemble else torch.addmm(b, x, w)
            if not last:
                activation(x)
        return x.squeeze(-1)


def tanh_log_det_jacobian(u: torch.Tensor) -> torch.Tensor:
    """``log(1 - tanh(u)^2)`` elementwise, computed stably as ``2 (log 2 - u - softplus(-2u))``."""
    return 2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))


def tanh_gaussian_log_prob(mean: torch.Tensor, log_std: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """Log-density of ``a = tanh(u)``, ``u ~ N(mean, std^2)``, at the *pre-tanh* sample ``u``.

    ``log p(a) = log N(u; mean, std) - sum log(1 - tanh(u)^2)``: the change of variables
    must be evaluated at ``u``, never at the squashed action (DESIGN §6).
    """
    return gaussian_log_prob(mean, log_std, u) - tanh_log_det_jacobian(u).sum(-1)


class TanhGaussianActor(MLP):
    """SAC's policy: ``a = tanh(u)``, ``u ~ N(mean(s), std(s)^2)``, both heads on one trunk.

    The MLP itself (hidden layers and the mean head) is what ``techniques.init`` sets. The
    log-std head is a linear layer outside it, on the same last hidden features, starting
    with zero weights and bias ``log(init_std)``: every state's initial pre-tanh std is
    ``init_std`` under every scheme, and the head still learns a state-dependent std. The
    log-std is clamped to ``LOG_STD_BOUNDS``.
    """

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: Sequence[int], activation: str = "relu", init_std: float = 1.0
    ):
        super().__init__(obs_dim, hidden, act_dim, activation)
        self.act_dim, (self.log_std_min, self.log_std_max) = act_dim, LOG_STD_BOUNDS
        if not self.log_std_min <= math.log(init_std) <= self.log_std_max:
            raise ValueError(f"init_std={init_std}; allowed: exp({self.log_std_min}) to exp({self.log_std_max})")
        self.log_std_head = nn.Linear(hidden[-1], act_dim)
        with torch.no_grad():
            self.log_std_head.weight.zero_()
            self.log_std_head.bias.fill_(math.log(init_std))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:  # type: ignore[override]  # (mean, log-std)
        x = self.features(obs)
        mean = nn.functional.linear(x, *self._weights[-1])
        log_std = nn.functional.linear(x, self.log_std_head.weight, self.log_std_head.bias)
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    def sample(self, obs: torch.Tensor, noise: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised ``(action, log_prob)`` for standard-normal ``noise`` of shape (B, A)."""
        mean, log_std = self(obs)
        u = mean + log_std.exp() * noise
        return torch.tanh(u), tanh_gaussian_log_prob(mean, log_std, u)
