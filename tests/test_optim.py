"""LeanAdam against torch's own fused Adam: the same bits, step after step."""

import copy
import warnings

import pytest
import torch

from ablate_rl import optim
from ablate_rl.optim import LeanAdam, adam


def _nets(seed: int):
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(5, 16), torch.nn.Tanh(), torch.nn.Linear(16, 3))


def _grads(net, step: int, skip_first_layer: bool):
    g = torch.Generator().manual_seed(100 + step)
    for i, p in enumerate(net.parameters()):
        p.grad = None if (skip_first_layer and i < 2) else torch.randn(p.shape, generator=g)


@pytest.mark.parametrize("weight_decay", [0.0, 0.1])
def test_lean_adam_is_bit_identical_to_torch_fused_adam(weight_decay):
    ref_net, lean_net = _nets(0), _nets(0)
    ref = torch.optim.Adam(ref_net.parameters(), lr=1e-2, weight_decay=weight_decay, fused=True)
    lean = LeanAdam(lean_net.parameters(), lr=1e-2, weight_decay=weight_decay)
    for step in range(12):
        skip = step in (0, 4, 5)  # a subset without gradients, also on the very first step
        for net in (ref_net, lean_net):
            _grads(net, step, skip)
        if step == 7:  # a schedule changes the rate between steps
            for opt in (ref, lean):
                opt.param_groups[0]["lr"] = 3e-3
        ref.step()
        lean.step()
        for a, b in zip(ref_net.parameters(), lean_net.parameters()):
            assert torch.equal(a, b)
    for s_ref, s_lean in zip(ref.state.values(), lean.state.values()):
        for k in ("exp_avg", "exp_avg_sq", "step"):
            assert torch.equal(s_ref[k], s_lean[k])


def test_lean_adam_resumes_from_a_state_dict_like_torch():
    ref_net, lean_net = _nets(1), _nets(1)
    ref = torch.optim.Adam(ref_net.parameters(), lr=1e-2, fused=True)
    lean = LeanAdam(lean_net.parameters(), lr=1e-2)
    for step in range(3):
        for net in (ref_net, lean_net):
            _grads(net, step, False)
        ref.step()
        lean.step()
    # a fresh optimiser loads the saved state (a resumed run), then both go on
    saved = copy.deepcopy(lean.state_dict())
    lean = LeanAdam(lean_net.parameters(), lr=1e-2)
    lean.load_state_dict(saved)
    for step in range(3, 6):
        for net in (ref_net, lean_net):
            _grads(net, step, False)
        ref.step()
        lean.step()
    for a, b in zip(ref_net.parameters(), lean_net.parameters()):
        assert torch.equal(a, b)


def test_lean_adam_zero_grad_clears_every_gradient():
    net = _nets(2)
    opt = adam(net.parameters(), lr=1e-3)
    _grads(net, 0, False)
    opt.zero_grad()
    assert all(p.grad is None for p in net.parameters())
    _grads(net, 0, False)
    opt.zero_grad(set_to_none=False)
    assert all(torch.count_nonzero(p.grad) == 0 for p in net.parameters())


def test_lean_adam_takes_torchs_path_for_what_it_does_not_cover():
    net = _nets(3)
    opt = LeanAdam(net.parameters(), lr=1e-3)
    _grads(net, 0, False)
    loss_calls = []
    opt.step(closure=lambda: loss_calls.append(1) or torch.zeros(()))
    assert loss_calls == [1]  # the closure ran: torch's own step


def test_lean_adam_skips_torchs_step_once_state_exists(monkeypatch):
    net = _nets(4)
    opt = LeanAdam(net.parameters(), lr=1e-3)
    _grads(net, 0, False)
    opt.step()  # creates the state through torch's own step

    def forbidden(*args, **kwargs):
        raise AssertionError("torch's Adam.step ran")

    monkeypatch.setattr(torch.optim.Adam, "step", forbidden)
    before = [p.detach().clone() for p in net.parameters()]
    _grads(net, 1, False)
    opt.step()
    assert all(not torch.equal(a, p) for a, p in zip(before, net.parameters()))


def test_lean_adam_covers_a_param_group_added_later():
    ref_net, lean_net = _nets(5), _nets(5)
    ref_params, lean_params = list(ref_net.parameters()), list(lean_net.parameters())
    ref = torch.optim.Adam(ref_params[:2], lr=1e-2, fused=True)
    lean = LeanAdam(lean_params[:2], lr=1e-2)
    ref.add_param_group({"params": ref_params[2:], "lr": 3e-3})
    lean.add_param_group({"params": lean_params[2:], "lr": 3e-3})
    for step in range(4):
        for net in (ref_net, lean_net):
            _grads(net, step, False)
        ref.step()
        lean.step()
    for a, b in zip(ref_params, lean_params):
        assert torch.equal(a, b)
    lean.zero_grad()
    assert all(p.grad is None for p in lean_params)


