"""Typed configuration of the control loop; every field validates itself."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from trantac.runtime.admittance import AdmittanceConfig
from trantac.runtime.ensemble import EnsembleConfig
from trantac.runtime.gripper_latch import GripperLatchConfig
from trantac.runtime.safety import SafetyConfig
from trantac.runtime.settle import SettleConfig
from trantac.runtime.tilt import TiltGuardConfig
from trantac.runtime.torsion import TorsionConfig
from trantac.sensing.timing import FRAME_RATE_HZ, IMU_WINDOW


@dataclass(frozen=True)
class LoopConfig:
    frame_hz: float = FRAME_RATE_HZ  # observation frames and the action grid (demos are 24 Hz)
    policy_hz: float = 12.0  # the paper deploys at 12 Hz: every second frame
    # Target interpolation, admittance and safety run here. 250 Hz: the hostile push peaks
    # at the same force as at 500 Hz (3.92 vs 3.89 N over 32 cases) at half the cost.
    control_hz: float = 250.0
    imu_window: int = IMU_WINDOW  # samples per IMU window (one frame's)
    # Inference latency charged to the simulated clock: "measured" uses the wall-clock
    # time of each policy call; a number (s) charges that fixed time (deterministic);
    # 0 makes the chunk available at the observation's own time.
    latency: str | float = 0.0
    # "linear": go from the command at frame k to action k by frame k+1 (slerp for the
    # rotation); "hold": command action k as a step over the frame, as the demos did.
    interpolation: str = "linear"
    # "sync": call the policy inline (simulation; latency is charged); "thread": run it
    # in a worker thread so the controller keeps ticking (hardware, real clock).
    inference: str = "sync"
    # Experiment 2's IMU-zeroed control: the observation assembler replaces both tips' IMU
    # readings (SI) by zeros, so neither the policy nor the tilt guard gets any touch.
    zero_imu_readings: bool = False
    ensemble: EnsembleConfig = field(default_factory=EnsembleConfig)
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    torsion: TorsionConfig = field(default_factory=TorsionConfig)  # the moment about the tool's axis
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    tilt_guard: TiltGuardConfig = field(default_factory=TiltGuardConfig)  # reads the tips' IMU
    settle: SettleConfig = field(default_factory=SettleConfig)  # a still moment after landing
    gripper_latch: GripperLatchConfig = field(default_factory=GripperLatchConfig)  # reads the chunks only

    def __post_init__(self) -> None:
        for name in ("frame_hz", "policy_hz", "control_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive")
        ratio = self.frame_hz / self.policy_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"frame_hz / policy_hz must be a whole number >= 1, got {ratio}")
        if self.control_hz < self.frame_hz:
            raise ValueError("control_hz must be at least frame_hz")
        if self.imu_window < 1:
            raise ValueError("imu_window must be >= 1")
        if isinstance(self.latency, str):
            if self.latency != "measured":
                raise ValueError("latency must be 'measured' or a number of seconds")
        elif not (math.isfinite(self.latency) and self.latency >= 0):
            raise ValueError("latency must be >= 0 s")
        if self.interpolation not in ("linear", "hold"):
            raise ValueError("interpolation must be 'linear' or 'hold'")
        if self.inference not in ("sync", "thread"):
            raise ValueError("inference must be 'sync' or 'thread'")

    def for_policy(self, policy: object) -> LoopConfig:
        """This config with the IMU window the policy was trained on, when it declares one
        (`policy.config.imu_window`): a window of another length would be out of its
        training distribution, or the wrong shape."""
        window = getattr(getattr(policy, "config", None), "imu_window", None)
        if isinstance(window, int) and window != self.imu_window:
            return dataclasses.replace(self, imu_window=window)
        return self

    @property
    def policy_every(self) -> int:
        """Frames between policy calls."""
        return int(round(self.frame_hz / self.policy_hz))

    @property
    def frame_dt(self) -> float:
        return 1.0 / self.frame_hz

    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_hz
