"""Welford's running statistics against numpy; agent state semantics."""

import io

import numpy as np
import torch

from ablate_rl.techniques.normalize import ObsNormalizer


def test_streamed_uneven_batches_match_numpy():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.5, size=(1000, 4)) * np.array([1, 10, 0.1, 1])
    norm = ObsNormalizer(4)
    i = 0
    for size in [1, 7, 100, 3, 389, 500]:
        norm.update(torch.tensor(data[i : i + size]))
        i += size
    assert i == 1000
    np.testing.assert_allclose(norm.mean.numpy(), data.mean(0), rtol=1e-12)
    np.testing.assert_allclose(norm.var.numpy(), data.var(0), rtol=1e-10)
    x = torch.tensor(data[:5], dtype=torch.float32)
    expected = np.clip((data[:5] - data.mean(0)) / np.sqrt(data.var(0) + 1e-8), -10, 10)
    np.testing.assert_allclose(norm(x).numpy(), expected, rtol=1e-5, atol=1e-6)


def test_batch_update_equals_the_per_sample_recurrence():
    rng = np.random.default_rng(1)
    data = rng.normal(size=(50, 2))
    mu, m2 = np.zeros(2), np.zeros(2)
    for n, s in enumerate(data, start=1):  # Welford, one sample at a time
        prev = mu.copy()
        mu = mu + (s - mu) / n
        m2 = m2 + (s - prev) * (s - mu)
    norm = ObsNormalizer(2)
    norm.update(torch.tensor(data))
    np.testing.assert_allclose(norm.mean.numpy(), mu, rtol=1e-12)
    np.testing.assert_allclose(norm.var.numpy(), m2 / 50, rtol=1e-10)


def test_merge_of_two_streams():
    rng = np.random.default_rng(2)
    a, b = rng.normal(0, 1, (30, 3)), rng.normal(5, 3, (70, 3))
    na, nb = ObsNormalizer(3), ObsNormalizer(3)
    na.update(torch.tensor(a))
    nb.update(torch.tensor(b))
    na.merge(nb)
    both = np.concatenate([a, b])
    np.testing.assert_allclose(na.mean.numpy(), both.mean(0), rtol=1e-12)
    np.testing.assert_allclose(na.var.numpy(), both.var(0), rtol=1e-10)


def test_clip_and_frozen_forward():
    norm = ObsNormalizer(1, clip=2.0)
    norm.update(torch.tensor([[0.0], [2.0]]))  # mean 1, var 1
    before = norm.state_dict()
    out = norm(torch.tensor([[100.0], [1.0]]))
    np.testing.assert_allclose(out.numpy(), [[2.0], [0.0]], atol=1e-6)
    for k, v in norm.state_dict().items():  # forward never changes the statistics
        assert torch.equal(v, before[k])


def test_checkpoint_round_trip():
    norm = ObsNormalizer(3)
    norm.update(torch.randn(17, 3))
    buf = io.BytesIO()
    torch.save(norm.state_dict(), buf)
    buf.seek(0)
    other = ObsNormalizer(3)
    other.load_state_dict(torch.load(buf, weights_only=True))
    x = torch.randn(4, 3)
    assert torch.equal(norm(x), other(x)) and float(other.count) == 17


def test_sized_later_is_the_same_module():
    """As an ``observations`` stage: built from its config, sized by the agent."""
    late = ObsNormalizer(clip=2.0)
    late.size(3)
    assert {k: v.shape for k, v in late.state_dict().items()} == {
        k: v.shape for k, v in ObsNormalizer(3).state_dict().items()
    }
    x = torch.randn(5, 3)
    late.update(x)
    assert torch.equal(late.observations(x), late(x))
