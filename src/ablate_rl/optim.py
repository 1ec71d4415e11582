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

``_fused_adam_`` is private: a torch without it, or with another call form, is found at
construction by one probe step per device and dtype (``kernel_problem``). ``LeanAdam`` is
then ``torch.optim.Adam(foreach=True)`` with the same hyperparameters, said once in a warning.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Iterable

import torch


def _fused_step(params, grads, exp_avgs, exp_avg_sqs, steps, *, lr, betas, weight_decay, eps) -> None:
    """The call torch's fused Adam ends in (``torch.optim.adam._fused_adam``), without AMSGrad or AMP."""
    torch._fused_adam_(
        params,
        grads,
        exp_avgs,
        exp_avg_sqs,
        [],
        steps,
        amsgrad=False,
        lr=lr,
        beta1=betas[0],
        beta2=betas[1],
        weight_decay=weight_decay,
        eps=eps,
        maximize=False,
        grad_scale=None,
        found_inf=None,
    )


@functools.cache
def kernel_problem(device: torch.device, dtype: torch.dtype) -> str | None:
    """Why ``_fused_step`` does not give Adam's first step on ``device``/``dtype``, or ``None``;
    a problem is also said in a warning (once: the answer is cached)."""
    problem = _probe(device, dtype)
    if problem:
        warnings.warn(
            f"LeanAdam: torch {torch.__version__}'s private torch._fused_adam_ does not work on {device} "
            f"{dtype} ({problem}); using torch.optim.Adam(foreach=True) with the same settings",
            RuntimeWarning,
            stacklevel=3,
        )
    return problem


def _probe(device: torch.device, dtype: torch.dtype) -> str | None:
    """One step of one element from zero with gradient 1, against the closed form: ``exp_avg = 1 - beta1``,
    ``exp_avg_sq = 1 - beta2`` and, bias-corrected, ``param = -lr / (1 + eps)``."""
    lr, betas, eps = 0.5, (0.9, 0.999), 1e-8
    param, exp_avg, exp_avg_sq = (torch.zeros(1, device=device, dtype=dtype) for _ in range(3))
    step = torch.ones((), device=device, dtype=torch.float32)  # the count after _foreach_add_, as torch keeps it
    try:
        _fused_step(
            [param],
            [torch.ones_like(param)],
            [exp_avg],
            [exp_avg_sq],
            [step],
            lr=lr,
            betas=betas,
            weight_decay=0.0,
            eps=eps,
        )
    except Exception as error:  # missing (AttributeError), another call form (TypeError), no kernel (RuntimeError)
        return f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
    closed_form = {"param": -lr / (1 + eps), "exp_avg": 1 - betas[0], "exp_avg_sq": 1 - betas[1]}
    got = {"param": param, "exp_avg": exp_avg, "exp_avg_sq": exp_avg_sq}
    wrong = [
        k for k, v in closed_form.items() if not torch.allclose(got[k].float().cpu(), torch.tensor([v]), rtol=1e-2)
    ]
    return f"one probe step gives another {', '.join(wrong)} than Adam's" if wrong else None


class LeanAdam(torch.optim.Adam):
    """``torch.optim.Adam(..., fused=True)`` with a lean ``step`` and ``zero_grad``; foreach Adam
    where the private kernel fails its probe (``kernel_problem``)."""

    def __init__(self, params: Iterable[torch.Tensor], lr: float, weight_decay: float = 0.0):
        params = list(params)
        self._state_lists: dict[tuple, tuple[list, list, list]] = {}
        # read by add_param_group, which torch's __init__ calls
        self._kernel = all(kernel_problem(p.device, p.dtype) is None for p in params)
        self._flags = {"fused": True, "foreach": None} if self._kernel else {"fused": None, "foreach": True}
        super().__init__(
            params, lr=lr, weight_decay=weight_decay, fused=self._flags["fused"], foreach=self._flags["foreach"]
        )

    def add_param_group(self, param_group: dict) -> None:
        super().add_param_group(param_group)
        self._params = [p for g in self.param_groups for p in g["params"]]
        devices = {(p.device, p.dtype) for p in self._params}
        self._lean = (
            self._kernel
            and len(devices) == 1
            and all(
                not g["amsgrad"]
                and not g["maximize"]
                and not g["differentiable"]
                and not g["capturable"]
                and not g.get("decoupled_weight_decay", False)
                for g in self.param_groups
            )
        )
        self._state_lists.clear()

    def zero_grad(self, set_to_none: bool = True) -> None:
        if not set_to_none:
            return super().zero_grad(set_to_none=False)
        for p in self._params:
            p.grad = None

    def load_state_dict(self, state_dict: dict) -> None:
        super().load_state_dict(state_dict)
        for group in self.param_groups:  # the saved groups' flags are the saving process's kernel's
            group.update(self._flags)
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
            torch._foreach_add_(steps, 1)
            _fused_step(
                params,
                [p.grad for p in params],
                exp_avgs,
                exp_avg_sqs,
                steps,
                lr=group["lr"],
                betas=group["betas"],
                weight_decay=group["weight_decay"],
                eps=group["eps"],
            )
        return None


def adam(params: Iterable[torch.Tensor], lr: float, weight_decay: float = 0.0) -> torch.optim.Adam:
    """Fused Adam, stepped lean (``LeanAdam``, itself foreach Adam where the private kernel fails its
    probe, as on torch < 2.4 on CPU); foreach Adam where torch's fused Adam refuses the parameters."""
    params = list(params)
    try:
        return LeanAdam(params, lr=lr, weight_decay=weight_decay)
    except RuntimeError:
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, foreach=True)
