"""Each adaptive technique against a hand-computed case."""

import math

import numpy as np
import pytest
import torch

from ablate_rl.techniques import adaptive


def test_linear_lr_end_points_and_midpoint():
    s = adaptive.LinearLR().learning_rate
    assert s(3e-4, 0.0) == 3e-4 and s(3e-4, 1.0) == 0.0 and s(3e-4, 0.5) == pytest.approx(1.5e-4)
    assert s(3e-4, 1.7) == 0.0 and s(3e-4, -1) == 3e-4  # clamped
    assert adaptive.LinearLR(final_fraction=0.1).learning_rate(1.0, 1.0) == pytest.approx(0.1)


def test_advantage_norm():
    adv = torch.tensor([1.0, 2.0, 3.0, 6.0], dtype=torch.float64)
    out = adaptive.AdvantageNorm(eps=0.0).advantages(adv)
    np.testing.assert_allclose(out.numpy(), (adv.numpy() - 3.0) / np.std(adv.numpy(), ddof=1))


def test_grad_clip_returns_norm_before_clipping_and_clips_to_max_norm():
    a, b = torch.zeros(2, requires_grad=True), torch.zeros(1, requires_grad=True)
    a.grad, b.grad = torch.tensor([3.0, 0.0]), torch.tensor([4.0])  # global norm 5
    assert adaptive.GradClip(0.5).gradients([a, b]) == pytest.approx(5.0)
    total = math.sqrt(float(a.grad.pow(2).sum() + b.grad.pow(2).sum()))
    assert total == pytest.approx(0.5, rel=1e-5)
    np.testing.assert_allclose(a.grad.numpy(), [0.3, 0.0], rtol=1e-5)
    a.grad = torch.tensor([3.0, 0.0])
    b.grad = torch.tensor([4.0])
    assert float(adaptive.global_grad_norm([a, b])) == pytest.approx(5.0)  # what an agent without it logs
    np.testing.assert_allclose(a.grad.numpy(), [3.0, 0.0])  # untouched


def test_kl_stop_and_kl_cutoff_differ_on_a_scripted_kl_sequence():
    kls = [0.0, 0.004, 0.012, 0.008, 0.03]
    stop = adaptive.KLStop(0.01)
    assert [stop.stops(k) for k in kls] == [False, False, True, False, True]
    first_stop = next(i for i, k in enumerate(kls) if stop.stops(k))
    assert first_stop == 2  # KL-stopping leaves the batch here for good
    cut = adaptive.KLCutoff(0.01, 100.0)
    penalties = [float(cut.penalty(torch.tensor(k))) for k in kls]
    assert penalties == pytest.approx([0, 0, 100 * 0.002**2, 0, 100 * 0.02**2])
    # KL-cutoff keeps optimising: its penalty is finite and pulls KL down (positive slope)
    k = torch.tensor(0.03, requires_grad=True)
    cut.penalty(k).backward()
    assert k.grad == pytest.approx(2 * 100 * 0.02)


def test_kl_stop_checks_the_whole_batch_every_n_policy_steps_or_never():
    every3 = adaptive.KLStop(0.01, "batch", check_every=3)
    assert [s for s in range(10) if every3.due(s)] == [3, 6, 9]  # never before the first step
    assert [s for s in range(4) if adaptive.KLStop(0.01).due(s)] == [1, 2, 3]
    assert not any(adaptive.KLStop(0.01, "minibatch").due(s) for s in range(10))
    spinning_up = adaptive.KLStop(0.01, margin=1.5)
    assert not spinning_up.stops(0.0149) and spinning_up.stops(0.0151)
    with pytest.raises(ValueError, match="epoch"):
        adaptive.KLStop(0.01, "epoch")


def test_kl_cutoff_is_continuous_with_zero_slope_at_the_threshold():
    cut = adaptive.KLCutoff(0.01, 100.0)
    for k in (0.01 - 1e-9, 0.01, 0.01 + 1e-9):
        t = torch.tensor(k, dtype=torch.float64, requires_grad=True)
        value = cut.penalty(t)
        value.backward()
        assert abs(float(value.detach())) < 1e-12 and abs(float(t.grad)) < 1e-6


def test_approx_kl_is_the_papers_estimator():
    old, new = torch.tensor([-1.0, -2.0]), torch.tensor([-1.5, -1.0])
    assert float(adaptive.approx_kl(old, new)) == pytest.approx(((-1 + 1.5) + (-2 + 1)) / 2)
