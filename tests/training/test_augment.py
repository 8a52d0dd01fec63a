"""IMU bias augmentation: each sample's windows get one constant offset per tip and
channel, reproducible per step, off by default."""

import pytest
import torch

from _policy_tiny import tiny_data, tiny_policy, tiny_train
from trantac.training import TrainConfig, Trainer


def _batches(tmp_path, std, step=3):
    tr = Trainer(tiny_policy("tactile"), tiny_train(steps=4, imu_bias_std=std, batch_size=16), tiny_data(32), tmp_path)
    raw = {k: v.clone() for k, v in tr.cache.batch(tr.sampler.indices(step)).items()}
    a, _, _ = tr._local_batch(step)
    b, _, _ = tr._local_batch(step)
    return raw, a, b


def test_bias_is_constant_per_window_reproducible_and_scaled(tmp_path):
    raw, a, b = _batches(tmp_path / "on", (0.1, 0.02))
    for key in ("observation.imu.left", "observation.imu.right"):
        torch.testing.assert_close(a[key], b[key])  # the same step draws the same biases
        d = (a[key] - raw[key]).double()  # (B, To, W, 6)
        torch.testing.assert_close(d, d[:, :1, :1, :].expand_as(d), atol=1e-5, rtol=0)  # one offset per window
        per = d[:, 0, 0, :]
        assert 0.03 < per[:, :3].std() < 0.2 and 0.006 < per[:, 3:].std() < 0.04
    left = (a["observation.imu.left"] - raw["observation.imu.left"])[:, 0, 0]
    right = (a["observation.imu.right"] - raw["observation.imu.right"])[:, 0, 0]
    assert not torch.allclose(left, right)  # each tip is its own chip
    torch.testing.assert_close(a["action"], raw["action"])  # nothing else is touched


def test_no_bias_by_default_and_bad_values_refused(tmp_path):
    raw, a, _ = _batches(tmp_path / "off", (0.0, 0.0))
    torch.testing.assert_close(a["observation.imu.left"], raw["observation.imu.left"])
    with pytest.raises(ValueError, match="imu_bias_std"):
        TrainConfig(imu_bias_std=(-1.0, 0.0))


def test_gain_scales_both_tips_of_a_sample_alike_within_the_range(tmp_path):
    tr = Trainer(tiny_policy("tactile"), tiny_train(steps=4, imu_gain_range=(0.5, 2.0), batch_size=16),
                 tiny_data(32), tmp_path)
    raw = {k: v.clone() for k, v in tr.cache.batch(tr.sampler.indices(1)).items()}
    a, _, _ = tr._local_batch(1)
    gains = []
    for key in ("observation.imu.left", "observation.imu.right"):
        ratio = a[key].double() / raw[key].double()
        g = ratio[:, 0, 0, 0]
        torch.testing.assert_close(ratio, g[:, None, None, None].expand_as(ratio), atol=1e-4, rtol=1e-4)
        gains.append(g)
    torch.testing.assert_close(gains[0], gains[1])  # one gain per sample, both tips
    assert gains[0].min() >= 0.5 - 1e-6 and gains[0].max() <= 2.0 + 1e-6 and gains[0].std() > 0.1
    torch.testing.assert_close(a["action"], raw["action"])
    with pytest.raises(ValueError, match="imu_gain_range"):
        TrainConfig(imu_gain_range=(2.0, 1.0))


def test_imu_dropout_zeroes_both_tips_of_some_samples_and_nothing_else(tmp_path):
    tr = Trainer(tiny_policy("tactile"), tiny_train(steps=4, imu_dropout=0.5, batch_size=64), tiny_data(64), tmp_path)
    raw = {k: v.clone() for k, v in tr.cache.batch(tr.sampler.indices(2)).items()}
    a, _, _ = tr._local_batch(2)
    b, _, _ = tr._local_batch(2)
    left, right = a["observation.imu.left"], a["observation.imu.right"]
    dropped = (left == 0).flatten(1).all(1)
    assert 16 < int(dropped.sum()) < 48  # about half of 64
    assert torch.equal(dropped, (right == 0).flatten(1).all(1))  # both tips of a sample, together
    torch.testing.assert_close(left[~dropped], raw["observation.imu.left"][~dropped])  # the rest as they were
    torch.testing.assert_close(b["observation.imu.left"], left)  # the same step drops the same samples
    torch.testing.assert_close(a["action"], raw["action"])
    with pytest.raises(ValueError, match="imu_dropout"):
        TrainConfig(imu_dropout=1.0)
    with pytest.raises(ValueError, match="reads none"):
        Trainer(tiny_policy("vision"), tiny_train(steps=4, imu_dropout=0.5), tiny_data(8), tmp_path / "v")
