"""The measured gripper opening as a training observation: its samples, and whether a
store's demonstrations move the gripper at all (what `--gripper-state auto` decides on)."""

import numpy as np

from trantac.data.windows import WindowDataset
from trantac.data.writer import EpisodeStore
from trantac.sensing.imu_model import IMUSpec

META = {"task": "usb", "object": "usb", "delta_mm": None, "direction": "none", "seed": 0,
        "success": True, "imu_scale": IMUSpec().scale, "imu_rate_hz": 1000.0}


def _store(tmp_path, openings):
    path = tmp_path / "g.zarr"
    t = np.arange(0, 1.0, 1e-3)
    with EpisodeStore(path, fsync=False) as store:
        with store.episode(META) as ep:
            for tip in ("left", "right"):
                ep.add_imu(tip, t, np.zeros((len(t), 6), np.int16))
            for k, g in enumerate(openings):
                ep.add_frame(0.1 + k / 24, ee_pos=[0, 0, 0], ee_quat=[1, 0, 0, 0], wrench=np.zeros(6),
                             gripper=g, action=np.zeros(10, np.float32))
    return path


def test_gripper_samples_follow_the_frames_and_enter_the_stats(tmp_path):
    openings = np.linspace(0.032, 0.0, 12)
    ds = WindowDataset(_store(tmp_path, openings), obs_horizon=2, images=False)
    s = ds[5]
    assert s["observation.state.gripper"].shape == (2, 1)
    np.testing.assert_allclose(s["observation.state.gripper"][:, 0], openings[4:6], rtol=1e-6)
    np.testing.assert_allclose(ds[0]["observation.state.gripper"][:, 0], openings[[0, 0]], rtol=1e-6)
    st = ds.stats()["observation.state.gripper"]
    assert st["min"].shape == (1,) and abs(st["max"][0] - 0.032) < 1e-7 and abs(st["min"][0]) < 1e-7


def test_gripper_moves_only_where_the_demonstrations_grasp(tmp_path):
    grasping = WindowDataset(_store(tmp_path / "a", [0.032] * 4 + [0.0] * 8), images=False)
    holding = WindowDataset(_store(tmp_path / "b", [0.0402, 0.0398] * 6), images=False)  # squeeze noise
    assert grasping.gripper_moves and not holding.gripper_moves
