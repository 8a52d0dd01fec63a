"""Small value types shared by the runtime: an end-effector target and its conversions,
and the gripper-steadiness gate of the aids."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo

ACTION_DIM = 10  # pos (3) + rot6d (6) + gripper width (1)


@dataclass(frozen=True)
class Target:
    """An end-effector target: pos (3,) m world frame, quat (4,) wxyz, gripper width m."""

    pos: np.ndarray
    quat: np.ndarray
    gripper: float

    @classmethod
    def from_action(cls, action: np.ndarray) -> "Target":
        """(10,) pos + rot6d + width -> Target; raises ValueError on a bad action."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (ACTION_DIM,):
            raise ValueError(f"action must have shape ({ACTION_DIM},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("action contains NaN or inf")
        return cls(a[:3].copy(), geo.rot6d_to_quat(a[3:9]), float(a[9]))

    def to_action(self) -> np.ndarray:
        return np.concatenate([self.pos, geo.quat_to_rot6d(self.quat), [self.gripper]])

    def with_pos(self, pos: np.ndarray) -> "Target":
        return Target(np.asarray(pos, dtype=np.float64).copy(), self.quat, self.gripper)


def shorten(v: np.ndarray, by: float) -> np.ndarray:
    """`v` moved `by` towards zero along itself, stopping at zero (held-back offsets handed
    back at a limited speed: the tilt guard's and the touch settle's)."""
    n = float(np.linalg.norm(v))
    return v * (max(0.0, n - by) / n) if n > 0 else v


class SteadyGrip:
    """How long the gripper command has held within `change_m` of its value since it last
    changed (`steady_s`, s), fed once per period. Before any change `steady_s` is inf with
    `unmoved_is_steady` (a gripper that never moved counts as steady: the touch settle's
    gate) and None without (nothing is steady before a first closing: the tilt guard's)."""

    def __init__(self, change_m: float, unmoved_is_steady: bool) -> None:
        self.change_m, self.unmoved_is_steady = change_m, unmoved_is_steady
        self.reset()

    def reset(self) -> None:
        self._grip: float | None = None  # the command since its last change
        self.steady_s: float | None = float("inf") if self.unmoved_is_steady else None

    def update(self, gripper: float, dt: float) -> None:
        g = float(gripper)
        if self._grip is None:
            self._grip = g
        elif abs(g - self._grip) > self.change_m:
            self._grip, self.steady_s = g, 0.0
        elif self.steady_s is not None:
            self.steady_s += dt

    def held(self, seconds: float) -> bool:
        return self.steady_s is not None and self.steady_s >= seconds


def interpolate(a: Target, b: Target, s: float) -> Target:
    """Target a fraction s in [0, 1] of the way from a to b: position and width linearly,
    orientation by slerp (interpolating 6D vectors or matrices entrywise leaves SO(3))."""
    s = float(np.clip(s, 0.0, 1.0))
    return Target(
        a.pos + s * (b.pos - a.pos),
        geo.quat_slerp(a.quat, b.quat, s),
        a.gripper + s * (b.gripper - a.gripper),
    )
