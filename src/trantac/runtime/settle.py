"""The touch settle: hold the hand still sideways for a moment after it first lands.

The learned policy decides which way to slide from the turn the touch gives the held
object in the soft grasp. At rest that turn is clean on every object: an x touch turns it
about gripper y only (the turn about x at most 0.17 mrad). But the policy acts on the
first frame after the touch, when its touch head is right on only 20-32 % of the
demonstrations' touches (two frames later on 88-98 %); when that first chunk leans the
wrong way, the motion's
own friction turns the object along the wrong axis and the policy reads its own move back
as the touch. A person who feels the edge stops for a moment before sliding.

So at the first contact (the wrist force above `contact_force_n`, once per episode) the
settle holds the target's sideways position where the policy's target was at that tick
for `hold_s`, while the admittance goes on pressing along the approach axis and the
policy goes on observing and predicting; then it hands the held-back offset back to the
policy at `release_speed_m_s`, as the tilt guard does. It moves the hand nowhere the policy
did not ask for, and only ever less far. It needs only the wrist force, so it would act
the same in the no-touch controls. On by default: held 1.0 s it raised three preset
policies (three training seeds) on the protocol's rollouts (+7.7, +1.2, +3.6 points on the
unseen objects) and on a held-out set of rollouts no setting was chosen on (+10.7, +8.3,
+13.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo
from trantac.runtime.types import SteadyGrip, shorten


@dataclass(frozen=True)
class SettleConfig:
    # On by default: on three preset policies held 1.0 s it raised the unseen objects'
    # average by +7.7, +1.2, +3.6 points on the protocol's rollouts and by +10.7, +8.3,
    # +13.1 on held-out ones (`trantac eval exp2 --seed-base 8000000`); held 0.125 s it
    # moved seven policies by -0.6 to +3.0 (mean +1.1). It needs a wrist force reading;
    # `enabled=False` (or `--settle-hold 0`) runs without it.
    enabled: bool = True
    hold_s: float = 1.0  # the best of the holds measured (0.125-1.0 s) on each of the three
    contact_force_n: float = 1.0  # N of wrist force that counts as the first touch
    release_speed_m_s: float = 3e-3  # the held-back offset returns to the policy this fast
    # With grip_steady_s > 0 a wrist force counts as the first touch only once the gripper
    # command has stayed within grip_change_m of its value for grip_steady_s: grasping a
    # part on the table (Experiment 1) pushes the wrist too, and a settle spent on the
    # grasp is not there for the part's first touch of the board. A gripper that has not
    # moved since the start counts as steady. 0: any tick (Experiment 2's object is held
    # from the start).
    grip_steady_s: float = 0.0
    grip_change_m: float = 1e-3

    @classmethod
    def from_hold(cls, hold_s: float | None) -> SettleConfig:
        """The command lines' --settle-hold: None keeps the default (on, 1.0 s), 0 is off,
        S > 0 holds S seconds."""
        return cls() if hold_s is None else cls(enabled=hold_s > 0, hold_s=hold_s)

    def __post_init__(self) -> None:
        if self.hold_s < 0 or self.contact_force_n <= 0 or self.release_speed_m_s <= 0:
            raise ValueError("need hold_s >= 0, contact_force_n > 0 and release_speed_m_s > 0")
        if self.grip_steady_s < 0 or self.grip_change_m <= 0:
            raise ValueError("need grip_steady_s >= 0 and grip_change_m > 0")


class TouchSettle:
    """`apply(policy_pos, target, quat, force_n, hand_pos, dt)` per control tick -> the
    settled target."""

    def __init__(self, cfg: SettleConfig | None = None) -> None:
        self.cfg = cfg or SettleConfig()
        self.reset()

    def reset(self) -> None:
        self._touch_pos: np.ndarray | None = None  # the policy's target at the first touch
        self._left: int | None = None  # hold ticks left; None before the first touch
        self.offset = np.zeros(2)  # m, in gripper (x, y)
        self.ticks = 0  # control ticks spent holding
        self._grip = SteadyGrip(self.cfg.grip_change_m, unmoved_is_steady=True)

    @property
    def holding(self) -> bool:
        return self._left is not None and self._left > 0

    def apply(self, policy_pos: np.ndarray, target: np.ndarray, quat: np.ndarray,
              force_n: float, hand_pos: np.ndarray, dt: float, gripper: float | None = None) -> np.ndarray:
        """policy_pos: the policy-side target (after safety) whose sideways motion is held;
        gripper: this tick's gripper width command (None: a gripper that never moves);
        target: the position to send so far (after the tilt guard), which gets the offset;
        hand_pos: where the hand is. The offset never takes the target sideways past the
        hand, away from where the policy asks: a policy that stops asking to slide (its
        object dropped into the opening) is not pulled back by what is left to hand back."""
        cfg = self.cfg
        target = np.asarray(target, dtype=np.float64)
        if not cfg.enabled:
            return target.copy()
        policy_pos = np.asarray(policy_pos, dtype=np.float64)
        if gripper is not None:
            self._grip.update(gripper, dt)
        armed = self._grip.held(cfg.grip_steady_s)
        if self._left is None and armed and force_n > cfg.contact_force_n:
            self._touch_pos, self._left = policy_pos.copy(), int(round(cfg.hold_s / dt))
        r = geo.single_quat_to_mat(quat)  # columns: gripper x, y, z in the world
        if self.holding:
            self._left -= 1
            self.ticks += 1
            self.offset = -(r[:, :2].T @ (policy_pos - self._touch_pos))
        else:
            self.offset = shorten(self.offset, cfg.release_speed_m_s * dt)
        if np.any(self.offset):
            lead = r[:, :2].T @ (policy_pos - np.asarray(hand_pos, dtype=np.float64))
            self.offset = np.clip(self.offset, np.minimum(0.0, -lead), np.maximum(0.0, -lead))
        return target + r[:, 0] * self.offset[0] + r[:, 1] * self.offset[1]
