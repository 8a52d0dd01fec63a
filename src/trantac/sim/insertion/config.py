"""Typed configuration of the Experiment 1 world (validated on construction).

`InsertionWorldConfig` extends the slot world's `WorldConfig` (rates, IMU, tips, arm
impedance, object-board contact, F/T noise, camera size), so that the parts of SlotWorld
this world reuses read the same fields; the slot-placement fields of WorldConfig
(slot_xy_range, delta and the held-grasp jitter) are unused here.
"""

from __future__ import annotations

from dataclasses import dataclass

from trantac.sim.config import WorldConfig
from trantac.sim.insertion.parts import TASKS

# The RealSense D435i's RGB field of view (Intel D400 series datasheet: 69 x 42 degrees,
# H x V). The whole field is rendered onto the preset's image size, as a policy's resize
# of the full frame does (non-square pixels at 96 x 96).
D435I_FOV_DEG = (69.0, 42.0)


@dataclass(frozen=True)
class InsertionWorldConfig(WorldConfig):
    """Everything InsertionWorld needs on top of WorldConfig. SI units."""

    task: str = "fmb_rect"
    clearance: float = 0.25e-3  # m PER SIDE between each prong and its hole (0.5 mm in total)
    # the gripper: each finger a slide on a position servo whose force is capped at
    # grasp_force (WorldConfig, 12 N), its target moving at most finger_speed
    finger_kp: float = 1.0e5  # N/m: the 12 N cap is reached 0.12 mm short of the target
    finger_speed: float = 0.02  # m/s per finger: a gripper's slow grasping approach (its top speed is ~0.1)
    open_margin: float = 0.012  # m per side between pad and object at the start
    # pad-object contact: stiff, because the PDMS compliance is the tips' springs (tips.py):
    # 0.15 mm of contact give at 12 N (75 kN/m per pad, 2.4x the tip's own normal
    # stiffness). An impedance of 0.99 (0.03 mm) made a light key's grasp oscillate and
    # grow at 3500 Hz; a 3 ms time constant let the pads sink 0.75 mm into it.
    pad_timeconst: float = 1e-3  # s
    pad_solimp: tuple[float, float, float] = (0.9, 0.95, 2e-4)  # d0, dmax, width (m)
    # the pad block's collider: "mesh" (MuJoCo's convex collider) or "box" (its box-box
    # primitive, which loses a pressed face's contacts in some poses: docs/sim.md)
    pad_collider: str = "mesh"
    # the start. The paper: "the arm starts at a random position near the target slot and
    # places the object directly below the gripper", the object-to-slot placement fixed;
    # +-2 mm is a person setting the part under the open fingers by eye. A wider range
    # (0.02) turns the grasp into a visual search of its own.
    start_xy_range: float = 0.002  # m, TCP start off the grasp pose, uniform in +-range (x and y)
    start_z_range: tuple[float, float] = (0.02, 0.04)  # m, TCP start above the grasp pose
    start_yaw_range: float = 0.1  # rad, gripper yaw off the object's, uniform in +-range
    hole_xy_jitter: float = 3e-3  # m, the board's world position, uniform in +-range
    hole_yaw_jitter: float = 0.0  # rad, the board's world yaw
    object_xy_jitter: float = 1.5e-3  # m, the object's start off its fixed place relative to the hole
    object_yaw_jitter: float = 0.02  # rad
    camera_fov_deg: tuple[float, float] = D435I_FOV_DEG  # (horizontal, vertical)
    randomize_appearance: bool = True  # seeded colours of board, object, table and lighting
    # the wrist F/T sensor: a name of trantac.sim.ft_sensor.SENSORS (noise, bias drift and
    # resolution of a real sensor), or None for the slot world's white noise
    # (WorldConfig.ft_noise_force / ft_noise_torque)
    ft_sensor: str | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose from {sorted(TASKS)}")
        if not 0 < self.clearance < 3e-3:
            raise ValueError("clearance (per side) must be in (0, 3 mm)")
        if self.finger_kp <= 0 or self.finger_speed <= 0 or self.open_margin <= 0:
            raise ValueError("finger_kp, finger_speed and open_margin must be positive")
        if self.pad_timeconst < 2 * self.physics_dt:
            raise ValueError("pad_timeconst must be >= 2 physics steps (MuJoCo's stable minimum)")
        d0, dmax, width = self.pad_solimp
        if not (0 < d0 <= dmax < 1 and width > 0):
            raise ValueError("pad_solimp must be 0 < d0 <= dmax < 1 and width > 0")
        if self.pad_collider not in ("mesh", "box"):
            raise ValueError(f"pad_collider must be 'mesh' or 'box', got {self.pad_collider!r}")
        lo, hi = self.start_z_range
        if not 0 < lo <= hi:
            raise ValueError("start_z_range must be 0 < low <= high")
        for name in ("start_xy_range", "start_yaw_range", "hole_xy_jitter", "hole_yaw_jitter",
                     "object_xy_jitter", "object_yaw_jitter"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")
        if self.start_yaw_range > 0.3 or self.hole_yaw_jitter > 0.1 or self.object_yaw_jitter > 0.1:
            raise ValueError("yaw ranges too large for a gripper that approaches from straight above")
        fx, fy = self.camera_fov_deg
        if not (10 < fx < 150 and 10 < fy < 150):
            raise ValueError("camera_fov_deg must be in (10, 150) degrees")
