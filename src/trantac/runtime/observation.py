"""Observation assembly by timestamp: one place that aligns the robot state, the two IMU
streams and the camera into the policy's observation dict (STYLE item 5).

The dict has the env's keys without batch/time dims (DESIGN.md contract):
`observation.imu.left` / `.right` (W, 6) float32 SI, `observation.image.wrist` (3, H, W)
float32 in [0, 1] (only when a camera is given), `observation.state.ee_pose` (9,)
pos + rot6d, `observation.state.wrench` (6,) N, N m in the gripper frame, and
`observation.state.gripper` (1,) m, the measured opening, where the robot can tell it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo
from trantac.runtime.camera.base import Camera
from trantac.runtime.robot.base import Robot
from trantac.runtime.tactile.base import TactileSource
from trantac.sensing.timing import IMU_WINDOW


@dataclass(frozen=True)
class Observation:
    data: dict[str, np.ndarray]
    t: float  # the capture time asked for (s)
    oldest: float  # timestamp of the oldest component: what the watchdog judges


class ObservationAssembler:
    """Builds the observation at time t from the newest data at or before t."""

    def __init__(
        self,
        robot: Robot,
        tactile: TactileSource,
        camera: Camera | None = None,
        imu_window: int = IMU_WINDOW,
        zero_imu_readings: bool = False,
    ) -> None:
        if imu_window < 1:
            raise ValueError("imu_window must be >= 1")
        self.robot, self.tactile, self.camera = robot, tactile, camera
        self.imu_window = imu_window
        # Experiment 2's IMU-zeroed control: every reading of both tips' IMUs is replaced
        # by 0 (m/s^2, rad/s) before anything downstream (the policy, its tare, the tilt
        # guard) sees it, so the closed loop gets no touch information at all.
        self.zero_imu_readings = zero_imu_readings

    def assemble(self, t: float) -> Observation | None:
        """None while a stream has not delivered enough data for a full observation."""
        win = self.tactile.window(t, self.imu_window)
        if win is None:
            return None
        pos, quat = self.robot.ee_pose()
        data = {
            "observation.imu.left": win.left.astype(np.float32),
            "observation.imu.right": win.right.astype(np.float32),
            "observation.state.ee_pose": np.concatenate([pos, geo.quat_to_rot6d(quat)]).astype(np.float32),
            "observation.state.wrench": np.asarray(self.robot.wrench(), dtype=np.float32),
        }
        opening = self.robot.measured_gripper_width()
        if opening is not None:
            data["observation.state.gripper"] = np.array([opening], dtype=np.float32)
        if self.zero_imu_readings:
            data["observation.imu.left"] = np.zeros_like(data["observation.imu.left"])
            data["observation.imu.right"] = np.zeros_like(data["observation.imu.right"])
        oldest = float(win.t[-1])
        if self.camera is not None:
            frame = self.camera.latest(t)
            if frame is None:
                return None
            img = np.asarray(frame.image)
            data["observation.image.wrist"] = (img.transpose(2, 0, 1).astype(np.float32) / 255.0)
            oldest = min(oldest, float(frame.t))
        return Observation(data, float(t), oldest)
