"""Hardware robot adapter: the paper's Flexiv Rizon 4s with its wrist F/T sensor and the
Flexiv Grav gripper, through Flexiv RDK's Python bindings (`flexivrdk` 1.8-1.9, the
`flexiv` extra; wheels exist for CPython 3.8 (1.8 only), 3.10 and 3.12, none for 3.11).

Written against the signatures of the released wheels (1.8.1, 1.9.0, 1.9.4.1):
  Robot(robot_sn: str, network_interface_whitelist: list[str] = [], verbose: bool = True,
        lite: bool = False); fault() -> bool; ClearFault(timeout_sec: int = 30) -> bool;
  Enable(); operational() -> bool; estop_released() -> bool; busy(); connected();
  SwitchMode(Mode.NRT_CARTESIAN_MOTION_FORCE); Stop();
  SendCartesianMotionForce(pose[7], wrench[6], velocity[6], max_linear_vel,
        max_angular_vel, max_linear_acc, max_angular_acc)  (non-blocking);
  states() -> RobotStates with tcp_pose [x, y, z, qw, qx, qy, qz] (world frame) and
        ext_wrench_in_tcp [fx, fy, fz, mx, my, mz] (the wrench applied on the TCP, TCP frame);
  Gripper(robot); Gripper.Enable(name: str); Gripper.Move(width, velocity, force_limit)
        (blocks until the request is delivered); Gripper.Stop(); Gripper.states().width.
2.x (Enlight series) renamed most of these and is excluded by the extra's pin.

Rates: real-time Cartesian streaming is C++ only in the RDK, so the adapter uses the
non-real-time mode, for which Flexiv documents 1-100 Hz. The control loop ticks at 250 Hz;
the adapter sends the newest target whenever `1 / command_hz` has passed (83 Hz at the
100 Hz default: every third tick), and the robot's motion generator smooths between them.
The gripper is enabled once at connect and driven from a worker thread, so its blocking
`Move` never stalls a control tick. Every vendor exception leaves as `RobotError`.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from trantac._extras import require
from trantac.runtime.robot.base import Robot, RobotError

NRT_MAX_HZ = 100.0  # Flexiv's documented ceiling for non-real-time streaming


@dataclass(frozen=True)
class FlexivConfig:
    serial: str  # "Rizon4s-123456" or "Rizon 4s-123456"
    command_hz: float = NRT_MAX_HZ  # targets sent per second (1-100 Hz, NRT mode)
    # Limits passed with every target; the runtime's own safety filter is tighter.
    max_linear_vel_m_s: float = 0.1
    max_angular_vel_rad_s: float = 0.5
    max_linear_acc_m_s2: float = 1.0
    max_angular_acc_rad_s2: float = 2.0
    gripper_name: str | None = "Flexiv-GN01"  # the Grav gripper's device name; None: no gripper
    gripper_velocity_m_s: float = 0.05
    gripper_force_n: float = 20.0
    network_interfaces: tuple[str, ...] = ()  # IPv4 addresses to search on; () all
    enable_timeout_s: float = 15.0
    clear_fault_timeout_s: int = 30

    def __post_init__(self) -> None:
        if not self.serial:
            raise ValueError("serial must name the robot, e.g. Rizon4s-123456")
        if not 1.0 <= self.command_hz <= NRT_MAX_HZ:
            raise ValueError("command_hz must be within Flexiv's non-real-time 1-100 Hz")
        for name in ("max_linear_vel_m_s", "max_angular_vel_rad_s", "max_linear_acc_m_s2",
                     "max_angular_acc_rad_s2", "gripper_velocity_m_s", "gripper_force_n", "enable_timeout_s"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be positive")
        if self.clear_fault_timeout_s < 1:
            raise ValueError("clear_fault_timeout_s must be >= 1")


class _GripperWorker:
    """Moves the gripper off the control thread: the newest requested width wins, older
    unsent requests are dropped, and a vendor error is kept for the next call to raise."""

    def __init__(self, gripper, velocity: float, force: float) -> None:
        self.gripper, self.velocity, self.force = gripper, float(velocity), float(force)
        self._want: float | None = None
        self._cv = threading.Condition()
        self._closed = False
        self.error: Exception | None = None
        self.moves = 0
        self._thread = threading.Thread(target=self._run, name="flexiv-gripper", daemon=True)
        self._thread.start()

    def request(self, width_m: float) -> None:
        with self._cv:
            self._want = float(width_m)
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._want is None and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                width, self._want = self._want, None
            try:
                self.gripper.Move(width, self.velocity, self.force)
                self.moves += 1
            except Exception as exc:  # noqa: BLE001 - any vendor error, re-raised as RobotError
                self.error = exc

    def close(self, timeout_s: float = 2.0) -> None:
        """Drop any pending request (a safe stop must not move the fingers) and stop."""
        with self._cv:
            self._want = None
            self._closed = True
            self._cv.notify()
        self._thread.join(timeout=timeout_s)


class FlexivRobot(Robot):
    def __init__(self, cfg: FlexivConfig | str) -> None:
        self.cfg = cfg if isinstance(cfg, FlexivConfig) else FlexivConfig(serial=cfg)
        self._robot = None
        self._rdk = None
        self._gripper = None
        self._worker: _GripperWorker | None = None
        self._tare = np.zeros(6)
        self.tared = False
        self._last_width: float | None = None
        self._target: tuple[np.ndarray, np.ndarray] | None = None  # newest from the loop
        self._sent_at = -math.inf
        self._sent_target: tuple[np.ndarray, np.ndarray] | None = None  # the newest target delivered
        self.sent = 0  # targets delivered to the RDK

    # --- lifecycle ----------------------------------------------------------------
    def connect(self) -> None:
        rdk = self._rdk = require("flexivrdk")
        c = self.cfg
        try:
            self._robot = rdk.Robot(c.serial, list(c.network_interfaces))
            if self._robot.fault():
                self._robot.ClearFault(c.clear_fault_timeout_s)  # blocks until cleared or timed out
                if self._robot.fault():  # asked again rather than trusting the return value
                    raise RobotError("the fault did not clear: power-cycle the arm or clear it in Flexiv Elements")
            self._robot.Enable()
            self._wait_operational()
            self._robot.SwitchMode(rdk.Mode.NRT_CARTESIAN_MOTION_FORCE)
            if c.gripper_name is not None:
                self._gripper = rdk.Gripper(self._robot)
                self._gripper.Enable(c.gripper_name)
                self._worker = _GripperWorker(self._gripper, c.gripper_velocity_m_s, c.gripper_force_n)
                # what it holds now counts as commanded: re-sending the measured width
                # would be a Move that loosens the grasp
                self._last_width = float(self._gripper.states().width)
        except RobotError:
            raise
        except Exception as exc:  # the RDK raises RuntimeError / ValueError from C++
            raise RobotError(f"Flexiv {c.serial}: {exc}") from exc
        self.tare()

    def _wait_operational(self) -> None:
        t0 = time.monotonic()
        while not self._robot.operational():
            if time.monotonic() - t0 > self.cfg.enable_timeout_s:
                why = "the E-stop is pressed" if not self._robot.estop_released() else \
                    "check auto mode, the enabling device and Flexiv Elements' log"
                raise RobotError(f"Flexiv {self.cfg.serial} not operational after "
                                 f"{self.cfg.enable_timeout_s:g} s: {why}")
            time.sleep(0.05)

    def close(self) -> None:
        """Safe stop and release: hold, then Stop() (the arm stops and goes IDLE where it
        is), Stop() even when holding failed. The gripper stays where it is, never opened."""
        if self._robot is None:
            return
        errors: list[RobotError] = []
        try:
            self.hold()
        except RobotError as exc:
            errors.append(exc)
        try:
            self._robot.Stop()
        except Exception as exc:
            errors.append(RobotError(f"Flexiv stop failed: {exc}"))
        finally:
            self._robot = None
        if errors:
            raise errors[0]

    def hold(self) -> None:
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        gripper, self._gripper = self._gripper, None
        if gripper is not None:
            try:
                gripper.Stop()
            except Exception as exc:
                raise RobotError(f"Flexiv gripper stop failed: {exc}") from exc
        # The last target once more, so the arm stays there; a faulted arm has already
        # been stopped by its controller and takes no target.
        if self._robot is not None and self._target is not None and self.fault() is None \
                and self._sent_target is not self._target:
            time.sleep(max(self._sent_at + 1.0 / self.cfg.command_hz - time.monotonic(), 0.0))  # keep the rate
            self._send(*self._target)
            self._sent_at = time.monotonic()

    def fault(self) -> str | None:
        if self._robot is None:
            return "not connected"
        try:
            if self._robot.fault():
                return "Flexiv reports a fault (see Flexiv Elements' event log)"
            if not self._robot.operational():
                return "Flexiv is no longer operational (E-stop, enabling device or mode)"
        except Exception as exc:
            return f"Flexiv status unreadable: {exc}"
        if self._worker is not None and self._worker.error is not None:
            return f"Flexiv gripper: {self._worker.error}"
        return None

    # --- readings -----------------------------------------------------------------
    def _states(self):
        if self._robot is None:
            raise RobotError("not connected: call connect() or use `with robot:`")
        try:
            return self._robot.states()
        except Exception as exc:
            raise RobotError(f"Flexiv states unreadable: {exc}") from exc

    def tare(self) -> None:
        """Zero the wrist F/T with the object held and no contact (as SlotWorld tares)."""
        self._tare = np.asarray(self._states().ext_wrench_in_tcp, dtype=np.float64).copy()
        self.tared = True

    def time(self) -> float:
        return time.monotonic()

    def wait_until(self, t: float) -> None:
        dt = t - time.monotonic()
        if dt > 0:
            time.sleep(dt)

    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        p = np.asarray(self._states().tcp_pose, dtype=np.float64)
        return p[:3].copy(), p[3:7].copy()

    def ee_target(self) -> tuple[np.ndarray, np.ndarray]:
        return self._target if self._target is not None else self.ee_pose()

    def wrench(self) -> np.ndarray:
        # RDK: the external wrench the environment applies on the TCP, in the TCP frame.
        return np.asarray(self._states().ext_wrench_in_tcp, dtype=np.float64) - self._tare

    def gripper_width(self) -> float | None:
        if self._gripper is None:
            return None
        try:
            return float(self._gripper.states().width)
        except Exception as exc:
            raise RobotError(f"Flexiv gripper states unreadable: {exc}") from exc

    def measured_gripper_width(self) -> float | None:
        # the RDK's gripper state is the measured opening; it is also what holding needs
        return self.gripper_width()

    # --- commands -----------------------------------------------------------------
    def set_ee_target(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self._target = (np.asarray(pos, float).copy(), np.asarray(quat, float).copy())
        # 1 % slack: a tick that lands a hair early must not halve the rate.
        if time.monotonic() - self._sent_at >= 0.99 / self.cfg.command_hz:
            self._send(*self._target)
            # timed from the end of the call: a send delayed inside it (the process preempted)
            # must not let the next one follow sooner than NRT's 100 Hz allows
            self._sent_at = time.monotonic()

    def _send(self, pos: np.ndarray, quat: np.ndarray) -> None:
        if self._robot is None:
            raise RobotError("not connected: call connect() or use `with robot:`")
        c = self.cfg
        pose = [float(v) for v in (*pos, *quat)]
        try:
            self._robot.SendCartesianMotionForce(pose, [0.0] * 6, [0.0] * 6, c.max_linear_vel_m_s,
                                                 c.max_angular_vel_rad_s, c.max_linear_acc_m_s2,
                                                 c.max_angular_acc_rad_s2)
        except Exception as exc:
            raise RobotError(f"Flexiv rejected the target: {exc}") from exc
        self._sent_target = self._target
        self.sent += 1

    def set_gripper(self, width_m: float) -> None:
        if self._worker is None:
            return
        if self._worker.error is not None:
            raise RobotError(f"Flexiv gripper: {self._worker.error}") from self._worker.error
        width_m = float(width_m)
        if self._last_width is None or abs(width_m - self._last_width) > 1e-4:  # 0.1 mm
            self._worker.request(width_m)
            self._last_width = width_m
