"""Helpers for the policy tests: tiny configs and synthetic batches (not in conftest.py,
whose module name every test directory shares)."""

from __future__ import annotations

import torch

from trantac.policy import make_config

torch.set_num_threads(1)

TINY = dict(down_dims=(16, 32), n_groups=4, step_embed_dim=16, imu_dim=16, imu_heads=2, imu_ff=32,
            imu_layers=1, imu_patch=8, vision_dim=16, vision_width=8, force_dim=16, fusion_dim=16,
            fusion_heads=2, obs_feature_dim=32, image_shape=(3, 32, 32),
            # These tests (and the golden values) exercise the machinery in the original world
            # frame with one-frame IMU windows; the presets' frames are tested in
            # test_action_frames.py.
            ee_frame=False, incremental_position=False, relative_rotation=False, lateral_history=True,
            imu_window=146, imu_tare=0, touch_aux_weight=0.0)


def tiny_config(variant: str = "trantac", **kw):
    return make_config(variant, "cpu", **{**TINY, **kw})


def fake_obs(cfg, b: int = 2, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    to = cfg.obs_horizon
    return {
        "observation.imu.left": torch.randn(b, to, cfg.imu_window, 6, generator=g),
        "observation.imu.right": torch.randn(b, to, cfg.imu_window, 6, generator=g),
        "observation.image.wrist": torch.rand(b, to, *cfg.image_shape, generator=g),
        "observation.state.ee_pose": torch.randn(b, to, 9, generator=g),
        "observation.state.wrench": torch.randn(b, to, 6, generator=g),
        "action": torch.randn(b, cfg.action_horizon, cfg.action_dim, generator=g),
    }
