"""The tilt guard: keep the hand over the object it holds, by what the tips feel.

The soft tips let a held object pivot in the grasp. When its bottom catches (on the
opening's edge while sliding, on an inner wall once it is half in), a hand that keeps
moving sideways turns the object instead of moving it: measured in Experiment 2, the
learned policy dragged 60 mm prisms to 70 mrad (4 degrees) of tilt, wedged them in the
opening, or let the stored twist go in one stick-slip jump across the opening into the far
wall (the 6.4 N contact force the wrist F/T never saw). A person feels the object turn in
the fingers and eases off; the scripted demonstrator does the same (it pauses the slide and
lifts when the object tilts more than 25 mrad), so the learned policy never saw it done.

The tips' accelerometers measure that tilt directly: a chip turned by a small angle reads
gravity's projection, g x angle, on its horizontal axes. Tared at the start (the grasp's
own tilt and the chips' bias go), and read in the hand's axes through the chips' mounting
(trantac.sensing.mounting: the left chip's x is gripper +x, the right chip's gripper -x),
the mean specific force of the two chips along gripper +x is g times the turn about
gripper y, and along -y g times the turn about x (`tilt_from_imu`).

A turn by theta about gripper y moves the object's bottom by L theta along +x (L: the
bottom's distance below the pads) and one by phi about x moves it by -L phi along y. Outside
a dead band the guard holds back the commanded target's sideways motion away from the
bottom (the hand stops running ahead of the object) and has the admittance press more
lightly, so that the caught edge can slip, as the demonstrator eases off; it pushes
nothing anywhere. Once the tilt is back inside half the dead band the held-back motion is
given back to the policy and the press returns to the setpoint.
The estimate is updated once per observation frame, from the newest samples of the IMU
window. An accelerometer cannot tell gravity's projection from the hand's own sideways
acceleration (0.03 m/s^2 reads as 3 mrad), and inside an opening, where the object rubs
and catches on the walls, the frame mean read 50-65 mrad while the object had turned by
10-13: an accelerometer-only guard eased the press and the insertion stalled short of full
depth. The gyros do not see acceleration, so the estimate is a complementary filter
(`gyro_time_constant_s`): the turn since the last frame integrated from the two chips'
rates in the hand's axes (`turn_rate_from_gyro`, the same mounting; the rest window tares
their bias), pulled towards the accelerometers' reading with that time constant so that
the integral cannot drift. `gyro_time_constant_s = 0` uses the accelerometers alone.

When to start guarding (`arm_speed_m_s`). Experiment 2's object is held from the start and
the hand stands still there, so the first window is the rest. Experiment 1's part is
grasped on the table and carried 60-80 mm/s to the board: tared on the empty fingers, the
guard read the grasp's own turn and the 100 mm peg's swing in the soft pads as a caught
edge and held the carry back. There it is armed only once the grasp is done (the gripper
command closed and then steady for `arm_grip_steady_s`) and the hand has moved slower than
`arm_speed_m_s` for `arm_hold_s` (over the board: the demonstrations descend and search at
4-20 mm/s), and the accelerometers are tared again at that moment, on the part as it hangs
in the grasp; the gyros keep the bias of the start, when the hand stood still. Until then
the guard reads nothing and holds nothing back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo
from trantac.runtime.types import SteadyGrip, shorten
from trantac.sensing.imu_model import G
from trantac.sensing.mounting import in_gripper
from trantac.sensing.timing import FRAME_RATE_HZ, IMU_RATE_HZ, IMU_WINDOW


@dataclass(frozen=True)
class TiltGuardConfig:
    enabled: bool = True
    # On the full protocol, 25 mrad (the demonstrator's max_tilt) held back normal slides
    # on the trained prism (22/24 inserted); 35 mrad keeps them (24/24) and still holds the
    # worst contact force to 3.5 N.
    dead_band_rad: float = 0.035
    # The band about gripper x alone, if set (None: dead_band_rad). The grasp is ~7x
    # stiffer about x (the pads' bending and shear, 1.97 N m/rad for the 15 mm prism) than
    # about y (their torsion, 0.29; TipParams.lumped_table), so the same drag torque turns
    # the object ~7x less about x: 5 mrad about x is the torque of 35 about y.
    dead_band_x_rad: float | None = None
    # While tilted the admittance presses at this fraction of its setpoint: a lighter
    # press lets the caught edge slip (friction ~ press) instead of turning the object further.
    eased_press_fraction: float = 0.4
    release_speed_m_s: float = 1.2e-3  # offsets return to the policy's target this fast
    max_lateral_m: float = 5e-3  # the most sideways motion the guard holds back
    samples: int = IMU_WINDOW  # newest IMU samples per estimate: one frame's
    # Complementary filter: how slowly the accelerometers correct the integrated gyro turn
    # (s); 0: accelerometers alone. Long against a stick-slip or a catch on a wall (0.1-0.5
    # s), short against the drift of a tared gyro (an LSM6DSR's noise integrates to well
    # under 1 mrad over an 8 s insertion).
    gyro_time_constant_s: float = 1.0
    sample_rate_hz: float = IMU_RATE_HZ  # IMU output rate (the gyro's time step)
    # None: guard from the first window (the object held, the hand still). A speed (m/s):
    # arm once the grasp is done and the hand has been slower than this for arm_hold_s,
    # re-taring the accelerometers then (module doc).
    arm_speed_m_s: float | None = None
    arm_hold_s: float = 0.5
    arm_grip_steady_s: float = 1.5  # s the gripper command must hold after it closed
    grip_change_m: float = 1e-3  # a change of the gripper command larger than this restarts it

    def __post_init__(self) -> None:
        if self.dead_band_x_rad is not None and self.dead_band_x_rad <= 0:
            raise ValueError("dead_band_x_rad must be > 0 (or None)")
        if self.dead_band_rad <= 0 or self.release_speed_m_s <= 0:
            raise ValueError("dead_band_rad and release_speed_m_s must be > 0")
        if not 0 < self.eased_press_fraction <= 1:
            raise ValueError("eased_press_fraction must be in (0, 1]")
        if self.max_lateral_m < 0 or self.samples < 1:
            raise ValueError("max_lateral_m must be >= 0 and samples >= 1")
        if self.gyro_time_constant_s < 0 or self.sample_rate_hz <= 0:
            raise ValueError("gyro_time_constant_s must be >= 0 and sample_rate_hz > 0")
        if self.arm_speed_m_s is not None and self.arm_speed_m_s <= 0:
            raise ValueError("arm_speed_m_s must be > 0 (or None)")
        if self.arm_hold_s < 0 or self.arm_grip_steady_s < 0 or self.grip_change_m <= 0:
            raise ValueError("need arm_hold_s >= 0, arm_grip_steady_s >= 0 and grip_change_m > 0")


def tilt_from_imu(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(about gripper x, about gripper y) in rad from the two chips' mean specific force
    (3,) (m/s^2, chip frames), small angles; subtract the values at rest first. A turn by
    theta about gripper y adds g theta to the specific force along gripper +x, one by phi
    about x adds g phi along -y (both chips alike: the held object turns rigidly)."""
    left, right = np.asarray(left, float), np.asarray(right, float)
    return np.array([-in_gripper(left, right, 1) / G, in_gripper(left, right, 0) / G])