def _no_kernel(monkeypatch):
    monkeypatch.delattr(torch, "_fused_adam_")


def _another_call_form(monkeypatch):
    def _fused_adam_(params, grads, exp_avgs, exp_avg_sqs, state_steps, lr, beta1, beta2):  # a future torch's form
        raise AssertionError("not reached: the keywords do not match")

    monkeypatch.setattr(torch, "_fused_adam_", _fused_adam_)


def _a_kernel_that_does_nothing(monkeypatch):
    monkeypatch.setattr(torch, "_fused_adam_", lambda *args, **kwargs: None)


@pytest.fixture
def fresh_probe():
    optim.kernel_problem.cache_clear()
    yield
    optim.kernel_problem.cache_clear()  # the next test probes the real kernel again


@pytest.mark.parametrize("break_kernel", [_no_kernel, _another_call_form, _a_kernel_that_does_nothing])
def test_lean_adam_falls_back_to_torch_adam_when_the_private_kernel_fails_its_probe(
    fresh_probe, monkeypatch, break_kernel
):
    break_kernel(monkeypatch)
    ref_net, lean_net = _nets(6), _nets(6)
    ref = torch.optim.Adam(ref_net.parameters(), lr=1e-2, weight_decay=0.1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lean = adam(lean_net.parameters(), lr=1e-2, weight_decay=0.1)
        LeanAdam(_nets(7).parameters(), lr=1e-3)  # the probe ran once: no second warning
    expected = f"LeanAdam: torch {torch.__version__}'s private torch._fused_adam_ does not work on cpu torch.float32"
    assert [str(w.message).split(" (")[0] for w in caught] == [expected]
    assert isinstance(lean, LeanAdam) and lean.param_groups[0]["foreach"] and not lean.param_groups[0]["fused"]
    assert lean.param_groups[0]["lr"] == 1e-2 and lean.param_groups[0]["weight_decay"] == 0.1
    for step in range(3):
        for net in (ref_net, lean_net):
            _grads(net, step, skip_first_layer=step == 0)
        ref.step()
        lean.step()
    # resumed from its state_dict, then on
    saved = copy.deepcopy(lean.state_dict())
    lean = LeanAdam(lean_net.parameters(), lr=1e-2, weight_decay=0.1)
    lean.load_state_dict(saved)
    assert lean.state_dict()["state"].keys() == saved["state"].keys()
    _step_both((ref_net, lean_net), (ref, lean), range(3, 6))
    for a, b in zip(ref_net.parameters(), lean_net.parameters()):
        torch.testing.assert_close(a, b)


def _step_both(nets, optimisers, steps) -> None:
    """The same gradients into each net, then a step of each optimiser, for every step."""
    for step in steps:
        for net in nets:
            _grads(net, step, False)
        for optimiser in optimisers:
            optimiser.step()


def test_a_state_saved_with_the_kernel_resumes_without_it(fresh_probe, monkeypatch):
    """A checkpoint of the fused path loads into the fallback (a run resumed under another torch)."""
    ref_net, net = _nets(8), _nets(8)
    ref = torch.optim.Adam(ref_net.parameters(), lr=1e-2)
    lean = LeanAdam(net.parameters(), lr=1e-2)
    _step_both((ref_net, net), (ref, lean), range(3))
    saved = copy.deepcopy(lean.state_dict())
    _no_kernel(monkeypatch)
    optim.kernel_problem.cache_clear()  # another process: it probes anew
    with pytest.warns(RuntimeWarning, match="does not work on cpu"):
        resumed = LeanAdam(net.parameters(), lr=1e-2)
    resumed.load_state_dict(saved)
    assert resumed.param_groups[0]["foreach"] and not resumed.param_groups[0]["fused"]  # not the saved flags
    _step_both((ref_net, net), (ref, resumed), range(3, 6))
    for a, b in zip(ref_net.parameters(), net.parameters()):
        torch.testing.assert_close(a, b)


def test_the_probe_passes_on_this_torch():
    """The locked torch has the kernel: runs take the lean fused path (bit-identical, tests above)."""
    assert optim.kernel_problem(torch.device("cpu"), torch.float32) is None
    assert LeanAdam(_nets(9).parameters(), lr=1e-3)._lean
