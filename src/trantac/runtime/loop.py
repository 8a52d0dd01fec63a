"""The control loop, one for simulation and hardware alike.

Per observation frame k (24 Hz) at t_k = t0 + k / frame_hz:
  assemble the observation at t_k -> runner.observe -> feed the watchdog;
  every `policy_every` frames (12 Hz) request a chunk for steps k .. k+Ta-1.
Per control tick (`control_hz`, 250 Hz) at t:
  release finished chunks into the ensembler (invalid ones -> hold);
  action_k = ensembled action of the current step k (recomputed each tick, so a chunk
  released mid-frame takes effect at once);
  desired = interpolation from the command at t_k to action_k, reached at t_{k+1};
  hold instead when the watchdog says stale or the last chunk was rejected;
  safety (workspace, speed) -> tilt guard (the held object's tilt, felt by the tips)
  -> touch settle (a still moment after the first touch, 1.0 s by default) -> admittance (force limit)
  and torsion limit (the moment about the tool's axis) -> the speed limits again, on the sum
  -> robot.set_ee_target.
The robot's `wait_until` is the only thing that passes time: simulation steps the
physics there, hardware sleeps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from trantac.geometry import approach_axis
from trantac.runtime.admittance import AdmittanceController
from trantac.runtime.camera.base import Camera
from trantac.runtime.config import LoopConfig
from trantac.runtime.ensemble import TemporalEnsembler
from trantac.runtime.gripper_latch import GripperLatch
from trantac.runtime.observation import ObservationAssembler
from trantac.runtime.robot.base import Robot
from trantac.runtime.safety import SafetyFilter, Watchdog, valid_chunk
from trantac.runtime.scheduler import PolicyLike, SyncScheduler, ThreadScheduler
from trantac.runtime.settle import TouchSettle
from trantac.runtime.tactile.base import TactileSource
from trantac.runtime.tilt import TiltGuard
from trantac.runtime.torsion import TorsionLimiter
from trantac.runtime.types import Target, interpolate


@dataclass
class LoopStats:
    duration_s: float = 0.0
    ticks: int = 0
    frames: int = 0
    policy_calls: int = 0
    rejected_chunks: int = 0
    stale_ticks: int = 0  # ticks held because observations were stale
    hold_ticks: int = 0  # all ticks spent holding position
    clamped_ticks: int = 0  # ticks where a workspace or speed limit changed the target
    tilt_guard_ticks: int = 0  # ticks where the tilt guard moved the target (runtime/tilt.py)
    settle_ticks: int = 0  # ticks held still after the first touch (runtime/settle.py)
    max_tilt_rad: float = 0.0  # largest tilt of the held object the tips measured
    max_force_n: float = 0.0  # largest wrist force magnitude seen at any control tick
    max_torsion_nm: float = 0.0  # largest wrist torsion about the tool's axis at any tick
    torsion_ticks: int = 0  # ticks where the torsion limit turned the command (runtime/torsion.py)
    gripper_latch_call: int | None = None  # the policy call that closed the gripper latch
    inference_s: list[float] = field(default_factory=list)
    stopped_by: str = "duration"

    def summary(self) -> dict:
        inf = np.asarray(self.inference_s) if self.inference_s else np.zeros(1)
        return {
            "duration_s": self.duration_s, "ticks": self.ticks, "frames": self.frames,
            "policy_calls": self.policy_calls, "rejected_chunks": self.rejected_chunks,
            "stale_ticks": self.stale_ticks, "hold_ticks": self.hold_ticks,
            "clamped_ticks": self.clamped_ticks, "max_force_n": self.max_force_n,
            "max_torsion_nm": self.max_torsion_nm, "torsion_ticks": self.torsion_ticks,
            "tilt_guard_ticks": self.tilt_guard_ticks, "max_tilt_rad": self.max_tilt_rad,
            "settle_ticks": self.settle_ticks, "gripper_latch_call": self.gripper_latch_call,
            "inference_mean_s": float(inf.mean()), "inference_max_s": float(inf.max()),
            "stopped_by": self.stopped_by,
        }


TickHook = Callable[[float, "ControlLoop"], None]


class ControlLoop:
    def __init__(
        self,
        robot: Robot,
        policy: PolicyLike,
        tactile: TactileSource,
        camera: Camera | None = None,
        cfg: LoopConfig | None = None,
    ) -> None:
        self.cfg = (cfg or LoopConfig()).for_policy(policy)
        self.robot, self.policy = robot, policy
        self.assembler = ObservationAssembler(robot, tactile, camera, self.cfg.imu_window,
                                              zero_imu_readings=self.cfg.zero_imu_readings)
        self.ensembler = TemporalEnsembler(self.cfg.ensemble)
        self.admittance = AdmittanceController(self.cfg.admittance)
        self.torsion = TorsionLimiter(self.cfg.torsion)
        self.safety = SafetyFilter(self.cfg.safety)
        self.tilt_guard = TiltGuard(self.cfg.tilt_guard)
        self.settle = TouchSettle(self.cfg.settle)
        self.gripper_latch = GripperLatch(self.cfg.gripper_latch)
        self.watchdog = Watchdog(self.cfg.safety.stale_after_s, robot.time)
        if self.cfg.inference == "sync":
            self.scheduler: SyncScheduler | ThreadScheduler = SyncScheduler(policy, self.cfg.latency)
        else:
            self.scheduler = ThreadScheduler(policy)
        self.last_command: Target | None = None  # after safety, before admittance
        self.last_force = np.zeros(3)  # N, world frame, on the tool
        self.last_moment = np.zeros(3)  # N m about the TCP, world frame

    def _hold_target(self, gripper: float) -> Target:
        """Hold where the policy-side command is (safety-limited, before the admittance
        offset), or at the robot's tracked target before the first command."""
        if self.last_command is not None:
            return Target(self.last_command.pos.copy(), self.last_command.quat.copy(), gripper)
        pos, quat = self.robot.ee_target()
        return Target(np.asarray(pos, float).copy(), np.asarray(quat, float).copy(), gripper)

    def run(
        self,
        duration_s: float,
        gripper_width: float,
        workspace_reference: np.ndarray | None = None,
        stop: Callable[[float], bool] | None = None,
        on_tick: TickHook | None = None,
    ) -> LoopStats:
        """Run for duration_s (robot clock) or until stop(t) is true at a frame.

        gripper_width (m): the opening held until the policy's first action.
        workspace_reference (3,): origin of the safety box (default: the start pose).
        on_tick(t, loop): called after each command, e.g. to log privileged forces.
        """
        cfg, robot = self.cfg, self.robot
        if not (duration_s > 0 and math.isfinite(duration_s)):
            raise ValueError("duration_s must be positive and finite")
        for part in (self.policy, self.scheduler, self.ensembler, self.admittance, self.torsion, self.watchdog,
                     self.tilt_guard, self.settle):
            part.reset()
        self.stats = stats = LoopStats()
        self.t0 = t0 = robot.time()
        self.last_command = None
        self._last_sent: tuple[np.ndarray, np.ndarray] | None = None  # pos, quat
        self._goal_cache: tuple = (None, None)
        start = self._hold_target(gripper_width)
        self.gripper_latch.reset(start.gripper)
        self.safety.reset(start.pos if workspace_reference is None else workspace_reference)
        self.last_command = start
        self._seg = (start, t0)  # command and time at the start of the current frame
        self._hold: Target | None = start  # hold until the first chunk arrives
        frame = tick = 0
        t_end = t0 + duration_s
        # Events are due within half a clock step: a simulated clock rounds to whole IMU
        # samples, so waiting for a time between two samples lands on the nearer one.
        eps = 0.5 * robot.time_resolution + 1e-9
        while True:
            t = robot.time()
            if t >= t_end - eps:
                break
            if t >= t0 + frame * cfg.frame_dt - eps:  # observation frame (exactly on time)
                if stop is not None and frame > 0 and stop(t):
                    stats.stopped_by = "stop"
                    break
                self._frame(frame, t)
                frame += 1
            if t >= t0 + tick * cfg.control_dt - eps:  # control tick
                self._tick(frame - 1, t)
                tick += 1
                if on_tick is not None:
                    on_tick(t, self)
            robot.wait_until(min(t0 + tick * cfg.control_dt, t0 + frame * cfg.frame_dt, t_end))
        stats.ticks = tick
        stats.frames = frame
        stats.clamped_ticks = self.safety.clamped_ticks
        stats.tilt_guard_ticks = self.tilt_guard.active_ticks
        stats.max_tilt_rad = self.tilt_guard.max_tilt
        stats.settle_ticks = self.settle.ticks
        stats.max_torsion_nm = self.torsion.max_torsion_nm
        stats.torsion_ticks = self.torsion.active_ticks
        stats.gripper_latch_call = self.gripper_latch.closed_at_call
        stats.duration_s = robot.time() - t0
        return stats

    def _frame(self, frame: int, t: float) -> None:
        """Observe at t, feed the watchdog, request a chunk every policy_every frames."""
        obs = self.assembler.assemble(t)
        if obs is not None:
            self.scheduler.observe(obs.data)
            grip = None if self.last_command is None else self.last_command.gripper
            self.tilt_guard.observe(obs.data["observation.imu.left"], obs.data["observation.imu.right"],
                                    hand_pos=self.robot.ee_pose()[0], gripper=grip)
            self.watchdog.feed(obs.oldest)
        if frame % self.cfg.policy_every == 0 and obs is not None and not self.watchdog.stale():
            self.stats.policy_calls += int(self.scheduler.request(frame, t))
        self._seg = (self.last_command, t)

    def _goal(self, step: int) -> Target | None:
        """The ensembled target of `step`, recomputed only when the step or the set of
        chunks changed (it is asked for at every tick)."""
        key = (step, self.ensembler.version)
        if self._goal_cache[0] != key:
            a = self.ensembler.action(step)
            self._goal_cache = (key, None if a is None else Target.from_action(a))
        return self._goal_cache[1]

    def _tick(self, step: int, t: float) -> None:
        """One control period: release chunks, choose the target, limit it, send it."""
        cfg, stats = self.cfg, self.stats
        if isinstance(self.scheduler, ThreadScheduler) and self.scheduler.error is not None:
            raise RuntimeError("policy inference failed") from self.scheduler.error
        for rel in self.scheduler.poll(t):
            stats.inference_s.append(rel.inference_s)
            if valid_chunk(rel.chunk):
                self.ensembler.add(self.gripper_latch.apply(rel.chunk), rel.start_step)
                if not self.watchdog.stale():
                    self._hold = None
            else:  # a network producing garbage: drop its earlier plans too and hold
                stats.rejected_chunks += 1
                self.ensembler.reset()
                self._hold = self._hold_target(self.last_command.gripper)
        stale = self.watchdog.stale()
        if stale and self._hold is None:
            self.ensembler.reset()  # plans made before the sensors stopped are void
            self._hold = self._hold_target(self.last_command.gripper)
        desired = self._hold
        if desired is None:
            goal = self._goal(step)
            if goal is None:  # no chunk covers this step (latency longer than a chunk)
                self._hold = desired = self._hold_target(self.last_command.gripper)
            elif cfg.interpolation == "hold":
                desired = goal
            else:
                seg_start, seg_t = self._seg
                # the command set now is tracked over the next period, hence + dt
                s = (t + cfg.control_dt - seg_t) / cfg.frame_dt
                desired = interpolate(seg_start, goal, s)
        if self._hold is not None:
            stats.hold_ticks += 1
            stats.stale_ticks += int(stale)
        safe = self.safety.limit(desired, self.last_command, cfg.control_dt)
        self.last_force, self.last_moment = self.robot.contact_wrench_world()
        force_n = float(np.linalg.norm(self.last_force))
        stats.max_force_n = max(stats.max_force_n, force_n)
        approach = approach_axis(safe.quat)  # gripper +z in the world
        guarded = self.tilt_guard.apply(safe.pos, safe.quat, cfg.control_dt)
        if self.settle.cfg.enabled:
            guarded = self.settle.apply(safe.pos, guarded, safe.quat, force_n, self.robot.ee_pose()[0],
                                        cfg.control_dt, gripper=safe.gripper)
        pos = self.admittance.update(guarded, self.last_force, cfg.control_dt, approach,
                                     press_scale=self.tilt_guard.press_scale)
        quat = self.torsion.update(safe.quat, self.last_moment, cfg.control_dt, approach)
        if self._last_sent is not None:
            # The speed limits hold for the sum too: the admittance's offset can swing by
            # centimetres in a tick when a tilted long peg levers about the hole's edge
            # and the wall force flips sign, and the arm would follow that swing.
            pos = self.safety.limit_motion(pos, self._last_sent[0], safe.quat, cfg.control_dt)
            quat = self.safety.limit_turn(quat, self._last_sent[1], cfg.control_dt)
        self._last_sent = (pos, quat)
        self.robot.set_ee_target(pos, quat)
        self.robot.set_gripper(safe.gripper)
        self.last_command = safe
