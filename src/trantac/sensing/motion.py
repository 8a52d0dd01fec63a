"""The hand's own acceleration in the tips' accelerometers, and its removal.

An accelerometer reads specific force: its mount's acceleration minus gravity. The tips
move with the hand, so in free air their readings carry the hand's own acceleration. In
Experiment 1's demonstrations the carry accelerates at up to 0.3 m/s^2 along gripper y,
and the tips' specific force follows it (correlation 0.83-0.85, slope 0.97-0.98 on usb and
key: experiments/tip_motion.py): as large as a touch's tilt (0.05-0.2 m/s^2). A policy whose pose
conditioning hides its lateral motion (PolicyConfig.lateral_history) can still read that
motion there, and continue it.

The removal estimates the hand's acceleration causally from the end-effector poses at the
frame rate (a backward second difference: at run time no later pose exists), rotates it
into each chip's axes, and subtracts it from the accelerometer channels of the samples of
the frame it belongs to. A window of W samples is cut into frames of IMU_WINDOW samples
counted back from its newest sample, in training as at run time, so that both paths give
the policy the same numbers. The gyroscope channels are left as they are.
"""

from __future__ import annotations

import numpy as np

from trantac.sensing.mounting import chip_frame
from trantac.sensing.timing import FRAME_RATE_HZ, IMU_WINDOW

FRAME_DT = 1.0 / FRAME_RATE_HZ


def hand_accelerations(pos: np.ndarray, rot: np.ndarray, dt: float = FRAME_DT) -> np.ndarray:
    """(T, 3) positions (m) and (T, 3, 3) rotations (gripper to world) of consecutive
    frames -> (T, 3) the hand's acceleration (m/s^2) in the gripper frame at each frame,
    from that frame and the two before it, the hand taken to have stood still at its first
    pose before the first frame (as PolicyRunner's history starts)."""
    pos = np.asarray(pos, dtype=np.float64)
    rot = np.asarray(rot, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3 or len(pos) < 1 or rot.shape != (len(pos), 3, 3):
        raise ValueError(f"need (T, 3) positions and (T, 3, 3) rotations, got {pos.shape} and {rot.shape}")
    p = np.concatenate([pos[:1], pos[:1], pos])
    acc = (p[2:] - 2 * p[1:-1] + p[:-2]) / (dt * dt)
    return np.einsum("tji,tj->ti", rot, acc)  # R^T a: world -> gripper frame


def pose_accelerations(pose9: np.ndarray) -> np.ndarray:
    """(T, 9) observed poses (position + rot6d, float32 as the policy sees them) ->
    (T, 3) hand_accelerations in the gripper frame: the one estimate the training windows
    and PolicyRunner both use."""
    from trantac.geometry import rot6d_to_mat

    p = np.asarray(pose9, dtype=np.float64)
    return hand_accelerations(p[:, :3], rot6d_to_mat(p[:, 3:9]))


def in_chip_axes(acc_gripper: np.ndarray, tip: str) -> np.ndarray:
    """(..., 3) vectors in the gripper frame -> the same in `tip`'s chip axes."""
    return np.asarray(acc_gripper, dtype=np.float64) @ chip_frame(tip)  # (R^T v)^T = v^T R


def frame_of_samples(window: int) -> np.ndarray:
    """(W,) how many frames back from the newest each sample of a W-sample window lies
    (0 for the newest IMU_WINDOW samples, 1 for the IMU_WINDOW before them, ...)."""
    return (np.arange(window)[::-1] // IMU_WINDOW).astype(np.int64)


def remove_hand_motion(window: np.ndarray, acc_gripper: np.ndarray, tip: str) -> np.ndarray:
    """(..., W, 6) IMU windows (SI) and (..., F, 3) the hand's accelerations at the
    window's frames, oldest first, the last one the window's newest frame -> the windows
    with each sample's frame's acceleration (chip axes) taken off its accelerometer
    channels. Frames further back than F use the oldest given."""
    window = np.asarray(window, dtype=np.float32)
    acc = in_chip_axes(acc_gripper, tip).astype(np.float32)  # (..., F, 3)
    back = np.minimum(frame_of_samples(window.shape[-2]), acc.shape[-2] - 1)
    out = window.copy()
    out[..., :3] -= acc[..., acc.shape[-2] - 1 - back, :]
    return out


def frames_per_window(window: int) -> int:
    """How many frames a W-sample window reaches over."""
    return int(-(-window // IMU_WINDOW))


__all__ = ["FRAME_DT", "hand_accelerations", "pose_accelerations", "in_chip_axes", "frame_of_samples",
           "remove_hand_motion", "frames_per_window"]
