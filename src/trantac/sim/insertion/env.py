"""The gymnasium environments of Experiment 1 around InsertionWorld.

Same contract as `trantac/SlotInsertion-v0` (DESIGN.md keys; see
src/trantac/sim/insertion/README.md for the spaces, `info` keys and episode phases): one
step is one 24 Hz camera frame; the action is an absolute TCP target + rot6d + gripper
width; reward 1 and `terminated` on the simulator's ground-truth success.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from trantac.sim import INSERTION_ENV_IDS as TASK_ENV_IDS  # noqa: F401  (task -> env id)
from trantac.sim.env import SlotInsertionEnv, env_config, observation_space
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.world import STARTS, InsertionWorld

GENERIC_ENV_ID = "trantac/Insertion-v0"


@dataclass(frozen=True)
class InsertionEnvConfig:
    world: InsertionWorldConfig = field(default_factory=InsertionWorldConfig)
    # 40 s at 24 Hz: grasp, lift and carry take ~10 s; a contact search that touches its
    # whole 2.6 mm disc (~70 points at ~0.35 s each) takes ~25 s more
    max_steps: int = 960
    max_speed: float = 0.1  # m/s, target speed limit of the arm (per-step clip)
    max_ang_speed: float = 1.0  # rad/s

    def __post_init__(self) -> None:
        if self.max_steps < 1 or self.max_speed <= 0 or self.max_ang_speed <= 0:
            raise ValueError("max_steps, max_speed and max_ang_speed must be positive")


def _spaces(wc: InsertionWorldConfig) -> tuple[spaces.Dict, spaces.Box]:
    """The slot env's observation space; the action box reaches 10 cm below the board's top
    (the hole's depth) and the gripper's full 0-10 cm width."""
    lo = np.array([-0.3, -0.3, -0.1] + [-1.0] * 6 + [0.0], dtype=np.float32)
    hi = np.array([0.3, 0.3, 0.3] + [1.0] * 6 + [0.1], dtype=np.float32)
    return observation_space(wc), spaces.Box(lo, hi, dtype=np.float32)


class InsertionEnv(SlotInsertionEnv):
    """One Experiment 1 task (`task` override or config.world.task). Stepping, the
    observation and the speed limits are the slot env's; reset and `info` are this world's."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 24}

    def __init__(self, config: InsertionEnvConfig | None = None, render_mode: str | None = None, **overrides):
        gym.Env.__init__(self)
        self.config = config = env_config(InsertionEnvConfig, InsertionWorldConfig, config, overrides)
        self.render_mode = render_mode
        self.world = InsertionWorld(config.world)
        self._W = config.world.imu_window
        self.observation_space, self.action_space = _spaces(config.world)
        self._spf = config.world.imu.rate_hz / config.world.frame_hz
        self.last_imu = None
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """options: {"start": "table" (default) | "held", "held_offset": (x, y, z) m}."""
        gym.Env.reset(self, seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"start", "held_offset"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}")
        start = options.get("start", "table")
        if start not in STARTS:
            raise ValueError(f"start must be one of {STARTS}, got {start!r}")
        kw = {"held_offset": tuple(options["held_offset"])} if "held_offset" in options else {}
        self.world.reset(int(self.np_random.integers(2**31 - 1)), start=start, **kw)
        self._steps = 0
        self._frame = 0
        batch = self.world.advance(self._W)  # a real still period fills the first IMU window
        self._win_l, self._win_r = batch.left.copy(), batch.right.copy()
        self.last_imu = batch
        return self._obs(), self._info()

    def _info(self) -> dict:
        priv = self.world.privileged()
        return {"privileged": priv, "is_success": priv["success"], "time": self.world.time}
