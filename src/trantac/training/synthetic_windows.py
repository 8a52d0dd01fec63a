"""A small synthetic dataset with the WindowDataset contract, for tests and benchmarks.

It is not a stand-in for demonstrations: it exists so that the trainer, the DDP path and
the benchmark can run without a recorded store, and so that a test can check that a
policy learns the one thing this project needs it to learn: the direction of a
correction from a short IMU transient. Each sample's IMU windows carry a 20 ms
transient (a damped oscillation) whose sign on the x channels says the direction;
the action chunk moves the end effector 1 mm the other way.
"""

from __future__ import annotations

import numpy as np

from trantac.policy.config import GRIPPER_KEY, IMAGE_KEY, IMU_KEYS, POSE_KEY, WRENCH_KEY
from trantac.sensing.timing import IMU_RATE_HZ, IMU_WINDOW


class SyntheticWindowDataset:
    """`len()`, `ds[i] -> dict` with the contract keys (no batch dim), `stats()`."""

    def __init__(self, n: int = 64, obs_horizon: int = 2, action_horizon: int = 16,
                 imu_window: int = IMU_WINDOW, image_shape: tuple[int, int, int] = (3, 32, 32),
                 seed: int = 0, nan_at: int | None = None) -> None:
        """nan_at: index of one sample whose left IMU window is NaN (to test the NaN stop)."""
        if n < 1:
            raise ValueError("n must be >= 1")
        self.n, self.to, self.ta, self.w = n, obs_horizon, action_horizon, imu_window
        self.image_shape = tuple(image_shape)
        self.seed, self.nan_at = seed, nan_at
        self._stats: dict | None = None

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        if not 0 <= i < self.n:
            raise IndexError(i)
        rng = np.random.default_rng([self.seed, i])
        direction = 1.0 if i % 2 == 0 else -1.0  # which side the object touched
        t = np.arange(self.w) / IMU_RATE_HZ
        # transient in the last frame's window: onset within the newest ~20 ms
        onset = rng.uniform(0.0, 0.015)
        tt = np.clip(t - (t[-1] - 0.02 - onset), 0.0, None)
        burst = np.where(tt > 0, np.sin(2 * np.pi * 300.0 * tt) * np.exp(-tt / 0.005), 0.0)
        imu = {}
        for k, tip_sign in zip(IMU_KEYS, (1.0, -1.0)):
            x = rng.normal(0.0, 0.02, (self.to, self.w, 6))
            x[..., 2] += 9.81
            x[-1, :, 0] += 3.0 * direction * burst  # m/s^2
            x[-1, :, 4] += 0.5 * direction * tip_sign * burst  # rad/s
            imu[k] = x.astype(np.float32)
        if self.nan_at == i:
            imu[IMU_KEYS[0]][:] = np.nan
        pos = np.array([0.0, 0.0, 0.1]) + rng.normal(0, 0.01, 3)
        rot6d = np.array([1, 0, 0, 0, 1, 0], np.float64)
        pose = np.tile(np.concatenate([pos, rot6d]), (self.to, 1))
        steps = np.minimum(np.arange(self.ta), 8) / 8.0
        target = pos[None] + np.outer(steps, [-direction * 1e-3, 0.0, -2e-3])
        action = np.concatenate([target, np.tile(rot6d, (self.ta, 1)), np.full((self.ta, 1), 0.02)], 1)
        img = rng.uniform(0, 1, (self.to, *self.image_shape))
        return {
            **imu,
            IMAGE_KEY: img.astype(np.float32),
            POSE_KEY: pose.astype(np.float32),
            WRENCH_KEY: rng.normal(0, 0.1, (self.to, 6)).astype(np.float32),
            GRIPPER_KEY: np.full((self.to, 1), 0.02, np.float32),
            "action": action.astype(np.float32),
            "action_is_pad": np.zeros(self.ta, bool),
        }

    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        if self._stats is None:
            items = [self[i] for i in range(self.n) if i != self.nan_at]
            out = {}
            for key in (*IMU_KEYS, POSE_KEY, WRENCH_KEY, GRIPPER_KEY, "action"):
                v = np.stack([it[key] for it in items]).astype(np.float64)
                v = v.reshape(-1, v.shape[-1])
                out[key] = {"mean": v.mean(0), "std": v.std(0), "min": v.min(0), "max": v.max(0)}
            self._stats = {k: {s: a.astype(np.float32) for s, a in d.items()} for k, d in out.items()}
        return self._stats
