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
