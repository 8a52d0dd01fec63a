"""The gymnasium environment `trantac/SlotInsertion-v0` around SlotWorld.

One step is one camera frame (1/24 s). Observation (contract keys of DESIGN.md, no batch
or time dims):
  observation.imu.left / .right  (W=146, C=6) float32 SI: the 146 most recent samples
  observation.image.wrist        (3, H, W) float32 in [0, 1] (absent if cfg.render is off)
  observation.state.ee_pose      (9,) float32: measured TCP position + rot6d
  observation.state.wrench       (6,) float32: wrist F/T (N, N m), gripper frame, tared
  observation.state.gripper      (1,) float32: measured gripper opening (m)
Action (10,) float32: absolute TCP target position (3, m, world) + rot6d (6) + gripper
width (1, m). Within a step the target moves linearly from the previous target to the
action's (a robot's interpolator), limited to the arm's speed limits.
`env.unwrapped.world` is the SlotWorld, `env.unwrapped.last_imu` the full-rate ImuBatch of
the last step; `info` carries the privileged state (never observed by a policy).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from trantac import geometry as geo
from trantac.sim.config import WorldConfig
from trantac.sim.objects import OBJECTS
from trantac.sim.world import DIRECTIONS, SlotWorld

DELTAS_MM = (1.0, 2.0, 3.0)


@dataclass(frozen=True)
class EnvConfig:
    world: WorldConfig = field(default_factory=WorldConfig)
    object: str = "prism40"  # default object when reset options name none
    max_steps: int = 360  # 15 s at 24 Hz
    max_speed: float = 0.1  # m/s, target speed limit of the arm (per-step clip)
    max_ang_speed: float = 1.0  # rad/s

    def __post_init__(self) -> None:
        if self.object not in OBJECTS:
            raise ValueError(f"unknown object {self.object!r}; choose from {sorted(OBJECTS)}")
        if self.max_steps < 1 or self.max_speed <= 0 or self.max_ang_speed <= 0:
            raise ValueError("max_steps, max_speed and max_ang_speed must be positive")


def observation_space(wc) -> spaces.Dict:
    """The DESIGN.md observation keys of one frame for a world config: both tips' IMU
    windows (SI, bounded by the chip's ranges), pose, wrench and, when rendering, the image."""
    lim = np.concatenate([np.full(3, wc.imu.accel_range), np.full(3, wc.imu.gyro_range)]).astype(np.float32)
    imu_box = spaces.Box(np.tile(-lim * 1.01, (wc.imu_window, 1)), np.tile(lim * 1.01, (wc.imu_window, 1)),
                         dtype=np.float32)
    obs = {
        "observation.imu.left": imu_box,
        "observation.imu.right": imu_box,
        "observation.state.ee_pose": spaces.Box(-np.inf, np.inf, (9,), np.float32),
        "observation.state.wrench": spaces.Box(-np.inf, np.inf, (6,), np.float32),
        "observation.state.gripper": spaces.Box(0.0, np.inf, (1,), np.float32),
    }
    if wc.render:
        obs["observation.image.wrist"] = spaces.Box(0.0, 1.0, (3, wc.image_height, wc.image_width), np.float32)
    return spaces.Dict(obs)


def env_config(env_cls, world_cls, config, overrides: dict):
    """The env's config: `config` as given, or built from keyword overrides, each going to
    the world's config when it names one of its fields and to the env's otherwise."""
    if config is None:
        wkeys = set(world_cls.__dataclass_fields__)
        wcfg = world_cls(**{k: v for k, v in overrides.items() if k in wkeys})
        return env_cls(world=wcfg, **{k: v for k, v in overrides.items() if k not in wkeys})
    if overrides:
        raise ValueError("pass either config or keyword overrides, not both")
    return config


class SlotInsertionEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 24}

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None, **overrides):
        super().__init__()
        self.config = config = env_config(EnvConfig, WorldConfig, config, overrides)
        self.render_mode = render_mode
        self.world = SlotWorld(config.world)
        wc = config.world
        self._W = wc.imu_window
        self.observation_space = observation_space(wc)
        lo = np.array([-0.3, -0.3, -0.05] + [-1.0] * 6 + [0.0], dtype=np.float32)
        hi = np.array([0.3, 0.3, 0.3] + [1.0] * 6 + [0.1], dtype=np.float32)
        self.action_space = spaces.Box(lo, hi, dtype=np.float32)
        self._spf = wc.imu.rate_hz / wc.frame_hz  # IMU samples per frame (145.83 by default)
        self.last_imu = None
        self._steps = 0

    # --- gym API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"object", "delta_mm", "direction"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}")
        rng = self.np_random
        obj = options.get("object", self.config.object)
        delta = float(options.get("delta_mm", DELTAS_MM[int(rng.integers(len(DELTAS_MM)))]))
        direction = options.get("direction", DIRECTIONS[int(rng.integers(len(DIRECTIONS)))])
        world_seed = int(rng.integers(2**31 - 1))
        self.world.reset(world_seed, object=obj, delta_mm=delta, direction=direction)
        self._steps = 0
        self._frame = 0
        self._t_frame0 = self.world.time
        # Fill the IMU window with a real still period before the first observation.
        batch = self.world.advance(self._W)
        self._win_l = batch.left.copy()
        self._win_r = batch.right.copy()
        self.last_imu = batch
        return self._obs(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (10,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be 10 finite numbers, got shape {a.shape}")
        w = self.world
        pos, quat = self._limit(a[:3], geo.rot6d_to_quat(a[3:9]))
        w.set_ee_target(pos, quat, duration=w.frame_dt)
        w.set_gripper(float(a[9]))
        self._frame += 1
        n = int(round(self._frame * self._spf) - round((self._frame - 1) * self._spf))
        batch = w.advance(n)
        self.last_imu = batch
        self._win_l = np.concatenate([self._win_l, batch.left])[-self._W:]
        self._win_r = np.concatenate([self._win_r, batch.right])[-self._W:]
        self._steps += 1
        info = self._info()
        terminated = bool(info["is_success"])
        truncated = self._steps >= self.config.max_steps
        return self._obs(), float(terminated), terminated, truncated, info

    def render(self):
        return self.world.render()

    def close(self):
        self.world.close()

    # --- helpers --------------------------------------------------------------------
    def _limit(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clip the step from the current target to the arm's speed limits."""
        p0, q0 = self.world.ee_target()
        dt = self.world.frame_dt
        step = pos - p0
        n = np.linalg.norm(step)
        if n > self.config.max_speed * dt:
            pos = p0 + step * (self.config.max_speed * dt / n)
        dq = geo.quat_mul(quat, geo.quat_conj(q0))
        ang = 2 * np.arccos(np.clip(abs(dq[0]), 0.0, 1.0))
        if ang > self.config.max_ang_speed * dt:
            quat = geo.quat_slerp(q0, quat, self.config.max_ang_speed * dt / ang)
        return pos, quat

    def _obs(self) -> dict:
        w = self.world
        scale = w.imu_scale
        p, q = w.ee_pose()
        obs = {
            "observation.imu.left": (self._win_l * scale).astype(np.float32),
            "observation.imu.right": (self._win_r * scale).astype(np.float32),
            "observation.state.ee_pose": geo.pose_to_vec9(p, q).astype(np.float32),
            "observation.state.wrench": w.wrench().astype(np.float32),
            "observation.state.gripper": np.array([w.gripper_width()], np.float32),
        }
        if self.config.world.render:
            img = w.render()
            obs["observation.image.wrist"] = np.ascontiguousarray(img.transpose(2, 0, 1), dtype=np.float32) / 255.0
        return obs

    def _info(self) -> dict:
        priv = self.world.privileged()
        return {"privileged": priv, "is_success": priv["success"], "time": self.world.time}
