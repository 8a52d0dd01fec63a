"""Safety beside the admittance: workspace bounds, speed limits, bad-action rejection and
a watchdog on observation age. Time is injected (a `clock` callable) so tests can drive it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from trantac import geometry as geo
from trantac.runtime.types import ACTION_DIM, Target


@dataclass(frozen=True)
class SafetyConfig:
    # Workspace box (m) RELATIVE to the reference point given at reset (the slot's
    # opening in simulation, a taught pose on hardware): targets are clamped into it.
    workspace_low: tuple[float, float, float] = (-0.05, -0.05, -0.03)
    workspace_high: tuple[float, float, float] = (0.05, 0.05, 0.12)
    max_speed_m_s: float = 0.10  # commanded target may move at most this fast
    # ...and at most this fast along the tool's approach axis (+z of the gripper): the
    # arm lags its command by ~2 zeta / omega x speed (2.6 mm at 0.1 m/s for the 4 kN/m,
    # 0.66 kg simulated arm), travel the admittance cannot take back once the object
    # touches, so pressing into an unseen surface must be slow. 0.025 m/s keeps the
    # first touch under ~4 N in simulation (docs/runtime.md).
    max_approach_speed_m_s: float = 0.025
    max_angular_speed_rad_s: float = 1.0
    gripper_min_m: float = 0.0
    gripper_max_m: float = 0.10
    stale_after_s: float = 0.25  # observations older than this -> hold position

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.workspace_low), np.asarray(self.workspace_high)
        if lo.shape != (3,) or hi.shape != (3,) or np.any(lo >= hi):
            raise ValueError("workspace_low must be < workspace_high, 3 values each")
        if self.max_speed_m_s <= 0 or self.max_angular_speed_rad_s <= 0 or self.max_approach_speed_m_s <= 0:
            raise ValueError("speed limits must be positive")
        if not 0 <= self.gripper_min_m < self.gripper_max_m:
            raise ValueError("need 0 <= gripper_min_m < gripper_max_m")
        if self.stale_after_s <= 0:
            raise ValueError("stale_after_s must be positive")


def valid_chunk(chunk: np.ndarray) -> bool:
    """True when chunk is (Ta, 10), finite, and every 6D rotation is non-degenerate."""
    c = np.asarray(chunk)
    if c.ndim != 2 or c.shape[1] != ACTION_DIM or len(c) == 0:
        return False
    if not np.all(np.isfinite(c)):
        return False
    try:
        geo.rot6d_to_mat(c[:, 3:9])
    except ValueError:
        return False
    return True


@dataclass
class SafetyFilter:
    """Clamps a target into the workspace and rate-limits it against the last command."""

    cfg: SafetyConfig = field(default_factory=SafetyConfig)
    reference: np.ndarray = field(default_factory=lambda: np.zeros(3))
    clamped_ticks: int = 0  # how often a limit changed the target (for the report)

    def reset(self, reference: np.ndarray) -> None:
        self.reference = np.asarray(reference, dtype=np.float64).copy()
        self.clamped_ticks = 0

    def limit_approach(self, pos: np.ndarray, last_pos: np.ndarray, quat: np.ndarray, dt: float) -> np.ndarray:
        """Limit the motion from last_pos to pos along the tool's approach axis (gripper
        +z of `quat`, world frame) to max_approach_speed_m_s; retreating is never limited."""
        approach = geo.approach_axis(quat)
        step = np.asarray(pos, dtype=np.float64) - last_pos
        along = float(step @ approach)
        limit = self.cfg.max_approach_speed_m_s * dt
        if along > limit:
            step = step - (along - limit) * approach
        return last_pos + step

    def limit_motion(self, pos: np.ndarray, last_pos: np.ndarray, quat: np.ndarray, dt: float) -> np.ndarray:
        """Limit the motion from last_pos to pos: along the approach axis as limit_approach,
        and in every direction to max_speed_m_s."""
        step = self.limit_approach(pos, last_pos, quat, dt) - last_pos
        max_step = self.cfg.max_speed_m_s * dt
        n = float(np.linalg.norm(step))
        return last_pos + (step * (max_step / n) if n > max_step else step)

    def limit_turn(self, quat: np.ndarray, last_quat: np.ndarray, dt: float, slack: float = 1e-6) -> np.ndarray:
        """Limit the rotation from last_quat to quat to max_angular_speed_rad_s; quat itself
        when it is within. With the default slack a turn at the limit itself passes
        unchanged (the angle's rounding is ~1e-8 rad): the final command after a target
        that was limited already."""
        max_ang = self.cfg.max_angular_speed_rad_s * dt
        ang = geo.quat_angle(last_quat, quat)
        if ang > max_ang * (1.0 + slack):
            return geo.quat_slerp(last_quat, quat, max_ang / ang)
        return quat

    def limit(self, target: Target, last: Target | None, dt: float) -> Target:
        cfg = self.cfg
        lo = self.reference + np.asarray(cfg.workspace_low)
        hi = self.reference + np.asarray(cfg.workspace_high)
        pos = np.clip(target.pos, lo, hi)
        quat, width = target.quat, float(np.clip(target.gripper, cfg.gripper_min_m, cfg.gripper_max_m))
        if last is not None:
            pos = self.limit_motion(pos, last.pos, last.quat, dt)
            if quat is not last.quat:
                quat = self.limit_turn(quat, last.quat, dt, slack=0.0)
        if np.any(np.abs(pos - target.pos) > 1e-12) or quat is not target.quat:
            self.clamped_ticks += 1
        return Target(pos, quat, width)


class Watchdog:
    """Says when the newest observation is older than `stale_after_s` on `clock`."""

    def __init__(self, stale_after_s: float, clock: Callable[[], float]) -> None:
        if stale_after_s <= 0:
            raise ValueError("stale_after_s must be positive")
        self.stale_after_s = stale_after_s
        self.clock = clock
        self.last_obs_time: float | None = None

    def feed(self, obs_time: float) -> None:
        """Record the capture timestamp (s) of the newest complete observation."""
        if self.last_obs_time is None or obs_time > self.last_obs_time:
            self.last_obs_time = float(obs_time)

    def reset(self) -> None:
        self.last_obs_time = None

    def age(self) -> float:
        if self.last_obs_time is None:
            return float("inf")
        return self.clock() - self.last_obs_time

    def stale(self) -> bool:
        return self.age() > self.stale_after_s
