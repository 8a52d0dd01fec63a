"""The robot interface the control loop drives: Cartesian end-effector targets at the
controller rate, measured pose and wrist wrench, and the robot's clock.

Lifecycle: `connect()` -> use -> `close()`, or `with robot:`. All methods may raise
`RobotError`. Poses are world frame, position (3,) m + quaternion (4,) wxyz.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


def moment_about_tcp(wrench: np.ndarray, point_in_tcp) -> np.ndarray:
    """(3,) the moment (N m) of a wrench (6,) about the TCP, in the wrench's frame, from its
    torque taken about `point_in_tcp` (m, TCP frame): that torque plus (point - TCP) x force."""
    w = np.asarray(wrench, dtype=np.float64)
    return w[3:6] + np.cross(np.asarray(point_in_tcp, dtype=np.float64), w[:3])


class RobotError(RuntimeError):
    """The robot refused a command or lost its connection."""


class Robot(ABC):
    def connect(self) -> None:  # noqa: B027 - optional for backends with no connection
        """Open the connection; blocking until the arm accepts commands."""

    def close(self) -> None:  # noqa: B027
        """Stop streaming commands and release the connection (idempotent)."""

    def __enter__(self) -> "Robot":
        self.connect()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @abstractmethod
    def time(self) -> float:
        """Now on the robot's clock (s): the simulated time, or a monotonic wall clock."""

    @property
    def time_resolution(self) -> float:
        """Smallest step of the robot's clock (s); 0 for a continuous wall clock."""
        return 0.0

    @abstractmethod
    def wait_until(self, t: float) -> None:
        """Return at time t. Simulation advances the physics to t; hardware sleeps."""

    @abstractmethod
    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured end-effector pose: pos (3,), quat (4,) wxyz."""

    def ee_target(self) -> tuple[np.ndarray, np.ndarray]:
        """The Cartesian target the arm's controller is tracking now: pos (3,), quat (4,).
        Holding position means commanding this, not the measured pose: an impedance-
        controlled arm sags below its target (gravity, contact), and re-commanding the
        sagged pose would sink it by the sag each time. Default: the measured pose."""
        return self.ee_pose()

    @abstractmethod
    def wrench(self) -> np.ndarray:
        """(6,) wrist force/torque (N, N m) in the gripper frame, tared at grasp: the
        force the environment exerts on the tool."""

    @abstractmethod
    def set_ee_target(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Stream one Cartesian target to the arm's low-level controller."""

    @abstractmethod
    def set_gripper(self, width_m: float) -> None:
        """Command the gripper opening (m)."""

    def gripper_width(self) -> float | None:
        """The opening (m) that, commanded, leaves the gripper as it is now: the grasp the
        deploy loop holds. None where the backend cannot tell."""
        return None

    def measured_gripper_width(self) -> float | None:
        """The fingers' measured opening (m): the policy's `observation.state.gripper`.
        None where the backend cannot tell."""
        return None

    def fault(self) -> str | None:
        """Why the arm cannot take commands now (a controller fault, a lost link), or
        None while it can. Polled by the deploy loop at every observation frame."""
        return None

    def hold(self) -> None:  # noqa: B027 - simulation holds by not moving the target
        """Safe stop: keep the arm where its controller's target is now and stop the
        gripper where it is (never open it: the tool would drop the held object)."""

    #: Where `wrench()` takes its torque, in the TCP frame (m): the origin for an arm that
    #: reports the wrench at the TCP (Flexiv's ext_wrench_in_tcp), the sensor's centre for
    #: a flange sensor read as it is.
    wrench_point_in_tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def contact_wrench_world(self) -> tuple[np.ndarray, np.ndarray]:
        """(3,) force (N) on the tool and (3,) its moment (N m) about the TCP, world frame,
        from one `wrench()` reading and `ee_pose()`. About the TCP, a force through the
        held object's axis (pressing it into a hole) has no moment; a hand turned against
        an object held in its hole shows as one."""
        from trantac.geometry import single_quat_to_mat

        _, quat = self.ee_pose()
        rot = single_quat_to_mat(quat)
        w = np.asarray(self.wrench(), dtype=np.float64)
        return rot @ w[:3], rot @ moment_about_tcp(w, self.wrench_point_in_tcp)

    def contact_force_world(self) -> np.ndarray:
        """(3,) force on the tool in the world frame (`contact_wrench_world`'s force)."""
        return self.contact_wrench_world()[0]
