"""Adam for PPO, TD3, SAC and CGP: torch's fused kernel, stepped without its per-call Python.

For PPO's small nets a large share of ``torch.optim.Adam(fused=True).step()`` is Python
around the kernel: ``_init_group``'s per-parameter loop, device/dtype regrouping and
profiler hooks, repeated on every minibatch (PPO takes 320 optimiser steps per 2048 env
steps; the measurements are in docs/performance.md, "LeanAdam"). ``LeanAdam`` keeps
torch's optimiser, its state and its ``state_dict`` unchanged and, once every stepped
parameter has state, issues the same two calls torch's fused path ends in
(``_foreach_add_`` on the step counts, then ``_fused_adam_``) on cached state lists. The
result is bit-identical to ``torch.optim.Adam(fused=True)`` (tests/test_optim.py);
anything the lean path does not cover (a closure, AMSGrad, ``maximize``, a tensor learning
rate, mixed devices or dtypes, a parameter without state yet) takes torch's own ``step``.
TRPO's value net keeps torch's foreach Adam: the fused kernel rounds differently, so
switching would change TRPO's results.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch


class LeanAdam(torch.optim.Adam):
    """``torch.optim.Adam(..., fused=True)`` with a lean ``step`` and ``zero_grad``."""

    def __init__(self, params: Iterable[torch.Tensor], lr: float, weight_decay: float = 0.0):
        self._state_lists: dict[tuple, tuple[list, list, list]] = {}
        super().__init__(params, lr=lr, weight_decay=weight_decay, fused=True)

    def add_param_group(self, param_group: dict) -> None:
        super().add_param_group(param_group)
        self._params = [p for g in self.param_groups for p in g["params"]]
        devices = {(p.device, p.dtype) for p in self._params}
        self._lean = len(devices) == 1 and all(
            not g["amsgrad"]
            and not g["maximize"]
            and not g["differentiable"]
            and not g["capturable"]
            and not g.get("decoupled_weight_decay", False)
            for g in self.param_groups
        )
        self._state_lists.clear()

    def zero_grad(self, set_to_none: bool = True) -> None:
        if not set_to_none:
            return super().zero_grad(set_to_none=False)
        for p in self._params:
            p.grad = None

    def load_state_dict(self, state_dict: dict) -> None:
        super().load_state_dict(state_dict)
        self._state_lists.clear()  # the state tensors were replaced

    @torch.no_grad()
    def step(self, closure=None):
        if closure is not None or not self._lean:
            return super().step(closure)
        work = []
        for i, group in enumerate(self.param_groups):
            params = [p for p in group["params"] if p.grad is not None]
            if not params:
                continue
            if isinstance(group["lr"], torch.Tensor):
                return super().step()
            key = (i, *map(id, params))
            lists = self._state_lists.get(key)
            if lists is None:
                states = [self.state.get(p) for p in params]
                if not all(states):  # first step of some parameter: torch creates its state
                    return super().step()
                lists = ([s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states], [s["step"] for s in states])
                self._state_lists[key] = lists
            work.append((group, params, lists))
        for group, params, (exp_avgs, exp_avg_sqs, steps) in work:
            beta1, beta2 = group["betas"]
            torch._foreach_add_(steps, 1)
            torch._fused_adam_(
                params,
                [p.grad for p in params],
                exp_avgs,
                exp_avg_sqs,
                [],
                steps,
                amsgrad=False,
                lr=group["lr"],
                beta1=beta1,
                beta2=beta2,
                weight_decay=group["weight_decay"],
                eps=group["eps"],
                maximize=False,
                grad_scale=None,
                found_inf=None,
            )
        return None


def adam(params: Iterable[torch.Tensor], lr: float, weight_decay: float = 0.0) -> torch.optim.Adam:
    """Fused Adam, stepped lean (``LeanAdam``); foreach Adam on torch < 2.4 (no fused CPU kernel)."""
    params = list(params)
    try:
        return LeanAdam(params, lr=lr, weight_decay=weight_decay)
    except RuntimeError:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, foreach=True)
