"""The robot over the simulated world (`trantac.sim.SlotWorld`): the loop's `wait_until`
steps the physics, and every IMU sample the physics produces goes to the tactile source.
`GraspingSimRobot` is the same over the Experiment 1 world, where the robot picks its
payload up from the table and compensates its weight once it carries it.

Uses only SlotWorld's documented API: time, imu_dt, set_ee_target, set_gripper,
advance(n) -> ImuBatch(t, left, right), ee_pose, wrench. `advance(n)` steps n IMU
samples (each `substeps` physics steps), so the simulated clock moves in imu_dt.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from trantac.runtime.robot.base import Robot


class SimRobot(Robot):
    def __init__(self, world, on_imu: Callable[[object], None] | None = None) -> None:
        """world: a SlotWorld (or anything with its API); on_imu(batch) receives each
        ImuBatch produced by `advance` (the sim tactile source's `push_batch`)."""
        self.world = world
        self.on_imu = on_imu
        self.imu_samples = 0
        # the simulated F/T sensor sits at the flange, behind the TCP
        self.wrench_point_in_tcp = tuple(getattr(world, "ft_point_in_tcp", (0.0, 0.0, 0.0)))

    def time(self) -> float:
        return float(self.world.time)

    @property
    def time_resolution(self) -> float:
        return float(self.world.imu_dt)

    def wait_until(self, t: float) -> None:
        # Round to whole IMU samples: the simulated clock only moves in imu_dt.
        n = int(round((t - self.world.time) / self.world.imu_dt))
        if n <= 0:
            return
        batch = self.world.advance(n)
        self.imu_samples += n
        if self.on_imu is not None:
            self.on_imu(batch)

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self.world.ee_pose()
        return np.asarray(pos, dtype=np.float64), np.asarray(quat, dtype=np.float64)

    def ee_target(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self.world.ee_target()
        return np.asarray(pos, dtype=np.float64), np.asarray(quat, dtype=np.float64)

    def wrench(self) -> np.ndarray:
        return np.asarray(self.world.wrench(), dtype=np.float64)

    def set_ee_target(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self.world.set_ee_target(np.asarray(pos, dtype=np.float64), np.asarray(quat, dtype=np.float64))

    def set_gripper(self, width_m: float) -> None:
        self.world.set_gripper(float(width_m))

    def gripper_width(self) -> float | None:
        # the command, not the measured width: commanding the measured (squeezed) width
        # would loosen the grasp by the pads' squeeze
        fn = getattr(self.world, "gripper_command", None)
        return float(fn()) if callable(fn) else None

    def measured_gripper_width(self) -> float | None:
        fn = getattr(self.world, "gripper_width", None)
        return float(fn()) if callable(fn) else None


class GraspingSimRobot(SimRobot):
    """SimRobot for a world where the gripper picks the object up (InsertionWorld).

    The wrist F/T is tared at the start with the gripper empty, so once the object hangs in
    the grasp its weight reads as a downward force on the tool, 0.6-0.8 N for the FMB pegs:
    close to the admittance's 1 N contact threshold and its 1.5 N setpoint, and over the touch
    settle's first-touch threshold with the sensor's noise. A robot is told its payload's
    mass and compensates it while it carries it, as an arm's payload setting does: here,
    from the moment the gripper holds something (its fingers stopped short of their
    command) and the low-passed vertical force shows at least half of that weight, until
    the grip opens or closes on nothing. While the grip holds the object still on the table,
    a downward force up to that weight is the lift taking the weight up (a touch pushes the
    tool up or sideways) and is not passed on either: at lift-off the weight comes on within
    10 ms with a jerk that reads 1.3 N, faster than a filter can tell it. Only
    `contact_wrench_world`'s force (what the admittance and the settle read) is compensated;
    `wrench()`, the policy's observation, stays the sensor's reading, as in the
    demonstrations.
    """

    HOLD_MARGIN_M = 0.5e-3  # fingers stopped at least this short of the command: holding
    FILTER_S = 0.05  # s, low-pass of the vertical force for the lift-off decision

    def __init__(self, world, payload_kg: float, on_imu: Callable[[object], None] | None = None) -> None:
        super().__init__(world, on_imu)
        if not payload_kg >= 0:
            raise ValueError("payload_kg must be >= 0")
        self.weight_n = 9.81 * float(payload_kg)
        self.carrying = False
        self._fz = 0.0  # low-passed vertical force (N, world) since the grip closed
        self._t = 0.0

    def holding(self) -> bool:
        """The gripper's own reading: its fingers stopped on something short of the command."""
        width = float(self.world.gripper_width())
        return width > self.HOLD_MARGIN_M and float(self.world.gripper_command()) < width - self.HOLD_MARGIN_M

    def contact_wrench_world(self) -> tuple[np.ndarray, np.ndarray]:
        # The payload's weight (0.6-0.8 N) hangs at most a centimetre or so off the TCP's
        # axis, a moment about the TCP of ~0.01 N m: not compensated.
        force, moment = super().contact_wrench_world()
        t = self.time()
        if not self.holding():  # the filter starts again at the next grasp, from the table's 0
            self.carrying, self._fz, self._t = False, 0.0, t
            return force, moment
        a = 1.0 - float(np.exp(-max(t - self._t, 0.0) / self.FILTER_S))
        self._fz += a * (float(force[2]) - self._fz)
        self._t = t
        if not self.carrying and self._fz <= -0.5 * self.weight_n:
            self.carrying = True
        if self.carrying:
            return force + np.array([0.0, 0.0, self.weight_n]), moment
        # held, still on the table: a downward pull up to the weight is the lift taking the
        # weight up, not a touch
        return force + np.array([0.0, 0.0, min(self.weight_n, max(0.0, -float(force[2])))]), moment
