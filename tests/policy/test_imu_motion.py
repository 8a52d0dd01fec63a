"""The hand's own acceleration taken off the tips' accelerometers (PolicyConfig.
imu_motion_removal): the estimate, its removal, and the training windows and the runtime
giving the policy the same numbers."""

import numpy as np
import pytest

from _policy_helpers import tiny_config
from trantac import geometry as geo
from trantac.data.synthetic_episodes import SynthConfig, write_synthetic
from trantac.data.windows import WindowDataset
from trantac.data.writer import EpisodeStore
from trantac.policy import DiffusionPolicy, PolicyRunner
from trantac.sensing.motion import FRAME_DT, hand_accelerations, in_chip_axes, remove_hand_motion
from trantac.sensing.timing import IMU_WINDOW

L, R = "observation.imu.left", "observation.imu.right"
POSE = "observation.state.ee_pose"


def test_a_constant_acceleration_is_found_in_the_gripper_frame():
    a_world = np.array([0.0, 0.3, -0.1])
    t = np.arange(10) * FRAME_DT
    pos = 0.5 * a_world * t[:, None] ** 2 + np.array([0.1, -0.05, 0.2])
    rot = np.repeat(geo.quat_to_mat(geo.axis_angle_to_quat((0, 0, 1), 0.7))[None], 10, axis=0)
    acc = hand_accelerations(pos, rot)
    np.testing.assert_allclose(acc[2:], np.tile(rot[0].T @ a_world, (8, 1)), atol=1e-9)
    np.testing.assert_allclose(acc[0], 0.0, atol=1e-12)  # still before the first frame
    with pytest.raises(ValueError, match="positions"):
        hand_accelerations(pos[:, :2], rot)


def test_removal_takes_each_frames_acceleration_off_its_samples_only():
    W = 2 * IMU_WINDOW + 10  # the oldest 10 samples lie a third frame back
    acc = np.array([[0.0, 0.1, 0.0], [0.0, 0.2, 0.0], [0.05, -0.3, 0.0]])  # oldest first
    for tip in ("left", "right"):
        window = np.zeros((W, 6), np.float32)
        window[:, 3:] = 0.01  # the gyroscope stays as it is
        window[-IMU_WINDOW:, :3] = in_chip_axes(acc[2], tip)
        window[-2 * IMU_WINDOW:-IMU_WINDOW, :3] = in_chip_axes(acc[1], tip)
        window[:10, :3] = in_chip_axes(acc[0], tip)
        out = remove_hand_motion(window, acc, tip)
        np.testing.assert_allclose(out[:, :3], 0.0, atol=1e-7)
        np.testing.assert_allclose(out[:, 3:], 0.01)
    # a gripper-y acceleration shows on each chip's z with the tips' opposite signs
    assert in_chip_axes([0, 1, 0], "left")[2] == -in_chip_axes([0, 1, 0], "right")[2] != 0


def _moving_store(tmp_path):
    """Synthetic episodes: their hand wanders (0.1 mm steps a frame), so that the removal
    has something to remove."""
    path = tmp_path / "s.zarr"
    with EpisodeStore(path, fsync=False) as st:
        for seed in (0, 1):
            write_synthetic(st, seed, SynthConfig(duration_s=1.0, image_hw=None))
    return path


def test_training_windows_and_the_runner_agree(tmp_path):
    path = _moving_store(tmp_path)
    W = 2 * IMU_WINDOW
    cfg = tiny_config("tactile", imu_window=W, imu_tare=40, imu_motion_removal=True)
    removed = WindowDataset.for_policy(path, cfg, images=False)
    raw = WindowDataset(path, obs_horizon=1, action_horizon=4, imu_window=W, images=False)
    assert removed.imu_motion_removal
    pol = DiffusionPolicy(cfg)
    pol.normalizer.fit(removed.stats())
    runner = PolicyRunner(pol, num_inference_steps=2, fast=False)
    ep = removed.episodes[0]
    runner.reset()
    largest = 0.0
    for k in range(len(ep.frame_t)):
        r = raw[k]
        runner.observe({L: r[L][0], R: r[R][0], POSE: r[POSE][0]})
        want = removed[k]
        for key in (L, R):
            np.testing.assert_allclose(runner.batch()[key][0, -1].numpy(), want[key][-1], atol=2e-5)
        largest = max(largest, float(np.abs(ep.hand_acc[k]).max()))
    assert largest > 1e-3, "the synthetic hand should accelerate"


def test_a_zeroed_window_stays_zero():
    """The no-touch control zeroes the IMU readings: no motion is put into them."""
    cfg = tiny_config("tactile", imu_window=IMU_WINDOW, imu_tare=40, imu_motion_removal=True)
    pol = DiffusionPolicy(cfg)
    from trantac.training.synthetic_windows import SyntheticWindowDataset

    pol.normalizer.fit(SyntheticWindowDataset(8, image_shape=(3, 32, 32), imu_window=IMU_WINDOW).stats())
    runner = PolicyRunner(pol, num_inference_steps=2, fast=False)
    zero = np.zeros((IMU_WINDOW, 6), np.float32)
    for k in range(4):
        pose = np.r_[0.0, 0.01 * k * k, 0.1, 1, 0, 0, 0, 1, 0].astype(np.float32)  # accelerating in y
        runner.observe({L: zero, R: zero, POSE: pose})
    np.testing.assert_allclose(runner.batch()[L].numpy(), 0.0)