def turn_rate_from_gyro(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(..., 2) rad/s about gripper (x, y) from the two chips' angular rates (..., 3)
    (chip frames): a rigid turn of the held object and its tips."""
    left, right = np.asarray(left, float), np.asarray(right, float)
    return np.stack([in_gripper(left, right, 0), in_gripper(left, right, 1)], axis=-1)


class TiltGuard:
    """`observe(left, right)` per frame with the IMU windows (n, 6) SI; `apply(pos, quat,
    dt)` per control tick -> the guarded target position."""

    def __init__(self, cfg: TiltGuardConfig | None = None) -> None:
        self.cfg = cfg or TiltGuardConfig()
        self.reset()

    def reset(self) -> None:
        self._rest: tuple[np.ndarray, np.ndarray] | None = None
        self._rest_rate = np.zeros(2)  # gyro bias, rad/s about gripper (x, y)
        self.tilt = np.zeros(2)  # rad about gripper (x, y), relative to the start
        self.lateral = np.zeros(2)  # m, offset in gripper (x, y)
        self.active = False
        self.active_ticks = 0
        self.max_tilt = 0.0
        self._prev: np.ndarray | None = None
        self.armed = self.cfg.arm_speed_m_s is None
        self._grip = SteadyGrip(self.cfg.grip_change_m, unmoved_is_steady=False)  # steady once it closed
        self._slow_s = 0.0  # s the hand has been slower than arm_speed_m_s
        self._hand: np.ndarray | None = None

    def _arming(self, hand_pos: np.ndarray | None, gripper: float | None) -> bool:
        """One frame of the arming gates (module doc); True once both are met."""
        cfg, dt = self.cfg, 1.0 / FRAME_RATE_HZ
        if gripper is not None:
            self._grip.update(gripper, dt)
        if hand_pos is not None:
            hand = np.asarray(hand_pos, dtype=np.float64)
            slow = self._hand is not None and np.linalg.norm(hand - self._hand) / dt < cfg.arm_speed_m_s
            self._slow_s = self._slow_s + dt if slow else 0.0
            self._hand = hand.copy()
        return self._grip.held(cfg.arm_grip_steady_s) and self._slow_s >= cfg.arm_hold_s

    def observe(self, left: np.ndarray, right: np.ndarray, hand_pos: np.ndarray | None = None,
                gripper: float | None = None) -> None:
        """One frame's IMU windows (n, 6) SI, chip frames; the newest `samples` of them are
        the ones that arrived since the last call. hand_pos (3,) and gripper (the width
        command) feed the arming gates of a guard with `arm_speed_m_s` set."""
        cfg = self.cfg
        n = cfg.samples
        new_l, new_r = np.asarray(left, float)[-n:], np.asarray(right, float)[-n:]
        if not (np.all(np.isfinite(new_l)) and np.all(np.isfinite(new_r))):
            return  # a broken window says nothing; keep the last estimate
        a_l, a_r = new_l[:, :3].mean(axis=0), new_r[:, :3].mean(axis=0)
        rates = turn_rate_from_gyro(new_l[:, 3:], new_r[:, 3:])  # (n, 2)
        if self._rest is None:  # the first window: the robot stands still (tare)
            self._rest = (a_l, a_r)
            self._rest_rate = rates.mean(axis=0)
        if not self.armed:
            if not self._arming(hand_pos, gripper):
                return
            self.armed, self._rest = True, (a_l, a_r)  # the part as it hangs in the grasp: no turn yet
        measured = tilt_from_imu(a_l - self._rest[0], a_r - self._rest[1])
        if cfg.gyro_time_constant_s <= 0:
            self.tilt = measured
        else:
            span = len(rates) / cfg.sample_rate_hz
            self.tilt = self.tilt + (rates - self._rest_rate).sum(axis=0) / cfg.sample_rate_hz
            self.tilt = self.tilt + span / (cfg.gyro_time_constant_s + span) * (measured - self.tilt)
        self.max_tilt = max(self.max_tilt, float(np.abs(self.tilt).max()))

    def apply(self, pos: np.ndarray, quat: np.ndarray, dt: float) -> np.ndarray:
        """The policy-side target pos (3,) -> the guarded one. While the tilt is outside the
        dead band, the target's sideways motion away from the object's bottom is held back
        (the hand stops running ahead of what it holds); `press_scale` lightens the press."""
        cfg = self.cfg
        pos = np.asarray(pos, dtype=np.float64)
        prev, self._prev = self._prev, pos.copy()
        if not cfg.enabled:
            return pos.copy()
        r = geo.single_quat_to_mat(quat)  # columns: gripper x, y, z in the world
        band = np.array([cfg.dead_band_rad if cfg.dead_band_x_rad is None else cfg.dead_band_x_rad,
                         cfg.dead_band_rad])  # about gripper (x, y)
        excess = np.sign(self.tilt) * np.maximum(np.abs(self.tilt) - band, 0.0)
        over = bool(np.any(excess != 0.0))
        if over:
            self.active = True
        elif np.all(np.abs(self.tilt) < 0.5 * band):
            self.active = False
        if over:
            self.active_ticks += 1
            # where the bottom is, from the hand: +x for a turn about +y, -y for one about +x
            bottom = np.array([excess[1], -excess[0]])
            away = -bottom / np.linalg.norm(bottom)
            step = np.zeros(2) if prev is None else r[:, :2].T @ (pos - prev)
            ahead = float(step @ away)
            if ahead > 0:
                self.lateral -= ahead * away
        elif not self.active:  # straight again: hand the target back to the policy
            self.lateral = shorten(self.lateral, cfg.release_speed_m_s * dt)
        n = float(np.linalg.norm(self.lateral))
        if n > cfg.max_lateral_m:
            self.lateral *= cfg.max_lateral_m / n
        return pos + r[:, 0] * self.lateral[0] + r[:, 1] * self.lateral[1]

    @property
    def press_scale(self) -> float:
        """Factor on the admittance's setpoint: lighter while the guard acts."""
        return self.cfg.eased_press_fraction if (self.cfg.enabled and self.active) else 1.0
